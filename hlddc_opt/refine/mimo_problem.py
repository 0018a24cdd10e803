"""What the MIMO refinements share: structure, basis, objective terms, conditions, checks.

A square ``p × p`` controller of McMillan degree ``n = n_f + p f`` as a right matrix
fraction relative to a **state basis** ``(A_f, B_f)`` (``n_f`` free states, input
normal: ``A_f A_fᵀ + B_f B_fᵀ = I``, eigenvalues inside ``ρ_c``), the MIMO form of the
SISO partial fractions of :mod:`.convex`:

    K = N Σ⁻¹,   Σ(z) = I + C_σ φ_f(z),   N(z) = D + C_N φ_N(z),
    φ_f = (zI − A_f)⁻¹ B_f,   φ_N = [φ_f; (z − 1)⁻¹ I_p]   (the integrators, f = 1),

with ``D ∈ ℝ^{p×p}`` (0 when strictly proper), ``C_N ∈ ℝ^{p×(n_f + pf)}`` and
``C_σ ∈ ℝ^{p×n_f}``. Both factors share the states ``x_f`` (``w = Σ⁻¹ e = e − C_σ x_f``):

    A_K = [[A_f − B_f C_σ, 0], [−C_σ, I_p]],   B_K = [B_f; I_p],
    C_K = [C_N,f − D C_σ, C_N,I],   D_K = D,

block triangular: the free poles are ``eig(A_f − B_f C_σ)`` and the ``p`` integrators
sit exactly at ``z = 1``. Every McMillan degree ``n >= p f`` is reachable (a common
denominator would need ``p`` times each pole: the quadruple tank's ideal controller
has degree 6 with its transmission zeros once each, 8 with a common denominator), and
for ``p = 1`` this is the SISO ``h/σ``. After an iteration the basis moves to
``(A_f − B_f C_σ, B_f)``, made input normal again, in which the iterate has ``Σ = I``.

Objectives (``J = Σ_i ‖R_i‖_F²``), each linear in ``(N, Σ)`` once linearised at the
previous iterate (Sanathanan–Koerner, ``Σ_prev = I``): ``R = L N R_r + L_σ Σ R_r``.

* ``"interpolation"``: ``R = W_l (K − Ψ) W_r = W_l (N − Ψ Σ) Σ⁻¹ W_r`` with scalar
  weights (``"relative"``: ``1/‖Ψ_i‖_F``, ``"uniform"``) or the ``"model_matching"``
  weights ``W_l = (I − M) P_d``, ``W_r = I − M`` (``dT = S P_d dK S``, ``S ≈ I − M``);
* ``"model_matching"``: ``R = w (T − M)``, ``T = (I + P_d K)⁻¹ P_d K``, the loop form
  ``W (A K + B (I + P_d K)) (I + P_d K)⁻¹ = W (A N + B (Σ + P_d N)) (Σ + P_d N)⁻¹``
  with ``A = P_d``, ``B = −M``.

Stability conditions (sufficient on their grids, verified a posteriori):

* controller: ``Herm Σ(ζ) ⪰ ε I`` on ``|ζ| = ρ_c``. ``Σ`` is analytic outside ``ρ_c``
  and ``Σ(∞) = I``; a matrix with positive definite Hermitian part has its eigenvalues
  in the right half-plane, so ``det Σ`` does not wind and has no zero outside ``ρ_c``,
  and its zeros are ``eig(A_f − B_f C_σ)`` (``det(zI − A_f + B_f C_σ) = det(zI − A_f)
  det Σ``) — the SISO ``Re σ > 0``;
* loop, the generalised Nyquist criterion: with ``c(z) = (det(zI − A_f)/z^{n_f})^{1/p}
  (1 − 1/z)^f`` (a continuous branch: each ``1 − λ/z`` has a positive real part),
  ``Q = c (Σ + P_d N)`` has ``det Q = det(zI − A_K) z^{−n} det(I + P_d K)``, analytic
  outside the disk, and the loop is stable iff ``det Q`` does not wind. With a
  stabilising central's ``Q_c`` and ``V = polar(Q_c⁻¹)`` (unitary), ``Herm(V Q) ≻ 0``
  on the circle gives ``wind det Q = wind det Q_c = 0``. As
  ``σ_min(I + P_d K) >= σ_min(Σ + P_d N)/‖Σ‖ >= λ_min(Herm(V ĉ (Σ + P_d N)))/(1 + ‖Σ − I‖_F)``,
  ``Herm(V ĉ (Σ + P_d N)) ⪰ m (1 + ‖Σ − I‖_F) I`` (``ĉ = c/|c|``) also imposes the
  modulus margin ``m``: a linear matrix inequality and a second-order cone per point.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import NDArray

from .._models import discrete_response, ss_matrices
from ..data import FrequencyData
from .problem import ProblemBase
from .structure import StructureBase

__all__ = [
    "MIMO_OBJECTIVES",
    "MimoProblem",
    "MimoStructure",
    "MimoTerms",
    "StateBasis",
    "central_factor",
    "realize",
]

MIMO_OBJECTIVES = ("interpolation", "model_matching")


@dataclass(frozen=True)
class MimoStructure(StructureBase):
    """Degrees of ``K = N Σ⁻¹`` for ``p × p`` controllers
    (:meth:`~hlddc_opt.refine.structure.StructureBase.from_order` builds one).

    Attributes
    ----------
    p : int
        Inputs and outputs.
    n_f : int
        Free states.
    integrator : bool
        One integrator per channel.
    strictly_proper : bool
        ``D = 0``.
    """

    p: int
    n_f: int
    integrator: bool
    strictly_proper: bool = False

    @property
    def order(self) -> int:
        """McMillan degree ``n_f + p f``."""
        return self.n_f + self.p * int(self.integrator)

    @property
    def n_rows(self) -> int:
        """Rows of the numerator's basis ``[I_p (proper); φ_N]``."""
        return self.p * int(not self.strictly_proper) + self.order

    @property
    def size(self) -> int:
        """Real parameters: ``D``, ``C_N`` (``p · n_rows``) and ``C_σ`` (``p · n_f``)."""
        return self.p * (self.n_rows + self.n_f)


