"""The refinement driver: one algorithm for SISO and square MIMO controllers.

``K`` of total order ``order`` is fitted to the ideal controller data by minimising the
weighted error on the unit circle (see :mod:`.problem` for the objectives and
constraints), in five steps written once here:

1. the **setup**: the controller structure (the integral action of the design context
   decides the integrator), the problem, the loop data (:mod:`.siso` and :mod:`.mimo`
   are the backends: parametrisation, loop condition, nonlinear model);
2. the **central controllers**: the candidates that stabilise the loop on the data, in
   order, evaluated one at a time (the Loewner start, the Tustin baseline, the user's
   ``initial``, a low-gain integral controller), and why the others were passed over;
3. the **convex iterations** (Sanathanan–Koerner, cvxpy + Clarabel,
   :mod:`.iterations`);
4. for ``method="nonlinear"``, **IPOPT** warm-started from the convex result (a second
   chance with the monotone barrier, the convex result kept when IPOPT fails or its
   point does not pass the a posteriori check);
5. the **result**: never worse than an admissible start, the loop checked a posteriori,
   what holds and how it was established (``guarantees``).

The solver modules are imported when a refinement runs, not with the package:
cvxpy and CasADi take about a second to import.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import replace
from typing import Any, Literal

import control as ct
import numpy as np
from numpy.typing import ArrayLike

from ..context import PlantContext
from ..data import FrequencyData, as_frequency_data
from ..defaults import MODULUS_MARGIN
from ..exceptions import LoopGuaranteeWarning, RefinementError, RefinementWarning, warn
from ..ideal import IntegralAction, integral_action
from ..loop import LoopCheck
from ..options import RefineOptions
from .problem import BOUND_TOL
from .result import RefinementResult

__all__ = ["RefinementResult", "refine", "refine_plants"]

Central = tuple[str, ct.LTI | Callable[[], ct.LTI]]
#: the name of the backend's low-gain central: a ``(LOW_GAIN, None)`` entry of `centrals`
#: places it (default: after every candidate given)
LOW_GAIN = "low gain"
#: the tracking objective on a finer base differing by more than this (relative) from
#: the one the refinement used makes it run again on the finer base
TRACKING_RTOL = 1e-2


def _loop_on(plants: Sequence[PlantContext], opts: RefineOptions) -> bool:
    """Whether the loop condition is imposed; warns when it can only be approximate."""
    has_data = all(p.data is not None for p in plants)
    loop_on = has_data if opts.loop == "auto" else bool(opts.loop)
    if not loop_on:
        return False
    if not has_data:
        raise ValueError("`loop=True` needs the continuous plant data `plant`.")
    reasons = [r for p in plants for r in p.loop[1]]
    if reasons:
        warn(
            "the closed-loop stability guarantee is approximate: " + "; ".join(reasons),
            LoopGuaranteeWarning,
        )
    return True


def _stabilising(
    setup: Any, candidates: list[Central], failures: list[tuple[str, str]]
) -> Iterator[tuple[str, ct.LTI]]:
    """The candidates that stabilise the loop, evaluated one at a time when asked for;
    why each other one was passed over goes to `failures`."""
    for name, cand in candidates:
        try:
            k = cand() if callable(cand) and not isinstance(cand, ct.LTI) else cand
        except (ValueError, RuntimeError, ArithmeticError, np.linalg.LinAlgError) as exc:
            failures.append((name, f"{type(exc).__name__}: {exc}".splitlines()[0]))
            continue
        k = setup.accepts(k)
        if k is None:
            failures.append((name, "not available"))
            continue
        chk = setup.problem.loop_ok(k)
        if chk.winding_stable:
            yield name, k
        else:
            failures.append((name, f"loop not stable on the data (winding {chk.winding})"))


def _pick_central(
    setup: Any, centrals: Sequence[Central]
) -> tuple[Iterable[tuple[str, ct.LTI]], list[tuple[str, str]]]:
    """The stabilising candidates, in order: the first found now (a candidate that fails
    is skipped), the others evaluated only if the convex program is infeasible (or its
    solver fails) from every one before them; and why candidates were passed over."""
    failures: list[tuple[str, str]] = []
    # the backend's low-gain candidate where the caller put LOW_GAIN, else last
    low_gain = setup.low_gain()
    candidates = [(n, low_gain if n == LOW_GAIN else c) for n, c in centrals]
    if all(n != LOW_GAIN for n, _ in candidates):
        candidates.append((LOW_GAIN, low_gain))
    candidates = [(n, c) for n, c in candidates if c is not None]
    found = _stabilising(setup, candidates, failures)
    first = next(found, None)
    if first is None:
        tried = "; ".join(f"{n}: {r}" for n, r in failures) or "none given"
        n_u = setup.problem.plant_unstable
        hint = (
            f" The plant has {n_u} unstable pole(s): the ideal controller "
            "M/(P(1 - M)) stabilises the loop only if the discrete reference has "
            "1 - M_d = 0 at each of them (e^{pT}, internal stability), which a reference "
            "chosen for a stable plant does not; choose such a reference, or"
            if n_u
            else ""
        )
        raise RefinementError(
            "no controller stabilises the loop on these data to start from "
            f"(tried: {tried});{hint} pass a stabilising `initial=` controller."
        )
    return itertools.chain([first], found), failures


def _warn_convex_stop(status: str, opts: RefineOptions) -> None:
    if status == "max_iter":
        warn(
            f"the convex iterations stopped at max_iter={opts.max_iter} before the relative "
            f"decrease fell below rtol={opts.rtol}.",
            RefinementWarning,
        )
    elif status.startswith("stopped"):
        warn(
            f"the convex iterations {status}; the result is the best verified iterate.",
            RefinementWarning,
        )


def _run_nonlinear(setup: Any, conv: Any, best: ct.LTI, j_best: float) -> tuple:
    """IPOPT from the convex result; its point replaces it only if better and verified.

    Returns ``(best, j_best, status, iterations, solve_time, objective)``.
    """
    from .nonlinear import ACCEPTED, FAILED  # CasADi, imported when used

    problem, opts = setup.problem, setup.options
    nl = setup.nonlinear(conv, best, {})
    if nl.status in FAILED and not opts.solver_options:
        # a second chance with the monotone barrier update, which some starts need
        retry = setup.nonlinear(conv, best, {"mu_strategy": "monotone"})
        retry.solve_time += nl.solve_time
        nl = retry
    status = nl.status
    if nl.status in FAILED:
        # the convex result is a verified design: one failed solver does not abort it
        warn(f"IPOPT failed ({nl.status}); the convex result, verified, is returned.",
             RefinementWarning)  # fmt: skip
        return best, j_best, f"{status} (convex result kept)", 0, nl.solve_time, j_best
    if nl.status not in ACCEPTED:
        warn(f"IPOPT stopped early ({nl.status}); the result is the best verified point.",
             RefinementWarning)  # fmt: skip
    k_nl = nl.controller
    ok = problem.poles_ok(k_nl)[0]
    if ok and setup.loop_on:
        chk_nl = problem.loop_ok(k_nl)
        margin = problem.checked_margin(k_nl, chk_nl) if chk_nl.winding_stable else 0.0
        ok = chk_nl.winding_stable and margin >= conv.margin_floor and margin > 0
        worst = problem.worst_bound(k_nl) if ok else None
        ok = ok and (worst is None or worst[1].value <= BOUND_TOL)
    j_nl = problem.objective_of(k_nl)
    if ok and j_nl < j_best:
        best, j_best = k_nl, j_nl
    elif not ok:
        status += " (IPOPT point failed the a posteriori check; convex result kept)"
    return best, j_best, status, max(nl.iterations, 0), nl.solve_time, nl.objective


def _guarantees(setup: Any, sys: ct.StateSpace, chk: LoopCheck | None, conv: Any) -> dict:
    """What holds for the result and how it was established, in words."""
    problem = setup.problem
    _, rad, _ = problem.poles_ok(sys)
    out = {
        "controller_poles": (
            f"free poles inside |z| <= {problem.stability_radius:.6g} (max {rad:.6f}, "
            "verified from the eigenvalues)"
            + (f"; {setup.integrator_note}" if problem.structure.integrator else "")
        ),
    }
    if not setup.loop_on:
        out["loop"] = "not constrained (no plant data given)"
    elif problem.loop_exact:
        n_points = problem.loop_points(conv.grids.loop_stride).size
        out["loop"] = (
            f"constrained on {n_points} frequencies over (0, π/T) {setup.condition_note}, "
            f"verified a posteriori on {problem.loop_plant.nfreq} "
            + setup.check_note.format(margin=chk.modulus_margin, imposed=conv.margin)
        )
    else:
        out["loop"] = "approximate: " + "; ".join(problem.loop_reasons)
    robust = problem.robust_margin(sys) if setup.loop_on else None
    if robust is not None:
        out["uncertainty"] = (
            "loop condition, margin and bounds imposed for every response within "
            f"{setup.options.std_radius:g}·std of the data at the condition points; the worst "
            f"margin over those responses on the whole loop grid is {robust:.3g}"
        )
    if setup.loop_on:
        p_u = problem.plant_unstable
        out["plant"] = (
            f"{p_u} unstable plant pole(s) declared and counted in the Nyquist criterion"
            if p_u
            else "assumes a stable plant (unstable_poles = 0, or none declared)"
        ) + (
            f"; {problem.plant_integrators} plant integrator(s)"
            if problem.plant_integrators
            else ""
        )
    return out


def _margin_met(problem: Any, k: ct.LTI, opts: RefineOptions, loop_on: bool) -> bool:
    """The user's modulus margin holds for `k` on every plant (True without one)."""
    m, hard = _margin(opts)
    if not (hard and loop_on):
        return True
    parts = getattr(problem, "parts", (problem,))
    return all(p.checked_margin(k, p.loop_ok(k)) >= m / BOUND_TOL for p in parts)


