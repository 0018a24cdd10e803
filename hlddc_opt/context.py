"""The design context: everything a design derives from its inputs, derived once.

:func:`hlddc_opt.design` builds a :class:`DesignContext` at its entry and every step
downstream (the Loewner route, the refinement, the final loop check, the result) reads
it instead of deriving the same facts again. It holds a sequence of plants from the
start (:class:`PlantContext`, one per data set: a single data set is a sequence of one):

* per plant: the data as measured and the data the design uses (their rational fit when
  :func:`hlddc_opt.denoise.denoise` replaced them), the plant facts (integrators from the
  low-frequency slope of the measured data, the declared unstable poles, the fit), the
  targets on the grid (``Ψ``, ``P_d⁻`` and ``M_d``, :func:`hlddc_opt.ideal_discrete`)
  and, when asked for, the discrete plant on the loop grid (:func:`hlddc_opt.loop_plant`)
  of the design data and of the measured data;
* for the design: the sampling period, the reference, the integral action of the ideal
  controller (:func:`hlddc_opt.integral_action`), and the choices resolved from the
  data when the user did not make them (:class:`DesignChoices`, the rules of
  :mod:`hlddc_opt.defaults`), each with its reason.

Inside :func:`hlddc_opt._memo.sharing` (:func:`hlddc_opt.sampling_sweep` opens one) the
denoising decision, the targets and the loop plants of inputs already seen are taken
from the memo instead of being derived again: the designs of one period of a sweep
share them, with the same numbers to the last bit.

The context is immutable: the retry of a refinement on the data as measured
(:meth:`DesignContext.on_measured`) is a new context that keeps the choices, the
integral action and the plant facts, and the final loop check always reads the
measured data (:meth:`PlantContext.measured_loop`).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import defaults
from ._memo import shared_call
from ._models import check_positive_int, check_same_dt
from .aliasing import AliasingReport
from .data import FrequencyData, as_frequency_data, check_sampling_time, target_grid
from .denoise import DenoiseReport, denoise
from .exceptions import TargetWarning
from .ideal import (
    IntegralAction,
    check_grid,
    check_reference,
    check_square,
    ideal_discrete,
    integral_action,
    plant_integrators,
)
from .loop import loop_plant
from .options import RefineOptions

__all__ = [
    "METHODS",
    "TARGETS",
    "DesignChoices",
    "DesignContext",
    "PlantContext",
    "design_context",
    "plant_sequence",
]

METHODS = ("loewner", "convex", "nonlinear")
TARGETS = ("exact", "note")


@dataclass(frozen=True)
class DesignChoices:
    """What a design uses, given or chosen, and why.

    Attributes
    ----------
    method : str
        ``"loewner"``, ``"convex"`` or ``"nonlinear"``.
    target : str
        ``"exact"`` or ``"note"``, as asked.
    aliasing : int or str
        Alias terms of the discrete plant on the target grid.
    reference_sampling : str
        ``"zoh"`` or ``"note"``.
    grids : tuple of ndarray
        Target frequencies (rad/s), one grid per plant.
    usage : tuple of dict
        Per plant: which data frequencies fed the target and which the aliasing terms.
    reasons : list of str
        Each default chosen, in words.
    method_given : bool
        The method was the user's (False: the default).
    """

    method: str
    target: str
    aliasing: int | str
    reference_sampling: str
    grids: tuple = field(repr=False)
    usage: tuple = field(repr=False)
    reasons: list = field(default_factory=list)
    method_given: bool = True

    @property
    def grid(self) -> NDArray:
        """The first plant's target grid."""
        return self.grids[0]

    def to_dict(self) -> dict:
        """The choices as plain data."""
        return {
            "method": self.method,
            "target": self.target,
            "aliasing": self.aliasing,
            "reference_sampling": self.reference_sampling,
            "grid_size": [int(g.size) for g in self.grids],
            "reasons": list(self.reasons),
        }


