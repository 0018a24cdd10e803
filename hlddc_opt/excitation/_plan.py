"""Experiment plans: :func:`experiment_plan`, :class:`ExperimentPlan`.

What an experiment for a design at T needs (the experiment's period ``Ts = T/N``,
the band, the period length, the number of periods, the duration) and why, each
choice stated in words; the plan's multisine is :meth:`ExperimentPlan.multisine`.
Re-exported by :mod:`hlddc_opt.excitation`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .._json import jsonable
from ..data import check_sampling_time
from ..defaults import TRACKING_COVERAGE
from ._signals import Excitation, _check_band, _check_int, _check_positive, multisine

__all__ = ["DEFAULT_COVERAGE", "ExperimentPlan", "experiment_plan"]


#: the band an experiment plan excites by default, in multiples of π/T: above
#: ``TRACKING_COVERAGE`` (3), where ``design`` takes the tracking objective, with a
#: margin (the tracking error predicted from data to 5× Nyquist is 0.9 % accurate on
#: the DC motor, DESIGN.md §7)
DEFAULT_COVERAGE = 5.0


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
    reasons: list[str] = []
    lo, hi, cov = _band(band, coverage, nyq, reasons)
    n_over, ts, alias = _rate(oversampling, t, hi, reasons)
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
    n_tr = _transient(settling_time, tp, reasons)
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


def _band(
    band: tuple[float, float] | None, coverage: float, nyq: float, reasons: list[str]
) -> tuple[float, float, float]:
    """The plan's band ``(low, high)`` and coverage, with what they let a design use."""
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
    return lo, hi, cov


def _rate(
    oversampling: int | None, t: float, hi: float, reasons: list[str]
) -> tuple[int, float, dict]:
    """``(N, Ts, alias error)``: the experiment's period ``Ts = T/N`` for the band's top."""
    if oversampling is None:
        n_over = max(2, math.ceil(4 * hi / (np.pi / t) - 1e-9))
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
    return n_over, ts, alias


def _transient(settling_time: float | None, tp: float, reasons: list[str]) -> int:
    """The periods dropped as transient, for a period of `tp` s."""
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
    return n_tr