def _input_normal(a: NDArray, b: NDArray) -> tuple[NDArray, NDArray]:
    """``(L⁻¹ A L, L⁻¹ B)`` with ``P = L Lᵀ`` the controllability Gramian."""
    if a.shape[0] == 0:
        return a, b
    gram = spla.solve_discrete_lyapunov(a, b @ b.T)
    lam, u = np.linalg.eigh((gram + gram.T) / 2)
    lam = np.clip(lam, 1e-14 * max(float(lam.max()), 1e-300), None)
    L, Linv = u * np.sqrt(lam), (u / np.sqrt(lam)).T
    return Linv @ a @ L, Linv @ b


def _project(a: NDArray, radius: float) -> NDArray:
    """``A`` with its eigenvalues beyond `radius` moved radially onto it."""
    if a.shape[0] == 0:
        return a
    lam, v = np.linalg.eig(a)
    mod = np.abs(lam)
    if np.all(mod <= radius):
        return a
    lam = np.where(mod > radius, lam * radius / np.maximum(mod, 1e-300), lam)
    return np.real(v @ np.diag(lam) @ np.linalg.inv(v))


class StateBasis:
    """The basis ``(A_f, B_f)`` of :mod:`.mimo_problem`, input normal, inside `radius`.

    Parameters
    ----------
    a : ndarray, shape (n_f, n_f)
    b : ndarray, shape (n_f, p)
    radius : float
        Eigenvalues beyond it are moved onto it first.
    integrator : bool
        Whether ``φ_N`` carries the integrators.
    """

    def __init__(self, a: NDArray, b: NDArray, radius: float, integrator: bool) -> None:
        a, b = np.asarray(a, float), np.asarray(b, float)
        self.A, self.B = _input_normal(_project(a, radius), b)
        self.p = b.shape[1]
        self.integrator = bool(integrator)

    @property
    def n_f(self) -> int:
        return self.A.shape[0]

    @property
    def poles(self) -> NDArray:
        """Eigenvalues of ``A_f``."""
        return np.linalg.eigvals(self.A) if self.n_f else np.zeros(0, complex)

    def free(self, z: NDArray) -> NDArray:
        """``φ_f(z) = (zI − A_f)⁻¹ B_f``, shape (N, n_f, p)."""
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        n = self.n_f
        if n == 0:
            return np.zeros((z.size, 0, self.p), dtype=complex)
        res = z[:, None, None] * np.eye(n) - self.A
        return np.linalg.solve(res, np.broadcast_to(self.B, (z.size, n, self.p)))

    def rows(self, z: NDArray, proper: bool) -> NDArray:
        """``[I_p (proper); φ_f; (z − 1)⁻¹ I_p (integrators)]``, shape (N, n_rows, p)."""
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        parts = []
        if proper:
            parts.append(np.broadcast_to(np.eye(self.p), (z.size, self.p, self.p)))
        parts.append(self.free(z))
        if self.integrator:
            parts.append((1 / (z - 1))[:, None, None] * np.eye(self.p))
        return np.concatenate(parts, axis=1)

    @classmethod
    def from_controller(cls, k: ct.LTI, st: MimoStructure, radius: float) -> StateBasis:
        """The free part of a controller (:func:`split_integrators`), reduced by
        balanced truncation or padded with states at 0 to ``n_f``.

        Parameters
        ----------
        k : control.LTI
            A ``p × p`` discrete controller.
        st : MimoStructure
            The structure.
        radius : float
            Eigenvalues beyond it are moved onto it.

        Returns
        -------
        StateBasis
        """
        from ..reduction import balanced_truncation

        a, b, c, _, _, _ = split_integrators(k)
        if a.shape[0] > st.n_f:
            red = balanced_truncation(ct.ss(a, b, c, np.zeros((c.shape[0], b.shape[1])), k.dt),
                                      st.n_f)  # fmt: skip
            a, b, _, _ = ss_matrices(red.system)
        if a.shape[0] < st.n_f:
            m = st.n_f - a.shape[0]
            pad = np.zeros((m, st.p))
            pad[np.arange(m), np.arange(m) % st.p] = 1.0
            a = spla.block_diag(a, np.zeros((m, m)))
            b = np.vstack([b, pad])
        return cls(a, b, radius, st.integrator)


