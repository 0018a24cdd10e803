"""Nonlinear MIMO refinement: the exact objective by CasADi and IPOPT, from the convex result.

Parameters: the controller in a real modal form of its McMillan degree,

    K(z) = D + Σ_b C_b (zI − A_b)⁻¹ B_b + C_I/(z − 1),

with one block per real pole (``A_b = [r]``, ``|r| <= ρ``) or per complex pair
(``A_b`` the companion matrix of ``z² + ρ k₁(1 + k₂) z + ρ² k₂``, ``|k₁|, |k₂| < 1``:
the reflection coefficients of :mod:`.nonlinear`, roots inside ``ρ`` iff the box bounds
hold). The poles stay inside ``ρ`` at every IPOPT iterate by the bounds alone
(``bound_relax_factor = 0``); the ``p`` integrators are fixed. One column of each
``B_b`` (its best-conditioned input) is fixed to the canonical ``[0, 1]ᵀ`` (``[1]``),
which removes the similarity freedom of the block. CasADi has no complex type: each
``p × p`` complex matrix over the grid is a nested list of (real, imaginary) column
pairs; inverses and determinants by cofactors (``p <= 4``).

Objective: the exact ``Σ_i ‖R_i‖_F²`` of :class:`.mimo_problem.MimoTerms`, scaled to 1
at the start. Loop condition, the generalised Nyquist criterion in scalar form:
``Re{(det(zI − A_K)/det(zI − A_c)) det(I + P_d K)/det(I + P_d K_c)} >= ε`` on the loop
points with the start as the central ``K_c`` (1 at the start; the block determinants
are the section polynomials). The modulus margin where the start is within 2× of
it: the leading principal minors of ``(I + P_d K)ᴴ(I + P_d K) − m² I`` are
nonnegative. IPOPT's result replaces the convex one only if it is better and passes
the same a posteriori checks (in the driver). The data enter the program as CasADi
parameters: IPOPT is built once per structure and data shapes and re-solved by later
designs (:func:`hlddc_opt.refine.ipopt.cached`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import control as ct
import numpy as np
from numpy.typing import NDArray

from ..exceptions import MIMONotImplementedError
from .ipopt import Program, ProgramData, cached, ipopt_options, ipopt_status
from .mimo_problem import MimoProblem, split_integrators
from .nonlinear import (
    K_MARGIN,
    NonlinearOutcome,
    cadd,
    cinv,
    cmul,
    cscale,
    csub,
    dvalue,
    linear_at,
    quadratic_at,
    reflection,
    section,
)
from .problem import EPS_LOOP

__all__ = ["MAX_P", "solve_nonlinear"]

#: largest p of the cofactor formulas (p! terms)
MAX_P = 4


# --------------------------------------------------------------- complex matrices
def _matmul(a: list, b: list) -> list:
    out = []
    for r in range(len(a)):
        row = []
        for s in range(len(b[0])):
            acc = cmul(a[r][0], b[0][s])
            for k in range(1, len(b)):
                acc = cadd(acc, cmul(a[r][k], b[k][s]))
            row.append(acc)
        out.append(row)
    return out


def _minor(a: list, i: int, j: int) -> list:
    return [[a[r][s] for s in range(len(a)) if s != j] for r in range(len(a)) if r != i]


def _det(a: list):
    """Determinant by cofactor expansion along the first row."""
    if len(a) == 1:
        return a[0][0]
    acc = None
    for j in range(len(a)):
        term = cmul(a[0][j], _det(_minor(a, 0, j)))
        acc = term if acc is None else (cadd(acc, term) if j % 2 == 0 else csub(acc, term))
    return acc


def _adj(a: list) -> list:
    """Adjugate (transposed cofactors)."""
    p = len(a)
    if p == 1:
        n = a[0][0][0].shape[0]
        return [[(ca.DM.ones(n), ca.DM.zeros(n))]]
    out = [[None] * p for _ in range(p)]
    for i in range(p):
        for j in range(p):
            d = _det(_minor(a, i, j))
            out[j][i] = d if (i + j) % 2 == 0 else (-d[0], -d[1])
    return out


# ------------------------------------------------------------------ modal start
@dataclass
class _Block:
    kind: str  # "real" or "pair"
    a: NDArray  # the block
    b: NDArray  # (size, p)
    c: NDArray  # (p, size)
    pivot: int  # the input whose column is fixed


def _modal_blocks(a: NDArray, b: NDArray, c: NDArray) -> list[_Block]:
    """Real poles as 1 × 1 blocks, complex pairs as companion blocks, each with one
    input column fixed to the canonical one (controllable canonical form for it)."""
    if a.shape[0] == 0:
        return []
    lam, v = np.linalg.eig(a)
    cols, kinds = [], []
    used = np.zeros(lam.size, bool)
    for i in np.argsort(-np.abs(lam)):
        if used[i]:
            continue
        if abs(lam[i].imag) <= 1e-10 * max(1.0, abs(lam[i])):
            cols.append(np.real(v[:, [i]]))
            kinds.append("real")
            used[i] = True
        else:
            j = int(np.argmin(np.where(used, np.inf, np.abs(lam - np.conj(lam[i])))))
            vi = v[:, i] if lam[i].imag > 0 else v[:, j]
            cols.append(np.stack([vi.real, vi.imag], axis=1))
            kinds.append("pair")
            used[[i, j]] = True
    tm = np.hstack(cols)
    tinv = np.linalg.inv(tm)
    am, bm, cm = tinv @ a @ tm, tinv @ b, c @ tm
    blocks, k = [], 0
    for kind in kinds:
        s = 1 if kind == "real" else 2
        ab, bb, cb = am[k : k + s, k : k + s], bm[k : k + s], cm[:, k : k + s]
        k += s
        if kind == "real":
            piv = int(np.argmax(np.abs(bb[0])))
            g = bb[0, piv]
            blocks.append(_Block(kind, np.real(ab), bb / g, cb * g, piv))
            continue
        # controllable canonical form from the best-conditioned input
        best = None
        for piv in range(bb.shape[1]):
            w = np.stack([bb[:, piv], ab @ bb[:, piv]], axis=1)
            cond = np.linalg.cond(w)
            if best is None or cond < best[0]:
                best = (cond, piv, w)
        _, piv, w = best
        a1, a2 = -np.trace(ab), np.linalg.det(ab)
        wc = np.array([[0.0, 1.0], [1.0, -a1]])
        t = w @ np.linalg.inv(wc)
        ti = np.linalg.inv(t)
        blocks.append(_Block(kind, np.array([[0.0, 1.0], [-a2, -a1]]), ti @ bb, cb @ t, piv))
    return blocks


# ----------------------------------------------------------------- the program
class _NLP:
    """The program in CasADi MX (module docstring).

    Built in two steps, as the SISO model's: the numeric data (:attr:`data`,
    :attr:`flags`: the constructor and :meth:`add_loop`), then the expression graph on
    their symbols (:meth:`build`), which the same structure and shapes share across
    designs (:func:`hlddc_opt.refine.ipopt.cached`).
    """

    def __init__(self, problem: MimoProblem, start: ct.StateSpace):
        self.problem = problem
        self.st = st = problem.structure
        self.rho = problem.stability_radius
        af, bf, cf, bi, ci, d = split_integrators(start)
        self.blocks = _modal_blocks(af, bf, cf)
        ci = ci @ bi if st.integrator else ci  # integrator states with B_I = I
        self.p = p = st.p
        #: the variables: (name, shape), their start and bounds
        self.layout: list[tuple[str, tuple[int, int]]] = []
        x0, lb, ub = [], [], []

        def var(name, shape, value, lo=-np.inf, hi=np.inf):
            self.layout.append((name, shape))
            x0.append(np.asarray(value, float).reshape(shape).ravel(order="F"))
            lb.append(np.full(int(np.prod(shape)), lo))
            ub.append(np.full(int(np.prod(shape)), hi))

        lim = 1 - K_MARGIN
        for i, blk in enumerate(self.blocks):
            if blk.kind == "real":
                r = float(np.clip(blk.a[0, 0], -lim * self.rho, lim * self.rho))
                var(f"r{i}", (1, 1), r, -lim * self.rho, lim * self.rho)
            else:
                k1, k2 = reflection(-blk.a[1, 1], -blk.a[1, 0], self.rho)
                var(f"k{i}", (2, 1), np.clip([k1, k2], -lim, lim), -lim, lim)
            free = [j for j in range(p) if j != blk.pivot]
            var(f"B{i}", (blk.b.shape[0], len(free)), blk.b[:, free])
            var(f"C{i}", blk.c.shape, blk.c)
        if st.integrator:
            var("CI", (p, p), ci)
        if not st.strictly_proper:
            var("D", (p, p), d)
        self.x0, self.lb, self.ub = (np.concatenate(v) for v in (x0, lb, ub))
        self.start = start
        self.j0 = max(problem.objective_of(start), np.finfo(float).tiny)
        self.data = ProgramData()
        self.flags: list = [
            p,
            self.rho,
            st.integrator,
            st.strictly_proper,
            tuple((blk.kind, blk.b.shape, blk.pivot) for blk in self.blocks),
            problem.terms.kind,
        ]
        self.lbg = np.zeros(0)
        self._objective_data()

    @property
    def key(self) -> tuple:
        """What the expression graph depends on: the structure, the data's shapes."""
        return ("mimo", tuple(self.flags), tuple(self.layout), self.data.shapes())

    # ------------------------------------------------------------- data
    def _put_grid(self, name: str, z: NDArray) -> None:
        """The points ``z``, ``z²`` and, with integrators, ``1/(z − 1)``."""
        self.data.put(name, z, pair=True)
        self.data.put(f"{name}^2", z**2, pair=True)
        if self.st.integrator:
            self.data.put(f"1/({name}-1)", 1.0 / (z - 1.0), pair=True)

    def _put_matrix(self, name: str, values: NDArray) -> None:
        """(N, p, p) values, entry by entry."""
        for r in range(values.shape[1]):
            for s in range(values.shape[2]):
                self.data.put(f"{name}[{r},{s}]", values[:, r, s], pair=True)

    def _matrix(self, name: str, shape: tuple[int, int]) -> list:
        """The symbols of :meth:`_put_matrix` as a nested list of pairs."""
        return [[self.data.c(f"{name}[{r},{s}]") for s in range(shape[1])]
                for r in range(shape[0])]  # fmt: skip

    def _objective_data(self) -> None:
        terms = self.problem.terms
        self._put_grid("z", np.exp(1j * terms.omega * self.problem.sampling_time))
        if terms.kind == "interpolation":
            names: tuple[str, ...] = ("target", "left", "right")
        else:
            names = ("plant", "a", "b", "left")
        for name in names:
            self._put_matrix(name, getattr(terms, name))
        # CasADi divides by a constant as a product with its inverse: so does the graph
        self.data.put("1/j0", 1.0 / self.j0)

    def add_loop(self, omega: NDArray, pd: NDArray, margin: float) -> None:
        """The scalar Nyquist condition and the margin minors (module docstring): their
        data (the points near the margin are part of the structure)."""
        problem, p = self.problem, self.p
        z = np.exp(1j * omega * problem.sampling_time)
        xc = np.eye(p) + pd @ problem.response(self.start, omega)
        dc = np.linalg.det(xc)
        self._put_grid("zl", z)
        self._put_matrix("pd", pd)
        self.data.put("1/dc", 1.0 / dc, pair=True)
        # det(zI − A_free) of the start, the sections' denominators
        start = np.ones(z.size, dtype=complex)
        for blk in self.blocks:
            if blk.kind == "real":
                start *= z - blk.a[0, 0]
            else:
                start *= z**2 - blk.a[1, 1] * z - blk.a[1, 0]
        self.data.put("1/start", 1.0 / start, pair=True)
        lbg = [np.full(z.size, EPS_LOOP)]
        near = np.flatnonzero(np.linalg.svd(xc, compute_uv=False)[:, -1] < 2 * margin)
        self.near = near if margin > 0 and near.size else None
        if self.near is not None:
            scale = ca.DM(1.0 / np.abs(dc[near]) ** (2.0 / p))
            for m in range(1, p + 1):
                # scale**m as CasADi takes the power (a constant of the graph before)
                self.data.put(f"scale^{m}", np.asarray(scale**m).ravel())
                lbg.append(np.zeros(near.size))
            self.data.put("m2", margin**2)
        self.lbg = np.concatenate(lbg)
        self.flags.append(None if self.near is None else tuple(near))

    # ------------------------------------------------------------ graph
    def build(self) -> list:
        """The expression graph on the variables and the data's symbols; the parameters."""
        syms = [ca.MX.sym(name, *shape) for name, shape in self.layout]
        self.x = ca.vertcat(*[ca.vec(s) for s in syms])
        it = iter(syms)
        self.pole_vars, self.b_vars, self.c_vars = [], [], []
        for _ in self.blocks:
            self.pole_vars.append(next(it))
            self.b_vars.append(next(it))
            self.c_vars.append(next(it))
        self.ci = next(it) if self.st.integrator else None
        self.d = next(it) if not self.st.strictly_proper else None
        params = self.data.symbols()
        self.objective = self._objective()
        self.g = self._loop() if "zl.re" in self.data.values else ca.MX(0, 1)
        return params

    def _section(self, i: int):
        """``(a1, a2)`` of a pair block, or ``r`` of a real one (symbolic)."""
        v = self.pole_vars[i]
        if self.blocks[i].kind == "real":
            return v[0]
        return section(v[0], v[1], self.rho)

    def _bmat(self, i: int) -> list:
        """``B_b`` as nested symbolic entries, the pivot column canonical."""
        blk, bv = self.blocks[i], self.b_vars[i]
        size = blk.b.shape[0]
        free = [j for j in range(self.p) if j != blk.pivot]
        out = []
        for u in range(size):
            row = []
            for j in range(self.p):
                if j == blk.pivot:
                    row.append(float(u == size - 1))
                else:
                    row.append(bv[u, free.index(j)])
            out.append(row)
        return out

    def _k(self, grid: str) -> list:
        """``K(z)`` on the points `grid` (:meth:`_put_grid`) as a nested list of pairs."""
        p, n = self.p, self.data.values[f"{grid}.re"].size
        zero = (ca.DM.zeros(n), ca.DM.zeros(n))
        k = [[zero for _ in range(p)] for _ in range(p)]
        if self.d is not None:
            k = [[(ca.DM.ones(n) * self.d[r, s], ca.DM.zeros(n)) for s in range(p)]
                 for r in range(p)]  # fmt: skip
        zc, z2 = self.data.c(grid), self.data.c(f"{grid}^2")
        for i, blk in enumerate(self.blocks):
            bm, cv = self._bmat(i), self.c_vars[i]
            if blk.kind == "real":
                g = [[cinv(linear_at(zc, -self._section(i)))]]
            else:
                a1, a2 = self._section(i)
                det = cinv(quadratic_at(zc, z2, a1, a2))
                g = [
                    [cmul(det, (zc[0] + a1, zc[1])), cscale(det, 1.0)],
                    [cscale(det, -a2), cmul(det, zc)],
                ]
            size = len(g)
            for r in range(p):
                for s in range(p):
                    acc = k[r][s]
                    for u in range(size):
                        for v in range(size):
                            coef = cv[r, u] * bm[v][s]
                            acc = cadd(acc, cscale(g[u][v], coef))
                    k[r][s] = acc
        if self.ci is not None:
            gi = self.data.c(f"1/({grid}-1)")
            k = [[cadd(k[r][s], cscale(gi, self.ci[r, s])) for s in range(p)] for r in range(p)]
        return k

    def _sections(self, grid: str):
        """``det(zI − A_free) z^{−n_f}`` (symbolic) over the start's value (numeric)."""
        n = self.data.values[f"{grid}.re"].size
        coefs = [
            (-self._section(i),) if blk.kind == "real" else self._section(i)
            for i, blk in enumerate(self.blocks)
        ]
        det = dvalue(coefs, self.data.c(grid), self.data.c(f"{grid}^2"), n)
        return cmul(det, self.data.c("1/start"))

    def _objective(self):
        terms, p = self.problem.terms, self.p
        n = self.data.values["z.re"].size
        k = self._k("z")
        pp = (p, p)
        if terms.kind == "interpolation":
            diff = [[csub(k[a][b], self.data.c(f"target[{a},{b}]")) for b in range(p)]
                    for a in range(p)]  # fmt: skip
            res = _matmul(_matmul(self._matrix("left", pp), diff), self._matrix("right", pp))
        else:
            x = self._return_difference(self._matrix("plant", pp), k, n)
            ak, bx = _matmul(self._matrix("a", pp), k), _matmul(self._matrix("b", pp), x)
            num = [[cadd(u, v) for u, v in zip(r1, r2, strict=True)]
                   for r1, r2 in zip(ak, bx, strict=True)]  # fmt: skip
            num = _matmul(_matmul(self._matrix("left", pp), num), _adj(x))
            inv_d = cinv(_det(x))
            res = [[cmul(e, inv_d) for e in row] for row in num]
        total = 0
        for row in res:
            for e in row:
                total = total + ca.dot(e[0], e[0]) + ca.dot(e[1], e[1])
        return total * self.data.r("1/j0")

    def _return_difference(self, pd: list, k: list, n: int) -> list:
        pk = _matmul(pd, k)
        one = (ca.DM.ones(n), ca.DM.zeros(n))
        return [[cadd(pk[a][b], one) if a == b else pk[a][b] for b in range(self.p)]
                for a in range(self.p)]  # fmt: skip

    def _loop(self):
        p, n = self.p, self.data.values["zl.re"].size
        x = self._return_difference(self._matrix("pd", (p, p)), self._k("zl"), n)
        ratio = cmul(cmul(_det(x), self.data.c("1/dc")), self._sections("zl"))
        gs = [ratio[0]]
        if self.near is not None:
            near = self.near
            sub = [[(e[0][near], e[1][near]) for e in row] for row in x]
            herm = _matmul([[(e[0], -e[1]) for e in col] for col in zip(*sub, strict=True)], sub)
            m2 = self.data.r("m2")
            herm = [[(e[0] - m2, e[1]) if a == b else e for b, e in enumerate(row)]
                    for a, row in enumerate(herm)]  # fmt: skip
            for m in range(1, p + 1):
                gs.append(_det([row[:m] for row in herm[:m]])[0] * self.data.r(f"scale^{m}"))
        return ca.vertcat(*gs)

    def controller(self, sol: NDArray) -> ct.StateSpace:
        """The state space at a solution."""
        vals, off = [], 0
        for _, shape in self.layout:
            size = int(np.prod(shape))
            vals.append(np.asarray(sol[off : off + size]).reshape(shape, order="F"))
            off += size
        nb = len(self.blocks)
        poles, bs, cs = vals[0 : 3 * nb : 3], vals[1 : 3 * nb : 3], vals[2 : 3 * nb : 3]
        rest = vals[3 * nb :]
        ci = rest.pop(0) if self.st.integrator else None
        d = rest.pop(0) if not self.st.strictly_proper else np.zeros((self.p, self.p))
        a_blocks, b_rows, c_cols = [], [], []
        for blk, pv, bv, cv in zip(self.blocks, poles, bs, cs, strict=True):
            if blk.kind == "real":
                a_blocks.append(np.array([[float(pv.ravel()[0])]]))
            else:
                k1, k2 = pv.ravel()
                a1, a2 = self.rho * k1 * (1 + k2), self.rho**2 * k2
                a_blocks.append(np.array([[0.0, 1.0], [-a2, -a1]]))
            size = blk.b.shape[0]
            b = np.zeros((size, self.p))
            free = [j for j in range(self.p) if j != blk.pivot]
            b[:, free] = bv.reshape(size, len(free))
            b[size - 1, blk.pivot] = 1.0
            b_rows.append(b)
            c_cols.append(cv.reshape(self.p, size))
        p = self.p
        a = np.zeros((0, 0))
        for ab in a_blocks:
            a = np.block([[a, np.zeros((a.shape[0], ab.shape[0]))],
                          [np.zeros((ab.shape[0], a.shape[0])), ab]])  # fmt: skip
        b = np.vstack(b_rows) if b_rows else np.zeros((0, p))
        c = np.hstack(c_cols) if c_cols else np.zeros((p, 0))
        if ci is not None:
            n = a.shape[0]
            a = np.block([[a, np.zeros((n, p))], [np.zeros((p, n)), np.eye(p)]])
            b = np.vstack([b, np.eye(p)])
            c = np.hstack([c, ci.reshape(p, p)])
        return ct.ss(a, b, c, d.reshape(p, p), self.problem.sampling_time)


