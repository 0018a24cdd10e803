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
import scipy.linalg as spla
import scipy.optimize as spo
from numpy.typing import ArrayLike, NDArray

from ._json import jsonable
from ._models import check_discrete_model, check_positive_int, discrete_response, ss_matrices
from .aliasing import _ChannelValues, check_feedthrough, sampled_plant
from .data import FrequencyData, as_frequency_data
from .exceptions import AliasingWarning, UnstableLoopWarning
from .ideal import plant_integrators
from .loop import loop_grid, loop_plant, nyquist_check
from .realization import conditioned_realization, state_space_response
from .sampling import _discrete_minus, check_input_delay, split_delay, zoh_matrices

__all__ = ["Margins", "loop_spectral_radius", "margins", "mu_upper_bound"]

#: most stored alias terms (frequencies × terms × channels) of the delayed sum
#: (16 bytes each: 160 MB); beyond, the scan runs on a thinned grid
MAX_TERMS_STORED = 10_000_000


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


# ========================================================================== sources
class _Source:
    """The discrete plant ``P_d,τ⁻`` on the grid and anywhere in the band.

    Attributes: ``kind``, ``T``, ``omega`` (grid), ``shape`` (p, m), ``unstable``,
    ``integrators``, ``reasons``, ``exact_delay`` (the delayed plant is known),
    ``feedthrough`` (a biproper channel).
    """

    kind = ""
    exact_delay = True
    feedthrough = False

    def nominal(self) -> NDArray:
        return self.delayed(np.zeros(self.shape[1]))

    def delayed(self, tau: NDArray) -> NDArray:  # (p, m, n)
        raise NotImplementedError

    def at(self, w: NDArray, tau: NDArray | None = None) -> NDArray:  # (p, m, len(w))
        raise NotImplementedError


def _count_poles(eig: NDArray, discrete: bool) -> tuple[int, int]:
    """(unstable, at s = 0 / z = 1) of the eigenvalues `eig`."""
    if eig.size == 0:
        return 0, 0
    scale = max(1.0, float(np.max(np.abs(eig))))
    tol = 1e-9 * scale
    if discrete:
        at_one = np.abs(eig - 1.0) <= tol
        return int(np.sum((np.abs(eig) > 1 + tol) & ~at_one)), int(np.sum(at_one))
    at_zero = np.abs(eig) <= tol
    return int(np.sum((eig.real > tol) & ~at_zero)), int(np.sum(at_zero))


class _DelayedModel:
    """``P_d,τ⁻`` of a continuous ``(A, B, C, D)`` on ``z = e^{jωT}`` from the plant's own
    states: column j is ``z^{−d_j} [C (zI − Φ)⁻¹ (Γ_b + Γ_a z⁻¹) + D z⁻¹]`` (the notes of
    :func:`hlddc_opt.discretize`), with ``C (zI − Φ)⁻¹`` computed once on the grid."""

    def __init__(self, q: tuple, t: float, grid: NDArray) -> None:
        self.a, self.b, self.c, self.d = q
        self.t = t
        self.phi = spla.expm(self.a * t)
        self.grid = grid
        self.cx = self._cx(grid)
        self._gammas: dict = {}

    def _cx(self, w: NDArray) -> NDArray:
        n = self.a.shape[0]
        z = np.exp(1j * np.asarray(w, dtype=float) * self.t)
        if n == 0:
            return np.zeros((self.c.shape[0], 0, z.size), dtype=complex)
        return state_space_response(self.phi, np.eye(n), self.c, np.zeros((self.c.shape[0], n)), z)

    def _gamma(self, j: int, tau: float) -> tuple[int, NDArray, NDArray]:
        key = (j, tau)
        if key not in self._gammas:
            if len(self._gammas) > 64:
                self._gammas.clear()
            dj, fj = split_delay(tau, self.t)
            bj = self.b[:, j : j + 1]
            if fj > 0:
                e1, gb = zoh_matrices(self.a, bj, (1 - fj) * self.t)
                ga = e1 @ zoh_matrices(self.a, bj, fj * self.t)[1]
            else:
                gb, ga = zoh_matrices(self.a, bj, self.t)[1], np.zeros_like(bj)
            self._gammas[key] = (dj, gb[:, 0], ga[:, 0])
        return self._gammas[key]

    def response(self, tau: NDArray, w: NDArray | None = None) -> NDArray:
        """``P_d,τ⁻`` (p, m, N) on the grid (or at `w`), delays `tau` (m,)."""
        cx = self.cx if w is None else self._cx(w)
        ww = self.grid if w is None else np.asarray(w, dtype=float)
        zi = np.exp(-1j * ww * self.t)
        p, m = self.d.shape
        out = np.empty((p, m, ww.size), dtype=complex)
        for j in range(m):
            dj, gb, ga = self._gamma(j, float(tau[j]))
            col = np.einsum("pnk,n->pk", cx, gb) + zi * (
                np.einsum("pnk,n->pk", cx, ga) + self.d[:, j : j + 1]
            )
            out[:, j] = col * zi**dj
        return out


class _ModelSource(_Source):
    """A continuous model: ``P_d,τ⁻`` exact (:func:`hlddc_opt.discretize`'s formula)."""

    kind = "continuous model"

    def __init__(self, plant: ct.LTI, t: float, n: int) -> None:
        self.T = t
        q = conditioned_realization(plant)
        self.shape = (plant.noutputs, plant.ninputs)
        self.omega = loop_grid(t, 1e-6 * np.pi / t, n)
        self.unstable, self.integrators = _count_poles(np.linalg.eigvals(q[0]), False)
        self.feedthrough = bool(np.any(q[3]))
        self.reasons: list[str] = []
        self._model = _DelayedModel(q, t, self.omega)

    def delayed(self, tau: NDArray) -> NDArray:
        return self._model.response(tau)

    def at(self, w: NDArray, tau: NDArray | None = None) -> NDArray:
        tau = np.zeros(self.shape[1]) if tau is None else tau
        return self._model.response(tau, np.atleast_1d(np.asarray(w, dtype=float)))


