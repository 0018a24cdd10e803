"""Frequency-response data from time series: periodic, arbitrary and closed-loop experiments.

:func:`estimate_frequency_data` turns the samples of an experiment (the input ``u``
held by a zero-order hold at the experiment's period Ts, the output ``y`` read at
the same instants) into a :class:`~hlddc_opt.FrequencyData` with a ``std`` per
frequency, ready for :func:`hlddc_opt.design`:

* **periodic excitation** (``periods=P``, a multisine from
  :func:`hlddc_opt.multisine`): the first ``transient`` periods are dropped (the
  plant's transient), the DFT of each remaining period is taken at the excited
  lines, and the estimate is the ratio of the spectra averaged over the periods,
  ``Ĝ = Ȳ/Ū``; its variance is the sample variance over the periods of the
  residual ``Y_p − Ĝ U_p``, divided by ``P |Ū|²`` (Pintelon & Schoukens, 2012,
  ch. 2). With the lines on the DFT grid of a period the estimate is leakage-free:
  exact to rounding on noise-free data once the transient has decayed;
* **arbitrary excitation** (``periods=None``, a chirp or noise): Welch's averaged,
  Hann-windowed, half-overlapping segments (:func:`scipy.signal.csd`,
  :func:`scipy.signal.welch`; Welch, 1967), the H1 estimate ``Ĝ = S_yu/S_uu`` and
  its coherence-based variance ``|Ĝ|² (1 − γ²)/(n γ²)`` (Bendat & Piersol, 2010,
  ch. 9), n the number of averages corrected for the overlap. Leakage and the
  transient bias this estimate; the ``std`` does not contain them;
* **closed loop** (``excitation=r``: the signal injected in the loop, a reference
  or a signal added to the plant input): the indirect estimate ``Ĝ = S_yr/S_ur``
  (Welch), or for a periodic r the ratio ``Ȳ/Ū`` of the spectra averaged over the
  periods at r's lines; the noise that the loop feeds back into ``u`` is
  uncorrelated with r and averages out, and the residual variance above accounts
  for the noise on both u and y. The existing controller can be given to
  ``design(..., initial=...)``;
* **several inputs**: ``u`` of shape (E, n, m) and ``y`` (E, n, p), E experiments.
  Periodic: E >= m experiments whose input spectra at every line form a full-rank
  m × E matrix U (the orthogonal multisines of ``multisine(inputs=m)``), and
  ``Ĝ = Y U⁺`` line by line (Pintelon & Schoukens, ch. 2; Dobrowiecki et al., 2006).
  Welch: the matrix H1 estimate ``S_yz S_uz⁻¹`` over the segments of every
  experiment (one experiment is enough when the inputs are independent noises).
  The ``std`` of MIMO data is relative to the Frobenius norm,
  ``√(Σ_ij var Ĝ_ij)/‖Ĝ‖_F``.

The hold
--------
The input is held at Ts: what the samples measure is the plant under its own hold,
the discrete ``P_Ts(e^{jωTs})`` (with the toolbox's convention ``y_k = y(kTs⁻)``,
:mod:`hlddc_opt.sampling`), not ``P(jω)``. ``kind="discrete"`` returns exactly
that (discrete data, ``sampling_time = Ts``). By default (``kind="continuous"``)
the estimate is corrected to ``P(jω)`` by the hold's response:

    P̂(jω) = (P_Ts(e^{jωTs}) − P∞ e^{−jωTs}) / R(jω) + P∞,   R(s) = (1 − e^{−sTs})/(sTs),

exact for the term ``k = 0`` of the aliasing sum ``P_Ts = Σ_k (P(jω_k) − P∞) R(jω_k)
+ P∞ e^{−jωTs}`` (``ω_k = ω + 2πk/Ts``). The error left is the alias terms
``k ≠ 0``: for a plant ``~ s^{−d}`` at high frequency, relatively
``|Σ_{k≠0} (x/(x + k))^{d+1}|``, ``x = ωTs/(2π)``, about ``3.3 x²`` for d = 1 and
``6.5 x⁴`` for d = 2 (for an even d the terms of k and −k cancel to leading order);
at an eighth of the sampling frequency (the top of the default plan's band)
5.3e-2 for d = 1 and 1.7e-3 for d = 2, measured on four plants in
``benchmarks/experiment.py`` (1.7e-3 to 2e-3; 1.7e-2 for the biproper flexible
transmission, whose remainder ``P − P∞`` rolls off as 1/s).
:class:`EstimationReport` gives an estimate of it per frequency (``alias_error``,
from the slope of the data at the top of the band), and ``benchmarks/experiment.py``
checks it. Sample fast (:func:`hlddc_opt.experiment_plan`) to keep it below the
noise. A biproper plant's feedthrough ``P∞`` enters with half a sample of the
hold's delay: it is estimated from the top of the band when the data do not decay
there (``feedthrough="auto"``), or given.

The exact alternative is :func:`discrete_plant_from_fast`: the discrete plant at
the controller's period ``T = N Ts`` from the fast discrete data, a finite sum of N
folds with no alias tail.

References
----------
R. Pintelon and J. Schoukens, *System Identification: A Frequency Domain Approach*,
2nd ed., Wiley-IEEE Press, 2012, ch. 2 (FRF measurements with periodic and random
excitations, in open and closed loop). P. D. Welch, "The use of fast Fourier
transform for the estimation of power spectra: a method based on time averaging
over short, modified periodograms", IEEE Trans. Audio Electroacoust. 15(2), 1967.
J. S. Bendat and A. G. Piersol, *Random Data: Analysis and Measurement Procedures*,
4th ed., Wiley, 2010, ch. 9. P. E. Wellstead, "Non-parametric methods of system
identification", Automatica 17(1), 1981 (closed loop, the indirect estimate).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import scipy.signal as sps
from numpy.typing import ArrayLike, NDArray

from ._json import jsonable
from .data import FrequencyData, _check_omega, check_sampling_time
from .exceptions import TransientWarning
from .sampling import holder

__all__ = [
    "EstimationReport",
    "discrete_plant_from_fast",
    "estimate_frequency_data",
]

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


# ================================================================ the report
@dataclass(frozen=True, eq=False)
class EstimationReport:
    """How :func:`estimate_frequency_data` obtained its data, and what they carry.

    Attributes
    ----------
    method : str
        ``"periodic"`` (averaged spectra over periods) or ``"welch"`` (H1, or the
        indirect estimate in closed loop).
    closed_loop : bool
        True when an `excitation` signal was given (indirect estimate).
    kind : str
        ``"continuous"`` (hold-corrected ``P(jω)``) or ``"discrete"`` (``P_Ts``).
    sampling_time : float
        The experiment's period Ts (s).
    omega : ndarray, shape (F,)
        The frequencies of the estimate (rad/s).
    lines : ndarray of int or None
        The DFT bins of one period (periodic method).
    period_samples : int or None
        Samples of one period (periodic method).
    transient_periods : int
        Periods dropped at the start of each experiment (periodic method; 0 for Welch).
    averages : float
        Periods averaged (periodic), or the effective number of independent Welch
        averages (segments of every experiment, corrected for their overlap).
    experiments : int
        E.
    nperseg : int or None
        Welch segment length.
    std_channels : ndarray, shape (p, m, F)
        Absolute standard deviation of each entry of the returned response
        (``√E|Ĝ − G|²``, complex).
    coherence : ndarray, shape (F,), or None
        Welch, SISO: the (ordinary) coherence between the instrument (u, or r in
        closed loop) and y.
    feedthrough : ndarray, shape (p, m)
        ``P∞`` used by the hold correction (zeros for ``kind="discrete"``).
    feedthrough_source : list of str
        Per channel (row-major): ``"given"``, ``"estimated"`` or
        ``"strictly proper (slope s)"``.
    alias_error : ndarray, shape (F,), or None
        Estimated relative error of the hold correction (the alias terms ``k ≠ 0``,
        extrapolated from the data's slope at the top of the band); None for
        ``kind="discrete"``.
    transient_ratio : float or None
        Periodic, at least 3 periods kept: the first kept period's deviation from
        the others over what the noise explains (about 1 when the transient has
        decayed; a :class:`~hlddc_opt.exceptions.TransientWarning` above 4).
    """

    method: str
    closed_loop: bool
    kind: str
    sampling_time: float
    omega: NDArray = field(repr=False)
    lines: NDArray | None = field(repr=False)
    period_samples: int | None
    transient_periods: int
    averages: float
    experiments: int
    nperseg: int | None
    std_channels: NDArray = field(repr=False)
    coherence: NDArray | None = field(repr=False)
    feedthrough: NDArray = field(repr=False)
    feedthrough_source: list = field(repr=False)
    alias_error: NDArray | None = field(repr=False)
    transient_ratio: float | None

    def to_dict(self) -> dict:
        """The report as plain data (arrays summarised, the feedthrough in full)."""
        return jsonable({
            "method": self.method,
            "closed_loop": self.closed_loop,
            "kind": self.kind,
            "sampling_time": self.sampling_time,
            "frequencies": int(self.omega.size),
            "omega_range": [float(self.omega[0]), float(self.omega[-1])],
            "period_samples": self.period_samples,
            "transient_periods": self.transient_periods,
            "averages": self.averages,
            "experiments": self.experiments,
            "nperseg": self.nperseg,
            "feedthrough": self.feedthrough.tolist(),
            "feedthrough_source": list(self.feedthrough_source),
            "max_alias_error": None if self.alias_error is None
            else float(np.max(self.alias_error)),
            "transient_ratio": self.transient_ratio,
        })  # fmt: skip


# ===================================================================== inputs
def _as_channels(x: ArrayLike, name: str) -> NDArray:
    """Samples as (E, n, c): (n,) → (1, n, 1), (n, c) → (1, n, c), (E, n, c) as is."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(
            f"`{name}` must be an array of real samples, shape (n,), (n, channels) or "
            "(experiments, n, channels)."
        ) from None
    if a.ndim == 1:
        a = a[None, :, None]
    elif a.ndim == 2:
        a = a[None]
    elif a.ndim != 3:
        raise ValueError(
            f"`{name}` must have shape (n,), (n, channels) or (experiments, n, channels), "
            f"got {a.shape}."
        )
    if 0 in a.shape:
        raise ValueError(f"`{name}` is empty (shape {a.shape}).")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"`{name}` must be finite (no NaN or inf samples).")
    return a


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


