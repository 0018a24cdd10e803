"""IPOPT through CasADi: the options, the statuses and one solve, for both nonlinear
models (:mod:`.nonlinear` for SISO and several plants, :mod:`.mimo_nonlinear`).

The options warm-start IPOPT at the convex solution (no bound push, a small barrier,
the adaptive barrier update) and keep the box bounds strictly (``bound_relax_factor =
0``: the poles stay inside ``ρ`` at every iterate); an iteration callback stops IPOPT
when its objective no longer moves (:data:`STATIONARY_RTOL`), which is convergence in
value (``"Stationary_Objective"``).
"""

from __future__ import annotations

import time
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "ACCEPTED",
    "FAILED",
    "STATIONARY_RTOL",
    "STATIONARY_WINDOW",
    "ipopt_options",
    "ipopt_status",
    "run_ipopt",
]

#: IPOPT return statuses: converged (to tolerance, or as far as the numerics allow).
#: Any status in neither tuple (iteration or time limits, ...) is an early stop: the
#: result is kept if it is better, with a warning.
ACCEPTED = (
    "Solve_Succeeded",
    "Solved_To_Acceptable_Level",
    "Search_Direction_Becomes_Too_Small",
    "Stationary_Objective",
)
#: an objective unchanged to this relative amount over :data:`STATIONARY_WINDOW`
#: iterations is convergence in value: IPOPT is stopped there (an iteration callback) and
#: the status is ``"Stationary_Objective"`` (measured: the flexible transmission at order
#: 8 reached its optimum to 8 digits by iteration 130 while the dual infeasibility of
#: its objective hovered between 1e-6 and 1e-2, above every IPOPT tolerance; run on, the
#: iterates of one start diverged at iteration 199 and the retry ended worse than the
#: start)
STATIONARY_RTOL = 1e-8
STATIONARY_WINDOW = 30
#: failures: an error
FAILED = (
    "Infeasible_Problem_Detected",
    "Restoration_Failed",
    "Diverging_Iterates",
    "Error_In_Step_Computation",
    "Invalid_Number_Detected",
    "Not_Enough_Degrees_Of_Freedom",
    "Invalid_Problem_Definition",
    "Invalid_Option",
    "Internal_Error",
    "Unrecoverable_Exception",
    "Insufficient_Memory",
)


class _Stationary(ca.Callback):
    """IPOPT's iteration callback: stop when the objective no longer moves
    (:data:`STATIONARY_RTOL` over :data:`STATIONARY_WINDOW` iterations)."""

    def __init__(self, nx: int, ng: int) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng = nx, ng
        self.values: list[float] = []
        self.stopped = False
        self.construct("hlddc_stationary", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int):
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        f = float(arg[ca.nlpsol_out().index("f")])
        self.values.append(f)
        tail = self.values[-STATIONARY_WINDOW:]
        if len(self.values) > STATIONARY_WINDOW and (
            max(tail) - min(tail) <= STATIONARY_RTOL * max(1.0, abs(f))
        ):
            self.stopped = True
            return [1]
        return [0]


def ipopt_status(stats: dict) -> str:
    """IPOPT's return status, ``"Stationary_Objective"`` for an iteration limit reached
    with an objective that no longer moves (:data:`STATIONARY_RTOL`).

    Parameters
    ----------
    stats : dict
        ``solver.stats()`` of a CasADi ``nlpsol``.

    Returns
    -------
    str
    """
    status = str(stats.get("return_status", "unknown"))
    if stats.get("stationary"):
        return "Stationary_Objective"
    obj = np.asarray(stats.get("iterations", {}).get("obj", []), dtype=float)
    if status == "Maximum_Iterations_Exceeded" and obj.size > STATIONARY_WINDOW:
        tail = obj[-STATIONARY_WINDOW:]
        if np.ptp(tail) <= STATIONARY_RTOL * max(1.0, float(np.max(np.abs(tail)))):
            return "Stationary_Objective"
    return status


def ipopt_options(solver_options: dict[str, Any] | None) -> dict[str, Any]:
    """The CasADi/IPOPT options of a refinement, the user's on top.

    Parameters
    ----------
    solver_options : dict or None
        IPOPT options, with or without the ``ipopt.`` prefix.

    Returns
    -------
    dict
    """
    opts = {
        "ipopt.print_level": 0,
        "print_time": False,
        "ipopt.sb": "yes",
        "ipopt.max_iter": 500,
        "ipopt.tol": 1e-8,
        "ipopt.acceptable_tol": 1e-6,
        "ipopt.acceptable_iter": 10,
        # the poles stay inside ρ at every iterate: no relaxation of the bounds
        "ipopt.bound_relax_factor": 0.0,
        "ipopt.honor_original_bounds": "yes",
        "ipopt.constr_viol_tol": 1e-9,
        # warm start: the convex solution has parameters close to their bounds and
        # loop constraints close to active; IPOPT's default bound push (1e-2) and
        # barrier (0.1) would first throw the start far away from them
        "ipopt.warm_start_init_point": "yes",
        "ipopt.bound_push": 1e-9,
        "ipopt.bound_frac": 1e-9,
        "ipopt.warm_start_bound_push": 1e-9,
        "ipopt.warm_start_bound_frac": 1e-9,
        "ipopt.warm_start_slack_bound_push": 1e-9,
        "ipopt.warm_start_slack_bound_frac": 1e-9,
        "ipopt.mu_init": 1e-6,
        # the adaptive barrier update: equal or better on every case measured (flexible
        # transmission, tracking objective: 32 iterations against 163, and it solves
        # cases the monotone update declared infeasible from a feasible start)
        "ipopt.mu_strategy": "adaptive",
    }
    opts.update({k if "." in k or k == "print_time" else f"ipopt.{k}": v
                 for k, v in (solver_options or {}).items()})  # fmt: skip
    return opts


def run_ipopt(
    name: str, nlp: Any, x0: NDArray, lbx: NDArray, ubx: NDArray, options: dict[str, Any]
) -> tuple[NDArray, dict, float]:
    """Build IPOPT on a program (``nlp.x``, ``nlp.objective``, ``nlp.g >= nlp.lbg``) and
    solve it from `x0` within the bounds: (solution, IPOPT's statistics, time in s).

    Parameters
    ----------
    name : str
        The solver's name.
    nlp : object
        The program: ``x``, ``objective``, ``g`` (CasADi) and ``lbg``.
    x0, lbx, ubx : ndarray
        Start and bounds.
    options : dict
        CasADi/IPOPT options (:func:`_ipopt_options`).

    Returns
    -------
    tuple
    """
    stop = _Stationary(int(nlp.x.shape[0]), int(nlp.g.shape[0]))
    options = {**options, "iteration_callback": stop}
    solver = ca.nlpsol(name, "ipopt", {"x": nlp.x, "f": nlp.objective, "g": nlp.g}, options)
    t0 = time.perf_counter()
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=nlp.lbg, ubg=np.inf)
    dt = time.perf_counter() - t0
    return np.asarray(sol["x"]).ravel(), {**solver.stats(), "stationary": stop.stopped}, dt
