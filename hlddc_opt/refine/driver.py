"""The refinement driver: structure, problem, central controller, solves, verification.

``K(z) = N(z)/(F(z) D(z))`` of total order ``order`` (``F`` the integrator when on)
is fitted to the ideal controller data by minimising the weighted error on the unit
circle (see :mod:`.problem` for the objective and constraints):

* ``method="convex"``: Sanathanan–Koerner iterations of convex QPs (cvxpy and
  Clarabel) with the central-polynomial conditions (:mod:`.convex`);
* ``method="nonlinear"``: the exact objective with CasADi and IPOPT, poles inside
  the radius by construction (reflection coefficients), warm-started from the
  convex result (:mod:`.nonlinear`).

The solver modules are imported when a refinement runs, not with the package:
cvxpy and CasADi take about a second to import.
"""

from __future__ import annotations

import itertools
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import control as ct
import numpy as np
from numpy.typing import ArrayLike

from .._models import to_transfer_function
from ..data import FrequencyData, as_frequency_data
from ..exceptions import (
    RefinementError,
    RefinementWarning,
)
from ..ideal import needs_integrator
from ..loop import LoopCheck
from ..plant import plant_integrators
from ..tracking import TrackingObjective
from .options import RefineOptions
from .problem import LoopTerms, Problem, initial_poles, resolve_weight
from .shared import RefinementResult, loop_data, resolve_radius
from .structure import Structure, fits_structure, structure_parameters

__all__ = ["RefinementResult", "refine"]

Central = tuple[str, ct.LTI | Callable[[], ct.LTI]]


@dataclass(frozen=True, eq=False)
class _Setup:
    """What the solves need, built once."""

    problem: Problem
    options: RefineOptions
    loop_on: bool
    initial_objective: float
    initial_ok: bool


def _structure(
    target: FrequencyData,
    order: int,
    integrator: bool | str,
    strictly_proper: bool,
    reference: ct.LTI | None,
    plant: FrequencyData | None,
) -> Structure:
    """The controller structure: order, integrator (decided when "auto"), properness."""
    if integrator == "auto":
        if reference is not None and plant is not None:
            integrator = needs_integrator(reference, plant)
        else:
            integrator = needs_integrator(target=target)
    fixed = np.array([1.0, -1.0]) if integrator else np.array([1.0])
    if order < fixed.size - 1 or order < 1:
        raise ValueError(f"`order` = {order} leaves no room for the integrator.")
    return Structure(order=int(order), fixed=fixed, strictly_proper=bool(strictly_proper))


def _low_gain(problem: Problem) -> Callable[[], ct.LTI]:
    """``K = g (z/(z − 1))^f``: the structure's fixed factor with a small gain.

    For a stable plant a small enough gain of the right sign stabilises the loop (the
    loop gain is small except near ``z = 1``, where the sign makes it turn the right
    way), so that a central controller exists whatever the other candidates do. The
    sign and the scale come from the discrete plant on the loop grid; the gain is
    lowered by 3× until the loop check passes (8 tries).
    """

    def build() -> ct.LTI:
        T = problem.sampling_time
        st = problem.structure
        w = problem.loop_plant.omega
        z = np.exp(1j * w * T)
        fixed = np.polyval(st.fixed, z) / z ** (st.fixed.size - 1)  # (1 − z⁻¹)^f
        unit = problem.loop_plant.siso / fixed
        z0 = z[0]
        lead = unit[0] * (z0 - 1) ** (st.fixed.size - 1 + problem.plant_integrators)
        sign = 1.0 if lead.real >= 0 else -1.0
        g = sign / max(float(np.max(np.abs(unit[w > 0.1 * w[-1]]))), 1e-300)
        den = st.fixed
        num = np.zeros(den.size)
        for _ in range(8):
            num[0] = g
            k = ct.tf(num, den, T)
            chk = problem.loop_ok(k)
            if chk.winding_stable:
                return k
            g /= 3.0
        raise RefinementError("no small gain stabilises the loop (is the plant unstable?)")

    return build


