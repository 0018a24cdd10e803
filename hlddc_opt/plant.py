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

from collections.abc import Iterator
from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import NDArray

from ._json import jsonable
from ._memo import shared_call
from .data import FrequencyData, as_frequency_data
from .realization import conditioned_realization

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
#: stable-constrained vector-fitting relocations of rule 3
STABLE_RELOCATIONS = 6


# ----------------------------------------------------------------- slopes at s = 0
def _low_frequency_points(w: NDArray) -> int:
    """Points in the lowest half-decade of `w`, at least 5 (all of them if fewer)."""
    return max(int(np.sum(w <= w[0] * 10**0.5)), min(5, w.size))


def _low_frequency_slope(data: FrequencyData) -> float:
    """Least-squares slope of ``log|P|`` against ``log ω`` over the lowest half-decade.

    At least 5 points (and all of them if fewer), so that noise averages out."""
    w = data.omega
    mag = np.abs(data.siso)
    k = _low_frequency_points(w)
    if k < 2 or np.any(mag[:k] <= 0):
        return 0.0
    return float(np.polyfit(np.log(w[:k]), np.log(mag[:k]), 1)[0])


def _singular_value_slopes(data: FrequencyData) -> NDArray[np.float64]:
    """Least-squares slopes of ``log σ_i(P)`` against ``log ω`` over the lowest
    half-decade (the points of :func:`_low_frequency_slope`), decreasing σ."""
    w = data.omega
    sv = np.linalg.svd(np.moveaxis(data.response, -1, 0), compute_uv=False)  # (N, min(p, m))
    k = _low_frequency_points(w)
    if k < 2 or np.any(sv[:k] <= 0):
        return np.zeros(sv.shape[1])
    return np.polyfit(np.log(w[:k]), np.log(sv[:k]), 1)[0]


def _integrators_of(slope: float) -> int:
    return max(0, round(-slope)) if slope < -0.5 else 0


def _zeros_of(slope: float) -> int:
    return max(0, round(slope)) if slope > 0.5 else 0


def _check_square(data: FrequencyData) -> None:
    p, m = data.shape
    if p != m:
        raise ValueError(
            f"`data` is {p}x{m} ({p} outputs, {m} inputs): square plants are required "
            "(as many inputs as outputs), since the ideal controller K* = P⁻¹M(I − M)⁻¹ "
            "inverts the plant."
        )


def _slope(data: FrequencyData) -> float:
    """The SISO slope, or that of ``log|det P|`` (sum of the singular values') for MIMO."""
    if data.issiso:
        return _low_frequency_slope(data)
    _check_square(data)
    return float(np.sum(_singular_value_slopes(data)))


def plant_integrators(data: FrequencyData) -> int:
    """The plant's integrators (poles at ``s = 0``), from the low-frequency slope of its data.

    Parameters
    ----------
    data : FrequencyData
        Continuous plant data, SISO or square, reaching low enough for the slope to
        settle.

    Returns
    -------
    int
        ``round(−slope)`` of ``log|P|`` over the lowest half-decade when it is below
        −0.5, else 0. For square MIMO data the slope is that of ``log|det P|``
        (the sum of the singular values' slopes): the plant's poles at ``s = 0``
        counted with multiplicity, as the generalised Nyquist criterion needs them
        (``p ℓ`` for ``P = P̃/s^ℓ``).

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> w = np.logspace(-4, 2, 300)
    >>> ho.plant_integrators(ho.FrequencyData.from_model(ct.tf([1], [1, 2, 1, 0]), w))
    1
    """
    return _integrators_of(_slope(data))


def plant_zeros_at_origin(data: FrequencyData) -> int:
    """The plant's zeros at ``s = 0``, from the low-frequency slope of its data.

    A plant with ``m`` zeros at ``s = 0`` has ``|P| ∝ ω^m`` at low frequency: no
    controller makes it track a step (the loop map must vanish at ``s = 0``), and a
    controller integrator would cancel the zero (a closed-loop pole at ``z = 1``).

    Parameters
    ----------
    data : FrequencyData
        Continuous plant data, SISO or square (then the slope of ``log|det P|``).

    Returns
    -------
    int
        ``round(slope)`` when the slope is above 0.5, else 0.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> w = np.logspace(-3, 2, 300)
    >>> ho.plant_zeros_at_origin(ho.FrequencyData.from_model(ct.tf([1, 0], [1, 1]), w))
    1
    """
    return _zeros_of(_slope(data))


