"""Interpolation conditions: what the plant allows the loop to be, checked up front.

Whatever the controller, the internally stable loop map ``T = PK/(1 + PK)`` must
(DESIGN.md §8, continuous form; ``p`` plant integrators, ``z₀`` right-half-plane or
``s = 0`` zeros, ``p_u`` unstable poles):

* vanish at every plant zero ``z₀`` with ``Re z₀ >= 0``: ``T(z₀) = 0``. At ``s = 0`` this
  forbids ``M(0) = 1``: a plant with a zero at ``s = 0`` cannot track a step, and a
  controller integrator would cancel that zero (a closed-loop pole at ``z = 1``);
* have ``1 − T`` vanish at every unstable pole, ``1 − T(p_u) = 0``, and to order ``p``
  at ``s = 0``: ``1 − T = O(s^p)``. Else the ideal controller
  ``K* = M/(P(1 − M))`` cancels the pole (a zero of ``K*`` at ``p_u``, or ``p − q``
  zeros at ``s = 0`` when ``1 − M = O(s^q)``, ``q < p``).

A reference ``M`` that breaks them cannot be matched by any internally stabilising
controller; the design then fails late (no stabilising start) or returns a loop far
from ``M``. For the sampled loop, the conditions at the unstable poles are those of the
ZOH-sampled reference ``M_d`` (the reference as the design's exact target samples it,
:func:`hlddc_opt.discretize`): ``1 − M_d(e^{p_u T}) = 0``. The continuous
``1 − M(p_u) = 0`` is not enough: on ``1/((s − 1)(s + 2))`` at ``T = 0.1`` a reference
with ``M(1) = 1`` has ``|1 − M_d(e^{T})| ≈ 0.05`` and no design route finds a
stabilising start, while the one with ``M_d(e^T) = 1`` is designed by all (§8).

Tolerances (documented choices). A pole condition holds when ``|1 − M_d(e^{p_u T})|``
(``|1 − M(p_u)|``) is below ``pole_tol`` or below what the estimate's own uncertainty
explains (``|dM_d/dp| · δp``, ``δp`` the disagreement of two fits). A zero condition
holds when ``|M(z₀)| <= zero_tol`` (or the uncertainty term): ``|M(z₀)|`` is a lower
bound of the H∞ matching error ``‖M − T‖_∞`` of every internally stable loop
(maximum modulus principle on ``M − T``, analytic in the right half-plane), so
``zero_tol`` is the matching error accepted as a floor. The integrator condition is
exact (coefficients of ``1 − M`` at ``s = 0``, as :func:`hlddc_opt.integral_action`).
The sampling zeros of ``P_d`` outside the unit circle (relative degree >= 3 at small
``T``) are not conditions here: the refinement keeps the controller stable, so it never
cancels them, and they only limit how closely ``M_d`` can be matched.

:func:`admissible_reference` builds a reference that meets them all (its maths in its
notes).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._json import jsonable
from .._models import check_continuous_model, evaluate_model
from ..data import FrequencyData, as_frequency_data, check_sampling_time
from ..exceptions import InterpolationConditionError, UnstablePlantWarning
from ..ideal import _zeros_at_origin
from ..plant import PlantFacts, compare_declared, format_values, plant_facts
from ..sampling import discretize
from ._positions import _groups, _taylor_at_one, _unstable_positions, sampled_plant_zeros
from ._reference import admissible_reference

__all__ = [
    "Condition",
    "InterpolationConditions",
    "admissible_reference",
    "check_interpolation_conditions",
    "interpolation_conditions",
    "sampled_plant_zeros",
]

#: a pole condition holds below this defect (or the estimate's own uncertainty)
POLE_TOL = 1e-6
#: a zero condition holds below this |M(z₀)| (the accepted H∞ matching-error floor)
ZERO_TOL = 0.05


@dataclass(frozen=True)
class Condition:
    """One interpolation condition on the reference.

    Attributes
    ----------
    kind : str
        ``"zero_at_origin"``, ``"rhp_zero"``, ``"integrators"``, ``"unstable_pole"``
        or ``"unstable_pole_unknown"`` (declared, but the data do not say where).
    where : complex or None
        The zero or pole (rad/s); None for the conditions at ``s = 0``.
    requirement : str
        The condition in words (``"M(z0) = 0"``, ``"1 − M_d(e^{pT}) = 0"``, ...).
    value : float
        What the reference gives: ``|M(z₀)|``, ``|1 − M_d(e^{pT})|``, or for the
        conditions at ``s = 0`` the order of contact reached.
    tolerance : float
        The largest value accepted (for the orders: the order required).
    satisfied : bool
    """

    kind: str
    where: complex | None
    requirement: str
    value: float
    tolerance: float
    satisfied: bool

    def to_dict(self) -> dict:
        """The condition as plain data."""
        return jsonable(
            {
                "kind": self.kind,
                "where": self.where,
                "requirement": self.requirement,
                "value": self.value,
                "tolerance": self.tolerance,
                "satisfied": self.satisfied,
            }
        )


@dataclass(frozen=True, eq=False)
class InterpolationConditions:
    """The interpolation conditions of the plant data on a reference
    (:func:`interpolation_conditions`).

    Attributes
    ----------
    facts : PlantFacts
        What the data say about the plant.
    sampling_time : float or None
        T of the sampled loop (its conditions at the unstable poles are on ``M_d``);
        None: the continuous conditions.
    conditions : tuple of Condition
        Every condition, satisfied or not.
    unstable_poles : ndarray
        The unstable poles the conditions use (given, else the data's validated ones).
    declared : str or None
        :func:`hlddc_opt.compare_declared`'s message: the declared count of unstable
        poles disagrees with the data's estimate (None when they agree).
    proposal : control.TransferFunction or None
        A reference that meets the conditions (:func:`admissible_reference` with the
        bandwidth and damping of the given one), when some are violated and one exists.
    proposal_error : str or None
        Why no proposal could be built.
    """

    facts: PlantFacts = field(repr=False)
    sampling_time: float | None
    conditions: tuple
    unstable_poles: NDArray = field(repr=False)
    declared: str | None
    proposal: ct.TransferFunction | None = field(repr=False)
    proposal_error: str | None = None

    @property
    def violations(self) -> list[Condition]:
        """The conditions the reference breaks."""
        return [c for c in self.conditions if not c.satisfied]

    @property
    def satisfied(self) -> bool:
        """Every condition holds."""
        return not self.violations

    def message(self) -> str:
        """The violations in words, and the reference proposed (empty when satisfied)."""
        if self.satisfied:
            return ""
        lines = [_explain(c, self.facts) for c in self.violations]
        text = "the reference breaks the plant's interpolation conditions: " + "; ".join(lines)
        if self.proposal is not None:
            num = np.round(np.asarray(self.proposal.num[0][0], dtype=float), 6).tolist()
            den = np.round(np.asarray(self.proposal.den[0][0], dtype=float), 6).tolist()
            text += (
                f". A reference that meets them: M = tf({num}, {den}) "
                "(hlddc_opt.admissible_reference(data, bandwidth"
                + (f", sampling_time={self.sampling_time:g}" if self.sampling_time else "")
                + "))."
            )
        elif self.proposal_error:
            text += f". {self.proposal_error}"
        return text

    def to_dict(self) -> dict:
        """The report as plain data (the proposal as numerator and denominator)."""
        prop = None
        if self.proposal is not None:
            prop = {
                "num": np.asarray(self.proposal.num[0][0], dtype=float),
                "den": np.asarray(self.proposal.den[0][0], dtype=float),
            }
        return jsonable(
            {
                "satisfied": self.satisfied,
                "sampling_time": self.sampling_time,
                "conditions": [c.to_dict() for c in self.conditions],
                "unstable_poles": self.unstable_poles,
                "declared": self.declared,
                "plant": self.facts.to_dict(),
                "proposal": prop,
                "proposal_error": self.proposal_error,
            }
        )


def _explain(c: Condition, facts: PlantFacts) -> str:
    if c.kind == "zero_at_origin":
        return (
            f"the plant has {facts.zeros_at_origin} zero(s) at s = 0 (its data rise with "
            f"slope {facts.slope:.2f} at low frequency), so M must vanish there "
            f"(M = O(s^{facts.zeros_at_origin})): no controller makes this plant track a "
            "step, and an integrator in the controller would cancel the zero (a "
            "closed-loop pole at z = 1)"
        )
    if c.kind == "integrators":
        return (
            f"the plant has {facts.integrators} integrator(s), so 1 − M must vanish to "
            f"order {facts.integrators} at s = 0, but it vanishes to order {int(c.value)}: "
            "the ideal controller M/(P(1 − M)) would cancel "
            f"{facts.integrators - int(c.value)} plant integrator(s) with zeros at s = 0"
        )
    if c.kind == "rhp_zero":
        return (
            f"the plant has a right-half-plane zero at {_fmt(c.where)} rad/s, so M must "
            f"vanish there, but |M(z0)| = {c.value:.3g} (> {c.tolerance:.3g}: no "
            "internally stable loop matches M closer than that)"
        )
    if c.kind == "sampled_zero":
        return (
            f"the sampled plant P_d has a zero at z = {_fmt(c.where)} (on or outside the "
            f"unit circle), so M_d must vanish there, but |M_d(ζ)| = {c.value:.3g} "
            f"(> {c.tolerance:.3g}: no internally stable loop matches M_d closer)"
        )
    if c.kind == "unstable_pole_unknown":
        return (
            f"the data declare {int(c.value)} unstable pole(s) but no validated fit says "
            "where: give their positions (unstable_poles=[...])"
        )
    return (
        f"the plant has an unstable pole at {_fmt(c.where)} rad/s, so {c.requirement}, "
        f"but it is {c.value:.3g} (> {c.tolerance:.3g}): the ideal controller would "
        "cancel the unstable pole (no stabilising start for the design)"
    )


def _fmt(x: complex | None) -> str:
    return "0" if x is None else format_values(np.array([x]))


# ------------------------------------------------------------------ the reference
def _tf_coefficients(reference: ct.LTI) -> tuple[NDArray, NDArray]:
    tf = reference if isinstance(reference, ct.TransferFunction) else ct.tf(reference)
    num = np.atleast_1d(np.asarray(tf.num[0][0], dtype=float))
    den = np.atleast_1d(np.asarray(tf.den[0][0], dtype=float))
    return np.trim_zeros(num, "f"), np.trim_zeros(den, "f")


def _order_at_origin(poly: NDArray, scale: float, tol: float = 1e-9) -> int:
    """Multiplicity of ``s = 0`` as a root of `poly` (descending coefficients),
    coefficients below `tol` of `scale` counted as zero."""
    q = 0
    for c in poly[::-1]:
        if abs(c) > tol * scale:
            break
        q += 1
    return q


def _check_siso_reference(reference: object) -> ct.LTI:
    check_continuous_model(reference, "reference")
    if reference.ninputs != 1 or reference.noutputs != 1:
        raise ValueError(
            "`reference` must be SISO (the interpolation conditions are checked for SISO "
            f"plants), got {reference.noutputs}x{reference.ninputs}."
        )
    poles = np.atleast_1d(ct.poles(reference))
    if poles.size and np.max(poles.real) >= 0:
        raise ValueError(
            "`reference` must be stable (all poles with Re p < 0); it has a pole at "
            f"{poles[np.argmax(poles.real)]:.6g}."
        )
    return reference


def _uncertainty(p: complex, values: NDArray, spread: NDArray) -> float:
    """``δp``: the spread of the data's estimate nearest to `p` (its distance to the
    same pole or zero of a second fit, :class:`hlddc_opt.PlantFacts`); 0 when `p`
    is not an estimate (given by the user)."""
    if not np.size(values):
        return 0.0
    i = int(np.argmin(np.abs(values - p)))
    if abs(values[i] - p) > 1e-9 * max(1.0, abs(p)):
        return 0.0
    return float(spread[i]) if np.isfinite(spread[i]) else 0.0


def _derivative(fun, x: complex, h: float) -> complex:
    return (fun(x + h) - fun(x - h)) / (2 * h)


def interpolation_conditions(
    data: FrequencyData,
    reference: ct.LTI,
    sampling_time: float | None = None,
    *,
    unstable_poles: ArrayLike | None = None,
    facts: PlantFacts | None = None,
    pole_tol: float = POLE_TOL,
    zero_tol: float = ZERO_TOL,
    propose: bool = True,
) -> InterpolationConditions:
    """The interpolation conditions of the plant data, checked on a reference.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous SISO plant data (``unstable_poles`` declared or not).
    reference : control.TransferFunction or control.StateSpace
        Continuous, proper, stable SISO reference model M.
    sampling_time : float, optional
        T of the sampled loop: the conditions at the unstable poles are then those of
        the ZOH-sampled ``M_d`` at ``e^{pT}`` (module notes).
    unstable_poles : array_like, optional
        The plant's unstable poles (rad/s), if known; default: the data's validated
        estimate (:func:`hlddc_opt.plant_facts`).
    facts : PlantFacts, optional
        :func:`hlddc_opt.plant_facts` of `data`, if already known.
    pole_tol, zero_tol : float, optional
        Tolerances of the conditions (module notes).
    propose : bool, optional
        Build a reference that meets the conditions when some are violated.

    Returns
    -------
    InterpolationConditions

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> w = np.logspace(-2, 3, 500)
    >>> data = ho.FrequencyData.from_model(ct.tf([1], [1, 0, 0]), w)  # 1/s²
    >>> rep = ho.interpolation_conditions(data, ct.tf([1], [1, 2, 1]))
    >>> rep.satisfied, [c.kind for c in rep.violations]
    (False, ['integrators'])
    >>> ho.interpolation_conditions(data, ct.tf([2, 1], [1, 2, 1])).satisfied
    True
    """
    data = as_frequency_data(data, "data", continuous=True)
    if not data.issiso:
        raise ValueError("interpolation_conditions() handles SISO plant data.")
    reference = _check_siso_reference(reference)
    t = None if sampling_time is None else check_sampling_time(sampling_time)
    facts = plant_facts(data) if facts is None else facts
    num, den = _tf_coefficients(reference)
    conds: list[Condition] = []
    scale = float(max(np.max(np.abs(num)), np.max(np.abs(den))))
    m0 = _order_at_origin(num, scale)
    if facts.zeros_at_origin:
        need = facts.zeros_at_origin
        req = f"M = O(s^{need}) (M vanishes at s = 0)"
        conds.append(Condition("zero_at_origin", None, req, float(m0), float(need), m0 >= need))
    if facts.integrators:
        p = facts.integrators
        if t is None:
            q, req = _zeros_at_origin(num, den), f"1 − M = O(s^{p})"
        else:
            q, req = _sampled_contact(reference, t, p + 1), f"1 − M_d = O((z − 1)^{p})"
        conds.append(Condition("integrators", None, req, float(q), float(p), q >= p))

    def m_at(s: complex) -> complex:
        return complex(evaluate_model(reference, [s])[0, 0, 0])

    for z in _groups(facts.rhp_zeros):
        val = abs(m_at(z))
        dz = _uncertainty(z, facts.rhp_zeros, facts.zero_spread)
        tol = max(zero_tol, abs(_derivative(m_at, z, 1e-6 * abs(z))) * dz)
        conds.append(Condition("rhp_zero", z, "M(z0) = 0", val, tol, val <= tol))
    md = None if t is None else discretize(reference, t)
    if md is not None:
        for zeta in _groups(sampled_plant_zeros(facts, t)):
            val = abs(complex(evaluate_model(md, [zeta])[0, 0, 0]))
            conds.append(
                Condition("sampled_zero", zeta, "M_d(ζ) = 0", val, zero_tol, val <= zero_tol)
            )
    poles, unlocated = _unstable_positions(data, facts, unstable_poles)
    if unlocated:
        req = "the unstable poles' positions"
        conds.append(Condition("unstable_pole_unknown", None, req, float(unlocated), 0.0, False))
    for p in _groups(poles):
        dp = _uncertainty(p, facts.unstable_poles, facts.pole_spread)
        if md is None:
            fun, req = m_at, "1 − M(p) = 0"
        else:

            def fun(s: complex, md=md, t=t) -> complex:
                return complex(evaluate_model(md, [np.exp(s * t)])[0, 0, 0])

            req = "1 − M_d(e^{pT}) = 0"
        val = abs(1.0 - fun(p))
        tol = max(pole_tol, abs(_derivative(fun, p, 1e-6 * abs(p))) * dp)
        conds.append(Condition("unstable_pole", p, req, val, tol, val <= tol))
    declared = compare_declared(data, facts) if unstable_poles is None else None
    proposal = error = None
    if propose and any(not c.satisfied for c in conds):
        bw, zeta = _bandwidth_of(reference)
        try:
            proposal = admissible_reference(
                data, bw, damping=zeta, sampling_time=t, facts=facts,
                unstable_poles=poles if poles.size else None,
            )  # fmt: skip
        except ValueError as exc:
            error = str(exc)
    return InterpolationConditions(
        facts=facts, sampling_time=t, conditions=tuple(conds),
        unstable_poles=np.asarray(poles, dtype=complex), declared=declared,
        proposal=proposal, proposal_error=error,
    )  # fmt: skip


def _sampled_contact(reference: ct.LTI, t: float, n: int) -> int:
    """Order of contact of ``1 − M_d`` with 0 at ``z = 1`` (up to ``n − 1``): its leading
    Taylor coefficients in ``(z − 1)/(ω_b T)`` below :data:`POLE_TOL` of the largest of
    the first `n` (``ω_b`` the slowest pole of M, so that they are of comparable size)."""
    wb, _ = _bandwidth_of(reference)
    c = _taylor_at_one(discretize(reference, t), n, wb * t)
    c = -c
    c[0] += 1.0
    scale = max(1.0, float(np.max(np.abs(c))))
    q = 0
    for x in c[:-1]:
        if abs(x) > POLE_TOL * scale:
            break
        q += 1
    return q


def _bandwidth_of(reference: ct.LTI) -> tuple[float, float]:
    """The slowest pole's modulus and the least damping of the reference's poles."""
    poles = np.atleast_1d(ct.poles(reference))
    mags = np.abs(poles)
    zeta = float(np.min(-poles.real / np.maximum(mags, np.finfo(float).tiny)))
    return float(np.min(mags)), float(np.clip(zeta, 0.3, 1.0))


def check_interpolation_conditions(
    data: FrequencyData,
    reference: ct.LTI,
    sampling_time: float | None = None,
    **options,
) -> InterpolationConditions:
    """:func:`interpolation_conditions`, raising when one is violated.

    Parameters
    ----------
    data : FrequencyData
        Continuous SISO plant data.
    reference : control.LTI
        The reference model M.
    sampling_time : float, optional
        T of the sampled loop.
    **options
        Passed to :func:`interpolation_conditions`.

    Returns
    -------
    InterpolationConditions
        When every condition holds.

    Raises
    ------
    InterpolationConditionError
        A condition is violated: the message names it and proposes a reference that
        meets them all.

    Warns
    -----
    UnstablePlantWarning
        The declared number of unstable poles disagrees with the data's validated
        estimate (:func:`hlddc_opt.compare_declared`).

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> data = ho.FrequencyData.from_model(ct.tf([1, 0], [1, 1]), np.logspace(-3, 3, 400))
    >>> ho.check_interpolation_conditions(data, ct.tf([1], [1, 2, 1]))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    hlddc_opt.exceptions.InterpolationConditionError: the reference breaks ... zero(s) at s = 0 ...
    """
    rep = interpolation_conditions(data, reference, sampling_time, **options)
    if rep.declared:
        warnings.warn(rep.declared, UnstablePlantWarning, stacklevel=2)
    if not rep.satisfied:
        raise InterpolationConditionError(rep.message())
    return rep
