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
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import defaults
from ._json import PlainData
from ._memo import shared_call
from ._models import check_discrete_model, discrete_response
from .aliasing import _sampled
from .data import FrequencyData, as_frequency_data
from .exceptions import AliasingWarning, DesignError, UnstableLoopWarning, UnstablePlantWarning
from .ideal import check_square, plant_integrators, unstable_plant_poles

__all__ = [
    "LoopCheck",
    "design_loop_check",
    "loop_check",
    "loop_grid",
    "loop_plant",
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
) -> tuple[FrequencyData, list[str]]:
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

    Returns
    -------
    FrequencyData
        Discrete data on the grid, the data's shape (p, m, n).
    list of str
        Why a loop condition or check on them is only approximate (empty if exact).

    Notes
    -----
    Inside :func:`hlddc_opt._memo.sharing` (a sampling sweep) the plant of the same
    inputs is computed once: the designs and the checks of one period share it.
    """
    args = {"n": n, "aliasing": aliasing, "rtol": rtol, "feedthrough": feedthrough}
    pd, reasons = shared_call(_loop_plant, data, sampling_time, **args)
    return pd, list(reasons)


def _loop_plant(
    data: FrequencyData,
    sampling_time: float,
    *,
    n: int,
    aliasing: int | str,
    rtol: float,
    feedthrough,
) -> tuple[FrequencyData, list[str]]:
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
        # the spline's error estimate is not reported here: not computed
        pd, rep = _sampled(data, sampling_time, aliasing, w, feedthrough, rtol, errors=False)
    if caught or rep.extrapolated:
        reasons.append(
            f"alias terms up to {rep.highest_frequency:.4g} rad/s were taken from the fitted "
            "high-frequency asymptote beyond the data"
        )
    return pd, reasons


@dataclass(frozen=True, eq=False)
class LoopCheck(PlainData):
    """Result of :func:`loop_check`.

    Attributes
    ----------
    stable : bool
        ``W == P_K + P_P`` (closed loop stable).
    winding : int
        Counter-clockwise winding number ``W`` of ``1 + L`` (of ``det(I + L)`` for
        a MIMO loop).
    unstable_controller_poles : int
        ``P``, controller poles strictly outside the unit disk.
    circle_poles : int
        Controller poles on the unit circle (indented around).
    modulus_margin : float
        ``min |1 + L(e^{jωT})|`` over the grid (the inverse of the peak
        sensitivity); for MIMO ``min σ_min(I + L(e^{jωT}))``, the inverse of the peak
        of ``‖(I + L)⁻¹‖₂``. A small value means the verdict is fragile.
    approximate : bool
        The data did not cover the whole band or alias terms were extrapolated.
    reasons : list of str
        Why the check is approximate.
    omega : ndarray
        Grid (rad/s).
    loop : ndarray, shape (N,) or (p, p, N)
        ``L(e^{jωT}) = P_d⁻ K`` on the grid (SISO: 1-D).
    plant_unstable_poles : int
        ``P_P``, the plant's unstable poles counted (declared, else 0).
    plant_integrators : int
        The plant's integrators indented around.
    """

    _plain_skip = ("omega", "loop")

    stable: bool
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


def loop_check(
    data: FrequencyData,
    controller: ct.LTI,
    *,
    aliasing: int | str = "auto",
    n: int = defaults.LOOP_GRID,
    circle_tol: float = 1e-6,
    plant_discrete: FrequencyData | None = None,
) -> LoopCheck:
    """Stability of the sampled-data loop from plant data (discrete Nyquist criterion).

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data; they should reach well beyond Nyquist so that the
        discrete plant is exact over the whole circle. Its ``unstable_poles``
        (declared, else 0) and its integrators (low-frequency slope) enter the count.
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
        (then `data` is only validated; :func:`nyquist_check` takes the
        discrete plant alone).

    Returns
    -------
    LoopCheck

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> chk = ho.loop_check(ex.measured_data(500), ex.tustin_note)
    >>> bool(chk.stable), chk.winding, chk.unstable_controller_poles  # printed pole at 1.00039
    (True, 1, 1)
    """
    data = as_frequency_data(data, "data", continuous=True)
    check_discrete_model(controller, "controller")
    _check_controller_shape(check_square(data), controller)
    counts = {
        "plant_unstable": data.unstable_poles or 0,
        "plant_integrators": plant_integrators(data),
    }
    if plant_discrete is not None:
        return nyquist_check(plant_discrete, controller, circle_tol=circle_tol, **counts)
    pd, reasons = loop_plant(data, float(controller.dt), n=n, aliasing=aliasing)
    return nyquist_check(pd, controller, circle_tol=circle_tol, reasons=reasons, **counts)


def _check_controller_shape(p: int, controller: ct.LTI) -> None:
    if (controller.noutputs, controller.ninputs) != (p, p):
        raise ValueError(
            f"`controller` must be {p}x{p} for a {p}x{p} plant, got "
            f"{controller.noutputs}x{controller.ninputs}."
        )


def _return_difference(pd: FrequencyData, controller: ct.LTI) -> tuple[NDArray, NDArray, float]:
    """MIMO: ``L = P_d⁻ K`` (p, p, N), ``det(I + L)`` (N,) and ``min σ_min(I + L)``."""
    k = discrete_response(controller, pd.omega)
    loop = np.einsum("ijn,jkn->ikn", pd.response, k)
    rd = np.eye(loop.shape[0]) + np.moveaxis(loop, -1, 0)  # (N, p, p)
    margin = float(np.min(np.linalg.svd(rd, compute_uv=False)[:, -1]))
    return loop, np.linalg.det(rd), margin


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
) -> LoopCheck:
    """The discrete Nyquist criterion on a discrete plant known over ``(0, π/T)``.

    ``Z = P_K + P_P − W``: closed-loop poles outside the unit disk, from the controller's
    poles outside it ``P_K``, the plant's ``P_P`` (`plant_unstable`) and the
    counter-clockwise winding ``W`` of ``1 + L``; the contour is indented outwards
    around the poles of ``L`` on the circle at ``z = ±1`` (controller poles there and
    the plant's integrators at ``z = 1``).

    Parameters
    ----------
    plant_discrete : FrequencyData
        ``P_d⁻(e^{jωT})`` on a grid covering ``(0, π/T)`` (:func:`loop_plant`), SISO
        or square p × p.
    controller : control.TransferFunction or control.StateSpace
        Discrete controller, dt = T, of the plant's shape (MIMO: the generalised
        Nyquist criterion on ``det(I + L)``, see the module notes).
    circle_tol : float, optional
        Controller poles with ``||p| − 1| <= circle_tol`` are on the circle.
    reasons : list of str, optional
        Why the discrete plant is only approximate (from :func:`loop_plant`).
    plant_unstable : int, optional
        Plant poles in the open right half-plane (:attr:`FrequencyData.unstable_poles`).
    plant_integrators : int, optional
        Plant poles at ``s = 0`` (``z = 1``), from the data's low-frequency slope
        (:func:`hlddc_opt.plant_integrators`; for MIMO counted with multiplicity).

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
    >>> bool(chk.stable), chk.circle_poles, chk.loop.shape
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
    if pd.issiso and controller.ninputs == controller.noutputs == 1:
        L = pd.siso * discrete_response(controller, w)[0, 0]
        f = 1.0 + L
        margin = float(np.min(np.abs(f)))
    else:
        _check_controller_shape(check_square(pd, "plant_discrete"), controller)
        L, f, margin = _return_difference(pd, controller)
    poles = np.atleast_1d(ct.poles(controller))
    on_circle = np.abs(np.abs(poles) - 1.0) <= circle_tol
    p_out = int(np.sum((np.abs(poles) > 1.0) & ~on_circle))
    n_circle = int(np.sum(on_circle))
    at_one = int(np.sum(on_circle & (np.abs(poles - 1.0) <= circle_tol)))
    at_minus_one = int(np.sum(on_circle & (np.abs(poles + 1.0) <= circle_tol)))
    if n_circle > at_one + at_minus_one:
        reasons.append("controller poles on the unit circle away from z = ±1")
    w_total = _winding(f, at_one + int(plant_integrators), at_minus_one)
    winding = round(w_total)
    if abs(w_total - winding) > 0.05:
        reasons.append(f"winding number {w_total:.3f} is not close to an integer")
    return LoopCheck(
        stable=bool(winding == p_out + int(plant_unstable)),
        winding=int(winding),
        unstable_controller_poles=p_out,
        circle_poles=n_circle,
        modulus_margin=margin,
        approximate=bool(reasons),
        reasons=reasons,
        omega=w,
        loop=L,
        plant_unstable_poles=int(plant_unstable),
        plant_integrators=int(plant_integrators),
    )