class _DiscreteSource(_Source):
    """Discrete data or a discrete model: ``P_d⁻`` itself; a delay only as ``e^{−jωτ}``."""

    exact_delay = False

    def __init__(self, plant, t: float, n: int) -> None:
        self.T = t
        self.reasons = []
        if isinstance(plant, FrequencyData):
            self.kind = "discrete data"
            self.shape = plant.shape
            self.omega = plant.omega
            self._values = plant.response
            self._splines = [
                [_ChannelValues(plant.omega, plant.response[i, j]) for j in range(self.shape[1])]
                for i in range(self.shape[0])
            ]
            self._model = None
            self.unstable = plant.unstable_poles or 0
            self.integrators = plant_integrators(plant)
        else:
            self.kind = "discrete model"
            self.shape = (plant.noutputs, plant.ninputs)
            self.omega = loop_grid(t, 1e-6 * np.pi / t, n)
            self._model = ss_matrices(plant)
            self._values = state_space_response(*self._model, np.exp(1j * self.omega * t))
            self.unstable, self.integrators = _count_poles(np.linalg.eigvals(self._model[0]), True)

    def delayed(self, tau: NDArray) -> NDArray:
        return self._values * np.exp(-1j * np.outer(tau, self.omega))[None, :, :]

    def at(self, w: NDArray, tau: NDArray | None = None) -> NDArray:
        w = np.asarray(w, dtype=float)
        if self._model is not None:
            out = state_space_response(*self._model, np.exp(1j * w * self.T))
        else:
            # the spline stays within the data band (clipped: the grid ends at it)
            wc = np.clip(w, self.omega[0], self.omega[-1])
            out = np.array([[s(wc)[0] for s in row] for row in self._splines])
        if tau is not None:
            out = out * np.exp(-1j * np.outer(tau, w))[None, :, :]
        return out


class _AliasChannel:
    """One channel of the delayed aliasing sum (the terms of :func:`sampled_plant`)."""

    def __init__(self, data: FrequencyData, i: int, j: int, t: float, k: int, asym) -> None:
        self.values = _ChannelValues(data.omega, data.response[i, j])
        self.asym = asym
        self.top = data.omega[-1] * (1 + 1e-9)
        self.t = t
        self.ks = np.arange(-k, k + 1)
        self.p_inf = float(asym.feedthrough) if asym is not None else 0.0
        self._model: _DelayedModel | None = None

    def on_grid(self, grid: NDArray) -> None:
        """Set the grid on which :meth:`asymptote` is evaluated without a `w`."""
        if self.asym is not None:
            a, b, c, _ = ss_matrices(self.asym.strictly_proper_part())
            self._model = _DelayedModel((a, b, c, np.array([[self.p_inf]])), self.t, grid)

    def terms(self, w: NDArray) -> NDArray:
        """``(P − G_a)(jω_k) R(jω_k)`` inside the data band, 0 beyond; (len(w), 2K+1)."""
        ws = 2 * np.pi / self.t
        W = w[:, None] + self.ks[None, :] * ws
        absW = np.abs(W)
        inside = absW <= self.top
        vals = np.zeros(W.shape, dtype=complex)
        v = self.values(absW[inside])[0]
        vals[inside] = np.where(W[inside] >= 0, v, np.conj(v))
        z = np.exp(1j * w * self.t)
        R = (1 - 1 / z)[:, None] / (1j * W * self.t)
        if self.asym is None:  # the note's formula (aliasing=0): the k = 0 term alone
            return vals * R
        return np.where(inside, vals - self.asym(1j * W), 0.0) * R

    def asymptote(self, w: NDArray | None, tau: float) -> NDArray:
        """The exact delayed discretisation of the asymptote ``G_a e^{−sτ}``, feedthrough
        included, on the grid (`w` None) or at `w`."""
        if self._model is None:
            return np.zeros(1, dtype=complex)  # broadcast: no asymptote (aliasing=0)
        return self._model.response(np.array([tau]), w)[0, 0]

    def sum(self, w: NDArray, terms: NDArray, tau: float, grid: bool = False) -> NDArray:
        """``Σ_k terms_k e^{−jω_kτ}`` + the asymptote (``e^{−jω_kτ} = e^{−jωτ} e^{−jkω_sτ}``)."""
        ws = 2 * np.pi / self.t
        phase = np.exp(-1j * self.ks * ws * tau)
        asym = self.asymptote(None if grid else w, tau)
        return np.exp(-1j * w * tau) * (terms @ phase) + asym


class _DataSource(_Source):
    """Continuous data: ``P_d⁻`` by :func:`hlddc_opt.loop_plant`; delayed, by the
    delayed aliasing sum (same terms and asymptotes as :func:`sampled_plant`)."""

    kind = "continuous data"

    def __init__(self, data, t, n, aliasing, rtol, feedthrough) -> None:
        self.T = t
        self.data = data
        self.shape = data.shape
        pd, self.reasons = loop_plant(
            data, t, n=n, aliasing=aliasing, rtol=rtol, feedthrough=feedthrough
        )
        self.omega = pd.omega
        self._nominal = pd.response
        self.unstable = data.unstable_poles or 0
        self.integrators = plant_integrators(data)
        self._opts = (aliasing, rtol, feedthrough)
        self._channels = None
        self._terms = None
        self._scan = None

    def _build(self) -> None:
        if self._channels is not None:
            return
        aliasing, rtol, feedthrough = self._opts
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AliasingWarning)  # loop_plant has reported it
            _, rep = sampled_plant(
                self.data,
                self.T,
                aliasing,
                omega=self.omega,
                feedthrough=feedthrough,
                rtol=rtol,
                full_output=True,
            )
        p, m = self.shape
        asym = rep.asymptote or [None] * (p * m)
        self._channels = [
            [
                _AliasChannel(self.data, i, j, self.T, rep.aliasing, asym[i * m + j])
                for j in range(m)
            ]
            for i in range(p)
        ]
        self.feedthrough = any(ch.p_inf != 0 for row in self._channels for ch in row)
        k = 2 * rep.aliasing + 1
        # the scan grid: the loop grid, thinned if its terms would not fit in memory
        step = max(1, math.ceil(self.omega.size * k * p * m / MAX_TERMS_STORED))
        idx = np.unique(np.r_[np.arange(0, self.omega.size, step), self.omega.size - 1])
        self._scan = idx
        if step > 1:
            self.reasons.append(
                f"the delay scan ran on every {step}th grid point ({rep.aliasing} alias terms)"
            )
        for row in self._channels:
            for ch in row:
                ch.on_grid(self.omega[idx])
        self._terms = [[ch.terms(self.omega[idx]) for ch in row] for row in self._channels]

    @property
    def scan_omega(self) -> NDArray:
        self._build()
        return self.omega[self._scan]

    def nominal(self) -> NDArray:
        return self._nominal

    def delayed(self, tau: NDArray) -> NDArray:
        """On :attr:`scan_omega` (the grid unless thinned)."""
        self._build()
        w = self.omega[self._scan]
        p, m = self.shape
        out = np.empty((p, m, w.size), dtype=complex)
        for i in range(p):
            for j in range(m):
                ch = self._channels[i][j]
                out[i, j] = ch.sum(w, self._terms[i][j], float(tau[j]), grid=True)
        return out

    def at(self, w: NDArray, tau: NDArray | None = None) -> NDArray:
        self._build()
        w = np.atleast_1d(np.asarray(w, dtype=float))
        p, m = self.shape
        tau = np.zeros(m) if tau is None else tau
        out = np.empty((p, m, w.size), dtype=complex)
        for i in range(p):
            for j in range(m):
                ch = self._channels[i][j]
                out[i, j] = ch.sum(w, ch.terms(w), float(tau[j]))
        return out


