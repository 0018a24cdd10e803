"""The discrete plant from continuous frequency data: the aliasing sum.

Under the toolbox's sampling convention (``y`` read just before the hold
switches, see :mod:`hlddc_opt.sampling`), the discrete plant seen by the
controller is, on ``z = e^{jωT}``, ``0 < ω < π/T``,

    P_d⁻(e^{jωT}) = Σ_{k∈ℤ} (P(jω_k) − P∞) R(jω_k) + P∞ z⁻¹,    ω_k = ω + k 2π/T,

with the holder ``R(s) = (1 − e^{−sT})/(sT)``. The note's formula (kdjwinterp)
keeps only the ``k = 0`` term of ``P R``; it assumes band-limited signals.

Rule for the tail (documented choice)
-------------------------------------
The sum is a control-variate sum: a model ``G_a`` of the plant's high-frequency
asymptote, ``G_a(s) = P∞ + Σ_i c_i (s + a)^{-(d+i)}`` (``d`` the estimated relative
degree, ``a = π/T``, real ``c_i`` by least squares on the top half-decade of the
data), is removed from every term and added back through its exact ZOH
discretisation. The remaining summand decays like ``|k|^{-(d+4)}`` instead of
``|k|^{-(d+1)}`` (``1/|k|`` for a biproper plant, whose naive sum converges to the
wrong value, the mid-point of the jump). Terms beyond the highest data frequency
are taken from ``G_a`` alone (residual set to zero): that is an extrapolation, it
is warned about, and its size is estimated.

Plant values at the alias frequencies come from the data where they coincide with
a data frequency; in between they come from a cubic spline of ``log|P|`` and the
unwrapped phase against ``log ω``, whose error is estimated from a spline on every
other point. Nothing outside the data band is invented silently.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from ._alias_far import NEAR, far_applies, far_terms
from .asymptote import HighFrequencyAsymptote, fit_asymptote
from .data import FrequencyData, _check_omega, as_frequency_data, check_sampling_time
from .exceptions import AliasingWarning
from .sampling import holder

__all__ = [
    "AliasingReport",
    "AliasingWarning",
    "HighFrequencyAsymptote",
    "alias_grid",
    "check_feedthrough",
    "fit_asymptote",
    "sampled_plant",
]


# --------------------------------------------------------------------------- grid
def alias_grid(omega: ArrayLike, sampling_time: float, terms: int) -> NDArray[np.float64]:
    """Frequencies a plant must be measured at for an exact aliasing sum.

    Parameters
    ----------
    omega : array_like, shape (N,)
        Target frequencies (rad/s), ``0 < ω < π/T``.
    sampling_time : float
        Sampling period T (s).
    terms : int
        Number K of alias terms on each side, ``|k| <= K``.

    Returns
    -------
    ndarray
        Sorted, unique ``|ω + k 2π/T|`` for ``|k| <= K``: measure the plant there
        and ``sampled_plant(data, T, aliasing=K, omega=omega)`` interpolates nothing.

    Examples
    --------
    >>> import numpy as np, hlddc_opt as ho
    >>> g = ho.alias_grid([1.0], 1.0, 1)
    >>> np.round(g, 4)
    array([1.    , 5.2832, 7.2832])
    """
    t = check_sampling_time(sampling_time)
    w = _check_omega(omega)
    k = _check_terms(terms, "terms")
    nyq = np.pi / t
    if w[-1] >= nyq:
        raise ValueError(f"`omega` must lie below the Nyquist frequency {nyq:.6g} rad/s.")
    ks = np.arange(-k, k + 1)
    grid = np.abs(w[:, None] + ks[None, :] * (2 * np.pi / t)).ravel()
    return np.unique(grid)


def _check_terms(terms: object, name: str) -> int:
    if isinstance(terms, bool) or not isinstance(terms, int | np.integer):
        raise TypeError(f"`{name}` must be a non-negative integer, got {terms!r}.")
    if terms < 0:
        raise ValueError(f"`{name}` must be >= 0, got {terms}.")
    return int(terms)


# ------------------------------------------------------------------ interpolation
class _BodeSpline:
    """Cubic spline of log-magnitude and unwrapped phase against log ω (one channel).

    One spline of the complex ``log|h| + j·phase`` (its real and imaginary parts are
    the two real splines), evaluated at ``log ω``: ``exp`` of it is the value.
    """

    def __init__(self, omega: NDArray, h: NDArray) -> None:
        self.lo, self.hi = omega[0], omega[-1]
        x = np.log(omega)
        self._s = None
        self.log = bool(np.all(h != 0))
        if omega.size >= 4:
            y = np.log(np.abs(h)) + 1j * np.unwrap(np.angle(h)) if self.log else h
            self._s = CubicSpline(x, y)

    def at_log(self, x: NDArray) -> NDArray:
        """The values at ``ω = e^x``."""
        if self._s is None:
            raise ValueError("at least 4 data points are needed to interpolate `data`.")
        v = self._s(x)
        return np.exp(v) if self.log else v

    def __call__(self, w: NDArray) -> NDArray:
        return self.at_log(np.log(w))


class _ChannelValues:
    """Plant values of one channel at arbitrary positive frequencies inside the data band.

    Exact data where a frequency coincides with a data frequency (relative 1e-9),
    spline interpolation otherwise, with an a posteriori error estimate.
    """

    def __init__(self, omega: NDArray, h: NDArray) -> None:
        self.omega, self.h = omega, h
        self._fine = _BodeSpline(omega, h)
        sub = np.r_[0 : omega.size : 2]
        if sub[-1] != omega.size - 1:
            sub = np.r_[sub, omega.size - 1]
        self._coarse = _BodeSpline(omega[sub], h[sub]) if sub.size >= 4 else None

    def _nearest(self, w: NDArray) -> tuple[NDArray, NDArray]:
        """The nearest data frequency's index at each of `w`, and whether it is `w`
        (relative 1e-9)."""
        idx = np.minimum(np.searchsorted(self.omega, w), self.omega.size - 1)
        idx_lo = np.maximum(idx - 1, 0)
        best = np.where(np.abs(self.omega[idx] - w) <= np.abs(self.omega[idx_lo] - w), idx, idx_lo)
        return best, np.abs(self.omega[best] - w) <= 1e-9 * w

    def alias_hits(self, w: NDArray, ws: float, top: float) -> bool:
        """Some first alias ``|ω ± ω_s|`` of `w` in the band is a data frequency (data
        measured on :func:`alias_grid`, or on a uniform grid that the period divides):
        then the sum reads the data at every term."""
        a = np.abs(np.r_[w + ws, w - ws])
        return bool(np.any(self._nearest(a[a <= top * (1 + 1e-9)])[1]))

    def __call__(self, w: NDArray, errors: bool = True) -> tuple[NDArray, NDArray, NDArray]:
        """Values, error estimates (zeros without `errors`: the coarse spline is not
        evaluated) and a mask of exact data hits at ``w`` (in band)."""
        w = np.asarray(w, dtype=float)
        best, exact = self._nearest(w)
        err = np.zeros(w.shape)
        hits = bool(exact.any())
        if hits and exact.all():
            return self.h[best], err, exact
        x = np.log(w[~exact]) if hits else np.log(w)
        fine = self._fine.at_log(x)
        if errors:
            # cubic spline error ~ h^4: the coarse-fine difference over 15
            if self._coarse is not None:
                e = np.abs(self._coarse.at_log(x) - fine) / 15.0
            else:
                e = np.abs(fine)
        if not hits:
            return fine, (e if errors else err), exact
        vals = np.empty(w.shape, dtype=complex)
        vals[exact] = self.h[best[exact]]
        vals[~exact] = fine
        if errors:
            err[~exact] = e
        return vals, err, exact


# -------------------------------------------------------------------- the report
@dataclass(frozen=True, eq=False)
class AliasingReport:
    """How :func:`sampled_plant` obtained its values, and how far to trust them.

    Attributes
    ----------
    aliasing : int
        Number K of alias terms on each side.
    sampling_time : float
    omega : ndarray, shape (N,)
        Target frequencies (rad/s).
    asymptote : list of HighFrequencyAsymptote
        One per channel, row-major over (p, m); empty for ``aliasing=0``.
    from_data, interpolated, extrapolated : int
        Counts of plant values read from the data, interpolated in the data band
        and replaced by the asymptote beyond it.
    highest_frequency : float
        Highest alias frequency the sum asked for (rad/s).
    truncation_error, interpolation_error, extrapolation_error : ndarray, shape (N,)
        Estimated absolute errors per target frequency (largest channel): the
        outer half of the terms, the spline error, and the residual beyond the
        data band.
    feedthrough_error : ndarray, shape (N,)
        Effect of the uncertainty of the estimated ``P∞``, ``δP∞ |1 − z⁻¹|/2``.
    relative_error : ndarray, shape (N,)
        Their sum relative to ``|P_d⁻|``; NaN for ``aliasing=0``, whose
        band-limited assumption is not checked.
    """

    aliasing: int
    sampling_time: float
    omega: NDArray = field(repr=False)
    asymptote: list = field(repr=False)
    from_data: int
    interpolated: int
    extrapolated: int
    highest_frequency: float
    truncation_error: NDArray = field(repr=False)
    interpolation_error: NDArray = field(repr=False)
    extrapolation_error: NDArray = field(repr=False)
    feedthrough_error: NDArray = field(repr=False)
    relative_error: NDArray = field(repr=False)

    @property
    def max_relative_error(self) -> float:
        """Largest estimated relative error over the target grid."""
        return float(np.max(self.relative_error)) if self.relative_error.size else 0.0

    def to_dict(self) -> dict:
        """The report's scalar facts as plain data."""
        return {
            "aliasing": self.aliasing,
            "from_data": self.from_data,
            "interpolated": self.interpolated,
            "extrapolated": self.extrapolated,
            "highest_frequency": self.highest_frequency,
            "max_relative_error_estimate": self.max_relative_error,
            "feedthrough": [a.feedthrough for a in self.asymptote],
            "feedthrough_source": [a.feedthrough_source for a in self.asymptote],
            "relative_degree": [a.relative_degree for a in self.asymptote],
        }


