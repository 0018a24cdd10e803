"""The frequency response at the excited lines from the samples: the two estimators.

:func:`_periodic` (a periodic excitation: the spectra of the periods after the
transient averaged at the excited lines, ``Ĝ = Ȳ/Ū`` or ``Y U⁺`` for several inputs,
the variance from the spread over the periods, the first kept period tested for a
transient) and :func:`_welch` (an arbitrary excitation: Welch's averaged H1 estimate
and its coherence-based variance); both in an open or a closed loop. The methods are
described in :mod:`hlddc_opt.estimation`, which uses them in
:func:`hlddc_opt.estimate_frequency_data`.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.signal as sps
from numpy.typing import ArrayLike, NDArray

from ..exceptions import TransientWarning

#: a line is excited when its input amplitude is at least this fraction of the largest
LINE_THRESHOLD = 1e-3
#: ... and its power at least this many times the variance of its mean over the periods
LINE_SNR = 100.0
#: Welch bins kept by default: instrument PSD at least this fraction of its maximum
PSD_THRESHOLD = 1e-6
#: the first kept period is flagged as transient above this ratio of its deviation to
#: what the noise explains (a mean over the lines of variables of mean 1)
TRANSIENT_RATIO = 4.0
#: a MIMO input matrix at a line worse conditioned than this is refused
MAX_CONDITION = 1e10


def _check_periods(periods: object, transient: object, n: int) -> tuple[int, int, int]:
    for value, name in ((periods, "periods"), (transient, "transient")):
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise TypeError(f"`{name}` must be an integer, got {value!r}.")
    p, tr = int(periods), int(transient)
    if p < 1:
        raise ValueError(f"`periods` must be >= 1, got {p}.")
    if tr < 0:
        raise ValueError(f"`transient` must be >= 0 periods, got {tr}.")
    if n % p:
        raise ValueError(
            f"`periods` = {p} does not divide the {n} samples of each signal: the record "
            "must hold whole periods (cut it to a multiple of the period)."
        )
    if p - tr < 2:
        raise ValueError(
            f"`periods` = {p} with `transient` = {tr} dropped leaves {p - tr} period(s); "
            "at least 2 are needed for the sample variance (the std)."
        )
    return p, tr, n // p


# =================================================================== periodic
def _period_spectra(x: NDArray, periods: int, transient: int, length: int) -> NDArray:
    """DFT of each kept period, shape (E, kept, L//2 + 1, c)."""
    e, _, c = x.shape
    kept = x[:, transient * length :].reshape(e, periods - transient, length, c)
    return np.fft.rfft(kept, axis=2)


def _lines(spec: NDArray, length: int, given: ArrayLike | None, name: str) -> NDArray:
    """The excited bins: given, or where the mean spectrum stands out of its variance."""
    top = (length - 1) // 2  # bins strictly between DC and Nyquist
    if given is not None:
        bins = np.asarray(given)
        if bins.ndim != 1 or bins.size == 0 or bins.dtype.kind not in "iu":
            raise TypeError("`lines` must be a 1-D array of integer DFT bins of one period.")
        bins = np.unique(bins.astype(np.int64))
        if bins[0] < 1 or bins[-1] > top:
            raise ValueError(
                f"`lines` must be DFT bins of one period between 1 and {top} (the period has "
                f"{length} samples), got {bins[0]}..{bins[-1]}."
            )
        return bins
    mean = spec.mean(axis=1)  # (E, L//2+1, c)
    amp2 = np.sum(np.abs(mean) ** 2, axis=(0, 2))
    kept = spec.shape[1]
    var = np.sum(np.var(spec, axis=1, ddof=1), axis=(0, 2)) / kept
    amp2[0] = 0.0
    amp2[top + 1 :] = 0.0
    bins = np.flatnonzero((amp2 >= LINE_THRESHOLD**2 * amp2.max()) & (amp2 > LINE_SNR * var))
    if bins.size == 0:
        raise ValueError(
            f"`{name}` excites no DFT bin of the period above the noise: is it periodic "
            "with the period given by `periods`?"
        )
    return bins


def _periodic(
    u: NDArray, y: NDArray, r: NDArray | None, periods: int, transient: int, lines
) -> dict:
    e, n, m = u.shape
    periods, transient, length = _check_periods(periods, transient, n)
    if e < m:
        raise ValueError(
            f"`u` has {m} inputs but {e} experiment(s): a periodic MIMO estimate needs at "
            f"least {m} experiments with independent inputs, u of shape (E, n, {m}) "
            f"(multisine(inputs={m}) gives them)."
        )
    U = _period_spectra(u, periods, transient, length)
    Y = _period_spectra(y, periods, transient, length)
    kept = periods - transient
    if r is not None:
        R = _period_spectra(r, periods, transient, length)
        bins = _lines(R, length, lines, "excitation")
        rb = R[:, :, bins]
        spread = np.max(np.abs(rb - rb.mean(axis=1, keepdims=True)))
        if spread > 1e-6 * np.max(np.abs(rb)):
            raise ValueError(
                f"`excitation` is not periodic with {length} samples (`periods` = {periods}): "
                f"its spectrum at the lines changes from period to period by {spread:.3g} "
                "relative."
            )
    else:
        bins = _lines(U, length, lines, "u")
    Ub, Yb = U[:, :, bins], Y[:, :, bins]  # (E, kept, F, c)
    um = np.moveaxis(Ub.mean(axis=1), 0, -1)  # (F, m, E)
    ym = np.moveaxis(Yb.mean(axis=1), 0, -1)  # (F, p, E)
    cond = np.linalg.cond(um)
    if np.any(~np.isfinite(cond) | (cond > MAX_CONDITION)):
        i = int(np.argmax(np.where(np.isfinite(cond), cond, np.inf)))
        what = "zero" if m == 1 else "not independent across the experiments"
        raise ValueError(
            f"the input spectra at line {bins[i]} (of {length}) are {what} (condition "
            f"number {cond[i]:.3g}): the inputs must excite every line, independently for "
            "several inputs."
        )
    pinv = np.linalg.pinv(um)  # (F, E, m)
    g = ym @ pinv  # (F, p, m)
    resid = Yb - np.einsum("fpm,ekfm->ekfp", g, Ub)  # (E, kept, F, p)
    s2 = np.var(resid, axis=1, ddof=1)  # (E, F, p)
    var = np.einsum("fej,efi->fij", np.abs(pinv) ** 2, s2) / kept  # (F, p, m)
    ratio = None
    if kept >= 3:
        first = resid[:, 0]
        rest = resid[:, 1:]
        dev = np.sum(np.abs(first - rest.mean(axis=1)) ** 2)
        expect = np.sum(np.var(rest, axis=1, ddof=1)) * (1 + 1 / (kept - 1))
        scale = np.sum(np.abs(Yb.mean(axis=1)) ** 2)
        if expect > 0:
            ratio = float(dev / expect)
        elif dev > 0:
            ratio = math.inf
        if ratio is not None and ratio > TRANSIENT_RATIO and dev > 1e-18 * scale:
            warnings.warn(
                f"the first kept period differs from the others by {math.sqrt(ratio):.3g} "
                f"times what the noise explains (relative {math.sqrt(dev / scale):.2g}): the "
                f"plant's transient has not decayed; drop more periods (transient > "
                f"{transient}) or lengthen the period.",
                TransientWarning,
                stacklevel=3,
            )
    return {
        "method": "periodic",
        "omega_bins": bins,
        "length": length,
        "g": g,
        "var": var,
        "averages": float(kept),
        "transient": transient,
        "ratio": ratio,
        "coherence": None,
        "nperseg": None,
    }


# ====================================================================== Welch
def _spectra(a: NDArray, b: NDArray, fs: float, nperseg: int) -> tuple[NDArray, NDArray]:
    """``S_ab[f, i, j] = E[A_i B_j*]`` (Welch, Hann, half overlap), frequencies in Hz."""
    # scipy: csd(x, y) = E[conj(X) Y]; broadcast over the channel pairs
    f, s = sps.csd(
        b.T[None, :, :], a.T[:, None, :], fs=fs, window="hann", nperseg=nperseg,
        noverlap=nperseg // 2, detrend="constant", scaling="density", axis=-1,
    )  # fmt: skip
    return f, np.moveaxis(s, -1, 0)


def _welch_averages(n: int, nperseg: int) -> float:
    """Effective number of independent averages of one record (Welch, 1967, eq. 8)."""
    step = nperseg - nperseg // 2
    k = 1 + (n - nperseg) // step
    w = sps.get_window("hann", nperseg)
    norm = np.sum(w**2)
    factor = 1.0
    for j in range(1, k):
        if j * step >= nperseg:
            break
        rho = (np.sum(w[: nperseg - j * step] * w[j * step :]) / norm) ** 2
        factor += 2 * (1 - j / k) * rho
    return k / factor


def _welch(
    u: NDArray, y: NDArray, r: NDArray | None, ts: float, nperseg: int | None, band
) -> dict:
    e, n, m = u.shape
    z = u if r is None else r
    q = z.shape[2]
    if q < m:
        raise ValueError(
            f"`excitation` has {q} channel(s) for {m} plant inputs: the indirect estimate "
            "needs at least as many independent injected signals as inputs."
        )
    if nperseg is None:
        nseg = max(16, 2 ** int(np.floor(np.log2(max(n // 8, 16)))))
    else:
        if isinstance(nperseg, bool) or not isinstance(nperseg, int | np.integer):
            raise TypeError(f"`nperseg` must be an integer, got {nperseg!r}.")
        nseg = int(nperseg)
    if not 16 <= nseg <= n:
        raise ValueError(f"`nperseg` must be between 16 and the record length {n}, got {nseg}.")
    fs = 1.0 / ts
    # scipy drops the samples after the last whole segment: pad with zeros so that the
    # segments cover the record to its end (a sweep's last frequencies are there)
    step = nseg - nseg // 2
    n_pad = nseg + step * math.ceil((n - nseg) / step)
    if n_pad > n:
        u, y, z = (np.concatenate([x, np.zeros((e, n_pad - n, x.shape[2]))], axis=1)
                   for x in (u, y, z))  # fmt: skip
    acc = {}
    for k in range(e):
        for key, (a, b) in {
            "zz": (z[k], z[k]), "uz": (u[k], z[k]), "yz": (y[k], z[k]),
            "uu": (u[k], u[k]), "yy": (y[k], y[k]), "uy": (u[k], y[k]),
        }.items():  # fmt: skip
            f, s = _spectra(a, b, fs, nseg)
            acc[key] = acc.get(key, 0) + s / e
    w = 2 * np.pi * f
    szz = np.real(np.einsum("fii->f", acc["zz"]))
    keep = (w > 0) & (np.arange(w.size) < (nseg - 1) // 2 + 1)
    if band is not None:
        lo, hi = band
        keep &= (w >= lo) & (w <= hi)
    if np.any(keep):
        keep &= szz >= PSD_THRESHOLD * szz[keep].max()
    if not np.any(keep):
        raise ValueError("no Welch frequency bin in `band` carries the excitation.")
    idx = np.flatnonzero(keep)
    s = {k: v[idx] for k, v in acc.items()}
    cond = np.linalg.cond(s["uz"])
    if np.any(~np.isfinite(cond) | (cond > MAX_CONDITION)):
        raise ValueError(
            "the cross-spectrum between the plant input and the instrument is singular at "
            "some frequency: the input does not carry the excitation there (give `band`)."
        )
    ginv = np.linalg.pinv(s["uz"])  # (F, q, m)
    g = s["yz"] @ ginv  # (F, p, m)
    hs = g @ s["uy"]  # (F, p, p)
    svv = (
        np.real(np.einsum("fii->fi", s["yy"]))
        - 2 * np.real(np.einsum("fii->fi", hs))
        + np.real(np.einsum("fij,fjl,fil->fi", g, s["uu"], g.conj()))
    )
    n_avg = e * _welch_averages(n_pad, nseg)
    svv = np.maximum(svv, 0.0) * (n_avg / max(n_avg - m, 1.0))
    gain = np.real(np.einsum("fqj,fqr,frj->fj", ginv.conj(), s["zz"], ginv))  # (F, m)
    var = svv[:, :, None] * gain[:, None, :] / n_avg
    coh = None
    if u.shape[2] == 1 and y.shape[2] == 1 and q == 1:
        coh = np.abs(s["yz"][:, 0, 0]) ** 2 / (
            np.real(s["zz"][:, 0, 0]) * np.real(s["yy"][:, 0, 0])
        )
    return {
        "method": "welch",
        "omega": w[idx],
        "g": g,
        "var": var,
        "averages": float(n_avg),
        "transient": 0,
        "ratio": None,
        "coherence": coh,
        "nperseg": nseg,
    }