def _source(data, t: float, n: int, aliasing, rtol: float, feedthrough) -> _Source:
    if isinstance(data, ct.TransferFunction | ct.StateSpace):
        if ct.isctime(data, strict=True) or (data.dt is None):
            if feedthrough is not None:
                raise ValueError("`feedthrough` is for plant data; a model knows its own.")
            return _ModelSource(data, t, n)
        check_discrete_model(data, "data")
        if not np.isclose(float(data.dt), t, rtol=1e-9, atol=0):
            raise ValueError(
                f"`data` is a discrete model with dt = {data.dt}, but the controller has "
                f"dt = {t:g}: they must have the same sampling period."
            )
        return _DiscreteSource(data, t, n)
    if isinstance(data, ct.FrequencyResponseData | FrequencyData):
        fd = as_frequency_data(data, "data")
        if fd.isdiscrete:
            if not np.isclose(fd.sampling_time, t, rtol=1e-9, atol=0):
                raise ValueError(
                    f"`data` are discrete with sampling_time = {fd.sampling_time:g}, but the "
                    f"controller has dt = {t:g}: they must have the same sampling period."
                )
            return _DiscreteSource(fd, t, n)
        check_feedthrough(feedthrough, fd.shape)
        return _DataSource(fd, t, n, aliasing, rtol, feedthrough)
    raise TypeError(
        "`data` must be plant data (FrequencyData or control.FrequencyResponseData, "
        "continuous or discrete) or a python-control TransferFunction/StateSpace plant "
        f"(continuous or discrete), got {type(data).__name__}."
    )


# ======================================================================== crossings
def _roots(values: NDArray, fun: Callable[[float], float], w: NDArray) -> list[float]:
    """Roots of `fun` from the sign changes of its grid `values`, refined by brentq."""
    s = np.sign(values)
    out = [float(x) for x in w[s == 0]]
    for i in np.flatnonzero(s[:-1] * s[1:] < 0):
        try:
            out.append(float(spo.brentq(fun, w[i], w[i + 1], xtol=1e-13 * w[i + 1])))
        except ValueError:  # the interpolant has no sign change there after all
            out.append(float(w[i] if abs(values[i]) < abs(values[i + 1]) else w[i + 1]))
    return sorted(out)


def _refine_extremum(
    values: NDArray, fun: Callable[[float], float], w: NDArray, sign: float
) -> tuple[float, float]:
    """Minimum (sign = 1) or maximum (sign = −1) of `fun` near the grid extremum."""
    i = int(np.argmin(sign * values))
    best_w, best = float(w[i]), float(values[i])
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
    if hi > lo:
        res = spo.minimize_scalar(
            lambda x: sign * fun(x),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-12 * hi},
        )
        if np.isfinite(res.fun) and res.fun < sign * best:
            best_w, best = float(res.x), float(sign * res.fun)
    return best, best_w


def _disk_ranges(alpha: float) -> tuple[tuple[float, float], float]:
    """Gain range and phase (deg) implied by a balanced disk margin α."""
    if not alpha > 0:
        return (1.0, 1.0), 0.0
    lo = (1 - alpha / 2) / (1 + alpha / 2) if alpha < 2 else 0.0
    hi = (1 + alpha / 2) / (1 - alpha / 2) if alpha < 2 else math.inf
    return (float(lo), float(hi)), float(np.degrees(2 * np.arctan(alpha / 2)))