# ================================================================ the hold
def _hold_factor(theta: NDArray) -> NDArray:
    """``e^{−jθ}/R − 1``: what the hold correction does to a constant (the feedthrough)."""
    r = holder(1j * theta, 1.0)
    return np.exp(-1j * theta) / r - 1


def _feedthrough_fit(
    w: NDArray, c0: NDArray, sigma: NDArray, ts: float
) -> tuple[float, str, float]:
    """``P∞`` of one channel from the top of its band: (value, source, top slope).

    The top half-decade of the hold-corrected data ``C₀ = P_Ts/R`` is fitted, each line
    weighted by its standard deviation `sigma`, by ``P∞ (1 + e^{−jθ}/R − 1) + Σ_q c_q
    (s + a)^{−q}`` (``q = 1, 2, 3``, ``a`` a tenth of the top frequency, real
    coefficients): the feedthrough as the hold correction leaves it, plus a strictly
    proper remainder. ``P∞`` is kept when the data do not decay at the top (log-log
    slope above −0.5) and the fit finds it above four of its standard deviations: a
    noise floor at the top of the band is not a feedthrough.
    """
    top = w >= w[-1] / np.sqrt(10.0)
    if top.sum() < 8:
        top = np.zeros(w.size, dtype=bool)
        top[-min(w.size, 8) :] = True
    wt, ct_, st = w[top], c0[top], sigma[top]
    mag = np.abs(ct_)
    if wt.size < 6 or np.any(mag == 0):
        return 0.0, "strictly proper (too few lines at the top of the band to tell)", -1.0
    slope = float(np.polyfit(np.log(wt), np.log(mag), 1)[0])
    if slope < -0.5:
        return 0.0, f"strictly proper (slope {slope:.2f} at the top of the band)", slope
    a = wt[-1] / 10
    s = 1j * wt
    basis = np.stack([1 + _hold_factor(wt * ts), *(1 / (s + a) ** q for q in (1, 2, 3))], axis=1)
    weight = np.sqrt(2.0) / np.maximum(st, np.finfo(float).eps * mag)  # re, im: σ²/2 each
    lhs = np.vstack([(basis * weight[:, None]).real, (basis * weight[:, None]).imag])
    rhs = np.concatenate([(ct_ * weight).real, (ct_ * weight).imag])
    scale = np.linalg.norm(lhs, axis=0)
    coef, *_ = np.linalg.lstsq(lhs / scale, rhs, rcond=None)
    cov = np.linalg.pinv((lhs / scale).T @ (lhs / scale))
    value, spread = coef[0] / scale[0], np.sqrt(max(cov[0, 0], 0.0)) / scale[0]
    if abs(value) <= 4 * spread:
        return (
            0.0,
            (
                f"strictly proper (a feedthrough of {value:.3g} ± {spread:.2g} is not "
                "significant at the top of the band)"
            ),
            slope,
        )
    return float(value), "estimated", slope


