"""Data-based check of the sampled-data loop: the discrete Nyquist criterion.

Without a plant model, the loop ``L(z) = P_d⁻(z) K(z)`` is known on the unit
circle from the plant data (:func:`hlddc_opt.sampled_plant`, the whole band
``(0, π/T)``) and the controller. For a stable plant, the argument principle on
the unit circle, indented outwards around controller poles on it (the
integrator), gives

    Z = P − W,

``Z`` the closed-loop poles outside the unit disk, ``P`` the controller poles
strictly outside, ``W`` the counter-clockwise winding number of ``1 + L(e^{jθ})``
around 0 for ``θ`` from 0 to 2π. Each pole on the circle adds a clockwise half
turn along its indentation. The loop is stable iff ``W = P``.

The check is as good as the data: it is exact between the grid points only if
``|1 + L|`` does not come close to zero there, so the modulus margin
``min |1 + L|`` is reported with it, and ``approximate`` is set when the data
do not cover the whole band (or the alias terms had to be extrapolated).

Square MIMO loops (p × p plant and controller): the generalised Nyquist criterion.
``det(I + L(z)) = χ_cl(z)/(χ_P(z) χ_K(z))`` up to a constant (minimal realisations), so
the same count holds with ``W`` the winding of ``det(I + L(e^{jθ}))``, ``P`` the
controller's eigenvalues strictly outside the disk plus the plant's declared
unstable poles, and a clockwise half turn per open-loop pole at ``z = ±1`` (the
controller's eigenvalues there, e.g. its p integrators, and the plant's poles at
``s = 0``, :func:`hlddc_opt.plant_integrators`, counted with multiplicity). The modulus
margin generalises to ``min_ω σ_min(I + L(e^{jωT}))``, the inverse of the peak of the
largest singular value of the sensitivity ``(I + L)⁻¹``; ``|det(I + L)|`` is not used
for it, since it can be large while one direction comes close to instability.

Verdicts (never wrong, documented rules)
----------------------------------------
:attr:`LoopCheck.stable` is True, False or None, and only says what was verified;
:attr:`LoopCheck.winding_stable` keeps the raw count (``W == P``) that the refinement
uses as its approximate loop condition.

* **The contour below the data.** Between the indentation at ``z = 1`` and the lowest
  frequency of the discrete plant ``ω_min``, the plant is not measured. There the
  contour uses the plant's low-frequency asymptote, ``P_d(z) ≈ (z − 1)^{−n}(c₀ + c₁(z − 1))``
  (real ``c`` by least squares on the lowest half-decade, ``n`` the plant's integrators
  less its zeros at ``s = 0``; each entry of a MIMO plant with its own slope), stated as
  an extrapolation; its error is estimated by the next term of a three-term fit. The
  controller is known exactly there: the contour starts ``10⁻³`` below the nearest
  controller pole or zero to ``z = 1`` (and below ``ω_min``), so that the indentation
  sees ``L ∝ (z − 1)^{−m}``.
  Measured: the delay plant ``e^{−5s}/(s + 1)`` (data from 0.01 rad/s, ``T = 0.5``) with a
  controller pair at ``|z| = 0.99895``, angle ``±5·10⁻⁵``: the count on the data band alone
  says stable at any density; with the band below the data it says unstable (true
  ``ρ = 1.0010``).
* **The grid refined where the loop turns fast**: around the angles of the controller's
  poles and zeros near the circle (``±8`` of their distances to it), then by bisection
  wherever ``arg(1 + L)`` steps by more than ``π/4`` between two points (the plant
  interpolated by a spline of ``log|P_d|`` and its phase against ``log ω``), at most
  :data:`MAX_BISECTIONS` rounds. A step still above ``π/2`` is a turn the grid cannot
  resolve: undecided.
* **Robust to the data's error**: where an error estimate ``ε`` of ``P_d`` is known (the
  aliasing sum's estimate, three times the data's ``std``, the asymptote's error below
  the data), the count holds for every plant within it if ``|1 + L| > ε |L|`` on the
  whole contour (the perturbed curve cannot cross 0); else undecided.
* **Internal stability, not only the loop's poles.** A cancellation on the circle is a
  closed-loop pole on it, which the count (a contour through it) does not see: a
  controller integrator against a plant zero at ``s = 0`` (the data's slope,
  :func:`hlddc_opt.plant_zeros_at_origin`), a controller zero at ``z = 1`` against a plant
  integrator, a controller pole on the circle where ``P_d`` vanishes (its local slope,
  e.g. ``z = −1`` for a double integrator). Each is instability (False). A cancellation
  strictly outside the circle needs no test: the count takes the controller's and the
  plant's poles from their own models, so the hidden mode is counted as unstable.
* **Marginal.** A loop with a closed-loop pole within :func:`marginal_distance`
  ``1 − e^{−c ω_min T}`` of the circle (``c`` = :data:`DATA_DECAY`: a decay slower than
  the data's lowest frequency, which the data cannot confirm) is "marginal": None, not
  True. Such poles are found from the data by a Newton step from each local minimum
  of ``|1 + L|`` on the circle (``z − (1 + L)/(1 + L)'``), and from the controller's zeros
  near ``z = 1`` when the plant integrates.
* **Data that do not cover the band** (they stop below Nyquist, or alias terms were
  extrapolated beyond them): undecided, with the reason.

False needs a robust count on exact data (or a cancellation); True also needs no
marginal pole. :func:`loop_check` can add a cross-check against the closed-loop poles
of a validated rational fit of the data (:func:`hlddc_opt.plant_facts`), reported as such:
a fit whose loop is not stable turns a True into None.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import defaults
from ._json import jsonable
from ._memo import shared_call
from ._models import check_discrete_model, discrete_response
from .aliasing import _BodeSpline, _sampled
from .data import FrequencyData, as_frequency_data
from .exceptions import (
    AliasingWarning,
    DesignError,
    LoopGuaranteeWarning,
    UnstableLoopWarning,
    UnstablePlantWarning,
)
from .ideal import check_square
from .plant import (
    PlantFacts,
    compare_declared,
    plant_facts,
    plant_integrators,
    plant_zeros_at_origin,
)
from .realization import conditioned_realization
from .sampling import discretize

__all__ = [
    "DATA_DECAY",
    "LoopCheck",
    "design_loop_check",
    "loop_check",
    "loop_grid",
    "loop_plant",
    "marginal_distance",
    "nyquist_check",
]

#: ``c``: a pole decaying slower than ``c ω_min`` (``ω_min`` the data's lowest frequency)
#: has its dynamics below the data (the marginal distance, and the refinement's radius)
DATA_DECAY = 1.0
#: points per decade of the contour below the data
LOW_BAND_DENSITY = 40
#: bisection rounds of the grid where ``arg(1 + L)`` steps by more than π/4
MAX_BISECTIONS = 16
#: most points the refinements may add
MAX_ADDED = 20_000


def loop_grid(
    sampling_time: float, low: float, n: int = defaults.LOOP_GRID
) -> NDArray[np.float64]:
    """Frequencies (rad/s) covering ``(low, π/T)``: log-spaced near 0, linear near Nyquist.

    Parameters
    ----------
    sampling_time : float
        Sampling period T (s).
    low : float
        Lowest frequency (rad/s).
    n : int, optional
        Number of points.

    Returns
    -------
    ndarray
    """
    nyq = np.pi / sampling_time
    top = nyq * (1 - 1e-6)
    lg = np.logspace(np.log10(low), np.log10(0.5 * nyq), n // 2, endpoint=False)
    lin = np.linspace(0.5 * nyq, top, n - n // 2)
    return np.unique(np.concatenate([lg, lin]))


def loop_plant(
    data: FrequencyData,
    sampling_time: float,
    *,
    n: int = defaults.LOOP_GRID,
    aliasing: int | str = "auto",
    rtol: float = 1e-6,
    feedthrough=None,
    full_output: bool = False,
) -> tuple[FrequencyData, list[str]] | tuple[FrequencyData, list[str], NDArray]:
    """The discrete plant ``P_d⁻`` on :func:`loop_grid`, for loop checks and conditions.

    The grid stops at the top of the data when they end below Nyquist (nothing is
    evaluated where the plant is not known). `rtol` 1e-6 is ample for the sign and
    winding conditions it serves (the sum to 1e-9 costs about 4 times more terms).

    Parameters
    ----------
    data : FrequencyData
        Continuous plant data, SISO or MIMO (each channel summed alone).
    sampling_time : float
        Sampling period T (s).
    n : int, optional
        Grid size (:func:`loop_grid`).
    aliasing : int or "auto", optional
        Alias terms (:func:`sampled_plant`).
    rtol : float, optional
        Truncation tolerance of ``aliasing="auto"``.
    feedthrough : float, optional
        Known plant feedthrough ``P∞``.
    full_output : bool, optional
        Also return the estimated relative error of ``P_d⁻`` on the grid (the aliasing
        sum's estimate, NaN where it is not estimated).

    Returns
    -------
    FrequencyData
        Discrete data on the grid, the data's shape (p, m, n).
    list of str
        Why a loop condition or check on them is only approximate (empty if exact).
    ndarray
        Only with `full_output`.

    Notes
    -----
    Inside :func:`hlddc_opt._memo.sharing` (a sampling sweep) the plant of the same
    inputs is computed once: the designs and the checks of one period share it.
    """
    args = {"n": n, "aliasing": aliasing, "rtol": rtol, "feedthrough": feedthrough}
    pd, reasons, err = shared_call(
        _loop_plant, data, sampling_time, errors=bool(full_output), **args
    )
    if full_output:
        return pd, list(reasons), err
    return pd, list(reasons)


def _loop_plant(
    data: FrequencyData,
    sampling_time: float,
    *,
    n: int,
    aliasing: int | str,
    rtol: float,
    feedthrough,
    errors: bool,
) -> tuple[FrequencyData, list[str], NDArray | None]:
    nyq = np.pi / sampling_time
    w = loop_grid(sampling_time, max(data.omega[0], 1e-6 * nyq), n)
    reasons = []
    if data.omega[-1] < nyq:
        w = w[w <= data.omega[-1] * (1 + 1e-12)]
        reasons.append(
            f"the plant data stop at {data.omega[-1]:.4g} rad/s, below the Nyquist frequency "
            f"{nyq:.4g} rad/s: the loop is known only over the data band"
        )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", AliasingWarning)
        # the spline's error estimate only when it is asked for
        pd, rep = _sampled(data, sampling_time, aliasing, w, feedthrough, rtol, errors=errors)
    if caught or rep.extrapolated:
        reasons.append(
            f"alias terms up to {rep.highest_frequency:.4g} rad/s were taken from the fitted "
            "high-frequency asymptote beyond the data"
        )
    err = np.asarray(rep.relative_error, dtype=float) if errors else None
    return pd, reasons, err


def marginal_distance(omega_min: float, sampling_time: float) -> float:
    """``1 − e^{−c ω_min T}``: closer to the circle, a pole's decay is slower than the
    data's lowest frequency (``c`` = :data:`DATA_DECAY`), which the data cannot confirm.

    Parameters
    ----------
    omega_min : float
        The lowest frequency of the plant data (rad/s).
    sampling_time : float
        T (s).

    Returns
    -------
    float

    Examples
    --------
    >>> from hlddc_opt.loop import marginal_distance
    >>> round(marginal_distance(0.01, 0.5), 6)
    0.004988
    """
    return float(-np.expm1(-DATA_DECAY * float(omega_min) * float(sampling_time)))


@dataclass(frozen=True, eq=False)
class LoopCheck:
    """Result of :func:`loop_check` and :func:`nyquist_check` (rules in the module notes).

    Attributes
    ----------
    stable : bool or None
        True: the loop is certified internally stable by the data (a robust count on
        data covering the band, no cancellation on the circle, no marginal pole).
        False: certified unstable (a robust count on exact data, or a cancellation on
        the circle). None: the data cannot decide; :attr:`verdict_reasons` says why.
    winding_stable : bool
        The raw count ``W == P_K + P_P`` on the contour (the verdict the toolbox gave
        before the certificate rules: the refinement's approximate loop condition).
    verdict : str
        ``"stable"``, ``"unstable"``, ``"marginal"`` or ``"undecided"``.
    verdict_reasons : list of str
        Why the verdict is not True (empty when it is).
    winding : int
        Counter-clockwise winding number ``W`` of ``1 + L`` (of ``det(I + L)`` for
        a MIMO loop).
    unstable_controller_poles : int
        ``P``, controller poles strictly outside the unit disk.
    circle_poles : int
        Controller poles on the unit circle (indented around).
    modulus_margin : float
        ``min |1 + L(e^{jωT})|`` over the data band of the grid (the inverse of the peak
        sensitivity); for MIMO ``min σ_min(I + L(e^{jωT}))``, the inverse of the peak
        of ``‖(I + L)⁻¹‖₂``. A small value means the verdict is fragile.
    approximate : bool
        The data did not cover the whole band or alias terms were extrapolated.
    reasons : list of str
        Why the check is approximate.
    omega : ndarray
        The data band's grid (rad/s).
    loop : ndarray, shape (N,) or (p, p, N)
        ``L(e^{jωT}) = P_d⁻ K`` on `omega` (SISO: 1-D).
    plant_unstable_poles : int
        ``P_P``, the plant's unstable poles counted (declared, else 0).
    plant_integrators : int
        The plant's integrators indented around.
    plant_zeros_at_origin : int
        The plant's zeros at ``s = 0`` (a controller integrator cancelling one is
        instability).
    cancellations : list of str
        The pole–zero cancellations on the circle found between plant and controller.
    extrapolated_below : float or None
        The frequency (rad/s) below which the contour used the plant's low-frequency
        asymptote (the data's lowest), None when the contour did not go below it.
    asymptote_error : float
        The estimated relative error of that asymptote.
    robust_margin : float
        ``min (|1 + L| − ε|L|)/(1 + |L|)`` over the contour, ``ε`` the data's estimated
        relative error (module notes); > 0: the count holds for every plant within it.
    contour_points : int
        Points of the whole contour (data band, the band below it, refinements).
    marginal_distance : float
        The distance to the circle within which a closed-loop pole is marginal.
    fit_spectral_radius : float or None
        The cross-check: spectral radius of the loop closed on the exact ZOH
        discretisation of a validated rational fit of the data (:func:`loop_check`
        with ``cross_check=True``); None when not made.
    """

    stable: bool | None
    winding: int
    unstable_controller_poles: int
    circle_poles: int
    modulus_margin: float
    approximate: bool
    reasons: list = field(default_factory=list)
    omega: NDArray = field(repr=False, default=None)
    loop: NDArray = field(repr=False, default=None)
    plant_unstable_poles: int = 0
    plant_integrators: int = 0
    winding_stable: bool = False
    verdict: str = "undecided"
    verdict_reasons: list = field(default_factory=list)
    plant_zeros_at_origin: int = 0
    cancellations: list = field(default_factory=list)
    extrapolated_below: float | None = None
    asymptote_error: float = 0.0
    robust_margin: float = float("nan")
    contour_points: int = 0
    marginal_distance: float = 0.0
    fit_spectral_radius: float | None = None

    def to_dict(self) -> dict:
        """The verdict and its figures as plain data (the grid and loop left out)."""
        return jsonable(
            {
                "stable": self.stable,
                "verdict": self.verdict,
                "verdict_reasons": list(self.verdict_reasons),
                "winding_stable": self.winding_stable,
                "winding": self.winding,
                "unstable_controller_poles": self.unstable_controller_poles,
                "circle_poles": self.circle_poles,
                "modulus_margin": self.modulus_margin,
                "approximate": self.approximate,
                "reasons": list(self.reasons),
                "plant_unstable_poles": self.plant_unstable_poles,
                "plant_integrators": self.plant_integrators,
                "plant_zeros_at_origin": self.plant_zeros_at_origin,
                "cancellations": list(self.cancellations),
                "extrapolated_below": self.extrapolated_below,
                "asymptote_error": self.asymptote_error,
                "robust_margin": self.robust_margin,
                "contour_points": self.contour_points,
                "marginal_distance": self.marginal_distance,
                "fit_spectral_radius": self.fit_spectral_radius,
            }
        )


def loop_check(
    data: FrequencyData,
    controller: ct.LTI,
    *,
    aliasing: int | str = "auto",
    n: int = defaults.LOOP_GRID,
    circle_tol: float = 1e-6,
    plant_discrete: FrequencyData | None = None,
    feedthrough: ArrayLike | None = None,
    cross_check: bool = False,
    facts: PlantFacts | None = None,
) -> LoopCheck:
    """Stability of the sampled-data loop from plant data (discrete Nyquist criterion).

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data; they should reach well beyond Nyquist so that the
        discrete plant is exact over the whole circle. Its ``unstable_poles``
        (declared, else 0), its integrators and its zeros at ``s = 0`` (low-frequency
        slope) enter the count; its ``std`` the robustness test.
    controller : control.TransferFunction or control.StateSpace
        Discrete controller, dt = T: SISO, or p × p for square p × p plant data
        (the generalised Nyquist criterion, see the module notes).
    aliasing : int or "auto", optional
        Alias terms of the discrete plant (see :func:`sampled_plant`).
    n : int, optional
        Grid size over ``(0, π/T)`` (:data:`hlddc_opt.defaults.LOOP_GRID`, the grid of
        a design's own check).
    circle_tol : float, optional
        Controller poles with ``||p| − 1| <= circle_tol`` are on the circle.
    plant_discrete : FrequencyData, optional
        The discrete plant on a grid covering ``(0, π/T)``, if already known
        (then `data` gives only the counts, the ``std`` and the lowest frequency;
        :func:`nyquist_check` takes the discrete plant alone).
    feedthrough : float, optional
        Known plant feedthrough ``P∞``.
    cross_check : bool, optional
        Also close the loop on the exact ZOH discretisation of a validated rational fit
        of the data (SISO, :func:`hlddc_opt.plant_facts`): its spectral radius is
        reported, and a fit whose loop is not stable (or marginal) makes a True None.
    facts : PlantFacts, optional
        :func:`hlddc_opt.plant_facts` of `data`, if already known (for the cross-check).

    Returns
    -------
    LoopCheck

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> chk = ho.loop_check(ex.measured_data(500), ex.tustin_note)
    >>> chk.stable, chk.winding, chk.unstable_controller_poles  # printed pole at 1.00039
    (True, 1, 1)
    """
    data = as_frequency_data(data, "data", continuous=True)
    check_discrete_model(controller, "controller")
    _check_controller_shape(check_square(data), controller)
    counts = {
        "plant_unstable": data.unstable_poles or 0,
        "plant_integrators": plant_integrators(data),
        "plant_zeros": plant_zeros_at_origin(data),
    }
    t = float(controller.dt)
    if plant_discrete is not None:
        pdd = as_frequency_data(plant_discrete, "plant_discrete", continuous=False)
        err = None
        if data.std is not None:
            err = 3.0 * np.interp(np.log(pdd.omega), np.log(data.omega), data.std)
        chk = nyquist_check(
            pdd, controller, circle_tol=circle_tol, error=err,
            marginal=marginal_distance(data.omega[0], t), **counts,
        )  # fmt: skip
    else:
        pd, reasons, rel = loop_plant(
            data, t, n=n, aliasing=aliasing, feedthrough=feedthrough, full_output=True
        )
        err = np.where(np.isfinite(rel), rel, 0.0)
        if data.std is not None:
            std = np.interp(np.log(pd.omega), np.log(data.omega), data.std)
            err = err + 3.0 * std
        chk = nyquist_check(
            pd, controller, circle_tol=circle_tol, reasons=reasons, error=err,
            marginal=marginal_distance(data.omega[0], t), **counts,
        )  # fmt: skip
    if cross_check and data.issiso:
        chk = _cross_checked(chk, data, controller, facts)
    return chk


def _closed_loop_radius(plant_d: ct.StateSpace, controller: ct.LTI) -> float:
    """Spectral radius of the loop ``u = −K y`` around a strictly proper discrete plant,
    every state of both kept (all four closed-loop maps)."""
    ap, bp, cp, _ = (
        np.asarray(x, dtype=float) for x in (plant_d.A, plant_d.B, plant_d.C, plant_d.D)
    )
    ak, bk, ck, dk = conditioned_realization(controller)
    a = np.block([[ap - bp @ dk @ cp, bp @ ck], [-bk @ cp, ak]])
    return float(np.max(np.abs(np.linalg.eigvals(a)))) if a.size else 0.0


def _cross_checked(
    chk: LoopCheck, data: FrequencyData, controller: ct.LTI, facts: PlantFacts | None
) -> LoopCheck:
    """The fit cross-check (module notes): the loop on a validated fit's exact ZOH plant."""
    facts = plant_facts(data) if facts is None else facts
    if facts.fit is None:
        return chk
    t = float(controller.dt)
    try:
        rho = _closed_loop_radius(discretize(facts.fit, t), controller)
    except (ValueError, np.linalg.LinAlgError):
        return chk
    out = replace(chk, fit_spectral_radius=rho)
    if chk.stable is True and rho >= 1.0 - chk.marginal_distance:
        why = (
            f"cross-check: the loop closed on a validated rational fit of the data "
            f"({facts.reason}) has spectral radius {rho:.6f}"
            + (" (>= 1)" if rho >= 1 else f" (within {chk.marginal_distance:.3g} of 1)")
        )
        out = replace(
            out, stable=None, verdict="undecided", verdict_reasons=[*chk.verdict_reasons, why]
        )
    return out


def _check_controller_shape(p: int, controller: ct.LTI) -> None:
    if (controller.noutputs, controller.ninputs) != (p, p):
        raise ValueError(
            f"`controller` must be {p}x{p} for a {p}x{p} plant, got "
            f"{controller.noutputs}x{controller.ninputs}."
        )


def _winding(f: NDArray, at_one: int, at_minus_one: int) -> float:
    """Counter-clockwise turns of ``f`` around 0 over the whole circle, from its values
    on the upper half (``f(conj z) = conj f(z)``), with `at_one` (`at_minus_one`)
    clockwise half turns along the outward indentation around the poles of the loop
    at ``z = 1`` (``z = −1``): near a pole of multiplicity m, ``L ~ c/(z − 1)^m`` and
    the indentation sweeps its phase by ``−mπ``."""

    def gap(angle: float, m: int) -> float:
        """Arc from the conjugate value to the value itself, through the axis (m = 0)
        or the indentation around a pole of multiplicity m (radians): the
        representative of the angle closest to ``−mπ``."""
        return angle - 2 * np.pi * round((angle + m * np.pi) / (2 * np.pi))

    # upper half circle, its mirror image, and the two arcs that close the contour
    total = 2 * np.sum(np.angle(f[1:] / f[:-1]))
    total += gap(2 * np.angle(f[0]), at_one)
    total += gap(-2 * np.angle(f[-1]), at_minus_one)
    return total / (2 * np.pi)


# ------------------------------------------------------------------ the contour
class _LowAsymptote:
    """Entry-wise ``P(z) ≈ (z − 1)^{−n}(c₀ + c₁(z − 1))`` from the lowest half-decade of
    `pd` (real ``c`` by least squares; ``n`` given, the plant's integrators less its zeros
    at ``s = 0``, or for MIMO the entry's log-log slope against ``|z − 1|``), and its estimated
    relative error at each point below the data: the next term, ``|c₂ u²/(c₀ + c₁ u)|``
    (``u = z − 1``, ``c₂`` from a three-term fit on twice as many points), plus the fit's
    own residual on its points."""

    def __init__(self, pd: FrequencyData, t: float, order: int | None = None) -> None:
        self.t = t
        w = pd.omega
        k = max(int(np.sum(w <= w[0] * 10**0.5)), min(8, w.size))  # the lowest half-decade
        u = np.exp(1j * w * t) - 1.0
        p, m = pd.shape
        self.n = np.zeros((p, m), dtype=int)
        self.c = np.zeros((p, m, 2))
        self.c2 = np.zeros((p, m))
        self.residual = 0.0
        for i in range(p):
            for j in range(m):
                h = pd.response[i, j]
                mag = np.abs(h[:k])
                if np.any(mag <= 0) or k < 3:
                    continue
                if order is None:  # the entry's own slope
                    slope = float(np.polyfit(np.log(np.abs(u[:k])), np.log(mag), 1)[0])
                    nij = round(-slope)
                else:  # the plant's integrators less its zeros at s = 0 (SISO)
                    nij = int(order)
                self.n[i, j] = nij
                self.c[i, j] = self._fit(h[:k], u[:k], nij, 2)
                k2 = min(2 * k, w.size)
                self.c2[i, j] = self._fit(h[:k2], u[:k2], nij, 3)[2] if k2 >= 4 else 0.0
                res = np.abs(self._eval(self.c[i, j], u[:k], nij) - h[:k]) / mag
                self.residual = max(self.residual, float(np.max(res)))

    @staticmethod
    def _fit(h: NDArray, u: NDArray, n: int, terms: int) -> NDArray:
        g = h * u**n
        basis = np.stack([u**q for q in range(terms)], axis=1) / np.abs(g)[:, None]
        rhs = g / np.abs(g)
        a = np.vstack([basis.real, basis.imag])
        b = np.concatenate([rhs.real, rhs.imag])
        return np.linalg.lstsq(a, b, rcond=None)[0]

    @staticmethod
    def _eval(c: NDArray, u: NDArray, n: int) -> NDArray:
        return (c[0] + c[1] * u) * u ** (-float(n))

    def __call__(self, omega: NDArray) -> tuple[NDArray, NDArray]:
        """Values (p, m, N) and relative error estimates (N,) at `omega`."""
        u = np.exp(1j * omega * self.t) - 1.0
        p, m = self.n.shape
        out = np.empty((p, m, omega.size), dtype=complex)
        err = np.full(omega.size, self.residual)
        for i in range(p):
            for j in range(m):
                c = self.c[i, j]
                out[i, j] = self._eval(c, u, int(self.n[i, j]))
                lead = np.maximum(np.abs(c[0] + c[1] * u), np.finfo(float).tiny)
                err = np.maximum(err, self.residual + np.abs(self.c2[i, j] * u**2) / lead)
        return out, err

    def error_at(self, omega: float) -> float:
        """The estimated relative error at `omega` (the largest below the data)."""
        return float(self(np.array([omega]))[1][0])


class _Contour:
    """The discrete plant on the contour: measured grid points, spline values between
    them, the low-frequency asymptote below them; and the error estimate of each."""

    def __init__(
        self, pd: FrequencyData, t: float, error: NDArray | None, order: int | None = None
    ) -> None:
        self.pd, self.t = pd, t
        self.w0 = float(pd.omega[0])
        self.low = _LowAsymptote(pd, t, order)
        self.error = None if error is None else np.asarray(error, dtype=float)
        self._splines = None

    def splines(self) -> list:
        if self._splines is None:
            p, m = self.pd.shape
            self._splines = [
                [_BodeSpline(self.pd.omega, self.pd.response[i, j]) for j in range(m)]
                for i in range(p)
            ]
        return self._splines

    def values(self, omega: NDArray) -> tuple[NDArray, NDArray]:
        """``P_d`` at `omega` (within ``(0, π/T)``) and the relative error estimate."""
        pd = self.pd
        p, m = pd.shape
        out = np.empty((p, m, omega.size), dtype=complex)
        err = np.zeros(omega.size)
        idx = np.clip(np.searchsorted(pd.omega, omega), 0, pd.nfreq - 1)
        exact = np.abs(pd.omega[idx] - omega) <= 1e-12 * omega
        below = omega < self.w0 * (1 - 1e-12)
        out[..., exact] = pd.response[..., idx[exact]]
        mid = ~exact & ~below
        if np.any(mid):
            sp = self.splines()
            wm = np.clip(omega[mid], pd.omega[0], pd.omega[-1])
            for i in range(p):
                for j in range(m):
                    out[i, j, mid] = sp[i][j](wm)
        if np.any(below):
            out[..., below], err[below] = self.low(omega[below])
        if self.error is not None:
            e = np.interp(omega, pd.omega, self.error)
            err[~below] = e[~below]
        return out, err


def _loop_values(
    contour: _Contour, controller: ct.LTI, omega: NDArray, siso: bool
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """``L``, ``f = 1 + L`` (``det(I + L)``), ``|L|`` (``‖L‖₂``) and the error at `omega`."""
    p_val, err = contour.values(omega)
    k = discrete_response(controller, omega)
    if siso:
        loop = p_val[0, 0] * k[0, 0]
        return loop, 1.0 + loop, np.abs(loop), err
    loop = np.einsum("ijn,jkn->ikn", p_val, k)
    rd = np.eye(loop.shape[0]) + np.moveaxis(loop, -1, 0)
    size = np.linalg.norm(np.moveaxis(loop, -1, 0), ord=2, axis=(1, 2))
    return loop, np.linalg.det(rd), size, err


def _near_circle(values: NDArray, width: float = 0.1) -> list[tuple[float, float]]:
    """(angle, distance to the circle) of the upper-half values within `width` of it."""
    out = []
    for v in np.atleast_1d(values):
        if v.imag >= 0 and abs(abs(v) - 1.0) < width and np.isfinite(v):
            out.append((float(np.angle(v)), abs(abs(v) - 1.0)))
    return out


def _contour_grid(
    pd: FrequencyData, t: float, features: list[tuple[float, float]], low_from: float
) -> NDArray:
    """The contour's frequencies: below the data from `low_from`, the data grid, and
    ``±8`` distances around each feature (angle, distance) near the circle."""
    w0 = float(pd.omega[0])
    parts = [pd.omega]
    if low_from < w0:
        decades = np.log10(w0 / low_from)
        parts.append(np.geomspace(low_from, w0, max(2, int(LOW_BAND_DENSITY * decades)))[:-1])
    top = float(pd.omega[-1])
    for ang, dist in features:
        d = max(dist, 1e-9)
        pts = (ang + d * np.linspace(-8, 8, 33)) / t
        parts.append(pts[(pts > low_from) & (pts < top)])
    return np.unique(np.concatenate(parts))


def _vanishes(contour: _Contour, theta: float, t: float) -> bool:
    """Whether ``P_d`` (SISO) vanishes at ``e^{jθ}``: the slope of ``log|P_d|`` against
    ``log|θ − θ_p|`` over points approaching it exceeds 1/2."""
    pd = contour.pd
    nyq = np.pi / t
    w_p = theta / t
    if w_p < pd.omega[0] or w_p > nyq * (1 + 1e-9):
        return False
    if w_p >= pd.omega[-1]:  # at the top of the band (z = −1): the last points
        if pd.omega[-1] < 0.99 * nyq:
            return False  # the data stop short of it: nothing is known there
        dist = nyq - pd.omega[-8:]
        h = pd.siso[-8:]
    else:
        span = max(w_p * 1e-3, 1e-9)
        offs = span * np.geomspace(1e-3, 1.0, 8)
        w = np.concatenate([w_p - offs, w_p + offs])
        w = w[(w >= pd.omega[0]) & (w <= pd.omega[-1])]
        dist = np.abs(w - w_p)
        h = contour.values(w)[0][0, 0]
    ok = (dist > 0) & (np.abs(h) > 0)
    if np.sum(ok) < 3:
        return False
    slope = np.polyfit(np.log(dist[ok]), np.log(np.abs(h[ok])), 1)[0]
    return bool(slope > 0.5)


def nyquist_check(
    plant_discrete: FrequencyData,
    controller: ct.LTI,
    *,
    circle_tol: float = 1e-6,
    reasons: list[str] | None = None,
    plant_unstable: int = 0,
    plant_integrators: int = 0,
    plant_zeros: int = 0,
    error: ArrayLike | None = None,
    marginal: float | None = None,
) -> LoopCheck:
    """The discrete Nyquist criterion on a discrete plant known over ``(0, π/T)``.

    ``Z = P_K + P_P − W``: closed-loop poles outside the unit disk, from the controller's
    poles outside it ``P_K``, the plant's ``P_P`` (`plant_unstable`) and the
    counter-clockwise winding ``W`` of ``1 + L``; the contour is indented outwards
    around the poles of ``L`` on the circle at ``z = ±1`` (controller poles there and
    the plant's integrators at ``z = 1``, less the zeros there). The verdict follows the
    rules of the module notes (the band below the data, the refined grid, robustness,
    cancellations on the circle, marginal poles).

    Parameters
    ----------
    plant_discrete : FrequencyData
        ``P_d⁻(e^{jωT})`` on a grid covering ``(0, π/T)`` (:func:`loop_plant`), SISO
        or square p × p.
    controller : control.TransferFunction or control.StateSpace
        Discrete controller, dt = T, of the plant's shape (MIMO: the generalised
        Nyquist criterion on ``det(I + L)``, see the module notes).
    circle_tol : float, optional
        Controller poles and zeros with ``||p| − 1| <= circle_tol`` are on the circle.
    reasons : list of str, optional
        Why the discrete plant is only approximate (from :func:`loop_plant`).
    plant_unstable : int, optional
        Plant poles in the open right half-plane (:attr:`FrequencyData.unstable_poles`).
    plant_integrators : int, optional
        Plant poles at ``s = 0`` (``z = 1``), from the data's low-frequency slope
        (:func:`hlddc_opt.plant_integrators`; for MIMO counted with multiplicity).
    plant_zeros : int, optional
        Plant zeros at ``s = 0`` (:func:`hlddc_opt.plant_zeros_at_origin`).
    error : array_like, optional
        Estimated relative error of `plant_discrete` on its grid (robustness test);
        default: not known (0).
    marginal : float, optional
        The marginal distance (default :func:`marginal_distance` of the grid's lowest
        frequency).

    Returns
    -------
    LoopCheck

    Examples
    --------
    A 2 × 2 loop: the plant of :func:`hlddc_opt.discretize` on the grid, a diagonal PI.

    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> from hlddc_opt.loop import loop_grid
    >>> G = ct.ss([[-1.0, 0.5], [0.3, -2.0]], np.eye(2), np.eye(2), np.zeros((2, 2)))
    >>> w = loop_grid(0.1, 1e-3)
    >>> pd = ho.FrequencyData.from_model(ho.discretize(G, 0.1), w)
    >>> K = ct.ss(np.eye(2), 0.1 * np.eye(2), np.eye(2), 1.2 * np.eye(2), 0.1)
    >>> chk = ho.nyquist_check(pd, K)
    >>> chk.stable, chk.circle_poles, chk.loop.shape
    (True, 2, (2, 2, 2000))
    """
    pd = as_frequency_data(plant_discrete, "plant_discrete", continuous=False)
    check_discrete_model(controller, "controller")
    T = float(controller.dt)
    nyq = np.pi / T
    reasons = list(reasons or [])
    w = pd.omega
    if w[0] > 1e-2 * nyq:
        reasons.append(f"the plant is not known below {w[0]:.4g} rad/s")
    if w[-1] < 0.99 * nyq and not reasons:
        reasons.append(f"the discrete plant stops at {w[-1]:.4g} rad/s, below Nyquist")
    siso = pd.issiso and controller.ninputs == controller.noutputs == 1
    if not siso:
        _check_controller_shape(check_square(pd, "plant_discrete"), controller)
    if error is not None:
        error = np.broadcast_to(np.asarray(error, dtype=float), w.shape)
    delta = marginal_distance(w[0], T) if marginal is None else float(marginal)
    poles = np.atleast_1d(ct.poles(controller)).astype(complex)
    zeros = np.atleast_1d(ct.zeros(controller)).astype(complex) if siso else np.zeros(0)
    zeros = zeros[np.isfinite(zeros)]
    on_circle = np.abs(np.abs(poles) - 1.0) <= circle_tol
    p_out = int(np.sum((np.abs(poles) > 1.0) & ~on_circle))
    n_circle = int(np.sum(on_circle))
    at_one = int(np.sum(on_circle & (np.abs(poles - 1.0) <= circle_tol)))
    at_minus_one = int(np.sum(on_circle & (np.abs(poles + 1.0) <= circle_tol)))
    zeros_one = int(np.sum(np.abs(zeros - 1.0) <= circle_tol))
    verdict_reasons: list[str] = []
    cancellations: list[str] = []
    if n_circle > at_one + at_minus_one:
        reasons.append("controller poles on the unit circle away from z = ±1")
    # internal stability: cancellations on the circle (module notes)
    if at_one and plant_zeros:
        cancellations.append(
            "the controller's pole at z = 1 (integrator) cancels the plant's zero at s = 0: "
            "a closed-loop pole at z = 1 (the plant cannot track a step; its control signal "
            "ramps)"
        )
    if zeros_one and plant_integrators:
        cancellations.append(
            "a controller zero at z = 1 cancels a plant integrator: a closed-loop pole at z = 1"
        )
    order = int(plant_integrators) - int(plant_zeros) if siso else None
    contour = _Contour(pd, T, error, order)
    if siso:
        for p in poles[on_circle & (np.abs(poles - 1.0) > circle_tol)]:
            if p.imag >= 0 and _vanishes(contour, float(np.angle(p)), T):
                cancellations.append(
                    f"the controller's pole on the circle at z = {p:.6g} cancels a zero of the "
                    "sampled plant there: a closed-loop pole on the unit circle"
                )
    net_one = at_one + int(plant_integrators) - int(plant_zeros) - zeros_one
    # the contour: below the data, the data band, refined around features near the circle
    features = _near_circle(np.concatenate([poles, zeros]))
    near_one = [abs(v - 1.0) for v in np.concatenate([poles, zeros]) if abs(v - 1.0) > circle_tol]
    theta_lo = 1e-3 * min([w[0] * T, *near_one])
    low_from = max(theta_lo / T, 1e-12 * nyq)
    grid = _contour_grid(pd, T, features, low_from)
    loop0, f, size, err = _loop_values(contour, controller, grid, siso)
    at_data = np.searchsorted(grid, w)  # the data grid is part of the contour
    loop_out = loop0[..., at_data]
    added = 0
    for _ in range(MAX_BISECTIONS):
        step = np.abs(np.angle(f[1:] / f[:-1]))
        bad = np.flatnonzero(step > np.pi / 4)
        if bad.size == 0 or added >= MAX_ADDED:
            break
        bad = bad[: MAX_ADDED - added]
        mids = 0.5 * (grid[bad] + grid[bad + 1])
        mids = mids[(mids > grid[bad]) & (mids < grid[bad + 1])]
        if mids.size == 0:
            break
        _, f_m, size_m, err_m = _loop_values(contour, controller, mids, siso)
        order = np.argsort(np.concatenate([grid, mids]), kind="stable")
        grid = np.concatenate([grid, mids])[order]
        f = np.concatenate([f, f_m])[order]
        size = np.concatenate([size, size_m])[order]
        err = np.concatenate([err, err_m])[order]
        added += mids.size
    step = np.abs(np.angle(f[1:] / f[:-1]))
    if np.any(step > np.pi / 2):
        i = int(np.argmax(step))
        verdict_reasons.append(
            f"the grid cannot resolve a fast turn of the loop near {grid[i]:.6g} rad/s "
            "(a closed-loop pole near the unit circle?)"
        )
    w_total = _winding(f, net_one, at_minus_one)
    winding = round(w_total)
    if abs(w_total - winding) > 0.05:
        reasons.append(f"winding number {w_total:.3f} is not close to an integer")
    robust = float(np.min((np.abs(f) - err * size) / (1.0 + size)))
    in_band = grid >= w[0] * (1 - 1e-12)
    if siso:
        margin = float(np.min(np.abs(f[in_band])))
    else:
        rd = np.eye(loop_out.shape[0]) + np.moveaxis(loop_out, -1, 0)
        margin = float(np.min(np.linalg.svd(rd, compute_uv=False)[:, -1]))
    winding_stable = bool(winding == p_out + int(plant_unstable))
    marginal_notes = _marginal_poles(contour, controller, siso, grid, f, size, err, delta)
    if plant_integrators:
        for zk in zeros[(np.abs(zeros - 1.0) > circle_tol) & (np.abs(zeros - 1.0) < delta)]:
            marginal_notes.append(
                f"a controller zero at z = {zk:.8g} next to the plant's integrator: a "
                f"closed-loop pole within {abs(zk - 1):.2g} of z = 1"
            )
    extrapolated = low_from < w[0] * (1 - 1e-12)
    if cancellations:
        stable, verdict = False, "unstable"
        verdict_reasons = [*cancellations, *verdict_reasons]
    elif reasons or verdict_reasons or robust <= 0:
        stable, verdict = None, "undecided"
        verdict_reasons = [*reasons, *verdict_reasons]
        if robust <= 0:
            verdict_reasons.append(
                "the count is not robust to the data's estimated error (|1 + L| <= ε|L| "
                "somewhere on the contour)"
            )
    elif not winding_stable:
        stable, verdict = False, "unstable"
        verdict_reasons = [
            f"winding {winding} against {p_out} controller and {int(plant_unstable)} plant "
            "pole(s) outside the unit circle"
        ]
    elif marginal_notes:
        stable, verdict = None, "marginal"
        verdict_reasons = [
            f"marginal: {note} (marginal distance {delta:.3g})" for note in marginal_notes
        ]
    else:
        stable, verdict = True, "stable"
    return LoopCheck(
        stable=stable,
        winding=int(winding),
        unstable_controller_poles=p_out,
        circle_poles=n_circle,
        modulus_margin=margin,
        approximate=bool(reasons),
        reasons=reasons,
        omega=w,
        loop=loop_out,
        plant_unstable_poles=int(plant_unstable),
        plant_integrators=int(plant_integrators),
        winding_stable=winding_stable,
        verdict=verdict,
        verdict_reasons=verdict_reasons,
        plant_zeros_at_origin=int(plant_zeros),
        cancellations=cancellations,
        extrapolated_below=float(w[0]) if extrapolated else None,
        asymptote_error=contour.low.error_at(w[0]) if extrapolated else 0.0,
        robust_margin=robust,
        contour_points=int(grid.size),
        marginal_distance=delta,
    )


def _marginal_poles(
    contour: _Contour,
    controller: ct.LTI,
    siso: bool,
    grid: NDArray,
    f: NDArray,
    size: NDArray,
    err: NDArray,
    delta: float,
) -> list[str]:
    """Closed-loop poles within `delta` of the circle, from the local minima of ``|f|``
    on the contour (the band below the data included): a Newton step ``z − f/f'``
    (``f' = (df/dθ)/(jz)``) from the minimum, confirmed on a stencil of the step's own
    size ``d``: ``arg f`` must turn by more than ``π/4`` between ``θ ± d`` (a zero of
    ``f`` at distance ``d`` turns it by about ``π/2``; noise does not), and the step from
    that stencil must land within `delta` of the circle too. Minima where
    ``|f| <= ε|L|`` are left to the robustness test."""
    t = contour.t
    mag = np.abs(f)
    lo, top = float(grid[0]), float(contour.pd.omega[-1])
    inner = (mag[1:-1] <= mag[:-2]) & (mag[1:-1] <= mag[2:])
    inner &= mag[1:-1] > (err * size)[1:-1]
    cands = []
    for i in np.flatnonzero(inner) + 1:
        theta = grid[[i - 1, i + 1]] * t
        dfd = (f[i + 1] - f[i - 1]) / (theta[1] - theta[0])
        if dfd != 0:
            cands.append((abs(f[i] / dfd), i))
    out = []
    for d, i in sorted(cands)[:50]:
        z = np.exp(1j * grid[i] * t)
        dfd = (f[i + 1] - f[i - 1]) / ((grid[i + 1] - grid[i - 1]) * t)
        if d >= 0.1 or abs(abs(z - f[i] * 1j * z / dfd) - 1.0) >= delta:
            continue
        pts = grid[i] + np.array([-d, d]) / t
        if pts[0] <= lo or pts[1] >= top:
            continue
        _, fs, _, _ = _loop_values(contour, controller, pts, siso)
        if abs(np.angle(fs[1] / fs[0])) <= np.pi / 4:
            continue
        est = z - f[i] * 1j * z / ((fs[1] - fs[0]) / (2 * d))
        if abs(abs(est) - 1.0) < delta:
            out.append(f"a closed-loop pole near z = {est:.6g} (|z| = {abs(est):.6f})")
    return out


def _plant_of(refined: object, controller: ct.LTI) -> FrequencyData | None:
    """The discrete plant of the refinement's own check, ``P_d⁻ = L K⁻¹`` on its grid
    (the same aliasing sum, not computed twice); None without one."""
    if not isinstance(refined, LoopCheck) or refined.omega is None or refined.loop is None:
        return None
    k = discrete_response(controller, refined.omega)
    if k.shape[0] == 1:
        if np.any(k[0, 0] == 0):
            return None
        return FrequencyData(refined.omega, refined.loop / k[0, 0], float(controller.dt))
    try:
        kinv = np.linalg.inv(np.moveaxis(k, -1, 0))
    except np.linalg.LinAlgError:  # a singular controller somewhere: sum the aliases again
        return None
    pd = np.moveaxis(np.einsum("nij,njk->nik", np.moveaxis(refined.loop, -1, 0), kinv), 0, -1)
    return FrequencyData(refined.omega, pd, float(controller.dt))


def design_loop_check(
    data: FrequencyData,
    controller: ct.StateSpace,
    method: str,
    refined: LoopCheck | bool | None,
    feedthrough: ArrayLike | None = None,
    plant_fit: ct.LTI | None = None,
    warn_approximate: bool = False,
    facts: PlantFacts | None = None,
) -> LoopCheck | None:
    """The data-based certificate of a design's loop (:func:`hlddc_opt.design`'s last step).

    The full :func:`loop_check` of the controller on the measured data (the band below
    the data, cancellations, robustness, marginal poles and, for SISO data, the
    cross-check on a validated rational fit), whatever the refinement's own check said:
    that one is the refinement's approximate loop condition (its raw count).

    Parameters
    ----------
    data : FrequencyData
        The measured plant data.
    controller : control.StateSpace
        The design's controller.
    method : str
        The design's method (for the messages).
    refined : LoopCheck, None or False
        The refinement's own check, None for a refinement without one, False for an
        unrefined (Loewner) design (for the advice of the messages).
    feedthrough : array_like, optional
        The plant's ``P(j∞)``.
    plant_fit : control.LTI, optional
        A rational fit of `data` already made (the denoising fit), for the plant facts
        (:func:`hlddc_opt.plant_facts`).
    warn_approximate : bool, optional
        Also warn when the verdict is None only because the data do not cover the band
        (they stop below Nyquist, or alias terms were extrapolated): the note's route
        (``target="note"``) asks for exactly that, and the refinement already warns
        about it (:class:`~hlddc_opt.LoopGuaranteeWarning`). Default False; every other
        reason for None (marginal, unresolved, not robust, a fit that disagrees,
        undeclared unstable poles) always warns.
    facts : PlantFacts, optional
        :func:`hlddc_opt.plant_facts` of `data`, if already made (e.g. by
        :func:`hlddc_opt.check_interpolation_conditions` at the start of the design);
        then `plant_fit` is not used.

    Returns
    -------
    LoopCheck or None
        None when the data cannot give the discrete plant.

    Raises
    ------
    DesignError
        The loop is not stable on the data and the plant has declared unstable poles.

    Warns
    -----
    UnstableLoopWarning
        The loop is not stable on the data (stable plant).
    LoopGuaranteeWarning
        Nothing certifies the loop (the verdict is None: the data cannot decide, or the
        loop is marginal; see `warn_approximate`).
    UnstablePlantWarning
        A validated rational fit of the data shows unstable poles that were not declared,
        or a number other than the declared one (:func:`hlddc_opt.compare_declared`).
    """
    if data.issiso:
        facts = plant_facts(data, plant_fit) if facts is None else facts
        msg = compare_declared(data, facts)
        if msg:
            warnings.warn(msg, UnstablePlantWarning, stacklevel=3)
    try:
        pd = _plant_of(refined, controller)
        chk = loop_check(
            data, controller, feedthrough=feedthrough, cross_check=facts is not None,
            facts=facts, plant_discrete=pd,
        )  # fmt: skip
    except ValueError:
        return None
    if facts is not None and data.unstable_poles is None and facts.unstable_poles.size:
        why = (
            f"the count assumed a stable plant, but a validated fit of the data shows "
            f"{facts.unstable_poles.size} unstable pole(s)"
        )
        chk = replace(chk, stable=None, verdict="undecided", verdict_reasons=[why])
    if chk.stable is False:
        msg = (
            f"the loop of this {method} design is not stable on the data (winding "
            f"{chk.winding}, {chk.unstable_controller_poles} controller and "
            f"{chk.plant_unstable_poles} plant pole(s) outside the unit circle"
            + ("; " + "; ".join(chk.cancellations) if chk.cancellations else "")
            + ")."
        )
        if data.unstable_poles:
            raise DesignError(msg + " Try method='convex' or a stabilising `initial=`.")
        advice = (
            " Refine it (method='convex' or 'nonlinear'), which constrains the loop."
            if refined is False
            else " The refinement's loop condition was off or approximate."
        )
        if chk.cancellations:
            advice = (
                " The reference must meet the plant's interpolation conditions "
                "(hlddc_opt.interpolation_conditions, hlddc_opt.admissible_reference)."
            )
        warnings.warn(msg + advice, UnstableLoopWarning, stacklevel=3)
    elif chk.stable is None and (warn_approximate or chk.verdict_reasons != chk.reasons):
        warnings.warn(
            f"nothing certifies the loop of this {method} design ({chk.verdict}): "
            + "; ".join(chk.verdict_reasons)
            + ". Check it on a model or with data covering the band.",
            LoopGuaranteeWarning,
            stacklevel=3,
        )
    return chk
