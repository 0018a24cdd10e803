"""Excitation signals and experiment plans for a design at a sampling period T.

An experiment for the toolbox has a job the textbooks' experiments do not: its data
feed a sampled-data design at a given controller period T, whose exact target and
tracking objective need the plant well beyond the controller's Nyquist frequency
π/T (:data:`hlddc_opt.defaults.TRACKING_COVERAGE` times it, at least), with a noise
level per frequency. This module gives

* :func:`multisine`: a periodic sum of sines on the DFT grid of one period (the
  excited lines are DFT bins, so that a period holds an integer number of cycles of
  every line and the estimate is leakage-free), log-spaced lines, random or
  Schroeder phases, the crest factor reported and optionally lowered by clipping
  iterations; several inputs as orthogonal multisines over as many experiments;
* :func:`chirp`: a swept sine (an arbitrary, non-periodic excitation, for Welch's
  estimate);
* :func:`experiment_plan`: what an experiment for a design at T needs (the
  experiment's period Ts = T/N, the band, the period length, the number of
  periods, the duration) and why, as an :class:`ExperimentPlan`;
* :func:`simulate_zoh`: the exact samples of a continuous plant driven through a
  zero-order hold at Ts (delays included, also fractional ones), to try a plan
  before running it.

The estimator that reads such experiments is :func:`hlddc_opt.estimate_frequency_data`.

References
----------
R. Pintelon and J. Schoukens, *System Identification: A Frequency Domain Approach*,
2nd ed., Wiley-IEEE Press, 2012, ch. 2 and 5 (periodic excitations, multisines, the
crest factor). M. R. Schroeder, "Synthesis of low-peak-factor signals and binary
sequences with low autocorrelation", IEEE Trans. Inf. Theory 16(1), 1970.
E. Van der Ouderaa, J. Schoukens and J. Renneboog, "Peak factor minimization using a
time-frequency domain swapping algorithm", IEEE Trans. Instrum. Meas. 37(1), 1988.
T. Dobrowiecki, J. Schoukens and P. Guillaume, "Optimized excitation signals for
MIMO frequency response function measurements", IEEE Trans. Instrum. Meas. 55(6),
2006 (orthogonal multisines).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import control as ct
import numpy as np
import scipy.signal as sps
from numpy.typing import ArrayLike, NDArray

from ._json import jsonable
from ._models import check_continuous_model, ss_matrices
from .data import check_sampling_time
from .defaults import TRACKING_COVERAGE
from .realization import conditioned_realization
from .sampling import zoh_matrices

__all__ = [
    "DEFAULT_COVERAGE",
    "Excitation",
    "ExperimentPlan",
    "chirp",
    "crest_factor",
    "experiment_plan",
    "fold_lines",
    "multisine",
    "simulate_zoh",
]

#: the band an experiment plan excites by default, in multiples of π/T: above
#: ``TRACKING_COVERAGE`` (3), where ``design`` takes the tracking objective, with a
#: margin (the tracking error predicted from data to 5× Nyquist is 0.9 % accurate on
#: the DC motor, DESIGN.md §7)
DEFAULT_COVERAGE = 5.0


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


# ==================================================================== the plan
def _alias_error(x: float, degree: int, terms: int = 2000) -> float:
    """Relative alias error of the hold correction for a plant ``~ s^{-d}``.

    ``|Σ_{k≠0} (x/(x + k))^{d+1}|`` with ``x = ω Ts/(2π)``: the alias terms
    ``P(jω_k) R(jω_k)`` relative to ``P(jω) R(jω)`` for ``P = c s^{-d}``.
    """
    k = np.arange(1, terms + 1)
    q = degree + 1
    return float(abs(np.sum((x / (x + k)) ** q + (x / (x - k)) ** q)))


@dataclass(frozen=True, eq=False)
class ExperimentPlan:
    """What an experiment for a design at T needs, and why.

    Attributes
    ----------
    sampling_time : float
        The controller's period T (s).
    experiment_sampling_time : float
        The experiment's period ``Ts = T/N`` (s): the hold and the sampler of the
        experiment.
    oversampling : int
        N.
    band : tuple of float
        Lowest and highest excited frequency (rad/s).
    coverage : float
        ``band[1]/(π/T)``: how far beyond the controller's Nyquist frequency the data
        reach.
    period_samples : int
        L, samples of one period (a multiple of N).
    period : float
        ``L Ts`` (s).
    resolution : float
        Spacing of the DFT grid, ``2π/(L Ts)`` (rad/s).
    lines : int
        Lines asked for, log-spaced over the band.
    periods : int
        Periods per experiment, transient ones included.
    transient_periods : int
        Periods the estimator drops (the plant's transient).
    experiments : int
        1, or one per input for several inputs.
    duration : float
        Total length of the experiments (s).
    rms : float
        RMS value of each input.
    fold : bool
        True: the lines also hold every alias at T (``multisine(fold=N)``), for the
        exact discrete plant at T (:func:`hlddc_opt.discrete_plant_from_fast`).
    alias_error : dict
        The hold correction's relative alias error at the top of the band, for a
        plant of relative degree 1 and 2 (``{"1": e1, "2": e2}``).
    reasons : tuple of str
        Each choice, in words.
    """

    sampling_time: float
    experiment_sampling_time: float
    oversampling: int
    band: tuple[float, float]
    coverage: float
    period_samples: int
    period: float
    resolution: float
    lines: int
    periods: int
    transient_periods: int
    experiments: int
    duration: float
    rms: float
    fold: bool
    alias_error: dict
    reasons: tuple[str, ...]

    @property
    def averaged_periods(self) -> int:
        """Periods the estimate averages (``periods − transient_periods``)."""
        return self.periods - self.transient_periods

    def multisine(
        self,
        *,
        phases: Literal["random", "schroeder"] = "random",
        crest_iterations: int = 0,
        seed: int | np.random.Generator | None = None,
    ) -> Excitation:
        """The plan's multisine (:func:`multisine` with the plan's numbers).

        Parameters
        ----------
        phases : {"random", "schroeder"}, optional
        crest_iterations : int, optional
        seed : int or numpy.random.Generator, optional

        Returns
        -------
        Excitation
        """
        return multisine(
            self.experiment_sampling_time,
            self.band,
            period_samples=self.period_samples,
            lines=self.lines,
            periods=self.periods,
            rms=self.rms,
            phases=phases,
            crest_iterations=crest_iterations,
            fold=self.oversampling if self.fold else None,
            inputs=self.experiments,
            seed=seed,
        )

    def to_dict(self) -> dict:
        """The plan as plain data."""
        return jsonable({
            "sampling_time": self.sampling_time,
            "experiment_sampling_time": self.experiment_sampling_time,
            "oversampling": self.oversampling,
            "band": list(self.band),
            "coverage": self.coverage,
            "period_samples": self.period_samples,
            "period": self.period,
            "resolution": self.resolution,
            "lines": self.lines,
            "periods": self.periods,
            "transient_periods": self.transient_periods,
            "experiments": self.experiments,
            "duration": self.duration,
            "rms": self.rms,
            "fold": self.fold,
            "alias_error": dict(self.alias_error),
            "reasons": list(self.reasons),
        })  # fmt: skip

    def __str__(self) -> str:
        t, ts = self.sampling_time, self.experiment_sampling_time
        rows = [
            f"experiment for a design at T = {t:g} s (Nyquist π/T = {np.pi / t:.4g} rad/s)",
            f"  sample and hold at Ts = T/{self.oversampling} = {ts:.6g} s",
            f"  excite {self.lines} log-spaced lines in [{self.band[0]:.4g}, "
            f"{self.band[1]:.4g}] rad/s ({self.coverage:.3g}x π/T)"
            + (", with all their aliases at T" if self.fold else ""),
            f"  period {self.period_samples} samples = {self.period:.6g} s (grid "
            f"{self.resolution:.4g} rad/s), {self.periods} periods "
            f"({self.transient_periods} dropped as transient, {self.averaged_periods} averaged)"
            + (f", {self.experiments} experiments" if self.experiments > 1 else ""),
            f"  duration {self.duration:.6g} s, input RMS {self.rms:g}",
            "why:",
            *(f"  - {r}" for r in self.reasons),
        ]
        return "\n".join(rows)


def experiment_plan(
    sampling_time: float,
    band: tuple[float, float] | None = None,
    *,
    coverage: float = DEFAULT_COVERAGE,
    oversampling: int | None = None,
    lines: int = 100,
    averaged_periods: int = 4,
    settling_time: float | None = None,
    inputs: int = 1,
    rms: float = 1.0,
    fold: bool = False,
) -> ExperimentPlan:
    """What an experiment for a design at T needs: rate, band, periods, duration, and why.

    Parameters
    ----------
    sampling_time : float
        The controller's period T (s).
    band : (float, float), optional
        Band to excite (rad/s). Default: from ``π/(100 T)`` (the slow end of what a
        controller at T acts on; give the plant's slowest dynamics if lower) to
        ``coverage·π/T``.
    coverage : float, optional
        Top of the default band in multiples of π/T (default
        :data:`DEFAULT_COVERAGE`, 5). ``design`` needs the data beyond π/T for the
        exact target, and to ``TRACKING_COVERAGE`` (3) times it for the tracking
        objective.
    oversampling : int, optional
        N, the experiment's period being ``Ts = T/N``. Default: ``⌈4·coverage⌉``,
        which puts the top of the band at an eighth of the experiment's sampling
        frequency, where the hold correction's alias error is small (stated in
        `alias_error`).
    lines : int, optional
        Log-spaced lines to excite (default 100).
    averaged_periods : int, optional
        Periods averaged by the estimator (default 4; the std per line has
        ``averaged_periods − 1`` degrees of freedom).
    settling_time : float, optional
        The plant's settling time (s), if known: enough periods are dropped for the
        transient to decay (default: one period, which must be longer than it).
    inputs : int, optional
        Number of plant inputs m (m experiments of orthogonal multisines for m > 1).
    rms : float, optional
        RMS value of each input (the actuator's allowance).
    fold : bool, optional
        Also excite every alias at T of the lines below π/T, for the exact discrete
        plant at T from the fast data (:func:`hlddc_opt.discrete_plant_from_fast`).

    Returns
    -------
    ExperimentPlan
        ``str(plan)`` says it in words; ``plan.multisine(seed=0)`` is the signal.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> plan = ho.experiment_plan(0.02)
    >>> plan.oversampling, plan.experiment_sampling_time, plan.coverage
    (20, 0.001, 5.0)
    >>> plan.period_samples, plan.periods, round(plan.duration, 3)
    (4000, 5, 20.0)
    """
    t = check_sampling_time(sampling_time)
    nyq = np.pi / t
    reasons = []
    if band is None:
        cov = _check_positive(coverage, "coverage")
        lo, hi = nyq / 100, cov * nyq
        reasons.append(
            f"band [{lo:.4g}, {hi:.4g}] rad/s: from a hundredth of π/T to {cov:g}x π/T "
            "(give `band` to start lower, at the plant's slowest dynamics)"
        )
    else:
        lo, hi = _check_band(band)
        cov = hi / nyq
        reasons.append(f"band [{lo:.4g}, {hi:.4g}] rad/s as given: {cov:.3g}x π/T")
    if cov <= 1:
        reasons.append(
            "the band stops at or below π/T: design can only use the note's approximation "
            "P(jω)R(jω) (TargetWarning); reach 3x π/T or more"
        )
    elif cov < TRACKING_COVERAGE:
        reasons.append(
            f"the band passes π/T (the exact target's aliasing sum uses it) but not "
            f"{TRACKING_COVERAGE:g}x π/T: design will not take the tracking objective"
        )
    else:
        reasons.append(
            f"the band reaches {cov:.3g}x π/T >= {TRACKING_COVERAGE:g}x: design's exact "
            "target and tracking objective both use the data"
        )
    if oversampling is None:
        n_over = max(2, math.ceil(4 * hi / nyq - 1e-9))
    else:
        n_over = _check_int(oversampling, "oversampling", 1)
    ts = t / n_over
    if hi >= np.pi / ts:
        raise ValueError(
            f"`oversampling` = {n_over} puts the experiment's Nyquist frequency π/Ts = "
            f"{np.pi / ts:.6g} rad/s below the top of the band {hi:.6g} rad/s."
        )
    x_top = hi * ts / (2 * np.pi)
    alias = {str(d): _alias_error(x_top, d) for d in (1, 2)}
    reasons.append(
        f"Ts = T/{n_over}: the top of the band is at {x_top:.3g} of the experiment's "
        f"sampling frequency; the hold correction to P(jω) is off there by the alias "
        f"terms, about {alias['2']:.1e} for a plant of relative degree 2 and "
        f"{alias['1']:.1e} for 1 (less below); the controller's hold is N = {n_over} holds "
        "of the experiment, so the discrete plant at T follows exactly from the fast data"
    )
    n_lines = _check_int(lines, "lines", 1)
    n_avg = _check_int(averaged_periods, "averaged_periods", 2)
    m = _check_int(inputs, "inputs", 1)
    value = _check_positive(rms, "rms")
    period = n_over * math.ceil(2 * np.pi / (lo * ts) / n_over * (1 - 1e-12))
    tp = period * ts
    reasons.append(
        f"period L = {period} samples ({tp:.6g} s): the DFT grid 2π/(L Ts) = "
        f"{2 * np.pi / tp:.4g} rad/s reaches the bottom of the band, and L is a multiple "
        "of N; a period holds whole cycles of every line: no leakage"
    )
    if settling_time is None:
        n_tr = 1
        reasons.append(
            f"1 period dropped as transient: the plant must settle within {tp:.6g} s "
            "(give `settling_time`; the estimator warns when the first kept period "
            "differs from the others by more than the noise)"
        )
    else:
        ts_settle = _check_positive(settling_time, "settling_time", " (s)")
        n_tr = max(1, math.ceil(ts_settle / tp))
        reasons.append(
            f"{n_tr} period(s) dropped as transient: settling time {ts_settle:g} s, "
            f"period {tp:.6g} s"
        )
    reasons.append(
        f"{n_avg} periods averaged: the noise per line falls as 1/√{n_avg}, and its "
        f"sample variance (the data's std) has {n_avg - 1} degrees of freedom"
    )
    if m > 1:
        reasons.append(
            f"{m} inputs: {m} experiments of orthogonal multisines, the input matrix at "
            "every line a diagonal times the DFT matrix (condition number 1)"
        )
    if fold:
        reasons.append(
            f"fold: every alias ω + 2πk/T of each line below π/T is excited too, for the "
            "exact discrete plant at T (no alias tail, no hold correction); the power is "
            f"spread over about {n_over}x more lines"
        )
    periods = n_tr + n_avg
    return ExperimentPlan(
        sampling_time=t,
        experiment_sampling_time=ts,
        oversampling=n_over,
        band=(float(lo), float(hi)),
        coverage=float(cov),
        period_samples=period,
        period=tp,
        resolution=2 * np.pi / tp,
        lines=n_lines,
        periods=periods,
        transient_periods=n_tr,
        experiments=m,
        duration=periods * tp * m,
        rms=value,
        fold=bool(fold),
        alias_error=alias,
        reasons=tuple(reasons),
    )


# ================================================================= simulation
def _block_simulate(a: NDArray, b: NDArray, c: NDArray, d: NDArray, u: NDArray) -> NDArray:
    """``x_{k+1} = A x_k + B u_k``, ``y_k = C x_k + D u_k`` from rest; u (n, m) → y (n, p).

    In blocks of B samples: the zero-state response of every block at once (a
    block-Toeplitz product of Markov parameters), the block-start states by a
    recursion over the blocks. The same sums as the sample-by-sample recursion,
    a hundred times faster in NumPy.
    """
    n, m = u.shape
    p, nx = c.shape
    if nx == 0:
        return u @ d.T
    bl = min(256, n)
    nb = -(-n // bl)
    up = np.zeros((nb * bl, m))
    up[:n] = u
    powers = [np.eye(nx)]
    for _ in range(bl):
        powers.append(a @ powers[-1])
    markov = [d] + [c @ powers[j - 1] @ b for j in range(1, bl)]
    toep = np.zeros((bl, p, bl, m))
    for i in range(bl):
        for j in range(i + 1):
            toep[i, :, j, :] = markov[i - j]
    toep = toep.reshape(bl * p, bl * m)
    ub = up.reshape(nb, bl * m)
    y_zs = ub @ toep.T  # (nb, bl·p)
    obs = np.vstack([c @ powers[i] for i in range(bl)])  # (bl·p, nx)
    ctrb = np.hstack([powers[bl - 1 - j] @ b for j in range(bl)])  # (nx, bl·m)
    drive = ub @ ctrb.T  # (nb, nx)
    a_bl = powers[bl]
    x = np.zeros((nb, nx))
    for k in range(1, nb):
        x[k] = a_bl @ x[k - 1] + drive[k - 1]
    y = y_zs + x @ obs.T
    return y.reshape(nb * bl, p)[:n]


def _delay_model(
    a: NDArray, b: NDArray, c: NDArray, d: NDArray, ts: float, frac: float
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """The discrete model of ``y(kTs⁻)`` for an input held at Ts and delayed by ``f Ts``.

    With ``0 <= f < 1`` and ``w_k`` the held input: on ``[kTs, kTs + f Ts)`` the
    plant sees ``w_{k−1}``, then ``w_k``, so ``x_{k+1} = Φ x_k + Γ_0 w_k + Γ_1 w_{k−1}``,
    ``Γ_0 = ∫_0^{(1−f)Ts} e^{As} ds B``, ``Γ_1 = e^{A(1−f)Ts} ∫_0^{f Ts} e^{As} ds B``
    (the modified z-transform; Åström & Wittenmark, *Computer-Controlled Systems*,
    ch. 2), and ``y(kTs⁻) = C x_k + D w_{k−1}``. For ``f = 0`` this is ``P_d⁻`` of
    :func:`hlddc_opt.discretize`.
    """
    nx, m = b.shape
    late, g0 = zoh_matrices(a, b, (1 - frac) * ts)  # e^{A(1−f)Ts}, Γ_0
    if frac > 0:
        early, gf = zoh_matrices(a, b, frac * ts)
        phi, g1 = late @ early, late @ gf
    else:
        phi, g1 = late, np.zeros_like(b)
    if frac == 0 and not np.any(d):
        return phi, g0, c, np.zeros_like(d)
    big_a = np.block([[phi, g1], [np.zeros((m, nx)), np.zeros((m, m))]])
    big_b = np.vstack([g0, np.eye(m)])
    return big_a, big_b, np.hstack([c, d]), np.zeros_like(d)


def simulate_zoh(
    plant: ct.LTI,
    u: ArrayLike,
    sampling_time: float,
    *,
    delay: float | ArrayLike = 0.0,
) -> NDArray[np.float64]:
    """The samples ``y(k Ts⁻)`` of a plant driven through a zero-order hold, exactly.

    The input ``u_k`` is held on ``[k Ts, (k+1) Ts)``, the plant starts at rest, and
    the output is read just before the hold switches (the toolbox's sampling
    convention, :mod:`hlddc_opt.sampling`). A continuous plant is discretised
    exactly (matrix exponentials, well-conditioned coordinates); an input delay that
    is a multiple of Ts is a shift of the samples, any other is exact too (the
    modified z-transform: the held input switches inside the period). A discrete
    `plant` with ``dt = Ts`` is simulated as it stands.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace
        Continuous (proper, stable or not) or discrete with ``dt = sampling_time``,
        shape (p, m).
    u : array_like
        The held samples: shape (n,) for one input, (n, m), or (E, n, m) for E
        experiments (simulated one after the other, each from rest).
    sampling_time : float
        Ts (s).
    delay : float or array_like of shape (m,), optional
        Input delay (s), >= 0, the same on every input or one per input; continuous
        plants only.

    Returns
    -------
    ndarray
        ``y``: shape (n,) for a SISO plant and 1-D `u`, else (n, p) or (E, n, p).

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> P = ct.tf([1.0], [1.0, 1.0])
    >>> y = ho.simulate_zoh(P, np.ones(4), 0.5)  # a step through the hold
    >>> bool(np.allclose(y, 1 - np.exp(-0.5 * np.arange(4)), rtol=0, atol=1e-15))
    True
    """
    ts = check_sampling_time(sampling_time)
    if not isinstance(plant, ct.LTI):
        raise TypeError(f"`plant` must be a python-control LTI model, got {type(plant).__name__}.")
    try:
        arr = np.asarray(u, dtype=float)
    except (TypeError, ValueError):
        raise TypeError("`u` must be an array of real samples.") from None
    if arr.ndim not in (1, 2, 3) or arr.shape[-1 if arr.ndim > 1 else 0] == 0:
        raise ValueError(f"`u` must have shape (n,), (n, m) or (E, n, m), got {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise ValueError("`u` must be finite.")
    p, m = plant.noutputs, plant.ninputs
    u3 = arr.reshape(1, -1, 1) if arr.ndim == 1 else arr[None] if arr.ndim == 2 else arr
    if u3.shape[-1] != m:
        raise ValueError(f"`u` has {u3.shape[-1]} input channel(s); `plant` has {m} input(s).")
    delays = np.broadcast_to(np.asarray(delay, dtype=float), (m,))
    if not np.all(np.isfinite(delays)) or np.any(delays < 0):
        raise ValueError(f"`delay` must be >= 0 (s), got {delay!r}.")
    discrete = not ct.isctime(plant, strict=True)
    if discrete:
        if plant.dt is True or not np.isclose(float(plant.dt), ts, rtol=1e-12, atol=0):
            raise ValueError(
                f"`plant` is discrete with dt = {plant.dt}; it must be continuous or have "
                f"dt = sampling_time = {ts}."
            )
        if np.any(delays):
            raise ValueError("`delay` applies to a continuous `plant` only.")
        a, b, c, d = ss_matrices(plant)
        out = np.stack([_block_simulate(a, b, c, d, x) for x in u3])
    else:
        check_continuous_model(plant, "plant")
        a, b, c, d = conditioned_realization(plant)
        out = np.zeros((u3.shape[0], u3.shape[1], p))
        for j in range(m):
            steps = delays[j] / ts
            shift = math.floor(steps + 1e-9)
            frac = steps - shift
            if frac < 1e-9 or frac > 1 - 1e-9:
                frac = 0.0
                shift = round(steps)
            quad = _delay_model(a, b[:, [j]], c, d[:, [j]], ts, frac)
            for e, x in enumerate(u3):
                w = np.zeros((x.shape[0], 1))
                if shift < x.shape[0]:
                    w[shift:, 0] = x[: x.shape[0] - shift, j]
                out[e] += _block_simulate(*quad, w)
    if arr.ndim == 1 and p == 1:
        return out[0, :, 0]
    return out[0] if arr.ndim <= 2 else out


# ================================================================ the samples
def _sample_record(name: str) -> tuple[NDArray, NDArray, NDArray, list[str]]:
    """``t, u, y`` of a sample experiment (:data:`hlddc_opt.samples.EXPERIMENTS`) and its
    comment lines, from the example's plant simulated exactly under the hold."""
    from . import examples, samples

    e = samples.EXPERIMENTS[name]
    ex = getattr(examples, e.example.replace("-", "_"))()
    rng = np.random.default_rng(e.seed)
    plan = experiment_plan(e.sampling_time, e.band, lines=e.lines, averaged_periods=e.periods - 1)
    if not np.isclose(plan.experiment_sampling_time, e.experiment_sampling_time, rtol=1e-12):
        raise ValueError(f"sample {name!r}: its Ts is not that of its plan.")
    exc = plan.multisine(seed=rng)
    y0 = simulate_zoh(ex.plant, exc.signal, e.experiment_sampling_time)
    y = y0 + e.noise * np.sqrt(np.mean(y0**2)) * rng.standard_normal(y0.size)
    t = np.arange(y.size) * e.experiment_sampling_time
    est, design = samples._experiment_commands(e)
    lines = [
        f"hlddc_opt sample experiment '{e.name}': {ex.description}",
        f"the plant of hlddc_opt.examples.{e.example.replace('-', '_')}() simulated exactly "
        f"under a zero-order hold at Ts = {e.experiment_sampling_time:g} s "
        "(hlddc_opt.simulate_zoh), starting at rest",
        f"input u: a multisine of {exc.lines.size} log-spaced lines in [{exc.omega[0]:.4g}, "
        f"{exc.omega[-1]:.4g}] rad/s ({exc.omega[-1] * e.sampling_time / np.pi:.3g}x the "
        f"Nyquist frequency of T = {e.sampling_time:g} s), random phases, RMS {exc.rms:g}, "
        f"crest factor {exc.crest_factor:.3g}; {e.periods} periods of {exc.period_samples} "
        "samples (the first one: the transient)",
        f"output y = y(kTs-) plus white Gaussian noise of {100 * e.noise:g} % of its RMS "
        f"(seed {e.seed})",
        "estimate, then design (T, reference and order of the example):",
        f"  {est}",
        f"  {design}",
    ]
    return t, exc.signal, y, lines


def _write_sample_experiments(directory: str | None = None) -> list:
    """Write every sample experiment's CSV (default: the package's ``experiments/``)."""
    from pathlib import Path

    from . import samples

    out_dir = (
        Path(samples.__file__).parent / "experiments" if directory is None else Path(directory)
    )
    written = []
    for name, e in samples.EXPERIMENTS.items():
        t, u, y, lines = _sample_record(name)
        rows = [f"{a:.12g},{b:.12g},{c:.12g}" for a, b, c in zip(t, u, y, strict=True)]
        text = "\n".join([*(f"# {x}" for x in lines), "t,u,y", *rows]) + "\n"
        path = out_dir / e.filename
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written
