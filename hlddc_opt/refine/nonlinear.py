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
a posteriori checks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import control as ct
import numpy as np
from numpy.typing import NDArray

from .ipopt import ACCEPTED, FAILED, ipopt_options, ipopt_status, run_ipopt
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


def cconst(values: NDArray):
    """Complex values as a (re, im) pair of CasADi constants."""
    values = np.asarray(values, dtype=complex)
    return ca.DM(values.real), ca.DM(values.imag)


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


class _NLP:
    """The nonlinear program of :func:`solve_nonlinear`, assembled in CasADi MX.

    ``x`` is the vector of IPOPT variables (the denominator parameters, and the
    whitened numerator when it is not eliminated), ``objective`` and ``g`` the
    objective and the constraints ``g >= lbg``, ``numerator(z)`` maps a solution to
    the numerator coefficients.
    """

    def __init__(
        self,
        problem: Problem,
        x0: NDArray,
        den: _Denominator,
        *,
        share: _NLP | None = None,
        j0: float | None = None,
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
            self.yv = ca.MX.sym("y", self.n_num)
            self.pv = ca.MX.sym("d", den.size)
            self.coefs = den.factors([self.pv[i] for i in range(den.size)])
        else:  # another plant's program on the same variables (:class:`_PlantsNLP`)
            self.rinv, self.y0, self.yv = share.rinv, share.y0, share.yv
            self.pv, self.coefs = share.pv, share.coefs
        # variable projection for the interpolation objective of one plant: the
        # numerator is the least-squares optimum for the current denominator,
        # eliminated in closed form
        self.varpro = problem.objective == "interpolation" and j0 is None and share is None
        self.nv = None if self.varpro else ca.mtimes(ca.DM(self.rinv), self.yv)
        self.res = self._residual()
        self.objective = ca.dot(self.res, self.res)
        self.g = ca.MX(0, 1)
        self.lbg = np.zeros(0)

    @property
    def x(self):
        return self.pv if self.varpro else ca.vertcat(self.yv, self.pv)

    def dvalue(self, z: NDArray) -> tuple:
        """Real and imaginary parts of ``D(z)``, the product of its factors."""
        re, im = ca.DM.ones(z.size), ca.DM.zeros(z.size)
        zc, z2 = cconst(z), cconst(z**2)
        for cf in self.coefs:
            fac = quadratic_at(zc, z2, *cf) if len(cf) == 2 else linear_at(zc, cf[0])
            re, im = cmul((re, im), fac)
        return re, im

    def nvalue(self, vn: NDArray) -> tuple:
        """Real and imaginary parts of ``N`` from its Vandermonde rows `vn`."""
        return ca.mtimes(ca.DM(vn.real), self.nv), ca.mtimes(ca.DM(vn.imag), self.nv)

    def _residual(self):
        """Weighted residuals, scaled so that the objective is 1 at the start."""
        problem = self.problem
        dr, di = self.dvalue(problem.z)
        gr, gi = cmul(cconst(problem.Fz), (dr, di))  # G = F D
        w = ca.DM(problem.weights)
        if self.varpro:
            # variable projection (Golub–Pereyra): for fixed D the error is linear in
            # the numerator, whose least-squares optimum y*(D) is eliminated in closed form
            vr = problem.VN @ self.rinv
            mod2_ = gr * gr + gi * gi
            br = (w * gr / mod2_) * ca.DM(vr.real) + (w * gi / mod2_) * ca.DM(vr.imag)
            bi = (w * gr / mod2_) * ca.DM(vr.imag) - (w * gi / mod2_) * ca.DM(vr.real)
            bmat = ca.vertcat(br, bi)
            wpsi = problem.weights * problem.target.siso
            cvec = ca.DM(np.concatenate([wpsi.real, wpsi.imag]))
            ystar = ca.solve(ca.mtimes(bmat.T, bmat), ca.mtimes(bmat.T, cvec))
            self.nv = ca.mtimes(ca.DM(self.rinv), ystar)
        nr, ni = self.nvalue(problem.VN)
        if problem.loop_terms is None:
            psi = problem.target.siso
            er, ei = csub((nr, ni), cmul(cconst(psi), (gr, gi)))  # w (N − Ψ G)/G
            mod2 = gr * gr + gi * gi
        else:
            t = problem.loop_terms
            w = ca.DM(t.weights)
            phr, phi_ = cadd((gr, gi), cmul(cconst(t.plant), (nr, ni)))  # φ = G + P N
            an = cmul(cconst(t.a), (nr, ni))
            er, ei = cadd(an, cmul(cconst(t.b), (phr, phi_)))  # w (a N + b φ)/φ
            mod2 = phr * phr + phi_ * phi_
        sq = ca.sqrt(mod2 * self.j0)
        return ca.vertcat(w * er / sq, w * ei / sq)  # objective ‖res‖², 1 at the start

    def add_loop(
        self, central: ct.LTI, omega: NDArray, pd: NDArray, modulus_margin: float
    ) -> None:
        """``Re{φ z^{−n} / φ̃_c} >= ε`` on the loop points, and the modulus margin."""
        problem, st = self.problem, self.problem.structure
        zl = np.exp(1j * omega * problem.sampling_time)
        phi_c = problem.phi_tilde(central, omega, pd)
        q = zl ** (-st.order) / phi_c  # Re{q φ} >= ε with φ = F D + P N
        vnl, _, _, fl = st.vandermonde(zl)
        dlr, dli = self.dvalue(zl)
        flr, fli = cmul(cconst(fl), (dlr, dli))
        phr_, phi2 = cadd((flr, fli), cmul(cconst(pd), self.nvalue(vnl)))  # φ = F D + P N
        qr, qi = ca.DM(q.real), ca.DM(q.imag)
        g = qr * phr_ - qi * phi2  # Re{q φ}
        lbg = np.full(zl.size, EPS_LOOP)
        if modulus_margin > 0:
            # |1 + K P| = |φ|/|F D| >= m, scaled by |q|² (O(1) near the start); only
            # where the start is within a factor 2 of the bound (elsewhere a local
            # solve does not get there; the result is checked on the whole grid)
            near = np.flatnonzero(
                np.abs(1 + pd * problem.response(central, omega)) < 2 * modulus_margin
            )
            if near.size:
                aq = ca.DM(np.abs(q[near]) ** 2)
                g2 = aq * (phr_[near] ** 2 + phi2[near] ** 2) - modulus_margin**2 * aq * (
                    flr[near] ** 2 + fli[near] ** 2
                )
                g = ca.vertcat(g, g2)
                lbg = np.concatenate([lbg, np.zeros(near.size)])
        if problem.bounds:
            # |W X| <= |φ| with X = F D (S), N (K S), P N (T), scaled by |q|², where the
            # start is within a factor 2 of the bound (checked on the whole grid after)
            k_c = problem.response(central, omega)
            phi_c = np.abs(1 + pd * k_c)
            at = np.clip(np.searchsorted(problem.loop_plant.omega, omega), 0, None)
            nr, ni = self.nvalue(vnl)
            maps = {
                "sensitivity": ((flr, fli), np.ones_like(k_c)),
                "control": ((nr, ni), k_c),
                "complementary": (cmul(cconst(pd), (nr, ni)), pd * k_c),
            }
            for key, (xv, x_c) in maps.items():
                w = getattr(problem.bounds, key)
                if w is None:
                    continue
                w = w[at]
                near = np.flatnonzero(w * np.abs(x_c) > 0.5 * phi_c)
                if near.size:
                    aq = ca.DM(np.abs(q[near]) ** 2)
                    wn = ca.DM(w[near] ** 2)
                    gb = aq * (phr_[near] ** 2 + phi2[near] ** 2) - wn * aq * (
                        xv[0][near] ** 2 + xv[1][near] ** 2
                    )
                    g = ca.vertcat(g, gb)
                    lbg = np.concatenate([lbg, np.zeros(near.size)])
        self.g, self.lbg = g, lbg

    def gauss_newton_hessian(self) -> ca.Function:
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
            [xv, ca.MX.sym("p", 0), lam_f, lam_g],
            [ca.triu(hess)],
            ["x", "p", "lam_f", "lam_g"],
            ["triu_hess_gamma_x_x"],
        )

    def numerator(self, zopt: NDArray) -> NDArray:
        """Numerator coefficients at the solution."""
        if self.varpro:
            return np.asarray(ca.Function("nstar", [self.pv], [self.nv])(zopt)).ravel()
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
        first = _NLP(parts[0], x0, den, j0=j0)
        self.subs = [first] + [_NLP(p, x0, den, share=first, j0=j0) for p in parts[1:]]
        self.problem, self.den, self.varpro = plants, den, False
        self.n_num, self.y0, self.yv, self.pv = first.n_num, first.y0, first.yv, first.pv
        self.rinv = first.rinv
        squares = [ca.dot(sub.res, sub.res) for sub in self.subs]
        if self.worst:
            self.tv = ca.MX.sym("t")
            self.objective = self.tv
            self.g_obj = ca.vertcat(
                *[self.tv - sq - off / j0 for sq, off in zip(squares, offsets, strict=True)]
            )
        else:
            self.tv = ca.MX(0, 1)
            self.objective = sum(squares) / len(squares)
            self.res = ca.vertcat(*[sub.res for sub in self.subs]) / np.sqrt(len(squares))
            self.g_obj = ca.MX(0, 1)
        self.t0 = np.ones(1) if self.worst else np.zeros(0)

    @property
    def x(self):
        return ca.vertcat(self.yv, self.pv, self.tv)

    @property
    def g(self):
        return ca.vertcat(self.g_obj, *[sub.g for sub in self.subs])

    @property
    def lbg(self) -> NDArray:
        return np.concatenate([np.zeros(self.g_obj.shape[0])] + [sub.lbg for sub in self.subs])

    def add_loop(self, central: ct.LTI, stride: int, modulus_margin: float) -> None:
        """Every plant's loop condition, margin and bounds (:meth:`_NLP.add_loop`)."""
        for sub in self.subs:
            p = sub.problem
            sub.add_loop(central, p.loop_points(stride), p.loop_values(stride), modulus_margin)

    def gauss_newton_hessian(self) -> ca.Function:
        if self.worst:
            raise ValueError(
                "`hessian='gauss-newton'` needs a least-squares objective; "
                "with several plants use aggregate='mean' or hessian='exact'."
            )
        return _NLP.gauss_newton_hessian(self)

    def numerator(self, zopt: NDArray) -> NDArray:
        return self.rinv @ zopt[: self.n_num]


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
    form) and IPOPT works on the denominator parameters only.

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
    if hessian == "gauss-newton":
        opts["hess_lag"] = nlp.gauss_newton_hessian()
    n_free = 0 if nlp.varpro else nlp.n_num
    t0 = nlp.t0 if several else np.zeros(0)
    lbx = np.concatenate([np.full(n_free, -np.inf), den.lb, np.full(t0.size, -np.inf)])
    ubx = np.concatenate([np.full(n_free, np.inf), den.ub, np.full(t0.size, np.inf)])
    p0 = den.p0 if nlp.varpro else np.concatenate([nlp.y0, den.p0, t0])
    zopt, stats, dt = run_ipopt("hlddc_refine", nlp, p0, lbx, ubx, opts)
    d_opt = zopt[n_free : n_free + den.size]
    xf = np.concatenate([nlp.numerator(zopt), den.polynomial(d_opt)[1:]])
    return NonlinearOutcome(
        controller=ct.ss(problem.controller(xf)),
        x=xf,
        objective=problem.objective_value(xf),
        status=ipopt_status(stats),
        iterations=int(stats.get("iter_count", -1)),
        solve_time=dt,
    )
