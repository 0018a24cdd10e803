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

from dataclasses import dataclass, field

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import NDArray

from .conic import ConicProgram
from .iterations import Iterations, Whitening, stack_real
from .plant_set import PlantSet
from .problem import EPS_LOOP, EPS_POLE, ConditionGrids, Problem, initial_poles
from .structure import project_roots

__all__ = ["PartialFractions", "SisoIterations"]

SEPARATION = 1e-3  # of the basis poles
#: weight of the mean objective under the worst-case epigraph (a tilt that keeps the
#: minimiser unique; the worst case itself moves by about this fraction)
WORST_TILT = 1e-4
#: the split of the margin and the uncertainty in one cone stays in [THETA, 1 − THETA]
THETA = 0.05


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


@dataclass
class _LoopRows:
    """One plant's loop condition at its points: ``Re{Ĉ(σ + P h)} = G x + g0`` must exceed
    ``ε/|C|`` and each weighted norm ``w |X x + x0|`` (a second-order cone per point and
    norm: on ``σ`` the margin and the sensitivity bound, on ``h`` the control and
    complementary bounds and the data's uncertainty); `relaxable` norms get the slack of
    the feasibility phase, the others (the loop condition itself) do not."""

    G: NDArray
    h: NDArray
    #: (terms, relaxable): ``Re − ε >= ‖(w X x + w x0 for each term)‖``, a term
    #: ``(w, Xr, xr0, Xi, xi0)``; relaxable None: imposed only in the feasibility phase
    norms: list = field(default_factory=list)


def _qp(
    objective: list[tuple[NDArray, NDArray]],
    Gp: NDArray,
    hp: NDArray,
    loops: list[_LoopRows],
    x_ref: NDArray,
    worst: bool,
    relax: bool = False,
) -> tuple[ConicProgram, Whitening]:
    """The QP of one iteration in whitened coordinates (:class:`Whitening`), every
    condition row normalised:

        min ‖y − c‖²  s.t.  Gp y >= hp,
        Re{Ĉ(σ + P h)} − ε/|C| >= w|X|  (a second-order cone per loop point and norm).

    The objective is the stacked least squares of the plants' rows (their mean, or the
    one plant's); `worst`: the epigraph ``min t² + λ‖y − c‖²`` with ``‖r_ℓ(y)‖ <= t`` for
    every plant (``λ`` = :data:`WORST_TILT`, which keeps the minimiser unique), each
    through the QR factor of its rows (a cone of the parameters' size).

    `relax`: the feasibility phase of hard bounds (:func:`.iterations.find_feasible`):
    ``min s + λ‖y − c‖²`` with the relaxable cones relaxed by ``s >= 0`` (in the
    normalised rows) and the loop condition kept, so that every solution still
    stabilises the loop and ``s = 0`` meets the bounds.
    """
    A = np.vstack([a for a, _ in objective])
    b = np.concatenate([c for _, c in objective])
    white = Whitening(A, b, x_ref)
    nx = A.shape[1]
    prog = ConicProgram(nx + int(relax or worst))  # y, then s (relaxed) or t (worst)
    if relax:
        prog.least_squares(white.c, weight=WORST_TILT)
        prog.linear(np.eye(1, nx + 1, nx)[0])
        prog.nonneg(np.eye(1, nx + 1, nx), np.zeros(1))
    elif not worst:
        prog.least_squares(white.c)
    else:
        prog.least_squares(white.c, weight=WORST_TILT)
        prog.least_squares(np.zeros(1), start=nx)
        for a, c in objective:
            # ‖a_y y − c‖ <= t through the QR factor of a_y: ‖R y − Qᵀc‖² + e² with e the
            # part of c outside the range (a cone of nx + 2, not of the rows' number)
            q, r = np.linalg.qr(white.to_y(a))
            d = q.T @ c
            e = np.sqrt(max(float(c @ c - d @ d), 0.0))
            G = np.zeros((nx + 2, nx + 1))
            G[0, nx] = 1.0
            G[1 : nx + 1, :nx] = r
            prog.soc(G, np.concatenate([[0.0], d, [-e]]), nx + 2)
    pad = prog.n - nx

    def padded(G: NDArray, slack: float = 0.0) -> NDArray:
        if not pad:
            return G
        extra = np.zeros((G.shape[0], pad))
        extra[:, -1] = slack
        return np.hstack([G, extra])

    Gy = white.to_y(Gp)
    nrm = np.linalg.norm(Gy, axis=1)
    nrm[nrm == 0] = 1.0
    prog.nonneg(padded(Gy / nrm[:, None]), hp / nrm, lazy=True)
    for loop in loops:
        Gy = white.to_y(loop.G)
        nrm = np.linalg.norm(Gy, axis=1)
        nrm[nrm == 0] = 1.0
        if relax and all(n[1] for n in loop.norms):  # the plain loop condition, kept
            prog.nonneg(padded(Gy / nrm[:, None]), loop.h / nrm, lazy=True)
        for terms, relaxable in loop.norms:
            if relaxable is None:  # only in the feasibility phase
                if not relax:
                    continue
                relaxable = False
            # (G y − h (+ s), k (Xr y + xr0), k (Xi y + xi0), ...) in a second-order cone
            gs = [padded(Gy / nrm[:, None], 1.0 if relax and relaxable else 0.0)]
            hs = [loop.h / nrm]
            for w, Xr, xr0, Xi, xi0 in terms:
                k = (w / nrm)[:, None]
                gs += [padded(k * white.to_y(Xr)), padded(k * white.to_y(Xi))]
                hs += [-k[:, 0] * xr0, -k[:, 0] * xi0]
            G, h = np.stack(gs, axis=1), np.stack(hs, axis=1)
            prog.soc(G.reshape(-1, prog.n), h.ravel(), len(gs), lazy=True)
    return prog, white


