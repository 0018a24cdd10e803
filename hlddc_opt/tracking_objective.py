"""The tracking objective of the refinement: the loop's step-tracking ISE as a
quadratic form in ``T_u`` on one folded Nyquist band (the identity and the folding are
in :mod:`hlddc_opt.tracking`, which predicts the ISE of a designed loop with it)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from typing import Any

import control as ct
import numpy as np
import scipy.special as sps
from numpy.typing import ArrayLike, NDArray
from scipy.signal import find_peaks, peak_widths

from ._alias_far import FAR_RTOL, NEAR, from_nodes
from ._json import jsonable
from ._memo import shared_call
from ._models import (
    check_positive_int,
    check_same_dt,
    discrete_response,
    evaluate_model,
)
from .aliasing import AliasingReport, HighFrequencyAsymptote, _ChannelValues, _sampled
from .data import FrequencyData, as_frequency_data, check_sampling_time
from .exceptions import AliasingWarning, MIMONotImplementedError
from .ideal import check_reference
from .loop import LoopCheck, loop_plant, nyquist_check
from .plant import plant_integrators

__all__ = ["TrackingObjective", "tracking_grid"]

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
    ``k = 0`` terms (keys la, lb, lc), for base points `nu` and ``ω_s`` = `ws`.

    The terms ``k <= NEAR`` and those whose band ``kω_s ± ν`` straddles `top` (where the
    spline meets the asymptote) at every base point; the others, smooth in ``ν``, from
    Chebyshev nodes when there are many base points and the interpolation's estimate is
    below :data:`~hlddc_opt._alias_far.FAR_RTOL` of every sum (:mod:`hlddc_opt._alias_far`),
    else at every base point too."""
    k_far = int(np.ceil(top / ws)) + 1 + FAR_PERIODS
    d = 0 if asym.feedthrough != 0 else max(1, asym.relative_degree)
    r = _relative_degree(reference)
    powers = {"a": 2 + 2 * d, "b": 2 + d + r, "c": 2 + 2 * r}
    out = {k: np.zeros(nu.size, dtype=complex) for k in ("a", "b", "c", "ta", "tb", "tc")}
    args = (values, asym, reference, ws, top)
    for sign in (1, -1):
        ks = np.arange(0 if sign == 1 else 1, k_far + 1)
        straddles = (ks * ws + sign * nu[0] <= top) != (ks * ws + sign * nu[-1] <= top)
        far = (ks > NEAR) & ~straddles & (ks < k_far)
        sums, last = _fold_terms(*args, nu, ks[~far], sign)
        rest = _far_fold(args, nu, ks[far], sign, sums) if far.any() else {}
        for key in ("a", "b", "c"):
            f_last, w_last = last[key], ks[-1] * ws + sign * nu
            # Σ_{k > k_far} c (kω_s ± ν)^{-q} = c ω_s^{-q} ζ(q, k_far + 1 ± ν/ω_s)
            q = powers[key]
            rem = f_last * (w_last / ws) ** q * sps.zeta(q, k_far + 1 + sign * nu / ws)
            out[key] += sums[key] + rest.get(key, 0.0) + rem
            out["t" + key] += sums["t" + key] + rest.get("t" + key, 0.0) + rem
            if sign == 1:
                out["l" + key] = sums["l" + key]
    return out


def _fold_terms(
    values: _ChannelValues, asym, reference, ws: float, top: float, nu: NDArray, ks, sign
) -> tuple[dict, dict]:
    """The sums over the terms `ks` (one `sign`) at the base points `nu`, their parts
    beyond `top` (keys t*), the ``k = 0`` terms (keys l*, when ``0`` is in `ks`) and the
    terms of the last of `ks` (for the zeta remainder)."""
    w = sign * nu[:, None] + ks[None, :] * ws
    inside = w <= top
    p = np.empty(w.shape, dtype=complex)
    p[inside] = values(w[inside], errors=False)[0]  # the values only
    p[~inside] = asym(1j * w[~inside])
    m = evaluate_model(reference, 1j * w.ravel())[0, 0].reshape(w.shape)
    fb = p * np.conj(m) / w**2
    terms = {"a": np.abs(p / w) ** 2, "b": fb if sign == 1 else np.conj(fb)}
    terms["c"] = np.abs(m / w) ** 2
    sums, last = {}, {}
    for key, f in terms.items():
        sums[key] = f.sum(axis=1)
        sums["t" + key] = np.where(inside, 0.0, f).sum(axis=1)
        if ks.size and ks[0] == 0:
            sums["l" + key] = f[:, 0]
        last[key] = f[:, -1]
    return sums, last


def _far_fold(args: tuple, nu: NDArray, ks: NDArray, sign: int, near: dict) -> dict:
    """The sums of :func:`_fold_terms` over the smooth terms `ks`, interpolated from
    Chebyshev nodes of the base band when that meets its estimate (relative to the
    near terms' sums `near`, which dominate every total), else at every base point.

    Tried whenever a node set has fewer points than the base (:func:`from_nodes` skips
    the others): a failed try costs at most one and a half times the sum at every base
    point (with 64, the DC motor's, 33 nodes then 64 points), and these sums run over
    every alias term up to the data's top, about 1450 on the DC motor, where the 33
    nodes took a fifth off its default design (measured: 0.36 s to 0.29 s, the ISE the
    same to every printed digit)."""
    found = from_nodes(
        lambda x: _fold_terms(*args, x, ks, sign)[0],
        nu,
        lambda key, fine: FAR_RTOL * (np.abs(near[key[-1]]) + np.abs(fine)),
    )
    return found[0] if found is not None else _fold_terms(*args, nu, ks, sign)[0]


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
        noise: float = 0.0,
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
        noise : float, optional
            Relative noise level of the data (:func:`hlddc_opt.sampled_plant`): the
            alias sums stop at a fraction of it.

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
        obj = shared_call(_objective, data, reference, t, n, noise)  # once per input in a sweep
        if loop:
            lp, lreasons = loop_plant(data, t, noise=noise)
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


def _objective(
    data: FrequencyData, reference, t: float, n: int | None, noise: float = 0.0
) -> TrackingObjective:
    """:meth:`TrackingObjective.from_data` without the loop plant (checked inputs)."""
    n = _default_base(data, reference, t) if n is None else n
    nu, dw = _base_grid(t, n)
    ext, low, low_rel = _low_extension(data, nu)
    reasons = []
    if low.any():
        reasons.append(f"{int(low.sum())} base points below the data: a low-order extrapolation")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", AliasingWarning)
        # at most every alias term inside the data ("auto" floors (top − π/T)/ω_s
        # without a tolerance: data to exactly 5π/T got 1 term, not 2), fewer when the
        # sum has converged (rtol 1e-9)
        k = max(1, math.floor((data.omega[-1] * t / np.pi - 1) / 2 * (1 + 1e-9)))
        pd, rep = _sampled(ext, t, "auto", nu, None, 1e-9, max_terms=k, noise=noise)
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
