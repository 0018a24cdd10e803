"""The MIMO refinement driver: structure, problem, centrals, solves, verification.

Square ``p × p`` controllers as right matrix fractions (:mod:`.mimo_problem`), refined
at fixed order by the convex iterations with a semidefinite loop condition
(:mod:`.mimo_convex`, cvxpy + Clarabel) and, for ``method="nonlinear"``, IPOPT on the
exact objective (:mod:`.mimo_nonlinear`, CasADi), with the same a posteriori checks
as for SISO (eigenvalues of the controller, the winding of ``det(I + L)`` on the
dense loop grid from the data) and the same rule: nothing worse than an admissible
start is returned. Reached through :func:`hlddc_opt.refine.refine` with MIMO data.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import control as ct
import numpy as np

from ..data import FrequencyData
from ..exceptions import RefinementError, RefinementWarning
from ..ideal import integral_action
from ..plant import plant_integrators
from .mimo_problem import MimoProblem, MimoStructure, MimoTerms
from .options import RefineOptions
from .shared import RefinementResult, loop_data, resolve_radius
from .structure import Structure

__all__ = ["refine_mimo"]

Central = tuple[str, ct.LTI | Callable[[], ct.LTI]]


def _integrator(opts: RefineOptions, reference, plant: FrequencyData | None) -> bool:
    if opts.integrator != "auto":
        return bool(opts.integrator)
    if reference is None or plant is None:
        raise ValueError("a MIMO refinement with integrator='auto' needs `plant` and `reference`.")
    act = integral_action(reference, plant)
    if act.count > 1:
        raise ValueError(
            f"the ideal controller has {act.count} integrators per channel ({act.reason}); the "
            "MIMO refinement fixes at most one: use method='loewner'."
        )
    return act.count == 1


def _low_gain(problem: MimoProblem) -> Callable[[], ct.LTI]:
    """``K = g P_0⁻¹ (z/(z − 1))^f``: integral (or static) control decoupled at low
    frequency; stabilising for a small enough ``g`` on a stable plant (Davison). ``g``
    is lowered by 3× until the loop check passes (8 tries)."""

    def build() -> ct.LTI:
        st, pd = problem.structure, problem.loop_plant
        T, p = problem.sampling_time, st.p
        p0 = pd.response[:, :, 0].real
        p0inv = np.linalg.inv(p0)
        w = pd.omega
        hi = np.moveaxis(pd.response[:, :, w > 0.1 * w[-1]], -1, 0) @ p0inv
        g = 1.0 / max(float(np.max(np.linalg.norm(hi, 2, axis=(1, 2)))), 1e-300)
        for _ in range(8):
            if st.integrator:
                k = ct.ss(np.eye(p), np.eye(p), g * p0inv, g * p0inv, T)
            else:
                k = ct.ss(np.zeros((0, 0)), np.zeros((0, p)), np.zeros((p, 0)), g * p0inv, T)
            if problem.loop_ok(k).winding_stable:
                return k
            g /= 3.0
        raise RefinementError("no small gain stabilises the loop (is the plant unstable?)")

    return build


def _centrals(problem: MimoProblem, centrals: Sequence[Central]) -> tuple[list, list]:
    """Every candidate that stabilises the loop on the data, in order (evaluated when
    needed), and why the others were passed over."""
    found, failures = [], []
    cands = list(centrals)
    if problem.plant_unstable == 0 and problem.plant_integrators == 0:
        cands.append(("low gain", _low_gain(problem)))
    for name, cand in cands:
        try:
            k = cand() if callable(cand) and not isinstance(cand, ct.LTI) else cand
        except (ValueError, RuntimeError, ArithmeticError, np.linalg.LinAlgError) as exc:
            failures.append((name, f"{type(exc).__name__}: {exc}".splitlines()[0]))
            continue
        if k is None or (k.noutputs, k.ninputs) != (problem.structure.p,) * 2:
            failures.append((name, "not available"))
            continue
        k = k if isinstance(k, ct.StateSpace) else ct.ss(k)
        if problem.loop_ok(k).winding_stable:
            found.append((name, k))
        else:
            failures.append((name, "loop not stable on the data"))
    if not found:
        tried = "; ".join(f"{n}: {r}" for n, r in failures) or "none given"
        raise RefinementError(
            "no controller stabilises the loop on these data to start from "
            f"(tried: {tried}); pass a stabilising `initial=` controller."
        )
    return found, failures


def _admissible(problem: MimoProblem, k: ct.LTI) -> bool:
    sys = k if isinstance(k, ct.StateSpace) else ct.ss(k)
    st = problem.structure
    if sys.nstates != st.order:
        return False
    at_one = int(np.sum(np.abs(np.atleast_1d(ct.poles(sys)) - 1.0) <= 1e-9))
    if at_one != (st.p if st.integrator else 0) or not problem.poles_ok(sys)[0]:
        return False
    return problem.loop_plant is None or problem.loop_ok(sys).winding_stable


def _run_nonlinear(problem, conv, opts: RefineOptions, loop_on: bool):
    """IPOPT from the convex result; kept only if better and verified."""
    from .mimo_nonlinear import solve_mimo_nonlinear
    from .nonlinear import ACCEPTED, FAILED

    nl = solve_mimo_nonlinear(
        problem,
        conv.controller,
        loop=loop_on,
        loop_stride=conv.grids.loop_stride,
        modulus_margin=conv.margin,
        solver_options=opts.solver_options,
    )
    if nl.status in FAILED:
        warnings.warn(
            f"IPOPT failed ({nl.status}); the convex result, verified, is returned.",
            RefinementWarning,
            stacklevel=4,
        )
        return conv.controller, conv.objective, f"{nl.status} (convex result kept)", nl
    if nl.status not in ACCEPTED:
        warnings.warn(
            f"IPOPT stopped early ({nl.status}); the result is the best verified point.",
            RefinementWarning,
            stacklevel=4,
        )
    ok = problem.poles_ok(nl.controller)[0]
    if ok and loop_on:
        chk = problem.loop_ok(nl.controller)
        ok = chk.winding_stable and chk.modulus_margin >= 0.95 * conv.margin
    if ok and nl.objective < conv.objective:
        return nl.controller, nl.objective, nl.status, nl
    extra = "" if ok else " (IPOPT point failed the a posteriori check; convex result kept)"
    return conv.controller, conv.objective, nl.status + extra, nl


def _guarantees(problem: MimoProblem, sys, chk, conv, loop_on: bool) -> dict[str, str]:
    _, rad, _ = problem.poles_ok(sys)
    st = problem.structure
    out = {
        "controller_poles": (
            f"free poles inside |z| <= {problem.stability_radius:.6g} (max {rad:.6f}, "
            "verified from the eigenvalues)"
            + (f"; one integrator per channel exactly at z = 1 ({st.p})" if st.integrator else "")
        )
    }
    if not loop_on:
        out["loop"] = "not constrained (no plant data given)"
    elif problem.loop_exact:
        n_points = problem.loop_points(conv.grids.loop_stride)[0].size
        out["loop"] = (
            f"constrained on {n_points} frequencies over (0, π/T) (a {2 * st.p}x{2 * st.p} "
            "semidefinite cone per point, Herm(V Q) ⪰ m|σ| I), verified a posteriori on "
            f"{problem.loop_plant.nfreq} by the winding of det(I + L) (modulus margin "
            f"min σ_min(I + L) {chk.modulus_margin:.3g}, imposed >= {conv.margin:.3g})"
        )
    else:
        out["loop"] = "approximate: " + "; ".join(problem.loop_reasons)
    if loop_on:
        out["plant"] = (
            f"{problem.plant_unstable} unstable plant pole(s) declared and counted"
            if problem.plant_unstable
            else "assumes a stable plant (unstable_poles = 0, or none declared)"
        )
    return out


def _problem(
    target,
    initial,
    order,
    plant,
    plant_grid,
    reference_grid,
    reference,
    feedthrough,
    opts: RefineOptions,
) -> tuple[MimoProblem, bool]:
    p = target.shape[0]
    integ = _integrator(opts, reference, plant)
    if order is None:
        order = initial.nstates
    st = MimoStructure.from_order(int(order), p, integ, opts.strictly_proper)
    if not isinstance(opts.weight, str):
        raise ValueError(
            "`weight` for a MIMO controller must be 'relative', 'uniform' or 'model_matching'."
        )
    terms = MimoTerms.build(opts.objective, opts.weight, target, plant_grid, reference_grid)
    loop_on, pd, loop_exact, reasons = loop_data(plant, target.sampling_time, opts, feedthrough)
    problem = MimoProblem(
        structure=st,
        terms=terms,
        target=target,
        stability_radius=resolve_radius(
            opts.stability_radius, reference, target.sampling_time, plant
        ),
        loop_plant=pd,
        loop_exact=loop_exact,
        loop_reasons=reasons,
        plant_unstable=(plant.unstable_poles or 0) if plant is not None else 0,
        plant_integrators=plant_integrators(plant) if plant is not None else 0,
    )
    return problem, loop_on


def refine_mimo(
    target: FrequencyData,
    initial: ct.LTI,
    *,
    order: int | None,
    method: str,
    plant: FrequencyData | None,
    plant_grid: FrequencyData | None,
    reference_grid: FrequencyData | None,
    reference: ct.LTI | None,
    centrals: Sequence[Central],
    feedthrough: Any,
    opts: RefineOptions,
):
    """Refine a ``p × p`` controller (see :func:`hlddc_opt.refine.refine`, which calls it).

    Parameters
    ----------
    target : FrequencyData
        ``Ψ`` (discrete, p × p).
    initial : control.LTI
        Starting controller; its free part is the first basis.
    order : int or None
        McMillan degree (None: that of `initial`).
    method : {"convex", "nonlinear"}
        The route.
    plant : FrequencyData or None
        Continuous plant data (loop condition and check).
    plant_grid, reference_grid : FrequencyData or None
        ``P_d`` and ``M_d`` on the target grid.
    reference : control.LTI or None
        The reference (integrators, radius).
    centrals : sequence of (name, controller or callable)
        Candidate stabilising controllers.
    feedthrough : float or None
        Known plant feedthrough.
    opts : RefineOptions
        The options.

    Returns
    -------
    RefinementResult
        ``controller`` and ``system`` are the same ``control.StateSpace``.

    Raises
    ------
    ValueError
        An order too small for the integrators, a weight or objective MIMO does not have.
    RefinementError
        No stabilising central, or an infeasible first program.
    """
    from .mimo_convex import solve_mimo_convex

    t_start = time.perf_counter()
    problem, loop_on = _problem(
        target, initial, order, plant, plant_grid, reference_grid, reference, feedthrough, opts
    )
    st = problem.structure
    found, failures = _centrals(problem, centrals) if loop_on else ([("initial", initial)], [])
    init_ok = _admissible(problem, initial)
    j_init = problem.objective_of(initial)
    conv = solve_mimo_convex(
        problem,
        found,
        initial,
        best_initial=j_init if init_ok else np.inf,
        max_iter=opts.max_iter,
        rtol=opts.rtol,
        modulus_margin=float(opts.modulus_margin) if loop_on else 0.0,
        solver_options=opts.solver_options if method == "convex" else None,
    )
    best, status = conv.controller, conv.status
    history, iterations, solve_time = list(conv.history), conv.iterations, conv.solve_time
    solver = "CLARABEL"
    if method == "nonlinear" and best is not None:
        best, _, status, nl = _run_nonlinear(problem, conv, opts, loop_on)
        history.append(nl.objective)
        iterations += max(nl.iterations, 0)
        solve_time += nl.solve_time
        solver = "CLARABEL+IPOPT"
    elif status == "max_iter" or status.startswith("stopped"):
        warnings.warn(
            f"the MIMO convex iterations {status}; the result is the best verified iterate.",
            RefinementWarning,
            stacklevel=3,
        )
    if best is None:
        if not init_ok:
            raise RefinementError(
                f"the MIMO refinement found no admissible controller ({status})."
            )
        warnings.warn(
            "the refinement did not improve on the initial controller; it is returned.",
            RefinementWarning,
            stacklevel=3,
        )
        best = initial if isinstance(initial, ct.StateSpace) else ct.ss(initial)
        status += " (initial controller kept)"
    chk = problem.loop_ok(best) if loop_on else None
    fixed = np.array([1.0, -1.0]) if st.integrator else np.array([1.0])
    return RefinementResult(
        system=best,
        controller=best,
        method=method,
        structure=Structure(order=st.order, fixed=fixed, strictly_proper=st.strictly_proper),
        objective=opts.objective,
        weights=np.ones(target.nfreq),
        initial_objective=j_init,
        final_objective=problem.objective_of(best),
        history=history,
        iterations=iterations,
        status=status,
        solver=solver,
        solve_time=solve_time,
        run_time=time.perf_counter() - t_start,
        error=problem.interpolation_error(best),
        poles=np.atleast_1d(ct.poles(best)),
        stability_radius=problem.stability_radius,
        guarantees=_guarantees(problem, best, chk, conv, loop_on),
        loop_check=chk,
        central=conv.central,
        central_failures=failures,
    )
