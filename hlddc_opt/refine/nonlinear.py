"""Nonlinear refinement: the exact weighted error, by CasADi and IPOPT.

Parameters. The free denominator ``D`` is a product of second-order sections (and
one first-order factor for an odd degree), each parametrised by its two reflection
coefficients ``k ∈ (−1, 1)`` on ``z/ρ``: the section ``z² + ρ k₁(1 + k₂) z + ρ² k₂``
has its roots inside ``|z| < ρ`` iff ``|k₁|, |k₂| < 1`` (the Schur–Cohn step-up
recursion of order 2), and every real stable section is reachable (real pairs become
complex pairs continuously). The ``k`` are IPOPT variables with box bounds ``|k| <=
1 − 10⁻⁹``, which an interior-point method keeps strictly satisfied at every iterate
(``bound_relax_factor = 0``): the poles stay inside ``ρ`` by construction. (``k =
tanh θ`` with free ``θ`` does the same without bounds, but saturates near the
boundary, where the poles of a good controller sit at small T, and IPOPT then
crawls.) Sections, rather than one recursion of full order, keep the problem well
conditioned when the poles crowd near ``z = 1`` at small ``T``. The numerator is
free, in coordinates whitened by the QR factor of the least-squares matrix at the
start. CasADi has no complex type: the grid powers are precomputed as real and
imaginary parts and the residuals assembled from them; the derivatives are CasADi's
exact ones. The loop condition, when on, is ``Re{φ z^{−n} / (φ_c z^{−n_c})} >= ε``
on the loop grid, the convex solution being the central controller. The start is the
convex solution; IPOPT's result replaces it only if it is better and passes the same
a posteriori checks. The data enter the program as CasADi parameters: IPOPT is built
once per structure and data shapes and re-solved by later designs
(:func:`hlddc_opt.refine.ipopt.cached`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import control as ct
import numpy as np
from numpy.typing import NDArray

from .ipopt import (
    ACCEPTED,
    FAILED,
    Program,
    ProgramData,
    cached,
    ipopt_options,
    ipopt_status,
)
from .problem import EPS_LOOP, Problem
from .structure import structure_parameters

__all__ = ["ACCEPTED", "FAILED", "NonlinearOutcome", "ipopt_status", "solve_nonlinear"]

K_MARGIN = 1e-9


@dataclass
class NonlinearOutcome:
    """What IPOPT found (the SISO and the MIMO nonlinear refinements).

    Attributes
    ----------
    controller : control.StateSpace
        The controller at IPOPT's point.
    objective : float
        Its objective.
    status : str
        IPOPT's return status (:func:`ipopt_status`).
    iterations : int
        IPOPT iterations.
    solve_time : float
        Time in IPOPT (s).
    x : ndarray or None
        SISO: the structure parameters ``[n; d]`` (monomial form) of the result.
    """

    controller: ct.StateSpace
    objective: float
    status: str
    iterations: int
    solve_time: float
    x: NDArray | None = None


class _Denominator:
    """Parametrisation of the free monic denominator ``D`` as a product of factors.

    ``"reflection"``: second-order sections ``z² + ρk₁(1 + k₂)z + ρ²k₂`` (conjugate
    pairs, or real roots paired by proximity) and one ``z + ρk`` for an odd degree,
    ``|k| < 1``. ``"polar"``: conjugate pairs ``z² − 2r cos(φ) z + r²`` with
    ``0 <= r < ρ``, ``0 <= φ <= π``, and real roots ``z − p`` with ``|p| < ρ``. Both
    are stable inside ``ρ`` by their box bounds alone.
    """

    def __init__(self, d: NDArray, radius: float, kind: str) -> None:
        self.radius = radius
        roots = np.roots(d) if d.size > 1 else np.zeros(0)
        cplx = sorted([r for r in roots if r.imag > 1e-12], key=lambda r: r.real)
        real = sorted([r.real for r in roots if abs(r.imag) <= 1e-12])
        lim = 1 - K_MARGIN
        self.kinds: list[str] = []
        p0: list[float] = []
        lb: list[float] = []
        ub: list[float] = []
        if kind == "reflection":
            factors = [np.real(np.poly([r, np.conj(r)])) for r in cplx]
            factors += [np.poly(real[i : i + 2]) for i in range(0, len(real) - 1, 2)]
            if len(real) % 2:
                factors.append(np.poly([real[-1]]))
            for f in factors:
                if f.size == 3:
                    p0 += list(reflection(f[1], f[2], radius))
                    self.kinds.append("k2")
                else:
                    p0.append(f[1] / radius)
                    self.kinds.append("k1")
            p0 = list(np.clip(p0, -lim, lim))
            lb, ub = [-lim] * len(p0), [lim] * len(p0)
        elif kind == "polar":
            for r in cplx:
                p0 += [min(abs(r), lim * radius), float(np.angle(r))]
                lb += [0.0, 0.0]
                ub += [lim * radius, np.pi]
                self.kinds.append("pair")
            for r in real:
                p0.append(float(np.clip(r, -lim * radius, lim * radius)))
                lb.append(-lim * radius)
                ub.append(lim * radius)
                self.kinds.append("real")
        else:
            raise ValueError(f"`parametrization` must be 'reflection' or 'polar', got {kind!r}.")
        self.p0, self.lb, self.ub = np.array(p0), np.array(lb), np.array(ub)

    @property
    def size(self) -> int:
        """Number of parameters (the degree of ``D``)."""
        return self.p0.size

    def factors(self, p) -> list[tuple]:
        """Coefficients ``(a1, a2)`` of ``z² + a1 z + a2`` or ``(a1,)`` of ``z + a1``."""
        out, i, rho = [], 0, self.radius
        for kind in self.kinds:
            if kind == "k2":
                out.append(section(p[i], p[i + 1], rho))
                i += 2
            elif kind == "k1":
                out.append((rho * p[i],))
                i += 1
            elif kind == "pair":
                r, phi = p[i], p[i + 1]
                cos = np.cos(phi) if isinstance(phi, float | np.floating) else ca.cos(phi)
                out.append((-2 * r * cos, r * r))
                i += 2
            else:
                out.append((-p[i],))
                i += 1
        return out

    def polynomial(self, p: NDArray) -> NDArray:
        """``D`` (descending coefficients) from numeric parameters."""
        d = np.array([1.0])
        for f in self.factors([float(v) for v in p]):
            d = np.polymul(d, [1.0, *f])
        return d


# ------------------------------------------------- complex algebra on (re, im) pairs
# CasADi has no complex type: both nonlinear programs (SISO here, MIMO in
# :mod:`.mimo_nonlinear`) carry complex quantities as pairs of real expressions.
def cmul(a, b):
    """``a b`` of two (re, im) pairs."""
    return a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]


def cadd(a, b):
    """``a + b`` of two (re, im) pairs."""
    return a[0] + b[0], a[1] + b[1]


def csub(a, b):
    """``a − b`` of two (re, im) pairs."""
    return a[0] - b[0], a[1] - b[1]


def cscale(a, s):
    """``a s`` of a (re, im) pair and a real `s`."""
    return a[0] * s, a[1] * s


def cinv(a):
    """``1/a`` of a (re, im) pair."""
    m = a[0] * a[0] + a[1] * a[1]
    return a[0] / m, -a[1] / m


# --------------------------------------------- second-order sections (both models)
def section(k1, k2, rho: float) -> tuple:
    """``(a1, a2)`` of ``z² + a1 z + a2`` from its reflection coefficients inside ``ρ``:
    ``a1 = ρ k1 (1 + k2)``, ``a2 = ρ² k2``; stable inside ``ρ`` iff ``|k1|, |k2| < 1``."""
    return rho * k1 * (1 + k2), rho**2 * k2


def reflection(a1: float, a2: float, rho: float) -> tuple[float, float]:
    """The reflection coefficients ``(k1, k2)`` of ``z² + a1 z + a2`` (:func:`section`'s
    inverse)."""
    k2 = a2 / rho**2
    return a1 / (rho * (1 + k2)), k2


def quadratic_at(zc: tuple, z2: tuple, a1, a2) -> tuple:
    """``z² + a1 z + a2`` as a (re, im) pair, `zc` and `z2` the pairs of ``z`` and ``z²``."""
    return z2[0] + a1 * zc[0] + a2, z2[1] + a1 * zc[1]


def linear_at(zc: tuple, a) -> tuple:
    """``z + a`` as a (re, im) pair."""
    return zc[0] + a, zc[1]


def dvalue(coefs: list[tuple], zc: tuple, z2: tuple, n: int) -> tuple:
    """Real and imaginary parts of ``D(z)`` on `n` points, the product of its factors
    ``z² + a1 z + a2`` (``coefs`` ``(a1, a2)``) and ``z + a1`` (``(a1,)``); `zc` and `z2`
    the pairs of ``z`` and ``z²`` (both models)."""
    re, im = ca.DM.ones(n), ca.DM.zeros(n)
    for cf in coefs:
        fac = quadratic_at(zc, z2, *cf) if len(cf) == 2 else linear_at(zc, cf[0])
        re, im = cmul((re, im), fac)
    return re, im


def _nvalue(vn: tuple, nv) -> tuple:
    """Real and imaginary parts of ``N`` from its Vandermonde rows `vn` (a pair)."""
    return ca.mtimes(vn[0], nv), ca.mtimes(vn[1], nv)


class _NLP:
    """The nonlinear program of :func:`solve_nonlinear` for one plant.

    Built in two steps: the numeric data (:attr:`data`, :attr:`flags`: the constructor
    and :meth:`add_loop`), then the expression graph on their symbols (:meth:`build`),
    which the same structure and shapes share across designs. ``x`` is the vector of
    IPOPT variables (the denominator parameters, and the whitened numerator when it is
    not eliminated), ``objective`` and ``g`` the objective and the constraints ``g >=
    lbg``, ``numerator(z)`` maps a solution to the numerator coefficients.
    """

    def __init__(
        self,
        problem: Problem,
        x0: NDArray,
        den: _Denominator,
        *,
        share: _NLP | None = None,
        j0: float | None = None,
        prefix: str = "",
    ) -> None:
        st = problem.structure
        self.problem, self.den = problem, den
        self.n_num = st.n_num
        # the objective without its constant part (the tracking objective's offset)
        if j0 is None:
            j0 = problem.objective_value(x0) - problem.offset
        self.j0 = max(j0, np.finfo(float).tiny)
        if share is None:
            _, d0 = st.split(x0)
            # whitened numerator coordinates: n = rinv @ y
            dz0 = problem.zD + problem.VD @ d0[1:]
            lsq = (problem.objective_weights / (problem.Fz * dz0))[:, None] * problem.VN
            _, r = np.linalg.qr(np.vstack([lsq.real, lsq.imag]))
            r = r * np.where(np.diag(r) < 0, -1.0, 1.0)[:, None]
            self.rinv = np.linalg.solve(r, np.eye(r.shape[0]))
            self.y0 = r @ x0[: self.n_num]
        else:  # another plant's program on the same variables (:class:`_PlantsNLP`)
            self.rinv, self.y0 = share.rinv, share.y0
        # variable projection for the interpolation objective of one plant: the
        # numerator is the least-squares optimum for the current denominator,
        # eliminated in closed form
        self.varpro = problem.objective == "interpolation" and j0 is None and share is None
        self.data = ProgramData(prefix)
        self.flags: list = [self.varpro, problem.loop_terms is None]
        self.lbg = np.zeros(0)
        self._objective_data()

    def _objective_data(self) -> None:
        problem, data = self.problem, self.data
        data.put("rinv", self.rinv)
        data.put("z", problem.z)
        data.put("z2", problem.z**2)
        data.put("F", problem.Fz)
        data.put("w", problem.weights)
        data.put("VN", problem.VN)
        data.put("j0", self.j0)
        if self.varpro:
            data.put("VR", problem.VN @ self.rinv)
            wpsi = problem.weights * problem.target.siso
            data.put("c", np.concatenate([wpsi.real, wpsi.imag]))
        if problem.loop_terms is None:
            data.put("psi", problem.target.siso)
        else:
            t = problem.loop_terms
            data.put("tw", t.weights)
            data.put("tp", t.plant)
            data.put("ta", t.a)
            data.put("tb", t.b)

    @property
    def key(self) -> tuple:
        """What the expression graph depends on: the structure, the data's shapes."""
        return (tuple(self.flags), self.data.shapes())

    def build(self, yv, pv, coefs: list) -> None:
        """The expression graph on the data's symbols and the variables `yv`, `pv`
        (the denominator's factors `coefs`): ``res``, ``objective``, ``g``."""
        self.yv, self.pv, self.coefs = yv, pv, coefs
        self.params = self.data.symbols()
        self.nv = None if self.varpro else ca.mtimes(self.data.r("rinv"), self.yv)
        self.res = self._residual()
        self.objective = ca.dot(self.res, self.res)
        self.g = self._loop() if "zl.re" in self.data.values else ca.MX(0, 1)

    @property
    def x(self):
        return self.pv if self.varpro else ca.vertcat(self.yv, self.pv)

    def _residual(self):
        """Weighted residuals, scaled so that the objective is 1 at the start."""
        problem, data = self.problem, self.data
        dr, di = dvalue(self.coefs, data.c("z"), data.c("z2"), problem.z.size)
        gr, gi = cmul(data.c("F"), (dr, di))  # G = F D
        w = data.r("w")
        if self.varpro:
            # variable projection (Golub–Pereyra): for fixed D the error is linear in
            # the numerator, whose least-squares optimum y*(D) is eliminated in closed form
            vrr, vri = data.c("VR")
            mod2_ = gr * gr + gi * gi
            br = (w * gr / mod2_) * vrr + (w * gi / mod2_) * vri
            bi = (w * gr / mod2_) * vri - (w * gi / mod2_) * vrr
            bmat = ca.vertcat(br, bi)
            ystar = ca.solve(ca.mtimes(bmat.T, bmat), ca.mtimes(bmat.T, data.r("c")))
            self.nv = ca.mtimes(data.r("rinv"), ystar)
        nr, ni = _nvalue(data.c("VN"), self.nv)
        if problem.loop_terms is None:
            er, ei = csub((nr, ni), cmul(data.c("psi"), (gr, gi)))  # w (N − Ψ G)/G
            mod2 = gr * gr + gi * gi
        else:
            w = data.r("tw")
            phr, phi_ = cadd((gr, gi), cmul(data.c("tp"), (nr, ni)))  # φ = G + P N
            an = cmul(data.c("ta"), (nr, ni))
            er, ei = cadd(an, cmul(data.c("tb"), (phr, phi_)))  # w (a N + b φ)/φ
            mod2 = phr * phr + phi_ * phi_
        sq = ca.sqrt(mod2 * data.r("j0"))
        return ca.vertcat(w * er / sq, w * ei / sq)  # objective ‖res‖², 1 at the start

    def add_loop(
        self, central: ct.LTI, omega: NDArray, pd: NDArray, modulus_margin: float
    ) -> None:
        """``Re{φ z^{−n} / φ̃_c} >= ε`` on the loop points, and the modulus margin: their
        data (the points near a bound are part of the structure)."""
        problem, st, data = self.problem, self.problem.structure, self.data
        zl = np.exp(1j * omega * problem.sampling_time)
        phi_c = problem.phi_tilde(central, omega, pd)
        q = zl ** (-st.order) / phi_c  # Re{q φ} >= ε with φ = F D + P N
        vnl, _, _, fl = st.vandermonde(zl)
        loop_data = {"zl": zl, "zl2": zl**2, "fl": fl, "pd": pd, "vnl": vnl, "q": q}
        for name, values in loop_data.items():
            data.put(name, values)
        lbg = [np.full(zl.size, EPS_LOOP)]
        self.near: dict[str, NDArray] = {}
        if modulus_margin > 0:
            # |1 + K P| = |φ|/|F D| >= m, scaled by |q|² (O(1) near the start); only
            # where the start is within a factor 2 of the bound (elsewhere a local
            # solve does not get there; the result is checked on the whole grid)
            near = np.flatnonzero(
                np.abs(1 + pd * problem.response(central, omega)) < 2 * modulus_margin
            )
            if near.size:
                self.near["margin"] = near
                data.put("aq.margin", np.abs(q[near]) ** 2)
                data.put("m2", modulus_margin**2)
        if problem.bounds:
            # |W X| <= |φ| with X = F D (S), N (K S), P N (T), scaled by |q|², where the
            # start is within a factor 2 of the bound (checked on the whole grid after)
            k_c = problem.response(central, omega)
            phi_c = np.abs(1 + pd * k_c)
            at = np.clip(np.searchsorted(problem.loop_plant.omega, omega), 0, None)
            x_c = {"sensitivity": np.ones_like(k_c), "control": k_c, "complementary": pd * k_c}
            for key, xc in x_c.items():
                w = getattr(problem.bounds, key)
                if w is None:
                    continue
                w = w[at]
                near = np.flatnonzero(w * np.abs(xc) > 0.5 * phi_c)
                if near.size:
                    self.near[key] = near
                    data.put(f"aq.{key}", np.abs(q[near]) ** 2)
                    data.put(f"wn.{key}", w[near] ** 2)
        lbg += [np.zeros(near.size) for near in self.near.values()]
        self.lbg = np.concatenate(lbg)
        self.flags.append(tuple((k, tuple(v)) for k, v in self.near.items()))

    def _loop(self):
        """The loop constraints' expressions (:meth:`add_loop`'s data)."""
        data, n = self.data, self.data.values["zl.re"].size
        dlr, dli = dvalue(self.coefs, data.c("zl"), data.c("zl2"), n)
        flr, fli = cmul(data.c("fl"), (dlr, dli))
        pdc = data.c("pd")
        phr_, phi2 = cadd((flr, fli), cmul(pdc, _nvalue(data.c("vnl"), self.nv)))  # φ = F D + P N
        qr, qi = data.c("q")
        g = qr * phr_ - qi * phi2  # Re{q φ}
        if "margin" in self.near:
            near, aq = self.near["margin"], data.r("aq.margin")
            g2 = aq * (phr_[near] ** 2 + phi2[near] ** 2) - data.r("m2") * aq * (
                flr[near] ** 2 + fli[near] ** 2
            )
            g = ca.vertcat(g, g2)
        bounds = [k for k in ("sensitivity", "control", "complementary") if k in self.near]
        if bounds:
            nr, ni = _nvalue(data.c("vnl"), self.nv)
            maps = {
                "sensitivity": (flr, fli),
                "control": (nr, ni),
                "complementary": cmul(pdc, (nr, ni)),
            }
            for key in bounds:
                near, xv = self.near[key], maps[key]
                aq = data.r(f"aq.{key}")
                gb = aq * (phr_[near] ** 2 + phi2[near] ** 2) - data.r(f"wn.{key}") * aq * (
                    xv[0][near] ** 2 + xv[1][near] ** 2
                )
                g = ca.vertcat(g, gb)
        return g

    def gauss_newton_hessian(self, p) -> ca.Function:
        """IPOPT's Lagrangian Hessian with the objective's part in Gauss–Newton form."""
        xv = self.x
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", self.g.shape[0])
        jac = ca.jacobian(self.res, xv)
        hess = 2 * lam_f * ca.mtimes(jac.T, jac)
        if self.g.shape[0]:
            hess = hess + ca.hessian(ca.dot(lam_g, self.g), xv)[0]
        return ca.Function(
            "hess_lag",
            [xv, p, lam_f, lam_g],
            [ca.triu(hess)],
            ["x", "p", "lam_f", "lam_g"],
            ["triu_hess_gamma_x_x"],
        )

    def numerator(self, zopt: NDArray, program: Program) -> NDArray:
        """Numerator coefficients at the solution."""
        if self.varpro:
            return np.asarray(program.extra["nstar"](zopt, self.data.vector())).ravel()
        return self.rinv @ zopt[: self.n_num]