@dataclass(frozen=True, eq=False)
class PlantContext:
    """One plant of a design: its data, its facts and its targets.

    Attributes
    ----------
    measured : FrequencyData or None
        The plant data as given (None for a bare refinement without plant data).
    data : FrequencyData or None
        The data the design uses: `measured`, or their rational fit (`denoise`).
    denoise : DenoiseReport or None
        Whether the fit replaced the data, and why.
    integrators : int
        The plant's integrators, from the measured data
        (:func:`hlddc_opt.plant_integrators`; counted with multiplicity for MIMO).
    unstable_poles : int
        The plant's declared unstable poles (``data.unstable_poles``, else 0).
    fit : control.LTI or None
        A rational fit of the measured data already made (the denoising fit).
    target : FrequencyData
        ``Ψ_i`` on the target grid (discrete).
    plant_grid, reference_grid : FrequencyData or None
        ``P_d⁻`` and ``M_d`` on the target grid.
    aliasing : AliasingReport or None
        How the discrete plant on the grid was obtained.
    sampling_time : float
        T (s).
    feedthrough : ndarray or None
        The plant's known ``P∞``.
    loop_grid_size : int
        Points of the loop grid.
    noise : float
        Relative noise level of the measured data (the denoising fit's residual when
        the fit replaced them, else the smallest stated ``std``, else 0): the aliasing
        sums stop at a fraction of it (:data:`hlddc_opt.aliasing.NOISE_FRACTION`).
    """

    measured: FrequencyData | None
    data: FrequencyData | None
    target: FrequencyData = field(repr=False)
    plant_grid: FrequencyData | None = field(default=None, repr=False)
    reference_grid: FrequencyData | None = field(default=None, repr=False)
    aliasing: AliasingReport | None = field(default=None, repr=False)
    denoise: DenoiseReport | None = field(default=None, repr=False)
    integrators: int = 0
    unstable_poles: int = 0
    fit: ct.LTI | None = field(default=None, repr=False)
    sampling_time: float = 0.0
    feedthrough: Any = field(default=None, repr=False)
    loop_grid_size: int = defaults.LOOP_GRID
    noise: float = 0.0

    @cached_property
    def loop(self) -> tuple[FrequencyData, list[str]]:
        """``P_d⁻`` of the design data on the loop grid, and why it is approximate."""
        if self.data is None:
            raise ValueError("the loop needs the continuous plant data.")
        return loop_plant(
            self.data,
            self.sampling_time,
            n=self.loop_grid_size,
            feedthrough=self.feedthrough,
            noise=self.noise,
        )

    @cached_property
    def measured_loop(self) -> tuple[FrequencyData, list[str]]:
        """``P_d⁻`` of the measured data on the loop grid (the design data's when they are
        the same): the final loop check reads these."""
        if self.measured is self.data:
            return self.loop
        return loop_plant(
            self.measured,
            self.sampling_time,
            n=self.loop_grid_size,
            feedthrough=self.feedthrough,
            noise=self.noise,
        )

    @property
    def denoised(self) -> bool:
        """The design data are the fit, not the measured data."""
        return self.measured is not self.data

    @classmethod
    def bare(
        cls,
        target: FrequencyData,
        plant: FrequencyData | None = None,
        *,
        plant_grid: FrequencyData | None = None,
        reference_grid: FrequencyData | None = None,
        feedthrough: Any = None,
        loop_grid_size: int = defaults.LOOP_GRID,
    ) -> PlantContext:
        """The plant of a bare refinement: a target, and plant data when given.

        Parameters
        ----------
        target : FrequencyData
            Ideal controller data (discrete).
        plant : FrequencyData, optional
            Continuous plant data (loop condition and check).
        plant_grid, reference_grid : FrequencyData, optional
            ``P_d⁻`` and ``M_d`` on the target grid.
        feedthrough : float, optional
            Known ``P∞``.
        loop_grid_size : int, optional
            Points of the loop grid.

        Returns
        -------
        PlantContext
        """
        return cls(
            measured=plant,
            data=plant,
            target=target,
            plant_grid=plant_grid,
            reference_grid=reference_grid,
            integrators=0 if plant is None else plant_integrators(plant),
            unstable_poles=0 if plant is None else plant.unstable_poles or 0,
            sampling_time=target.sampling_time,
            feedthrough=feedthrough,
            loop_grid_size=loop_grid_size,
        )