def _alias_estimate(w: NDArray, c: NDArray, p_inf: float, ts: float, slope: float) -> NDArray:
    """Absolute alias error of the hold correction of one channel, per frequency.

    ``|C_sp(jω_top)| ω_top^d |Σ_{k≠0} ω_k^{−d} ω/ω_k|``, the strictly proper part
    extrapolated as ``~ s^{−d}`` from the top of the band (d >= 1 the smallest integer
    above ``|slope| − 0.3``: a lag's slope approaches −d from above).
    """
    sp = c - p_inf
    d = max(1, math.ceil(-slope - 0.3)) if p_inf == 0 else 1
    k = np.concatenate([-np.arange(2000, 0, -1), np.arange(1, 2001)])
    wk = w[:, None] + k[None, :] * (2 * np.pi / ts)
    total = np.sum((w[-1] / wk) ** d * (w[:, None] / wk), axis=1)
    return np.abs(sp[-1]) * np.abs(total)


def _to_continuous(
    w: NDArray, g: NDArray, var: NDArray, ts: float, feedthrough
) -> tuple[NDArray, NDArray, NDArray, list, NDArray]:
    """The hold correction of every channel: (response, var, P∞, sources, alias error)."""
    f, p, m = g.shape
    r = holder(1j * w, ts)
    delay = np.exp(-1j * w * ts)
    c0 = g / r[:, None, None]
    sigma = np.sqrt(var) / np.abs(r)[:, None, None]
    p_inf = np.zeros((p, m))
    sources = []
    alias = np.zeros((f, p, m))
    out = np.empty_like(g)
    for i in range(p):
        for j in range(m):
            if isinstance(feedthrough, str):
                value, source, slope = _feedthrough_fit(w, c0[:, i, j], sigma[:, i, j], ts)
            else:
                value, source = float(feedthrough[i, j]), "given"
                top = w >= w[-1] / np.sqrt(10.0)
                mag = np.abs(c0[top, i, j])
                slope = (
                    float(np.polyfit(np.log(w[top]), np.log(mag), 1)[0])
                    if top.sum() >= 2 and np.all(mag > 0)
                    else -1.0
                )
            p_inf[i, j] = value
            sources.append(source)
            out[:, i, j] = (g[:, i, j] - value * delay) / r + value
            alias[:, i, j] = _alias_estimate(w, out[:, i, j], value, ts, slope)
    norm = np.sqrt(np.sum(np.abs(out) ** 2, axis=(1, 2)))
    rel_alias = np.sqrt(np.sum(alias**2, axis=(1, 2))) / np.maximum(norm, np.finfo(float).tiny)
    return out, var / np.abs(r)[:, None, None] ** 2, p_inf, sources, rel_alias