def _siso(
    w: NDArray, lg: NDArray, lfun: Callable, t: float, nyquist: float | None, at_zero
) -> dict:
    """The crossover-based margins of a SISO loop: `lg` on the grid `w`, `lfun` anywhere;
    `nyquist` π/T when the grid reaches it, `at_zero` ``L(1)`` when finite (else None)."""

    def one(x: float) -> complex:
        return complex(lfun(np.array([x]))[0])

    # gain crossovers |L| = 1 (log|L| changes sign)
    with np.errstate(divide="ignore"):
        logmag = np.log(np.abs(lg))
    wc = _roots(logmag, lambda x: math.log(max(abs(one(x)), 1e-300)), w)
    gain_x = []
    for x in wc:
        pm = float(np.remainder(np.degrees(np.angle(one(x))), 360.0) - 180.0)
        gain_x.append((x, pm))
    # phase crossovers: Im L/|L| changes sign with Re L < 0, and the ends of the band
    with np.errstate(invalid="ignore", divide="ignore"):
        sin_arg = np.where(np.abs(lg) > 0, lg.imag / np.abs(lg), 0.0)
    wp = _roots(sin_arg, lambda x: (lambda v: v.imag / max(abs(v), 1e-300))(one(x)), w)
    phase_x = []
    for x in wp:
        v = one(x)
        if v.real < 0 and np.isfinite(v.real):
            phase_x.append((x, float(-1.0 / v.real)))
    if at_zero is not None and np.isfinite(at_zero) and at_zero.real < 0:
        # the contour's crossing at z = 1 (a loop without pole there is real at ω = 0)
        phase_x.insert(0, (0.0, float(-1.0 / at_zero.real)))
    if nyquist is not None:
        v = complex(lfun(np.array([nyquist]))[0])
        if np.isfinite(v) and v.real < 0:
            phase_x.append((float(nyquist), float(-1.0 / v.real)))
    up = [(g, x) for x, g in phase_x if g > 1]
    down = [(g, x) for x, g in phase_x if g < 1]
    gm, gm_w = min(up) if up else (math.inf, math.nan)
    lgm, lgm_w = max(down) if down else (0.0, math.nan)
    if gain_x:
        pm, pm_w = min(((pm, x) for x, pm in gain_x), key=lambda q: abs(q[0]))
    else:
        pm, pm_w = math.inf, math.nan
    mm, mm_w = _refine_extremum(np.abs(1 + lg), lambda x: abs(1 + one(x)), w, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        dsk = np.abs(0.5 - 1.0 / (1.0 + lg))
    dk, dk_w = _refine_extremum(dsk, lambda x: abs(0.5 - 1.0 / (1.0 + one(x))), w, -1.0)
    est = math.inf
    for x, pm_c in gain_x:
        phi = np.radians(np.remainder(pm_c, 360.0))
        est = min(est, phi / x)
    return {
        "gain_margin": gm,
        "gain_margin_frequency": gm_w,
        "lower_gain_margin": lgm,
        "lower_gain_margin_frequency": lgm_w,
        "phase_margin": pm,
        "phase_margin_frequency": pm_w,
        "modulus_margin": mm,
        "modulus_margin_frequency": mm_w,
        "disk_margin": 1.0 / dk if dk > 0 else math.inf,
        "disk_margin_frequency": dk_w,
        "phase_crossovers": tuple(phase_x),
        "gain_crossovers": tuple(gain_x),
        "delay_margin_estimate": est,
    }


def mu_upper_bound(m: NDArray, *, polish: float = 0.9) -> NDArray[np.float64]:
    """D-scaled upper bound of μ for a diagonal complex structure, ``inf_D σ̄(D M D⁻¹)``.

    Parameters
    ----------
    m : ndarray, shape (N, p, p)
        Matrices, one per frequency.
    polish : float, optional
        For p ≥ 3: the entries whose bound is at least `polish` times the largest
        are polished by a Nelder–Mead search on ``log D`` (the peak is what a disk
        margin needs); the others keep the coordinate-search bound.

    Returns
    -------
    ndarray, shape (N,)
        The bound: exact for p = 2 (closed form: the scaling that balances the
        off-diagonal moduli minimises the Frobenius part of ``σ̄²``); for p ≥ 3 from
        the Perron scaling of ``|M|`` refined by coordinate search on ``log D``
        (``σ̄(D M D⁻¹)`` is convex in ``log D``). Any D gives an upper bound of μ.

    Examples
    --------
    >>> import numpy as np
    >>> from hlddc_opt.loop_margins import mu_upper_bound
    >>> M = np.array([[[1.0, 4.0], [0.25, 1.0]]])  # σ̄ = 4.25, μ = 2 (rank one after scaling)
    >>> np.round(mu_upper_bound(M), 12)
    array([2.])
    """
    m = np.asarray(m, dtype=complex)
    p = m.shape[-1]
    if p == 1:
        return np.abs(m[:, 0, 0])
    if p == 2:
        a = np.abs(m[:, 0, 0]) ** 2 + np.abs(m[:, 1, 1]) ** 2
        f = a + 2 * np.abs(m[:, 0, 1]) * np.abs(m[:, 1, 0])
        det = np.abs(m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0])
        return np.sqrt((f + np.sqrt(np.maximum(f**2 - 4 * det**2, 0.0))) / 2)

    def sig(logd: NDArray) -> NDArray:
        d = np.exp(logd)
        x = d[:, :, None] * m / d[:, None, :]
        return np.linalg.svd(x, compute_uv=False)[:, 0]

    # start: the Perron scaling of |M| (d_i = sqrt(y_i/x_i), right and left Perron
    # vectors by power iteration), exact for rank one; then golden sections on each
    # log d_i in turn (σ̄(D M D⁻¹) is convex in log D) until they stop improving
    a = np.abs(m) + 1e-300
    x = np.ones(m.shape[:2])
    y = np.ones(m.shape[:2])
    for _ in range(200):
        x = np.einsum("nij,nj->ni", a, x)
        x /= np.max(x, axis=1, keepdims=True)
        y = np.einsum("nji,nj->ni", a, y)
        y /= np.max(y, axis=1, keepdims=True)
    logd = 0.5 * np.log(y / x)
    logd -= logd[:, -1:]
    best = np.minimum(sig(logd), np.linalg.svd(m, compute_uv=False)[:, 0])
    g = (math.sqrt(5) - 1) / 2
    for _ in range(6):
        before = best.copy()
        for i in range(p - 1):
            lo, hi = logd[:, i] - 3.0, logd[:, i] + 3.0
            x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)

            def at(v: NDArray, i: int = i) -> NDArray:
                ld = logd.copy()
                ld[:, i] = v
                return sig(ld)

            f1, f2 = at(x1), at(x2)
            for _ in range(48):
                left = f1 < f2
                hi = np.where(left, x2, hi)
                lo = np.where(left, lo, x1)
                x2n = np.where(left, x1, lo + g * (hi - lo))
                x1n = np.where(left, hi - g * (hi - lo), x2)
                x1, x2 = x1n, x2n
                f1, f2 = at(x1), at(x2)
            xm = (lo + hi) / 2
            fm = at(xm)
            better = fm < best
            logd[better, i] = xm[better]
            best = np.minimum(best, fm)
        if np.all(before - best <= 1e-13 * before):
            break
    for k in np.flatnonzero(best >= polish * np.max(best)):
        res = spo.minimize(
            lambda v, k=k: _sig_one(m[k], v),
            logd[k, :-1],
            method="Nelder-Mead",
            options={"xatol": 1e-10, "fatol": 1e-14 * best[k], "maxiter": 4000},
        )
        best[k] = min(best[k], float(res.fun))
    return best


