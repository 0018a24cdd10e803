"""Hard bounds on the loop from data: weights on the loop grid, and their exact check.

A robust design (issue 20) asks, on every plant's sampled-data loop up to Nyquist,

* ``|W1 S| <= 1`` (sensitivity, ``S = 1/(1 + P_d K)``),
* ``|W2 K S| <= 1`` (control effort),
* ``|W3 T| <= 1`` (complementary sensitivity, ``T = P_d K S``: robustness to a
  multiplicative uncertainty of size ``1/|W3|``),
* a delay margin ``τ``: the loop stays stable with an extra input delay ``θ <= τ``.

The refinement imposes them as second-order cones (:class:`~.problem.LoopBounds`); this
module gives their weights on a plant's loop grid and checks a controller against them
exactly. The delay margin is a ``W3`` bound: with ``P_d,θ`` the delayed aliasing sum of
the data (every alias term delayed, :mod:`hlddc_opt.loop_margins`), ``P_d,θ = P_d (1 + δ_θ)``
and the loop stays stable for every ``θ <= τ`` when ``|T| max_θ |δ_θ| < 1`` (small gain,
the Nyquist count continuous in ``θ``); the weight is ``max_θ |δ_θ|`` over
:data:`DELAY_SAMPLES` delays in ``(0, τ]``.
"""

from __future__ import annotations

import warnings
from typing import Any

import control as ct
import numpy as np
from numpy.typing import NDArray

from .._models import discrete_response, evaluate_model
from ..context import PlantContext
from ..exceptions import AliasingWarning, RefinementError
from ..loop_margins import _DataSource
from ..options import RefineOptions
from .problem import BOUND_TOL, BOUNDS, LoopBounds

__all__ = [
    "BOUNDS",
    "DELAY_SAMPLES",
    "check_integral_limits",
    "delay_weight",
    "loop_bounds",
    "weight_values",
]

#: delays sampled in (0, τ] for the delay-margin weight
DELAY_SAMPLES = 8


def weight_values(weight: Any, omega: NDArray, sampling_time: float, name: str) -> NDArray:
    """``|W|`` on the frequencies `omega` (rad/s).

    Parameters
    ----------
    weight : float, control.LTI, callable or array
        A constant, a continuous LTI (``W(jω)``), a discrete one (dt = T,
        ``W(e^{jωT})``), a callable of ω, or its values on `omega`.
    omega : ndarray
        Frequencies (rad/s).
    sampling_time : float
        T (s).
    name : str
        The option (for the messages).

    Returns
    -------
    ndarray

    Raises
    ------
    ValueError
        Values that are not finite, or an array of another length.
    """
    if isinstance(weight, ct.LTI):
        if weight.ninputs != 1 or weight.noutputs != 1:
            raise ValueError(
                f"`{name}` must be a SISO weight, got {weight.noutputs}x{weight.ninputs}."
            )
        if weight.isdtime(strict=True):
            vals = discrete_response(weight, omega)[0, 0]
        else:
            vals = evaluate_model(weight, 1j * np.asarray(omega))[0, 0]
    elif np.ndim(weight) == 0:
        vals = np.full(np.shape(omega), complex(weight))
    elif callable(weight):
        vals = np.asarray(weight(np.asarray(omega)), dtype=complex)
    else:
        vals = np.asarray(weight, dtype=complex)
        if vals.shape != np.shape(omega):
            raise ValueError(
                f"`{name}` given as an array must hold {np.size(omega)} values (the loop "
                f"grid), got {vals.size}."
            )
    vals = np.broadcast_to(np.abs(vals), np.shape(omega)).astype(float)
    if not np.all(np.isfinite(vals)):
        raise ValueError(f"`{name}` must be finite on the loop grid.")
    return vals


