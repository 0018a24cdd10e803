"""Convex MIMO refinement: Sanathanan–Koerner iterations with semidefinite conditions.

Each iteration is one convex program (cvxpy, Clarabel) in the parameters
``x = (D, C_N, C_σ)`` of ``K = N Σ⁻¹`` (:mod:`.mimo_problem`):

    min  Σ_i ‖L_i N_i R_i + L_σ,i Σ_i R_i‖_F²                (linearised at the previous iterate)
    s.t. Herm Σ(ζ) ⪰ ε I on |ζ| = ρ_c                         (controller poles inside ρ_c)
         Herm(V_l ĉ_l (Σ_l + P_l N_l)) ⪰ (t_l + ε) I          (loop: winding of det(I + L))
         t_l >= m (1 + ‖Σ_l − I‖_F)                           (modulus margin)

with ``V_l = polar(Q_c⁻¹)`` of the current central and ``ĉ = c/|c|``; for p = 2 each
Hermitian inequality is a Lorentz cone, for p > 2 a semidefinite cone of Clarabel. As
for SISO, the basis then moves to the iterate's poles (``A_f − B_f C_σ``), the iterate
becomes the next central, every iterate is verified exactly (eigenvalues, winding of
``det(I + L)`` on the dense grid) with cutting planes or a denser loop grid when a
condition slipped between its points, and the best verified iterate is returned.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import control as ct
import cvxpy as cp
import numpy as np
import scipy.linalg as spla
from numpy.typing import NDArray

from ..exceptions import RefinementError
from .convex import clarabel_solve, run_iterations
from .mimo_problem import (
    MimoProblem,
    StateBasis,
    central_factor,
    parameters_of,
    realize,
    root_factor,
    split,
)
from .problem import EPS_LOOP, EPS_POLE, ConditionGrids

__all__ = ["MimoConvexOutcome", "loop_margin", "solve_mimo_convex"]


@dataclass
class MimoConvexOutcome:
    """What the MIMO convex iterations found.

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
        The first loop central for which the program was feasible.
    margin : float
        The modulus margin imposed.
    grids : ConditionGrids
        The condition grids as the iterations left them.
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


def _polar(m: NDArray) -> NDArray:
    """Unitary polar factors of matrices (N, p, p)."""
    u, _, vh = np.linalg.svd(m)
    return u @ vh


def loop_margin(problem: MimoProblem, controller: ct.LTI, stride: int) -> float:
    """``min σ_min(I + P_d K)`` on the loop condition points.

    Parameters
    ----------
    problem : MimoProblem
        The problem (its loop plant).
    controller : control.LTI
        A ``p × p`` controller.
    stride : int
        Every `stride`-th point of the dense loop grid.

    Returns
    -------
    float
    """
    w, pd = problem.loop_points(stride)
    k = problem.response(controller, w)
    rd = np.eye(k.shape[1]) + pd @ k
    return float(np.min(np.linalg.svd(rd, compute_uv=False)[:, -1]))


def _cols(left: NDArray, rows: NDArray) -> NDArray:
    """``left[:, :, a] ⊗ rows[:, j, :]``: the matrices ``d(L C R)/dC[a, j]``, shape
    (N, p_a · n_j, p, p), parameter index ``a · n_j + j`` (row-major ``C``)."""
    n, p, pa = left.shape
    nj = rows.shape[1]
    return np.einsum("lra,ljs->lajrs", left, rows).reshape(n, pa * nj, p, rows.shape[2])


