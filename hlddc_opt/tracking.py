"""The hybrid loop's continuous step-tracking error, predicted from plant data alone.

The identity
------------
The held input of ``u_k`` is ``U(s) = H0(s) U_d(e^{sT})``, ``H0(s) = (1 − e^{−sT})/s``,
and the sampled unit step is ``z/(z − 1)``; since ``H0(s) e^{sT}/(e^{sT} − 1) = 1/s``,
with ``T_u = K/(1 + K P_d⁻)`` the loop's output is ``Y(s) = P(s) T_u(e^{sT})/s`` and

    E(jω) = [P(jω) T_u(e^{jωT}) − M(jω)] / (jω),    ISE = (1/π) ∫₀^∞ |E(jω)|² dω,

intersample behaviour included (Parseval: valid for a stable loop whose error
vanishes, i.e. integral action in ``K`` or the plant, and ``M(0) = 1``).

The biproper plant (``P∞ = P(j∞) ≠ 0``: the flexible transmission)
-------------------------------------------------------------------
With ``P(s) = C(sI − A)⁻¹B + P∞``, ``y(t) = C x(t) + P∞ u(t)`` jumps by
``P∞(u_k − u_{k−1})`` at each ``kT``. The sampler reads ``y_k = y(kT⁻) = C x(kT) +
P∞ u_{k−1}`` (:mod:`hlddc_opt.sampling`), so ``K`` sees ``P_d⁻(z) = C(zI − A_d)⁻¹B_d
+ P∞ z⁻¹ = P_d(z) − P∞(1 − z⁻¹)`` and ``U_d = T_u z/(z − 1)`` with ``T_u = K/(1 + K
P_d⁻)``. The hold identity does not depend on where the sampler reads: ``Y(s) =
P(s) H0(s) U_d(e^{sT})`` still, hence the same ``E(jω)``. What changes:

* ``T_u`` must use ``P_d⁻`` (the ``u_{k−1}`` term), not the ZOH ``P_d`` (whose
  ``P∞ u_k`` would close an algebraic loop): on the flexible transmission at
  T = 0.02 ``P_d`` in its place moves the ISE by −5 to −10 % (order-8 designs). ``P_d⁻`` is
  the aliasing sum ``Σ_k (P(jω_k) − P∞) R(jω_k) + P∞ z⁻¹`` of the same data
  (:func:`hlddc_opt.sampled_plant`).
* The jumps make ``|E|² ~ P∞² |T_u|²/ω²`` decay only like ``1/ω²`` (``1/ω^{2+2d}``
  for relative degree ``d``): the alias sums of ``A_b`` converge like ``1/k`` (their
  remainder is summed in closed form, Hurwitz zeta), and the part of the ISE
  beyond the data band (``tail``) is ``O(1/ω_max)``, from the fitted asymptote
  ``P∞ + Σ c_i (s + a)^{−(d+i)}`` (:class:`hlddc_opt.HighFrequencyAsymptote`).

Folding onto one Nyquist band
-----------------------------
``T_u(e^{jωT})`` has period ``ω_s = 2π/T``. On the mid-point grid ``ν_b = (b − ½)Δω``,
``Δω = π/(T n_b)``, every frequency in ``(0, ∞)`` is ``kω_s + ν_b`` (``T_u = T_u,b``)
or ``kω_s − ν_b`` (``conj T_u,b``), so

    ISE ≈ (Δω/π) Σ_b [A_b |T_u,b|² − 2 Re(B_b T_u,b) + C_b],

sums over the aliases of ``ν_b``: ``A_b = Σ |P|²/ω²``, ``B_b = Σ P conj(M)/ω²``
(conjugated on the mirrored points), ``C_b = Σ |M|²/ω²``. The folded integrand is
smooth, even about 0 and ``π/T``, ``ω_s``-periodic: the mid-point rule converges
exponentially in ``n_b`` (rate: the slowest poles of the loop and of M). So
``ISE = Σ_b W_b |T_u,b − τ_b|² + ISE_0``, ``W_b = Δω A_b/π``, ``τ_b = conj(B_b)/A_b``,
``ISE_0 = (Δω/π) Σ (C_b − |B_b|²/A_b) >= 0`` the pointwise (non-causal) lower bound.

The plant values: the data at data frequencies (measure on :func:`tracking_grid`),
else the spline of :mod:`hlddc_opt.aliasing`; beyond the data the asymptote that
:func:`hlddc_opt.sampled_plant` uses for ``P_d⁻`` (the same values enter ``A_b``,
``B_b`` and ``P_d⁻``; a ``P_d⁻`` not matching the data swamps the estimate at low
frequency); below the data ``s^{−ℓ}(p_0 + p_1 s + p_2 s²)`` (``ℓ`` plant
integrators) fitted on ``[ω_min, 2ω_min]``. M, a model, is exact everywhere.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import control as ct
import numpy as np

from ._json import jsonable
from ._models import (
    check_discrete_model,
)
from .data import FrequencyData, as_frequency_data
from .exceptions import MIMONotImplementedError, TrackingAccuracyWarning
from .loop import LoopCheck

__all__ = [
    "FamilyTracking",
    "TrackingAccuracyWarning",
    "TrackingObjective",
    "TrackingPrediction",
    "tracking_grid",
    "tracking_ise",
]

from .tracking_objective import (  # noqa: F401 (re-exported)
    FAR_PERIODS,
    MAX_BASE,
    MIN_BASE,
    REACH_CUT,
    WARN_COVERAGE,
    TrackingObjective,
    _check_inputs,
    _default_base,
    _objective,
    tracking_grid,
)


@dataclass(frozen=True, eq=False)
class TrackingPrediction:
    """Result of :func:`tracking_ise`: the predicted step-tracking ISE and its accuracy.

    Attributes
    ----------
    ise : float
        Predicted ``∫₀^∞ (y − y_M)² dt`` of the hybrid loop for a unit step; ``inf``
        when the loop is unstable or has no integral action (:func:`tracking_ise`).
    accuracy : float
        Estimated relative error of `ise`: the sum of `errors` over `ise` (NaN when
        `ise` is infinite).
    tail, low_frequency : float
        Parts of `ise` beyond the data band (fitted asymptote) and from base cells
        below the lowest data frequency (extrapolated).
    coverage, n_base : float, int
        Highest data frequency over the Nyquist frequency; base points used.
    stable, integrator : bool
        The loop check's verdict (None: not certified, the ISE is then computed but
        conditional on a stable loop); integral action in the loop (a controller pole at
        ``z = 1`` or a plant integrator).
    loop : LoopCheck
        The discrete Nyquist check on the same data.
    errors : dict
        Absolute error estimates: ``quadrature`` (``n_b`` against ``n_b/2``),
        ``interpolation`` (spline on every other data point, /15), ``aliasing`` (the
        error estimate of ``P_d⁻``, to first order), ``reach`` (data cut to
        ``top/1.5``), ``low_frequency`` (extrapolation below the data).
    lower_bound : float
        The pointwise (non-causal) lower bound over all ``T_u``.
    reasons : list of str
        Why `ise` is infinite; the extrapolations made.
    """

    ise: float
    accuracy: float
    tail: float
    low_frequency: float
    coverage: float
    n_base: int
    stable: bool | None
    integrator: bool
    loop: LoopCheck = field(repr=False)
    errors: dict = field(default_factory=dict)
    lower_bound: float = 0.0
    reasons: list = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """The prediction as plain data (infinities and NaN as ``None``)."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "loop"}
        out["modulus_margin"] = self.loop.modulus_margin
        out["loop_approximate"] = self.loop.approximate
        return jsonable(out)