def _hard_bounds_met(
    problem: Any, sys: ct.StateSpace, checks: Sequence[LoopCheck | None], opts: RefineOptions
) -> dict | None:
    """The result's worst hard bound (plain data, None without bounds); raises when a
    bound or the user's margin does not hold on some plant's whole loop grid."""
    worst = problem.worst_bound(sys)
    bound = None
    if worst is not None:
        i, b = worst
        bound = {"plant": i, "bound": b.name, "what": b.what, "omega": b.omega, "value": b.value}
        if b.value > BOUND_TOL:
            raise RefinementError(
                f"the refined controller does not meet the hard bound {b.what} <= 1 on "
                f"plant {i}: {b.value:.4g} at {b.omega:.4g} rad/s."
            )
    m, hard = _margin(opts)
    parts = getattr(problem, "parts", (problem,))
    for i, (part, chk) in enumerate(zip(parts, checks, strict=False)):
        margin = None if chk is None else part.checked_margin(sys, chk)
        if hard and margin is not None and margin < m / BOUND_TOL:
            raise RefinementError(
                f"the refined controller does not meet modulus_margin={m:g} on plant {i}: "
                f"min |1 + P_d K| = {margin:.4g} on the loop grid (less r|K| within the "
                "data's uncertainty discs when they have a std)."
            )
    return bound