def _check_feedthrough(feedthrough: object, shape: tuple[int, int]):
    if isinstance(feedthrough, str):
        if feedthrough != "auto":
            raise ValueError(
                f"`feedthrough` must be 'auto', a real number P∞ or a (p, m) array, got "
                f"{feedthrough!r}."
            )
        return feedthrough
    try:
        d = np.broadcast_to(np.asarray(feedthrough, dtype=float), shape)
    except (TypeError, ValueError):
        raise TypeError(
            f"`feedthrough` must be 'auto', a real number P∞ or a {shape} array, got "
            f"{feedthrough!r}."
        ) from None
    if not np.all(np.isfinite(d)):
        raise ValueError("`feedthrough` must be finite.")
    return d


# ================================================================= the estimate
def estimate_frequency_data(
    u: ArrayLike,
    y: ArrayLike,
    sampling_time: float,
    *,
    periods: int | None = None,
    transient: int = 1,
    excitation: ArrayLike | None = None,
    lines: ArrayLike | None = None,
    nperseg: int | None = None,
    band: tuple[float, float] | None = None,
    kind: Literal["continuous", "discrete"] = "continuous",
    feedthrough: float | ArrayLike | Literal["auto"] = "auto",
    unstable_poles: int | None = None,
    full_output: bool = False,
) -> FrequencyData | tuple[FrequencyData, EstimationReport]:
    """Frequency-response data with a ``std`` from the samples of an experiment.

    See the module documentation for the methods and the error each carries.

    Parameters
    ----------
    u : array_like
        Plant input samples, held at Ts: shape (n,) for one input, (n, m), or
        (E, n, m) for E experiments.
    y : array_like
        Plant output samples ``y(kTs⁻)``, shape (n,), (n, p) or (E, n, p).
    sampling_time : float
        The experiment's period Ts (s).
    periods : int, optional
        Periods in each record for a periodic excitation (the records must hold whole
        periods); None (default): arbitrary excitation, Welch's estimate.
    transient : int, optional
        Periods dropped at the start of each record (default 1), periodic only.
    excitation : array_like, optional
        Closed loop: the signal r injected in the loop (reference, or a signal added
        to the plant input), shape like `u`. The estimate is then the indirect one.
    lines : array_like of int, optional
        Periodic: the excited DFT bins of one period (``Excitation.lines``). Default:
        the bins where the input (r in closed loop) stands out: amplitude at least
        :data:`LINE_THRESHOLD` of the largest and power :data:`LINE_SNR` times the
        variance of its mean.
    nperseg : int, optional
        Welch: the segment length (default: a power of 2 near n/8, about 15
        half-overlapping segments; the record is padded with zeros to a whole number
        of segments). The resolution is ``2π/(nperseg Ts)``.
    band : (float, float), optional
        Welch: keep the bins in this band (rad/s); in it, or everywhere by default,
        those where the instrument's power spectral density is at least
        :data:`PSD_THRESHOLD` of its maximum.
    kind : {"continuous", "discrete"}, optional
        ``"continuous"`` (default): corrected to ``P(jω)`` by the hold's response;
        ``"discrete"``: the plant under the experiment's hold, ``P_Ts(e^{jωTs})``,
        as discrete data with ``sampling_time = Ts``.
    feedthrough : "auto", float or array_like (p, m), optional
        ``P∞ = P(j∞)`` for the hold correction: ``"auto"`` (default) estimates it
        from the top of the band when the data do not decay there and the estimate
        stands out of its noise (four standard deviations), else 0; a number (0 for
        a strictly proper plant) when known.
    unstable_poles : int, optional
        Declared on the result (an unstable plant, measured in closed loop).
    full_output : bool, optional
        Also return the :class:`EstimationReport`.

    Returns
    -------
    FrequencyData
        ``std`` set: the relative standard deviation per frequency (floored at
        machine epsilon); continuous data, or discrete with ``dt = Ts``.
    EstimationReport
        Only with ``full_output=True``.

    Raises
    ------
    ValueError
        Records of different lengths, a `periods` that does not divide them, fewer
        than 2 kept periods, MIMO periodic data with fewer experiments than inputs,
        inputs that do not excite a line, a non-periodic `excitation`.
    TypeError
        Non-numeric samples or options of the wrong type.

    Warns
    -----
    TransientWarning
        The first kept period still shows the plant's transient.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> P = ct.tf([1.0], [1.0, 1.0])
    >>> exc = ho.multisine(0.01, (0.5, 50.0), lines=30, periods=4, seed=0)
    >>> y = ho.simulate_zoh(P, exc.signal, 0.01)
    >>> noisy = y + 0.01 * np.std(y) * np.random.default_rng(1).standard_normal(y.size)
    >>> data = ho.estimate_frequency_data(exc.signal, noisy, 0.01, periods=4, lines=exc.lines)
    >>> err = np.abs(data.siso - P(1j * data.omega)) / np.abs(P(1j * data.omega))
    >>> data.nfreq == exc.lines.size, bool(0.5 < np.median(err / data.std) < 2)
    (True, True)
    """
    ts = check_sampling_time(sampling_time)
    u3, y3 = _as_channels(u, "u"), _as_channels(y, "y")
    if u3.shape[:2] != y3.shape[:2]:
        raise ValueError(
            f"`u` and `y` must have the same experiments and samples, got {u3.shape[:2]} "
            f"and {y3.shape[:2]} (experiments, samples)."
        )
    r3 = None
    if excitation is not None:
        r3 = _as_channels(excitation, "excitation")
        if r3.shape[:2] != u3.shape[:2]:
            raise ValueError(
                f"`excitation` must have the experiments and samples of `u`, {u3.shape[:2]}, "
                f"got {r3.shape[:2]}."
            )
    if kind not in ("continuous", "discrete"):
        raise ValueError(f"`kind` must be 'continuous' or 'discrete', got {kind!r}.")
    p, m = y3.shape[2], u3.shape[2]
    fthrough = _check_feedthrough(feedthrough, (p, m))
    if periods is None:
        if lines is not None:
            raise ValueError("`lines` applies to periodic data: give `periods` too.")
        if band is not None:
            band = _band(band)
        res = _welch(u3, y3, r3, ts, nperseg, band)
        w = res["omega"]
        bins, length = None, None
    else:
        if nperseg is not None or band is not None:
            raise ValueError("`nperseg` and `band` apply to Welch's estimate (periods=None).")
        res = _periodic(u3, y3, r3, periods, transient, lines)
        bins, length = res["omega_bins"], res["length"]
        w = 2 * np.pi * bins / (length * ts)
    g, var = res["g"], res["var"]
    if kind == "continuous":
        g, var, p_inf, sources, alias = _to_continuous(w, g, var, ts, fthrough)
        dt = None
    else:
        p_inf, sources, alias, dt = np.zeros((p, m)), ["not applied"] * (p * m), None, ts
    norm = np.sqrt(np.sum(np.abs(g) ** 2, axis=(1, 2)))
    std = np.sqrt(np.sum(var, axis=(1, 2))) / np.maximum(norm, np.finfo(float).tiny)
    std = np.maximum(std, np.finfo(float).eps)
    data = FrequencyData(w, np.moveaxis(g, 0, -1), dt, std=std, unstable_poles=unstable_poles)
    if not full_output:
        return data
    report = EstimationReport(
        method=res["method"],
        closed_loop=r3 is not None,
        kind=kind,
        sampling_time=ts,
        omega=data.omega,
        lines=bins,
        period_samples=length,
        transient_periods=res["transient"],
        averages=res["averages"],
        experiments=u3.shape[0],
        nperseg=res["nperseg"],
        std_channels=np.moveaxis(np.sqrt(var), 0, -1),
        coherence=res["coherence"],
        feedthrough=p_inf,
        feedthrough_source=sources,
        alias_error=alias,
        transient_ratio=res["ratio"],
    )
    return data, report