class _PlantsNLP:
    """The nonlinear program of several plants: one :class:`_NLP` per plant on the same
    variables, their objectives aggregated (the mean, or the worst through an epigraph
    variable ``t``: ``min t`` with ``t >= J_ℓ`` for every plant, scaled to 1 at the
    start), every plant's loop condition and bounds.

    Parameters
    ----------
    plants : PlantSet
        The plants' problems and the aggregate.
    x0 : ndarray
        The start's structure parameters.
    den : _Denominator
        The denominator's parametrisation.
    """

    def __init__(self, plants: Any, x0: NDArray, den: _Denominator) -> None:
        parts = plants.parts
        self.worst = plants.aggregate == "worst"
        js = np.array([p.objective_value(x0) for p in parts])
        offsets = np.array([p.offset for p in parts])
        j0 = max(js) if self.worst else float(np.mean(js - offsets))
        first = _NLP(parts[0], x0, den, j0=j0, prefix="0:")
        self.subs = [first] + [
            _NLP(p, x0, den, share=first, j0=j0, prefix=f"{i}:")
            for i, p in enumerate(parts[1:], start=1)
        ]
        self.problem, self.den, self.varpro = plants, den, False
        self.n_num, self.y0, self.rinv = first.n_num, first.y0, first.rinv
        self.offsets = offsets / j0
        self.t0 = np.ones(1) if self.worst else np.zeros(0)

    @property
    def key(self) -> tuple:
        return (self.worst, self.offsets.size, tuple(sub.key for sub in self.subs))

    def vector(self) -> NDArray:
        """The parameters' values (every plant's data, then the worst case's offsets)."""
        offsets = self.offsets if self.worst else np.zeros(0)
        return np.concatenate([sub.data.vector() for sub in self.subs] + [offsets])

    def build(self, yv, pv, coefs: list) -> list:
        """Every plant's graph on the shared variables; the parameters' symbols."""
        self.yv, self.pv = yv, pv
        for sub in self.subs:
            sub.build(yv, pv, coefs)
        params = [s for sub in self.subs for s in sub.params]
        squares = [ca.dot(sub.res, sub.res) for sub in self.subs]
        if self.worst:
            self.tv = ca.MX.sym("t")
            offs = ca.MX.sym("offsets", len(squares))
            params.append(offs)
            self.objective = self.tv
            self.g_obj = ca.vertcat(*[self.tv - sq - offs[i] for i, sq in enumerate(squares)])
        else:
            self.tv = ca.MX(0, 1)
            self.objective = sum(squares) / len(squares)
            self.res = ca.vertcat(*[sub.res for sub in self.subs]) / np.sqrt(len(squares))
            self.g_obj = ca.MX(0, 1)
        return params

    @property
    def x(self):
        return ca.vertcat(self.yv, self.pv, self.tv)

    @property
    def g(self):
        return ca.vertcat(self.g_obj, *[sub.g for sub in self.subs])

    @property
    def lbg(self) -> NDArray:
        n_obj = self.offsets.size if self.worst else 0
        return np.concatenate([np.zeros(n_obj)] + [sub.lbg for sub in self.subs])

    def add_loop(self, central: ct.LTI, stride: int, modulus_margin: float) -> None:
        """Every plant's loop condition, margin and bounds (:meth:`_NLP.add_loop`)."""
        for sub in self.subs:
            p = sub.problem
            sub.add_loop(central, p.loop_points(stride), p.loop_values(stride), modulus_margin)

    def gauss_newton_hessian(self, p) -> ca.Function:
        if self.worst:
            raise ValueError(
                "`hessian='gauss-newton'` needs a least-squares objective; "
                "with several plants use aggregate='mean' or hessian='exact'."
            )
        return _NLP.gauss_newton_hessian(self, p)

    def numerator(self, zopt: NDArray, program: Program) -> NDArray:
        return self.rinv @ zopt[: self.n_num]


