"""What the convex and nonlinear refinements share: data, weights, constraints, checks.

Objectives:

* ``"interpolation"``: ``J = Σ_i |w_i (K(z_i) − Ψ_i)|²`` on the target grid
  ``z_i = e^{jω_iT}``;
* the loop objectives, ``J = Σ_b |w_b (a_b K + b_b (1 + P_b K))/(1 + P_b K)|²`` on a grid of
  their own (:class:`LoopTerms`): ``"model_matching"`` (``a = −P_d``, ``b = M``: the loop
  ``T = P_d K/(1 + P_d K)`` against ``M`` on the target grid) and ``"tracking"``
  (``a = 1``, ``b = −τ``, ``w = √W``: the true continuous ISE of the step response,
  ``Σ_b W_b |T_u − τ_b|²`` plus a constant, :class:`hlddc_opt.tracking.TrackingObjective`,
  with ``T_u = K/(1 + P_d K)``).

Stability conditions, sufficient on their grids and verified a posteriori:

* controller: with ``D = D_c σ`` (``D_c`` a central polynomial with its roots inside
  ``ρ_c``), ``Re σ(ζ) > 0`` on ``|ζ| = ρ_c`` ⇒ ``D`` has as many roots inside ``ρ_c``
  as ``D_c``, i.e. all (argument principle: ``σ`` does not wind around 0);
* loop: for a controller with poles ``p_j``, ``φ̃(z) = Π_j (1 − p_j/z) (1 + P_d K)(z)``
  is the closed-loop characteristic polynomial over ``z^n`` and the stable plant's
  denominator; for a stable plant the loop is stable iff ``φ̃`` winds zero times
  around 0 on the unit circle. ``Re{φ̃/φ̃_c} > 0`` with a stabilising central ``φ̃_c``
  (Karimi-style) keeps it so. ``P_d`` is the exact discrete plant on a grid
  covering ``(0, π/T)`` (measured: imposed only on the note's band with ``P R``
  instead, the condition returned an unstable loop on the DC motor, ρ = 1.002).

The :class:`Problem` is immutable and shared by both methods; where the convex
method densifies its condition grids (cutting planes, a finer loop grid), that
state lives in a :class:`ConditionGrids` it owns and returns.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._models import discrete_response
from ..data import FrequencyData
from ..loop import LoopCheck, nyquist_check
from .structure import Structure, fits_structure, free_poles, project_roots

__all__ = [
    "BOUNDS",
    "BoundCheck",
    "ConditionGrids",
    "LoopBounds",
    "LoopTerms",
    "Problem",
    "ProblemBase",
    "check_bounds",
    "initial_poles",
    "resolve_weight",
]


EPS_POLE = 1e-3  # Re σ >= ε on the controller circle
POLE_MARGIN = 0.05  # condition circle 1 − (1 + margin)(1 − ρ): room for bulges between points
ADAPTIVE_PER_ROOT = 32  # extra condition points around each central root
MAX_CUTS = 60  # cutting-plane angles for roots that slipped out between points
EPS_LOOP = 1e-3  # Re{φ̃/φ̃_c} >= ε on the loop grid
#: a hard bound holds on the whole loop grid when ``|W X| <= BOUND_TOL`` (1 %: the cones
#: hold at the condition points, the grid between them is checked)
BOUND_TOL = 1.01


def resolve_weight(
    weight: str | ArrayLike,
    target: FrequencyData,
    plant_grid: FrequencyData | None,
    reference_grid: FrequencyData | None,
) -> NDArray[np.float64]:
    """Weights ``w_i`` on the target grid.

    ``"relative"``: ``1/|Ψ_i|``; ``"uniform"``: 1; ``"model_matching"``:
    ``|(1 − M_i)² P_i|``, the first-order effect of a controller error on the loop
    (``∂T/∂K = P (1 − T)²``); or an array of positive numbers.

    Parameters
    ----------
    weight : str or array_like
        The rule, or the weights themselves.
    target : FrequencyData
        Ideal controller data ``Ψ_i``.
    plant_grid, reference_grid : FrequencyData or None
        Discrete plant and reference on the target grid (for ``"model_matching"``).

    Returns
    -------
    ndarray, shape (N,)
    """
    psi = target.siso
    if isinstance(weight, str):
        if weight == "relative":
            return 1.0 / np.abs(psi)
        if weight == "uniform":
            return np.ones(psi.size)
        if weight == "model_matching":
            if plant_grid is None or reference_grid is None:
                raise ValueError("`weight='model_matching'` needs the plant and reference data.")
            return np.abs((1 - reference_grid.siso) ** 2 * plant_grid.siso)
        raise ValueError(
            "`weight` must be 'relative', 'uniform', 'model_matching' or an array, "
            f"got {weight!r}."
        )
    w = np.asarray(weight, dtype=float)
    if w.shape != psi.shape or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError(f"`weight` must be {psi.size} positive finite numbers.")
    return w


@dataclass(frozen=True, eq=False)
class LoopTerms:
    """A loop objective ``Σ_b |w_b (a_b K + b_b (1 + P_b K))/(1 + P_b K)|² + offset``.

    Attributes
    ----------
    omega : ndarray
        Its frequencies (rad/s), in ``(0, π/T)``.
    plant : ndarray
        ``P_d⁻`` there.
    a, b : ndarray
        The coefficients.
    weights : ndarray
        ``w_b``.
    offset : float
        Added to ``J`` (the tracking objective's ``Σ (C_b − |B_b|²/A_b)`` part: then
        ``J`` is the predicted ISE).
    """

    omega: NDArray
    plant: NDArray
    a: NDArray
    b: NDArray
    weights: NDArray
    offset: float = 0.0

    @classmethod
    def model_matching(
        cls, plant_grid: FrequencyData, reference_grid: FrequencyData, weights: NDArray
    ) -> LoopTerms:
        """``M − T`` on the target grid."""
        p = plant_grid.siso
        return cls(plant_grid.omega, p, -p, reference_grid.siso, np.asarray(weights, float))

    @classmethod
    def tracking(cls, objective) -> LoopTerms:
        """The step's ISE from a :class:`hlddc_opt.tracking.TrackingObjective`."""
        return cls(
            objective.omega,
            objective.plant,
            np.ones(objective.omega.size, dtype=complex),
            -objective.target,
            np.sqrt(objective.weight),
            float(objective.lower_bound),
        )