def delay_weight(
    plant: PlantContext, omega: NDArray, tau: float, *, delays: int = DELAY_SAMPLES
) -> NDArray:
    """``max_θ |P_d,θ/P_d − 1|`` over `delays` input delays ``θ`` in ``(0, τ]``.

    Parameters
    ----------
    plant : PlantContext
        The plant (its design data, sampling period and feedthrough).
    omega : ndarray
        The loop grid (rad/s).
    tau : float
        The delay margin asked for (s).
    delays : int, optional
        Delays sampled.

    Returns
    -------
    ndarray
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AliasingWarning)
        src = _DataSource(
            plant.data, plant.sampling_time, omega.size, "auto", 1e-6, plant.feedthrough
        )
    pd = src.at(omega)[0, 0]
    worst = np.zeros(omega.size)
    for theta in np.linspace(tau / delays, tau, delays):
        delayed = src.at(omega, np.array([theta]))[0, 0]
        worst = np.maximum(worst, np.abs(delayed / pd - 1.0))
    return worst


def loop_bounds(plant: PlantContext, options: RefineOptions, omega: NDArray) -> LoopBounds | None:
    """The bounds the options ask for, as weights on a plant's loop grid.

    Parameters
    ----------
    plant : PlantContext
        The plant.
    options : RefineOptions
        Resolved options (the ``*_weight`` and ``delay_margin`` fields).
    omega : ndarray
        The plant's loop grid (rad/s).

    Returns
    -------
    LoopBounds or None
        None when no bound is asked for.
    """
    t = plant.sampling_time
    values = {}
    names = {}
    for key, option, what in BOUNDS:
        w = getattr(options, option)
        if w is not None:
            values[key] = weight_values(w, omega, t, option)
            names[key] = what
    if options.delay_margin is not None:
        wd = delay_weight(plant, omega, float(options.delay_margin))
        values["complementary"] = np.maximum(values.get("complementary", 0.0), wd)
        names["complementary"] = (
            names.get("complementary", "") + " and " if "complementary" in names else ""
        ) + f"the delay margin {options.delay_margin:g} s (|δ_τ T|)"
    if not values:
        return None
    return LoopBounds(names=names, **values)


def check_integral_limits(
    bounds: LoopBounds | None,
    pd: Any,
    *,
    loop_integral: bool,
    controller_integral: bool,
    plant: int,
) -> None:
    """Refuse bounds that no loop with integral action meets at low frequency.

    With an integrator in the loop ``S → 0`` and ``T → 1`` as ``ω → 0``, and, when the
    integrator is the controller's (the plant has none), ``K S → 1/P_d(1)``: so
    ``|W3 T| <= 1`` needs ``|W3| <= 1`` and ``|W2 K S| <= 1`` needs ``|W2| <= |P_d|`` at
    the lowest loop frequency, whatever the controller.

    Parameters
    ----------
    bounds : LoopBounds or None
        The plant's bounds on its loop grid.
    pd : FrequencyData or None
        The plant's loop data (its lowest frequency is the limit's).
    loop_integral : bool
        The loop has an integrator (``T → 1``).
    controller_integral : bool
        The integrator is the controller's and the plant has none (``K S → 1/P_d``).
    plant : int
        The plant's index (for the message).

    Raises
    ------
    RefinementError
        A bound that the limit violates, named with the values.
    """
    if not bounds or pd is None or not loop_integral:
        return
    w0 = float(pd.omega[0])
    if bounds.complementary is not None and bounds.complementary[0] > BOUND_TOL:
        raise RefinementError(
            f"the bound {bounds.names['complementary']} <= 1 cannot hold on plant {plant}: "
            f"with integral action T -> 1 at low frequency, and |W3| = "
            f"{bounds.complementary[0]:.4g} > 1 at {w0:.4g} rad/s."
        )
    if controller_integral and bounds.control is not None:
        limit = bounds.control[0] / abs(pd.siso[0])
        if limit > BOUND_TOL:
            raise RefinementError(
                f"the bound {bounds.names['control']} <= 1 (`control_weight`) cannot hold on "
                f"plant {plant}: with the controller's integrator K S -> 1/P_d at low "
                f"frequency, |W2/P_d| = {limit:.4g} > 1 at {w0:.4g} rad/s (|1/P_d| = "
                f"{1 / abs(pd.siso[0]):.4g}); lower the weight there or drop the integrator."
            )