def _backend(plants: Sequence[PlantContext]) -> type:
    if plants[0].target.issiso:
        from .siso import SisoRefinement

        return SisoRefinement
    from .mimo import MimoRefinement

    return MimoRefinement


def _margin(opts: RefineOptions) -> tuple[float, bool]:
    """The modulus margin to impose, and whether it is the user's (a hard bound)."""
    if isinstance(opts.modulus_margin, str):  # "auto"
        return MODULUS_MARGIN, False
    return float(opts.modulus_margin), float(opts.modulus_margin) > 0


#: an admissible initial controller whose objective is below this fraction of the zero
#: controller's (a relative RMS error of 1e-8, the solver's own tolerance) is exact to the
#: rounding level: the iterations cannot improve on it, and are not run
EXACT_START = 1e-16


def _exact_start(problem: Any, initial: ct.LTI, j0: float) -> bool:
    """`initial`'s objective `j0` is at most :data:`EXACT_START` of the zero controller's
    (an exact interpolant, e.g. the Loewner fit at the ideal controller's own order),
    and it meets every hard bound."""
    if not (np.isfinite(j0) and j0 >= 0):
        return False
    shape = initial.noutputs, initial.ninputs
    zero = ct.ss(np.zeros((0, 0)), np.zeros((0, shape[1])), np.zeros((shape[0], 0)),
                 np.zeros(shape), initial.dt)  # fmt: skip
    j_zero = problem.objective_of(zero)
    if not (np.isfinite(j_zero) and j0 <= EXACT_START * j_zero):
        return False
    worst = problem.worst_bound(initial)
    return worst is None or worst[1].value <= BOUND_TOL


