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
from dataclasses import replace

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import defaults
from .._memo import shared_call
from .._models import check_discrete_model, discrete_response
from ..aliasing import _sampled
from ..data import FrequencyData, as_frequency_data
from ..exceptions import (
    AliasingWarning,
    DesignError,
    LoopGuaranteeWarning,
    UnstableLoopWarning,
    UnstablePlantWarning,
)
from ..ideal import check_square
from ..plant import (
    PlantFacts,
    compare_declared,
    plant_facts,
    plant_integrators,
    plant_zeros_at_origin,
)
from ..realization import conditioned_realization
from ..sampling import discretize
from ._nyquist import (
    DATA_DECAY,
    LoopCheck,
    _check_controller_shape,
    marginal_distance,
    nyquist_check,
)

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
    noise: float = 0.0,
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
    noise : float, optional
        Relative noise level of the data (:func:`sampled_plant`): ``"auto"`` stops at a
        fraction of it when that is above `rtol`.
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
    args = {"n": n, "aliasing": aliasing, "rtol": rtol, "feedthrough": feedthrough, "noise": noise}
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
    noise: float = 0.0,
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
        pd, rep = _sampled(
            data, sampling_time, aliasing, w, feedthrough, rtol, errors=errors, noise=noise
        )
    if caught or rep.extrapolated:
        reasons.append(
            f"alias terms up to {rep.highest_frequency:.4g} rad/s were taken from the fitted "
            "high-frequency asymptote beyond the data"
        )
    err = np.asarray(rep.relative_error, dtype=float) if errors else None
    return pd, reasons, err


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
    noise: float = 0.0,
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
    noise : float, optional
        Relative noise level of `data` (:func:`loop_plant`); the aliasing sum's estimated
        error, its truncation included, enters the robustness test whatever it is.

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
            data, t, n=n, aliasing=aliasing, feedthrough=feedthrough, noise=noise, full_output=True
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
    noise: float = 0.0,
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
    noise : float, optional
        Relative noise level of `data` (:func:`loop_check`).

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
        # the poles alone: the certificate's count and cross-check do not use the zeros
        facts = plant_facts(data, plant_fit, zeros=False) if facts is None else facts
        msg = compare_declared(data, facts)
        if msg:
            warnings.warn(msg, UnstablePlantWarning, stacklevel=3)
    try:
        pd = _plant_of(refined, controller)
        chk = loop_check(
            data, controller, feedthrough=feedthrough, cross_check=facts is not None,
            facts=facts, plant_discrete=pd, noise=noise,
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