@dataclass(frozen=True, eq=False)
class DesignContext:
    """Everything one design derives from its inputs (module docs).

    Attributes
    ----------
    plants : tuple of PlantContext
        The plants, one per data set.
    reference : control.LTI
        The continuous reference model M.
    sampling_time : float
        T (s).
    integral_action : IntegralAction
        The integrators of the ideal controller, and why.
    choices : DesignChoices
        Method, target, grids, and the reasons of the defaults.
    options : RefineOptions
        The refinement options, every one resolved.
    order : int or None
        The order asked for.
    tol : float
        Singular-value tolerance of the Loewner step.
    interpolation : str
        ``"adaptive"`` or ``"dense"``.
    initial : control.LTI or None
        The user's starting controller.
    feedthrough : array_like or None
        The plant's known ``P∞``.
    denoise_mode : bool or str
        ``denoise`` as given.
    started : float
        ``time.perf_counter()`` at the design's entry.
    """

    plants: tuple[PlantContext, ...]
    reference: ct.LTI = field(repr=False)
    sampling_time: float
    integral_action: IntegralAction = field(repr=False)
    choices: DesignChoices = field(repr=False)
    options: RefineOptions = field(repr=False)
    order: int | None = None
    tol: float = 1e-10
    interpolation: str = "adaptive"
    initial: ct.LTI | None = field(default=None, repr=False)
    feedthrough: Any = field(default=None, repr=False)
    denoise_mode: bool | str = "auto"
    started: float = field(default=0.0, repr=False)

    @property
    def nominal(self) -> PlantContext:
        """The first plant (the only one of a single data set)."""
        return self.plants[0]

    @property
    def method(self) -> str:
        """The design method."""
        return self.choices.method

    @property
    def issiso(self) -> bool:
        """SISO plants."""
        return self.nominal.target.issiso

    def on_measured(self, why: str) -> DesignContext:
        """The same context with every plant designed on its data as measured.

        Parameters
        ----------
        why : str
            Why (kept in each plant's denoise report, now "not applied").

        Returns
        -------
        DesignContext
            The choices, the integral action and the plant facts are kept; the targets
            are rebuilt from the measured data.
        """
        plants = []
        for i, p in enumerate(self.plants):
            if not p.denoised:
                plants.append(p)
                continue
            kept = replace(p.denoise, applied=False, reason=f"{why} (the fit: {p.denoise.reason})")
            plants.append(replace(_plant(self, p.measured, p.measured, None, p, i), denoise=kept))
        return replace(self, plants=tuple(plants), denoise_mode=False)


def _denoised(data: FrequencyData, mode: Any) -> tuple[FrequencyData, DenoiseReport | None]:
    """The plant data the design uses: the measured ones, or their fit (`denoise`)."""
    if not (isinstance(mode, bool | np.bool_) or (isinstance(mode, str) and mode == "auto")):
        raise ValueError(f"`denoise` must be True, False or 'auto', got {mode!r}.")
    mode = mode if isinstance(mode, str) else bool(mode)
    if mode is False:
        return data, None
    return shared_call(denoise, data, force=mode is True)


def plant_sequence(data: Any) -> tuple[FrequencyData, ...]:
    """One data set or a sequence of them, as a tuple of continuous FrequencyData.

    Parameters
    ----------
    data : FrequencyData, control.FrequencyResponseData or sequence of them
        The argument `data` of the design and of the studies.

    Returns
    -------
    tuple of FrequencyData
        One per data set, all of one shape.

    Raises
    ------
    ValueError
        An empty sequence, data sets of different shapes, or a response that is zero
        at every frequency or at one (the ideal controller divides by it).
    """
    if isinstance(data, Sequence) and not isinstance(data, str):
        if len(data) == 0:
            raise ValueError("`data` must be plant data or a non-empty sequence of them.")
        many = tuple(
            as_frequency_data(d, f"data[{i}]", continuous=True) for i, d in enumerate(data)
        )
    else:
        many = (as_frequency_data(data, "data", continuous=True),)
    shapes = {d.shape for d in many}
    if len(shapes) > 1:
        raise ValueError(f"every data set in `data` must have the same shape, got {shapes}.")
    for i, d in enumerate(many):
        name = "data" if len(many) == 1 else f"data[{i}]"
        size = np.abs(d.response).reshape(-1, d.nfreq).max(axis=0)
        if not np.any(size > 0):
            raise ValueError(
                f"`{name}` is zero at every frequency: the ideal controller M/(P(1 − M)) "
                "divides by the plant's response (were the data read from the right column?)."
            )
        if np.any(size == 0):
            w0 = float(d.omega[np.flatnonzero(size == 0)[0]])
            raise ValueError(
                f"`{name}` is zero at {w0:.6g} rad/s: the ideal controller M/(P(1 − M)) "
                "divides by the plant's response there; remove the point."
            )
    return many