def _objective_rows(
    problem: Problem, lay: _Layout, basis: PartialFractions, prev_k: NDArray
) -> tuple[NDArray, NDArray]:
    """``‖A x − b‖²`` of one plant's objective, linearised at the previous controller."""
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
    return stack_real(U), np.concatenate([u0.real, u0.imag])


def _pole_rows(
    problem: Problem, lay: _Layout, basis: PartialFractions, grids: ConditionGrids
) -> tuple[NDArray, NDArray]:
    """The controller condition ``Re σ(ζ) >= ε`` on ``|ζ| = ρ_c``."""
    zeta = problem.pole_points(basis.poles, grids.cut_angles)
    Gp = np.zeros((zeta.size, lay.size))
    Gp[:, lay.n_h :] = basis.values(zeta).real
    return Gp, np.full(zeta.size, EPS_POLE - 1.0)


def _loop_rows(
    problem: Problem,
    lay: _Layout,
    basis: PartialFractions,
    central: ct.LTI,
    margin: float,
    stride: int,
) -> _LoopRows:
    """One plant's loop condition and bounds at every `stride`-th point of its loop grid.

    Loop condition: ``Re{C (σ + P h)} >= ε`` with ``C = Π(1 − c_k/z)(1 − 1/z)^f / φ̃_c``,
    and the modulus margin ``|1 + K P| = |σ + P h|/|σ| >= m`` through its convex inner
    approximation ``Re{Ĉ (σ + P h)} >= m |σ|`` (``Ĉ = C/|C|``, Cauchy–Schwarz); the
    bounds of :class:`~.problem.LoopBounds` the same way: ``|W2 K S| <= 1`` as
    ``Re >= |W2| |h|``, ``|W3 T| <= 1`` as ``Re >= |W3 P| |h|``.

    With an uncertainty radius ``r`` (``|δ| <= r`` around ``P``): ``|σ + (P + δ) h| >=
    |σ + P h| − r |h|`` and ``|(P + δ) h| <= (|P| + r) |h|``, so the loop condition
    becomes ``Re − ε >= r |h|``, the bounds on ``h`` gain ``r`` (``(|W2| + r)``,
    ``(|W3| |P| + (1 + |W3|) r)``) and the margin ``Re − ε >= m |σ| + r |h|``, a sum of
    two norms, imposed as the one cone ``Re − ε >= ‖(m σ/√θ, r h/√(1 − θ))‖``
    (Cauchy–Schwarz) with ``θ = m/(m + r |K_c|)`` from the central: exact at the
    central, sufficient everywhere, the robust margin verified a posteriori on the whole
    grid. (Two cones with a fixed split, ``Re − ε >= (m/θ)|σ|`` and ``>= (r/(1 − θ))|h|``,
    pinned the gain to the central's: on the load family at 5 % noise the worst ISE was
    0.48 against 1.45e-2; an auxiliary variable ``u >= |h|`` per point is exact but took
    Clarabel 8× longer.)
    """
    wl = problem.loop_points(stride)
    zl = np.exp(1j * wl * problem.sampling_time)
    pd = problem.loop_values(stride)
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
    n = zl.size
    Hx = np.hstack([Hl, np.zeros((n, lay.n))])  # h
    rows = _LoopRows(M.real, EPS_LOOP / np.abs(C) - Ch.real)
    bounds = problem.bounds
    r = np.zeros(n) if problem.loop_radius is None else problem.loop_radius[::stride]
    w_sigma = np.full(n, margin)
    if bounds is not None and bounds.sensitivity is not None:
        w_sigma = np.maximum(w_sigma, bounds.sensitivity[::stride])
    sigma = (w_sigma, Sg.real, np.ones(n), Sg.imag, np.zeros(n))
    zero = np.zeros(n)
    w_h = zero
    if bounds is not None and bounds.control is not None:
        w_h = np.maximum(w_h, bounds.control[::stride] + r)
    if bounds is not None and bounds.complementary is not None:
        w3 = bounds.complementary[::stride]
        w_h = np.maximum(w_h, w3 * np.abs(pd) + (1 + w3) * r)
    if np.any(r > 0):
        # m|σ| + r|h| <= ‖(m σ/√θ, r h/√(1 − θ))‖ for θ in (0, 1), equal where
        # θ = m|σ|/(m|σ| + r|h|): θ from the central, within [THETA, 1 − THETA]
        kc = np.abs(problem.response(central, wl))
        theta = np.clip(w_sigma / np.maximum(w_sigma + r * kc, 1e-300), THETA, 1 - THETA)
        both = (
            (w_sigma / np.sqrt(theta), *sigma[1:]),
            (r / np.sqrt(1 - theta), Hx.real, zero, Hx.imag, zero),
        )
        rows.norms.append((both, True))
        # the robust loop condition alone, kept in the feasibility phase
        rows.norms.append((((r, Hx.real, zero, Hx.imag, zero),), None))
    else:
        rows.norms.append(((sigma,), True))
    if np.any(w_h > 0):
        rows.norms.append((((w_h, Hx.real, zero, Hx.imag, zero),), True))
    return rows


