"""The discrete Nyquist count and its verdict: :func:`nyquist_check`, :class:`LoopCheck`.

The criterion, the MIMO generalisation and the verdict rules (the band below the
data, the refined grid, robustness to the data's error, cancellations on the circle,
marginal poles) are the notes of :mod:`hlddc_opt.loop`, which re-exports every public
name of this module; the contour itself is :mod:`hlddc_opt.loop._contour`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._json import jsonable
from .._models import check_discrete_model, model_zeros
from ..data import FrequencyData, as_frequency_data
from ..ideal import check_square
from ._contour import _Contour, _contour_grid, _loop_values, _near_circle, _vanishes, contour_for

__all__ = ["DATA_DECAY", "LoopCheck", "marginal_distance", "nyquist_check"]


#: ``c``: a pole decaying slower than ``c ω_min`` (``ω_min`` the data's lowest frequency)
#: has its dynamics below the data (the marginal distance, and the refinement's radius)
DATA_DECAY = 1.0


#: bisection rounds of the grid where ``arg(1 + L)`` steps by more than π/4
MAX_BISECTIONS = 16


#: most points the refinements may add
MAX_ADDED = 20_000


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
    """Result of :func:`loop_check` and :func:`nyquist_check` (rules: :mod:`hlddc_opt.loop`).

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
        relative error (:mod:`hlddc_opt.loop`); > 0: the count holds for every plant within it.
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
    rules of :mod:`hlddc_opt.loop` (the band below the data, the refined grid, robustness,
    cancellations on the circle, marginal poles).

    Parameters
    ----------
    plant_discrete : FrequencyData
        ``P_d⁻(e^{jωT})`` on a grid covering ``(0, π/T)`` (:func:`loop_plant`), SISO
        or square p × p.
    controller : control.TransferFunction or control.StateSpace
        Discrete controller, dt = T, of the plant's shape (MIMO: the generalised
        Nyquist criterion on ``det(I + L)``, see :mod:`hlddc_opt.loop`).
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
    ctl = _CircleFeatures(controller, circle_tol, siso)
    if ctl.n_circle > ctl.at_one + ctl.at_minus_one:
        reasons.append("controller poles on the unit circle away from z = ±1")
    order = int(plant_integrators) - int(plant_zeros) if siso else None
    contour = contour_for(pd, T, error, order)
    cancellations = _cancellations(contour, ctl, plant_integrators, plant_zeros)
    net_one = ctl.at_one + int(plant_integrators) - int(plant_zeros) - ctl.zeros_one
    low_from = _contour_start(ctl, float(w[0]), T)
    grid, loop_out, f, size, err = _refined_contour(contour, controller, ctl, siso, low_from)
    verdict_reasons: list[str] = []
    step = np.abs(np.angle(f[1:] / f[:-1]))
    if np.any(step > np.pi / 2):
        i = int(np.argmax(step))
        verdict_reasons.append(
            f"the grid cannot resolve a fast turn of the loop near {grid[i]:.6g} rad/s "
            "(a closed-loop pole near the unit circle?)"
        )
    w_total = _winding(f, net_one, ctl.at_minus_one)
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
    winding_stable = bool(winding == ctl.p_out + int(plant_unstable))
    marginal_notes = _marginal_poles(contour, controller, siso, grid, f, size, err, delta)
    if plant_integrators:
        zeros = ctl.zeros
        for zk in zeros[(np.abs(zeros - 1.0) > circle_tol) & (np.abs(zeros - 1.0) < delta)]:
            marginal_notes.append(
                f"a controller zero at z = {zk:.8g} next to the plant's integrator: a "
                f"closed-loop pole within {abs(zk - 1):.2g} of z = 1"
            )
    extrapolated = low_from < w[0] * (1 - 1e-12)
    stable, verdict, verdict_reasons = _verdict(
        cancellations, reasons, verdict_reasons, robust, winding_stable, marginal_notes,
        f"winding {winding} against {ctl.p_out} controller and {int(plant_unstable)} "
        "plant pole(s) outside the unit circle",
        delta,
    )  # fmt: skip
    return LoopCheck(
        stable=stable,
        winding=int(winding),
        unstable_controller_poles=ctl.p_out,
        circle_poles=ctl.n_circle,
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


def _verdict(
    cancellations: list[str],
    reasons: list[str],
    verdict_reasons: list[str],
    robust: float,
    winding_stable: bool,
    marginal_notes: list[str],
    count: str,
    delta: float,
) -> tuple[bool | None, str, list[str]]:
    """``(stable, verdict, verdict_reasons)`` by the rules of :mod:`hlddc_opt.loop`: a
    cancellation is instability; an approximate plant, an unresolved turn or a count not
    robust to the data's error leave it undecided; then the count (`count` says why it
    is wrong), then marginal poles."""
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
        verdict_reasons = [count]
    elif marginal_notes:
        stable, verdict = None, "marginal"
        verdict_reasons = [
            f"marginal: {note} (marginal distance {delta:.3g})" for note in marginal_notes
        ]
    else:
        stable, verdict = True, "stable"
    return stable, verdict, verdict_reasons


class _CircleFeatures:
    """The controller's poles and (SISO) zeros, and their counts on and outside the
    unit circle (within `circle_tol` of it: on it)."""

    def __init__(self, controller: ct.LTI, circle_tol: float, siso: bool) -> None:
        poles = np.atleast_1d(ct.poles(controller)).astype(complex)
        zeros = model_zeros(controller) if siso else np.zeros(0, dtype=complex)
        zeros = zeros[np.isfinite(zeros)]
        on_circle = np.abs(np.abs(poles) - 1.0) <= circle_tol
        self.poles, self.zeros, self.on_circle, self.tol = poles, zeros, on_circle, circle_tol
        self.p_out = int(np.sum((np.abs(poles) > 1.0) & ~on_circle))
        self.n_circle = int(np.sum(on_circle))
        self.at_one = int(np.sum(on_circle & (np.abs(poles - 1.0) <= circle_tol)))
        self.at_minus_one = int(np.sum(on_circle & (np.abs(poles + 1.0) <= circle_tol)))
        self.zeros_one = int(np.sum(np.abs(zeros - 1.0) <= circle_tol))
        self.siso = siso


def _cancellations(
    contour: _Contour, ctl: _CircleFeatures, plant_integrators: int, plant_zeros: int
) -> list[str]:
    """Internal stability: the cancellations on the circle (module notes)."""
    out = []
    if ctl.at_one and plant_zeros:
        out.append(
            "the controller's pole at z = 1 (integrator) cancels the plant's zero at s = 0: "
            "a closed-loop pole at z = 1 (the plant cannot track a step; its control signal "
            "ramps)"
        )
    if ctl.zeros_one and plant_integrators:
        out.append(
            "a controller zero at z = 1 cancels a plant integrator: a closed-loop pole at z = 1"
        )
    if ctl.siso:
        poles = ctl.poles
        for p in poles[ctl.on_circle & (np.abs(poles - 1.0) > ctl.tol)]:
            if p.imag >= 0 and _vanishes(contour, float(np.angle(p)), contour.t):
                out.append(
                    f"the controller's pole on the circle at z = {p:.6g} cancels a zero of the "
                    "sampled plant there: a closed-loop pole on the unit circle"
                )
    return out


def _contour_start(ctl: _CircleFeatures, w0: float, t: float) -> float:
    """Where the contour starts below the data: ``10⁻³`` below the nearest controller
    pole or zero to ``z = 1`` and below the data's lowest frequency `w0` (module notes)."""
    values = np.concatenate([ctl.poles, ctl.zeros])
    near_one = [abs(v - 1.0) for v in values if abs(v - 1.0) > ctl.tol]
    theta_lo = 1e-3 * min([w0 * t, *near_one])
    return max(theta_lo / t, 1e-12 * (np.pi / t))


def _refined_contour(
    contour: _Contour, controller: ct.LTI, ctl: _CircleFeatures, siso: bool, low_from: float
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """The contour's grid and, on it, ``f = 1 + L`` (``det(I + L)``), ``|L|`` and the
    error; with ``L`` on the data grid. Below the data from `low_from`, the data band,
    refined around features near the circle, then bisected where ``arg f`` steps by more
    than π/4."""
    pd, T = contour.pd, contour.t
    w = pd.omega
    features = _near_circle(np.concatenate([ctl.poles, ctl.zeros]))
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
    return grid, loop_out, f, size, err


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