@dataclass(frozen=True, eq=False)
class FamilyTracking:
    """The predicted tracking ISE of one controller on several plants, and the worst case.

    :func:`tracking_ise` returns it for a sequence of data sets (one per plant, as
    :func:`hlddc_opt.design` takes them). It is a sequence of the plants'
    :class:`TrackingPrediction` (``len``, indexing, iteration), and its figures are the
    worst case: with one plant they equal that plant's.

    Attributes
    ----------
    predictions : tuple of TrackingPrediction
        One per data set, in order.
    ise : float
        The largest predicted ISE (``inf`` when a loop is unstable or lacks integral
        action).
    mean_ise : float
        The mean over the plants.
    accuracy : float
        The estimated relative error of the worst plant's ISE.
    stable : bool or None
        False when a loop check finds a loop unstable, else None when one cannot
        decide, else True.
    worst : int
        Index of the plant with the largest ISE.
    """

    predictions: tuple[TrackingPrediction, ...] = field(repr=False)
    ise: float
    mean_ise: float
    accuracy: float
    stable: bool | None
    worst: int

    @classmethod
    def of(cls, predictions: Sequence[TrackingPrediction]) -> FamilyTracking:
        """The worst case of `predictions` (one per plant).

        Parameters
        ----------
        predictions : sequence of TrackingPrediction
            Non-empty.

        Returns
        -------
        FamilyTracking
        """
        preds = tuple(predictions)
        if not preds:
            raise ValueError("`predictions` must hold at least one TrackingPrediction.")
        ise = [p.ise for p in preds]
        worst = int(np.argmax(ise))
        verdicts = [p.stable for p in preds]
        stable = False if False in verdicts else (None if None in verdicts else True)
        return cls(
            predictions=preds,
            ise=float(ise[worst]),
            mean_ise=float(np.mean(ise)),
            accuracy=float(preds[worst].accuracy),
            stable=stable,
            worst=worst,
        )

    def __len__(self) -> int:
        return len(self.predictions)

    def __getitem__(self, i: int) -> TrackingPrediction:
        return self.predictions[i]

    def __iter__(self) -> Iterator[TrackingPrediction]:
        return iter(self.predictions)

    def to_dict(self) -> dict[str, Any]:
        """The worst case and each plant's prediction as plain data."""
        out = {k: getattr(self, k) for k in ("ise", "mean_ise", "accuracy", "stable", "worst")}
        out["plants"] = [p.to_dict() for p in self.predictions]
        return jsonable(out)