def _sig_one(m: NDArray, logd: NDArray) -> float:
    """``σ̄(D M D⁻¹)`` with ``D = diag(e^{logd}, 1)``."""
    d = np.exp(np.r_[logd, 0.0])
    return float(np.linalg.svd(d[:, None] * m / d[None, :], compute_uv=False)[0])


def _input_loop(kr: NDArray, pd: NDArray) -> NDArray:
    """``L_i = K P`` (m, m, N) from the controller (m, p, N) and plant (p, m, N)."""
    return np.einsum("ijn,jkn->ikn", kr, pd)


def _mimo(w: NDArray, li: NDArray, lfun: Callable) -> dict:
    """Modulus and disk margins of a square loop at the plant input."""
    eye = np.eye(li.shape[0])

    def rd(l3: NDArray) -> NDArray:
        return eye + np.moveaxis(l3, -1, 0)  # (N, m, m)

    def half_minus_s(l3: NDArray) -> NDArray:
        return 0.5 * eye - np.linalg.inv(rd(l3))

    smin = np.linalg.svd(rd(li), compute_uv=False)[:, -1]
    mm, mm_w = _refine_extremum(
        smin, lambda x: float(np.linalg.svd(rd(lfun(np.array([x]))), compute_uv=False)[0, -1]),
        w, 1.0,
    )  # fmt: skip
    full = np.linalg.svd(half_minus_s(li), compute_uv=False)[:, 0]
    fd, _ = _refine_extremum(
        full, lambda x: float(np.linalg.svd(half_minus_s(lfun(np.array([x]))),
                                            compute_uv=False)[0, 0]),
        w, -1.0,
    )  # fmt: skip
    mu = mu_upper_bound(half_minus_s(li))
    dk, dk_w = _refine_extremum(
        mu, lambda x: float(mu_upper_bound(half_minus_s(lfun(np.array([x]))))[0]), w, -1.0
    )
    return {
        "modulus_margin": mm,
        "modulus_margin_frequency": mm_w,
        "disk_margin": 1.0 / dk if dk > 0 else math.inf,
        "disk_margin_frequency": dk_w,
        "full_disk_margin": 1.0 / fd if fd > 0 else math.inf,
    }


def _loop_at_a_time(li: NDArray, j: int) -> NDArray:
    """``l_j = L_jj − L_jr (I + L_rr)⁻¹ L_rj`` (N,), from the input loop (m, m, N)."""
    r = [k for k in range(li.shape[0]) if k != j]
    lrr = np.moveaxis(li[np.ix_(r, r)], -1, 0)
    ljr = np.moveaxis(li[np.ix_([j], r)], -1, 0)
    lrj = np.moveaxis(li[np.ix_(r, [j])], -1, 0)
    inner = np.linalg.solve(np.eye(len(r)) + lrr, lrj)
    return li[j, j] - (ljr @ inner)[:, 0, 0]


# ===================================================================== delay margin
class _Curve:
    """The polygon ``f(ω) = det(I + L_τ(e^{jωT}))`` of one delay, on a refined grid."""

    __slots__ = ("f", "lp", "tau", "w")

    def __init__(self, tau: float, w: NDArray, f: NDArray, lp: NDArray) -> None:
        self.tau, self.w, self.f, self.lp = tau, w, f, lp


