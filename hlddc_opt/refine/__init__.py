"""Fixed-order refinement of a discrete controller under explicit stability constraints.

``K(z) = N(z)/(F(z) D(z))`` of total order ``order`` (``F`` the integrator when
on) is fitted to the ideal controller data by minimising the weighted error on
the unit circle (see :mod:`.problem` for the objective and constraints):

* ``method="convex"``: Sanathanan–Koerner iterations of convex QPs (cvxpy and
  Clarabel) with the central-polynomial conditions (:mod:`.convex`);
* ``method="nonlinear"``: the exact objective with CasADi and IPOPT, poles inside
  the radius by construction (reflection coefficients), warm-started from the
  convex result (:mod:`.nonlinear`).

Both are normally reached through :func:`hlddc_opt.design`.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..data import FrequencyData, as_frequency_data
from ..design import to_transfer_function
from ..loop import LoopCheck
from .convex import solve_convex
from .nonlinear import ACCEPTED, FAILED, solve_nonlinear
from .polynomials import Structure
from .problem import (
    LoopGuaranteeWarning,
    Problem,
    RefinementError,
    RefinementWarning,
    build_loop_plant,
    free_poles,
    initial_poles,
    resolve_weight,
)

__all__ = [
    "LoopGuaranteeWarning",
    "RefinementError",
    "RefinementResult",
    "RefinementWarning",
    "Structure",
    "needs_integrator",
    "refine",
]

DEFAULT_MODULUS_MARGIN = 0.5

OPTIONS = (
    "integrator",
    "strictly_proper",
    "stability_radius",
    "weight",
    "objective",
    "loop",
    "max_iter",
    "rtol",
    "solver_options",
    "loop_grid_size",
    "parametrization",
    "hessian",
    "modulus_margin",
)


@dataclass(frozen=True, eq=False)
class RefinementResult:
    """A refined controller and the story of its solve.

    Attributes
    ----------
    system : control.StateSpace
        The controller (dt = T).
    controller : control.TransferFunction
        The same as a transfer function ``N/(F D)``.
    method : str
        ``"convex"`` or ``"nonlinear"``.
    structure : Structure
        Order, fixed factor (integrator) and properness.
    objective : str
        ``"interpolation"`` or ``"model_matching"``.
    weights : ndarray, shape (N,)
        ``w_i``.
    initial_objective, final_objective : float
        ``J`` of the starting controller and of the result (same weights).
    history : list of float
        ``J`` of each iterate (convex iterations, then the nonlinear solve).
    iterations : int
        Convex iterations, plus IPOPT iterations for the nonlinear method.
    status : str
        ``"converged"``, ``"max_iter"``, IPOPT's return status, ...
    solver : str
        ``"CLARABEL"`` or ``"CLARABEL+IPOPT"``.
    solve_time, run_time : float
        Time in the solvers, and of the whole refinement (s).
    error : ndarray, shape (N,)
        Relative interpolation error per frequency.
    poles : ndarray
        Controller poles.
    stability_radius : float
    guarantees : dict of str
        What holds and how it was established (``controller_poles``, ``loop``).
    loop_check : LoopCheck or None
        A posteriori data-based check of the loop on the dense grid.
    central : str
        Which stabilising controller served as the first loop central.
    """

    system: ct.StateSpace = field(repr=False)
    controller: ct.TransferFunction = field(repr=False)
    method: str
    structure: Structure = field(repr=False)
    objective: str
    weights: NDArray = field(repr=False)
    initial_objective: float
    final_objective: float
    history: list = field(repr=False)
    iterations: int
    status: str
    solver: str
    solve_time: float
    run_time: float
    error: NDArray = field(repr=False)
    poles: NDArray = field(repr=False)
    stability_radius: float
    guarantees: dict = field(repr=False)
    loop_check: LoopCheck | None = field(repr=False)
    central: str

    @property
    def improvement(self) -> float:
        """Relative decrease of the objective, ``1 − J_final/J_initial``."""
        return 1.0 - self.final_objective / self.initial_objective

    def summary(self) -> dict:
        """JSON-friendly summary."""
        return {
            "method": self.method,
            "objective": self.objective,
            "initial_objective": self.initial_objective,
            "final_objective": self.final_objective,
            "improvement": self.improvement,
            "iterations": self.iterations,
            "status": self.status,
            "solver": self.solver,
            "solve_time": self.solve_time,
            "run_time": self.run_time,
            "stability_radius": self.stability_radius,
            "integrator": self.structure.integrator,
            "strictly_proper": self.structure.strictly_proper,
            "guarantees": dict(self.guarantees),
            "central": self.central,
        }


def structure_parameters(controller: ct.LTI, structure: Structure) -> NDArray:
    """Monomial parameters ``x = [n; d]`` of a controller that fits `structure`.

    ``D`` from the free poles (eigenvalues); ``N = K F D`` by least squares on 4·order
    points evenly spread on the unit circle, where the Vandermonde matrix is unitary.
    """
    p = free_poles(controller, structure.integrator)
    d = np.real(np.poly(p)) if p.size else np.array([1.0])
    m = 4 * (structure.order + 1)
    z = np.exp(2j * np.pi * (np.arange(m) + 0.5) / m)
    T = controller.dt
    k = FrequencyData(np.angle(z[: m // 2]) / T, np.ones(m // 2), T).evaluate(controller)[0, 0]
    k = np.concatenate([k, np.conj(k[::-1])])
    rhs = k * np.polyval(structure.fixed, z) * np.polyval(d, z)
    deg = structure.n_num - 1
    V = z[:, None] ** np.arange(deg, -1, -1)[None, :]
    num = np.linalg.lstsq(V, rhs, rcond=None)[0].real
    return np.concatenate([num, d[1:]])


def fits_structure(controller: ct.LTI, structure: Structure) -> bool:
    """Whether a controller has the structure's order, fixed integrator and properness."""
    sys = controller if isinstance(controller, ct.StateSpace) else ct.ss(controller)
    if sys.nstates != structure.order:
        return False
    poles = np.atleast_1d(ct.poles(sys))
    has_int = poles.size > 0 and np.min(np.abs(poles - 1.0)) <= 1e-9
    if has_int != structure.integrator:
        return False
    return not (structure.strictly_proper and abs(float(np.asarray(sys.D)[0, 0])) > 1e-12)


