"""Excitation signals: multisines on the DFT grid, chirps, the crest factor.

:func:`multisine` (log-spaced lines on the DFT grid of one period, random or
Schroeder phases, crest-factor clipping, folds at T, orthogonal multisines for
several inputs) and :func:`chirp`, each an :class:`Excitation`; :func:`fold_lines`
and :func:`crest_factor`; and the argument checks the plans share. Described in
:mod:`hlddc_opt.excitation`, which re-exports every public name.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import scipy.signal as sps
from numpy.typing import ArrayLike, NDArray

from .._json import jsonable
from ..data import check_sampling_time

__all__ = ["Excitation", "chirp", "crest_factor", "fold_lines", "multisine"]


# ====================================================================== checks
def _check_int(value: object, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"`{name}` must be an integer >= {minimum}, got {value!r}.")
    if value < minimum:
        raise ValueError(f"`{name}` must be an integer >= {minimum}, got {value}.")
    return int(value)


def _check_positive(value: object, name: str, unit: str = "") -> float:
    if isinstance(value, bool):
        raise TypeError(f"`{name}` must be a positive number{unit}, got {value!r}.")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TypeError(f"`{name}` must be a positive number{unit}, got {value!r}.") from None
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"`{name}` must be a positive finite number{unit}, got {value!r}.")
    return v


def _check_band(band: object, name: str = "band") -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in band)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise TypeError(
            f"`{name}` must be a pair (low, high) of frequencies in rad/s, got {band!r}."
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or not 0 < lo < hi:
        raise ValueError(f"`{name}` must satisfy 0 < low < high (rad/s), got {band!r}.")
    return lo, hi


def _rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or (isinstance(seed, int | np.integer) and not isinstance(seed, bool)):
        return np.random.default_rng(seed)
    raise TypeError(f"`seed` must be an int, a numpy Generator or None, got {seed!r}.")


def crest_factor(signal: ArrayLike) -> float:
    """Crest (peak) factor ``max|u| / rms(u)`` of a signal.

    Parameters
    ----------
    signal : array_like
        Samples (any shape: the peak and the RMS are over all of them).

    Returns
    -------
    float
        ``√2`` for a sine sampled at its peaks, about 3–4 for a multisine with
        many random-phase lines, 1 for a square wave.

    Examples
    --------
    >>> import numpy as np
    >>> from hlddc_opt.excitation import crest_factor
    >>> round(crest_factor(np.sin(2 * np.pi * np.arange(8) / 8)), 6)
    1.414214
    """
    x = np.asarray(signal, dtype=float)
    rms = float(np.sqrt(np.mean(x**2))) if x.size else 0.0
    if rms == 0:
        raise ValueError("`signal` is identically zero: its crest factor is undefined.")
    return float(np.max(np.abs(x)) / rms)


# ================================================================ the signals
@dataclass(frozen=True, eq=False)
class Excitation:
    """An excitation signal, sampled at the experiment's period, and what it excites.

    Attributes
    ----------
    kind : str
        ``"multisine"`` (periodic) or ``"chirp"`` (arbitrary).
    signal : ndarray
        The samples to apply through the zero-order hold, ``u_k`` held on
        ``[k Ts, (k+1) Ts)``: shape (n,) for one input; for ``inputs = m > 1``,
        shape (m, n, m): experiment, sample, input (one experiment per input).
    sampling_time : float
        The experiment's period Ts (s).
    period_samples : int or None
        Samples L of one period (None for a chirp).
    periods : int
        Periods in `signal` (1 for a chirp), the first ones to be dropped as the
        plant's transient by the estimator.
    lines : ndarray of int, shape (F,)
        Excited DFT bins of one period, ``ω_k = 2π k / (L Ts)``, increasing (empty
        for a chirp).
    omega : ndarray, shape (F,)
        The excited frequencies (rad/s) (empty for a chirp).
    band : tuple of float
        The band asked for (rad/s).
    rms : float
        RMS value of each input's signal.
    crest_factor : float
        Largest crest factor ``max|u|/rms(u)`` over the inputs and experiments.
    phases : ndarray, shape (inputs, F)
        Phases (rad) of each input's lines in the first experiment (empty for a chirp).
    inputs : int
        Number of inputs m.
    fold : int or None
        With ``fold = N``, the lines hold every alias ``ω + 2πk/T`` (``T = N Ts``)
        of each line below ``π/T``: the data of
        :func:`hlddc_opt.discrete_plant_from_fast`.
    """

    kind: str
    signal: NDArray = field(repr=False)
    sampling_time: float
    period_samples: int | None
    periods: int
    lines: NDArray = field(repr=False)
    omega: NDArray = field(repr=False)
    band: tuple[float, float]
    rms: float
    crest_factor: float
    phases: NDArray = field(repr=False)
    inputs: int = 1
    fold: int | None = None

    @property
    def samples(self) -> int:
        """Samples per experiment, n."""
        return int(self.signal.shape[-2] if self.inputs > 1 else self.signal.shape[0])

    @property
    def duration(self) -> float:
        """Length of one experiment, ``n Ts`` (s)."""
        return self.samples * self.sampling_time

    @property
    def experiments(self) -> int:
        """Number of experiments (one per input for several inputs)."""
        return self.inputs if self.inputs > 1 else 1

    @property
    def time(self) -> NDArray[np.float64]:
        """Sample instants ``k Ts`` (s), shape (n,)."""
        return np.arange(self.samples) * self.sampling_time

    def to_dict(self) -> dict:
        """The signal's description as plain data (not its samples)."""
        return jsonable({
            "kind": self.kind,
            "sampling_time": self.sampling_time,
            "samples": self.samples,
            "period_samples": self.period_samples,
            "periods": self.periods,
            "experiments": self.experiments,
            "inputs": self.inputs,
            "lines": self.lines.size,
            "omega_range": [float(self.omega[0]), float(self.omega[-1])]
            if self.omega.size
            else None,
            "band": list(self.band),
            "rms": self.rms,
            "crest_factor": self.crest_factor,
            "duration": self.duration,
            "fold": self.fold,
        })  # fmt: skip


