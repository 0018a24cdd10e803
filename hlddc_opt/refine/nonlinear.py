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

import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import control as ct
import numpy as np
from numpy.typing import NDArray

from .problem import EPS_LOOP, Problem
from .structure import structure_parameters

__all__ = ["ACCEPTED", "FAILED", "NonlinearOutcome", "ipopt_status", "solve_nonlinear"]

K_MARGIN = 1e-9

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

    def __init__(self, problem: Problem, x0: NDArray, den: _Denominator) -> None:
        st = problem.structure
        self.problem, self.den = problem, den
        self.n_num = st.n_num
        # the objective without its constant part (the tracking objective's offset)
        self.j0 = max(problem.objective_value(x0) - problem.offset, np.finfo(float).tiny)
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
        # variable projection for the interpolation objective: the numerator is the
        # least-squares optimum for the current denominator, eliminated in closed form
        self.varpro = problem.objective == "interpolation"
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


def _ipopt_options(solver_options: dict[str, Any] | None) -> dict[str, Any]:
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


def run_ipopt(
    name: str, nlp: Any, x0: NDArray, lbx: NDArray, ubx: NDArray, options: dict[str, Any]
) -> tuple[NDArray, dict, float]:
    """Build IPOPT on a program (``nlp.x``, ``nlp.objective``, ``nlp.g >= nlp.lbg``) and
    solve it from `x0` within the bounds: (solution, IPOPT's statistics, time in s).

    Parameters
    ----------
    name : str
        The solver's name.
    nlp : object
        The program: ``x``, ``objective``, ``g`` (CasADi) and ``lbg``.
    x0, lbx, ubx : ndarray
        Start and bounds.
    options : dict
        CasADi/IPOPT options (:func:`_ipopt_options`).

    Returns
    -------
    tuple
    """
    stop = _Stationary(int(nlp.x.shape[0]), int(nlp.g.shape[0]))
    options = {**options, "iteration_callback": stop}
    solver = ca.nlpsol(name, "ipopt", {"x": nlp.x, "f": nlp.objective, "g": nlp.g}, options)
    t0 = time.perf_counter()
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=nlp.lbg, ubg=np.inf)
    dt = time.perf_counter() - t0
    return np.asarray(sol["x"]).ravel(), {**solver.stats(), "stationary": stop.stopped}, dt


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
    problem : Problem
        The refinement problem.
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
    nlp = _NLP(problem, x0, den)
    if loop and problem.loop_plant is not None:
        nlp.add_loop(
            start,
            problem.loop_points(loop_stride),
            problem.loop_values(loop_stride),
            modulus_margin,
        )
    opts = _ipopt_options(solver_options)
    if hessian == "gauss-newton":
        opts["hess_lag"] = nlp.gauss_newton_hessian()
    n_free = 0 if nlp.varpro else nlp.n_num
    lbx = np.concatenate([np.full(n_free, -np.inf), den.lb])
    ubx = np.concatenate([np.full(n_free, np.inf), den.ub])
    p0 = den.p0 if nlp.varpro else np.concatenate([nlp.y0, den.p0])
    zopt, stats, dt = run_ipopt("hlddc_refine", nlp, p0, lbx, ubx, opts)
    xf = np.concatenate([nlp.numerator(zopt), den.polynomial(zopt[n_free:])[1:]])
    return NonlinearOutcome(
        controller=ct.ss(problem.controller(xf)),
        x=xf,
        objective=problem.objective_value(xf),
        status=ipopt_status(stats),
        iterations=int(stats.get("iter_count", -1)),
        solve_time=dt,
    )