# ------------------------------------------------------------------ the main sum
#: most alias terms on each side (10⁵: with the data band of a 10 kHz analyser and
#: T = 1 ms that is far beyond what the data cover; larger values only cost time)
MAX_TERMS = 100_000
#: most (frequency × term) pairs evaluated at once (bounds the memory of the sum)
CHUNK = 1_000_000
#: most (frequency × term) pairs in one sum (time: about 1 s per 10⁷)
MAX_WORK = 2 * 10**8
#: most (frequency × term) plant values kept from one sum of ``aliasing="auto"`` for the next
KEEP = 4 * CHUNK


class _Channel:
    """One channel of the data: values at any frequency, and its asymptote.

    The plant values of the alias terms evaluated for a block of target frequencies are
    kept (:meth:`block`), so that the larger sums of ``aliasing="auto"`` evaluate only
    the terms they add: the values are computed point by point, so the sum over the
    terms is the same, to the last bit, as when every term is evaluated afresh.
    """

    def __init__(self, data: FrequencyData, i: int, j: int, k_terms: int, t: float, d) -> None:
        h = data.response[i, j]
        self.values = _ChannelValues(data.omega, h)
        self.asym = None
        if k_terms:
            self.asym = fit_asymptote(
                data.omega, h, pole=np.pi / t, feedthrough=None if d is None else float(d[i, j])
            )
        self._kept: list[tuple] = []  # (start, stop, K, values, errors, exact, inside, G_a)
        self._new: list[tuple] = []

    def next_sum(self) -> None:
        """Keep the blocks of the sum just made (only), for the next, larger one."""
        self._kept, self._new = self._new, []

    def block(
        self, top: float, ws: float, rows: slice, w: NDArray, ks: NDArray, errors: bool
    ) -> tuple[NDArray, ...]:
        """``W``, the signed alias frequencies of `w` (rows `rows` of the target grid)
        for the terms `ks` (``−K, ..., K``), and at ``|W|``: the plant values (conjugated
        for ``W < 0``), their error estimates (zeros without `errors`), the exact data
        hits, the mask of the data band (up to `top`) and, with an asymptote, its values
        at ``jW``."""
        W = w[:, None] + ks[None, :] * ws  # signed alias frequencies (n, 2K+1)
        k = int(ks[-1])
        start, stop = rows.start, rows.start + w.size
        kept = [b for b in self._kept if b[0] <= start and stop <= b[1] and b[2] <= k]
        if kept and kept[0][2] == k:  # the same terms (the near terms of a larger sum)
            a = kept[0][0]
            parts = [o[start - a : stop - a] for o in kept[0][3:]]
        elif kept:
            a, _, k0, *old = kept[0]
            cut = k - k0  # the terms left of the kept ones
            fresh = self._evaluate(top, W[:, np.r_[0:cut, k + k0 + 1 : 2 * k + 1]], errors)
            parts = [
                np.concatenate([f[:, :cut], o[start - a : stop - a], f[:, cut:]], axis=1)
                for o, f in zip(old, fresh, strict=True)
            ]
        else:
            parts = self._evaluate(top, W, errors)
        if sum(b[3].size for b in self._new) + W.size <= KEEP:
            self._new.append((start, stop, k, *parts))
        return (W, *parts)

    def _evaluate(self, top: float, W: NDArray, errors: bool) -> list[NDArray]:
        absW = np.abs(W)
        inside = absW <= top * (1 + 1e-9)
        vals = np.zeros(W.shape, dtype=complex)
        err = np.zeros(W.shape)
        exact = np.zeros(W.shape, dtype=bool)
        v_in, e_in, exact[inside] = self.values(absW[inside], errors)
        vals[inside] = np.where(W[inside] >= 0, v_in, np.conj(v_in))
        err[inside] = e_in
        if self.asym is None:
            return [vals, err, exact, inside]
        return [vals, err, exact, inside, self.asym(1j * W)]