def _convex(setup: Any, initial: ct.LTI, centrals: Sequence[Central], init_ok: bool, j0: float):
    """The central controllers, then the convex iterations (none from an exact start)."""
    opts = setup.options
    found, failures = (
        _pick_central(setup, centrals) if setup.loop_on else ([("initial", initial)], [])
    )
    conv = setup.convex(
        found,
        initial,
        best_initial=j0 if init_ok else np.inf,
        max_iter=opts.max_iter,
        rtol=opts.rtol,
        modulus_margin=_margin(opts)[0] if setup.loop_on else 0.0,
        hard_margin=_margin(opts)[1],
        solver_options=opts.solver_options if setup.method == "convex" else None,
        exact_start=init_ok and _exact_start(setup.problem, initial, j0),
    )
    return conv, failures


def refine_plants(
    plants: Sequence[PlantContext],
    initial: ct.LTI,
    *,
    order: int | None,
    method: Literal["convex", "nonlinear"],
    reference: ct.LTI | None,
    action: IntegralAction | None,
    centrals: Sequence[Central],
    options: RefineOptions,
    started: float | None = None,
) -> RefinementResult:
    """Refine a discrete controller for the plants of a design context.

    Parameters
    ----------
    plants : sequence of PlantContext
        The plants (:class:`hlddc_opt.context.PlantContext`): targets, plant data, loop
        plants and facts.
    initial : control.LTI
        Starting controller (dt = T); any order.
    order : int or None
        Total order of the result (integrator included); None: that of `initial`.
    method : {"convex", "nonlinear"}
        Convex iterations (Clarabel), or IPOPT warm-started from them.
    reference : control.LTI or None
        Reference model (stability radius, tracking objective).
    action : IntegralAction or None
        The ideal controller's integrators (``integrator="auto"``).
    centrals : sequence of (name, controller or callable)
        Stabilising candidates for the loop central, in order of preference
        (callables are evaluated only when needed); ``(LOW_GAIN, None)`` places the
        backend's low-gain controller, else it comes last.
    options : RefineOptions
        The options, resolved (:meth:`RefineOptions.resolved`).
    started : float, optional
        ``time.perf_counter()`` at the start (for ``run_time``).

    Returns
    -------
    RefinementResult

    Raises
    ------
    RefinementError
        No stabilising central controller, an infeasible problem, or a failed solve.
    """
    t_start = time.perf_counter() if started is None else started
    args = (plants, order, method, reference, action, options)
    res, setup = _refine_once(*args, initial, centrals, t_start, None)
    finer = _finer_tracking_base(setup, res.system)
    if finer is None:
        return res
    # the tracking objective's quadrature cannot see the result's slowest poles: the
    # refinement again on a finer base, from the result (admissible: never worse)
    again = [("previous refinement", res.system), *centrals]
    res2, _ = _refine_once(*args, res.system, again, t_start, finer)
    return replace(
        res2,
        status=f"{res2.status} (tracking objective on {finer} base points: the first "
        f"refinement's slowest poles were below its quadrature's resolution)",
        iterations=res.iterations + res2.iterations,
        solve_time=res.solve_time + res2.solve_time,
        history=[*res.history, *res2.history],
    )