def _stabilising(
    problem: Problem, candidates: list[Central], failures: list[tuple[str, str]]
) -> Iterator[tuple[str, ct.LTI]]:
    """The candidates that stabilise the loop, evaluated one at a time when asked for;
    why each other one was passed over goes to `failures`."""
    for name, cand in candidates:
        try:
            k = cand() if callable(cand) and not isinstance(cand, ct.LTI) else cand
        except (ValueError, RuntimeError, ArithmeticError, np.linalg.LinAlgError) as exc:
            failures.append((name, f"{type(exc).__name__}: {exc}".splitlines()[0]))
            continue
        if k is None:
            failures.append((name, "not available"))
            continue
        chk = problem.loop_ok(k)
        if chk.winding_stable:
            yield name, k
        else:
            failures.append((name, f"loop not stable on the data (winding {chk.winding})"))


def _pick_central(
    problem: Problem, centrals: Sequence[Central]
) -> tuple[Iterable[tuple[str, ct.LTI]], list[tuple[str, str]]]:
    """The stabilising candidates, in order: the first found now (a candidate that
    fails is skipped), the others evaluated only if the convex program is infeasible
    (or its solver fails) from every one before them; and why candidates were passed
    over."""
    failures: list[tuple[str, str]] = []
    candidates = list(centrals)
    if problem.plant_unstable == 0:
        candidates.append(("low gain", _low_gain(problem)))
    found = _stabilising(problem, candidates, failures)
    first = next(found, None)
    if first is None:
        tried = "; ".join(f"{n}: {r}" for n, r in failures) or "none given"
        hint = (
            f" The plant has {problem.plant_unstable} unstable pole(s): the ideal controller "
            "M/(P(1 - M)) stabilises the loop only if the discrete reference has "
            "1 - M_d = 0 at each of them (e^{pT}, internal stability), which a reference "
            "chosen for a stable plant does not; choose such a reference, or"
            if problem.plant_unstable
            else ""
        )
        raise RefinementError(
            "no controller stabilises the loop on these data to start from "
            f"(tried: {tried});{hint} pass a stabilising `initial=` controller."
        )
    return itertools.chain([first], found), failures


def _warn_convex_stop(status: str, opts: RefineOptions) -> None:
    if status == "max_iter":
        warnings.warn(
            f"the convex iterations stopped at max_iter={opts.max_iter} before the relative "
            f"decrease fell below rtol={opts.rtol}.",
            RefinementWarning,
            stacklevel=3,  # the caller of refine()
        )
    elif status.startswith("stopped"):
        warnings.warn(
            f"the convex iterations {status}; the result is the best verified iterate.",
            RefinementWarning,
            stacklevel=3,
        )


def _run_nonlinear(setup: _Setup, conv: Any, best: ct.LTI, j_best: float) -> tuple:
    """IPOPT from the convex result; its point replaces it only if better and verified.

    Returns ``(best, j_best, status, iterations, solve_time, objective)``.
    """
    from . import nonlinear  # CasADi, imported when used

    problem, opts = setup.problem, setup.options
    x0 = structure_parameters(best, problem.structure)

    def solve(extra: dict) -> Any:
        return nonlinear.solve_nonlinear(
            problem,
            x0,
            best,
            loop=setup.loop_on,
            loop_stride=conv.grids.loop_stride,
            parametrization=opts.parametrization,
            hessian=opts.hessian,
            modulus_margin=conv.margin,
            solver_options={**extra, **(opts.solver_options or {})},
        )

    nl = solve({})
    if nl.status in nonlinear.FAILED and not opts.solver_options:
        # a second chance with the monotone barrier update, which some starts need
        retry = solve({"mu_strategy": "monotone"})
        retry.solve_time += nl.solve_time
        nl = retry
    status = nl.status
    if nl.status in nonlinear.FAILED:
        # the convex result is a verified design: one failed solver does not abort it
        warnings.warn(
            f"IPOPT failed ({nl.status}); the convex result, verified, is returned.",
            RefinementWarning,
            stacklevel=3,  # the caller of refine()
        )
        return best, j_best, f"{status} (convex result kept)", 0, nl.solve_time, j_best
    if nl.status not in nonlinear.ACCEPTED:
        warnings.warn(
            f"IPOPT stopped early ({nl.status}); the result is the best verified point.",
            RefinementWarning,
            stacklevel=3,  # the caller of refine()
        )
    k_nl = ct.ss(problem.controller(nl.x))
    ok = problem.poles_ok(k_nl)[0]
    if ok and setup.loop_on:
        chk_nl = problem.loop_ok(k_nl)
        ok = chk_nl.winding_stable and chk_nl.modulus_margin >= 0.95 * conv.margin
    j_nl = problem.objective_of(k_nl)
    if ok and j_nl < j_best:
        best, j_best = k_nl, j_nl
    elif not ok:
        status += " (IPOPT point failed the a posteriori check; convex result kept)"
    return best, j_best, status, max(nl.iterations, 0), nl.solve_time, nl.objective