def split_integrators(k: ct.LTI, tol: float = 1e-6) -> tuple[NDArray, ...]:
    """``K = D + C_f (zI − A_f)⁻¹ B_f + C_I B_I/(z − 1)``: the free part and the
    integrators of a controller, by a sorted real Schur form and a Sylvester equation.

    Parameters
    ----------
    k : control.LTI
        A discrete controller whose poles at ``z = 1`` (within `tol`) are semisimple.
    tol : float, optional
        Distance from 1 of an integrator pole.

    Returns
    -------
    tuple of ndarray
        ``(A_f, B_f, C_f, B_I, C_I, D)``; ``A_I = I``.
    """
    a, b, c, d = ss_matrices(k if isinstance(k, ct.StateSpace) else ct.ss(k))
    n = a.shape[0]
    if n == 0:
        p, m = d.shape
        return a, b, c, np.zeros((0, m)), np.zeros((p, 0)), d
    t, u, n1 = spla.schur(a, output="real", sort=lambda x, y: abs(complex(x, y) - 1) > tol)
    bs, cs = u.T @ b, c @ u
    a11, a12, a22 = t[:n1, :n1], t[:n1, n1:], t[n1:, n1:]
    x = spla.solve_sylvester(a11, -a22, -a12) if n1 < n else np.zeros((n1, 0))
    # [[I, X], [0, I]]: blkdiag(A11, A22), B = [B1 − X B2; B2], C = [C1, C1 X + C2]
    return a11, bs[:n1] - x @ bs[n1:], cs[:, :n1], bs[n1:], cs[:, :n1] @ x + cs[:, n1:], d