@dataclass
class ConditionGrids:
    """Where the convex conditions are imposed; the convex method refines them.

    Attributes
    ----------
    loop_stride : int
        The loop condition uses every `loop_stride`-th point of the dense loop grid.
    cut_angles : list of float
        Cutting-plane angles of the controller condition (:meth:`add_cuts`).
    """

    loop_stride: int = 4
    cut_angles: list = field(default_factory=list)

    def add_cuts(self, poles: NDArray, radius: float, rc: float) -> int:
        """Add condition points at the angles of `poles` beyond `radius`.

        A root that slipped out between points turns the phase of ``σ`` within an
        angular window of the order of its distance to the circle; points at its
        angle (and just beside it) exclude it at the next solve (a cutting plane).

        Parameters
        ----------
        poles : ndarray
            Poles of the last iterate.
        radius : float
            The stability radius ``ρ``.
        rc : float
            Radius of the condition circle.

        Returns
        -------
        int
            The number of angles added.
        """
        added = 0
        for r in np.atleast_1d(poles):
            if abs(r) > radius * (1 + 1e-9) and r.imag >= 0:
                width = abs(r) - rc
                for off in (-0.5, -0.25, 0.0, 0.25, 0.5):
                    if len(self.cut_angles) < MAX_CUTS:
                        self.cut_angles.append(float(np.clip(np.angle(r) + off * width, 0, np.pi)))
                        added += 1
        return added