def _chunk_sum(
    ch: _Channel,
    data: FrequencyData,
    t: float,
    rows: slice,
    w: NDArray,
    ks: NDArray,
    k_terms: int,
    errors: bool = True,
) -> dict:
    """The sum over the terms `ks` at the frequencies `w` (rows `rows` of the grid), and
    its error estimates (the spline's only with `errors`)."""
    ws = 2 * np.pi / t
    W, vals, err, exact, inside, *asym_values = ch.block(data.omega[-1], ws, rows, w, ks, errors)
    z = np.exp(1j * w * t)
    # R(jω_k) = (1 − e^{−jω_kT})/(jω_kT) and e^{−jω_kT} = z⁻¹ for every k
    R = (1 - 1 / z)[:, None] / (1j * W * t)
    out = {"n_data": int(exact.sum()), "n_interp": int((inside & ~exact).sum())}
    out["n_out"] = int((~inside).sum())
    if k_terms == 0:
        out.update(value=vals[:, 0] * R[:, 0], interp=err[:, 0] * np.abs(R[:, 0]))
        return out
    asym = ch.asym
    terms = np.where(inside, vals - asym_values[0], 0.0) * R
    outer = np.abs(ks) > k_terms / 2
    tail = _tail(asym, data.omega[-1], t)
    out.update(
        value=terms.sum(axis=1) + asym.sampled(w, t),
        trunc=np.abs((terms * outer[None, :]).sum(axis=1)),
        interp=(err * np.abs(R)).sum(axis=1),
        extrap=np.where((~inside).sum(axis=1) > 0, tail, 0.0),
        ferr=asym.feedthrough_uncertainty * np.abs(1 - 1 / z) / 2,
    )
    return out