def split(st: MimoStructure, x: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Parameters -> ``(D, C_N, C_σ)``.

    Parameters
    ----------
    st : MimoStructure
        Degrees.
    x : ndarray
        Parameters.

    Returns
    -------
    tuple of ndarray
    """
    p = st.p
    k = p * st.n_rows
    num = x[:k].reshape(p, st.n_rows)
    c_sigma = x[k:].reshape(p, st.n_f)
    if st.strictly_proper:
        return np.zeros((p, p)), num, c_sigma
    return num[:, :p], num[:, p:], c_sigma


def realize(st: MimoStructure, basis: StateBasis, x: NDArray, dt: float) -> ct.StateSpace:
    """State space of ``K = N Σ⁻¹`` (module docstring), McMillan degree ``n_f + p f``.

    Parameters
    ----------
    st : MimoStructure
        Degrees.
    basis : StateBasis
        ``(A_f, B_f)``.
    x : ndarray
        Parameters ``(D, C_N, C_σ)``.
    dt : float
        T (s).

    Returns
    -------
    control.StateSpace
    """
    d, cn, cs = split(st, x)
    p, nf, f = st.p, st.n_f, int(st.integrator)
    af = basis.A - basis.B @ cs
    if not f:
        return ct.ss(af, basis.B, cn - d @ cs, d, dt)
    a = np.block([[af, np.zeros((nf, p))], [-cs, np.eye(p)]])
    b = np.vstack([basis.B, np.eye(p)])
    c = np.hstack([cn[:, :nf] - d @ cs, cn[:, nf:]])
    return ct.ss(a, b, c, d, dt)


def parameters_of(st: MimoStructure, basis: StateBasis, k: ct.LTI, omega: NDArray) -> NDArray:
    """``x`` with ``Σ = I`` and ``N = K`` (least squares on `omega`; exact when K has the
    basis' free poles).

    Parameters
    ----------
    st : MimoStructure
        Degrees.
    basis : StateBasis
        ``(A_f, B_f)``.
    k : control.LTI
        A ``p × p`` controller.
    omega : ndarray
        Frequencies of the fit (rad/s).

    Returns
    -------
    ndarray
    """
    z = np.exp(1j * omega * float(k.dt))
    rows = basis.rows(z, not st.strictly_proper)  # (N, n_rows, p)
    kv = np.moveaxis(discrete_response(k, omega), -1, 0)  # (N, p, p)
    # K_i = C_full rows_i  ->  for each output r: K_i[r, :] = c_r · rows_i
    a = np.transpose(rows, (0, 2, 1)).reshape(-1, st.n_rows)  # (N p, n_rows)
    rhs = np.transpose(kv, (0, 2, 1)).reshape(-1, st.p)
    coef = np.linalg.lstsq(np.vstack([a.real, a.imag]), np.vstack([rhs.real, rhs.imag]),
                           rcond=None)[0]  # fmt: skip
    return np.concatenate([coef.T.reshape(-1), np.zeros(st.p * st.n_f)])


def _as_matrices(values: NDArray) -> NDArray:
    """(p, p, N) -> (N, p, p)."""
    return np.moveaxis(np.asarray(values), -1, 0)


@dataclass(frozen=True, eq=False)
class MimoTerms:
    """The objective on its grid (module docstring).

    Attributes
    ----------
    omega : ndarray
        Frequencies (rad/s).
    kind : str
        ``"interpolation"`` or ``"loop"``.
    target : ndarray, shape (N, p, p) or None
        ``Ψ`` (interpolation).
    left, right : ndarray, shape (N, p, p) or None
        ``W_l``, ``W_r`` (interpolation); ``W`` (loop, `right` unused).
    plant, a, b : ndarray, shape (N, p, p) or None
        ``P_d``, ``A``, ``B`` of the loop form.
    """

    omega: NDArray
    kind: str
    target: NDArray | None = None
    left: NDArray | None = None
    right: NDArray | None = None
    plant: NDArray | None = None
    a: NDArray | None = None
    b: NDArray | None = None

    @classmethod
    def build(
        cls,
        objective: str,
        weight: str,
        target: FrequencyData,
        plant_grid: FrequencyData | None,
        reference_grid: FrequencyData | None,
    ) -> MimoTerms:
        """The terms of an objective and a weight rule on the target grid.

        Parameters
        ----------
        objective : {"interpolation", "model_matching"}
        weight : {"relative", "uniform", "model_matching"}
        target : FrequencyData
            ``Ψ``.
        plant_grid, reference_grid : FrequencyData or None
            ``P_d`` and ``M_d`` on the target grid.

        Returns
        -------
        MimoTerms

        Raises
        ------
        ValueError
            An unknown objective or weight, or the plant or reference missing.
        """
        psi = _as_matrices(target.response)
        n, p = psi.shape[0], psi.shape[1]
        eye = np.broadcast_to(np.eye(p), (n, p, p))
        if objective not in MIMO_OBJECTIVES:
            raise ValueError(
                f"`objective` for a MIMO controller must be one of {MIMO_OBJECTIVES}, "
                f"got {objective!r} ('tracking' is SISO for now)."
            )
        if "model_matching" in (objective, weight) and (
            plant_grid is None or reference_grid is None
        ):
            raise ValueError(
                f"`objective={objective!r}`, `weight={weight!r}` needs the plant and reference."
            )
        if objective == "model_matching":
            pd, m = _as_matrices(plant_grid.response), _as_matrices(reference_grid.response)
            w = _scalar_weight("uniform" if weight == "model_matching" else weight, psi)
            return cls(target.omega, "loop", left=w[:, None, None] * eye, plant=pd, a=pd, b=-m)
        if weight == "model_matching":
            pd, m = _as_matrices(plant_grid.response), _as_matrices(reference_grid.response)
            s = eye - m
            return cls(target.omega, "interpolation", target=psi, left=s @ pd, right=s)
        w = _scalar_weight(weight, psi)
        return cls(target.omega, "interpolation", target=psi, left=w[:, None, None] * eye,
                   right=np.array(eye))  # fmt: skip

    def residual(self, k: NDArray) -> NDArray:
        """Exact residuals ``R_i`` (N, p, p) of controller values ``K_i`` (N, p, p)."""
        if self.kind == "interpolation":
            return self.left @ (k - self.target) @ self.right
        x = np.eye(k.shape[1]) + self.plant @ k
        return self.left @ (self.a @ k + self.b @ x) @ np.linalg.inv(x)

    def linear(self, k_prev: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """``(L, L_σ, R_r)`` of the linearised residual ``L N R_r + L_σ Σ R_r`` at ``K_prev``."""
        if self.kind == "interpolation":
            return self.left, -(self.left @ self.target), self.right
        y = np.linalg.inv(np.eye(k_prev.shape[1]) + self.plant @ k_prev)
        return self.left @ (self.a + self.b @ self.plant), self.left @ self.b, y


def _scalar_weight(weight: str, psi: NDArray) -> NDArray:
    if weight == "relative":
        return 1.0 / np.maximum(np.linalg.norm(psi, axis=(1, 2)), np.finfo(float).tiny)
    if weight == "uniform":
        return np.ones(psi.shape[0])
    raise ValueError(
        "`weight` for a MIMO controller must be 'relative', 'uniform' or 'model_matching', "
        f"got {weight!r}."
    )


def root_factor(poles: NDArray, z: NDArray, p: int) -> NDArray:
    """``(Π_j (1 − p_j/z))^{1/p}``, the continuous branch on the circle (each factor
    has a positive real part for ``|p_j| < 1``, so the principal logarithms add up).

    Parameters
    ----------
    poles : ndarray
        The ``p_j``, inside the unit disk.
    z : ndarray
        Points of the unit circle.
    p : int
        The root.

    Returns
    -------
    ndarray
    """
    log = np.zeros(np.asarray(z).size, dtype=complex)
    for q in np.atleast_1d(poles):
        log += np.log(1 - q / z)
    return np.exp(log / p)


def central_factor(controller: ct.LTI, omega: NDArray, dt: float, integrator: bool) -> NDArray:
    """``(det(zI − A_c,free)/z^{n})^{1/p}`` of a central controller on `omega`.

    Parameters
    ----------
    controller : control.LTI
        The central (p × p).
    omega : ndarray
        Frequencies (rad/s).
    dt : float
        T (s).
    integrator : bool
        Leave out its poles at ``z = 1``.

    Returns
    -------
    ndarray
    """
    z = np.exp(1j * np.asarray(omega) * dt)
    poles = np.atleast_1d(ct.poles(controller))
    if integrator:
        poles = poles[np.abs(poles - 1.0) > 1e-6]
    return root_factor(poles, z, controller.ninputs)


@dataclass(frozen=True, eq=False)
class MimoProblem(ProblemBase):
    """Data of one MIMO refinement problem (immutable, shared by both methods).

    Parameters
    ----------
    structure : MimoStructure
        Degrees.
    terms : MimoTerms
        The objective.
    target : FrequencyData
        ``Ψ`` (discrete), for the reported interpolation error.
    stability_radius : float
        ``ρ``.
    loop_plant : FrequencyData or None
        ``P_d⁻`` (p, p, N) on the dense grid over ``(0, π/T)``.
    loop_exact : bool
        Whether `loop_plant` covers the band from data alone.
    loop_reasons : list of str
        Why it does not.
    plant_unstable, plant_integrators : int
        For the Nyquist count.
    n_pole : int
        Uniform points of the controller condition on the half circle.
    """

    structure: MimoStructure
    terms: MimoTerms
    target: FrequencyData
    stability_radius: float
    loop_plant: FrequencyData | None = None
    loop_exact: bool = False
    loop_reasons: list = field(default_factory=list)
    plant_unstable: int = 0
    plant_integrators: int = 0
    n_pole: int = 256

    #: no constant part in the MIMO objectives
    offset = 0.0

    @property
    def omega(self) -> NDArray:
        """The objective's frequencies (rad/s)."""
        return self.terms.omega

    def residual_of(self, k: NDArray) -> NDArray:
        """Residuals ``R_i`` (N, p, p) of controller values ``K_i`` (N, p, p)."""
        return self.terms.residual(k)