@dataclass(frozen=True, eq=False)
class LoopBounds:
    """Weights of the hard bounds on one plant's loop, on its dense loop grid.

    The bounds ``|W1 S| <= 1``, ``|W2 K S| <= 1`` and ``|W3 T| <= 1`` (``S = σ/(σ + P h)``,
    ``K S = h/(σ + P h)``, ``T = P h/(σ + P h)`` in the convex parametrisation) hold when
    ``Re{Ĉ(σ + P h)} >= |W1||σ|``, ``|W2||h|`` and ``|W3||P h|`` (``Ĉ`` the unit phase of
    the central's loop: ``Re{Ĉ v} <= |v|``): second-order cones at every loop point,
    sufficient, exact at the central, verified a posteriori.

    Attributes
    ----------
    sensitivity, control, complementary : ndarray or None
        ``|W1|``, ``|W2|``, ``|W3|`` on the loop grid (None: no bound). A delay margin
        enters `complementary` (:func:`hlddc_opt.refine.bounds.delay_weight`).
    names : dict
        What each weight bounds, in words (for the messages).
    """

    sensitivity: NDArray | None = None
    control: NDArray | None = None
    complementary: NDArray | None = None
    names: dict = field(default_factory=dict)

    def __bool__(self) -> bool:
        return any(w is not None for w in (self.sensitivity, self.control, self.complementary))


#: the bounds, their option names and what they bound
BOUNDS = (
    ("sensitivity", "sensitivity_weight", "|W1 S|"),
    ("control", "control_weight", "|W2 K S|"),
    ("complementary", "complementary_weight", "|W3 T|"),
)