def _tail(asym: HighFrequencyAsymptote, w_top: float, t: float) -> float:
    """The extrapolation error estimate of a term beyond the data band: the residual at
    the top ~ ω^-(d+3), R ~ 1/ω."""
    return asym.top_residual * abs(holder(1j * w_top, t)) * w_top / (2 * np.pi / t)


def _channel_sum(
    ch: _Channel, data: FrequencyData, t: float, w: NDArray, k_terms: int, errors: bool
) -> tuple[NDArray, dict, tuple[int, int, int]]:
    """One channel's sum at `w`: the value, its error estimates (keys trunc, interp,
    extrap, ferr) and the counts (from data, interpolated, beyond the data).

    The terms ``|k| <= NEAR`` at every frequency, in chunks (:data:`CHUNK`); the far ones
    interpolated from Chebyshev nodes (:mod:`hlddc_opt._alias_far`) when that applies
    and meets its tolerance, else at every frequency as well."""
    ws = 2 * np.pi / t
    far = far_applies(w.size, k_terms) and not ch.values.alias_hits(w, ws, data.omega[-1])
    while True:
        k_near = NEAR if far else k_terms
        ks = np.arange(-k_near, k_near + 1)
        rows = max(1, CHUNK // ks.size)
        value = np.empty(w.size, dtype=complex)
        err = {key: np.zeros(w.size) for key in ("trunc", "interp", "extrap", "ferr")}
        counts = np.zeros(3, dtype=int)
        for start in range(0, w.size, rows):
            sl = slice(start, start + rows)
            part = _chunk_sum(ch, data, t, sl, w[sl], ks, k_terms, errors)
            value[sl] = part["value"]
            counts += (part["n_data"], part["n_interp"], part["n_out"])
            for key in err:
                if key in part:
                    err[key][sl] = part[key]
        if not far:
            return value, err, (int(counts[0]), int(counts[1]), int(counts[2]))
        rest = far_terms(ch, data.omega[-1], t, w, k_terms, np.abs(value), errors)
        if rest is None:  # not smooth enough: every term at every frequency
            far = False
            continue
        value = value + rest["sum"]
        err["trunc"] = np.abs(rest["outer"])
        err["interp"] = err["interp"] + rest["interp"] + rest["estimate"]
        beyond = w + k_terms * ws > data.omega[-1] * (1 + 1e-9)
        err["extrap"] = np.where(beyond, _tail(ch.asym, data.omega[-1], t), err["extrap"])
        n_in, n_out = rest["counts"]
        return value, err, (int(counts[0]), int(counts[1] + n_in), int(counts[2] + n_out))


def _alias_sum(
    data: FrequencyData,
    t: float,
    w: NDArray,
    k_terms: int,
    feedthrough: ArrayLike | None,
    channels: list[_Channel] | None = None,
    errors: bool = True,
) -> tuple[NDArray, AliasingReport]:
    """The aliasing sum with `k_terms` terms on each side, and its report.

    Evaluated in chunks of frequencies, so that memory stays bounded (about
    :data:`CHUNK` terms at a time) whatever the number of terms. `channels` (row-major
    over (p, m)) are those of the previous, smaller sum of ``aliasing="auto"``, whose
    plant values are reused; without `errors` the spline's error is not estimated (the
    report's ``interpolation_error`` is then zero).
    """
    p, m = data.shape
    d_given = None
    if feedthrough is not None:
        d_given = np.broadcast_to(np.asarray(feedthrough, dtype=float), (p, m))
    if channels is None:
        channels = [_Channel(data, i, j, k_terms, t, d_given) for i in range(p) for j in range(m)]
    out = np.empty((p, m, w.size), dtype=complex)
    err = {key: np.zeros(w.size) for key in ("trunc", "interp", "extrap", "ferr")}
    n_data = n_interp = n_extrap = 0
    asymptotes = []
    for i in range(p):
        for j in range(m):
            ch = channels[i * m + j]
            if ch.asym is not None:
                asymptotes.append(ch.asym)
            out[i, j], part, counts = _channel_sum(ch, data, t, w, k_terms, errors)
            n_data, n_interp, n_extrap = (
                a + b for a, b in zip((n_data, n_interp, n_extrap), counts, strict=True)
            )
            for key in err:
                err[key] = np.maximum(err[key], part[key])
            ch.next_sum()
    mag = np.max(np.abs(out), axis=(0, 1))
    if k_terms == 0:  # the note's band-limited formula: the aliasing error is not estimated
        err["trunc"] = np.full(w.size, np.nan)
    total = err["trunc"] + err["interp"] + err["extrap"] + err["ferr"]
    ws = 2 * np.pi / t
    report = AliasingReport(
        aliasing=k_terms,
        sampling_time=t,
        omega=w,
        asymptote=asymptotes,
        from_data=n_data,
        interpolated=n_interp,
        extrapolated=n_extrap,
        highest_frequency=float(max(abs(w[-1] + k_terms * ws), abs(w[0] - k_terms * ws))),
        truncation_error=err["trunc"],
        interpolation_error=err["interp"],
        extrapolation_error=err["extrap"],
        feedthrough_error=err["ferr"],
        relative_error=total / np.maximum(mag, np.finfo(float).tiny),
    )
    return out, report


def _check_work(k_terms: int, n: int, name: str = "aliasing") -> None:
    """Refuse sums too large to be computed in reasonable time, before computing them."""
    if k_terms > MAX_TERMS:
        raise ValueError(
            f"`{name}` = {k_terms} alias terms on each side is above the limit of {MAX_TERMS}: "
            "the sum converges long before (use 'auto', which stops when it has)."
        )
    work = n * (2 * k_terms + 1)
    if work > MAX_WORK:
        raise ValueError(
            f"`{name}` = {k_terms} terms on {n} frequencies is {work:.3g} plant evaluations, "
            f"above the limit of {MAX_WORK:.0e}: use fewer target frequencies (`grid`/`omega`) "
            "or fewer terms."
        )


def check_feedthrough(feedthrough: object, shape: tuple[int, int]) -> NDArray | None:
    """A known plant feedthrough ``P∞``: None, a real number, or a real (p, m) array.

    Parameters
    ----------
    feedthrough : float or array_like or None
        The value given.
    shape : tuple of int
        ``(p, m)`` of the plant.

    Returns
    -------
    ndarray of shape (p, m) or None
    """
    if feedthrough is None:
        return None
    try:
        d = np.asarray(feedthrough, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(
            "`feedthrough` must be a real number, P∞ = P(j∞) (or a (p, m) array of them), "
            f"got {feedthrough!r}."
        ) from None
    try:
        d = np.broadcast_to(d, shape)
    except ValueError:
        raise ValueError(
            f"`feedthrough` must be a scalar or have shape {shape}, got {np.shape(d)}."
        ) from None
    if not np.all(np.isfinite(d)):
        raise ValueError(f"`feedthrough` must be finite, got {feedthrough!r}.")
    return d


#: ``aliasing="auto"`` on data of relative noise ``σ`` stops when the truncation error is
#: below this fraction of ``σ`` at every frequency (:func:`sampled_plant`'s `noise`)
NOISE_FRACTION = 1e-3


def _check_noise(noise: object) -> float:
    try:
        value = float(noise)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TypeError(
            f"`noise` must be a relative noise level (a number >= 0), got {noise!r}."
        ) from None
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(f"`noise` must be a finite number >= 0, got {noise!r}.")
    return value


def resolve_aliasing(aliasing: int | str, data: FrequencyData, sampling_time: float) -> int:
    """``"auto"``: every term the data band covers (at least 1); else a checked integer."""
    if isinstance(aliasing, str):
        if aliasing != "auto":
            raise ValueError(
                f"`aliasing` must be a non-negative integer or 'auto', got {aliasing!r}."
            )
        ws = 2 * np.pi / sampling_time
        return max(1, int(np.floor((data.omega[-1] - np.pi / sampling_time) / ws)))
    return _check_terms(aliasing, "aliasing")


def sampled_plant(
    data: FrequencyData,
    sampling_time: float,
    aliasing: int | str = "auto",
    omega: ArrayLike | None = None,
    *,
    feedthrough: ArrayLike | None = None,
    rtol: float = 1e-9,
    noise: float = 0.0,
    full_output: bool = False,
) -> FrequencyData | tuple[FrequencyData, AliasingReport]:
    """Discrete plant ``P_d⁻(e^{jωT})`` from continuous frequency data.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data ``P(jω)``; the alias terms ``ω + k 2π/T`` are read
        from them, so they should reach well beyond the Nyquist frequency.
    sampling_time : float
        Sampling period T (s).
    aliasing : int or "auto", optional
        Number K of alias terms on each side, ``|k| <= K``. ``0`` is the note's
        formula (equation kdjwinterp): ``P(jω) R(jω)``, no P∞ handling. ``"auto"``
        (default) adds terms (16, 64, 256, ...) until the outer half of them
        contributes less than `rtol` relative, within the data band.
    omega : array_like, optional
        Frequencies (rad/s) of the result, ``0 < ω < π/T``; default: the data's
        frequencies below Nyquist.
    feedthrough : float or array_like (p, m), optional
        ``P∞`` if known; default: estimated from the data (zero when the top of the
        data decays like a strictly proper plant).
    rtol : float, optional
        Target relative truncation error of ``aliasing="auto"`` (default 1e-9).
    noise : float, optional
        Relative noise level of the data (an RMS ``σ(P)/|P|``; default 0, exact data).
        ``aliasing="auto"`` also stops when the estimated truncation error is below
        :data:`NOISE_FRACTION` of it, relative, at every frequency: terms summed beyond
        that change the result by far less than the data's own noise.
    full_output : bool, optional
        Also return the :class:`AliasingReport`.

    Returns
    -------
    FrequencyData
        Discrete data with ``sampling_time = T``.
    AliasingReport
        Only with ``full_output=True``.

    Warns
    -----
    AliasingWarning
        When alias terms beyond the highest data frequency were needed.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> P, T = ct.tf([1], [1, 1]), 0.5
    >>> w = np.linspace(0.5, 5.0, 10)
    >>> data = ho.FrequencyData.from_model(P, ho.alias_grid(w, T, 40))
    >>> Pd = ho.sampled_plant(data, T, aliasing=40, omega=w)
    >>> exact = ct.c2d(P, T, "zoh")(np.exp(1j * w * T))
    >>> bool(np.max(np.abs(Pd.siso - exact) / np.abs(exact)) < 1e-4)
    True
    """
    result, report = _sampled(
        data, sampling_time, aliasing, omega, feedthrough, rtol, stacklevel=3, noise=noise
    )
    return (result, report) if full_output else result


def _sampled(
    data: FrequencyData,
    sampling_time: float,
    aliasing: int | str,
    omega: ArrayLike | None,
    feedthrough: ArrayLike | None,
    rtol: float,
    errors: bool = True,
    stacklevel: int = 2,
    max_terms: int | None = None,
    noise: float = 0.0,
) -> tuple[FrequencyData, AliasingReport]:
    """:func:`sampled_plant` with its report; without `errors` the spline's error is not
    estimated (:func:`hlddc_opt.loop_plant`, which does not report it); `max_terms`
    replaces the most terms of ``"auto"`` (the data band's)."""
    noise = _check_noise(noise)
    data = as_frequency_data(data, "data", continuous=True)
    feedthrough = check_feedthrough(feedthrough, data.shape)
    t = check_sampling_time(sampling_time)
    k_terms = resolve_aliasing(aliasing, data, t)
    if max_terms is not None and isinstance(aliasing, str):
        k_terms = max(1, int(max_terms))
    nyq = np.pi / t
    if omega is None:
        w = data.omega[data.omega < nyq]
        if w.size == 0:
            raise ValueError(
                f"`data` has no frequency below the Nyquist frequency {nyq:.6g} rad/s; "
                "give `omega`."
            )
    else:
        w = _check_omega(omega)
        if w[-1] >= nyq:
            raise ValueError(
                f"`omega` must lie below the Nyquist frequency π/T = {nyq:.6g} rad/s; "
                f"got max {w[-1]:.6g} rad/s."
            )
    if w[0] < data.omega[0] * (1 - 1e-9):
        raise ValueError(
            f"`omega` starts at {w[0]:.6g} rad/s, below the lowest data frequency "
            f"{data.omega[0]:.6g} rad/s: the plant is not known there."
        )
    if isinstance(aliasing, str):
        # "auto": add terms (16, 64, 256, ...) until the outer half of them
        # contributes < rtol relative, or the data band is exhausted
        # (within the limits of time: the sum has long converged by then)
        k_max = max(1, min(k_terms, MAX_TERMS, (MAX_WORK // max(w.size, 1) - 1) // 2))
        k_terms = min(16, k_max)
        p, m = data.shape
        d = None if feedthrough is None else np.broadcast_to(feedthrough, (p, m))
        channels = [_Channel(data, i, j, k_terms, t, d) for i in range(p) for j in range(m)]
        while True:
            out, report = _alias_sum(data, t, w, k_terms, feedthrough, channels, errors)
            rel_trunc = np.max(report.truncation_error / np.max(np.abs(out), axis=(0, 1)))
            # exact data: rtol; noisy data: a fraction of their noise is enough
            if rel_trunc < max(rtol, NOISE_FRACTION * noise) or k_terms >= k_max:
                break
            k_terms = min(4 * k_terms, k_max)
    else:
        _check_work(k_terms, w.size)
        out, report = _alias_sum(data, t, w, k_terms, feedthrough, errors=errors)
    n_extrap = report.extrapolated
    if n_extrap:
        warnings.warn(
            f"aliasing={report.aliasing} needs the plant up to {report.highest_frequency:.4g} "
            "rad/s but the data stop "
            f"at {data.omega[-1]:.4g} rad/s; {n_extrap} terms were taken from the fitted "
            "high-frequency asymptote (estimated relative error "
            f"{report.max_relative_error:.2g}). "
            "Measure on alias_grid(...) or lower `aliasing`.",
            AliasingWarning,
            stacklevel=stacklevel,
        )
    return FrequencyData(w, out, t), report