def _guarantees(
    setup: _Setup,
    sys: ct.StateSpace,
    chk: LoopCheck | None,
    conv: Any,
    reasons: list[str],
) -> dict[str, str]:
    """What holds for the result and how it was established, in words."""
    problem = setup.problem
    _, rad, _ = problem.poles_ok(sys)
    out = {
        "controller_poles": (
            f"free poles inside |z| <= {problem.stability_radius:.6g} (max {rad:.6f}, "
            "verified from the eigenvalues)"
            + ("; integrator exactly at z = 1" if problem.structure.integrator else "")
        ),
    }
    if not setup.loop_on:
        out["loop"] = "not constrained (no plant data given)"
    elif problem.loop_exact:
        n_points = problem.loop_points(conv.grids.loop_stride).size
        out["loop"] = (
            f"constrained on {n_points} frequencies over (0, π/T) with the "
            f"discrete plant from the data, verified a posteriori on "
            f"{problem.loop_plant.nfreq} (winding number; modulus margin "
            f"{chk.modulus_margin:.3g}, imposed >= {conv.margin:.3g})"
        )
    else:
        out["loop"] = "approximate: " + "; ".join(reasons)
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


def _tracking_terms(
    plant: FrequencyData | None,
    reference: ct.LTI | None,
    sampling_time: float,
    structure: Structure,
    counts: dict,
) -> LoopTerms:
    """The folded tracking objective of the plant data (issue 13)."""
    if plant is None or reference is None:
        raise ValueError("`objective='tracking'` needs the plant data and the reference.")
    if not structure.integrator and counts.get("plant_integrators", 0) == 0:
        raise ValueError(
            "`objective='tracking'` needs integral action: the ISE of a step response is "
            "finite only with an integrator in the loop; use integrator=True (or 'auto' "
            "with a reference of unit static gain)."
        )
    return LoopTerms.tracking(
        TrackingObjective.from_data(plant, reference, sampling_time, loop=False)
    )


def _setup(
    target: FrequencyData,
    initial: ct.LTI,
    order: int,
    plant: FrequencyData | None,
    plant_grid: FrequencyData | None,
    reference_grid: FrequencyData | None,
    reference: ct.LTI | None,
    feedthrough: Any,
    opts: RefineOptions,
) -> _Setup:
    structure = _structure(target, order, opts.integrator, opts.strictly_proper, reference, plant)
    weights = resolve_weight(opts.weight, target, plant_grid, reference_grid)
    loop_on, pd, loop_exact, reasons = loop_data(plant, target.sampling_time, opts, feedthrough)
    counts = {}
    if plant is not None:
        counts = {
            "plant_unstable": plant.unstable_poles or 0,
            "plant_integrators": plant_integrators(plant),
        }
    terms = None
    if opts.objective == "tracking":
        terms = _tracking_terms(plant, reference, target.sampling_time, structure, counts)
    problem = Problem(
        target=target,
        structure=structure,
        weights=weights,
        objective=opts.objective,
        stability_radius=resolve_radius(
            opts.stability_radius, reference, target.sampling_time, plant
        ),
        plant_grid=plant_grid,
        reference_grid=reference_grid,
        loop_plant=pd,
        loop_exact=loop_exact,
        loop_reasons=reasons,
        loop_terms=terms,
        **counts,
    )
    # is the initial controller itself admissible (so that nothing worse is returned)?
    # (it must also have the requested structure: order, integrator, properness)
    init_ok = fits_structure(initial, structure) and problem.poles_ok(initial)[0]
    if init_ok and loop_on:
        init_ok = problem.loop_ok(initial).winding_stable
    return _Setup(problem, opts, loop_on, problem.objective_of(initial), init_ok)