class ProblemBase:
    """What the SISO :class:`Problem` and the MIMO problem share: the condition circles
    and grids, the exact checks of a refined controller (its free poles against the
    radius, its loop on the data) and the margin on the loop condition's points.

    Uses the attributes ``target``, ``structure.integrators``, ``stability_radius``,
    ``loop_plant``, ``plant_unstable`` and ``plant_integrators`` of the class it is
    mixed into, and its ``response(controller, omega)``.
    """

    @property
    def sampling_time(self) -> float:
        """T (s)."""
        return self.target.sampling_time

    @property
    def rc(self) -> float:
        """Radius of the controller condition circle, ``1 − 1.05 (1 − ρ)``.

        The margin is relative to the distance to the unit circle (``ρ (1 − 10⁻³)`` at
        ρ = 0.98 as before), so that at small T, where ρ = e^{−σT} is close to 1, the
        condition circle does not cut off the poles the design needs.
        """
        return 1.0 - (1.0 + POLE_MARGIN) * (1.0 - self.stability_radius)

    def inside(self, fraction: float) -> float:
        """``1 − (1 + fraction)(1 − ρ_c)``: a radius a little inside the condition circle."""
        return 1.0 - (1.0 + fraction) * (1.0 - self.rc)

    def pole_points(self, roots: NDArray, cut_angles: list | tuple = ()) -> NDArray[np.complex128]:
        """Points on the upper half of ``|ζ| = ρ_c`` for the controller condition.

        The circle is a little inside ``ρ`` so that roots held on it by an active
        constraint cannot bulge beyond ``ρ`` between points. Besides a uniform grid of
        ``n_pole`` points, 32 points cluster around the angle of each basis root,
        geometrically spaced from its distance to the circle (where ``σ`` has a pole
        close by, it turns fast), and the cutting-plane angles of
        :meth:`ConditionGrids.add_cuts`. SISO: the first ``n_D`` roots (a conjugate
        pair's angle twice), padded with ``ζ = ρ_c`` to :attr:`Problem.n_pole_rows`
        points (the QP has a fixed size); MIMO: the roots of the upper half plane and at
        most :data:`MAX_CUTS` cuts.
        """
        roots = np.atleast_1d(roots)
        siso = self.target.issiso
        if siso:
            roots = roots[: self.structure.n_d]
        else:
            roots, cut_angles = roots[roots.imag >= 0], list(cut_angles)[:MAX_CUTS]
        rc = self.rc
        theta = [np.linspace(0.0, np.pi, self.n_pole)]
        half = ADAPTIVE_PER_ROOT // 2
        for r in roots:
            dist = max(rc - abs(r), 1e-6)
            # geometric offsets from a tenth of the distance out to ±0.2 rad: resolves
            # the fast turn next to the root and roots that slip out a little further
            off = np.geomspace(0.1 * dist, max(0.2, 10 * dist), half)
            theta.append(np.clip(abs(np.angle(r)) + np.concatenate([-off, off]), 0, np.pi))
        theta.append(np.asarray(cut_angles, dtype=float))
        th = np.concatenate(theta)
        if siso:
            th = np.concatenate([th, np.zeros(self.n_pole_rows - th.size)])
        return rc * np.exp(1j * th)

    def response(self, controller: ct.LTI, omega: NDArray | None = None) -> NDArray:
        """``K(e^{jωT})`` on the objective's grid (or at `omega`), from a state space:
        (N,) for SISO, (N, p, p) for MIMO."""
        w = self.omega if omega is None else omega
        r = discrete_response(controller, w)
        return r[0, 0] if self.target.issiso else np.moveaxis(r, -1, 0)

    def objective_of(self, controller: ct.LTI) -> float:
        """``J`` of any controller (any structure), from its frequency response."""
        r = self.residual_of(self.response(controller))
        return float(np.sum(np.abs(r) ** 2)) + self.offset

    def interpolation_error(self, controller: ct.LTI) -> NDArray:
        """Relative interpolation error on the target grid: ``|K_i − Ψ_i|/|Ψ_i|``
        (MIMO: Frobenius norms)."""
        psi = self.target
        k = self.response(controller, psi.omega)
        if psi.issiso:
            return np.abs(k - psi.siso) / np.abs(psi.siso)
        ref = np.moveaxis(psi.response, -1, 0)
        return np.linalg.norm(k - ref, axis=(1, 2)) / np.linalg.norm(ref, axis=(1, 2))

    def fits(self, controller: ct.LTI) -> bool:
        """The controller has the structure: order, integrators, properness."""
        return fits_structure(controller, self.structure)

    def loop_points(self, stride: int) -> NDArray[np.float64] | None:
        """Frequencies (rad/s) of the loop condition: every `stride`-th of the dense grid."""
        if self.loop_plant is None:
            return None
        return self.loop_plant.omega[::stride]

    def loop_values(self, stride: int) -> NDArray[np.complex128] | None:
        """``P_d⁻`` at :meth:`loop_points`: (N,) for SISO, (N, p, p) for MIMO."""
        if self.loop_plant is None:
            return None
        if self.loop_plant.issiso:
            return self.loop_plant.siso[::stride]
        return np.moveaxis(self.loop_plant.response[:, :, ::stride], -1, 0)

    def robust_margin(self, controller: ct.LTI) -> float | None:
        """``min (|1 + P_d K| − r |K|)`` on the whole loop grid: the modulus margin of the
        worst response within the data's uncertainty disc (``loop_radius``); None
        without it. Positive: every response in the discs is stabilised (the nominal
        loop being stable), the count cannot change inside them."""
        radius = getattr(self, "loop_radius", None)
        if radius is None or self.loop_plant is None:
            return None
        k = discrete_response(controller, self.loop_plant.omega)[0, 0]
        return float(np.min(np.abs(1 + self.loop_plant.siso * k) - radius * np.abs(k)))

    def checked_margin(self, controller: ct.LTI, check: LoopCheck) -> float:
        """The margin an iterate is judged on: the robust one with an uncertainty radius
        (:meth:`robust_margin`), else the loop check's modulus margin."""
        robust = self.robust_margin(controller)
        return check.modulus_margin if robust is None else min(robust, check.modulus_margin)

    def margin_of(self, controller: ct.LTI, stride: int) -> float:
        """``min σ_min(I + P_d K)`` (SISO ``min |1 + P_d K|``, less ``r |K|`` with an
        uncertainty radius) on the loop condition's points; 0 without loop data."""
        pts = self.loop_points(stride)
        if pts is None:
            return 0.0
        k = self.response(controller, pts)
        pd = self.loop_values(stride)
        if self.loop_plant.issiso:
            radius = getattr(self, "loop_radius", None)
            r = 0.0 if radius is None else radius[::stride]
            return float(np.min(np.abs(1 + pd * k) - r * np.abs(k)))
        rd = np.eye(k.shape[1]) + pd @ k
        return float(np.min(np.linalg.svd(rd, compute_uv=False)[:, -1]))

    def poles_ok(self, controller: ct.LTI) -> tuple[bool, float, NDArray]:
        """Exact check of the free poles against the radius: (ok, max radius, poles)."""
        p = free_poles(controller, self.structure.integrators)
        rad = float(np.max(np.abs(p))) if p.size else 0.0
        return rad <= self.stability_radius * (1 + 1e-9), rad, p

    def loop_ok(self, controller: ct.LTI) -> LoopCheck | None:
        """Dense a posteriori check of the loop on the data: the winding of ``1 + L``
        (``det(I + L)`` for MIMO); None without loop data."""
        if self.loop_plant is None:
            return None
        # the last controller's check is kept: the iterations, the bounds and the result
        # ask for the same one several times
        last = self.__dict__.get("_last_check")
        if last is not None and last[0] is controller:
            return last[1]
        chk = nyquist_check(
            self.loop_plant,
            controller,
            plant_unstable=self.plant_unstable,
            plant_integrators=self.plant_integrators,
        )
        self.__dict__["_last_check"] = (controller, chk)
        return chk

    def worst_bound(self, controller: ct.LTI):
        """The largest weighted map ``|W X|`` of the hard bounds over every plant's whole
        loop grid (:func:`check_bounds`), with the plant's index; None without bounds."""
        worst = None
        for i, part in enumerate(getattr(self, "parts", (self,))):
            if getattr(part, "bounds", None):
                chk = check_bounds(part, controller)
                if chk is not None and (worst is None or chk.value > worst[1].value):
                    worst = (i, chk)
        return worst

    def admissible(self, controller: ct.LTI) -> bool:
        """Whether `controller` is one the refinement may return: the structure's order
        and integrators, its free poles inside the radius, its loop stable on the data
        and the hard bounds met on the whole loop grid (within ``BOUND_TOL``)."""
        if not self.fits(controller) or not self.poles_ok(controller)[0]:
            return False
        if self.loop_plant is not None and not self.loop_ok(controller).winding_stable:
            return False
        worst = self.worst_bound(controller)
        return worst is None or worst[1].value <= BOUND_TOL


