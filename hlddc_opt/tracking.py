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
import scipy.special as sps
from numpy.typing import ArrayLike, NDArray
from scipy.signal import find_peaks, peak_widths

from ._json import jsonable
from ._memo import shared_call
from ._models import (
    check_discrete_model,
    check_positive_int,
    check_same_dt,
    discrete_response,
    evaluate_model,
)
from .aliasing import AliasingReport, HighFrequencyAsymptote, _ChannelValues, sampled_plant
from .data import FrequencyData, as_frequency_data, check_sampling_time
from .exceptions import AliasingWarning, MIMONotImplementedError, TrackingAccuracyWarning
from .ideal import check_reference
from .loop import LoopCheck, loop_plant, nyquist_check
from .plant import plant_integrators

__all__ = [
    "FamilyTracking",
    "TrackingAccuracyWarning",
    "TrackingObjective",
    "TrackingPrediction",
    "tracking_grid",
    "tracking_ise",
]

#: Warning coverage (top/Nyquist); alias periods summed with the asymptote beyond the data;
#: bounds of the automatic base grid; the data cut (top/REACH_CUT) estimating reach errors.
WARN_COVERAGE, FAR_PERIODS, MIN_BASE, MAX_BASE, REACH_CUT = 3.0, 32, 64, 4096, 1.5


def _base_grid(sampling_time: float, n_base: int) -> tuple[NDArray, float]:
    """Mid-point base frequencies ``ν_b = (b − ½)Δω`` in ``(0, π/T)`` and ``Δω``."""
    return (np.arange(n_base) + 0.5) * (dw := np.pi / sampling_time / n_base), dw


def tracking_grid(sampling_time: float, n_base: int, top: float) -> NDArray[np.float64]:
    """Frequencies to measure for a tracking prediction that interpolates nothing.

    Parameters
    ----------
    sampling_time : float
        Sampling period T (s).
    n_base : int
        Base points per Nyquist band (the `n_base` of :func:`tracking_ise`).
    top : float
        Highest frequency to measure (rad/s), at least ``π/T`` (better ``>= 3π/T``).

    Returns
    -------
    ndarray
        The aliases ``kω_s ± ν_b`` up to `top`, sorted: `n_base` points per Nyquist
        band, from ``ν_1 = π/(2T n_base)``.

    Examples
    --------
    >>> import numpy as np
    >>> from hlddc_opt.tracking import tracking_grid
    >>> np.round(tracking_grid(1.0, 2, 2 * np.pi) / np.pi, 3)
    array([0.25, 0.75, 1.25, 1.75])
    """
    t = check_sampling_time(sampling_time)
    n = check_positive_int(n_base, "n_base")
    if not np.isfinite(top) or top < np.pi / t:
        raise ValueError(f"`top` must be at least the Nyquist frequency {np.pi / t:.6g} rad/s.")
    nu, _ = _base_grid(t, n)
    ks = np.arange(int(np.ceil(top * t / (2 * np.pi))) + 1) * 2 * np.pi / t
    grid = np.concatenate([(ks[:, None] + nu).ravel(), (ks[1:, None] - nu).ravel()])
    return np.sort(grid[grid <= top * (1 + 1e-12)])


def _check_inputs(data: Any, reference: Any, sampling_time: Any) -> tuple[FrequencyData, float]:
    """Validated SISO data reaching Nyquist, the reference (``M(0) = 1``) and T."""
    data = as_frequency_data(data, "data", continuous=True)
    if not data.issiso:
        raise MIMONotImplementedError("the tracking ISE handles SISO plants only.")
    t = check_sampling_time(sampling_time)
    check_reference(reference, 1)
    dc = complex(evaluate_model(reference, [0.0])[0, 0, 0])
    if not abs(dc - 1.0) <= 1e-6:
        raise ValueError(
            f"`reference` must have unit static gain M(0) = 1 (got {dc.real:.6g}): with "
            "M(0) ≠ 1 the step-tracking error does not vanish and its ISE is infinite."
        )
    nyq = np.pi / t
    if data.omega[-1] < nyq * (1 - 1e-9):
        raise ValueError(
            f"`data` stop at {data.omega[-1]:.6g} rad/s, below the Nyquist frequency π/T = "
            f"{nyq:.6g} rad/s: the tracking ISE needs the plant beyond it (at least "
            f"{WARN_COVERAGE:g}π/T for about 1 % accuracy; measure on tracking_grid(...))."
        )
    if data.nfreq < 4:
        raise ValueError(f"`data` must have at least 4 frequencies, got {data.nfreq}.")
    return data, t