class _DelayedLoop:
    """The loop with delays ``τ`` on the inputs `mask`: its return-difference polygon,
    refined where it passes close to 0, and the Nyquist count on it."""

    #: most points a refinement adds, and its levels of bisection
    BUDGET, LEVELS = 4000, 14

    def __init__(self, src: _Source, controller: ct.LTI, mask: NDArray) -> None:
        self.src, self.K, self.mask = src, controller, mask.astype(float)
        self.T = src.T
        self.omega = getattr(src, "scan_omega", src.omega)
        self.kr = discrete_response(controller, self.omega)
        self.siso = src.shape == (1, 1)

    # ------------------------------------------------------------- evaluation
    def _loop(self, pd: NDArray, kr: NDArray) -> NDArray:
        return pd[0, 0] * kr[0, 0] if self.siso else _input_loop(kr, pd)

    def _f(self, lp: NDArray) -> NDArray:
        if self.siso:
            return 1 + lp
        return np.linalg.det(np.eye(lp.shape[0]) + np.moveaxis(lp, -1, 0))

    def at(self, tau: float, w: NDArray) -> tuple[NDArray, NDArray]:
        """``(f, L)`` at the frequencies `w` (the exact delayed sum)."""
        if w.size == 0:
            shape = () if self.siso else self.kr.shape[:1] * 2
            return np.zeros(0, complex), np.zeros((*shape, 0), complex)
        lp = self._loop(self.src.at(w, tau * self.mask), discrete_response(self.K, w))
        return self._f(lp), lp

    def grid_curve(self, tau: float) -> _Curve:
        lp = self._loop(self.src.delayed(tau * self.mask), self.kr)
        return _Curve(tau, self.omega, self._f(lp), lp)

    def on(self, tau: float, w: NDArray) -> _Curve:
        """The curve at `tau` on the points `w` (the scan grid and extra points)."""
        on_grid = np.isin(w, self.omega, assume_unique=True)
        g = self.grid_curve(tau)
        if on_grid.all():
            return g
        fx, lx = self.at(tau, w[~on_grid])
        f = np.empty(w.size, complex)
        lp = np.empty((*g.lp.shape[:-1], w.size), complex)
        f[on_grid], lp[..., on_grid] = g.f, g.lp
        f[~on_grid], lp[..., ~on_grid] = fx, lx
        return _Curve(tau, w, f, lp)

    def refine(self, c: _Curve) -> _Curve:
        """Bisect the chords that pass close to 0 (chord longer than half its distance
        from 0, or a phase turn above 45°) with exact values, level after level."""
        w, f, lp = c.w, c.f, c.lp
        added = 0
        for _ in range(self.LEVELS):
            d = np.abs(np.diff(f))
            with np.errstate(invalid="ignore", divide="ignore"):
                turn = np.abs(np.angle(f[1:] / f[:-1]))
            need = ((d > 0.5 * _segment_distance(f)) | (turn > np.pi / 4)) & (
                np.diff(w) > 1e-12 * w[1:]
            )
            idx = np.flatnonzero(need)
            if not idx.size or added >= self.BUDGET:
                break
            idx = idx[: self.BUDGET - added]
            mid = 0.5 * (w[idx] + w[idx + 1])
            fm, lm = self.at(c.tau, mid)
            order = np.argsort(np.r_[w, mid], kind="stable")
            w = np.r_[w, mid][order]
            f = np.r_[f, fm][order]
            lp = np.concatenate([lp, lm], axis=-1)[..., order]
            added += mid.size
        return _Curve(c.tau, w, f, lp)

    def curve(self, tau: float, extra: NDArray | None = None) -> _Curve:
        """The refined curve at `tau` (from the scan grid and the points `extra`)."""
        w = self.omega if extra is None else np.union1d(self.omega, extra)
        return self.refine(self.on(tau, w))

    # ---------------------------------------------------------------- verdicts
    def rate_floor(self, c: _Curve) -> NDArray:
        """Band-limited rate of change of ``det(I + L_τ)`` in τ: the derivative of
        ``det(I + e^{−jωδ} L_τ)`` at ``δ = 0``, ``ω |det(I + L) tr((I + L)⁻¹ L)|``
        (SISO ``ω |L|``)."""
        if self.siso:
            return c.w * np.abs(c.lp)
        x = np.moveaxis(c.lp, -1, 0)
        rd = np.eye(x.shape[1]) + x
        tr = np.trace(np.linalg.solve(rd, x), axis1=1, axis2=2)
        return c.w * np.abs(np.linalg.det(rd) * tr)

    def check(self, c: _Curve, reasons: list | None = None):
        """The Nyquist count (:func:`hlddc_opt.nyquist_check`) on the refined curve."""
        pd = np.empty((*self.src.shape, c.w.size), complex)
        on_grid = np.isin(c.w, self.omega, assume_unique=True)
        pd[..., on_grid] = self.src.delayed(c.tau * self.mask)
        if (~on_grid).any():
            pd[..., ~on_grid] = self.src.at(c.w[~on_grid], c.tau * self.mask)
        return nyquist_check(
            FrequencyData(c.w, pd, self.T),
            self.K,
            reasons=reasons,
            plant_unstable=self.src.unstable,
            plant_integrators=self.src.integrators,
        )

    def stable(self, c: _Curve) -> bool:
        """The Nyquist count of the delayed loop is right (``winding_stable``): the delay
        margin is where the count changes; a verdict the data leave undecided (a band
        below the data, a marginal pole) is not a change of the count."""
        return bool(self.check(c).winding_stable)

    def stable_at(self, tau: float, extra: NDArray | None = None) -> tuple[bool, _Curve]:
        c = self.curve(tau, extra)
        return self.stable(c), c

    def return_difference(self, w: float, tau: float) -> complex:
        """``det(I + L_τ(e^{jωT}))`` at one frequency, from the exact delayed sum."""
        return complex(self.at(tau, np.array([w]))[0][0])


def _segment_distance(f: NDArray) -> NDArray:
    """Distance from 0 of each chord ``[f_i, f_{i+1}]`` of the polygon `f`, shape (N − 1,)."""
    a, b = f[:-1], f[1:]
    d = b - a
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.clip(np.where(d != 0, -(a * np.conj(d)).real / np.abs(d) ** 2, 0.0), 0.0, 1.0)
    return np.abs(a + s * d)


def _segment_max(v: NDArray) -> NDArray:
    """Largest of the two ends of each chord, shape (N − 1,)."""
    return np.maximum(v[:-1], v[1:])