@dataclass(frozen=True, eq=False)
class Problem(ProblemBase):
    """Data of one refinement problem (built once, shared by both methods, immutable).

    Parameters
    ----------
    target : FrequencyData
        Ideal controller data ``Ψ_i`` (discrete).
    structure : Structure
        Order, fixed factor and properness of ``K``.
    weights : ndarray
        ``w_i`` of the interpolation objective (on the target grid).
    objective : str
        ``"interpolation"``, ``"model_matching"`` or ``"tracking"``.
    stability_radius : float
        ``ρ``.
    plant_grid, reference_grid : FrequencyData, optional
        Discrete plant and reference on the target grid.
    loop_plant : FrequencyData, optional
        ``P_d⁻`` on a dense grid over ``(0, π/T)`` (the loop condition and check).
    loop_exact : bool
        Whether `loop_plant` covers the band from data alone.
    loop_reasons : list of str
        Why it does not.
    plant_unstable : int
        Declared unstable plant poles, for the Nyquist count.
    plant_integrators : int
        The plant's integrators (poles at ``z = 1``), indented around.
    n_pole : int
        Uniform points of the controller condition on the half circle.
    loop_terms : LoopTerms, optional
        The loop objective (``"model_matching"``, ``"tracking"``); the model-matching
        one is built from `plant_grid`, `reference_grid` and `weights` when omitted.
    bounds : LoopBounds, optional
        Hard bounds on the loop (weights on the loop grid).
    loop_radius : ndarray, optional
        ``r = k · std · |P_d|`` on the loop grid: the loop condition, the margin and the
        bounds hold for every ``P_d + δ``, ``|δ| <= r`` (None: the nominal response).
    """

    target: FrequencyData
    structure: Structure
    weights: NDArray
    objective: str
    stability_radius: float
    plant_grid: FrequencyData | None = None
    reference_grid: FrequencyData | None = None
    loop_plant: FrequencyData | None = None  # P_d⁻ on a dense grid over (0, π/T)
    loop_exact: bool = False
    loop_reasons: list = field(default_factory=list)
    plant_unstable: int = 0
    plant_integrators: int = 0
    n_pole: int = 256
    loop_terms: LoopTerms | None = None
    bounds: LoopBounds | None = None
    loop_radius: NDArray | None = None
    # derived: the objective's grid and its evaluation matrices
    omega: NDArray = field(init=False, repr=False)
    z: NDArray = field(init=False, repr=False)
    VN: NDArray = field(init=False, repr=False)
    VD: NDArray = field(init=False, repr=False)
    zD: NDArray = field(init=False, repr=False)
    Fz: NDArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.objective == "model_matching" and self.loop_terms is None:
            if self.plant_grid is None or self.reference_grid is None:
                raise ValueError(
                    "`objective='model_matching'` needs the plant and reference data."
                )
            terms = LoopTerms.model_matching(self.plant_grid, self.reference_grid, self.weights)
            object.__setattr__(self, "loop_terms", terms)
        if self.objective == "tracking" and self.loop_terms is None:
            raise ValueError("`objective='tracking'` needs the plant data (its loop terms).")
        omega = self.target.omega if self.loop_terms is None else self.loop_terms.omega
        z = np.exp(1j * omega * self.sampling_time)
        object.__setattr__(self, "omega", omega)
        object.__setattr__(self, "z", z)
        matrices = self.structure.vandermonde(z)
        for name, value in zip(("VN", "VD", "zD", "Fz"), matrices, strict=True):
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------- objective
    def residual_of(self, k: NDArray) -> NDArray[np.complex128]:
        """Weighted residual from controller values ``K(z_i)`` on the objective's grid."""
        if self.loop_terms is None:
            return self.weights * (k - self.target.siso)
        t = self.loop_terms
        loop = 1 + t.plant * k
        return t.weights * (t.a * k + t.b * loop) / loop

    @property
    def objective_weights(self) -> NDArray:
        """The weights on the objective's grid."""
        return self.weights if self.loop_terms is None else self.loop_terms.weights

    @property
    def offset(self) -> float:
        """Constant added to ``J`` (the tracking objective's: ``J`` is then the ISE)."""
        return 0.0 if self.loop_terms is None else self.loop_terms.offset

    def objective_value(self, x: NDArray) -> float:
        """``J`` for structure parameters ``x = [n; d]`` (monomial form)."""
        n = self.structure.n_num
        k = (self.VN @ x[:n]) / (self.Fz * (self.zD + self.VD @ x[n:]))
        return float(np.sum(np.abs(self.residual_of(k)) ** 2)) + self.offset

    # ----------------------------------------------------------- constraints
    @property
    def n_pole_rows(self) -> int:
        """Rows of the controller condition: uniform grid, 32 per free root, cuts."""
        return self.n_pole + ADAPTIVE_PER_ROOT * self.structure.n_d + MAX_CUTS

    def phi_tilde(self, controller: ct.LTI, omega: NDArray, pd: NDArray) -> NDArray:
        """``φ̃ = Π_j (1 − p_j/z) (1 + P_d K)`` of a controller, at `omega` (rad/s).

        Products over the poles and a state-space response: no polynomial in
        monomial form is evaluated (they lose all accuracy near clustered poles).
        """
        z = np.exp(1j * omega * self.sampling_time)
        poles = np.atleast_1d(ct.poles(controller))
        prod = np.ones(z.size, dtype=complex)
        for p in poles:
            prod *= 1 - p / z
        return prod * (1 + pd * self.response(controller, omega))

    # --------------------------------------------------------- verification
    def controller(self, x: NDArray) -> ct.TransferFunction:
        """``K = N/(F D)`` from structure parameters (monomial form), dt = T."""
        num, d = self.structure.split(x)
        return ct.tf(num, self.structure.denominator(d), self.sampling_time)