def _band(band: object) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in band)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise TypeError(f"`band` must be a pair (low, high) in rad/s, got {band!r}.") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or not 0 <= lo < hi:
        raise ValueError(f"`band` must satisfy 0 <= low < high (rad/s), got {band!r}.")
    return lo, hi


# ============================================================ the exact route
def discrete_plant_from_fast(
    data: FrequencyData,
    sampling_time: float,
    *,
    omega: ArrayLike | None = None,
) -> FrequencyData:
    """The discrete plant at ``T = N Ts`` from discrete data at the experiment's Ts, exactly.

    An experiment at ``Ts = T/N`` measures ``P_Ts``, the plant under its own hold.
    The controller's hold at T is a hold of N fast samples (the fast input is the
    slow one repeated N times: zeros inserted, then filtered by
    ``H_N(z) = Σ_{m=0}^{N−1} z^{−m}``), and its sampler keeps every N-th fast
    sample, so (DESIGN.md §8)

        P_T(e^{jωT}) = (1/N) Σ_{k=0}^{N−1} P_Ts(e^{jω_k Ts}) H_N(e^{jω_k Ts}),  ω_k = ω + 2πk/T:

    a finite sum, with no alias tail and no hold correction. The sampler
    convention carries over: from ``P_Ts⁻`` (``y(kTs⁻)``) it gives ``P_T⁻``.
    The fast data are needed at every ``ω_k`` (folded into ``(0, π/Ts)`` by
    conjugation): excite them with ``multisine(..., fold=N)``.

    Parameters
    ----------
    data : FrequencyData
        Discrete data at Ts (``data.sampling_time``), e.g.
        ``estimate_frequency_data(..., kind="discrete")``.
    sampling_time : float
        T, an integer multiple N of Ts.
    omega : array_like, optional
        Frequencies of the result (rad/s), below ``π/T``; each needs its N folds in
        the data. Default: every data frequency below ``π/T`` whose folds are there.

    Returns
    -------
    FrequencyData
        Discrete data with ``sampling_time = T``; ``std`` propagated,
        ``σ_T² = (1/N²) Σ_k |H_N|² σ_k²`` (independent lines), and
        ``unstable_poles`` kept (``e^{pTs}`` and ``e^{pT}`` are outside the unit
        circle together).

    Raises
    ------
    ValueError
        T not a multiple of Ts, continuous data, a fold missing from the data.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> from hlddc_opt.excitation import fold_lines
    >>> P, T, N, L = ct.tf([1.0], [1.0, 1.0, 1.0]), 0.5, 5, 200
    >>> ts = T / N
    >>> w = 2 * np.pi * fold_lines(np.arange(1, 20), L, N) / (L * ts)
    >>> fast = ho.FrequencyData.from_model(ho.discretize(P, ts), w)
    >>> slow = ho.discrete_plant_from_fast(fast, T)
    >>> exact = slow.evaluate(ho.discretize(P, T))[0, 0]
    >>> bool(np.max(np.abs(slow.siso - exact) / np.abs(exact)) < 1e-12)
    True
    """
    if not isinstance(data, FrequencyData):
        raise TypeError(f"`data` must be a FrequencyData, got {type(data).__name__}.")
    if not data.isdiscrete:
        raise ValueError(
            "`data` must be discrete data at the experiment's period Ts "
            "(estimate_frequency_data(..., kind='discrete')), got continuous data."
        )
    ts = float(data.sampling_time)
    t = check_sampling_time(sampling_time)
    ratio = t / ts
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise ValueError(
            f"`sampling_time` = {t!r} must be an integer multiple of the data's sampling "
            f"time {ts!r} (ratio {ratio:.12g})."
        )
    wd = data.omega
    ws = 2 * np.pi / t

    def folds(w: NDArray) -> tuple[NDArray, NDArray]:
        wk = w[:, None] + ws * np.arange(n)[None, :]
        mirror = wk * ts > np.pi
        return np.where(mirror, 2 * np.pi / ts - wk, wk), mirror

    def find(wf: NDArray) -> NDArray:
        pos = np.clip(np.searchsorted(wd, wf), 1, wd.size - 1)
        near = np.where(np.abs(wd[pos - 1] - wf) <= np.abs(wd[pos] - wf), pos - 1, pos)
        near = np.where(wd.size == 1, 0, near)
        ok = np.abs(wd[near] - wf) <= 1e-9 * np.maximum(wf, wd[near])
        return np.where(ok, near, -1)

    nyq = np.pi / t
    if omega is None:
        cand = wd[wd < nyq]
        if cand.size == 0:
            raise ValueError(f"`data` has no frequency below π/T = {nyq:.6g} rad/s.")
        idx = find(folds(cand)[0])
        keep = np.all(idx >= 0, axis=1)
        if not np.any(keep):
            raise ValueError(
                f"`data` do not hold the {n} folds ω + 2πk/T of any frequency below π/T: "
                f"excite them with multisine(..., fold={n})."
            )
        w = cand[keep]
    else:
        w = _check_omega(omega)
        if w[-1] >= nyq:
            raise ValueError(f"`omega` must lie below π/T = {nyq:.6g} rad/s.")
    wf, mirror = folds(w)
    idx = find(wf)
    if np.any(idx < 0):
        i, k = np.argwhere(idx < 0)[0]
        raise ValueError(
            f"`data` lack the fold ω + 2π·{k}/T = {w[i] + ws * k:.8g} rad/s of ω = "
            f"{w[i]:.8g} (at {wf[i, k]:.8g} rad/s in (0, π/Ts)): excite the folds "
            f"(multisine(..., fold={n}))."
        )
    h = data.response[:, :, idx]  # (p, m, F, N)
    h = np.where(mirror[None, None], np.conj(h), h)
    theta = (w[:, None] + ws * np.arange(n)[None, :]) * ts
    hn = (1 - np.exp(-1j * n * theta)) / (1 - np.exp(-1j * theta))
    resp = np.sum(h * hn[None, None], axis=-1) / n
    std = None
    if data.std is not None:
        sig = data.std[idx] * np.sqrt(np.sum(np.abs(h) ** 2, axis=(0, 1)))  # (F, N)
        sig_t = np.sqrt(np.sum(np.abs(hn) ** 2 * sig**2, axis=1)) / n
        norm = np.sqrt(np.sum(np.abs(resp) ** 2, axis=(0, 1)))
        std = np.maximum(sig_t / np.maximum(norm, np.finfo(float).tiny), np.finfo(float).eps)
    return FrequencyData(w, resp, t, std=std, unstable_poles=data.unstable_poles)