def _delay_margin(dl: _DelayedLoop, estimate: float, limit: float | None) -> dict:
    """The smallest delay at which the delayed loop's Nyquist count changes.

    Guarded scan on the polygon of ``f = det(I + L_τ)`` (SISO ``1 + L_τ``), refined
    with exact values wherever it passes close to 0 (:meth:`_DelayedLoop.refine`): a
    step from ``τ`` to ``τ'`` is accepted without a count when no vertex moves by
    more than half the distance of its chords from 0 (then no chord sweeps over 0:
    the count cannot change); the step is half that distance over the rate of
    change (observed, and at least the band-limited ``ω|L|``). Where the guard fails
    at the smallest step the count decides; a change brackets the crossing for
    bisection, and a root solve of ``f(ω, τ) = 0`` on the exact delayed sum gives the
    final value and frequency.
    """
    t = dl.T
    out = {"delay_margin": math.nan, "delay_margin_frequency": math.nan, "reasons": []}
    if not dl.src.exact_delay:
        out["delay_margin"] = estimate
        out["delay_search_limit"] = math.inf
        out["reasons"].append(
            "discrete plant data know nothing between the samples: the delay margin is the "
            "phase-margin formula (exact for whole-sample delays, else band-limited)"
        )
        return out
    if limit is None:
        limit = max(3 * estimate + 4 * t, 20 * t) if np.isfinite(estimate) else 100 * t
    out["delay_search_limit"] = float(limit)
    breaks = t * np.arange(1, int(limit / t) + 2) if dl.src.feedthrough else np.array([])
    scale = min(estimate, limit) if np.isfinite(estimate) else t
    dmax = max(t, scale / 4)
    dmin = 1e-5 * max(scale, t)
    cur = dl.curve(0.0)
    h = 1e-4 * t
    rate = np.maximum(dl.rate_floor(cur), np.abs(dl.on(h, cur.w).f - cur.f) / h)
    bracket = None
    while cur.tau < limit * (1 - 1e-12):
        tau = cur.tau
        dist = _segment_distance(cur.f)
        step = float(np.clip(0.5 * np.min(dist / _segment_max(rate)), dmin, dmax))
        nxt = min(tau + step, limit)
        jump = breaks[(breaks > tau * (1 + 1e-12)) & (breaks <= nxt)]
        if jump.size:
            nxt = max(float(jump[0] * (1 - 1e-9)), tau + 0.5 * dmin)
        new = dl.on(nxt, cur.w)  # the same points: vertex by vertex
        moved = np.abs(new.f - cur.f)
        dt = max(nxt - tau, 1e-300)
        if np.any(_segment_max(moved) > 0.5 * dist):
            if dt > 1.01 * dmin:  # too far for the guard: retry shorter
                rate = np.maximum(rate, 2 * moved / dt)
                continue
            ok, _ = dl.stable_at(nxt, cur.w)  # at the smallest step: the count decides
            if not ok:
                bracket = (tau, nxt)
                break
        rate_new = np.maximum(np.maximum(moved / dt, 0.5 * rate), dl.rate_floor(new))
        extra = cur.w[np.abs(cur.f) < 4 * np.median(np.abs(cur.f))]  # keep the close ones
        cur = dl.curve(nxt, extra)
        rate = np.maximum(np.interp(cur.w, new.w, rate_new), dl.rate_floor(cur))
        if jump.size:  # the feedthrough gains a sample at τ = dT: the count decides
            b = float(jump[0])
            ok, cur = dl.stable_at(b, cur.w)
            if not ok:
                out["delay_margin"] = b
                out["reasons"].append(
                    f"the loop loses stability at τ = {b:.6g} s = {round(b / t)}T, where the "
                    "biproper plant's feedthrough path gains a sample (y(kT⁻) convention)"
                )
                return out
            rate = np.maximum(np.interp(cur.w, new.w, rate_new), dl.rate_floor(cur))
    if bracket is None:
        ok, _ = dl.stable_at(cur.tau, cur.w)
        if ok:
            out["delay_margin"] = float(limit)
            out["reasons"].append(
                f"the loop stayed stable for every delay up to {limit:.6g} s (the scan limit): "
                "the delay margin is at least that"
            )
            return out
        bracket = (0.0, cur.tau)  # the guard missed a crossing: bisect from the start
    a, b = bracket
    pts = cur.w
    while b - a > 1e-8 * b:
        c = 0.5 * (a + b)
        ok, cc = dl.stable_at(c, pts)
        if ok:
            a = c
        else:
            b = c
            pts = cc.w
    out["delay_margin"] = a
    cb = dl.curve(b, pts)
    w0 = float(cb.w[int(np.argmin(np.abs(cb.f)))])
    # the crossing itself: det(I + L_τ(ω)) = 0 in (ω, τ), on the exact delayed sum
    nyq = np.pi / t

    def eq(x: NDArray) -> list[float]:
        v = dl.return_difference(float(np.clip(x[0], 1e-9, 1.0)) * nyq, float(x[1]) * t)
        return [v.real, v.imag]

    try:
        with np.errstate(all="ignore"):
            sol = spo.root(eq, [w0 / nyq, a / t], method="hybr", options={"xtol": 1e-13})
        w_star, tau_star = float(sol.x[0]) * nyq, float(sol.x[1]) * t
        scale_f = max(float(np.median(np.abs(cb.f))), 1e-300)
        good = (
            sol.success
            and 0 < w_star <= nyq
            and abs(tau_star - a) <= max(1e-3 * a, 4 * (b - a))
            and abs(complex(*eq(sol.x))) < 1e-10 * scale_f
        )
    except (ValueError, np.linalg.LinAlgError):
        good = False
    if good:
        out["delay_margin"] = tau_star
        out["delay_margin_frequency"] = w_star
    else:
        out["delay_margin_frequency"] = w0
    return out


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
    nyq = np.pi / t
    top = nyq if w[-1] >= nyq * (1 - 1e-5) else None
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

    def kfun(x: NDArray) -> NDArray:
        return discrete_response(controller, x)

    poles_k = np.atleast_1d(ct.poles(controller))
    finite_at_one = src.integrators == 0 and not np.any(np.abs(poles_k - 1.0) <= 1e-6)

    def at_zero(lfun: Callable, lg: NDArray):
        """``L(1)`` for the crossing at ω = 0, when the loop is finite there."""
        if not finite_at_one:
            return None
        if not isinstance(src, _DataSource | _DiscreteSource) or src.kind == "discrete model":
            return complex(lfun(np.array([0.0]))[0])
        if abs(lg[0].imag) <= 0.05 * abs(lg[0]):
            return complex(lg[0].real)
        if lg[0].real < 0:
            reasons.append(
                f"the loop's real-axis crossing at ω = 0 is not resolved by the data (lowest "
                f"frequency {w[0]:.3g} rad/s): a phase crossover there may be missed"
            )
        return None

    if (p, m) == (1, 1):
        lg = pd[0, 0] * kr[0, 0]

        def lfun(x: NDArray) -> NDArray:
            return src.at(x)[0, 0] * kfun(x)[0, 0]

        res = _siso(w, lg, lfun, t, top, at_zero(lfun, lg))
        res["full_disk_margin"] = res["disk_margin"]
        sub: tuple = ()
        dly = _delays(src, controller, np.ones(1), res, chk.stable, delay, max_delay)
        loop = lg
    else:
        li = _input_loop(kr, pd)
        res = _mimo(w, li, lambda x: _input_loop(kfun(x), src.at(x)))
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
                return _loop_at_a_time(_input_loop(kfun(x), src.at(x)), j)

            rj = _siso(w, lj, ljfun, t, top, at_zero(ljfun, lj))
            rj["full_disk_margin"] = rj["disk_margin"]
            mask = np.zeros(m)
            mask[j] = 1.0
            dj = _delays(src, controller, mask, rj, chk.stable, delay, max_delay)
            estimates.append(rj["delay_margin_estimate"])
            subs.append(_result(rj, dj, common | {"channel": j, "loop": lj}, [], chk.stable))
        sub = tuple(subs)
        res["delay_margin_estimate"] = min(estimates)
        res["phase_crossovers"], res["gain_crossovers"] = (), ()
        dly = _delays(src, controller, np.ones(m), res, chk.stable, delay, max_delay)
        loop = li
    reasons += [r for r in src.reasons if r not in reasons]  # a thinned delay scan
    out = _result(res, dly, common | {"loop": loop, "loop_at_a_time": sub}, reasons, chk.stable)
    return out