def _warn(message: str) -> None:
    warnings.warn(message, TrackingAccuracyWarning, stacklevel=3)


def _thinned(data: FrequencyData) -> FrequencyData:
    """Every other data point, the first and the last kept."""
    return data.select(np.unique(np.r_[np.r_[0 : data.nfreq : 2], data.nfreq - 1]))


def _variant(data: FrequencyData, reference: ct.LTI, obj: TrackingObjective, n: int):
    return TrackingObjective.from_data(data, reference, obj.sampling_time, n_base=n, loop=False)


def _reach_error(data, reference, controller, obj: TrackingObjective, value: float) -> float:
    """Change of the ISE when the data stop at ``top/REACH_CUT`` (not below Nyquist)."""
    above = data.omega[data.omega >= np.pi / obj.sampling_time * (1 - 1e-9)]
    cut = max(data.omega[-1] / REACH_CUT, float(above[0]))
    if cut >= data.omega[-1] or np.sum(data.omega <= cut) < 4:  # no shorter band: the tail
        return abs(obj.parts(obj.response(controller))["tail"])
    short = _variant(data.band(high=cut * (1 + 1e-12)), reference, obj, obj.n_base)
    return abs(short.value(controller) - value)


def _converged(data, reference, controller, obj: TrackingObjective, adaptive: bool, rtol: float):
    """The objective, its ISE and the change from ``n_b/2`` points, doubling ``n_b``
    while the change exceeds `rtol` when `adaptive`."""
    value = obj.value(controller)
    change = abs(value - _variant(data, reference, obj, max(1, obj.n_base // 2)).value(controller))
    while adaptive and change > rtol * abs(value) and obj.n_base < MAX_BASE:
        previous = value
        finer = _variant(data, reference, obj, 2 * obj.n_base)
        obj = replace(finer, loop_plant=obj.loop_plant, loop_reasons=obj.loop_reasons)
        value = obj.value(controller)
        change = abs(value - previous)
    return obj, value, change


def _errors(data, reference, controller, obj: TrackingObjective, value: float, quad: float):
    """The absolute error estimates of :class:`TrackingPrediction`."""
    interp, tu = 0.0, obj.response(controller)
    if obj.aliasing.interpolated:  # spline error ~ h⁴: (coarse − fine)/15
        coarse = _variant(_thinned(data), reference, obj, obj.n_base)
        interp = abs(coarse.value(controller) - value) / 15.0
    # first order in the aliasing report's error estimate δP_d⁻: δT_u = −T_u² δP_d⁻
    dpd = obj.aliasing.relative_error * np.abs(obj.plant * tu**2)
    alias = 2.0 * obj.delta_omega / np.pi * np.sum(np.abs(obj.a * tu.conj() - obj.b) * dpd)
    return {
        "quadrature": quad,
        "interpolation": interp,
        "aliasing": float(alias),
        "reach": _reach_error(data, reference, controller, obj, value),
        "low_frequency": obj.parts(tu)["low_frequency_error"],
    }


def tracking_ise(
    data: FrequencyData | Sequence[FrequencyData],
    reference: ct.LTI,
    controller: ct.LTI,
    *,
    n_base: int | None = None,
    rtol: float = 1e-3,
    integrator_tol: float = 1e-6,
) -> TrackingPrediction | FamilyTracking:
    """Predict the step-tracking ISE of the hybrid loop from plant data alone.

    ``ISE = (1/π)∫₀^∞ |P(jω) T_u(e^{jωT}) − M(jω)|²/ω² dω``, folded onto one Nyquist
    band (module docs), ``T_u = K/(1 + K P_d⁻)`` with ``P_d⁻`` the aliasing sum of the
    same data. No plant model is used; the result carries its accuracy.

    Parameters
    ----------
    data : FrequencyData, control.FrequencyResponseData or sequence of them
        Continuous SISO plant data reaching the Nyquist frequency ``π/T``; below
        ``3π/T`` a warning is issued (worst error over five designs on the note's
        examples, dense data: 1.8 % at 3π/T, 0.8 % at 5π/T, 2e-4 at 10π/T, 6 % at
        π/T). ``data.unstable_poles`` (declared, else 0) enters the loop check. Or one
        data set per plant of a family: each predicted, :class:`FamilyTracking`.
    reference : control.TransferFunction or control.StateSpace
        Continuous SISO reference model M (stable, ``M(0) = 1``). The reference
        signal is a unit step: its spectrum is the ``1/(jω)`` of ``E``.
    controller : control.TransferFunction or control.StateSpace
        Discrete SISO controller; its dt is the sampling period T.
    n_base : int, optional
        Base points per Nyquist band. Default: from the slowest decay rates of the
        reference and of the plant's resonances, doubled until the ISE changes by
        less than `rtol` from half as many points (at most 4096).
    rtol : float, optional
        Quadrature tolerance of the default `n_base` (relative).
    integrator_tol : float, optional
        A controller pole within this distance of ``z = 1`` is an integrator.

    Returns
    -------
    TrackingPrediction or FamilyTracking
        For a sequence of data sets, a :class:`FamilyTracking` (each plant's prediction
        and the worst case). ``ise = inf`` (not an exception) when the loop check finds
        the loop unstable or the loop has no integral action: the ISE of an unstable
        loop, or of a step response with a steady-state error, is infinite, and ``inf``
        ranks such a controller last in a comparison instead of stopping it. A near-integrator
        (the note's DC-motor Tustin controller, pole at 1.00039) is no integrator.

    Raises
    ------
    ValueError
        Data stopping below the Nyquist frequency; ``M(0) ≠ 1``; an empty sequence (a
        bad data set of a sequence is named ``data[i]``).

    Warns
    -----
    TrackingAccuracyWarning
        Data reaching less than ``3π/T``; the default grid not converged.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> from hlddc_opt.tracking import tracking_ise
    >>> ex = ho.examples.dc_motor()
    >>> pred = tracking_ise(ex.measured_data(), ex.reference, ex.hlddc_note)
    >>> round(pred.ise, 4), bool(pred.accuracy < 1e-3)
    (0.0516, True)
    >>> ev = ho.evaluate(ex.plant, ex.reference, ex.hlddc_note, t_final=100)
    >>> bool(abs(pred.ise / ev.ise - 1) < 1e-3)
    True

    Several plants (a data set each): each prediction and the worst case.

    >>> other = ex.measured_data().with_response(0.8 * ex.measured_data().siso)
    >>> fam = tracking_ise([ex.measured_data(), other], ex.reference, ex.hlddc_note)
    >>> [round(p.ise, 4) for p in fam], fam.worst, round(fam.ise, 4)
    ([0.0516, 0.007], 0, 0.0516)
    """
    if isinstance(data, Sequence) and not isinstance(data, str):
        if len(data) == 0:
            raise ValueError("`data` must be plant data or a non-empty sequence of them.")
        many = [as_frequency_data(d, f"data[{i}]", continuous=True) for i, d in enumerate(data)]
        kw = {"n_base": n_base, "rtol": rtol, "integrator_tol": integrator_tol}
        return FamilyTracking.of([tracking_ise(d, reference, controller, **kw) for d in many])
    check_discrete_model(controller, "controller")
    if controller.ninputs != 1 or controller.noutputs != 1:
        raise MIMONotImplementedError("tracking_ise() handles SISO controllers only.")
    data, t = _check_inputs(data, reference, controller.dt)
    if isinstance(rtol, bool) or not isinstance(rtol, float | int) or not rtol > 0:
        raise ValueError(f"`rtol` must be a positive number, got {rtol!r}.")
    obj = TrackingObjective.from_data(data, reference, t, n_base=n_base)
    chk = obj.loop_check(controller)
    poles = np.atleast_1d(ct.poles(controller))
    integ = obj.plant_integrators > 0 or bool(np.any(np.abs(poles - 1.0) <= integrator_tol))
    reasons = list(obj.reasons)
    if chk.stable is not True:
        reasons.append(f"the loop check finds the loop {chk.verdict} (winding {chk.winding})")
    if not integ:
        reasons.append(
            f"no integral action (no controller pole within {integrator_tol:g} of z = 1, "
            "no plant integrator): a step leaves a steady-state error"
        )
    if obj.coverage < WARN_COVERAGE * (1 - 1e-9):
        _warn(
            f"the data reach {obj.coverage:.3g} times the Nyquist frequency (< "
            f"{WARN_COVERAGE:g}): the alias terms beyond are extrapolated and the "
            "prediction may be off by a few percent."
        )
    common = {"coverage": obj.coverage, "stable": chk.stable, "integrator": integ, "loop": chk}
    common.update(lower_bound=obj.lower_bound, reasons=reasons, n_base=obj.n_base)
    if chk.stable is False or not integ:
        return TrackingPrediction(math.inf, math.nan, math.nan, math.nan, **common)
    obj, value, quad = _converged(data, reference, controller, obj, n_base is None, rtol)
    if n_base is None and quad > rtol * value:
        _warn(
            f"the tracking ISE changes by {quad / value:.2g} (relative) between "
            f"{obj.n_base // 2} and {obj.n_base} base points: a slowly decaying loop mode?"
        )
    errors = _errors(data, reference, controller, obj, value, quad)
    parts = obj.parts(obj.response(controller))
    acc = float(sum(errors.values()) / value) if value > 0 else math.nan
    common["n_base"] = obj.n_base
    tail, low = parts["tail"], parts["low_frequency"]
    return TrackingPrediction(value, acc, tail, low, errors=errors, **common)
