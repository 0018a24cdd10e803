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

import control as ct
import numpy as np
from numpy.typing import NDArray

from .conic import ConicProgram, svec
from .iterations import Iterations, Whitening, stack_real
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
    """Build and solve the program (rebuilt per iteration) in the whitened coordinates of
    :class:`~hlddc_opt.refine.iterations.Whitening`, given to Clarabel directly
    (:class:`~hlddc_opt.refine.conic.ConicProgram`): the parameters ``y``, then one
    margin variable ``t`` per loop point when a modulus margin is imposed."""
    white = Whitening(A, b, x_ref)
    ny = A.shape[1]
    n_t = loop[0].shape[0] if loop is not None and margin > 0 else 0
    prog = ConicProgram(ny + n_t)
    prog.least_squares(white.c)
    _hermitian_psd(prog, white.to_y, pole[0], pole[1], EPS_POLE)
    if loop is not None:
        _loop_constraints(prog, white.to_y, loop, margin)
    sol = prog.solve(opts)
    x = None if sol.y is None else white.x_of(sol.y[:ny])
    return x, sol.status, sol.solve_time


def _affine(to_y, cols: NDArray, z0: NDArray):
    """The affine map ``x -> Z_0 + Σ x_j Z_j`` in whitened coordinates, entrywise:
    ``(coef (nl, p, p, ny) complex, const (nl, p, p))``."""
    nl, nx, p, _ = cols.shape
    flat = np.moveaxis(cols, 1, -1).reshape(nl * p * p, nx)
    return (to_y(flat.real) + 1j * to_y(flat.imag)).reshape(nl, p, p, -1), z0


def _hermitian_psd(
    prog: ConicProgram, to_y, cols: NDArray, z0: NDArray, eps: float, margin: bool = False
) -> None:
    """``Herm(Z(x)) ⪰ (t + ε) I`` at every point, each block scaled to unit size.

    For p = 2 the 2 × 2 Hermitian cone is a Lorentz cone,
    ``[[a, b], [b̄, d]] ⪰ 0 ⟺ ‖(2 Re b, 2 Im b, a − d)‖ <= a + d``: a second-order cone
    of dimension 4 per point. For p > 2, a real ``2p × 2p`` semidefinite cone per point
    (the real embedding ``[[Re, −Im], [Im, Re]]``, symmetric for a Hermitian block).
    With `margin`, ``t`` is the point's margin variable (after the parameters in `prog`),
    in units of the unscaled blocks (:func:`_scales`).
    """
    hc, h0 = _affine(to_y, cols, z0)
    hc = (hc + np.conj(np.swapaxes(hc, 1, 2))) / 2
    h0 = (h0 + np.conj(np.swapaxes(h0, 1, 2))) / 2
    nl, p, ny = hc.shape[0], hc.shape[1], hc.shape[-1]
    scale = _scales(hc)
    hc, h0 = hc * scale[:, None, None, None], h0 * scale[:, None, None]
    # the shift (t + ε) I: its constant part, and its t column (one per point)
    shift0 = scale * eps
    tcol = np.zeros((nl, prog.n - ny))
    if margin:
        tcol[np.arange(nl), np.arange(nl)] = scale
    if p == 2:
        a, d, c01 = hc[:, 0, 0, :].real, hc[:, 1, 1, :].real, hc[:, 0, 1, :]
        a0, d0, b0 = h0[:, 0, 0].real, h0[:, 1, 1].real, h0[:, 0, 1]
        none = np.zeros_like(tcol)
        rows = [
            np.hstack([a + d, -2 * tcol]),
            np.hstack([2 * c01.real, none]),
            np.hstack([2 * c01.imag, none]),
            np.hstack([a - d, none]),
        ]
        consts = [a0 + d0 - 2 * shift0, 2 * b0.real, 2 * b0.imag, a0 - d0]
        G = np.stack(rows, axis=1).reshape(-1, prog.n)
        h = -np.stack(consts, axis=1).ravel()
        prog.soc(G, h, 4, lazy=True)
        return
    k = 2 * p
    emb_c = np.concatenate([np.concatenate([hc.real, -hc.imag], 2),
                            np.concatenate([hc.imag, hc.real], 2)], 1)  # fmt: skip
    emb_0 = np.concatenate([np.concatenate([h0.real, -h0.imag], 2),
                            np.concatenate([h0.imag, h0.real], 2)], 1)  # fmt: skip
    r, c, sq = svec(k)
    diag = (r == c).astype(float)
    G = np.concatenate(
        [emb_c[:, r, c, :] * sq[None, :, None], -diag[None, :, None] * tcol[:, None, :]], axis=2
    )
    h = -(emb_0[:, r, c] * sq[None, :] - diag[None, :] * shift0[:, None])
    prog.psd(G.reshape(-1, prog.n), h.ravel(), k)


def _scales(hc: NDArray) -> NDArray:
    return 1.0 / np.maximum(np.sqrt(np.sum(np.abs(hc) ** 2, axis=(1, 2, 3))), 1e-300)


def _loop_constraints(prog: ConicProgram, to_y, loop, margin: float) -> None:
    """``Herm(V ĉ (Σ + P_d N)) ⪰ (t + ε) I`` and ``t >= m (1 + ‖Σ − I‖_F)``."""
    cols, z0, delta = loop
    if margin <= 0:
        _hermitian_psd(prog, to_y, cols, z0, EPS_LOOP)
        return
    nl = cols.shape[0]
    _hermitian_psd(prog, to_y, cols, z0, EPS_LOOP, margin=True)
    dc, _ = _affine(to_y, delta, np.zeros(delta.shape[:1] + delta.shape[2:]))
    flat = dc.reshape(nl, -1, dc.shape[-1])  # (nl, p², ny): Σ − I is linear in x
    ny, q = flat.shape[-1], flat.shape[1]
    # (t/m − 1, Re(Σ − I), Im(Σ − I)) in a cone of dimension 1 + 2p², point by point
    G = np.zeros((nl, 1 + 2 * q, prog.n))
    G[np.arange(nl), 0, ny + np.arange(nl)] = 1.0 / margin
    G[:, 1 : 1 + q, :ny] = flat.real
    G[:, 1 + q :, :ny] = flat.imag
    h = np.zeros((nl, 1 + 2 * q))
    h[:, 0] = 1.0
    prog.soc(G.reshape(-1, prog.n), h.ravel(), 1 + 2 * q)