def _finer_tracking_base(setup: Any, sys: ct.StateSpace) -> int | None:
    """The tracking objective's base size the result needs, when larger than the one used:
    the quadrature resolves the loop when its spacing ``Δω = π/(T n_b)`` is at most half
    the slowest decay rate (:func:`hlddc_opt.tracking` sizes ``n_b`` so for the reference
    and the data); a free controller pole slower than ``2 Δω`` (a pair near the circle
    that the objective's points miss) needs ``n_b = 2π/(T σ)``, at most ``MAX_BASE``."""
    from ..tracking_objective import MAX_BASE, TrackingObjective

    problem = setup.problem
    if setup.options.objective != "tracking" or setup.channels != 1:
        return None
    n_b = problem.loop_terms.omega.size
    t = problem.sampling_time
    free = problem.poles_ok(sys)[2]
    free = free[np.abs(free) > 0]
    if free.size == 0 or n_b >= MAX_BASE:
        return None
    rate = float(np.min(-np.log(np.abs(free)))) / t
    d_omega = np.pi / (t * n_b)
    if rate >= 2.0 * d_omega:
        return None
    finer = int(min(MAX_BASE, max(2 * n_b, int(np.ceil(2.0 * np.pi / (t * max(rate, 1e-300)))))))
    # the slow poles may be cancelled (a pole-zero pair of negligible residue): the
    # objective on the finer base decides
    parts = getattr(problem, "parts", (problem,))
    for plant, part in zip(setup.plants, parts, strict=True):
        fine = TrackingObjective.from_data(
            plant.data, setup.reference, t, n_base=finer, loop=False, noise=plant.noise
        ).value(sys)
        coarse = part.objective_of(sys)
        if abs(fine - coarse) > TRACKING_RTOL * max(abs(fine), np.finfo(float).tiny):
            return finer
    return None


def _refine_once(
    plants: Sequence[PlantContext],
    order: int | None,
    method: str,
    reference: ct.LTI | None,
    action: IntegralAction | None,
    opts: RefineOptions,
    initial: ct.LTI,
    centrals: Sequence[Central],
    t_start: float,
    tracking_base: int | None,
) -> tuple[RefinementResult, Any]:
    """One refinement (:func:`refine_plants`'s steps), and its backend."""
    loop_on = _loop_on(plants, opts)
    setup = _backend(plants)(
        plants, initial, order, reference, action, opts, loop_on, method, tracking_base
    )
    problem = setup.problem
    init_ok = problem.admissible(initial) and _margin_met(problem, initial, opts, loop_on)
    j_init = problem.objective_of(initial)
    conv, central_failures = _convex(setup, initial, centrals, init_ok, j_init)
    history, iterations, solve_time = list(conv.history), conv.iterations, conv.solve_time
    status, solver = conv.status, "CLARABEL"
    best, j_best = conv.controller, conv.objective
    if method == "nonlinear" and best is not None:
        best, j_best, status, n_it, t_nl, j_nl = _run_nonlinear(setup, conv, best, j_best)
        solver, solve_time, iterations = "CLARABEL+IPOPT", solve_time + t_nl, iterations + n_it
        history.append(j_nl)
    else:
        _warn_convex_stop(status, opts)
    if best is None:
        if not init_ok:
            raise RefinementError(f"the refinement found no admissible controller ({status}).")
        why = f" ({status[len('converged: ') :]})" if status.startswith("converged: ") else ""
        warn(f"the refinement did not improve on the initial controller{why}; it is returned.",
             RefinementWarning)  # fmt: skip
        best = initial
        status += " (initial controller kept)"
    sys = best if isinstance(best, ct.StateSpace) else ct.ss(best)
    chk = problem.loop_ok(sys) if loop_on else None
    parts = getattr(problem, "parts", (problem,))
    checks = tuple(problem.loop_checks(sys)) if len(parts) > 1 else (chk,)
    bound = _hard_bounds_met(problem, sys, checks if loop_on else (), opts)
    return RefinementResult(
        system=sys,
        method=method,
        objective=opts.objective,
        initial_objective=j_init,
        final_objective=problem.objective_of(sys),
        history=history,
        iterations=iterations,
        status=status,
        solver=solver,
        solve_time=solve_time,
        run_time=time.perf_counter() - t_start,
        poles=np.atleast_1d(ct.poles(sys)),
        stability_radius=problem.stability_radius,
        guarantees=_guarantees(setup, sys, chk, conv),
        loop_check=chk,
        central=conv.central,
        central_failures=central_failures,
        loop_checks=checks if loop_on else (),
        objectives=tuple(p.objective_of(sys) for p in parts),
        bound=bound,
        **setup.describe(sys),
    ), setup