def _delays(src, controller, mask, res, stable, delay, max_delay) -> dict:
    """The delay margin of the delays on the inputs `mask` (or why there is none)."""
    if not delay:
        return {"delay_margin": math.nan, "delay_margin_frequency": math.nan,
                "delay_search_limit": math.nan, "reasons": []}  # fmt: skip
    if not stable:
        return {"delay_margin": 0.0, "delay_margin_frequency": math.nan,
                "delay_search_limit": 0.0, "reasons": []}  # fmt: skip
    return _delay_margin(_DelayedLoop(src, controller, mask), res["delay_margin_estimate"],
                         max_delay)  # fmt: skip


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


# ================================================================ exact verification
def loop_spectral_radius(
    plant: ct.LTI, controller: ct.LTI, *, input_delay: float | ArrayLike = 0.0
) -> float:
    """Spectral radius of the exact discrete closed loop, with an extra input delay.

    The independent check of a delay margin: the continuous plant ``P(s) e^{−sτ}``
    discretised exactly under the toolbox's convention (:func:`hlddc_opt.discretize`
    with ``input_delay``: the modified z-transform in state space, fractional delays
    included) in negative feedback with the discrete controller; the loop is stable
    iff the result is < 1. No frequency grid, no data.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace
        Continuous plant model (p, m), or a discrete one (``P_d⁻``, dt = T; then
        `input_delay` must be a whole number of periods).
    controller : control.TransferFunction or control.StateSpace
        Discrete controller (m, p), dt = T.
    input_delay : float or array_like of shape (m,), optional
        Extra input delay (s), common or per input.

    Returns
    -------
    float
        ``max |eig(A_cl)|``.

    Raises
    ------
    ValueError
        Shapes or sampling periods that do not match, a fractional delay on a
        discrete plant.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> mg = ho.margins(ex.plant, ex.hlddc_note)
    >>> tau = mg.delay_margin
    >>> bool(ho.loop_spectral_radius(ex.plant, ex.hlddc_note, input_delay=0.999 * tau) < 1)
    True
    >>> bool(ho.loop_spectral_radius(ex.plant, ex.hlddc_note, input_delay=1.001 * tau) > 1)
    True
    """
    check_discrete_model(controller, "controller")
    t = float(controller.dt)
    if not isinstance(plant, ct.TransferFunction | ct.StateSpace):
        raise TypeError(
            f"`plant` must be a python-control TransferFunction or StateSpace, got "
            f"{type(plant).__name__}."
        )
    if (controller.noutputs, controller.ninputs) != (plant.ninputs, plant.noutputs):
        raise ValueError(
            f"`controller` must be {plant.ninputs}x{plant.noutputs} for a "
            f"{plant.noutputs}x{plant.ninputs} plant, got "
            f"{controller.noutputs}x{controller.ninputs}."
        )
    tau = check_input_delay(input_delay, plant.ninputs)
    if ct.isctime(plant, strict=True) or plant.dt is None:
        ap, bp, cp, dp = ss_matrices(_discrete_minus(*conditioned_realization(plant), t, tau))
    else:
        check_discrete_model(plant, "plant")
        if not np.isclose(float(plant.dt), t, rtol=1e-9, atol=0):
            raise ValueError(
                f"`plant` has dt = {plant.dt} but `controller` has dt = {t:g}: they must match."
            )
        ap, bp, cp, dp = ss_matrices(plant)
        whole = [split_delay(float(x), t) for x in tau]
        if any(f for _, f in whole):
            raise ValueError(
                "`input_delay` must be a whole number of periods for a discrete `plant` "
                "(a fractional delay needs the continuous plant)."
            )
        ap, bp, cp, dp = _shift_inputs(ap, bp, cp, dp, [d for d, _ in whole])
    ak, bk, ck, dk = conditioned_realization(controller)
    m = bp.shape[1]
    e = np.linalg.inv(np.eye(m) + dk @ dp)  # u = E (C_k x_k − D_k C_p x_p)
    u_x = np.hstack([-e @ dk @ cp, e @ ck])
    y_x = np.hstack([cp, np.zeros((cp.shape[0], ak.shape[0]))]) + dp @ u_x
    n = ap.shape[0]
    top = np.hstack([ap, np.zeros((n, ak.shape[0]))]) + bp @ u_x
    bottom = np.hstack([np.zeros((ak.shape[0], n)), ak]) - bk @ y_x
    a_cl = np.vstack([top, bottom])
    eig = spla.eigvals(a_cl) if a_cl.size else np.zeros(0)
    return float(np.max(np.abs(eig))) if eig.size else 0.0


def _shift_inputs(a, b, c, d, delays: list[int]) -> tuple:
    """A discrete plant with input j delayed by `delays[j]` samples (shift registers)."""
    n, m = b.shape
    sizes = list(delays)
    ntot = n + sum(sizes)
    A = np.zeros((ntot, ntot))
    B = np.zeros((ntot, m))
    A[:n, :n] = a
    C = np.hstack([c, np.zeros((c.shape[0], ntot - n))])
    D = np.zeros_like(d)
    off = n
    for j, dj in enumerate(sizes):
        if dj == 0:
            B[:n, j] = b[:, j]
            D[:, j] = d[:, j]
            continue
        B[off, j] = 1.0
        for i in range(1, dj):
            A[off + i, off + i - 1] = 1.0
        A[:n, off + dj - 1] = b[:, j]
        C[:, off + dj - 1] = d[:, j]
        off += dj
    return A, B, C, D