def solve_nonlinear(
    problem: MimoProblem,
    start: ct.StateSpace,
    *,
    loop: bool,
    loop_stride: int = 4,
    modulus_margin: float = 0.0,
    solver_options: dict[str, Any] | None = None,
    parametrization: str = "reflection",
    hessian: str = "exact",
) -> NonlinearOutcome:
    """Minimise the exact MIMO objective from the convex result `start`.

    Parameters
    ----------
    problem : MimoProblem
        The refinement problem.
    start : control.StateSpace
        The convex result (stabilising); also the loop central.
    loop : bool
        Impose the loop condition.
    loop_stride : int
        Every `loop_stride`-th point of the dense loop grid.
    modulus_margin : float
        Imposed ``σ_min(I + P_d K) >= m`` where the start is within 2× of it.
    solver_options : dict, optional
        IPOPT options.
    parametrization, hessian : str, optional
        The SISO model's choices (:func:`hlddc_opt.refine.nonlinear.solve_nonlinear`);
        the MIMO model has one of each (modal blocks of reflection coefficients, the
        exact Hessian), so that these are not read.

    Returns
    -------
    NonlinearOutcome

    Raises
    ------
    MIMONotImplementedError
        ``p > 4`` (the cofactor formulas).
    """
    if problem.structure.p > MAX_P:
        raise MIMONotImplementedError(
            f"method='nonlinear' handles MIMO plants up to {MAX_P}x{MAX_P}; use method='convex'."
        )
    nlp = _NLP(problem, start)
    if loop and problem.loop_plant is not None:
        nlp.add_loop(
            problem.loop_points(loop_stride), problem.loop_values(loop_stride), modulus_margin
        )
    opts = ipopt_options(solver_options)

    def build() -> Program:
        params = nlp.build()
        p = ca.vertcat(*[ca.vec(s) for s in params]) if params else ca.MX(0, 1)
        return Program("hlddc_mimo", nlp.x, nlp.objective, nlp.g, p, opts)

    program, held = cached((nlp.key, repr(sorted(opts.items()))), build)
    try:
        zopt, stats, dt = program.solve(nlp.x0, nlp.data.vector(), nlp.lb, nlp.ub, nlp.lbg)
    finally:
        if held:
            program.lock.release()
    k = nlp.controller(zopt)
    return NonlinearOutcome(
        controller=k,
        objective=problem.objective_of(k),
        status=ipopt_status(stats),
        iterations=int(stats.get("iter_count", -1)),
        solve_time=dt,
    )