def _slowest_rate(data: FrequencyData, reference: ct.LTI) -> float:
    """Smallest decay rate (rad/s) the folded integrand must resolve: the reference's
    slowest pole and the half-power half-width of the resonance peaks of the data."""
    poles = np.atleast_1d(ct.poles(reference))
    rate = float(np.min(np.abs(poles.real))) if poles.size else np.inf
    logmag = np.log(np.maximum(np.abs(data.siso), np.finfo(float).tiny))
    half_power = 0.5 * np.log(2.0)
    peaks, props = find_peaks(logmag, prominence=half_power)
    idx = np.arange(data.nfreq)
    for i, prom in zip(peaks, props["prominences"], strict=True):
        _, _, left, right = peak_widths(logmag, [i], rel_height=half_power / prom)
        width = np.interp(right[0], idx, data.omega) - np.interp(left[0], idx, data.omega)
        if width > 0:
            rate = min(rate, 0.5 * float(width))
    return rate


def _default_base(data: FrequencyData, reference: ct.LTI, sampling_time: float) -> int:
    """``n_b`` with ``Δω`` half the slowest rate (mid-point error ~ e^{−4π}), clipped."""
    rate = _slowest_rate(data, reference)
    if not np.isfinite(rate) or rate <= 0:
        return MIN_BASE
    return int(min(max(math.ceil(2.0 * np.pi / sampling_time / rate), MIN_BASE), MAX_BASE))


def _low_fit(data: FrequencyData, ell: int, degree: int) -> NDArray:
    """Real coefficients (ascending) of ``s^ℓ P(s) ≈ Σ p_i s^i`` on ``[ω_min, 2ω_min]``."""
    w = data.omega
    sel = (w <= 2.0 * w[0]) | (np.arange(w.size) < degree + 2)
    s = 1j * w[sel]
    h = data.siso[sel] * s**ell
    basis = s[:, None] ** np.arange(degree + 1)[None, :] / h[:, None]  # relative error
    a = np.vstack([basis.real, basis.imag])
    scale = np.linalg.norm(a, axis=0)
    rhs = np.concatenate([np.ones(s.size), np.zeros(s.size)])
    return np.linalg.lstsq(a / scale, rhs, rcond=None)[0] / scale


def _low_extension(data: FrequencyData, nu: NDArray) -> tuple[FrequencyData, NDArray, NDArray]:
    """The data extended to the base points below ``ω_min`` (degree-2 fit), the mask of
    those points, and the relative change of their values with a degree-1 fit."""
    low = nu < data.omega[0] * (1 - 1e-9)
    rel = np.zeros(nu.size)
    if not low.any():
        return data, low, rel
    ell = plant_integrators(data)
    s = 1j * nu[low]
    vals = np.polyval(_low_fit(data, ell, 2)[::-1], s) / s**ell
    alt = np.polyval(_low_fit(data, ell, 1)[::-1], s) / s**ell
    rel[low] = np.abs(alt - vals) / np.maximum(np.abs(vals), np.finfo(float).tiny)
    return FrequencyData(np.r_[nu[low], data.omega], np.r_[vals, data.siso]), low, rel


def _relative_degree(model: ct.LTI) -> int:
    """High-frequency roll-off of a SISO model (from two far frequencies, robust for SS)."""
    poles = np.atleast_1d(ct.poles(model))
    w1 = 1e4 * max(1.0, float(np.max(np.abs(poles))) if poles.size else 1.0)
    m1, m2 = np.abs(evaluate_model(model, [1j * w1, 2j * w1])[0, 0])
    return 0 if m1 == 0 else max(0, round(math.log2(m1 / max(m2, np.finfo(float).tiny))))