def _low_slope(omega: NDArray, mag: NDArray, n: int = 5) -> float:
    k = min(n, omega.size)
    if k < 2 or np.any(mag[:k] <= 0):
        return 0.0
    return float(np.polyfit(np.log(omega[:k]), np.log(mag[:k]), 1)[0])


def needs_integrator(
    reference: ct.LTI | None = None,
    plant: FrequencyData | None = None,
    target: FrequencyData | None = None,
) -> bool:
    """Whether the ideal controller needs integral action.

    With a reference and plant data: the reference has unit static gain and the
    plant a finite one (its data flatten at low frequency). From the target data
    alone: ``|Ψ|`` grows like ``1/ω`` at low frequency.
    """
    if reference is not None and plant is not None:
        m0 = complex(np.asarray(reference(0.0)).ravel()[0])
        finite = _low_slope(plant.omega, np.abs(plant.siso)) > -0.5
        return bool(abs(m0 - 1.0) < 1e-6 and finite)
    if target is not None:
        return bool(_low_slope(target.omega, np.abs(target.siso)) < -0.5)
    raise ValueError("needs_integrator() needs a reference and plant data, or target data.")


def _check_options(
    integrator: Any,
    stability_radius: Any,
    objective: Any,
    loop: Any,
    max_iter: Any,
    rtol: Any,
    modulus_margin: Any,
) -> None:
    if integrator not in (True, False, "auto"):
        raise ValueError(f"`integrator` must be True, False or 'auto', got {integrator!r}.")
    if not (isinstance(stability_radius, int | float) and 0 < stability_radius < 1):
        raise ValueError(f"`stability_radius` must be in (0, 1), got {stability_radius!r}.")
    if objective not in ("interpolation", "model_matching"):
        raise ValueError(
            f"`objective` must be 'interpolation' or 'model_matching', got {objective!r}."
        )
    if loop not in (True, False, "auto"):
        raise ValueError(f"`loop` must be True, False or 'auto', got {loop!r}.")
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
        raise ValueError(f"`max_iter` must be a positive integer, got {max_iter!r}.")
    if not (isinstance(rtol, int | float) and 0 < rtol < 1):
        raise ValueError(f"`rtol` must be in (0, 1), got {rtol!r}.")
    if not (isinstance(modulus_margin, int | float) and 0 <= modulus_margin < 1):
        raise ValueError(f"`modulus_margin` must be in [0, 1), got {modulus_margin!r}.")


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
    integrator: bool | Literal["auto"] = "auto",
    strictly_proper: bool = False,
    stability_radius: float = 0.98,
    weight: str | ArrayLike = "relative",
    objective: Literal["interpolation", "model_matching"] = "interpolation",
    loop: bool | Literal["auto"] = "auto",
    centrals: Sequence[tuple[str, ct.LTI | Callable[[], ct.LTI]]] = (),
    feedthrough: ArrayLike | None = None,
    max_iter: int = 30,
    rtol: float = 2e-3,
    solver_options: dict[str, Any] | None = None,
    loop_grid_size: int = 2000,
    parametrization: Literal["reflection", "polar"] = "reflection",
    hessian: Literal["exact", "gauss-newton"] = "exact",
    modulus_margin: float = DEFAULT_MODULUS_MARGIN,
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
    plant : FrequencyData, optional
        Continuous plant data for the closed-loop condition; they should reach
        beyond Nyquist (else the loop guarantee is approximate and a
        `LoopGuaranteeWarning` is issued).
    plant_grid, reference_grid : FrequencyData, optional
        Discrete plant and reference on the target grid (for
        ``weight="model_matching"`` and ``objective="model_matching"``).
    reference : control.LTI, optional
        Reference model, for ``integrator="auto"``.
    integrator : bool or "auto"
        Fix the factor ``z − 1``; "auto": when the reference has unit static
        gain and the plant a finite one.
    strictly_proper : bool
        Numerator of degree ``order − 1`` (one sample of computation delay).
    stability_radius : float
        Free controller poles inside ``|z| <= stability_radius`` (the integrator
        excepted).
    weight : {"relative", "uniform", "model_matching"} or array
        ``w_i``, see :func:`.problem.resolve_weight`.
    objective : {"interpolation", "model_matching"}
        Fit the controller data, or the loop ``T = P_d K/(1 + P_d K)`` to ``M``.
    loop : bool or "auto"
        Impose the closed-loop condition ("auto": when `plant` is given).
    centrals : sequence of (name, controller or callable)
        Stabilising candidates for the loop central, in order of preference
        (callables are evaluated only when needed).
    max_iter, rtol : int, float
        Convex iterations and their stopping rule: stop when the best objective
        decreased by less than ``rtol`` (relative) over the last 3 iterations.
    solver_options : dict, optional
        Passed to Clarabel (convex) or IPOPT (nonlinear, keys without the
        ``ipopt.`` prefix accepted).
    loop_grid_size : int
        Dense grid over ``(0, π/T)`` for the a posteriori loop check (a quarter
        of it carries the constraint).
    parametrization : {"reflection", "polar"}
        Denominator of the nonlinear method: reflection coefficients of
        second-order sections, or radius/angle of its roots (both stable inside
        ``stability_radius`` by their bounds).
    hessian : {"exact", "gauss-newton"}
        Objective Hessian given to IPOPT by the nonlinear method.
    modulus_margin : float
        Robustness of the loop, ``min |1 + P_d K| >= m`` on the loop grid (``1/m``
        bounds the peak sensitivity; 0.5 is the classical 6 dB). The refinement
        imposes ``min(m, 0.99 × the margin of the stabilising central controller)``
        throughout: it never makes the loop less robust than its start or than
        ``m``. 0 disables it.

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
    if not target.issiso:
        raise NotImplementedError("refine() handles SISO controllers.")
    if method not in ("convex", "nonlinear"):
        raise ValueError(f"`method` must be 'convex' or 'nonlinear', got {method!r}.")
    _check_options(integrator, stability_radius, objective, loop, max_iter, rtol, modulus_margin)
    T = target.sampling_time
    if integrator == "auto":
        if reference is not None and plant is not None:
            integrator = needs_integrator(reference, plant)
        else:
            integrator = needs_integrator(target=target)
    fixed = np.array([1.0, -1.0]) if integrator else np.array([1.0])
    if order < fixed.size - 1 or order < 1:
        raise ValueError(f"`order` = {order} leaves no room for the integrator.")
    structure = Structure(order=int(order), fixed=fixed, strictly_proper=bool(strictly_proper))
    weights = resolve_weight(weight, target, plant_grid, reference_grid)

    loop_on = plant is not None if loop == "auto" else bool(loop)
    loop_plant, loop_exact, reasons = None, False, []
    if loop_on:
        if plant is None:
            raise ValueError("`loop=True` needs the continuous plant data `plant`.")
        plant = as_frequency_data(plant, "plant", continuous=True)
        loop_plant, loop_exact, reasons = build_loop_plant(
            plant, T, n=loop_grid_size, feedthrough=feedthrough
        )
        if not loop_exact:
            warnings.warn(
                "the closed-loop stability guarantee is approximate: " + "; ".join(reasons),
                LoopGuaranteeWarning,
                stacklevel=2,
            )
    problem = Problem(
        target=target,
        structure=structure,
        weights=weights,
        objective=objective,
        stability_radius=float(stability_radius),
        plant_grid=plant_grid,
        reference_grid=reference_grid,
        loop_plant=loop_plant,
        loop_exact=loop_exact,
        loop_reasons=reasons,
    )

    # is the initial controller itself admissible (so that nothing worse is returned)?
    j_init = problem.objective_of(initial)
    # (it must also have the requested structure: order, integrator, properness)
    init_ok = fits_structure(initial, structure) and problem.poles_ok(initial)[0]
    if init_ok and loop_on:
        init_ok = problem.loop_ok(initial).stable

    # stabilising central controllers for the loop condition
    central_list: list[tuple[str, ct.LTI]] = []
    if loop_on:
        for name, cand in centrals:
            k = cand() if callable(cand) and not isinstance(cand, ct.LTI) else cand
            if k is not None and problem.loop_ok(k).stable:
                central_list.append((name, k))
                break
        if not central_list:
            names = ", ".join(n for n, _ in centrals) or "none given"
            raise RefinementError(
                "no controller stabilises the loop on these data to start from "
                f"(tried: {names}); pass a stabilising `initial=` controller."
            )

    conv = solve_convex(
        problem,
        initial_poles(initial, structure, stability_radius),
        central_list,
        initial,
        best_initial=j_init if init_ok else np.inf,
        max_iter=max_iter,
        rtol=rtol,
        modulus_margin=float(modulus_margin) if loop_on else 0.0,
        solver_options=solver_options if method == "convex" else None,
    )
    history = list(conv.history)
    iterations = conv.iterations
    solve_time = conv.solve_time
    status = conv.status
    solver = "CLARABEL"
    best, j_best = conv.controller, conv.objective
    if method == "nonlinear" and best is not None:
        x0 = structure_parameters(best, structure)
        nl = solve_nonlinear(
            problem,
            x0,
            best,
            loop=loop_on,
            parametrization=parametrization,
            hessian=hessian,
            modulus_margin=conv.margin,
            solver_options=solver_options,
        )
        solver = "CLARABEL+IPOPT"
        solve_time += nl.solve_time
        iterations += max(nl.iterations, 0)
        history.append(nl.objective)
        status = nl.status
        if nl.status in FAILED:
            raise RefinementError(f"IPOPT failed: {nl.status}.")
        if nl.status not in ACCEPTED:
            warnings.warn(
                f"IPOPT stopped early ({nl.status}); the result is the best verified point.",
                RefinementWarning,
                stacklevel=2,
            )
        k_nl = ct.ss(problem.controller(nl.x))
        ok = problem.poles_ok(k_nl)[0]
        if ok and loop_on:
            chk_nl = problem.loop_ok(k_nl)
            ok = chk_nl.stable and chk_nl.modulus_margin >= 0.95 * conv.margin
        j_nl = problem.objective_of(k_nl)
        if ok and j_nl < j_best:
            best, j_best = k_nl, j_nl
        elif not ok:
            status += " (IPOPT point failed the a posteriori check; convex result kept)"
    elif status == "max_iter":
        warnings.warn(
            f"the convex iterations stopped at max_iter={max_iter} before the relative "
            f"decrease fell below rtol={rtol}.",
            RefinementWarning,
            stacklevel=2,
        )
    elif status.startswith("stopped"):
        warnings.warn(
            f"the convex iterations {status}; the result is the best verified iterate.",
            RefinementWarning,
            stacklevel=2,
        )
    if best is None:
        if not init_ok:
            raise RefinementError(f"the refinement found no admissible controller ({status}).")
        warnings.warn(
            "the refinement did not improve on the initial controller; it is returned.",
            RefinementWarning,
            stacklevel=2,
        )
        best = initial if isinstance(initial, ct.StateSpace) else ct.ss(initial)
        status += " (initial controller kept)"
    sys = best if isinstance(best, ct.StateSpace) else ct.ss(best)
    ctrl = to_transfer_function(sys)
    chk = problem.loop_ok(sys) if loop_on else None
    _, rad, _ = problem.poles_ok(sys)
    poles = np.atleast_1d(ct.poles(sys))
    guarantees = {
        "controller_poles": (
            f"free poles inside |z| <= {stability_radius} (max {rad:.6f}, verified from the "
            "eigenvalues)" + ("; integrator exactly at z = 1" if integrator else "")
        ),
    }
    if not loop_on:
        guarantees["loop"] = "not constrained (no plant data given)"
    elif loop_exact:
        guarantees["loop"] = (
            f"constrained on {problem.loop_points.size} frequencies over (0, π/T) with the "
            f"discrete plant from the data, verified a posteriori on {loop_plant.nfreq} "
            f"(winding number; modulus margin {chk.modulus_margin:.3g}, imposed "
            f">= {conv.margin:.3g})"
        )
    else:
        guarantees["loop"] = "approximate: " + "; ".join(reasons)
    k_resp = problem.response(sys)
    return RefinementResult(
        system=sys,
        controller=ctrl,
        method=method,
        structure=structure,
        objective=objective,
        weights=weights,
        initial_objective=j_init,
        final_objective=problem.objective_of(sys),
        history=history,
        iterations=iterations,
        status=status,
        solver=solver,
        solve_time=solve_time,
        run_time=time.perf_counter() - t_start,
        error=np.abs(k_resp - target.siso) / np.abs(target.siso),
        poles=poles,
        stability_radius=float(stability_radius),
        guarantees=guarantees,
        loop_check=chk,
        central=conv.central,
    )
