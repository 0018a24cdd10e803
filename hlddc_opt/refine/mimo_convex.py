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

import control as ct
import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from .iterations import Iterations, Whitening, clarabel_solve, stack_real
from .mimo_problem import (
    MimoProblem,
    StateBasis,
    central_factor,
    parameters_of,
    realize,
    root_factor,
    split,
)
from .problem import EPS_LOOP, EPS_POLE

__all__ = ["MimoIterations"]


def _polar(m: NDArray) -> NDArray:
    """Unitary polar factors of matrices (N, p, p)."""
    u, _, vh = np.linalg.svd(m)
    return u @ vh


def _cols(left: NDArray, rows: NDArray) -> NDArray:
    """``left[:, :, a] ⊗ rows[:, j, :]``: the matrices ``d(L C R)/dC[a, j]``, shape
    (N, p_a · n_j, p, p), parameter index ``a · n_j + j`` (row-major ``C``)."""
    n, p, pa = left.shape
    nj = rows.shape[1]
    return np.einsum("lra,ljs->lajrs", left, rows).reshape(n, pa * nj, p, rows.shape[2])


class MimoIterations(Iterations):
    """The MIMO run: state basis, previous controller, parameters of the iterate.

    Parameters
    ----------
    problem : MimoProblem
        The refinement problem.
    initial : control.LTI
        The starting controller: its free part is the first basis, and the first
        linearisation is at it.
    opts : dict
        Clarabel options.
    """

    def __init__(self, problem: MimoProblem, initial: ct.LTI, opts: dict):
        super().__init__(problem, opts)
        self.st = problem.structure
        self.basis = StateBasis.from_controller(initial, self.st, problem.inside(5e-3))
        self.k_prev = problem.response(initial)
        self.x_ref = parameters_of(self.st, self.basis, initial, problem.terms.omega)
        zero = problem.terms.residual(np.zeros_like(self.k_prev))
        self.scale = float(np.sqrt(np.sum(np.abs(zero) ** 2))) or 1.0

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
        return stack_real(U), np.concatenate([u0.real, u0.imag])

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
        w = problem.loop_points(self.grids.loop_stride)
        pd = problem.loop_values(self.grids.loop_stride)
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

    def free_roots(self, k: ct.StateSpace, x: NDArray) -> NDArray:
        af = self.next_free(x)
        return np.linalg.eigvals(af) if af.size else np.zeros(0, complex)

    def relocate(self, k: ct.StateSpace, x: NDArray, roots: NDArray) -> None:
        """The basis moves to ``(A_f − B_f C_σ, B_f)``; the iterate has ``Σ = I`` there."""
        self.basis = StateBasis(
            self.next_free(x), self.basis.B, self.problem.inside(5e-3), self.st.integrator
        )
        self.k_prev = self.problem.response(k)
        self.x_ref = parameters_of(self.st, self.basis, k, self.problem.terms.omega)


def _solve_program(A, b, pole, loop, margin, x_ref, opts) -> tuple[NDArray | None, str, float]:
    """Build and solve the program (constants, rebuilt per iteration: the MIMO programs
    are small and few), in the whitened coordinates of
    :class:`~hlddc_opt.refine.iterations.Whitening`."""
    white = Whitening(A, b, x_ref)
    to_y, c = white.to_y, white.c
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
    return white.x_of(y.value), prob.status, dt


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