def fold_lines(lines: ArrayLike, period_samples: int, fold: int) -> NDArray[np.int64]:
    """Complete DFT bins with all their aliases at the period ``T = fold·Ts``.

    A line at ``ω`` below ``π/T`` has, at the fast rate ``Ts = T/N``, the aliases
    ``ω + 2πk/T`` and ``2πk/T − ω``; :func:`hlddc_opt.discrete_plant_from_fast` needs
    the fast data on all of them below ``π/Ts``. In bins of a period of L samples
    (L a multiple of N, ``M = L/N``): every bin of ``(0, L/2)`` whose distance to
    the nearest multiple of M is a base bin.

    Parameters
    ----------
    lines : array_like of int
        Bins (any, they are folded first onto ``(0, M/2)``; bins on a multiple of
        ``M/2`` alias onto DC or ``π/T`` and are dropped).
    period_samples : int
        L, a multiple of `fold`.
    fold : int
        N >= 1.

    Returns
    -------
    ndarray of int
        The bins, sorted.

    Examples
    --------
    >>> from hlddc_opt.excitation import fold_lines
    >>> fold_lines([1, 2], 16, 2).tolist()  # M = 8: 1, 2 and their images 6, 7
    [1, 2, 6, 7]
    """
    n = _check_int(period_samples, "period_samples", 2)
    f = _check_int(fold, "fold", 1)
    if n % f:
        raise ValueError(f"`period_samples` = {n} must be a multiple of `fold` = {f}.")
    m = n // f
    b = np.asarray(lines, dtype=np.int64) % m
    base = np.unique(np.minimum(b, m - b))
    base = base[(base > 0) & (2 * base != m)]
    if base.size == 0:
        raise ValueError("`lines` holds no bin strictly between DC and π/T once folded.")
    allb = np.arange(1, (n + 1) // 2)
    r = allb % m
    return allb[np.isin(np.minimum(r, m - r), base)]


def _log_bins(lo_bin: float, hi_bin: float, count: int) -> NDArray[np.int64]:
    """Up to `count` distinct integer bins, log-spaced from the bin nearest `lo_bin` to the
    one nearest `hi_bin`."""
    lo, hi = max(1, round(lo_bin)), round(hi_bin)
    if hi < lo:
        return np.zeros(0, dtype=np.int64)
    if count == 1:
        return np.array([lo], dtype=np.int64)
    target = np.geomspace(lo, hi, count)
    out = np.unique(np.clip(np.round(target).astype(np.int64), lo, hi))
    return out


def _schroeder_phases(lines: NDArray, power: NDArray) -> NDArray:
    """Schroeder's phases generalised to any increasing set of bins and powers.

    The group delay sweeps the period once, each line getting the share of it of its
    power ``p_l`` (fractions of the total): ``φ_i = φ_{i−1} − 2π (k_i − k_{i−1})
    Σ_{l<i} p_l``; for the consecutive bins ``k_i = i`` of equal power this is
    Schroeder's ``−π i (i − 1)/F``.
    """
    before = np.concatenate([[0.0], np.cumsum(power)[:-1]])
    steps = np.diff(lines, prepend=lines[0]) * before
    return -2 * np.pi * np.cumsum(steps)


def _period(amplitude: float | NDArray, lines: NDArray, phases: NDArray, n: int) -> NDArray:
    """One period of ``Σ A cos(2π k t/L + φ_k)`` from its spectrum (exact on the grid)."""
    spec = np.zeros(n // 2 + 1, dtype=complex)
    spec[lines] = amplitude * n / 2 * np.exp(1j * phases)
    return np.fft.irfft(spec, n)


def _clip_phases(amplitude: NDArray, lines: NDArray, phases: NDArray, n: int, iters: int):
    """Van der Ouderaa et al.'s time-frequency swapping: clip, keep the phases, repeat.

    The amplitude spectrum is restored exactly after each clip, so every iterate is a
    multisine on the same lines; the one with the lowest crest factor is kept.
    """
    best, best_cf = phases, crest_factor(_period(amplitude, lines, phases, n))
    ph = phases
    for it in range(iters):
        x = _period(amplitude, lines, ph, n)
        peak = np.max(np.abs(x))
        level = peak * (0.9 if it < iters // 2 else 0.95)
        ph = np.angle(np.fft.rfft(np.clip(x, -level, level))[lines])
        cf = crest_factor(_period(amplitude, lines, ph, n))
        if cf < best_cf:
            best, best_cf = ph, cf
    return best


def multisine(
    sampling_time: float,
    band: tuple[float, float],
    *,
    period_samples: int | None = None,
    lines: int | ArrayLike = 100,
    periods: int = 5,
    rms: float = 1.0,
    amplitudes: ArrayLike | Callable[[NDArray], ArrayLike] | None = None,
    phases: Literal["random", "schroeder"] = "random",
    crest_iterations: int = 0,
    fold: int | None = None,
    inputs: int = 1,
    seed: int | np.random.Generator | None = None,
) -> Excitation:
    """A periodic multisine on the DFT grid of one period (Pintelon & Schoukens, ch. 2, 5).

    ``u(t) = Σ_k A cos(2π k t/(L Ts) + φ_k)`` sampled at ``t = n Ts``: every
    excited line is a DFT bin k of one period of L samples, so each period holds an
    integer number of cycles of every line and, once the plant's transient has
    decayed, the DFT of a period of input and output is exact at the lines, with
    no leakage. By default all lines have the same amplitude ``A = rms·√(2/F)``.

    Parameters
    ----------
    sampling_time : float
        The experiment's sampling period Ts (s): the hold's period.
    band : (float, float)
        Lowest and highest frequency to excite (rad/s), below ``π/Ts``.
    period_samples : int, optional
        L. Default: the smallest L whose first bin ``2π/(L Ts)`` is at or below
        ``band[0]`` (a multiple of `fold` when given).
    lines : int or array_like of int, optional
        Number of lines, log-spaced over the band on the DFT grid, from the bin
        nearest ``band[0]`` to the one nearest ``band[1]`` (default 100; fewer when
        the grid is coarser than the log spacing at the bottom of the band: the bins
        are not repeated); or the DFT bins themselves.
    periods : int, optional
        Periods of the signal (default 5: the estimator drops the first as the
        transient and averages the other 4).
    rms : float, optional
        RMS value of each input (default 1).
    amplitudes : array_like or callable, optional
        Relative amplitudes of the lines (shaped spectra), one per line (after
        `fold`) or a function of the line frequencies ω (rad/s); scaled so that the
        RMS is `rms`. A plant that rolls off steeply is best measured with
        amplitudes that rise with ω where its response falls (Pintelon & Schoukens,
        ch. 5: the output's signal-to-noise ratio is then more even); default: flat.
    phases : {"random", "schroeder"}, optional
        Independent uniform phases (default), or Schroeder's (generalised to the
        bins chosen: a low crest factor without iterations).
    crest_iterations : int, optional
        Clipping iterations to lower the crest factor (Van der Ouderaa et al.,
        1988): each clips the period at 90–95 % of its peak and keeps the phases
        of the result; the amplitudes stay exact; the best iterate is kept
        (default 0: none).
    fold : int, optional
        N: add every alias ``ω + 2πk/T`` (``T = N Ts``) of the lines
        (:func:`fold_lines`), the data the exact discrete plant at T needs
        (:func:`hlddc_opt.discrete_plant_from_fast`).
    inputs : int, optional
        m >= 1. For m > 1, m experiments of orthogonal multisines (Dobrowiecki et
        al., 2006): in experiment e, input j has the phases ``φ_{j,k} + 2π j e/m``,
        so that the m × m matrix of input spectra at every line is a diagonal
        matrix times the DFT matrix, whose condition number is 1.
    seed : int or numpy.random.Generator, optional
        For the random phases.

    Returns
    -------
    Excitation
        ``signal`` of shape (periods·L,) for one input, (m, periods·L, m) for m.

    Raises
    ------
    ValueError
        A band above ``π/Ts``, no DFT bin in the band, a bad count.

    Examples
    --------
    >>> import numpy as np, hlddc_opt as ho
    >>> ex = ho.multisine(0.01, (1.0, 100.0), lines=20, periods=2, seed=0)
    >>> ex.period_samples, ex.signal.shape  # a period of 6.29 s: its first bin is 0.999 rad/s
    (629, (1258,))
    >>> ex.lines[:6].tolist(), ex.lines.size  # 20 asked; the grid is coarser at the bottom
    ([1, 2, 3, 4, 5, 7], 17)
    >>> spec = np.fft.rfft(ex.signal[: ex.period_samples])  # one period: the lines only
    >>> others = np.delete(np.abs(spec), ex.lines)
    >>> bool(others.max() < 1e-10 * np.abs(spec).max())
    True
    """
    ts = check_sampling_time(sampling_time)
    lo, hi = _check_band(band)
    nyq = np.pi / ts
    if hi >= nyq:
        raise ValueError(
            f"`band` reaches {hi:.6g} rad/s, not below the experiment's Nyquist frequency "
            f"π/Ts = {nyq:.6g} rad/s: sample faster or lower the band."
        )
    n_fold = None if fold is None else _check_int(fold, "fold", 1)
    if period_samples is None:
        n = math.ceil(2 * np.pi / (lo * ts) * (1 - 1e-12))
        if n_fold is not None:
            n = n_fold * math.ceil(n / n_fold)
        n = max(n, 4)
    else:
        n = _check_int(period_samples, "period_samples", 4)
    m = _check_int(inputs, "inputs", 1)
    p_count = _check_int(periods, "periods", 1)
    value = _check_positive(rms, "rms")
    iters = _check_int(crest_iterations, "crest_iterations", 0)
    if phases not in ("random", "schroeder"):
        raise ValueError(f"`phases` must be 'random' or 'schroeder', got {phases!r}.")
    dw = 2 * np.pi / (n * ts)
    if isinstance(lines, int | np.integer) and not isinstance(lines, bool):
        count = _check_int(lines, "lines", 1)
        bins = _log_bins(lo / dw, min(hi / dw, (n - 1) // 2), count)  # nearest bins
        if bins.size == 0:
            raise ValueError(
                f"`band` ({lo:.6g}, {hi:.6g}) rad/s holds no DFT bin of a period of {n} "
                f"samples (spacing {dw:.6g} rad/s): lengthen the period."
            )
    else:
        bins = np.asarray(lines)
        if bins.ndim != 1 or bins.size == 0 or bins.dtype.kind not in "iu":
            raise TypeError("`lines` must be a count or a 1-D array of integer DFT bins.")
        bins = np.unique(bins.astype(np.int64))
        if bins[0] < 1 or 2 * bins[-1] >= n:
            raise ValueError(
                f"`lines` must be DFT bins strictly between 0 and L/2 = {n / 2:g}, got "
                f"{bins[0]}..{bins[-1]}."
            )
    if n_fold is not None:
        bins = fold_lines(bins, n, n_fold)
    if amplitudes is None:
        shape = np.ones(bins.size)
    else:
        raw = amplitudes(bins * dw) if callable(amplitudes) else amplitudes
        try:
            shape = np.asarray(raw, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise TypeError("`amplitudes` must be real numbers, one per line.") from None
        if shape.size != bins.size:
            raise ValueError(
                f"`amplitudes` must give one value per line ({bins.size}), got {shape.size}."
            )
        if not np.all(np.isfinite(shape)) or np.any(shape <= 0):
            raise ValueError("`amplitudes` must be positive and finite.")
    amplitude = value * np.sqrt(2.0) * shape / np.sqrt(np.sum(shape**2))
    rng = _rng(seed)
    base = np.empty((m, bins.size))
    for j in range(m):
        if phases == "random":
            ph = rng.uniform(0, 2 * np.pi, bins.size)
        else:
            power = shape**2 / np.sum(shape**2)
            ph = _schroeder_phases(bins, power) + 2 * np.pi * j / (m * bins.size) * np.arange(
                bins.size
            )
        if iters:
            ph = _clip_phases(amplitude, bins, ph, n, iters)
        base[j] = ph
    if m == 1:
        one = _period(amplitude, bins, base[0], n)
        signal = np.tile(one, p_count)
        cf = crest_factor(one)
    else:
        signal = np.empty((m, n * p_count, m))
        cfs = []
        for e in range(m):
            for j in range(m):
                one = _period(amplitude, bins, base[j] + 2 * np.pi * j * e / m, n)
                signal[e, :, j] = np.tile(one, p_count)
                cfs.append(crest_factor(one))
        cf = max(cfs)
    signal.setflags(write=False)
    return Excitation(
        kind="multisine",
        signal=signal,
        sampling_time=ts,
        period_samples=n,
        periods=p_count,
        lines=bins,
        omega=bins * dw,
        band=(lo, hi),
        rms=value,
        crest_factor=cf,
        phases=base,
        inputs=m,
        fold=n_fold,
    )


def chirp(
    sampling_time: float,
    band: tuple[float, float],
    samples: int,
    *,
    rms: float = 1.0,
    method: Literal["logarithmic", "linear"] = "logarithmic",
) -> Excitation:
    """A swept sine over the band, once over the samples (an arbitrary excitation).

    For Welch's estimate (``estimate_frequency_data(..., periods=None)``): the
    sweep is not periodic on the record, so the estimate carries leakage and
    transient errors that the periodic route avoids; it is here to compare with,
    and for plants that only tolerate sweeps.

    Parameters
    ----------
    sampling_time : float
        The experiment's period Ts (s).
    band : (float, float)
        Start and end frequency (rad/s), below ``π/Ts``.
    samples : int
        Length n of the signal.
    rms : float, optional
        RMS value of the signal (default 1).
    method : {"logarithmic", "linear"}, optional
        The sweep law (:func:`scipy.signal.chirp`); logarithmic (default) spends
        equal time per decade.

    Returns
    -------
    Excitation
        ``kind="chirp"``, ``signal`` of shape (n,), no lines.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> c = ho.chirp(0.01, (1.0, 100.0), 4000, rms=2.0)
    >>> c.signal.shape, round(float((c.signal**2).mean() ** 0.5), 12)
    ((4000,), 2.0)
    """
    ts = check_sampling_time(sampling_time)
    lo, hi = _check_band(band)
    if hi >= np.pi / ts:
        raise ValueError(
            f"`band` reaches {hi:.6g} rad/s, not below the experiment's Nyquist frequency "
            f"π/Ts = {np.pi / ts:.6g} rad/s."
        )
    n = _check_int(samples, "samples", 16)
    value = _check_positive(rms, "rms")
    if method not in ("logarithmic", "linear"):
        raise ValueError(f"`method` must be 'logarithmic' or 'linear', got {method!r}.")
    t = np.arange(n) * ts
    x = sps.chirp(t, lo / (2 * np.pi), t[-1], hi / (2 * np.pi), method=method, phi=-90)
    x = x * (value / np.sqrt(np.mean(x**2)))
    x.setflags(write=False)
    return Excitation(
        kind="chirp",
        signal=x,
        sampling_time=ts,
        period_samples=None,
        periods=1,
        lines=np.zeros(0, dtype=np.int64),
        omega=np.zeros(0),
        band=(lo, hi),
        rms=value,
        crest_factor=crest_factor(x),
        phases=np.zeros((1, 0)),
    )
