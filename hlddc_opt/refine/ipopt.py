"""IPOPT through CasADi: the options, the statuses and the solves, for both nonlinear
models (:mod:`.nonlinear` for SISO and several plants, :mod:`.mimo_nonlinear`).

A program whose data are parameters (:class:`ProgramData`) is built once
(:class:`Program`) and kept for the latest :data:`CACHE_SIZE` structures
(:func:`cached`): a design with the structure and data shapes of a recent one re-solves
it on its own data, bitwise as a fresh build.

The options warm-start IPOPT at the convex solution (no bound push, a small barrier,
the adaptive barrier update) and keep the box bounds strictly (``bound_relax_factor =
0``: the poles stay inside ``ρ`` at every iterate); an iteration callback stops IPOPT
when its objective no longer moves (:data:`STATIONARY_RTOL`), which is convergence in
value (``"Stationary_Objective"``).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .._memo import Kept

__all__ = [
    "ACCEPTED",
    "CACHE_SIZE",
    "FAILED",
    "STATIONARY_RTOL",
    "STATIONARY_WINDOW",
    "Program",
    "ProgramData",
    "cached",
    "ipopt_options",
    "ipopt_status",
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


class ProgramData:
    """A program's numeric data, in order: real arrays by name (a complex array as its
    real and imaginary parts), and CasADi symbols of the same shapes (:meth:`symbols`).

    The expression graph is built on the symbols alone, so that it is the same for any
    data of the same shapes (:func:`cached`).

    Parameters
    ----------
    prefix : str, optional
        Of the symbols' names (one program's data among several, e.g. one plant's).
    """

    def __init__(self, prefix: str = "") -> None:
        self.prefix = prefix
        self.values: dict[str, NDArray] = {}
        self.syms: dict[str, Any] = {}

    def put(self, name: str, values: Any, pair: bool = False) -> None:
        """Add `values`: real, or complex (or with `pair`, real as complex) as ``name.re``
        and ``name.im``."""
        v = np.asarray(values)
        if v.ndim == 0:
            v = v.reshape(1)
        if pair or np.iscomplexobj(v):
            self.values[f"{name}.re"] = np.ascontiguousarray(v.real, dtype=float)
            self.values[f"{name}.im"] = np.ascontiguousarray(v.imag, dtype=float)
        else:
            self.values[name] = np.asarray(v, dtype=float)

    def _fixed(self, v: NDArray) -> bool:
        """An array of all 0, all 1 or all −1 stays a constant of the graph: CasADi
        simplifies its products and sums away (e.g. the tracking objective's ``a = 1``),
        and a symbol in its place would change the rounding of the derivatives."""
        return v.size > 0 and v.flat[0] in (0.0, 1.0, -1.0) and bool(np.all(v == v.flat[0]))

    def shapes(self) -> tuple:
        """The structure of the data: each array's name and shape, and the value of the
        arrays that stay constants (:meth:`_fixed`)."""
        return tuple(
            (k, v.shape, float(v.flat[0]) if self._fixed(v) else None)
            for k, v in self.values.items()
        )

    def symbols(self) -> list:
        """Make the symbols (a column for a 1-D array, a matrix for a 2-D one); the
        parameters among them, in the order of :meth:`vector`."""
        self.syms = {
            k: ca.MX(ca.DM(v)) if self._fixed(v) else ca.MX.sym(self.prefix + k, *v.shape)
            for k, v in self.values.items()
        }
        return [s for s in self.syms.values() if s.is_symbolic()]

    def vector(self) -> NDArray:
        """The parameters' values, in the order of :meth:`symbols`, each column-major
        (CasADi's)."""
        values = [v.ravel(order="F") for v in self.values.values() if not self._fixed(v)]
        return np.concatenate([np.zeros(0), *values])

    def r(self, name: str):
        return self.syms[name]

    def c(self, name: str) -> tuple:
        return self.syms[f"{name}.re"], self.syms[f"{name}.im"]


class Program:
    """IPOPT built on a program, to be solved again on new data.

    The program's data are CasADi parameters ``p`` (no constant of the data is in its
    expression graph), so that one build serves every solve whose data have the same
    shapes: the iterations of a design and the designs of a study (:func:`cached`).

    Parameters
    ----------
    name : str
        The solver's name.
    x, f, g, p : casadi.MX
        Variables, objective, constraints ``g >= lbg`` and parameters.
    options : dict
        CasADi/IPOPT options (:func:`ipopt_options`).
    extra : dict, optional
        Functions of the program kept with it (e.g. the numerator of a variable
        projection).
    """

    def __init__(
        self, name: str, x, f, g, p, options: dict[str, Any], extra: dict | None = None
    ) -> None:
        self.stop = _Stationary(int(x.shape[0]), int(g.shape[0]))
        options = {**options, "iteration_callback": self.stop}
        self.solver = ca.nlpsol(name, "ipopt", {"x": x, "f": f, "g": g, "p": p}, options)
        self.extra = extra or {}
        self.lock = threading.Lock()

    def solve(
        self, x0: NDArray, p: NDArray, lbx: NDArray, ubx: NDArray, lbg: NDArray
    ) -> tuple[NDArray, dict, float]:
        """Solve from `x0` with the parameters `p`: (solution, IPOPT's statistics, time in s)."""
        self.stop.values, self.stop.stopped = [], False
        t0 = time.perf_counter()
        sol = self.solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=np.inf)
        dt = time.perf_counter() - t0
        stats = {**self.solver.stats(), "stationary": self.stop.stopped}
        return np.asarray(sol["x"]).ravel(), stats, dt


#: how many built programs are kept
CACHE_SIZE = 8
#: programs built (:func:`cached`), the least recently used dropped first
_PROGRAMS = Kept(CACHE_SIZE)


def cached(key: Any, build: Callable[[], Program]) -> tuple[Program, bool]:
    """The program of `key`, built by `build` if not kept: ``(program, lock held)``.

    The caller releases ``program.lock`` after its solve when the second item is True. A
    program in use in another thread is not shared: a fresh one is built (not kept).

    Parameters
    ----------
    key : hashable
        Everything the program's expression graph depends on (its structure, its data's
        shapes, the options), not the data's values.
    build : callable
        Builds the program.

    Returns
    -------
    tuple
    """
    program = _PROGRAMS.get(key)
    if program is None:
        program = build()
        _PROGRAMS.put(key, program)
    if program.lock.acquire(blocking=False):
        return program, True
    return build(), False
