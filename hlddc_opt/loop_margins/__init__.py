"""Stability margins of the sampled-data loop, from plant data or a plant model.

The loop is the toolbox's sampled-data loop (:mod:`hlddc_opt.sampling`): the
controller ``K(z)`` (dt = T) in negative feedback with the discrete plant ``P_d⁻``
seen through the hold and the sampler (``y(kT⁻)``), ``L(z) = K(z) P_d⁻(z)`` on the
unit circle ``z = e^{jωT}``, ``0 < ω < π/T``. ``P_d⁻`` comes from

* continuous plant data, by the aliasing sum (:func:`hlddc_opt.loop_plant`);
* a continuous python-control model, by the exact ZOH discretisation
  (:func:`hlddc_opt.discretize`);
* discrete data or a discrete model (``P_d⁻`` itself), used as they are.

Definitions (SISO)
------------------
* **Gain margins** are factors on the loop gain. The Nyquist curve crosses the
  negative real axis at ``−1/g`` (phase crossovers, the ends ``ω = 0`` and
  ``ω = π/T`` included, where ``L`` is real); ``gain_margin`` is the smallest such
  ``g > 1`` and ``lower_gain_margin`` the largest ``g < 1`` (a crossing left of −1).
  For a stable loop, ``k L`` is stable for every ``lower < k < upper``: the Nyquist
  count changes only where ``−1/k`` meets the curve. python-control's
  ``stability_margins`` returns the one of the two closer to 1 in ``|log g|``.
* **Phase margin** ``180° + ∠L`` at each gain crossover ``|L| = 1`` (in
  ``[−180°, 180°)``); ``phase_margin`` is the smallest in modulus.
* **Modulus margin** ``min_ω |1 + L|`` (the inverse of the peak sensitivity).
* **Disk margin**, balanced (skew 0; Seiler, Packard and Gahinet, "An introduction
  to disk margins", IEEE Control Systems 2020): the loop stays stable for every
  multiplicative perturbation ``f = (1 + δ/2)/(1 − δ/2)`` with ``|δ| < α``;
  ``α = 1/max_ω |S − 1/2| = 1/‖(S − T)/2‖∞``. It implies the gain range
  ``[(1 − α/2)/(1 + α/2), (1 + α/2)/(1 − α/2)]`` and the phase range
  ``±2 arctan(α/2)``, both at once.
* **Delay margin**: the largest extra continuous input delay ``τ`` (s) on the
  plant for which the loop stays stable for every delay in ``[0, τ)``. A delay on
  the continuous plant changes every alias term of the sampled plant,

      P_d,τ⁻(e^{jωT}) = Σ_k (P(jω_k) − P∞) e^{−jω_kτ} R(jω_k) + P∞ z^{−(⌊τ/T⌋+1)},

  (``ω_k = ω + 2πk/T``, ``R`` the holder, the feedthrough under the ``y(kT⁻)``
  convention), so ``τ_max`` equals the phase-margin formula ``min_c φ_c/ω_c`` only
  for a band-limited plant. It is computed as the smallest ``τ`` at which the
  data-based Nyquist count of the delayed loop changes: an adaptive scan in ``τ``
  (steps bounded by ``|1 + L_τ|`` over its rate of change, so that no crossing of
  −1 is stepped over), bisection on the count, then a root solve of
  ``1 + L_τ(ω) = 0`` in ``(ω, τ)`` on the exact delayed sum. For continuous data the
  delayed sum is :func:`hlddc_opt.sampled_plant`'s control-variate sum with the
  delay in every term and in the asymptote's exact (modified z-transform)
  discretisation; for a model it is :func:`hlddc_opt.discretize` with
  ``input_delay``. Discrete data know nothing between the samples: their delay
  margin is the phase-margin formula (exact for whole-sample delays), flagged
  approximate. For a biproper plant the feedthrough path gains a sample at each
  ``τ = dT``; the count can change there without ``1 + L`` passing through 0, and
  ``τ_max`` is then that multiple of ``T`` (frequency NaN).

Square MIMO loops
-----------------
Everything is at the plant input, where the actuator perturbations and the delays
act: ``L_i = K P_d⁻`` (m × m). ``modulus_margin`` is ``min σ_min(I + L_i)``;
``disk_margin`` is the balanced **multiloop** input disk margin (independent
complex perturbations ``f_j`` in each input channel, the standard definition):
``α = 1/max_ω μ_Δ((T_i − S_i)/2)``, ``Δ`` diagonal complex, ``μ`` from its D-scaled
upper bound, which equals ``μ`` for two channels (the optimal scaling has a closed
form) and for three (Packard and Doyle 1993; minimised numerically, so a lower
bound on ``α`` if the minimisation stops short) and is a lower bound on ``α`` for
more. ``full_disk_margin`` is the unstructured ``1/max_ω σ̄((T_i − S_i)/2)``
(coupled perturbations, ``≤ disk_margin``). The delay margin is that of one
common delay on every input. ``loop_at_a_time`` holds the SISO margins of each
input channel broken with the others closed,
``l_j = L_jj − L_jr (I + L_rr)⁻¹ L_rj``, with the delay margin of a delay in
that channel alone. Gain and phase margins of the whole MIMO loop are not
defined (NaN).

Crossovers are located between grid points and refined by a root solve
(``brentq``) on the data's interpolant: for continuous data the aliasing sum
evaluated anywhere in the band (the plant data interpolated at the alias
frequencies as :func:`hlddc_opt.sampled_plant` does), for discrete data a spline
of ``log|P|`` and the unwrapped phase, for a model the model itself.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._json import jsonable
from .._models import check_discrete_model, check_positive_int, discrete_response
from ..data import FrequencyData
from ..exceptions import UnstableLoopWarning
from ._crossings import _disk_ranges, _siso
from ._delay import _DelayedLoop, _delays, loop_spectral_radius
from ._multiloop import _input_loop, _loop_at_a_time, _mimo, mu_upper_bound
from ._sources import _DataSource, _DiscreteSource, _Source, _source

__all__ = ["Margins", "loop_spectral_radius", "margins", "mu_upper_bound"]


# =========================================================================== result
@dataclass(frozen=True, eq=False)
class Margins:
    """Stability margins of a sampled-data loop (:func:`margins`).

    Frequencies are in rad/s, phases in degrees, delays in seconds. A margin that
    does not exist is ``inf`` (no crossing: unbounded) or NaN (not defined, e.g.
    the gain margins of a MIMO loop), with NaN frequencies; ``to_dict`` writes both
    as JSON ``null``.

    Attributes
    ----------
    stable : bool
        The nominal loop is stable (data-based Nyquist count,
        :func:`hlddc_opt.nyquist_check`). The margins are guarantees only then; for
        an unstable loop the crossover values are reported as they are and the
        disk and delay margins are 0.
    gain_margin : float
        Upper gain margin (factor > 1; ``inf`` when no crossing of the negative
        real axis lies in ``(−1, 0)``).
    gain_margin_frequency : float
        Its phase-crossover frequency.
    lower_gain_margin : float
        Lower gain margin (factor < 1; 0 when no crossing lies left of −1).
    lower_gain_margin_frequency : float
        Its phase-crossover frequency.
    phase_margin : float
        The phase margin of smallest modulus (deg); ``inf`` without gain crossover.
    phase_margin_frequency : float
        Its gain-crossover frequency.
    modulus_margin : float
        ``min |1 + L|`` (MIMO: ``min σ_min(I + L_i)``).
    modulus_margin_frequency : float
        Where it is reached.
    disk_margin : float
        Balanced disk margin ``α`` (MIMO: multiloop, at the plant input).
    disk_margin_frequency : float
        Where it is reached.
    disk_gain_range : tuple of float
        ``((1 − α/2)/(1 + α/2), (1 + α/2)/(1 − α/2))``, the loop-gain factors it
        guarantees (in every channel at once for MIMO); ``inf`` above for α ≥ 2.
    disk_phase_margin : float
        ``2 arctan(α/2)`` (deg), the phase it guarantees.
    full_disk_margin : float
        MIMO: the unstructured input disk margin ``1/max σ̄((T_i − S_i)/2)``; SISO:
        equal to `disk_margin`.
    delay_margin : float
        Largest extra input delay keeping the loop stable (s): every delay in
        ``[0, delay_margin)`` is stable. A lower bound when the scan stopped at
        `delay_search_limit` stable (see `reasons`).
    delay_margin_frequency : float
        Where ``1 + L_τ`` reaches 0 at ``τ = delay_margin`` (NaN for a loss of
        stability at a feedthrough jump, or none found).
    delay_margin_estimate : float
        The phase-margin formula ``min_c φ_c/ω_c`` over the gain crossovers
        (``φ_c`` the phase margin wrapped to ``[0°, 360°)``, in rad): exact only for
        a band-limited plant.
    delay_search_limit : float
        The largest delay the scan examined (s); ``inf`` when no scan was needed
        (discrete data), 0 for an unstable loop, NaN with ``delay=False``.
    phase_crossovers : tuple of (float, float)
        Every crossing of the negative real axis: ``(ω, g)``, ``L(e^{jωT}) = −1/g``.
    gain_crossovers : tuple of (float, float)
        Every gain crossover: ``(ω, phase margin in deg)``.
    loop_at_a_time : tuple of Margins
        MIMO: the margins of each input channel broken with the others closed
        (``channel`` set); empty for SISO.
    channel : int or None
        The input channel of a loop-at-a-time entry; None for the whole loop.
    sampling_time : float
        T (s).
    source : str
        ``"continuous data"``, ``"continuous model"``, ``"discrete data"`` or
        ``"discrete model"``.
    approximate : bool
        Some figure rests on an assumption listed in `reasons`.
    reasons : list of str
        Why (data not covering the band, extrapolated alias terms, discrete data
        for the delay margin, a delay scan that found no instability).
    omega : ndarray, shape (n,)
        The frequency grid (rad/s).
    loop : ndarray, shape (n,) or (m, m, n)
        ``L = K P_d⁻`` on the grid (MIMO: at the plant input, ``K P_d⁻``; for a
        loop-at-a-time entry its ``l_j``).
    plant_response : ndarray, shape (p, m, n)
        ``P_d⁻(e^{jωT})`` on the grid.
    controller_response : ndarray, shape (m, p, n)
        ``K(e^{jωT})`` on the grid.
    """

    stable: bool
    gain_margin: float
    gain_margin_frequency: float
    lower_gain_margin: float
    lower_gain_margin_frequency: float
    phase_margin: float
    phase_margin_frequency: float
    modulus_margin: float
    modulus_margin_frequency: float
    disk_margin: float
    disk_margin_frequency: float
    disk_gain_range: tuple[float, float]
    disk_phase_margin: float
    full_disk_margin: float
    delay_margin: float
    delay_margin_frequency: float
    delay_margin_estimate: float
    delay_search_limit: float
    phase_crossovers: tuple = ()
    gain_crossovers: tuple = ()
    loop_at_a_time: tuple = ()
    channel: int | None = None
    sampling_time: float = math.nan
    source: str = ""
    approximate: bool = False
    reasons: list = field(default_factory=list)
    omega: NDArray = field(repr=False, default=None)
    loop: NDArray = field(repr=False, default=None)
    plant_response: NDArray = field(repr=False, default=None)
    controller_response: NDArray = field(repr=False, default=None)

    _SCALARS = (
        "stable", "gain_margin", "gain_margin_frequency", "lower_gain_margin",
        "lower_gain_margin_frequency", "phase_margin", "phase_margin_frequency",
        "modulus_margin", "modulus_margin_frequency", "disk_margin", "disk_margin_frequency",
        "disk_gain_range", "disk_phase_margin", "full_disk_margin", "delay_margin",
        "delay_margin_frequency", "delay_margin_estimate", "delay_search_limit",
        "channel", "sampling_time", "source", "approximate", "reasons",
    )  # fmt: skip

    @property
    def sensitivity_peak(self) -> float:
        """``1/modulus_margin``, the peak of ``|S|`` (MIMO: of ``σ̄(S_i)``)."""
        return 1.0 / self.modulus_margin if self.modulus_margin > 0 else math.inf

    def to_dict(self) -> dict:
        """The margins as plain JSON data (``inf`` and NaN as None; no grid arrays).

        Returns
        -------
        dict
        """
        out = {name: getattr(self, name) for name in self._SCALARS}
        out["phase_crossovers"] = [{"omega": w, "gain": g} for w, g in self.phase_crossovers]
        out["gain_crossovers"] = [
            {"omega": w, "phase_margin": pm} for w, pm in self.gain_crossovers
        ]
        out["loop_at_a_time"] = [m.to_dict() for m in self.loop_at_a_time]
        return jsonable(out)

    def __str__(self) -> str:
        def f(x: float, unit: str = "", fmt: str = ".4g") -> str:
            if x is None or (isinstance(x, float) and math.isnan(x)):
                return "-"
            return f"{x:{fmt}}{unit}"

        def at(w: float) -> str:
            return "" if math.isnan(w) else f" at {w:.4g} rad/s"

        who = "loop" if self.channel is None else f"input channel {self.channel}"
        head = f"Margins of the sampled-data {who} (T = {self.sampling_time:g} s, {self.source})"
        head += ": " + ("stable" if self.stable else "UNSTABLE")
        lines = [head]
        if not math.isnan(self.gain_margin):
            gm_db = 20 * math.log10(self.gain_margin) if self.gain_margin > 0 else -math.inf
            lines.append(
                f"  gain margin      {f(self.gain_margin)} ({gm_db:.3g} dB)"
                f"{at(self.gain_margin_frequency)}"
            )
            lines.append(
                f"  lower gain       {f(self.lower_gain_margin)}"
                f"{at(self.lower_gain_margin_frequency)}"
            )
            lines.append(
                f"  phase margin     {f(self.phase_margin, ' deg', '.4g')}"
                f"{at(self.phase_margin_frequency)}"
            )
        lines.append(
            f"  modulus margin   {f(self.modulus_margin)} (peak |S| {f(self.sensitivity_peak)})"
            f"{at(self.modulus_margin_frequency)}"
        )
        lo, hi = self.disk_gain_range
        lines.append(
            f"  disk margin      {f(self.disk_margin)}{at(self.disk_margin_frequency)}: gain "
            f"[{f(lo)}, {f(hi)}], phase ±{f(self.disk_phase_margin, ' deg')}"
        )
        if self.channel is None and self.loop_at_a_time:
            lines.append(f"  full-block disk  {f(self.full_disk_margin)}")
        lines.append(
            f"  delay margin     {f(self.delay_margin, ' s')}{at(self.delay_margin_frequency)}"
            f" (phase-margin formula {f(self.delay_margin_estimate, ' s')})"
        )
        for sub in self.loop_at_a_time:
            lines += ["  " + line for line in str(sub).splitlines()]
        if self.approximate and self.channel is None:
            lines.append("  approximate: " + "; ".join(self.reasons))
        return "\n".join(lines)


# ============================================================================= main
def margins(
    data: FrequencyData | ct.FrequencyResponseData | ct.LTI,
    controller: ct.LTI,
    *,
    n: int = 2000,
    aliasing: int | str = "auto",
    rtol: float = 1e-8,
    feedthrough: ArrayLike | None = None,
    delay: bool = True,
    max_delay: float | None = None,
) -> Margins:
    """Gain, phase, modulus, disk and delay margins of the sampled-data loop.

    See the module notes for the definitions and how each is computed.

    Parameters
    ----------
    data : FrequencyData, control.FrequencyResponseData or control.LTI
        The plant: continuous data (``P_d⁻`` by the aliasing sum, which needs data
        well beyond the Nyquist frequency), a continuous python-control model
        (exact ZOH discretisation), or discrete data or a discrete model (``P_d⁻``
        itself, dt = the controller's). SISO or square p × p. Continuous data's
        ``unstable_poles`` and integrators enter the Nyquist count.
    controller : control.TransferFunction or control.StateSpace
        Discrete controller, dt = T, SISO or p × p.
    n : int, optional
        Size of the frequency grid over ``(0, π/T)`` (:func:`hlddc_opt.loop_plant`;
        discrete data use their own grid).
    aliasing : int or "auto", optional
        Alias terms of the sum (continuous data; :func:`hlddc_opt.sampled_plant`).
    rtol : float, optional
        Truncation tolerance of ``aliasing="auto"``.
    feedthrough : float or array_like, optional
        Known plant feedthrough ``P∞`` (continuous data).
    delay : bool, optional
        Compute the delay margin (the costly part); False leaves it NaN.
    max_delay : float, optional
        Largest delay to scan (s); default ``max(3 τ_est + 4T, 20T)`` with ``τ_est``
        the phase-margin formula (``100 T`` without gain crossover).

    Returns
    -------
    Margins

    Raises
    ------
    TypeError
        `data` or `controller` of the wrong type.
    ValueError
        A controller of the wrong shape, discrete data or model with another
        sampling period, a non-square MIMO plant, bad options.

    Warns
    -----
    UnstableLoopWarning
        The nominal loop is unstable: the crossover values are reported, the disk
        and delay margins are 0.

    Examples
    --------
    The note's DC motor with its printed HLDDC controller, from measured data:

    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> mg = ho.margins(ex.measured_data(), ex.hlddc_note)
    >>> bool(mg.stable), round(mg.phase_margin, 2), round(mg.modulus_margin, 4)
    (True, 70.04, 0.7797)
    >>> round(mg.gain_margin, 3), round(mg.gain_margin_frequency, 3)  # at Nyquist, π/T
    (7.493, 3.491)

    The delay margin is 2 % above the phase-margin formula: the aliasing terms
    matter at T = 0.9 s.

    >>> round(mg.delay_margin, 4), round(mg.delay_margin_estimate, 4)
    (2.5521, 2.5039)

    From the model instead of data (the exact ZOH discretisation):

    >>> m2 = ho.margins(ex.plant, ex.hlddc_note)
    >>> round(m2.phase_margin, 2), round(m2.delay_margin, 4)
    (70.04, 2.5521)
    """
    t, n, max_delay = _check_options(controller, n, rtol, delay, max_delay)
    src = _source(data, t, n, aliasing, rtol, feedthrough)
    p, m = src.shape
    if p != m:
        raise ValueError(
            f"margins() needs a SISO or square plant (as many inputs as outputs); "
            f"`data` is {p}x{m}."
        )
    if (controller.noutputs, controller.ninputs) != (m, p):
        raise ValueError(
            f"`controller` must be {m}x{p} for a {p}x{m} plant, got "
            f"{controller.noutputs}x{controller.ninputs}."
        )
    w = src.omega
    pd = src.nominal()
    kr = discrete_response(controller, w)
    # the nominal count, on the polygon refined where it passes close to −1
    nominal = _DelayedLoop(src, controller, np.ones(m))
    chk = nominal.check(nominal.curve(0.0), reasons=list(src.reasons))
    reasons = list(chk.reasons)
    common = {
        "stable": chk.stable,
        "sampling_time": t,
        "source": src.kind,
        "omega": w,
        "plant_response": pd,
        "controller_response": kr,
    }
    if not chk.stable:
        warnings.warn(
            f"the nominal loop is not stable (winding {chk.winding}); its crossover values are "
            "reported, the disk and delay margins are 0.",
            UnstableLoopWarning,
            stacklevel=2,
        )
    lp = _Loop(src, controller, reasons)
    delays = {"stable": chk.stable, "delay": delay, "max_delay": max_delay}
    if (p, m) == (1, 1):
        res, dly, loop, sub = _siso_loop(lp, pd, kr, delays)
    else:
        res, dly, loop, sub = _mimo_loop(lp, pd, kr, delays, common)
    reasons += [r for r in src.reasons if r not in reasons]  # a thinned delay scan
    out = _result(res, dly, common | {"loop": loop, "loop_at_a_time": sub}, reasons, chk.stable)
    return out


def _check_options(
    controller: ct.LTI, n: int, rtol: float, delay: bool, max_delay: float | None
) -> tuple[float, int, float | None]:
    """``(T, n, max_delay)`` of :func:`margins`, checked."""
    check_discrete_model(controller, "controller")
    t = float(controller.dt)
    n = check_positive_int(n, "n", minimum=16)
    if isinstance(rtol, bool) or not isinstance(rtol, int | float) or not 0 < rtol < 1:
        raise ValueError(f"`rtol` must be a number in (0, 1), got {rtol!r}.")
    if not isinstance(delay, bool | np.bool_):
        raise TypeError(f"`delay` must be True or False, got {delay!r}.")
    if max_delay is not None:
        try:
            max_delay = float(max_delay)
        except (TypeError, ValueError):
            raise TypeError(
                f"`max_delay` must be a positive number (s), got {max_delay!r}."
            ) from None
        if not np.isfinite(max_delay) or max_delay <= 0:
            raise ValueError(f"`max_delay` must be positive and finite (s), got {max_delay!r}.")
    return t, n, max_delay


class _Loop:
    """What the margins of the nominal loop read besides its grid values: the loop
    anywhere in the band, the top of the band, the loop's value at ω = 0."""

    def __init__(self, src: _Source, controller: ct.LTI, reasons: list[str]) -> None:
        self.src, self.controller, self.reasons = src, controller, reasons
        self.T = src.T
        nyq = np.pi / self.T
        self.top = nyq if src.omega[-1] >= nyq * (1 - 1e-5) else None
        poles_k = np.atleast_1d(ct.poles(controller))
        self.finite_at_one = src.integrators == 0 and not np.any(np.abs(poles_k - 1.0) <= 1e-6)

    def k(self, x: NDArray) -> NDArray:
        """The controller's response at the frequencies `x`."""
        return discrete_response(self.controller, x)

    def at_zero(self, lfun: Callable, lg: NDArray) -> complex | None:
        """``L(1)`` for the crossing at ω = 0, when the loop is finite there."""
        src, w = self.src, self.src.omega
        if not self.finite_at_one:
            return None
        if not isinstance(src, _DataSource | _DiscreteSource) or src.kind == "discrete model":
            return complex(lfun(np.array([0.0]))[0])
        if abs(lg[0].imag) <= 0.05 * abs(lg[0]):
            return complex(lg[0].real)
        if lg[0].real < 0:
            self.reasons.append(
                f"the loop's real-axis crossing at ω = 0 is not resolved by the data (lowest "
                f"frequency {w[0]:.3g} rad/s): a phase crossover there may be missed"
            )
        return None

    def siso(self, lg: NDArray, lfun: Callable) -> dict:
        """The SISO margins of the loop `lg` on the grid (`lfun` anywhere)."""
        res = _siso(self.src.omega, lg, lfun, self.T, self.top, self.at_zero(lfun, lg))
        res["full_disk_margin"] = res["disk_margin"]
        return res


def _siso_loop(lp: _Loop, pd: NDArray, kr: NDArray, delays: dict) -> tuple:
    """``(margins, delay margin, loop, ())`` of a SISO loop."""
    lg = pd[0, 0] * kr[0, 0]

    def lfun(x: NDArray) -> NDArray:
        return lp.src.at(x)[0, 0] * lp.k(x)[0, 0]

    res = lp.siso(lg, lfun)
    dly = _delays(lp.src, lp.controller, np.ones(1), res, **delays)
    return res, dly, lg, ()


def _mimo_loop(lp: _Loop, pd: NDArray, kr: NDArray, delays: dict, common: dict) -> tuple:
    """``(margins, delay margin, loop, loop-at-a-time Margins)`` of a square MIMO loop."""
    src, m = lp.src, pd.shape[1]
    li = _input_loop(kr, pd)
    res = _mimo(src.omega, li, lambda x: _input_loop(lp.k(x), src.at(x)))
    res.update(
        gain_margin=math.nan, gain_margin_frequency=math.nan, lower_gain_margin=math.nan,
        lower_gain_margin_frequency=math.nan, phase_margin=math.nan,
        phase_margin_frequency=math.nan,
    )  # fmt: skip
    subs = []
    estimates = []
    for j in range(m):
        lj = _loop_at_a_time(li, j)

        def ljfun(x: NDArray, j: int = j) -> NDArray:
            return _loop_at_a_time(_input_loop(lp.k(x), src.at(x)), j)

        rj = lp.siso(lj, ljfun)
        mask = np.zeros(m)
        mask[j] = 1.0
        dj = _delays(src, lp.controller, mask, rj, **delays)
        estimates.append(rj["delay_margin_estimate"])
        subs.append(_result(rj, dj, common | {"channel": j, "loop": lj}, [], delays["stable"]))
    res["delay_margin_estimate"] = min(estimates)
    res["phase_crossovers"], res["gain_crossovers"] = (), ()
    dly = _delays(src, lp.controller, np.ones(m), res, **delays)
    return res, dly, li, tuple(subs)


def _result(res: dict, dly: dict, common: dict, reasons: list, stable: bool) -> Margins:
    disk = res["disk_margin"] if stable else 0.0
    full = res["full_disk_margin"] if stable else 0.0
    rng, ph = _disk_ranges(disk)
    reasons = [*reasons, *dly["reasons"]]
    fields = {
        k: (float(v) if isinstance(v, float | np.floating) else v)
        for k, v in res.items()
        if k in Margins.__dataclass_fields__
    }
    fields.update(
        disk_margin=float(disk),
        full_disk_margin=float(full),
        disk_gain_range=rng,
        disk_phase_margin=ph,
        delay_margin=float(dly["delay_margin"]),
        delay_margin_frequency=float(dly["delay_margin_frequency"]),
        delay_search_limit=float(dly["delay_search_limit"]),
        approximate=bool(reasons),
        reasons=reasons,
    )
    return Margins(**(fields | common))