def _program(nlp: _NLP | _PlantsNLP, hessian: str, opts: dict[str, Any]) -> Program:
    """Build IPOPT on the graph of `nlp`'s structure, its data as parameters."""
    den = nlp.den
    yv = ca.MX.sym("y", nlp.n_num)
    pv = ca.MX.sym("d", den.size)
    coefs = den.factors([pv[i] for i in range(den.size)])
    if isinstance(nlp, _PlantsNLP):
        params = nlp.build(yv, pv, coefs)
    else:
        nlp.build(yv, pv, coefs)
        params = nlp.params
    p = ca.vertcat(*[ca.vec(s) for s in params]) if params else ca.MX(0, 1)
    if hessian == "gauss-newton":
        opts = {**opts, "hess_lag": nlp.gauss_newton_hessian(p)}
    extra = {}
    if nlp.varpro:
        extra["nstar"] = ca.Function("nstar", [nlp.pv, p], [nlp.nv])
    return Program("hlddc_refine", nlp.x, nlp.objective, nlp.g, p, opts, extra)


def solve_nonlinear(
    problem: Problem,
    start: ct.LTI,
    *,
    loop: bool,
    loop_stride: int = 4,
    modulus_margin: float = 0.0,
    solver_options: dict[str, Any] | None = None,
    parametrization: str = "reflection",
    hessian: str = "exact",
) -> NonlinearOutcome:
    """Minimise the exact objective from the feasible start `start` (the convex result).

    For the interpolation objective the numerator is eliminated by variable
    projection (the least-squares optimum for the current denominator, in closed
    form) and IPOPT works on the denominator parameters only. IPOPT is built once per
    structure and shapes of the data (:func:`hlddc_opt.refine.ipopt.cached`): a design
    whose program has the same structure as a recent one's re-solves it on its data.

    Parameters
    ----------
    problem : Problem or PlantSet
        The refinement problem (several plants: :class:`_PlantsNLP`).
    start : control.LTI
        Feasible start of ``problem.structure`` (the convex solution), also the
        central controller of the loop condition.
    loop : bool
        Impose the loop condition.
    loop_stride : int, optional
        Loop condition on every `loop_stride`-th point of the dense loop grid (the
        convex method's final grid).
    parametrization : {"reflection", "polar"}
        Of the denominator, see :class:`_Denominator`.
    hessian : {"exact", "gauss-newton"}
        Hessian of the objective given to IPOPT (the constraints' is exact).
    modulus_margin : float
        Impose ``|1 + P_d K| >= m`` on the loop grid (with `loop`).
    solver_options : dict, optional
        IPOPT options (with or without the ``ipopt.`` prefix).

    Returns
    -------
    NonlinearOutcome
    """
    if hessian not in ("exact", "gauss-newton"):
        raise ValueError(f"`hessian` must be 'exact' or 'gauss-newton', got {hessian!r}.")
    x0 = structure_parameters(start, problem.structure)
    _, d0 = problem.structure.split(x0)
    den = _Denominator(d0, problem.stability_radius, parametrization)
    several = len(getattr(problem, "parts", ())) > 1
    nlp = _PlantsNLP(problem, x0, den) if several else _NLP(problem, x0, den)
    if loop and problem.loop_plant is not None:
        if several:
            nlp.add_loop(start, loop_stride, modulus_margin)
        else:
            nlp.add_loop(
                start,
                problem.loop_points(loop_stride),
                problem.loop_values(loop_stride),
                modulus_margin,
            )
    opts = ipopt_options(solver_options)
    options_key = repr(sorted(opts.items()))
    key = ("siso", nlp.key, nlp.n_num, tuple(den.kinds), den.radius, hessian, options_key)
    program, held = cached(key, lambda: _program(nlp, hessian, opts))
    try:
        n_free = 0 if nlp.varpro else nlp.n_num
        t0 = nlp.t0 if several else np.zeros(0)
        lbx = np.concatenate([np.full(n_free, -np.inf), den.lb, np.full(t0.size, -np.inf)])
        ubx = np.concatenate([np.full(n_free, np.inf), den.ub, np.full(t0.size, np.inf)])
        p0 = den.p0 if nlp.varpro else np.concatenate([nlp.y0, den.p0, t0])
        pvals = nlp.vector() if several else nlp.data.vector()
        zopt, stats, dt = program.solve(p0, pvals, lbx, ubx, nlp.lbg)
        d_opt = zopt[n_free : n_free + den.size]
        xf = np.concatenate([nlp.numerator(zopt, program), den.polynomial(d_opt)[1:]])
    finally:
        if held:
            program.lock.release()
    return NonlinearOutcome(
        controller=ct.ss(problem.controller(xf)),
        x=xf,
        objective=problem.objective_value(xf),
        status=ipopt_status(stats),
        iterations=int(stats.get("iter_count", -1)),
        solve_time=dt,
    )