def _sources(
    plants: Sequence[FrequencyData],
    t: float,
    target: str,
    aliasing: Any,
    reference_sampling: Any,
) -> tuple[int | str, str, list[str]]:
    nyq = np.pi / t
    top = min(float(d.omega[-1]) for d in plants)
    reasons = []
    if aliasing is None:
        if target == "note":
            aliasing = 0
        elif top > nyq:
            aliasing = "auto"
            reasons.append(
                f"exact target: the data reach {top / nyq:.3g}× the Nyquist "
                "frequency, which the aliasing sum uses"
            )
        else:
            aliasing = 0
            warnings.warn(
                f"the data stop at {top:.4g} rad/s, below the Nyquist frequency "
                f"π/T = {nyq:.4g} rad/s: the target is the note's approximation P(jω)R(jω) "
                "(band-limited signals assumed) and the loop cannot be checked beyond the "
                f"data. Measure up to 3π/T = {3 * nyq:.4g} rad/s or more "
                "(hlddc_opt.alias_grid lists the frequencies of each alias term) for the "
                "exact target and the tracking objective.",
                TargetWarning,
                stacklevel=5,
            )
            reasons.append("note's approximation: the data stop below Nyquist")
    if reference_sampling is None:
        reference_sampling = "zoh" if target == "exact" and aliasing != 0 else "note"
    return aliasing, reference_sampling, reasons


def _grid(data: FrequencyData, grid: ArrayLike | None, t: float, aliasing: int | str) -> NDArray:
    if grid is not None:
        return check_grid(grid, t)
    if aliasing == 0 and data.omega[-1] < np.pi / t:
        return data.omega  # the note's own data, every one below Nyquist
    # the target on at most MAX_GRID data frequencies (log-spread): the rest of the data
    # still feed the aliasing sum and the loop checks, and the cost of the target stays
    # bounded whatever N (measured: 10⁵ points)
    return target_grid(data, t, defaults.MAX_GRID)


def _usage(data: FrequencyData, w: NDArray, aliasing: int | str) -> dict:
    in_grid = np.isin(data.omega, w)
    return {
        "grid_from_data": int(np.sum(np.isin(w, data.omega))),
        "grid_interpolated": int(w.size - np.sum(np.isin(w, data.omega))),
        "data_on_grid": int(in_grid.sum()),
        "data_for_aliasing": int(0 if aliasing == 0 else data.nfreq),
        "data_unused": int(np.sum(~in_grid) if aliasing == 0 else 0),
        "data_band": (float(data.omega[0]), float(data.omega[-1])),
        "grid_band": (float(w[0]), float(w[-1])),
    }


def _objective(
    plants: Sequence[FrequencyData],
    t: float,
    target: str,
    aliasing: Any,
    integrators: int,
    opts: RefineOptions,
) -> tuple[dict, list[str]]:
    """The objective and weight a refinement uses when the user set neither."""
    if target != "exact" or opts.objective is not None or opts.weight is not None:
        return {}, []
    data = plants[0]
    coverage = min(float(d.omega[-1]) for d in plants) / (np.pi / t)
    if not data.issiso:
        why = "model-matching weight (MIMO: the tracking objective is SISO for now)"
        return {"weight": "model_matching"}, [why]
    controller_integral = integrators > 0 and opts.integrator is not False
    integral = controller_integral or plant_integrators(data) > 0
    if aliasing != 0 and coverage >= defaults.TRACKING_COVERAGE and integral:
        why = (
            f"tracking objective: the data reach {coverage:.3g}× Nyquist, enough to "
            "predict the loop's true tracking error"
        )
        return {"objective": "tracking"}, [why]
    why = (
        "model-matching weight: the data reach "
        f"{coverage:.3g}× Nyquist (< {defaults.TRACKING_COVERAGE:g}× for the tracking "
        "objective)" + ("" if integral else ", and the loop has no integral action")
    )
    return {"weight": "model_matching"}, [why]


def _plant(
    ctx: DesignContext,
    measured: FrequencyData,
    data: FrequencyData,
    report: DenoiseReport | None,
    facts: PlantContext | None,
    index: int,
) -> PlantContext:
    """One plant's context: the targets on its grid from its design data."""
    ch = ctx.choices
    noise = _noise_level(measured, report) if facts is None else facts.noise
    target, info = shared_call(  # the sweep's own targets are the same call
        ideal_discrete,
        data,
        ctx.reference,
        ctx.sampling_time,
        grid=ch.grids[index],
        aliasing=ch.aliasing,
        reference_sampling=ch.reference_sampling,
        feedthrough=ctx.feedthrough,
        noise=noise,
        full_output=True,
    )
    fit = None if report is None or report.fit is None else report.fit.system
    return PlantContext(
        measured=measured,
        data=data,
        target=target,
        plant_grid=info["plant"],
        reference_grid=info["reference"],
        aliasing=info["aliasing"],
        denoise=report if facts is None else facts.denoise,
        integrators=plant_integrators(measured) if facts is None else facts.integrators,
        unstable_poles=measured.unstable_poles or 0,
        fit=fit if facts is None else facts.fit,
        sampling_time=ctx.sampling_time,
        feedthrough=ctx.feedthrough,
        loop_grid_size=ctx.options.loop_grid_size,
        noise=noise,
    )