def refine(
    target: FrequencyData,
    initial: ct.LTI,
    *,
    order: int,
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

    Parameters
    ----------
    target : FrequencyData
        Ideal controller data ``Ψ_i`` on ``e^{jω_iT}`` (discrete).
    initial : control.LTI
        Starting controller (dt = T), e.g. the Loewner design; any order.
    order : int
        Total order of the result (integrator included).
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
        Reference model, for ``integrator="auto"``.
    centrals : sequence of (name, controller or callable)
        Stabilising candidates for the loop central, in order of preference
        (callables are evaluated only when needed).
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
    opts = options or RefineOptions.from_kwargs(**option_values)
    if plant is not None:
        plant = as_frequency_data(plant, "plant", continuous=True)
    if not target.issiso:
        from .mimo import refine_mimo

        return refine_mimo(
            target, initial, order=order, method=method, plant=plant, plant_grid=plant_grid,
            reference_grid=reference_grid, reference=reference, centrals=centrals,
            feedthrough=feedthrough, opts=opts,
        )  # fmt: skip
    setup = _setup(
        target, initial, order, plant, plant_grid, reference_grid, reference, feedthrough, opts
    )
    problem = setup.problem
    central_list, central_failures = (
        _pick_central(problem, centrals) if setup.loop_on else ([], [])
    )

    from .convex import solve_convex  # cvxpy, imported when used

    conv = solve_convex(
        problem,
        initial_poles(initial, problem.structure, problem.stability_radius),
        central_list,
        initial,
        best_initial=setup.initial_objective if setup.initial_ok else np.inf,
        max_iter=opts.max_iter,
        rtol=opts.rtol,
        modulus_margin=float(opts.modulus_margin) if setup.loop_on else 0.0,
        solver_options=opts.solver_options if method == "convex" else None,
    )
    history, iterations, solve_time = list(conv.history), conv.iterations, conv.solve_time
    status, solver = conv.status, "CLARABEL"
    best, j_best = conv.controller, conv.objective
    if method == "nonlinear" and best is not None:
        best, j_best, status, n_it, t_nl, j_nl = _run_nonlinear(setup, conv, best, j_best)
        solver, solve_time, iterations = "CLARABEL+IPOPT", solve_time + t_nl, iterations + n_it
        history.append(j_nl)
    elif method != "nonlinear" or best is None:
        _warn_convex_stop(status, opts)
    if best is None:
        if not setup.initial_ok:
            raise RefinementError(f"the refinement found no admissible controller ({status}).")
        warnings.warn(
            "the refinement did not improve on the initial controller; it is returned.",
            RefinementWarning,
            stacklevel=2,
        )
        best = initial
        status += " (initial controller kept)"
    sys = best if isinstance(best, ct.StateSpace) else ct.ss(best)
    chk = problem.loop_ok(sys) if setup.loop_on else None
    k_resp = problem.response(sys, target.omega)
    return RefinementResult(
        system=sys,
        controller=to_transfer_function(sys),
        method=method,
        structure=problem.structure,
        objective=opts.objective,
        weights=problem.weights,
        initial_objective=setup.initial_objective,
        final_objective=problem.objective_of(sys),
        history=history,
        iterations=iterations,
        status=status,
        solver=solver,
        solve_time=solve_time,
        run_time=time.perf_counter() - t_start,
        error=np.abs(k_resp - target.siso) / np.abs(target.siso),
        poles=np.atleast_1d(ct.poles(sys)),
        stability_radius=problem.stability_radius,
        guarantees=_guarantees(setup, sys, chk, conv, problem.loop_reasons),
        loop_check=chk,
        central=conv.central,
        central_failures=central_failures,
    )