def refine(
    target: FrequencyData,
    initial: ct.LTI,
    *,
    order: int | None,
    method: Literal["convex", "nonlinear"] = "convex",
    plant: FrequencyData | None = None,
    plant_grid: FrequencyData | None = None,
    reference_grid: FrequencyData | None = None,
    reference: ct.LTI | None = None,
    centrals: Sequence[Central] = (),
    feedthrough: ArrayLike | None = None,
    options: RefineOptions | None = None,
    **option_values: Any,
) -> RefinementResult:
    """Refine a discrete controller at fixed order under stability constraints.

    The refinement of :func:`hlddc_opt.design` on a target of one's own (no design
    context: the options' unset fields take :data:`hlddc_opt.defaults.REFINE`).

    Parameters
    ----------
    target : FrequencyData
        Ideal controller data ``Ψ_i`` on ``e^{jω_iT}`` (discrete), SISO or p × p.
    initial : control.LTI
        Starting controller (dt = T), e.g. the Loewner design; any order.
    order : int or None
        Total order of the result (integrator included); None: that of `initial`.
    method : {"convex", "nonlinear"}
        Convex iterations (Clarabel), or IPOPT warm-started from them.
    plant : FrequencyData, optional
        Continuous plant data for the closed-loop condition; they should reach
        beyond Nyquist (else the loop guarantee is approximate and a
        `LoopGuaranteeWarning` is issued).
    plant_grid, reference_grid : FrequencyData, optional
        Discrete plant and reference on the target grid (for
        ``weight="model_matching"`` and ``objective="model_matching"``).
    reference : control.LTI, optional
        Reference model, for ``integrator="auto"``, the stability radius and the
        tracking objective.
    centrals : sequence of (name, controller or callable)
        Stabilising candidates for the loop central, in order of preference
        (callables are evaluated only when needed); ``(LOW_GAIN, None)`` places the
        backend's low-gain controller, else it comes last.
    feedthrough : float, optional
        Known plant feedthrough ``P∞`` for the discrete plant of the loop condition.
    options : RefineOptions, optional
        All options at once; or give them as keywords.
    **option_values
        Fields of :class:`RefineOptions` (``integrator``, ``weight``,
        ``stability_radius``, ``modulus_margin`` ...).

    Returns
    -------
    RefinementResult

    Raises
    ------
    RefinementError
        No stabilising central controller, an infeasible problem, or a failed
        solve.

    Warns
    -----
    RefinementWarning
        The iterations or IPOPT stopped early.
    LoopGuaranteeWarning
        The loop condition could only be imposed approximately.
    """
    t_start = time.perf_counter()
    target = as_frequency_data(target, "target", continuous=False)
    if method not in ("convex", "nonlinear"):
        raise ValueError(f"`method` must be 'convex' or 'nonlinear', got {method!r}.")
    if options is not None and option_values:
        raise TypeError("give the refinement options as `options=` or as keywords, not both.")
    opts = (options or RefineOptions.from_kwargs(**option_values)).resolved()
    if plant is not None:
        plant = as_frequency_data(plant, "plant", continuous=True)
    bare = PlantContext.bare(
        target,
        plant,
        plant_grid=plant_grid,
        reference_grid=reference_grid,
        feedthrough=feedthrough,
        loop_grid_size=opts.loop_grid_size,
    )
    action = None
    if reference is not None and plant is not None and opts.integrator == "auto":
        action = integral_action(reference, plant)
    return refine_plants(
        (bare,),
        initial,
        order=order,
        method=method,
        reference=reference,
        action=action,
        centrals=centrals,
        options=opts,
        started=t_start,
    )