def _noise_level(measured: FrequencyData, report: DenoiseReport | None) -> float:
    """The measured data's relative noise: the denoising fit's residual when the fit
    replaced them (the decision that they are noisy), else their smallest stated
    ``std``, else 0 (exact data)."""
    if report is not None and report.applied:
        return float(report.noise_level)
    if measured.std is not None:
        return float(np.min(measured.std))
    return 0.0


def _action(reference: ct.LTI, plants: Sequence[FrequencyData]) -> IntegralAction:
    """The integral action of the first plant; every other plant must agree on it."""
    action = integral_action(reference, plants[0])
    for i, d in enumerate(plants[1:], start=1):
        other = integral_action(reference, d)
        if other.count != action.count:
            raise ValueError(
                f"`data[{i}]` gives {other.count} integrator(s) in the ideal controller and "
                f"`data[0]` {action.count} ({other.reason}; {action.reason}): the plants of "
                "one design must share their integral structure."
            )
    return action


def design_context(
    data: FrequencyData | Sequence[FrequencyData],
    reference: ct.LTI,
    sampling_time: float,
    *,
    order: int | None = None,
    method: str | None = None,
    target: str = "exact",
    grid: ArrayLike | None = None,
    aliasing: int | str | None = None,
    reference_sampling: str | None = None,
    feedthrough: ArrayLike | None = None,
    tol: float = 1e-10,
    initial: ct.LTI | None = None,
    interpolation: str = "adaptive",
    denoise: bool | str = "auto",
    options: RefineOptions | None = None,
) -> DesignContext:
    """Validate the inputs of a design and derive everything it needs, once.

    Parameters
    ----------
    data : FrequencyData or sequence of FrequencyData
        Continuous plant data (one data set, or one per plant).
    reference : control.LTI
        Continuous reference model M.
    sampling_time : float
        T (s).
    order, method, target, grid, aliasing, reference_sampling, feedthrough, tol, initial,
    interpolation, denoise
        As in :func:`hlddc_opt.design`.
    options : RefineOptions, optional
        The refinement options given (unset fields are resolved here).

    Returns
    -------
    DesignContext

    Raises
    ------
    ValueError
        An input out of range, named in the message.
    """
    started = time.perf_counter()
    measured = plant_sequence(data)
    t = check_sampling_time(sampling_time)
    check_reference(reference, check_square(measured[0]))
    order = check_positive_int(order, "order", none=True)
    if method is not None and method not in METHODS:
        raise ValueError(f"`method` must be one of {METHODS}, got {method!r}.")
    if target not in TARGETS:
        raise ValueError(f"`target` must be 'exact' or 'note', got {target!r}.")
    opts = options or RefineOptions()
    if method == "loewner" and opts.given():
        raise TypeError(
            f"design(method='loewner') got refinement options {sorted(opts.given())}; "
            "they apply to method='convex' or 'nonlinear'."
        )
    if initial is not None:
        check_same_dt(initial, t, "initial")
    if grid is not None and len(measured) > 1:
        raise ValueError("`grid` applies to one data set; each of several keeps its own.")
    designed = [_denoised(d, denoise) for d in measured]
    action = _action(reference, measured)
    method_given = method is not None
    method = method or ("loewner" if target == "note" else "convex")
    aliasing, reference_sampling, reasons = _sources(
        measured, t, target, aliasing, reference_sampling
    )
    grids = tuple(_grid(d, grid, t, aliasing) for d, _ in designed)
    chosen, why = (
        _objective(measured, t, target, aliasing, action.count, opts)
        if method != "loewner"
        else ({}, [])
    )
    choices = DesignChoices(
        method=method,
        target=target,
        aliasing=aliasing,
        reference_sampling=reference_sampling,
        grids=grids,
        usage=tuple(_usage(d, w, aliasing) for (d, _), w in zip(designed, grids, strict=True)),
        reasons=reasons + why,
        method_given=method_given,
    )
    ctx = DesignContext(
        plants=(),
        reference=reference,
        sampling_time=t,
        integral_action=action,
        choices=choices,
        options=opts.resolved(**chosen),
        order=order,
        tol=tol,
        interpolation=interpolation,
        initial=initial,
        feedthrough=feedthrough,
        denoise_mode=denoise,
        started=started,
    )
    plants = tuple(
        _plant(ctx, m, d, rep, None, i)
        for i, (m, (d, rep)) in enumerate(zip(measured, designed, strict=True))
    )
    return replace(ctx, plants=plants)