def _fold(values: _ChannelValues, asym, reference, nu: NDArray, ws: float, top: float) -> dict:
    """``A_b``, ``B_b``, ``C_b`` (keys a, b, c) from the spline `values` up to `top` and
    the asymptote `asym` beyond, their parts beyond `top` (keys ta, tb, tc) and their
    ``k = 0`` terms (keys la, lb, lc), for base points `nu` and ``ω_s`` = `ws`."""
    k_far = int(np.ceil(top / ws)) + 1 + FAR_PERIODS
    d = 0 if asym.feedthrough != 0 else max(1, asym.relative_degree)
    r = _relative_degree(reference)
    powers = {"a": 2 + 2 * d, "b": 2 + d + r, "c": 2 + 2 * r}
    out = {k: np.zeros(nu.size, dtype=complex) for k in ("a", "b", "c", "ta", "tb", "tc")}
    for sign in (1, -1):
        w = sign * nu[:, None] + np.arange(0 if sign == 1 else 1, k_far + 1) * ws
        inside = w <= top
        p = np.empty(w.shape, dtype=complex)
        p[inside] = values(w[inside], errors=False)[0]  # the values only
        p[~inside] = asym(1j * w[~inside])
        m = evaluate_model(reference, 1j * w.ravel())[0, 0].reshape(w.shape)
        fb = p * np.conj(m) / w**2
        terms = {"a": np.abs(p / w) ** 2, "b": fb if sign == 1 else np.conj(fb)}
        terms["c"] = np.abs(m / w) ** 2
        for key, f in terms.items():
            q = powers[key]
            # Σ_{k > k_far} c (kω_s ± ν)^{-q} = c ω_s^{-q} ζ(q, k_far + 1 ± ν/ω_s)
            rem = f[:, -1] * (w[:, -1] / ws) ** q * sps.zeta(q, k_far + 1 + sign * nu / ws)
            out[key] += f.sum(axis=1) + rem
            out["t" + key] += np.where(inside, 0.0, f).sum(axis=1) + rem
            if sign == 1:
                out["l" + key] = f[:, 0]
    return out


def _quadratic(form: tuple, tu: NDArray) -> NDArray:
    """``A|T_u|² − 2Re(B T_u) + C`` per base point."""
    return form[0] * (tu.real**2 + tu.imag**2) - 2.0 * (form[1] * tu).real + form[2]