@dataclass(frozen=True)
class BoundCheck:
    """The worst bound of a controller on one plant's loop grid.

    Attributes
    ----------
    name : str
        The bound (``"sensitivity"``, ``"control"``, ``"complementary"``).
    what : str
        In words.
    omega : float
        Where it is worst (rad/s).
    value : float
        ``|W X|`` there (1 is the bound).
    """

    name: str
    what: str
    omega: float
    value: float


def check_bounds(problem: Problem, controller: ct.LTI) -> BoundCheck | None:
    """The largest ``|W X|`` of a controller on a plant's whole loop grid.

    Parameters
    ----------
    problem : Problem
        One plant's refinement problem (its ``bounds`` and ``loop_plant``).
    controller : control.LTI
        Discrete SISO controller.

    Returns
    -------
    BoundCheck or None
        None without bounds.
    """
    bounds, pd = problem.bounds, problem.loop_plant
    if not bounds or pd is None:
        return None
    k = discrete_response(controller, pd.omega)[0, 0]
    p = pd.siso
    r = problem.loop_radius if problem.loop_radius is not None else np.zeros(p.size)
    # the worst response within the disc: |1 + P K| >= |1 + P_d K| − r |K|
    den = np.abs(1.0 + p * k) - r * np.abs(k)
    with np.errstate(divide="ignore"):
        inv = np.where(den > 0, 1.0 / np.maximum(den, 1e-300), np.inf)
    maps = {
        "sensitivity": inv,
        "control": np.abs(k) * inv,
        "complementary": (np.abs(p * k) + r * np.abs(k)) * inv,
    }
    worst = None
    for key, _, _ in BOUNDS:
        w = getattr(bounds, key)
        if w is None:
            continue
        v = np.abs(w * maps[key])
        i = int(np.argmax(v))
        if worst is None or v[i] > worst.value:
            worst = BoundCheck(key, bounds.names.get(key, key), float(pd.omega[i]), float(v[i]))
    return worst


def initial_poles(controller: ct.LTI, structure: Structure, radius: float) -> NDArray:
    """``n_D`` starting poles from any controller, for the central polynomial.

    The integrator is removed when the structure has it; missing poles go to 0,
    extra ones (smallest first) are dropped, conjugate pairs kept together; poles
    are projected radially inside ``1 − 1.5 (1 − ρ)`` (``0.97`` at ρ = 0.98).

    Parameters
    ----------
    controller : control.LTI
        Any discrete controller.
    structure : Structure
        The structure to start.
    radius : float
        The stability radius ``ρ``.

    Returns
    -------
    ndarray
        ``n_D`` poles, closed under conjugation.
    """
    poles = list(free_poles(controller, structure.integrator, tol=1e-3))
    chosen: list[complex] = []
    for r in sorted(poles, key=lambda r: -abs(r)):
        if abs(r.imag) < 1e-12:
            if len(chosen) < structure.n_d:
                chosen.append(complex(r.real))
        elif r.imag > 0 and len(chosen) + 2 <= structure.n_d:
            chosen += [r, np.conj(r)]
    chosen += [0.0] * (structure.n_d - len(chosen))
    return project_roots(np.array(chosen, dtype=complex), 1.0 - 1.5 * (1.0 - radius))
