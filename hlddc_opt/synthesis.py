"""Controller designs: L-DDC, the Tustin baseline and the hybrid design.

``design`` is Algorithm 1 of the note completed as the note suggests: Loewner
interpolant of the ideal discrete data (kdjwinterp), projection onto the stable
part (discrete, causal constants kept, integrator kept as a marginal mode) and
balanced truncation to the requested order. ``method="convex"`` and
``method="nonlinear"`` refine that controller at fixed order under explicit
stability constraints (:mod:`hlddc_opt.refine`).

Every step is a function of the layer below; nothing here is called back by them.

Square MIMO plants (p × p, p ≥ 2) go through the same route (the targets with
matrix products, the integrators of every channel factored out, the dense tangential
Loewner fit, stable projection, balanced truncation, the generalised Nyquist check):
``design``, :func:`design_lddc` and :func:`tustin_baseline` return p × p controllers
as ``control.StateSpace`` (python-control 0.10 converts MIMO transfer functions to
state space only with slycot, which the toolbox does not need); SISO results stay
transfer functions. The refinements work on a right matrix fraction of the requested
McMillan degree with a semidefinite loop condition (:mod:`hlddc_opt.refine.mimo`);
the tracking objective is SISO for now. Non-square data are refused.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import replace
from typing import Any, Literal

import control as ct
import numpy as np
from numpy.typing import ArrayLike

from ._memo import scope, shared_call
from ._models import check_positive_int, to_transfer_function, transfer_form_drift
from .context import METHODS, DesignContext, design_context
from .data import FrequencyData, as_frequency_data, check_sampling_time
from .design_result import DesignResult, PlantResult
from .exceptions import (
    RefinementError,
    RefinementWarning,
    UnstableLoopWarning,
    warn,
)
from .ideal import IntegralAction, ideal_continuous, integral_action
from .interpolation import DEFAULT_TOL, Loewner
from .loop import LoopCheck, design_loop_check
from .options import RefineOptions
from .refine.driver import LOW_GAIN, refine_plants
from .refine.result import RefinementResult
from .route import Interpolation, LoewnerRoute, loewner_route

__all__ = ["METHODS", "DesignResult", "PlantResult", "design", "design_from_context",
           "design_lddc", "tustin_baseline"]  # fmt: skip

Method = Literal["loewner", "convex", "nonlinear"]


def _as_controller(sys: ct.LTI) -> ct.TransferFunction | ct.StateSpace:
    """SISO: the transfer function (monic denominator); p × p: the state space itself."""
    if sys.ninputs == 1 and sys.noutputs == 1:
        return to_transfer_function(sys)
    return sys if isinstance(sys, ct.StateSpace) else ct.ss(sys)


def _lddc(
    data: FrequencyData,
    reference: ct.LTI,
    order: int | None,
    action: IntegralAction,
    tol: float,
    interpolation: Interpolation = "adaptive",
) -> ct.StateSpace:
    """The stabilised L-DDC route of the continuous target, the integral action given
    (computed once per input inside :func:`hlddc_opt._memo.sharing`: the Tustin routes
    and candidates of a sweep's periods share it)."""
    return shared_call(
        _lddc_route, data, reference, order, action.count, action.reason, tol, interpolation
    )


def _lddc_route(
    data: FrequencyData,
    reference: ct.LTI,
    order: int | None,
    count: int,
    reason: str,
    tol: float,
    interpolation: Interpolation,
) -> ct.StateSpace:
    return loewner_route(
        ideal_continuous(data, reference),
        order,
        tol=tol,
        integrators=count,
        integrators_reason=reason,
        interpolation=interpolation,
    ).system


def design_lddc(
    data: FrequencyData,
    reference: ct.LTI,
    *,
    order: int | None = None,
    tol: float = DEFAULT_TOL,
    stabilize: bool = True,
    interpolation: Interpolation = "adaptive",
) -> ct.TransferFunction | ct.StateSpace:
    """Continuous L-DDC controller: Loewner interpolant of ``K*(jω_i)``.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data, SISO or square p × p.
    reference : control.TransferFunction or control.StateSpace
        Continuous reference model M, of the plant's shape.
    order : int, optional
        McMillan degree; default: found from the singular values at `tol`. For a
        p × p plant it counts the integrators of every channel.
    tol : float, optional
        Relative singular-value tolerance.
    stabilize : bool, optional
        Project onto the stable part (the integrators of ``K*``, see
        :func:`hlddc_opt.integral_action`, kept) and, with `order`, reduce by
        balanced truncation (default True).
    interpolation : {"adaptive", "dense"}, optional
        The fit: order chosen against the noise of the data (default), or the dense
        Loewner interpolant of every point (always, for MIMO data).

    Returns
    -------
    control.TransferFunction or control.StateSpace
        Continuous controller: a transfer function (monic denominator) for SISO
        data, a p × p state space for square MIMO data.

    Raises
    ------
    ValueError
        Non-square data: square plants are required.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> K = ho.design_lddc(ex.data_lddc, ex.reference)
    >>> K.num[0][0].round(4).tolist(), K.den[0][0].round(4).tolist()
    ([0.5, 6.0, 10.01], [1.0, 2.0, 0.0])
    """
    order = check_positive_int(order, "order", none=True)
    if stabilize:
        action = integral_action(reference, data)
        sys = _lddc(data, reference, order, action, tol, interpolation)
    else:
        sys = Loewner(ideal_continuous(data, reference)).fit(order, tol=tol).system
    return _as_controller(sys)


def _nominal_data(data: Any, nominal: Any) -> Any:
    """The data set `nominal` of a sequence (each one checked), or `data` itself."""
    if not (isinstance(data, Sequence) and not isinstance(data, str)):
        if nominal != 0:
            raise ValueError(
                f"`nominal` applies to a sequence of data sets; one was given, got {nominal!r}."
            )
        return data
    if len(data) == 0:
        raise ValueError("`data` must be plant data or a non-empty sequence of them.")
    many = [as_frequency_data(d, f"data[{i}]", continuous=True) for i, d in enumerate(data)]
    shapes = {d.shape for d in many}
    if len(shapes) > 1:
        raise ValueError(f"every data set in `data` must have the same shape, got {shapes}.")
    if isinstance(nominal, bool) or not isinstance(nominal, int | np.integer):
        raise TypeError(f"`nominal` must be an integer index into `data`, got {nominal!r}.")
    if not -len(many) <= nominal < len(many):
        raise ValueError(
            f"`nominal` must index one of the {len(many)} data sets, got {nominal!r}."
        )
    return many[int(nominal)]


def tustin_baseline(
    data: FrequencyData | Sequence[FrequencyData],
    reference: ct.LTI,
    sampling_time: float,
    *,
    order: int | None = None,
    tol: float = DEFAULT_TOL,
    interpolation: Interpolation = "adaptive",
    nominal: int = 0,
) -> ct.TransferFunction | ct.StateSpace:
    """The usual route: continuous L-DDC design, then Tustin discretisation.

    With several data sets (one per plant, as :func:`design` takes them), the baseline is
    what the usual route gives a control engineer with a family of plants: the L-DDC of
    one nominal data set (`nominal`, the first by default, the plant that
    :attr:`DesignResult.plant_data` also reports), discretised by Tustin. The other data
    sets are checked (same shape, continuous) but do not shape it: measure it on each
    plant with :func:`hlddc_opt.evaluate` or :func:`hlddc_opt.loop_check` (the report of
    ``hlddc design --data a.csv --data b.csv`` does). A list of one data set gives the
    same controller as the data set itself.

    Parameters
    ----------
    data : FrequencyData, control.FrequencyResponseData or sequence of them
        Continuous plant data, SISO or square p × p; or one data set per plant.
    reference : control.TransferFunction or control.StateSpace
        Continuous reference model M, of the plant's shape.
    sampling_time : float
        Sampling period T (s).
    order : int, optional
        McMillan degree of the continuous controller (stable projection and
        balanced truncation, see :func:`design_lddc`).
    tol : float, optional
        Relative singular-value tolerance of the Loewner step.
    interpolation : {"adaptive", "dense"}, optional
        See :func:`design_lddc`.
    nominal : int, optional
        With a sequence of data sets: the index of the one the baseline is designed
        on (default 0, the first).

    Returns
    -------
    control.TransferFunction or control.StateSpace
        Discrete controller, dt = T: a transfer function for SISO data, a p × p
        state space for square MIMO data.

    Raises
    ------
    ValueError
        Non-square data (square plants are required); an empty sequence, data sets of
        different shapes, or `nominal` out of range (or given with one data set).
    TypeError
        `nominal` not an integer.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> Kt = ho.tustin_baseline(ex.data_lddc, ex.reference, ex.sampling_time)
    >>> Kt.den[0][0].round(4).tolist()
    [1.0, -1.0526, 0.0526]

    Several data sets: the baseline of the nominal one (here the first).

    >>> other = ex.data_lddc.with_response(0.8 * ex.data_lddc.siso)
    >>> Kf = ho.tustin_baseline([ex.data_lddc, other], ex.reference, ex.sampling_time)
    >>> Kf.den[0][0].round(4).tolist()
    [1.0, -1.0526, 0.0526]
    """
    t = check_sampling_time(sampling_time)
    data = _nominal_data(data, nominal)
    kc = design_lddc(data, reference, order=order, tol=tol, interpolation=interpolation)
    return _as_controller(ct.c2d(kc, t, "tustin"))


def _tustin(ctx: DesignContext) -> ct.TransferFunction | ct.StateSpace:
    """The Tustin baseline of the context's first plant (a central candidate)."""
    plant = ctx.nominal
    kc = _lddc(plant.data.thin(200), ctx.reference, ctx.order, ctx.integral_action, ctx.tol)
    return _as_controller(ct.c2d(kc, ctx.sampling_time, "tustin"))


def _start(ctx: DesignContext, routes: list[LoewnerRoute]) -> tuple[LoewnerRoute, list]:
    """The Loewner design to start from, and the other plants' as central candidates.

    One data set: its own. Several: the Loewner design of each data set's target is made,
    and the start is the one with the smallest worst-plant median interpolation error
    over every plant's target (the others are central candidates, after it).
    """
    if len(routes) == 1:
        return routes[0], []

    def worst(r: LoewnerRoute) -> float:
        return max(float(np.median(p.target.relative_error(r.system))) for p in ctx.plants)

    scores = [worst(r) for r in routes]
    best = int(np.argmin(scores))
    others = [(f"loewner (data set {i + 1})", r.system) for i, r in enumerate(routes)
              if i != best]  # fmt: skip
    return routes[best], others


def _refine(
    ctx: DesignContext, route: LoewnerRoute, start: ct.LTI, others: list | None = None
) -> RefinementResult:
    """The refinement of the Loewner start (or the user's) for the context's plants."""
    sys = route.system
    # for several plants the low gain before the Tustin design, which is made for the
    # first plant alone (a continuous fit: 0.6 s of the 2 s flexible-family design) and
    # rarely stabilises the others when none of the plants' Loewner designs did
    low = [(LOW_GAIN, None)] if len(ctx.plants) > 1 else []
    centrals = [("loewner", sys), *(others or []), *low, ("tustin", lambda: _tustin(ctx))]
    if ctx.initial is not None:
        centrals.append(("initial", ctx.initial))
    return refine_plants(
        ctx.plants,
        start,
        order=ctx.order if ctx.order is not None else sys.nstates,
        method=ctx.method,
        reference=ctx.reference,
        action=ctx.integral_action,
        centrals=centrals,
        options=ctx.options,
    )


def _options(ctx: DesignContext) -> dict:
    """What the design used, as plain data: the inputs and every choice resolved."""
    plant = ctx.nominal
    refined = {}
    if ctx.method != "loewner":
        refined = {k: v for k, v in ctx.options.to_dict().items() if v is not None}
    out = {
        "method": ctx.method,
        "order": ctx.order,
        "grid_size": int(plant.target.nfreq),
        "aliasing": plant.aliasing.aliasing,
        "reference_sampling": ctx.choices.reference_sampling,
        "feedthrough": None if ctx.feedthrough is None else np.asarray(ctx.feedthrough).tolist(),
        "tol": ctx.tol,
        "interpolation": ctx.interpolation,
        "initial": "user" if ctx.initial is not None else "loewner",
        "target": ctx.choices.target,
        **refined,
        "defaults": list(ctx.choices.reasons),
    }
    if plant.denoise is not None:
        out["denoise"] = plant.denoise.to_dict()
    return out


def _final_checks(
    ctx: DesignContext, system: ct.StateSpace, refinement: RefinementResult | None
) -> list[LoopCheck | None]:
    """Every plant's loop checked on its data as measured (with the refinement's own
    grid when it ran on them)."""
    out = []
    for i, plant in enumerate(ctx.plants):
        if refinement is None:
            refined = False
        elif plant.denoised or not refinement.loop_checks:
            refined = None
        else:
            refined = refinement.loop_checks[i]
        out.append(
            design_loop_check(
                plant.measured,
                system,
                ctx.method,
                refined,
                ctx.feedthrough,
                plant_fit=plant.fit,
                noise=plant.noise,
            )
        )
    return out


def _worst_check(checks: list[LoopCheck | None]) -> LoopCheck | None:
    """The check to report for several plants: the first not stable, else the first
    undecided, else the one with the smallest modulus margin."""
    if len(checks) == 1 or any(c is None for c in checks):
        return checks[0] if len(checks) == 1 else next((c for c in checks if c is None), None)
    for verdict in (False, None):
        for c in checks:
            if c.stable is verdict:
                return c
    return min(checks, key=lambda c: c.modulus_margin)


def _result(
    ctx: DesignContext,
    route: LoewnerRoute,
    start: ct.LTI,
    refinement: RefinementResult | None,
) -> DesignResult:
    sys = route.system if refinement is None else refinement.system
    system = sys if isinstance(sys, ct.StateSpace) else ct.ss(sys)
    checks = _final_checks(ctx, system, refinement)
    controller = _as_controller(sys)
    if isinstance(controller, ct.TransferFunction) and (
        drift := transfer_form_drift(controller, system)
    ):
        warn(drift, UnstableLoopWarning)
    plant = ctx.nominal
    return DesignResult(
        controller=controller,
        system=system,
        method=ctx.method,
        sampling_time=ctx.sampling_time,
        order=int(system.nstates),
        target=plant.target,
        plant_discrete=plant.plant_grid,
        error=plant.target.relative_error(sys),
        loewner=route,
        integral_action=ctx.integral_action,
        initial=start,
        refinement=refinement,
        aliasing=plant.aliasing,
        options=_options(ctx),
        data_usage=ctx.choices.usage[0],
        loop_check=_worst_check(checks),
        design_time=time.perf_counter() - ctx.started,
        plant_data=plant.measured,
        reference=ctx.reference,
        denoise=plant.denoise,
        plants=tuple(
            PlantResult(
                data=p.measured,
                loop_check=c,
                error=p.target.relative_error(sys),
                denoise=p.denoise,
                controller=controller,
                reference=ctx.reference,
                feedthrough=ctx.feedthrough,
                target=p.target,
            )
            for p, c in zip(ctx.plants, checks, strict=True)
        ),
    )


def design_from_context(ctx: DesignContext) -> DesignResult:
    """The design of a :class:`~hlddc_opt.context.DesignContext` (:func:`design`'s steps
    after the context is built): the Loewner route, the refinement, the final check.

    A refinement that fails on the fit of noisy data (denoised, ``denoise="auto"``) is
    redone on the data as measured (:meth:`DesignContext.on_measured`), with a
    :class:`~hlddc_opt.RefinementWarning`.

    Parameters
    ----------
    ctx : DesignContext
        The context.

    Returns
    -------
    DesignResult
    """
    action = ctx.integral_action
    routes = [
        shared_call(  # the routes of a sweep's period on the same target share it
            loewner_route,
            p.target,
            ctx.order,
            tol=ctx.tol,
            integrators=action.count,
            integrators_reason=action.reason,
            interpolation=ctx.interpolation,
        )
        for p in ctx.plants
    ]
    route, others = _start(ctx, routes)
    start = _as_controller(route.system if ctx.initial is None else ctx.initial)
    if ctx.method == "loewner":
        if ctx.order is not None and route.system.nstates < ctx.order:
            warn(_lower_order_message(route, ctx.order), RefinementWarning)
        return _result(ctx, route, start, None)
    try:
        refinement = _refine(ctx, route, start, others)
    except RefinementError as exc:
        if any(p.denoised for p in ctx.plants) and ctx.denoise_mode is not True:
            why = (
                f"the refinement failed on the fit of the noisy data ({str(exc).rstrip('.')}); "
                "designed on the data as measured"
            )
            warn(why + ".", RefinementWarning)
            return design_from_context(ctx.on_measured(why))
        fallback = _verified_start(ctx, route, start, exc)
        if fallback is None:
            raise
        return fallback
    return _result(ctx, route, start, refinement)


def _lower_order_message(route: LoewnerRoute, order: int) -> str:
    """Why the Loewner design has fewer states than asked: the interpolant's order,
    or the unstable poles its stable projection removed."""
    removed = route.projection.unstable_poles.size
    why = f"the Loewner interpolant of the data has order {route.fit.order}"
    if removed:
        why += f", and its stable projection removed {removed} unstable pole(s)"
    else:
        why += ": the data support no more"
    if route.integrators:
        why += f" ({route.integrators} integrator(s) put back)"
    return (
        f"the Loewner design has order {route.system.nstates}, below the order {order} "
        f"asked: {why}; a refinement (method='convex') gives the order asked."
    )


#: the options that ask for something a fallback to the Loewner start would not give
_ASKED = ("sensitivity_weight", "control_weight", "complementary_weight", "delay_margin")


def _verified_start(
    ctx: DesignContext, route: LoewnerRoute, start: ct.LTI, exc: RefinementError
) -> DesignResult | None:
    """The default design when its refinement fails: the Loewner start, if the data
    certify its loop stable on every plant and nothing was asked that it does not give
    (the method, a bound, a modulus margin); None otherwise (the error stands)."""
    opts = ctx.options
    asked = [o for o in _ASKED if getattr(opts, o) is not None]
    if not isinstance(opts.modulus_margin, str):
        asked.append("modulus_margin")
    if ctx.choices.method_given or asked or ctx.initial is not None:
        return None
    loewner = replace(ctx, choices=replace(ctx.choices, method="loewner"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its own warnings would come before the reason
        res = _result(loewner, route, start, None)
    if not all(p.loop_check is not None and p.loop_check.stable is True for p in res.plants):
        return None
    warn(
        f"the refinement failed ({str(exc).rstrip('.')}); the Loewner design (order "
        f"{res.order}), its loop certified stable on the data, is returned.",
        RefinementWarning,
    )
    return res


def design(
    data: FrequencyData | Sequence[FrequencyData],
    reference: ct.LTI,
    sampling_time: float,
    *,
    order: int | None = None,
    method: Method | None = None,
    target: Literal["exact", "note"] = "exact",
    grid: ArrayLike | None = None,
    aliasing: int | str | None = None,
    reference_sampling: Literal["note", "zoh"] | None = None,
    feedthrough: ArrayLike | None = None,
    tol: float = DEFAULT_TOL,
    initial: ct.LTI | None = None,
    interpolation: Interpolation = "adaptive",
    denoise: bool | Literal["auto"] = "auto",
    **refine_options: Any,
) -> DesignResult:
    """Hybrid L-DDC design of a discrete controller: the best design the data allow.

    With no option, from data measured beyond the Nyquist frequency: the exact target
    (the discrete plant from the aliasing sum of the data, the ZOH-sampled reference),
    the note's Loewner route as start (integrators factored out exactly, order chosen
    against the noise, stable projection, balanced truncation: Algorithm 1), then the
    convex refinement at fixed order under stability constraints, minimising the loop's
    true tracking error when the data reach 3× Nyquist (:mod:`hlddc_opt.defaults` says
    why). ``target="note"`` is the note's Algorithm 1 itself. Everything the design
    derives from its inputs is derived once, in its context
    (:func:`hlddc_opt.context.design_context`).

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data ``P(jω)``, ideally reaching well beyond the Nyquist
        frequency: the target lives on `grid`, the rest feeds the aliasing terms and
        the loop checks. ``data.std`` (measurement noise) and ``data.unstable_poles``
        are used when given. SISO, or square p × p (the controller is then a
        p × p ``control.StateSpace``).
    reference : control.TransferFunction or control.StateSpace
        Continuous, proper, stable reference model M, of the plant's shape (MIMO:
        diagonal or full, TF or SS).
    sampling_time : float
        Sampling period T > 0 (s).
    order : int, optional
        McMillan degree of the controller (integrator included); default: the
        order of the stable part of the Loewner fit.
    method : {"loewner", "convex", "nonlinear"}, optional
        ``"loewner"``: Loewner, stable projection, balanced truncation (the
        note). ``"convex"`` (cvxpy + Clarabel) and ``"nonlinear"`` (CasADi +
        IPOPT) refine it at fixed order under stability constraints, see
        :func:`hlddc_opt.refine.refine`. Default: ``"convex"``, or ``"loewner"``
        with ``target="note"``.
    target : {"exact", "note"}, optional
        ``"exact"`` (default): ``aliasing="auto"`` and ``reference_sampling="zoh"``
        (the note's approximation, with a :class:`~hlddc_opt.TargetWarning`, when the
        data stop below Nyquist); ``"note"``: the note's formula (kdjwinterp),
        ``aliasing=0`` and ``reference_sampling="note"``.
    grid : array_like, optional
        Target frequencies (rad/s) below Nyquist. Default: the data's frequencies
        below ``0.95 π/T``, at most 500 of them, log-spread
        (:func:`hlddc_opt.target_grid`).
    aliasing : int or "auto", optional
        Alias terms of the discrete plant (:func:`sampled_plant`); 0 is the note's
        formula. Default: from `target`.
    reference_sampling : {"note", "zoh"}, optional
        ``M(jω)`` as in the note or the ZOH-sampled reference. Default: from `target`.
    feedthrough : float, optional
        Known plant feedthrough ``P∞`` (default: estimated from the data).
    tol : float, optional
        Relative singular-value tolerance of the Loewner step.
    initial : control.LTI, optional
        Discrete controller (dt = T) to start the refinement from, instead of
        the Loewner design.
    interpolation : {"adaptive", "dense"}, optional
        The Loewner step: interpolation points chosen greedily and the order
        chosen against the noise of the data (default,
        :func:`hlddc_opt.adaptive.adaptive_fit`), or the dense interpolant of
        every point (the note's).
    denoise : bool or "auto", optional
        Replace noisy plant data by their rational fit before the design
        (:func:`hlddc_opt.denoise.denoise`): ``"auto"`` (default) when the fit's
        residual is white noise between 10⁻⁴ and 30 % (exact data, and data a rational
        fit cannot follow, such as a delay, are kept as they are); True always; False
        never. The final loop check always reads the data as measured.
    **refine_options
        For ``method="convex"`` or ``"nonlinear"``: the fields of
        :class:`hlddc_opt.refine.RefineOptions` (``objective``, ``weight``,
        ``integrator``, ``stability_radius``, ``modulus_margin``, ``loop``,
        ``max_iter``, ``rtol``, ``solver_options`` ...). Unset ones are chosen by the
        design context (:mod:`hlddc_opt.defaults`) and reported in
        ``DesignResult.options``.

    Returns
    -------
    DesignResult

    Raises
    ------
    ValueError
        Non-square data (square plants are required), or a reference of another shape.
    TypeError
        An unknown keyword, or refinement options with ``method="loewner"``.
    MIMONotImplementedError
        ``method="nonlinear"`` for a plant larger than 4 × 4.

    Warns
    -----
    TargetWarning
        The exact target was asked but the data stop below Nyquist.
    UnstableLoopWarning
        The design's loop is not stable on the data.
    UnstablePlantWarning
        A fit of the plant data shows unstable poles that were not declared.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> res = ho.design(ex.measured_data(), ex.reference, ex.sampling_time, order=2)
    >>> res.method, res.order, res.options["objective"]
    ('convex', 2, 'tracking')
    >>> note = ho.design(ex.data, ex.reference, ex.sampling_time, order=2, target="note")
    >>> note.method, note.order
    ('loewner', 2)
    """
    with scope():  # pieces derived twice in one design are computed once
        ctx = design_context(
            data,
            reference,
            sampling_time,
            order=order,
            method=method,
            target=target,
            grid=grid,
            aliasing=aliasing,
            reference_sampling=reference_sampling,
            feedthrough=feedthrough,
            tol=tol,
            initial=initial,
            interpolation=interpolation,
            denoise=denoise,
            options=RefineOptions.from_kwargs("design()", **refine_options),
        )
        return design_from_context(ctx)