@dataclass(frozen=True, eq=False)
class TrackingObjective:
    """The step-tracking ISE of the hybrid loop as a quadratic form in ``T_u``.

    Built once by :meth:`from_data`; then ``ise(T_u) = (Δω/π) Σ_b [A_b |T_u,b|² − 2
    Re(B_b T_u,b) + C_b] = Σ_b weight_b |T_u,b − target_b|² + lower_bound``, O(n_b).

    Attributes
    ----------
    sampling_time, n_base, delta_omega : float, int, float
        T (s); the number ``n_b`` of base points; ``Δω = π/(T n_b)`` (rad/s).
    omega, plant : ndarray, shape (n_b,)
        Base frequencies ``ν_b = (b − ½)Δω`` (rad/s); ``P_d⁻(e^{jν_bT})`` there.
    a, b, c : ndarray, shape (n_b,)
        ``A_b`` (real, > 0), ``B_b`` (complex), ``C_b`` (real).
    tail, low_terms : tuple of ndarray
        The parts of ``(A_b, B_b, C_b)`` beyond the data band (asymptote) and their
        ``k = 0`` terms (the ones using the extrapolation at the `low` points).
    low, low_uncertainty : ndarray, shape (n_b,)
        Base points below the lowest data frequency; relative uncertainty of the
        plant values extrapolated there.
    coverage : float
        Highest data frequency over the Nyquist frequency.
    data_band : tuple of float
        Lowest and highest data frequency (rad/s).
    plant_integrators, unstable_poles : int
        Plant poles at ``s = 0`` (data's slope); in the right half-plane (declared).
    asymptote : HighFrequencyAsymptote
        The plant model beyond the data.
    aliasing : AliasingReport
        How `plant` was obtained.
    loop_plant : FrequencyData or None
        ``P_d⁻`` on :func:`hlddc_opt.loop_plant`'s grid (None with ``loop=False``).
    loop_reasons, reasons : list of str
        Why a check on `loop_plant` is approximate; the extrapolations made.
    """

    sampling_time: float
    n_base: int
    omega: NDArray = field(repr=False)
    delta_omega: float
    plant: NDArray = field(repr=False)
    a: NDArray = field(repr=False)
    b: NDArray = field(repr=False)
    c: NDArray = field(repr=False)
    tail: tuple = field(repr=False)
    low: NDArray = field(repr=False)
    low_terms: tuple = field(repr=False)
    low_uncertainty: NDArray = field(repr=False)
    coverage: float
    data_band: tuple[float, float]
    plant_integrators: int
    unstable_poles: int
    asymptote: HighFrequencyAsymptote = field(repr=False)
    aliasing: AliasingReport = field(repr=False)
    loop_plant: FrequencyData | None = field(repr=False, default=None)
    loop_reasons: list = field(repr=False, default_factory=list)
    reasons: list = field(repr=False, default_factory=list)

    @classmethod
    def from_data(
        cls,
        data: FrequencyData,
        reference: ct.LTI,
        sampling_time: float,
        *,
        n_base: int | None = None,
        loop: bool = True,
    ) -> TrackingObjective:
        """Precompute the folded quadratic form from plant data.

        Parameters
        ----------
        data : FrequencyData or control.FrequencyResponseData
            Continuous SISO plant data reaching at least the Nyquist frequency
            (well beyond it for accuracy: see :func:`tracking_ise`).
        reference : control.TransferFunction or control.StateSpace
            Continuous SISO reference model M, stable, ``M(0) = 1``.
        sampling_time : float
            Sampling period T (s).
        n_base : int, optional
            Number of base points ``n_b``. Default: ``Δω`` half the slowest decay
            rate to resolve (the reference's slowest pole, the half-power
            half-width of the plant's resonance peaks in the data), within 64–4096.
        loop : bool, optional
            Also compute the dense discrete plant for :meth:`loop_check`.

        Returns
        -------
        TrackingObjective

        Raises
        ------
        ValueError
            Data stopping below the Nyquist frequency; a reference with ``M(0) ≠ 1``.

        Examples
        --------
        >>> import hlddc_opt as ho
        >>> from hlddc_opt.tracking import TrackingObjective
        >>> ex = ho.examples.dc_motor()
        >>> obj = TrackingObjective.from_data(ex.measured_data(), ex.reference, 0.9)
        >>> round(obj.value(ex.hlddc_note), 4), round(obj.lower_bound, 5)
        (0.0516, 0.00105)
        """
        data, t = _check_inputs(data, reference, sampling_time)
        n = check_positive_int(n_base, "n_base", none=True)
        obj = shared_call(_objective, data, reference, t, n)  # once per input in a sweep
        if loop:
            lp, lreasons = loop_plant(data, t)
            obj = replace(obj, loop_plant=lp, loop_reasons=lreasons)
        return obj

    @property
    def weight(self) -> NDArray[np.float64]:
        """``W_b = Δω A_b/π``, the weight of ``|T_u,b − τ_b|²``, shape (n_b,)."""
        return self.delta_omega * self.a / np.pi

    @property
    def target(self) -> NDArray[np.complex128]:
        """``τ_b = conj(B_b)/A_b``, the pointwise optimal ``T_u``, shape (n_b,)."""
        return np.conj(self.b) / self.a

    @property
    def lower_bound(self) -> float:
        """``(Δω/π) Σ (C_b − |B_b|²/A_b)``: no ``T_u``, causal or not, does better."""
        return float(self.delta_omega / np.pi * np.sum(self.c - np.abs(self.b) ** 2 / self.a))

    def ise(self, tu: ArrayLike) -> float:
        """The ISE (float) for `tu`, ``T_u = K/(1 + K P_d⁻)`` at :attr:`omega`, shape
        (n_b,); no stability check; O(n_b)."""
        terms = _quadratic((self.a, self.b, self.c), np.asarray(tu))
        return float(self.delta_omega / np.pi * np.sum(terms))

    def response(self, controller: ct.LTI) -> NDArray[np.complex128]:
        """``T_u = K/(1 + K P_d⁻)`` at the base points, shape (n_b,), of a discrete SISO
        `controller` (dt = T)."""
        check_same_dt(controller, self.sampling_time, "controller")
        k = discrete_response(controller, self.omega)[0, 0]
        return k / (1.0 + k * self.plant)

    def value(self, controller: ct.LTI) -> float:
        """``ise(response(controller))``: no stability or integrator check."""
        return self.ise(self.response(controller))

    def parts(self, tu: ArrayLike) -> dict[str, float]:
        """For `tu` (``T_u`` at the base points): the ``ise``, its ``tail`` beyond the
        data band, its ``low_frequency`` part from the extrapolated cells and the
        latter's ``low_frequency_error`` (twice the relative uncertainty of the
        extrapolated values times their cells' terms), all absolute."""
        tu = np.asarray(tu)
        low = np.where(self.low, _quadratic(self.low_terms, tu), 0.0)
        scale = self.delta_omega / np.pi
        return {
            "ise": self.ise(tu),
            "tail": float(scale * np.sum(_quadratic(self.tail, tu))),
            "low_frequency": float(scale * np.sum(low)),
            "low_frequency_error": float(scale * np.sum(2.0 * self.low_uncertainty * low)),
        }

    def loop_check(self, controller: ct.LTI) -> LoopCheck:
        """:class:`LoopCheck` of a discrete SISO `controller` (dt = T): the Nyquist
        criterion on :attr:`loop_plant`, declared unstable plant poles and the plant's
        integrators counted."""
        if self.loop_plant is None:
            raise ValueError("this objective was built with loop=False: no loop plant.")
        check_same_dt(controller, self.sampling_time, "controller")
        return nyquist_check(
            self.loop_plant,
            controller,
            reasons=self.loop_reasons,
            plant_unstable=self.unstable_poles,
            plant_integrators=self.plant_integrators,
        )

    def to_dict(self) -> dict[str, Any]:
        """Scalar facts and the arrays of the form as plain data."""
        keys = ("sampling_time", "n_base", "delta_omega", "coverage", "data_band")
        keys += ("lower_bound", "plant_integrators", "unstable_poles", "reasons")
        keys += ("omega", "plant", "a", "b", "c")
        return jsonable({k: getattr(self, k) for k in keys})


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