# --------------------------------------------------------------------- the fits
def _noise_estimate(h: NDArray, w: NDArray) -> float:
    """A fit-free estimate of the relative noise: each point against the linear
    interpolation (in log ω) of its neighbours, ``σ̂² = median(r²/(1 + a² + b²))/ln 2``
    (``|n|²`` of complex Gaussian noise is exponential: its median is ``σ² ln 2``).
    Smooth exact data give their curvature term, small on a dense grid."""
    if h.size < 5:
        return 0.0
    x = np.log(w)
    a = (x[2:] - x[1:-1]) / (x[2:] - x[:-2])
    b = 1.0 - a
    pred = a * h[:-2] + b * h[2:]
    r2 = np.abs(h[1:-1] - pred) ** 2 / np.maximum(np.abs(h[1:-1]), np.finfo(float).tiny) ** 2
    return float(np.sqrt(np.median(r2 / (1 + a**2 + b**2)) / np.log(2)))


def _chi(model: ct.LTI, data: FrequencyData, shape: NDArray) -> float:
    """RMS relative error of `model` on the data, divided by the std's shape."""
    h = data.siso
    val = data.evaluate(model)[0, 0]
    rel = np.abs(val - h) / np.maximum(np.abs(h), np.finfo(float).tiny) / shape
    return float(np.sqrt(np.mean(rel**2)))


def _fits(
    reps: list[tuple[str, FrequencyData, int]], given: ct.LTI | None
) -> Iterator[tuple[str, ct.LTI, FrequencyData, int]]:
    """The fits of rule 1, one at a time: of all the points, then the even and the odd
    ones, each in every representation of `reps` (``(label, data, k)``: the data times
    ``Π s/(s + c_i)`` over ``k`` corners); the `given` fit in place of the first fit of
    the plain data. The caller stops when it has two acceptable ones."""
    from .adaptive import adaptive_fit, exact_fit  # layer 3; imported here: a light module

    n = reps[0][1].nfreq
    for part, idx in (("all", None), ("even", np.arange(0, n, 2)), ("odd", np.arange(1, n, 2))):
        for label, data, k in reps:
            name = f"{part} points{label}"
            if idx is None and k == 0 and given is not None:
                yield "given fit", given, data, k
                continue
            sub = data if idx is None else data.select(idx)
            if sub.nfreq < 8:
                continue
            try:
                # exact data: the cheap exact fit (None for any other data)
                quick = exact_fit(sub) if sub.std is None else None
                yield name, (quick or adaptive_fit(sub)).system, data, k
            except (ValueError, np.linalg.LinAlgError):
                continue


def _candidates(values: NDArray, omega_min: float) -> NDArray[np.complex128]:
    """Poles or zeros in the open right half-plane, clear of the axis."""
    values = np.atleast_1d(np.asarray(values, dtype=complex))
    values = values[np.isfinite(values)]
    thresh = np.maximum(1e-3 * np.abs(values), 0.1 * omega_min)
    return values[values.real > thresh]


def _nothing_to_confirm(scored: list[tuple], accept: float, omega_min: float) -> bool:
    """Whether the first acceptable fit shows no right-half-plane pole or zero: then no
    second fit can change the facts (a candidate of any fit counts only when another
    acceptable fit confirms it), and it is not made (a fit of 1000 points is about 0.4 s,
    a third of a default design)."""
    first = next((s for s in scored if s[0] <= accept), None)
    if first is None:
        return False
    model = first[2]
    return not (
        _candidates(ct.poles(model), omega_min).size
        or _candidates(ct.zeros(model), omega_min).size
    )


def _spread(p: complex, others: list[NDArray]) -> float:
    """Distance from `p` to the nearest candidate of the other fits (inf if none)."""
    return min((float(np.min(np.abs(o - p))) for o in others if o.size), default=np.inf)