class SisoIterations(Iterations):
    """The SISO run: partial-fraction basis, previous controller, the QP.

    Parameters
    ----------
    problem : Problem
        The refinement problem.
    initial : control.LTI
        The starting controller: its poles (:func:`~.problem.initial_poles`) start the
        central polynomial, and the first linearisation is at it.
    opts : dict
        Clarabel options.
    """

    can_relax = True

    def __init__(self, problem: Problem | PlantSet, initial: ct.LTI, opts: dict) -> None:
        super().__init__(problem, opts)
        self.parts = getattr(problem, "parts", (problem,))
        self.worst = len(self.parts) > 1 and problem.aggregate == "worst"
        poles0 = initial_poles(initial, problem.structure, problem.stability_radius)
        self.lay = _Layout(problem)
        self.basis = PartialFractions(project_roots(poles0, problem.inside(5e-3)))
        self.prev_k = [p.response(initial) for p in self.parts]
        # objective scale: that of the zero controller (the data's own size), not of
        # the initial one, which can fit the target to rounding error
        zero = [np.sum(np.abs(p.residual_of(np.zeros(p.omega.size))) ** 2) for p in self.parts]
        self.scale = np.sqrt(np.mean(zero)) if len(zero) > 1 else np.sqrt(zero[0])

    def solve(self, central: ct.LTI, relax: bool = False) -> tuple[NDArray | None, str]:
        """One QP in the current basis with `central` as the loop central; `relax`: the
        feasibility phase (:func:`_qp`), its slack in :attr:`slack`."""
        problem, lay, parts = self.problem, self.lay, self.parts
        weight = self.scale * (np.sqrt(len(parts)) if not self.worst else 1.0)
        objective = []
        for part, k_prev in zip(parts, self.prev_k, strict=True):
            A, b = _objective_rows(part, lay, self.basis, k_prev)
            objective.append((A / weight, b / weight))
        Gp, hp = _pole_rows(problem, lay, self.basis, self.grids)
        loops = []
        if problem.loop_plant is not None:
            stride = self.grids.loop_stride
            loops = [_loop_rows(p, lay, self.basis, central, self.margin, stride) for p in parts]
        # reference point of the regularisation: the previous controller in this
        # basis (σ = 1, h fitted to K_prev by least squares)
        H = np.vstack([lay.h_matrix(self.basis, p.z) for p in parts])
        k_prev = np.concatenate(self.prev_k)
        kk = np.concatenate([k_prev.real, k_prev.imag])
        h_ref = np.linalg.lstsq(stack_real(H), kk, rcond=None)[0]
        x_ref = np.concatenate([h_ref, np.zeros(lay.n)])
        prog, white = _qp(objective, Gp, hp, loops, x_ref, self.worst and not relax, relax)
        sol = prog.solve(self.opts)
        self.solve_time += sol.solve_time
        if sol.y is None:
            return None, sol.status
        self.slack = float(sol.y[-1]) if relax else 0.0
        return white.x_of(sol.y[: lay.size]), sol.status

    def controller(self, x: NDArray) -> ct.StateSpace:
        return self.lay.realize(self.basis, x, self.problem.sampling_time)

    def free_roots(self, k: ct.StateSpace, x: NDArray) -> NDArray:
        return self.problem.poles_ok(k)[2]

    def relocate(self, k: ct.StateSpace, x: NDArray, roots: NDArray) -> None:
        """The next basis is built on the zeros of σ; the iterate becomes the central."""
        self.basis = PartialFractions(project_roots(roots, self.problem.inside(5e-3)))
        self.prev_k = [p.response(k) for p in self.parts]