def design_loop_check(
    data: FrequencyData,
    controller: ct.StateSpace,
    method: str,
    refined: LoopCheck | bool | None,
    feedthrough: ArrayLike | None = None,
    plant_fit: ct.LTI | None = None,
) -> LoopCheck | None:
    """The data-based check of a design's loop (:func:`hlddc_opt.design`'s last step).

    Parameters
    ----------
    data : FrequencyData
        The measured plant data.
    controller : control.StateSpace
        The design's controller.
    method : str
        The design's method (for the messages).
    refined : LoopCheck, None or False
        The refinement's own check (used as it is), None for a refinement without
        one, False for an unrefined (Loewner) design.
    feedthrough : array_like, optional
        The plant's ``P(j∞)``.
    plant_fit : control.LTI, optional
        A rational fit of `data` already made (the denoising fit), for the check of
        undeclared unstable poles (:func:`~hlddc_opt.ideal.unstable_plant_poles`).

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
    UnstablePlantWarning
        A rational fit of the data shows unstable poles that were not declared.
    """
    if data.unstable_poles is None:
        poles = unstable_plant_poles(data.thin(2000), plant_fit)
        if poles.size:
            warnings.warn(
                f"a rational fit of the plant data shows {poles.size} unstable pole(s) at "
                f"{np.round(poles, 4).tolist()} rad/s; the stability checks assume a stable "
                f"plant: declare them with FrequencyData(..., unstable_poles={poles.size}).",
                UnstablePlantWarning,
                stacklevel=3,
            )
    if isinstance(refined, LoopCheck):
        chk = refined
    else:
        try:
            pd, reasons = loop_plant(data, float(controller.dt), feedthrough=feedthrough)
        except ValueError:
            return None
        chk = nyquist_check(
            pd,
            controller,
            reasons=reasons,
            plant_unstable=data.unstable_poles or 0,
            plant_integrators=plant_integrators(data),
        )
    if not chk.stable:
        msg = (
            f"the loop of this {method} design is not stable on the data (winding "
            f"{chk.winding}, {chk.unstable_controller_poles} controller and "
            f"{chk.plant_unstable_poles} plant pole(s) outside the unit circle"
            + ("; the check is approximate: " + "; ".join(chk.reasons) if chk.approximate else "")
            + ")."
        )
        if data.unstable_poles:
            raise DesignError(msg + " Try method='convex' or a stabilising `initial=`.")
        advice = (
            " Refine it (method='convex' or 'nonlinear'), which constrains the loop."
            if refined is False
            else " The refinement's loop condition was off (loop=False)."
        )
        warnings.warn(msg + advice, UnstableLoopWarning, stacklevel=3)
    return chk