class _Iterations:
    """State of one run: basis, previous controller, condition grids."""

    def __init__(self, problem: MimoProblem, initial: ct.LTI, opts: dict):
        self.problem = problem
        self.st = problem.structure
        self.opts = opts
        self.grids = ConditionGrids()
        self.basis = StateBasis.from_controller(initial, self.st, self._inside())
        self.k_prev = problem.response(initial)
        self.x_ref = parameters_of(self.st, self.basis, initial, problem.terms.omega)
        zero = problem.terms.residual(np.zeros_like(self.k_prev))
        self.scale = float(np.sqrt(np.sum(np.abs(zero) ** 2))) or 1.0
        self.margin = 0.0
        self.solve_time = 0.0

    def _inside(self) -> float:
        return 1.0 - 1.005 * (1.0 - self.problem.rc)

    def _z(self) -> NDArray:
        return np.exp(1j * self.problem.terms.omega * self.problem.sampling_time)

    # --------------------------------------------------------------- rows
    def objective_rows(self) -> tuple[NDArray, NDArray]:
        """``‖A x − b‖²`` of the linearised residual ``L N R + L_σ Σ R``."""
        st, z = self.st, self._z()
        L, Ls, R = self.problem.terms.linear(self.k_prev)
        rows = self.basis.rows(z, not st.strictly_proper) @ R
        cols = np.concatenate([_cols(L, rows), _cols(Ls, self.basis.free(z) @ R)], axis=1)
        U = np.moveaxis(cols, 1, -1).reshape(-1, st.size)
        u0 = -(Ls @ R).reshape(-1)  # residual = U x − u0
        return np.vstack([U.real, U.imag]), np.concatenate([u0.real, u0.imag])

    def pole_blocks(self) -> tuple[NDArray, NDArray]:
        """``Herm Σ(ζ) ⪰ ε I`` on ``|ζ| = ρ_c``: ``Σ = I + Σ x_j Z_j``."""
        st = self.st
        zeta = self.problem.pole_points(self.basis.poles, self.grids.cut_angles)
        eye = np.broadcast_to(np.eye(st.p), (zeta.size, st.p, st.p))
        cs = _cols(eye, self.basis.free(zeta))
        cols = np.concatenate([np.zeros((zeta.size, st.p * st.n_rows, st.p, st.p)), cs], 1)
        return cols, np.array(eye, dtype=complex)

    def loop_blocks(self, central: ct.LTI) -> tuple[NDArray, NDArray, NDArray]:
        """``Z = V ĉ (Σ + P_d N)`` per loop point as ``(Z_j, Z_0)``, and ``Σ − I`` as
        columns (nl, nx, p, p)."""
        st, problem = self.st, self.problem
        T = problem.sampling_time
        w, pd = problem.loop_points(self.grids.loop_stride)
        z = np.exp(1j * w * T)
        p, f = st.p, int(st.integrator)
        kc = problem.response(central, w)
        qc = ((1 - 1 / z) ** f * central_factor(central, w, T, st.integrator))[:, None, None] * (
            np.eye(p) + pd @ kc
        )
        c = root_factor(self.basis.poles, z, p) * (1 - 1 / z) ** f
        cv = (c / np.abs(c))[:, None, None] * _polar(np.linalg.inv(qc))
        free = self.basis.free(z)
        cols = np.concatenate(
            [_cols(cv @ pd, self.basis.rows(z, not st.strictly_proper)), _cols(cv, free)], 1
        )
        eye = np.broadcast_to(np.eye(p), (z.size, p, p))
        delta = np.concatenate([np.zeros((z.size, p * st.n_rows, p, p)), _cols(eye, free)], 1)
        return cols, cv, delta

    # -------------------------------------------------------------- solve
    def solve(self, central: ct.LTI) -> tuple[NDArray | None, str]:
        """One convex program in the current basis with `central` as the loop central."""
        A, b = self.objective_rows()
        pole = self.pole_blocks()
        loop = self.loop_blocks(central) if self.problem.loop_plant is not None else None
        x, status, dt = _solve_program(
            A / self.scale, b / self.scale, pole, loop, self.margin, self.x_ref, self.opts
        )
        self.solve_time += dt
        return x, status

    def controller(self, x: NDArray) -> ct.StateSpace:
        return realize(self.st, self.basis, x, self.problem.sampling_time)

    def next_free(self, x: NDArray) -> NDArray:
        """``A_f − B_f C_σ`` of an iterate."""
        _, _, cs = split(self.st, x)
        return self.basis.A - self.basis.B @ cs

    def verify(self, x: NDArray) -> tuple[ct.StateSpace, bool, bool, NDArray]:
        """(controller, poles ok, poles and loop ok, free poles)."""
        k = self.controller(x)
        af = self.next_free(x)
        roots = np.linalg.eigvals(af) if af.size else np.zeros(0, complex)
        ok_p = bool(np.all(np.abs(roots) <= self.problem.stability_radius * (1 + 1e-9)))
        chk = self.problem.loop_ok(k) if ok_p else None
        ok_l = chk is None or (chk.winding_stable and chk.modulus_margin >= 0.95 * self.margin)
        return k, ok_p, ok_p and ok_l, roots

    def repair(self, ok_poles: bool, roots: NDArray) -> str | None:
        """Cutting planes for escaped roots, or a denser loop grid; why not, or None."""
        problem = self.problem
        if not ok_poles:
            if not self.grids.add_cuts(roots, problem.stability_radius, problem.rc):
                return "stopped: no room left for cutting planes"
            return None
        if self.grids.loop_stride == 1:
            return "stopped: the loop condition failed on the full loop grid"
        self.grids.loop_stride = max(1, self.grids.loop_stride // 2)
        return None

    def relocate(self, k: ct.StateSpace, x: NDArray, roots: Any = None) -> None:
        """The basis moves to ``(A_f − B_f C_σ, B_f)``; the iterate has ``Σ = I`` there."""
        self.basis = StateBasis(
            self.next_free(x), self.basis.B, self._inside(), self.st.integrator
        )
        self.k_prev = self.problem.response(k)
        self.x_ref = parameters_of(self.st, self.basis, k, self.problem.terms.omega)


def _whiten(A: NDArray, b: NDArray, x_ref: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Column scaling, a Tikhonov term ``μ‖x̂ − x̂_ref‖²`` (``μ = 10⁻⁵ ‖Â‖``, as SISO)
    and the QR factor: ``x = s ⊙ R⁻¹ y``, objective ``‖y − c‖²``."""
    s = np.linalg.norm(A, axis=0)
    s[s == 0] = 1.0
    s = 1.0 / s
    A = A * s
    mu = 1e-5 * np.linalg.norm(A, 2)
    A = np.vstack([A, mu * np.eye(A.shape[1])])
    b = np.concatenate([b, mu * x_ref / s])
    q, r = np.linalg.qr(A)
    sign = np.where(np.diag(r) < 0, -1.0, 1.0)
    return s, r * sign[:, None], (q * sign[None, :]).T @ b


def _solve_program(A, b, pole, loop, margin, x_ref, opts) -> tuple[NDArray | None, str, float]:
    """Build and solve the program (constants, rebuilt per iteration: the MIMO programs
    are small and few)."""
    s, R, c = _whiten(A, b, x_ref)

    def to_y(G: NDArray) -> NDArray:
        return spla.solve_triangular(R, (G * s).T, trans="T").T

    y = cp.Variable(A.shape[1])
    cons = _hermitian_psd(y, to_y, pole[0], pole[1], EPS_POLE)
    if loop is not None:
        cons += _loop_constraints(y, to_y, loop, margin)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(y - c)), cons)
    t0 = time.perf_counter()
    error = clarabel_solve(prob, opts)
    dt = time.perf_counter() - t0
    if error is not None:
        return None, error, dt
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        return None, prob.status, dt
    return s * spla.solve_triangular(R, y.value), prob.status, dt


def _hermitian_part(cols: NDArray, z0: NDArray, to_y) -> tuple[NDArray, NDArray]:
    """``Herm(Z)`` of ``Z = Z_0 + Σ x_j Z_j`` in the whitened coordinates: (nl, p, p, ny)
    complex coefficients and the (nl, p, p) constant."""
    hc = (cols + np.conj(np.swapaxes(cols, -1, -2))) / 2  # (nl, nx, p, p)
    h0 = (z0 + np.conj(np.swapaxes(z0, -1, -2))) / 2
    nl, nx, p, _ = hc.shape
    flat = np.moveaxis(hc, 1, -1).reshape(nl * p * p, nx)
    hy = (to_y(flat.real) + 1j * to_y(flat.imag)).reshape(nl, p, p, -1)
    return hy, h0


def _affine(y, to_y, cols: NDArray, z0: NDArray):
    """The affine map ``x -> Z_0 + Σ x_j Z_j`` in whitened coordinates, entrywise:
    ``(coef (nl, p, p, ny) complex, const (nl, p, p))``."""
    nl, nx, p, _ = cols.shape
    flat = np.moveaxis(cols, 1, -1).reshape(nl * p * p, nx)
    return (to_y(flat.real) + 1j * to_y(flat.imag)).reshape(nl, p, p, -1), z0


def _hermitian_psd(y, to_y, cols: NDArray, z0: NDArray, eps: float, t=None) -> list:
    """``Herm(Z(x)) ⪰ (t + ε) I`` at every point, each block scaled to unit size.

    For p = 2 the 2 × 2 Hermitian cone is a Lorentz cone,
    ``[[a, b], [b̄, d]] ⪰ 0 ⟺ ‖(2 Re b, 2 Im b, a − d)‖ <= a + d``: one vectorised
    second-order-cone constraint for all points (cvxpy canonicalises one PSD
    constraint per point in about 10 ms: 5 s per solve at 500 points). For p > 2, a
    real ``2p × 2p`` semidefinite cone per point (the real embedding
    ``[[Re, −Im], [Im, Re]]``; cvxpy's PSD constraint applies to the symmetric part).
    `t` (a variable, in units of the unscaled blocks) is returned scaled by the caller's
    factors through :func:`_scales`.
    """
    hc, h0 = _affine(y, to_y, cols, z0)
    hc = (hc + np.conj(np.swapaxes(hc, 1, 2))) / 2
    h0 = (h0 + np.conj(np.swapaxes(h0, 1, 2))) / 2
    nl, p = hc.shape[0], hc.shape[1]
    scale = _scales(hc)
    hc, h0 = hc * scale[:, None, None, None], h0 * scale[:, None, None]
    shift = scale * eps if t is None else cp.multiply(scale, t) + scale * eps
    if p == 2:

        def entry(i: int, j: int, part: str):
            return getattr(hc[:, i, j, :], part) @ y + getattr(h0[:, i, j], part)

        a, d = entry(0, 0, "real"), entry(1, 1, "real")
        vec = cp.vstack([2 * entry(0, 1, "real"), 2 * entry(0, 1, "imag"), a - d])
        return [cp.SOC(a + d - 2 * shift, vec, axis=0)]
    k = 2 * p
    emb_c = np.concatenate([np.concatenate([hc.real, -hc.imag], 2),
                            np.concatenate([hc.imag, hc.real], 2)], 1)  # fmt: skip
    emb_0 = np.concatenate([np.concatenate([h0.real, -h0.imag], 2),
                            np.concatenate([h0.imag, h0.real], 2)], 1)  # fmt: skip
    cons = []
    for i in range(nl):
        blk = cp.reshape(emb_c[i].reshape(k * k, -1, order="F") @ y
                         + emb_0[i].reshape(-1, order="F"), (k, k), order="F")  # fmt: skip
        cons.append(blk - shift[i] * np.eye(k) >> 0)
    return cons


def _scales(hc: NDArray) -> NDArray:
    return 1.0 / np.maximum(np.sqrt(np.sum(np.abs(hc) ** 2, axis=(1, 2, 3))), 1e-300)


def _loop_constraints(y, to_y, loop, margin: float) -> list:
    """``Herm(V ĉ (Σ + P_d N)) ⪰ (t + ε) I`` and ``t >= m (1 + ‖Σ − I‖_F)``."""
    cols, z0, delta = loop
    if margin <= 0:
        return _hermitian_psd(y, to_y, cols, z0, EPS_LOOP)
    nl = cols.shape[0]
    t = cp.Variable(nl)
    cons = _hermitian_psd(y, to_y, cols, z0, EPS_LOOP, t)
    dc, _ = _affine(y, to_y, delta, np.zeros(delta.shape[:1] + delta.shape[2:]))
    flat = dc.reshape(nl, -1, dc.shape[-1])  # (nl, p², ny): Σ − I is linear in x
    rows = [flat[:, q, :] for q in range(flat.shape[1])]
    vec = cp.vstack([r.real @ y for r in rows] + [r.imag @ y for r in rows])
    cons.append(cp.SOC(t / margin - 1.0, vec, axis=0))
    return cons


def _first_solve(it: _Iterations, centrals, modulus_margin: float) -> tuple[NDArray, Any, str]:
    tried = []
    for name, cand in centrals:
        it.margin = (
            min(modulus_margin, 0.99 * loop_margin(it.problem, cand, it.grids.loop_stride))
            if modulus_margin > 0 and it.problem.loop_plant is not None
            else 0.0
        )
        x, status = it.solve(cand)
        tried.append(f"{name}: {status}")
        if x is not None:
            return x, cand, name
    raise RefinementError(
        "the MIMO convex refinement is infeasible from every stabilising central "
        f"controller ({'; '.join(tried)})."
    )


def solve_mimo_convex(
    problem: MimoProblem,
    centrals: list[tuple[str, ct.LTI]],
    initial: ct.LTI,
    *,
    best_initial: float = np.inf,
    max_iter: int = 30,
    rtol: float = 2e-3,
    modulus_margin: float = 0.0,
    solver_options: dict[str, Any] | None = None,
) -> MimoConvexOutcome:
    """Run the MIMO iterations from the controller `initial`.

    Parameters
    ----------
    problem : MimoProblem
    centrals : list of (name, controller)
        Stabilising controllers to try, in order, as the first loop central.
    initial : control.LTI
        The starting controller: its free part is the first basis, and the first
        linearisation is at it.
    best_initial : float
        Objective of the initial controller when admissible: nothing worse is returned.
    max_iter : int
    rtol : float
        Stop when the best objective gained less than `rtol` (relative) in 3 iterations.
    modulus_margin : float
        Target ``m`` of ``min σ_min(I + P_d K)``; imposed as
        ``min(m, 0.99 × the first central's)``.
    solver_options : dict, optional
        Clarabel options.

    Returns
    -------
    MimoConvexOutcome

    Raises
    ------
    RefinementError
        The first program is infeasible from every central.
    """
    it = _Iterations(problem, initial, dict(solver_options or {}))
    out = MimoConvexOutcome(controller=None, objective=best_initial, grids=it.grids)
    x, central, out.central = _first_solve(it, centrals or [("initial", initial)], modulus_margin)
    out.margin = it.margin
    return run_iterations(it, out, x, central, problem.objective_of, max_iter, rtol)
