"""What the plant data say about the plant itself: integrators, zeros at ``s = 0``,
unstable poles and right-half-plane zeros.

These facts decide what a controller can do (the interpolation conditions of
:mod:`hlddc_opt.conditions`) and how the Nyquist criterion counts (:mod:`hlddc_opt.loop`).

**Integrators and zeros at s = 0** come from the low-frequency slope of ``log|P|``
against ``log ω`` over the lowest half-decade of the data (at least 5 points): a slope
near ``−ℓ`` is ``ℓ`` integrators, near ``+m`` is ``m`` zeros at ``s = 0``. This is
structure read from the data's asymptote, not from a fit.

**Unstable poles and right-half-plane zeros** come from rational fits
(:func:`hlddc_opt.adaptive.adaptive_fit`) of ``P(jω) Π_i jω/(jω + c_i)`` over
``ℓ − m`` corners near the top of the data (the poles and zeros at ``s = 0`` known from
the slope taken out, ``c_i = 3^{−i} ω_max/10``, so that the fit is of a smooth, proper
function; inverted for zeros at ``s = 0``) and of the data themselves, and a fit alone is
not evidence: on exact
data of ``1/(s + 1)³`` the fit of 1000 log-spaced points has a relative error of 380 %
and an "unstable pole" at 1.077 (a triple pole is an ill-conditioned interpolation
problem), the fit of 2000 points none, the fit of another 1000 points a pair at
``2.74 ± 1e-4j``. A pole (or a zero) of a fit is reported only when it is
**validated** (the rule, documented choice):

1. *Acceptable fits.* Fits are made of the data (at most 2000 points), then of their
   even- and odd-indexed points, until two are acceptable; each is scored on all the
   points (``χ``: RMS relative error, divided by the data's ``std`` shape when given). A
   fit is acceptable when ``χ <= min(max(ACCEPT, 3 σ), MAX_ACCEPT)``, ``σ`` the larger of
   the data's stated ``std`` (RMS) and a fit-free noise estimate (second differences
   against log ω): data noisier than ``MAX_ACCEPT/3`` support no conclusion. The
   best acceptable fit is the *primary*; without any, nothing is concluded
   (:attr:`PlantFacts.determined` is False).
2. *A second fit on other points.* A candidate (a pole of the primary with
   ``Re p > max(10⁻³|p|, ω_min/10)``) must reappear, within ``CONFIRM`` relative
   distance, in another acceptable fit made on other points.
3. *No stable model of the same order explains the data.* The candidate poles are
   reflected into the left half-plane (``p → −p̄``), the residues refitted on all the
   points, and a few vector-fitting relocations run with every pole kept stable (pole
   flipping); the candidate is significant only if the best such stable fit has
   ``χ > SIGNIFICANCE · max(χ_primary, σ)``. A spurious pair (a near pole–zero
   cancellation, or a garbage fit) fails this; the pole of ``1/((s − 1)(s + 2))``
   passes it by orders of magnitude.

A right-half-plane zero of the primary counts when it lies within the data band
(``|z| <= ω_max``; beyond, the data cannot tell it from a small delay or a fit error),
reappears in another acceptable fit (rule 2) and changes the fit by more than
``SIGNIFICANCE · max(χ, σ)`` when reflected (the all-pass factor
``(1 + s/z̄)/(1 − s/z)`` has that RMS effect on the data). Square MIMO data are not
fitted: their unstable poles must be declared (``unstable_poles=``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import NDArray

from .._json import jsonable
from .._memo import shared_call
from ..data import FrequencyData, as_frequency_data
from ._low_frequency import (
    _integrators_of,
    _slope,
    _zeros_of,
    plant_integrators,
    plant_zeros_at_origin,
)
from ._low_frequency import _low_frequency_slope as _low_frequency_slope
from ._low_frequency import _singular_value_slopes as _singular_value_slopes
from ._rational_fits import STABLE_RELOCATIONS as STABLE_RELOCATIONS
from ._rational_fits import (
    _candidates,
    _corner_factor,
    _noise_estimate,
    _pairs,
    _reflected,
    _scored_fits,
    _spread,
    _stable_chi,
    _with_origin,
    _zero_effect,
)

__all__ = [
    "PlantFacts",
    "compare_declared",
    "format_values",
    "plant_facts",
    "plant_integrators",
    "plant_zeros_at_origin",
    "rhp_plant_zeros",
    "unstable_plant_poles",
]


@dataclass(frozen=True, eq=False)
class PlantFacts:
    """What the data say about the plant (:func:`plant_facts`; rules in the module notes).

    Attributes
    ----------
    integrators : int
        Poles at ``s = 0`` (low-frequency slope).
    zeros_at_origin : int
        Zeros at ``s = 0`` (low-frequency slope).
    slope : float
        That slope (SISO ``log|P|``; MIMO ``log|det P|``).
    unstable_poles : ndarray
        Validated poles in the open right half-plane (rad/s).
    rhp_zeros : ndarray
        Validated zeros in the open right half-plane, within the data band (rad/s).
    pole_spread, zero_spread : ndarray
        For each of them, the distance to the same pole (zero) in the second fit made
        on other points (rule 2): the estimate's uncertainty.
    rejected : list of (complex, str)
        Candidates of the primary fit that were not validated, and why.
    determined : bool
        An acceptable fit exists (rule 1): the poles and zeros above are the data's
        estimate. False: nothing is known of them from the data (MIMO data, or no fit
        reproduces the data to their noise level).
    reason : str
        Which fit was used, or why none was.
    fit : control.StateSpace or None
        The primary fit (of the whole plant: the integrators and zeros at ``s = 0`` put
        back).
    fit_error : float
        Its ``χ`` on all the points (NaN without a fit).
    noise_level : float
        ``σ`` of rule 1.
    declared : int or None
        ``data.unstable_poles``.
    """

    integrators: int
    zeros_at_origin: int
    slope: float
    unstable_poles: NDArray = field(repr=False)
    rhp_zeros: NDArray = field(repr=False)
    pole_spread: NDArray = field(repr=False)
    zero_spread: NDArray = field(repr=False)
    rejected: list = field(repr=False)
    determined: bool
    reason: str
    fit: ct.StateSpace | None = field(repr=False)
    fit_error: float
    noise_level: float
    declared: int | None

    @property
    def estimated_unstable(self) -> int | None:
        """The number of validated unstable poles, None when not determined."""
        return int(self.unstable_poles.size) if self.determined else None

    def to_dict(self) -> dict:
        """The facts as plain data (the fit left out)."""
        return jsonable(
            {
                "integrators": self.integrators,
                "zeros_at_origin": self.zeros_at_origin,
                "slope": self.slope,
                "unstable_poles": self.unstable_poles,
                "rhp_zeros": self.rhp_zeros,
                "pole_spread": self.pole_spread,
                "zero_spread": self.zero_spread,
                "rejected": [[complex(p), why] for p, why in self.rejected],
                "determined": self.determined,
                "reason": self.reason,
                "fit_order": None if self.fit is None else int(self.fit.nstates),
                "fit_error": self.fit_error,
                "noise_level": self.noise_level,
                "declared": self.declared,
            }
        )


def plant_facts(
    data: FrequencyData, fit: ct.LTI | None = None, *, zeros: bool = True
) -> PlantFacts:
    """Integrators, zeros at ``s = 0``, validated unstable poles and RHP zeros of the plant.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data (SISO for the poles and zeros; square MIMO data give
        the slopes only).
    fit : control.LTI, optional
        A rational fit of these data already made (e.g. the design's denoising fit),
        used in place of the fit of all the points.
    zeros : bool, optional
        Also validate the right-half-plane zeros (default; the interpolation conditions
        need them). Without, `rhp_zeros` is empty and a fit that shows zeros but no
        unstable pole is not confirmed by a second one: the loop checks need the poles
        alone.

    Returns
    -------
    PlantFacts

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> w = np.logspace(-2, 3, 400)
    >>> facts = ho.plant_facts(ho.FrequencyData.from_model(ct.tf([1], [1, 1, -2]), w))
    >>> np.round(facts.unstable_poles, 4).tolist(), facts.integrators
    ([(1+0j)], 0)
    """
    return shared_call(_plant_facts, data, fit, bool(zeros))


# ------------------------------------------------ the validation's thresholds (rules 1-3)
#: an acceptable fit has an RMS relative error below this (or 3× the noise level)
ACCEPT = 0.05
#: ... but never above this: data noisier than that support no conclusion
MAX_ACCEPT = 0.3
#: a candidate must reappear in another fit within this relative distance
CONFIRM = 0.2
#: a candidate is significant when no stable fit comes within this factor of the level
SIGNIFICANCE = 3.0
#: points of the fits at most
MAX_POINTS = 2000


def _plant_facts(data: FrequencyData, fit: ct.LTI | None, zeros: bool = True) -> PlantFacts:
    data = as_frequency_data(data, "data", continuous=True)
    slope = _slope(data)
    base = {
        "integrators": _integrators_of(slope),
        "zeros_at_origin": _zeros_of(slope),
        "slope": slope,
        "declared": data.unstable_poles,
    }
    none = np.zeros(0, dtype=complex)
    if not data.issiso or data.nfreq < 16:
        why = "MIMO data are not fitted" if not data.issiso else "fewer than 16 frequencies"
        return PlantFacts(
            **base, unstable_poles=none, rhp_zeros=none, pole_spread=np.zeros(0),
            zero_spread=np.zeros(0), rejected=[], determined=False,
            reason=why, fit=None, fit_error=float("nan"), noise_level=float("nan"),
        )  # fmt: skip
    thin = data.thin(MAX_POINTS)
    k_origin = base["integrators"] - base["zeros_at_origin"]
    corner = 0.1 * float(thin.omega[-1])
    reps = [("", thin, 0)]
    if k_origin:  # also P Π s/(s + c_i): the poles or zeros at s = 0 out, properness kept
        factor = _corner_factor(1j * thin.omega, k_origin, corner)
        label = f" of P·(s/(s + c))^{k_origin}"
        reps.insert(0, (label, thin.with_response(thin.siso * factor, std=thin.std), k_origin))
    shape = np.ones(thin.nfreq) if thin.std is None else thin.std / np.sqrt(np.mean(thin.std**2))
    sigma = _noise_estimate(thin.siso, thin.omega)
    if thin.std is not None:
        sigma = max(sigma, float(np.sqrt(np.mean(thin.std**2))))
    accept = min(max(ACCEPT, 3 * sigma), MAX_ACCEPT)
    scored = _scored_fits(reps, fit, shape, accept, float(thin.omega[0]), zeros)
    good = [s for s in scored if s[0] <= accept]
    if not good:
        best = f"{scored[0][0]:.3g}" if scored else "no fit"
        return PlantFacts(
            **base, unstable_poles=none, rhp_zeros=none, pole_spread=np.zeros(0),
            zero_spread=np.zeros(0), rejected=[], determined=False,
            reason=f"no rational fit reproduces the data to {accept:.3g} (best RMS relative "
            f"error {best}): the unstable poles and RHP zeros are not known from the data",
            fit=None, fit_error=float("nan"), noise_level=sigma,
        )  # fmt: skip
    chi, name, model, thin, k_origin = good[0]
    w_min, w_max = float(thin.omega[0]), float(thin.omega[-1])
    other_poles = [_candidates(ct.poles(g[2]), w_min) for g in good[1:]]
    other_zeros = [_candidates(ct.zeros(g[2]), w_min) for g in good[1:]]
    level = max(chi, sigma)
    rejected: list[tuple[complex, str]] = []
    poles, pole_spread, dropped = [], [], []
    for group in _pairs(_candidates(ct.poles(model), w_min)):
        p = group[0]
        spread = _spread(p, other_poles)
        if spread > CONFIRM * abs(p):
            rejected.append((p, "not found by a second fit on other points"))
            dropped.extend(group)
            continue
        chi_s = _stable_chi(model, thin, shape, group)
        if chi_s <= SIGNIFICANCE * level:
            rejected.append(
                (p, f"a stable fit of the same order reproduces the data (RMS {chi_s:.2g})")
            )
            dropped.extend(group)
            continue
        poles.extend(group)
        pole_spread.extend([spread] * group.size)
    if dropped:  # the model of the facts: the rejected poles reflected, residues refitted
        model = _reflected(model, thin, shape, np.array(dropped))
    found, zero_spread = [], []
    for group in _pairs(_candidates(ct.zeros(model), w_min)) if zeros else ():
        z = group[0]
        spread = _spread(z, other_zeros)
        if abs(z) > w_max:
            rejected.append((z, "zero beyond the data band"))
        elif spread > CONFIRM * abs(z):
            rejected.append((z, "zero not found by a second fit on other points"))
        elif _zero_effect(z, thin.omega, shape) <= SIGNIFICANCE * level:
            rejected.append((z, "zero below the noise level of the data"))
        else:
            found.extend(group)
            zero_spread.extend([spread] * group.size)
    reason = (
        f"the fit of the {name} (order {model.nstates}, RMS relative error {chi:.2g}), "
        f"checked against {len(good) - 1} other acceptable fit(s)"
        + ("" if zeros else "; RHP zeros not examined")
    )
    return PlantFacts(
        **base, unstable_poles=np.array(poles, dtype=complex),
        rhp_zeros=np.array(found, dtype=complex), pole_spread=np.array(pole_spread),
        zero_spread=np.array(zero_spread), rejected=rejected, determined=True,
        reason=reason, fit=_with_origin(model, k_origin, corner), fit_error=chi,
        noise_level=sigma,
    )  # fmt: skip


def unstable_plant_poles(data: FrequencyData, fit: ct.LTI | None = None) -> NDArray[np.complex128]:
    """The plant's unstable poles that the data show significantly (validated).

    Poles of a rational fit in the open right half-plane, kept only when a second fit on
    other points finds them and no stable model of the same order reproduces the data
    (the rules of the module notes): no false alarm from a spurious pole of one fit.

    Parameters
    ----------
    data : FrequencyData
        Continuous SISO plant data (MIMO data are not fitted: the result is then empty,
        and a MIMO plant's unstable poles must be declared, ``unstable_poles=``).
    fit : control.LTI, optional
        A rational fit of these data already made (the design's denoising fit), used
        in place of the fit of all the points.

    Returns
    -------
    ndarray
        The validated unstable poles (rad/s); empty for a plant the data show stable
        or when no fit reproduces the data (:func:`plant_facts` says which).

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> w = np.logspace(-2, 4, 2000)
    >>> ho.unstable_plant_poles(ho.FrequencyData.from_model(ct.tf([1], [1, 3, 3, 1]), w))
    array([], dtype=complex128)
    """
    return plant_facts(data, fit).unstable_poles


def rhp_plant_zeros(data: FrequencyData, fit: ct.LTI | None = None) -> NDArray[np.complex128]:
    """The plant's right-half-plane zeros within the data band, validated.

    Parameters
    ----------
    data : FrequencyData
        Continuous SISO plant data.
    fit : control.LTI, optional
        A rational fit of these data already made.

    Returns
    -------
    ndarray
        The zeros (rad/s); empty when none is validated.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> w = np.logspace(-2, 3, 400)
    >>> data = ho.FrequencyData.from_model(ct.tf([-1, 2], [1, 3, 2]), w)
    >>> np.round(ho.rhp_plant_zeros(data), 4).tolist()
    [(2+0j)]
    """
    return plant_facts(data, fit).rhp_zeros


def format_values(values: NDArray) -> str:
    """Poles or zeros for a message: ``1, 0.2 ± 2j`` (4 significant digits).

    Parameters
    ----------
    values : ndarray
        Real values and conjugate pairs (a pair is written once).

    Returns
    -------
    str

    Examples
    --------
    >>> from hlddc_opt.plant import format_values
    >>> format_values([1.0, 0.2 + 2j, 0.2 - 2j])
    '1, 0.2 ± 2j'
    """
    parts = []
    for v in np.atleast_1d(np.asarray(values, dtype=complex)):
        if abs(v.imag) <= 1e-9 * max(1.0, abs(v)):
            parts.append(f"{v.real:.4g}")
        elif v.imag > 0:
            parts.append(f"{v.real:.4g} ± {v.imag:.4g}j")
    return ", ".join(parts)


def compare_declared(data: FrequencyData, facts: PlantFacts | None = None) -> str | None:
    """The declared number of unstable poles against the data's estimate.

    Parameters
    ----------
    data : FrequencyData
        Continuous plant data, with ``unstable_poles`` declared or not.
    facts : PlantFacts, optional
        :func:`plant_facts` of `data`, if already known.

    Returns
    -------
    str or None
        A message naming the disagreement (declared count, estimated count and where),
        or None when they agree or the data cannot tell (no acceptable fit, MIMO).

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> w = np.logspace(-2, 3, 400)
    >>> P = ct.tf([1], [1, 1, -2])
    >>> data = ho.FrequencyData(w, ho.FrequencyData.from_model(P, w).response, unstable_poles=2)
    >>> print(ho.compare_declared(data))  # doctest: +ELLIPSIS
    the data declare unstable_poles=2 but a validated rational fit shows 1 ...
    """
    facts = plant_facts(data) if facts is None else facts
    est = facts.estimated_unstable
    declared = data.unstable_poles
    if est is None or (declared or 0) == est:
        return None
    where = f" at {format_values(facts.unstable_poles)} rad/s" if est else ""
    if declared is None:
        return (
            f"a validated rational fit of the plant data shows {est} unstable pole(s){where}, "
            "none declared; the stability checks assume a stable plant: declare them with "
            f"FrequencyData(..., unstable_poles={est})."
        )
    return (
        f"the data declare unstable_poles={declared} but a validated rational fit shows {est}"
        f"{where} ({facts.reason}); the Nyquist count and the interpolation conditions use the "
        "declared number: check it."
    )
