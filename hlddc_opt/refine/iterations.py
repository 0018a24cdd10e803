"""What the SISO and MIMO convex refinements share: the Sanathanan–Koerner iterations.

Each convex route (:mod:`.convex` for SISO, :mod:`.mimo_convex` for square MIMO) writes
the controller relative to its current poles, solves one convex program per iteration
(:class:`~.conic.ConicProgram`, Clarabel) and moves the basis to the iterate's poles.
What does not depend on the parametrisation lives here, written once:

* the program's conditioning: column scaling, a Tikhonov term and the QR factor of the
  least-squares objective (:class:`Whitening`);
* the first solve from the first stabilising central for which the program is feasible,
  with the modulus margin it can carry (:func:`first_solve`);
* the iterations themselves, with the exact verification of every iterate, the repair
  of the condition grids (cutting planes, a denser loop grid) and the best verified
  iterate kept (:func:`run_iterations`, over an :class:`Iterations` state);
* their outcome (:class:`ConvexOutcome`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import NDArray

from ..exceptions import RefinementError
from .problem import BOUND_TOL, ConditionGrids

__all__ = [
    "MAX_REPAIRS",
    "ConvexOutcome",
    "Iterations",
    "Whitening",
    "first_solve",
    "run_iterations",
    "stack_real",
]

MAX_REPAIRS = 10
#: improvements of the objective below this fraction of the zero controller's are noise
NOISE = 1e-14
#: the feasibility phase: at most this many relaxed programs, stopped when the slack
#: fell by less than this fraction over three of them
FEASIBLE_MAX = 30
FEASIBLE_RTOL = 0.05


@dataclass
class ConvexOutcome:
    """What the convex iterations found.

    Attributes
    ----------
    controller : control.StateSpace or None
        The best verified iterate (None if none beat the admissible start).
    objective : float
        Its objective (or that of the admissible start).
    history : list of float
        Objective of each verified iterate.
    iterations : int
        Programs solved.
    status : str
        ``"converged"``, ``"max_iter"`` or ``"stopped: ..."``.
    solve_time : float
        Time in Clarabel (s).
    central : str
        Name of the first loop central for which the program was feasible.
    margin : float
        The modulus margin imposed.
    margin_floor : float
        The smallest margin on the whole loop grid an accepted point may have
        (:attr:`Iterations.margin_floor`).
    grids : ConditionGrids
        The condition grids as the iterations left them (the nonlinear method and
        the guarantees use the same loop points).
    """

    controller: ct.StateSpace | None
    objective: float
    history: list = field(default_factory=list)
    iterations: int = 0
    status: str = ""
    solve_time: float = 0.0
    central: str = ""
    margin: float = 0.0
    margin_floor: float = 0.0
    grids: ConditionGrids = field(default_factory=ConditionGrids)


def stack_real(m: NDArray) -> NDArray:
    """Complex rows as real ones: ``[Re m; Im m]``.

    Parameters
    ----------
    m : ndarray
        Complex rows.

    Returns
    -------
    ndarray
    """
    return np.vstack([m.real, m.imag])


class Whitening:
    """The least-squares objective ``‖A x − b‖²`` in whitened coordinates ``y``.

    Columns scaled to unit norm (``x = s ⊙ x̂``), then a Tikhonov term
    ``μ‖x̂ − x̂_ref‖²`` with ``μ = 1e-5 ‖Â‖``: it bounds ``cond(R)`` by about 1e5 and so
    the amplification of the solver's tolerance when ``x = R⁻¹ y`` is formed (the
    weighted fit reached cond 1e10 at small T and its solution broke the constraints;
    with μ = 1e-6 the 5e-9 tolerance still became a 2e-2 breach of the margin condition
    on the flexible transmission at T = 0.04); the directions it damps change the
    objective by < 0.1 % on both examples. With the QR factors of the stacked matrix,
    ``y = R x̂`` and the objective reads ``‖y − c‖²`` (plus a constant).

    Parameters
    ----------
    A : ndarray, shape (m, n)
    b : ndarray, shape (m,)
    x_ref : ndarray, shape (n,), optional
        The reference point of the regularisation (default 0).
    """

    def __init__(self, A: NDArray, b: NDArray, x_ref: NDArray | None = None) -> None:
        s = np.linalg.norm(A, axis=0)
        s[s == 0] = 1.0
        self.s = 1.0 / s
        A = A * self.s
        mu = 1e-5 * np.linalg.norm(A, 2)
        xr = np.zeros(A.shape[1]) if x_ref is None else x_ref / self.s
        A = np.vstack([A, mu * np.eye(A.shape[1])])
        b = np.concatenate([b, mu * xr])
        q, r = np.linalg.qr(A)
        sign = np.where(np.diag(r) < 0, -1.0, 1.0)
        self.R = r * sign[:, None]
        self.c = (q * sign[None, :]).T @ b

    def to_y(self, G: NDArray) -> NDArray:
        """Constraint rows ``G x`` as rows in ``y``: ``G S R⁻¹``."""
        return spla.solve_triangular(self.R, (G * self.s).T, trans="T").T

    def x_of(self, y: NDArray) -> NDArray:
        """The parameters ``x = s ⊙ R⁻¹ y``."""
        return self.s * spla.solve_triangular(self.R, y)


class Iterations:
    """The state of one run of the iterations: problem, options, condition grids, margin.

    The SISO and MIMO routes subclass it with their basis and program: ``solve(central)``
    (one program; returns the parameters or None, and the status), ``controller(x)`` (the
    iterate as a state space), ``free_roots(k, x)`` (its free poles), ``relocate(k, x,
    roots)`` (the next basis on the iterate's poles) and ``grid_changed()`` (the loop grid
    became denser).

    Parameters
    ----------
    problem : Problem or MimoProblem
        The refinement problem (:class:`~hlddc_opt.refine.problem.ProblemBase`).
    opts : dict
        Clarabel options.
    """

    #: the backend has a relaxed program (:func:`find_feasible`)
    can_relax = False

    def __init__(self, problem: Any, opts: dict) -> None:
        self.problem = problem
        self.opts = opts
        self.grids = ConditionGrids()
        self.margin = 0.0
        #: the margin is the user's (imposed as asked, checked within BOUND_TOL) rather
        #: than the default one (lowered to what the central carries)
        self.hard_margin = False
        #: the slack of the last relaxed solve (:func:`find_feasible`)
        self.slack = 0.0
        self.solve_time = 0.0
        #: the objective's scale: the residual norm of the zero controller (set by the
        #: route; 1 until then)
        self.scale = 1.0

    def verify(self, x: NDArray) -> tuple[ct.StateSpace, bool, bool, NDArray]:
        """The iterate as a controller, and whether it passes the exact checks:
        (controller, poles ok, poles and loop ok, free poles)."""
        k = self.controller(x)
        roots = self.free_roots(k, x)
        ok_p = bool(np.all(np.abs(roots) <= self.problem.stability_radius * (1 + 1e-9)))
        chk = self.problem.loop_ok(k) if ok_p else None
        # stable, and the margin held between the condition points too (5 % slack; the
        # user's margin and the hard bounds within BOUND_TOL) on the whole loop grid
        ok_l = chk is None or (
            chk.winding_stable and self._margin_held(self.problem.checked_margin(k, chk))
        )
        if ok_p and ok_l:
            worst = self.problem.worst_bound(k)
            ok_l = worst is None or worst[1].value <= BOUND_TOL
        return k, ok_p, ok_p and ok_l, roots

    def _margin_held(self, margin: float) -> bool:
        """The margin on the whole grid is at the floor (and positive: with an uncertainty
        radius, every response in the discs stays off −1)."""
        return margin >= self.margin_floor and margin > 0

    @property
    def margin_floor(self) -> float:
        """The smallest modulus margin on the whole loop grid an iterate may have."""
        return self.margin / BOUND_TOL if self.hard_margin else 0.95 * self.margin

    @property
    def hard(self) -> bool:
        """Whether the run carries hard bounds or the user's margin (which a feasibility
        phase may reach when no central meets them)."""
        parts = getattr(self.problem, "parts", (self.problem,))
        return self.hard_margin or any(
            getattr(p, "bounds", None) or getattr(p, "loop_radius", None) is not None
            for p in parts
        )

    def repair(self, ok_poles: bool, roots: NDArray) -> str | None:
        """A condition held on its points but not between them: cut the escaped roots
        off (controller) or densify the loop grid. Returns why it cannot, or None."""
        problem = self.problem
        if not ok_poles:
            if not self.grids.add_cuts(roots, problem.stability_radius, problem.rc):
                return "stopped: no room left for cutting planes"
            return None
        if self.grids.loop_stride == 1:
            return "stopped: the loop condition failed on the full loop grid"
        self.grids.loop_stride = max(1, self.grids.loop_stride // 2)
        self.grid_changed()
        return None

    def grid_changed(self) -> None:
        """Called when the loop grid became denser (a program of fixed size is rebuilt)."""

    def controller(self, x: NDArray) -> ct.StateSpace:
        raise NotImplementedError

    def free_roots(self, k: ct.StateSpace, x: NDArray) -> NDArray:
        raise NotImplementedError

    def solve(self, central: ct.LTI, relax: bool = False) -> tuple[NDArray | None, str]:
        raise NotImplementedError

    def relocate(self, k: ct.StateSpace, x: NDArray, roots: NDArray) -> None:
        raise NotImplementedError


def first_solve(
    it: Iterations,
    centrals: Iterable[tuple[str, ct.LTI]],
    modulus_margin: float,
    hard_margin: bool = False,
) -> tuple[NDArray, ct.LTI, str]:
    """The first program, from the first central controller for which it is feasible.

    The default margin imposed at every iteration is ``min(m, 0.99 × the first
    central's)``, so that the central and every later iterate (the next centrals) are
    feasible; the user's margin (`hard_margin`) is imposed as asked. When the hard
    bounds or the user's margin make the program infeasible from every central, a
    feasibility phase looks for a controller that meets them (:func:`find_feasible`).

    Parameters
    ----------
    it : Iterations
        The run's state.
    centrals : iterable of (name, controller)
        Stabilising controllers, in order (evaluated one at a time).
    modulus_margin : float
        The margin asked for (0: none).
    hard_margin : bool, optional
        The margin is the user's.

    Returns
    -------
    x : ndarray
        The first solution.
    central : control.LTI
        Its central.
    name : str
        The central's name.

    Raises
    ------
    RefinementError
        Infeasible (or a failed solve) from every central, and no controller found that
        meets the hard bounds.
    """
    tried = []
    first = None
    for name, cand in centrals:
        impose_margin(it, cand, modulus_margin, hard_margin)
        x, status = it.solve(cand)
        tried.append(f"{name}: {status}")
        if x is not None:
            return x, cand, name
        first = first or (name, cand)
    if first is not None and it.hard and it.can_relax:
        return find_feasible(it, *first)
    raise RefinementError(
        "the convex refinement is infeasible from every stabilising central controller "
        f"({'; '.join(tried)})."
    )


def impose_margin(it: Iterations, central: ct.LTI, modulus_margin: float, hard: bool) -> None:
    """The margin the iterations impose from `central` (:func:`first_solve`): the user's
    as asked (`hard`), else ``min(m, 0.99 × the central's)``."""
    it.hard_margin = hard and modulus_margin > 0
    if it.hard_margin or modulus_margin <= 0:
        it.margin = modulus_margin
    else:
        it.margin = min(modulus_margin, 0.99 * it.problem.margin_of(central, it.grids.loop_stride))


def find_feasible(it: Iterations, name: str, central: ct.LTI) -> tuple[NDArray, ct.LTI, str]:
    """The feasibility phase: from `central`, iterations that minimise the violation of
    the hard bounds (and of the user's margin) while keeping the loop stable.

    Each relaxed program (``solve(central, relax=True)``) lowers the slack ``s`` of the
    bound cones with the plain loop condition kept; its solution, verified (free poles,
    the loop's winding), becomes the next central and basis, from which the program
    proper is tried. Stops when that program is feasible, when the slack no longer
    falls by :data:`FEASIBLE_RTOL` over three steps, or after :data:`FEASIBLE_MAX`.

    Returns
    -------
    x, central, name
        As :func:`first_solve`.

    Raises
    ------
    RefinementError
        No controller found that meets the bounds: the closest one's worst bound (the
        bound, the plant, the frequency and the value) or margin, in the message.
    """
    problem = it.problem
    history: list[float] = []
    closest: tuple[float, ct.LTI] | None = None
    why = f"stopped after {FEASIBLE_MAX} steps"
    for _ in range(FEASIBLE_MAX):
        x, status = it.solve(central, relax=True)
        if x is None:
            why = f"the relaxed program failed ({status})"
            break
        k = it.controller(x)
        roots = it.free_roots(k, x)
        chk = problem.loop_ok(k)
        if not problem.poles_ok(k)[0] or (chk is not None and not chk.winding_stable):
            if it.repair(problem.poles_ok(k)[0], roots) is not None:
                why = "an iterate failed the a posteriori check"
                break
            continue
        excess = _excess(it, k)
        if closest is None or excess < closest[0]:
            closest = (excess, k)
        it.relocate(k, x, roots)
        central = k
        y, _ = it.solve(central)
        if y is not None:
            return y, central, f"{name} (after a feasibility phase)"
        history.append(it.slack)
        if len(history) > 3 and history[-4] - history[-1] <= FEASIBLE_RTOL * history[-4]:
            why = "the violation stopped decreasing"
            break
    raise RefinementError(_infeasible_message(it, closest, why))


def _excess(it: Iterations, k: ct.LTI) -> float:
    """How far `k` is from the hard bounds: the worst ``|W X|`` over 1 and the user's
    margin over the loop's (1 when both hold)."""
    worst = it.problem.worst_bound(k)
    out = worst[1].value if worst is not None else 0.0
    chk = it.problem.loop_ok(k)
    if it.hard_margin or it.problem.robust_margin(k) is not None:
        margin = it.problem.checked_margin(k, chk)
        floor = it.margin if it.hard_margin else 0.0
        out = max(out, floor / margin if margin > 0 else np.inf)
    return out


def _infeasible_message(it: Iterations, closest: tuple | None, why: str) -> str:
    head = "no controller of this structure found that meets the hard bounds"
    if closest is None:
        return f"{head} ({why})."
    k = closest[1]
    parts = []
    worst = it.problem.worst_bound(k)
    if worst is not None:
        i, b = worst
        parts.append(f"{b.what} <= 1 is {b.value:.4g} at {b.omega:.4g} rad/s on plant {i}")
    if it.hard_margin:
        mm = it.problem.checked_margin(k, it.problem.loop_ok(k))
        parts.append(f"the modulus margin {it.margin:g} asked for is {mm:.4g}")
    robust = it.problem.robust_margin(k)
    if robust is not None and robust <= 0:
        parts.append(
            "a response within the data's uncertainty discs (std_radius) reaches −1: "
            f"min(|1 + P_d K| − r|K|) = {robust:.4g}"
        )
    return (
        f"{head} ({why}); the closest controller found: "
        + "; ".join(parts)
        + ". Relax the bound, or try a higher order or another reference; a bound may be "
        "out of reach of every controller (Bode's sensitivity integral: |S| >= 1 "
        "somewhere)."
    )


def run_iterations(
    it: Iterations,
    out: ConvexOutcome,
    x: NDArray,
    central: ct.LTI,
    objective_of: Callable[[ct.StateSpace], float],
    max_iter: int,
    rtol: float,
) -> ConvexOutcome:
    """The linearised (Sanathanan–Koerner) iterations from a first solution `x`.

    `it` verifies an iterate, repairs the condition grids, solves from a central and
    moves the basis; `out` records the best verified controller, the history and the
    status. Stops on a relative decrease below `rtol` over three iterations, at
    `max_iter`, on a failed solve or on an iterate the grids cannot be repaired for.

    Parameters
    ----------
    it : Iterations
        The run's state.
    out : ConvexOutcome
        Filled in and returned.
    x : ndarray
        The first solution.
    central : control.LTI
        Its central.
    objective_of : callable
        ``J`` of a controller.
    max_iter : int
        Iteration limit.
    rtol : float
        Relative decrease over three iterations below which the iterations stop.

    Returns
    -------
    ConvexOutcome
    """
    best_hist: list[float] = []
    repairs = n = 0
    while True:
        n += 1
        k, ok_p, ok, info = it.verify(x)
        if not ok and repairs < MAX_REPAIRS:
            repairs += 1
            why = it.repair(ok_p, info)
            if why is not None:
                out.status = why
                break
            x, status = it.solve(central)
            if x is None:
                out.status = f"stopped: {status} after repairing the condition grids"
                break
            continue
        j = objective_of(k)
        out.history.append(j)
        # an improvement below the rounding level of the objective is none (an exact
        # start, J ~ 1e-23, "improved" by rounding noise is the start)
        if ok and j < out.objective - NOISE * it.scale**2:
            out.controller, out.objective = k, j
        if not ok:
            out.status = "stopped: an iterate failed the a posteriori check"
            break
        if n >= max_iter:
            out.status = "max_iter"
            break
        best_hist.append(min(j, best_hist[-1]) if best_hist else j)
        # stop on relative decrease: the best value gained less than rtol in 3 iterations
        if len(best_hist) > 3 and best_hist[-4] - best_hist[-1] <= rtol * best_hist[-1]:
            out.status = "converged"
            break
        it.relocate(k, x, info)
        central = k
        x, status = it.solve(central)
        if x is None:
            out.status = f"stopped: solver returned {status}"
            break
    out.iterations, out.solve_time = n, it.solve_time
    return out


def solve_iterations(
    it: Iterations,
    centrals: Iterable[tuple[str, ct.LTI]],
    objective_of: Callable[[ct.StateSpace], float],
    *,
    best_initial: float,
    max_iter: int,
    rtol: float,
    modulus_margin: float,
    hard_margin: bool = False,
    exact_start: bool = False,
) -> ConvexOutcome:
    """The first solve, then the iterations (:func:`first_solve`, :func:`run_iterations`).

    Parameters
    ----------
    it : Iterations
        The run's state (SISO or MIMO).
    centrals : iterable of (name, controller)
        Stabilising controllers to try, in order, as the first loop central.
    objective_of : callable
        ``J`` of a controller.
    best_initial : float
        Objective of the initial controller when it is admissible: no iterate worse
        than it is returned.
    max_iter, rtol : int, float
        See :func:`run_iterations`.
    modulus_margin : float
        Target ``m`` of ``min σ_min(I + P_d K)`` on the loop grid.
    hard_margin : bool, optional
        `modulus_margin` is the user's (imposed as asked).
    exact_start : bool, optional
        The admissible initial controller already meets the objective to the rounding
        level (:data:`EXACT_START`): no program is solved, the outcome keeps it.

    Returns
    -------
    ConvexOutcome

    Raises
    ------
    RefinementError
        The first program is infeasible from every central.
    """
    out = ConvexOutcome(controller=None, objective=best_initial, grids=it.grids)
    if exact_start:
        out.central, central = next(iter(centrals))
        impose_margin(it, central, modulus_margin, hard_margin)
        out.margin, out.margin_floor = it.margin, it.margin_floor
        out.status = "converged: the initial controller is exact to the rounding level"
        return out
    x, central, out.central = first_solve(it, centrals, modulus_margin, hard_margin)
    out.margin, out.margin_floor = it.margin, it.margin_floor
    return run_iterations(it, out, x, central, objective_of, max_iter, rtol)