def _reflect(p: NDArray) -> NDArray:
    return np.where(p.real > 0, -p.real + 1j * p.imag, p)


def _stable_chi(model: ct.LTI, data: FrequencyData, shape: NDArray, group: NDArray) -> float:
    """Rule 3: the best χ of a fit without the unstable poles `group` of `model`.

    Two fits, the better counts: the poles of `model` with `group` reflected into the
    left half-plane and the residues refitted on every point (weights ``1/(|h| s)``, so
    that the residual is :func:`_chi`'s); and :data:`STABLE_RELOCATIONS` vector-fitting
    relocations from all the poles reflected, every unstable pole flipped back into the
    left half-plane after each (a stable model of the same order)."""
    from .vectfit import fit_residues, relocate_poles

    scale = float(data.omega[-1])
    x = 1j * data.omega / scale
    h = data.siso
    wt = 1.0 / (np.maximum(np.abs(h), np.finfo(float).tiny) * shape)
    poles = np.atleast_1d(ct.poles(model)).astype(complex)
    hit = np.array([np.min(np.abs(p - group)) <= 1e-9 * max(1.0, abs(p)) for p in poles])
    best = fit_residues(x, h, wt, np.where(hit, _reflect(poles), poles) / scale)
    current = _reflect(poles / scale)
    for _ in range(STABLE_RELOCATIONS + 1):
        fit = fit_residues(x, h, wt, current)
        if fit.chi < best.chi:
            best = fit
        try:
            current = _reflect(relocate_poles(x, h, wt, current))
        except np.linalg.LinAlgError:
            break
        if not np.all(np.isfinite(current)):
            break
    return float(best.chi)


def _reflected(model: ct.LTI, data: FrequencyData, shape: NDArray, drop: NDArray) -> ct.StateSpace:
    """`model` with the poles `drop` reflected into the left half-plane and the residues
    refitted on every point (weights ``1/(|h| s)``)."""
    from .vectfit import fit_residues

    scale = float(data.omega[-1])
    h = data.siso
    wt = 1.0 / (np.maximum(np.abs(h), np.finfo(float).tiny) * shape)
    poles = np.atleast_1d(ct.poles(model)).astype(complex)
    hit = np.array([np.min(np.abs(p - drop)) <= 1e-9 * max(1.0, abs(p)) for p in poles])
    fit = fit_residues(
        1j * data.omega / scale, h, wt, np.where(hit, _reflect(poles), poles) / scale
    )
    return ct.ss(fit.a * scale, fit.b * scale, fit.c, fit.d)


def _zero_effect(z: complex, omega: NDArray, shape: NDArray) -> float:
    """RMS relative change of the data when the zero `z` is reflected, ``|r − 1|`` with
    ``r = (1 + s/z̄)/(1 − s/z)`` at ``s = jω`` (and its conjugate for a pair)."""
    s = 1j * omega
    r = (1 + s / np.conj(z)) / (1 - s / z)
    if abs(z.imag) > 1e-9 * abs(z):
        r = r * (1 + s / z) / (1 - s / np.conj(z))
    return float(np.sqrt(np.mean((np.abs(r - 1) / shape) ** 2)))


def _pairs(values: NDArray) -> list[NDArray]:
    """Real values and conjugate pairs, each as a group (upper member first)."""
    groups = []
    for v in values:
        if v.imag < -1e-9 * max(1.0, abs(v)):
            continue
        if abs(v.imag) <= 1e-9 * max(1.0, abs(v)):
            groups.append(np.array([complex(v.real)]))
        else:
            groups.append(np.array([v, np.conj(v)]))
    return groups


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