def _objective(data: FrequencyData, reference, t: float, n: int | None) -> TrackingObjective:
    """:meth:`TrackingObjective.from_data` without the loop plant (checked inputs)."""
    n = _default_base(data, reference, t) if n is None else n
    nu, dw = _base_grid(t, n)
    ext, low, low_rel = _low_extension(data, nu)
    reasons = []
    if low.any():
        reasons.append(f"{int(low.sum())} base points below the data: a low-order extrapolation")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", AliasingWarning)
        # every alias term inside the data ("auto" floors (top − π/T)/ω_s without a
        # tolerance: data to exactly 5π/T got 1 term, not 2)
        k = max(1, math.floor((data.omega[-1] * t / np.pi - 1) / 2 * (1 + 1e-9)))
        pd, rep = sampled_plant(ext, t, k, omega=nu, full_output=True)
    if caught or rep.extrapolated:
        reasons.append(f"alias terms beyond {data.omega[-1]:.4g} rad/s: the fitted asymptote")
    asym = rep.asymptote[0]
    top = data.omega[-1] * (1 + 1e-9)
    f = _fold(_ChannelValues(ext.omega, ext.siso), asym, reference, nu, 2 * np.pi / t, top)
    return TrackingObjective(
        sampling_time=t,
        n_base=n,
        omega=nu,
        delta_omega=dw,
        plant=pd.siso.copy(),
        a=f["a"].real,
        b=f["b"],
        c=f["c"].real,
        tail=(f["ta"].real, f["tb"], f["tc"].real),
        low=low,
        low_terms=(f["la"].real, f["lb"], f["lc"].real),
        low_uncertainty=low_rel,
        coverage=float(data.omega[-1] * t / np.pi),
        data_band=(float(data.omega[0]), float(data.omega[-1])),
        plant_integrators=plant_integrators(data),
        unstable_poles=data.unstable_poles or 0,
        asymptote=asym,
        aliasing=rep,
        reasons=reasons,
    )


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
