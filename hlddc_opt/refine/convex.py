"""Convex refinement: Sanathanan–Koerner iterations in a partial-fraction basis.

The controller is written relative to the current poles ``c_k`` (the central
polynomial ``D_c = Π (z − c_k)``), as in vector fitting (Gustavsen and Semlyen):

    K(z) = h(z)/σ(z),   h = δ + Σ_k β_k φ_k(z) + ν/(z − 1),   σ = 1 + Σ_k γ_k φ_k(z),

with ``φ_k`` the real partial fractions of the ``c_k`` (``1/(z − c)`` for a real pole,
``2(z − α)/|z − c|²`` and ``−2β/|z − c|²`` for a pair ``α ± jβ``) and the integrator
``ν/(z − 1)`` when ``F = z − 1``. Then ``D = D_c σ``, and each iteration is one convex
quadratic program (cvxpy, Clarabel) in ``x = (δ, β, ν, γ)``:

    min  Σ_i |w_i (h − Ψ σ)(z_i)|²                 (the SK-linearised error, σ_prev = 1)
    s.t. Re σ(ζ) >= ε on |ζ| = ρ_c                 (controller poles inside ρ_c)
         Re{φ̃(z)/φ̃_c(z)} >= ε on the unit circle   (the loop stays stable)

after which the poles move to the zeros of ``σ``, ``eig(A − b γᵀ)``, and the next
basis is built on them (the relocation makes ``σ_prev = 1``). The model-matching
objective linearises the same way, ``w (M σ + (M − 1) P h)/(1 + P K_prev)``.

Why this basis: at small T the poles crowd near ``z = 1`` and a polynomial in
monomial form loses all its digits there, so conditions like ``Re{D conj(D_c)} > 0``
become differences of rounding errors (measured: Clarabel's 1e-8 tolerance let
roots out by 1e-3). In the partial-fraction form every quantity is O(1) and the
controller comes out as a well-conditioned state space.

Each iterate is verified exactly (eigenvalues) and on the dense loop grid; a root
that slipped out between condition points is cut off (cutting planes) and the
iteration re-solved; the best verified iterate is returned, never one worse than a
verified initial controller.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import control as ct
import cvxpy as cp
import numpy as np
import scipy.linalg as spla
from numpy.typing import NDArray

from ..exceptions import RefinementError
from .problem import EPS_LOOP, EPS_POLE, ConditionGrids, Problem
from .structure import project_roots

__all__ = [
    "CLARABEL_RETRIES",
    "ConvexOutcome",
    "PartialFractions",
    "clarabel_solve",
    "solve_convex",
]

MAX_REPAIRS = 10
SEPARATION = 1e-3  # of the basis poles


def _separate(real: list[float]) -> list[float]:
    """Real poles at least SEPARATION apart; a pole too close to an outer one moves inward.

    Poles are placed from the outermost in; each goes to the first of ``q``,
    ``q − s·SEP``, ``q − 2s·SEP``, ... (``s`` its sign) that is SEPARATION away from those
    placed. Moving inward never takes a root of the central polynomial outside the
    condition circle, where it must stay for the argument principle.
    """
    placed: list[float] = []
    for q in sorted(real, key=abs, reverse=True):
        step = (np.sign(q) or 1.0) * SEPARATION
        cand = q
        while any(abs(cand - p) < SEPARATION * (1 - 1e-9) for p in placed):
            cand -= step
        placed.append(float(cand))
    return sorted(placed)


class PartialFractions:
    """Orthonormal rational basis with prescribed poles, closed under conjugation.

    Built from the real partial fractions ``(zI − A₀)⁻¹ b₀`` (``A₀`` block diagonal:
    ``[c]`` for a real pole, ``[[α, β], [−β, α]]`` with ``b₀ = (2, 0)`` for a pair
    ``α ± jβ``), then made orthonormal on the unit circle by the factor ``L`` of their
    controllability Gramian (``A₀ P A₀ᵀ − P + b₀b₀ᵀ = 0``, ``P = L Lᵀ``):
    ``φ = L⁻¹ (zI − A₀)⁻¹ b₀ = (zI − A)⁻¹ b`` with ``A = L⁻¹A₀L``, ``b = L⁻¹b₀``, the
    input-normal form (``A Aᵀ + b bᵀ = I``), as in orthonormal vector fitting. Plain
    partial fractions of clustered poles are nearly dependent (the least-squares
    matrix reached cond 1e13 at small T, and its solution broke the constraints).

    Parameters
    ----------
    poles : ndarray
        The prescribed poles, closed under conjugation.
    """

    def __init__(self, poles: NDArray) -> None:
        poles = np.atleast_1d(np.asarray(poles, dtype=complex))
        # (nearly) repeated poles have dependent partial fractions: a pair closer than
        # SEPARATION to the real axis becomes two real poles, real poles are kept
        # SEPARATION apart (this only moves the central polynomial a little)
        real = [p.real for p in poles if abs(p.imag) <= SEPARATION]  # both members
        pairs = [p for p in poles if p.imag > SEPARATION]
        real = _separate(real)
        self.real = np.array(real)
        self.pairs = np.array(pairs)
        n = len(real) + 2 * len(pairs)
        self.n = n
        A = np.zeros((n, n))
        b = np.zeros(n)
        for i, c in enumerate(real):
            A[i, i], b[i] = c, 1.0
        k = len(real)
        for p in pairs:
            A[k : k + 2, k : k + 2] = [[p.real, p.imag], [-p.imag, p.real]]
            b[k] = 2.0
            k += 2
        if n:
            gram = spla.solve_discrete_lyapunov(A, np.outer(b, b))
            lam, u = np.linalg.eigh((gram + gram.T) / 2)
            self.L = u * np.sqrt(np.clip(lam, 1e-300, None))  # P = L Lᵀ
            self.Linv = (u / np.sqrt(np.clip(lam, 1e-300, None))).T
        else:
            self.L = self.Linv = np.zeros((0, 0))
        self.A = self.Linv @ A @ self.L if n else A
        self.b = self.Linv @ b if n else b

    @property
    def poles(self) -> NDArray[np.complex128]:
        return np.concatenate([self.real, self.pairs, np.conj(self.pairs)]).astype(complex)

    def values(self, z: NDArray) -> NDArray[np.complex128]:
        """``φ(z)``, shape (N, n): closed-form partial fractions, then ``L⁻¹``."""
        z = np.asarray(z, dtype=complex)
        cols = [1.0 / (z - c) for c in self.real]
        for p in self.pairs:
            q = (z - p) * (z - np.conj(p))
            cols += [2 * (z - p.real) / q, -2 * p.imag / q]
        if not cols:
            return np.zeros((z.size, 0), dtype=complex)
        return np.stack(cols, axis=1) @ self.Linv.T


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
    status : str
        ``"converged"``, ``"max_iter"`` or ``"stopped: ..."``.
    solve_time : float
        Time in Clarabel (s).
    central : str
        Name of the first loop central for which the QP was feasible.
    margin : float
        The modulus margin imposed.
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
    grids: ConditionGrids = field(default_factory=ConditionGrids)


class _Layout:
    """Positions of ``δ, β, ν, γ`` in the parameter vector."""

    def __init__(self, problem: Problem) -> None:
        st = problem.structure
        self.proper = not st.strictly_proper
        self.integrator = st.integrator
        self.n = st.n_d
        self.n_h = int(self.proper) + self.n + int(self.integrator)
        self.size = self.n_h + self.n

    def h_matrix(self, basis: PartialFractions, z: NDArray) -> NDArray:
        """Columns of ``h`` at `z`: ``[1, φ, 1/(z − 1)]`` (as the structure has them)."""
        cols = []
        if self.proper:
            cols.append(np.ones((z.size, 1), dtype=complex))
        cols.append(basis.values(z))
        if self.integrator:
            cols.append((1.0 / (z - 1.0))[:, None])
        return np.hstack(cols)

    def realize(self, basis: PartialFractions, x: NDArray, dt: float) -> ct.StateSpace:
        """State space of ``K = h/σ``: ``A_K = A_h − b_h g_hᵀ``, ``C_K = c_h − δ g_h``."""
        i = 0
        delta = 0.0
        if self.proper:
            delta, i = float(x[0]), 1
        beta = x[i : i + self.n]
        i += self.n
        nu = x[i : i + 1] if self.integrator else np.zeros(0)
        gamma = x[self.n_h :]
        m = self.n + int(self.integrator)
        A = np.zeros((m, m))
        A[: self.n, : self.n] = basis.A
        b = np.zeros(m)
        b[: self.n] = basis.b
        if self.integrator:
            A[-1, -1], b[-1] = 1.0, 1.0
        c = np.concatenate([beta, nu])
        g = np.concatenate([gamma, np.zeros(int(self.integrator))])
        AK = A - np.outer(b, g)
        CK = c - delta * g
        return ct.ss(AK, b[:, None], CK[None, :], [[delta]], dt)


class _QP:
    """The parametrised QP, compiled once.

    The least-squares objective ``‖A x − b‖²`` is whitened with the QR factors of
    ``A``: in ``y = R x`` it reads ``‖y − Qᵀb‖²`` (plus a constant); the constraints
    become ``(G R⁻¹) y >= h`` with normalised rows.
    """

    def __init__(self, nx: int, n_pole: int, n_loop: int) -> None:
        self.y = cp.Variable(nx)
        self.c = cp.Parameter(nx)
        self.Gp = cp.Parameter((n_pole, nx))
        self.hp = cp.Parameter(n_pole)
        cons = [self.Gp @ self.y >= self.hp]
        self.has_loop = n_loop > 0
        if self.has_loop:
            # Re{Ĉ(σ + P h)} − m|σ| >= ε/|C|: a second-order cone per loop point
            self.Gl = cp.Parameter((n_loop, nx))
            self.hl = cp.Parameter(n_loop)
            self.Sr = cp.Parameter((n_loop, nx))
            self.sr = cp.Parameter(n_loop)
            self.Si = cp.Parameter((n_loop, nx))
            # m|σ| = |m σ|: the margin is folded into Sr, sr, Si (DPP: no parameter
            # multiplies a parametrised expression)
            sigma = cp.vstack([self.Sr @ self.y + self.sr, self.Si @ self.y])
            cons.append(self.Gl @ self.y - cp.norm(sigma, 2, axis=0) >= self.hl)
        self.prob = cp.Problem(cp.Minimize(cp.sum_squares(self.y - self.c)), cons)
        self.R = np.eye(nx)
        self.s = np.ones(nx)

    def set(self, A, b, Gp, hp, loop=None, x_ref=None) -> None:
        # columns scaled to unit norm (x = s ⊙ x̂), then a Tikhonov term
        # μ‖x̂ − x̂_ref‖² with μ = 1e-5 ‖Â‖: it bounds cond(R) by about 1e5 and so the
        # amplification of the solver's tolerance when x = R⁻¹ y is formed (the
        # weighted fit reached cond 1e10 at small T and its solution broke the
        # constraints; with μ = 1e-6 the 5e-9 tolerance still became a 2e-2 breach
        # of the margin condition on the flexible transmission at T = 0.04); the
        # directions it damps change the objective by < 0.1 % on both examples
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
        self.c.value = (q * sign[None, :]).T @ b

        def to_y(G: NDArray) -> NDArray:
            return spla.solve_triangular(self.R, (G * self.s).T, trans="T").T  # G S R⁻¹

        Gy = to_y(Gp)
        nrm = np.linalg.norm(Gy, axis=1)
        nrm[nrm == 0] = 1.0
        self.Gp.value, self.hp.value = Gy / nrm[:, None], hp / nrm
        if self.has_loop:
            Gl, hl, Sr, sr, Si, mk = loop
            Gy = to_y(Gl)
            nrm = np.linalg.norm(Gy, axis=1)
            nrm[nrm == 0] = 1.0
            self.Gl.value, self.hl.value = Gy / nrm[:, None], hl / nrm
            k = (mk / nrm)[:, None]
            self.Sr.value, self.sr.value, self.Si.value = k * to_y(Sr), k[:, 0] * sr, k * to_y(Si)

    def solve(self, opts: dict[str, Any]) -> tuple[NDArray | None, str, float]:
        t0 = time.perf_counter()
        error = clarabel_solve(self.prob, opts)
        if error is not None:
            return None, error, time.perf_counter() - t0
        status = self.prob.status
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            return None, status, time.perf_counter() - t0
        x = self.s * spla.solve_triangular(self.R, self.y.value)
        return x, status, time.perf_counter() - t0


#: settings tried, in order, when Clarabel fails numerically with its defaults
#: (measured: on the flexible transmission with 2 % noise, denoised, a first QP ended
#: in InsufficientProgress with the defaults and solved with either of these)
CLARABEL_RETRIES = ({"equilibrate_enable": False}, {"static_regularization_constant": 1e-6})


def clarabel_solve(prob: cp.Problem, opts: dict[str, Any]) -> str | None:
    """Solve with Clarabel; on a solver failure, again with :data:`CLARABEL_RETRIES`
    (unless the user gave solver options). Returns the failure, or None.

    Parameters
    ----------
    prob : cvxpy.Problem
        The program.
    opts : dict
        Clarabel options.

    Returns
    -------
    str or None
    """
    tries = [opts] if opts else [{}, *CLARABEL_RETRIES]
    error = None
    for extra in tries:
        try:
            with warnings.catch_warnings():
                # "solution may be inaccurate": the status says so, and every iterate
                # is verified independently of the solver
                warnings.simplefilter("ignore", UserWarning)
                prob.solve(solver=cp.CLARABEL, **extra)
            return None
        except cp.error.SolverError as exc:
            error = f"solver error: {exc}"
    return error


def _stack(m: NDArray) -> NDArray:
    return np.vstack([m.real, m.imag])


def _rows(
    problem: Problem,
    lay: _Layout,
    basis: PartialFractions,
    central: ct.LTI,
    prev_k: NDArray,
    margin: float,
    grids: ConditionGrids,
):
    """Objective and constraint matrices for the current basis and centrals."""
    z = problem.z
    H = lay.h_matrix(basis, z)
    Phi = basis.values(z)
    if problem.loop_terms is None:
        w = problem.weights
        psi = problem.target.siso
        U = np.hstack([w[:, None] * H, -(w * psi)[:, None] * Phi])
        u0 = w * psi  # residual = U x − u0
    else:
        # w (a h + b (σ + P h))/(σ + P h), linearised at σ_prev = 1, h_prev = K_prev
        t = problem.loop_terms
        alpha = t.weights / (1 + t.plant * prev_k)
        U = np.hstack([(alpha * (t.a + t.b * t.plant))[:, None] * H, (alpha * t.b)[:, None] * Phi])
        u0 = -alpha * t.b
    A, b = _stack(U), np.concatenate([u0.real, u0.imag])
    # controller condition: Re σ(ζ) >= ε on |ζ| = ρ_c
    zeta = problem.pole_points(basis.poles, grids.cut_angles)
    Gp = np.zeros((zeta.size, lay.size))
    Gp[:, lay.n_h :] = basis.values(zeta).real
    hp = np.full(zeta.size, EPS_POLE - 1.0)
    loop = None
    if problem.loop_plant is not None:
        # loop condition: Re{C (σ + P h)} >= ε with C = Π(1 − c_k/z)(1 − 1/z)^f / φ̃_c,
        # and the modulus margin |1 + K P| = |σ + P h|/|σ| >= m through its convex inner
        # approximation Re{Ĉ (σ + P h)} >= m |σ| (Ĉ = C/|C|, Cauchy–Schwarz)
        wl = problem.loop_points(grids.loop_stride)
        zl = np.exp(1j * wl * problem.sampling_time)
        pd = problem.loop_values(grids.loop_stride)
        C = np.ones(zl.size, dtype=complex)
        for c in basis.poles:
            C *= 1 - c / zl
        if lay.integrator:
            C *= 1 - 1 / zl
        C = C / problem.phi_tilde(central, wl, pd)
        Ch = C / np.abs(C)
        Hl = lay.h_matrix(basis, zl)
        Phil = basis.values(zl)
        M = np.hstack([(Ch * pd)[:, None] * Hl, Ch[:, None] * Phil])
        Sg = np.hstack([np.zeros((zl.size, lay.n_h)), Phil])  # σ − 1
        loop = (
            M.real,
            EPS_LOOP / np.abs(C) - Ch.real,
            Sg.real,
            np.ones(zl.size),
            Sg.imag,
            np.full(zl.size, margin),
        )
    return A, b, Gp, hp, loop


class _Iterations:
    """State of one run of the SK iterations: basis, previous controller, QP, grids."""

    def __init__(self, problem: Problem, poles0: NDArray, initial: ct.LTI, opts: dict) -> None:
        self.problem = problem
        self.opts = opts
        self.lay = _Layout(problem)
        self.grids = ConditionGrids()
        self.qp = self._new_qp()
        self.basis = PartialFractions(project_roots(poles0, problem.inside(5e-3)))
        self.prev_k = problem.response(initial)
        # objective scale: that of the zero controller (the data's own size), not of
        # the initial one, which can fit the target to rounding error
        zero = problem.residual_of(np.zeros(problem.omega.size))
        self.scale = np.sqrt(np.sum(np.abs(zero) ** 2))
        self.margin = 0.0
        self.solve_time = 0.0

    def _new_qp(self) -> _QP:
        pts = self.problem.loop_points(self.grids.loop_stride)
        return _QP(self.lay.size, self.problem.n_pole_rows, 0 if pts is None else pts.size)

    def margin_of(self, k: ct.LTI) -> float:
        """``min |1 + P_d K|`` on the loop condition points."""
        pts = self.problem.loop_points(self.grids.loop_stride)
        if pts is None:
            return 0.0
        kv = self.problem.response(k, pts)
        return float(np.min(np.abs(1 + self.problem.loop_values(self.grids.loop_stride) * kv)))

    def solve(self, central: ct.LTI) -> tuple[NDArray | None, str]:
        """One QP in the current basis with `central` as the loop central."""
        problem, lay = self.problem, self.lay
        A, b, Gp, hp, loop = _rows(
            problem, lay, self.basis, central, self.prev_k, self.margin, self.grids
        )
        # reference point of the regularisation: the previous controller in this
        # basis (σ = 1, h fitted to K_prev by least squares)
        H = lay.h_matrix(self.basis, problem.z)
        kk = np.concatenate([self.prev_k.real, self.prev_k.imag])
        h_ref = np.linalg.lstsq(_stack(H), kk, rcond=None)[0]
        x_ref = np.concatenate([h_ref, np.zeros(lay.n)])
        self.qp.set(A / self.scale, b / self.scale, Gp, hp, loop, x_ref=x_ref)
        x, status, dt = self.qp.solve(self.opts)
        self.solve_time += dt
        return x, status

    def verify(self, x: NDArray) -> tuple[ct.StateSpace, bool, bool, NDArray]:
        """The iterate as a controller, and whether it passes the exact checks:
        (controller, poles ok, loop ok, poles)."""
        problem = self.problem
        k = self.lay.realize(self.basis, x, problem.sampling_time)
        ok_p, _, poles = problem.poles_ok(k)
        chk = problem.loop_ok(k) if ok_p else None
        # stable, and the margin held between the condition points too (5 % slack)
        ok_l = chk is None or (chk.winding_stable and chk.modulus_margin >= 0.95 * self.margin)
        return k, ok_p, ok_p and ok_l, poles

    def repair(self, ok_poles: bool, poles: NDArray) -> str | None:
        """A condition held on its points but not between them: cut the escaped roots
        off (controller) or densify the loop grid. Returns why it cannot, or None."""
        problem = self.problem
        if not ok_poles:
            if not self.grids.add_cuts(poles, problem.stability_radius, problem.rc):
                return "stopped: no room left for cutting planes"
            return None
        self.grids.loop_stride = max(1, self.grids.loop_stride // 2)
        self.qp = self._new_qp()
        return None

    def relocate(self, k: ct.StateSpace, x: NDArray, poles: NDArray) -> None:
        """The next basis is built on the zeros of σ; the iterate becomes the central."""
        self.basis = PartialFractions(project_roots(poles, self.problem.inside(5e-3)))
        self.prev_k = self.problem.response(k)


def _first_solve(
    it: _Iterations, centrals: list[tuple[str, ct.LTI]], initial: ct.LTI, modulus_margin: float
) -> tuple[NDArray, ct.LTI, str]:
    """The first QP, from the first central controller for which it is feasible."""
    tried = []
    for name, cand in centrals or [("none", initial)]:
        # the margin imposed at every iteration: min(m, 0.99 × the first central's), so
        # that the central and every later iterate (the next centrals) are feasible
        it.margin = min(modulus_margin, 0.99 * it.margin_of(cand)) if modulus_margin > 0 else 0.0
        x, status = it.solve(cand)
        tried.append(f"{name}: {status}")
        if x is not None:
            return x, cand, name
    raise RefinementError(
        "the convex refinement is infeasible from every stabilising central controller "
        f"({'; '.join(tried)})."
    )


def solve_convex(
    problem: Problem,
    poles0: NDArray,
    centrals: list[tuple[str, ct.LTI]],
    initial: ct.LTI,
    *,
    best_initial: float = np.inf,
    max_iter: int = 30,
    rtol: float = 2e-3,
    modulus_margin: float = 0.0,
    solver_options: dict[str, Any] | None = None,
) -> ConvexOutcome:
    """Run the iterations from the starting poles `poles0` (inside ``ρ_c``).

    Parameters
    ----------
    problem : Problem
        The refinement problem.
    poles0 : ndarray
        ``n_D`` starting poles (the central polynomial), closed under conjugation.
    centrals : list of (name, controller)
        Stabilising controllers to try, in order, as the first loop central.
    initial : control.LTI
        The starting controller (for the model-matching linearisation).
    best_initial : float
        Objective of the initial controller when it is admissible: no iterate
        worse than it is returned.
    max_iter : int
        Iteration limit.
    rtol : float
        Stop when the best objective gained less than `rtol` (relative) in 3 iterations.
    modulus_margin : float
        Target ``m`` of ``min |1 + P_d K|`` on the loop grid; every iteration imposes
        ``min(m, 0.99 × the first central's margin)``, which the central and every
        later iterate satisfy.
    solver_options : dict, optional
        Clarabel options.

    Returns
    -------
    ConvexOutcome

    Raises
    ------
    RefinementError
        The first QP is infeasible from every central.
    """
    it = _Iterations(problem, poles0, initial, dict(solver_options or {}))
    out = ConvexOutcome(controller=None, objective=best_initial, grids=it.grids)
    x_new, central, out.central = _first_solve(it, centrals, initial, modulus_margin)
    out.margin = it.margin
    return run_iterations(it, out, x_new, central, problem.objective_of, max_iter, rtol)


def run_iterations(
    it: Any,
    out: Any,
    x: NDArray,
    central: ct.LTI,
    objective_of: Callable[[ct.StateSpace], float],
    max_iter: int,
    rtol: float,
) -> Any:
    """The linearised (Sanathanan–Koerner) iterations from a first solution `x`.

    Shared by the SISO and MIMO convex routes. `it` verifies an iterate (``verify(x)``
    gives the controller, whether its poles and its loop pass, and what ``repair`` and
    ``relocate`` need), repairs the condition grids, solves from a central and moves
    the basis; `out` records the best verified controller, the history and the
    status. Stops on a relative decrease below `rtol` over three iterations, at
    `max_iter`, on a failed solve or on an iterate the grids cannot be repaired for.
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
        if ok and j < out.objective:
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