def plant_facts(data: FrequencyData, fit: ct.LTI | None = None) -> PlantFacts:
    """Integrators, zeros at ``s = 0``, validated unstable poles and RHP zeros of the plant.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data (SISO for the poles and zeros; square MIMO data give
        the slopes only).
    fit : control.LTI, optional
        A rational fit of these data already made (e.g. the design's denoising fit),
        used in place of the fit of all the points.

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
    return shared_call(_plant_facts, data, fit)


def _plant_facts(data: FrequencyData, fit: ct.LTI | None) -> PlantFacts:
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
    scored = []
    for name, model, rep, k in _fits(reps, fit):
        try:
            chi = _chi(model, rep, shape)
        except ValueError:
            continue
        if np.isfinite(chi):
            scored.append((chi, name, model, rep, k))
        if sum(s[0] <= accept for s in scored) >= 2 or _nothing_to_confirm(
            scored, accept, float(thin.omega[0])
        ):
            break
    scored.sort(key=lambda t: t[0])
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
    zeros, zero_spread = [], []
    for group in _pairs(_candidates(ct.zeros(model), w_min)):
        z = group[0]
        spread = _spread(z, other_zeros)
        if abs(z) > w_max:
            rejected.append((z, "zero beyond the data band"))
        elif spread > CONFIRM * abs(z):
            rejected.append((z, "zero not found by a second fit on other points"))
        elif _zero_effect(z, thin.omega, shape) <= SIGNIFICANCE * level:
            rejected.append((z, "zero below the noise level of the data"))
        else:
            zeros.extend(group)
            zero_spread.extend([spread] * group.size)
    reason = (
        f"the fit of the {name} (order {model.nstates}, RMS relative error {chi:.2g}), "
        f"checked against {len(good) - 1} other acceptable fit(s)"
    )
    return PlantFacts(
        **base, unstable_poles=np.array(poles, dtype=complex),
        rhp_zeros=np.array(zeros, dtype=complex), pole_spread=np.array(pole_spread),
        zero_spread=np.array(zero_spread), rejected=rejected, determined=True,
        reason=reason, fit=_with_origin(model, k_origin, corner), fit_error=chi,
        noise_level=sigma,
    )  # fmt: skip


def _corners(k: int, corner: float) -> NDArray:
    """Distinct corners ``c_i = ω_c 3^{−i}`` (a multiple pole is a hard fit)."""
    return corner * 3.0 ** -np.arange(abs(k))


def _corner_factor(s: NDArray, k: int, corner: float) -> NDArray:
    """``Π s/(s + c_i)`` over ``|k|`` corners, inverted for ``k < 0``."""
    f = np.ones_like(s)
    for c in _corners(k, corner):
        f = f * s / (s + c)
    return f if k > 0 else 1.0 / f


def _with_origin(model: ct.LTI, k: int, corner: float) -> ct.StateSpace:
    """The fit of ``P Π s/(s + c_i)`` back to one of ``P``: the factor cancelled the
    plant's ``k`` integrators and put poles at the corners ``−c_i``, so its poles nearest
    them are removed and ``k`` exact integrators put in (for ``k < 0``, the zeros nearest
    the corners removed and exact zeros at ``s = 0`` put in), the gain kept at
    ``s = j c_0``. Falls back to the product with ``Π (s + c_i)/s`` when the fit has no
    pole (zero) within 10 % of a corner."""
    sys = ct.ss(model)
    if k == 0:
        return sys
    corners = _corners(k, corner)
    num, den = np.poly(-corners), np.r_[1.0, np.zeros(abs(k))]
    product = sys * ct.ss(ct.tf(num, den) if k > 0 else ct.tf(den, num))
    zeros = list(np.atleast_1d(ct.zeros(sys)).astype(complex))
    poles = list(np.atleast_1d(ct.poles(sys)).astype(complex))
    at_corner = poles if k > 0 else zeros
    for c in corners:
        if not at_corner:
            return product
        j = int(np.argmin(np.abs(np.array(at_corner) + c)))
        if abs(at_corner[j] + c) > 0.1 * c:
            return product
        at_corner.pop(j)
    (poles if k > 0 else zeros).extend([0.0] * abs(k))
    zeros = [z for z in zeros if abs(z) < 1e4 * corner]  # beyond: numerically at infinity
    s0 = 1j * corners[0]
    shape = np.prod([s0 - z for z in zeros]) / np.prod([s0 - p for p in poles])
    gain = complex(np.asarray(product(s0))) / shape
    if abs(gain.imag) > 1e-6 * abs(gain):
        return product
    num = float(gain.real) * np.real(np.poly(zeros)) if zeros else np.array([gain.real])
    return ct.ss(*conditioned_realization(ct.tf(num, np.real(np.poly(poles)))))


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
