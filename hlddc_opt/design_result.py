"""The result of a design: :class:`DesignResult`, and :class:`PlantResult` for each
plant of a design over several data sets (issue 20)."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import control as ct
import numpy as np
from numpy.typing import NDArray

from ._json import jsonable
from .aliasing import AliasingReport
from .data import FrequencyData
from .denoise import DenoiseReport
from .exceptions import (
    MIMONotImplementedError,
)
from .ideal import IntegralAction
from .loop import LoopCheck
from .loop_margins import Margins, margins
from .refine.result import RefinementResult
from .route import LoewnerRoute
from .tracking import TrackingPrediction, tracking_ise

__all__ = ["DesignResult", "PlantResult"]


@dataclass(frozen=True, eq=False)
class PlantResult:
    """One plant of a design (one data set): its loop checked on its data, its target
    error, and, computed when asked for, its margins and its tracking ISE.

    Attributes
    ----------
    data : FrequencyData
        The plant data as given (measured).
    loop_check : LoopCheck or None
        The loop checked on them (:func:`hlddc_opt.loop_check`'s certificate).
    error : ndarray
        Relative interpolation error on this plant's target grid.
    denoise : DenoiseReport or None
        Whether the design used the data's fit.
    controller : control.LTI
        The design's controller.
    reference : control.LTI
        The reference model.
    feedthrough : array_like or None
        The plant's known ``P∞``.
    target : FrequencyData or None
        This plant's target data ``Ψ_i`` (on its own grid; :attr:`error` is measured
        on it).
    margins : Margins
        (property) Gain, phase, modulus and delay margins of the loop on these data
        (:func:`hlddc_opt.margins`; computed once, when first asked for).
    tracking : TrackingPrediction or None
        (property) The step-tracking ISE predicted from these data.
    """

    data: FrequencyData = field(repr=False)
    loop_check: LoopCheck | None = field(repr=False)
    error: NDArray = field(repr=False)
    denoise: DenoiseReport | None = field(default=None, repr=False)
    controller: ct.LTI = field(default=None, repr=False)
    reference: ct.LTI = field(default=None, repr=False)
    feedthrough: Any = field(default=None, repr=False)
    target: FrequencyData | None = field(default=None, repr=False)

    @cached_property
    def margins(self) -> Margins:
        """The loop's margins on these data (:func:`hlddc_opt.margins`)."""
        return margins(self.data, self.controller, feedthrough=self.feedthrough)

    @cached_property
    def tracking(self) -> TrackingPrediction | None:
        """The step-tracking ISE predicted from these data (None when they cannot give
        it: data below Nyquist, ``M(0) != 1``, MIMO)."""
        try:
            return tracking_ise(self.data, self.reference, self.controller)
        except (ValueError, MIMONotImplementedError):
            return None

    def to_dict(self) -> dict:
        """The plant's loop, error, margins and tracking ISE as plain data."""
        tr = self.tracking
        return jsonable(
            {
                "loop_check": None if self.loop_check is None else self.loop_check.to_dict(),
                "interpolation_error": {
                    "max": float(np.max(self.error)),
                    "median": float(np.median(self.error)),
                },
                "denoise": None if self.denoise is None else self.denoise.to_dict(),
                "margins": self.margins.to_dict(),
                "tracking_ise": None if tr is None else tr.ise,
            }
        )


@dataclass(frozen=True, eq=False)
class DesignResult:
    """A discrete controller and how it was obtained.

    Attributes
    ----------
    controller : control.TransferFunction or control.StateSpace
        The controller ``K_d(z)``, dt = T: a transfer function with a monic
        denominator (SISO), a p × p state space (square MIMO, the same object as
        :attr:`system`: MIMO transfer functions need slycot for conversions).
    system : control.StateSpace
        The same controller as computed (better conditioned than the TF).
    method : str
        ``"loewner"``, ``"convex"`` or ``"nonlinear"``.
    sampling_time : float
    order : int
        McMillan degree of the controller.
    target : FrequencyData
        Ideal controller data ``Ψ_i`` on ``e^{jω_iT}``.
    plant_discrete : FrequencyData
        The discrete plant used for the target (``P R`` for the note's formula).
    error : ndarray, shape (N,)
        Relative interpolation error ``|K(z_i) − Ψ_i|/|Ψ_i|``.
    loewner : LoewnerRoute
        Loewner fit, stable projection and reduction of the initial design.
    integral_action : IntegralAction
        The integrators of the ideal controller, and why.
    initial : control.TransferFunction or control.StateSpace
        The controller the refinement started from (the Loewner design or the
        user's ``initial``); the controller itself for ``method="loewner"``
        (a state space for MIMO, as :attr:`controller`).
    refinement : RefinementResult or None
        The refinement's story for convex/nonlinear.
    aliasing : AliasingReport
        How the discrete plant was obtained.
    options : dict
        The options used.
    data_usage : dict
        Which data frequencies fed the target and which the aliasing terms.
    plant_data : FrequencyData
        The plant data as given (measured).
    reference : control.LTI
        The reference model.
    denoise : DenoiseReport or None
        Whether the design used the data's rational fit instead of the data, and why
        (None with ``denoise=False``).
    tracking : TrackingPrediction or None
        (property) The step-tracking ISE predicted from the data.
    loop_check : LoopCheck or None
        The loop checked from the data (discrete Nyquist criterion, the plant's
        declared unstable poles and its integrators counted); None when the data
        cannot give one. With several data sets, the worst plant's.
    design_time : float
        Wall-clock time of the design (s).
    plants : tuple of PlantResult
        Per data set: its loop check, its target error, its margins and tracking ISE
        (one for a single data set).
    """

    controller: ct.TransferFunction | ct.StateSpace = field(repr=False)
    system: ct.StateSpace = field(repr=False)
    method: str
    sampling_time: float
    order: int
    target: FrequencyData = field(repr=False)
    plant_discrete: FrequencyData = field(repr=False)
    error: NDArray = field(repr=False)
    loewner: LoewnerRoute = field(repr=False)
    integral_action: IntegralAction = field(repr=False)
    initial: ct.TransferFunction | ct.StateSpace = field(repr=False)
    refinement: RefinementResult | None = field(repr=False)
    aliasing: AliasingReport = field(repr=False)
    options: dict = field(repr=False)
    data_usage: dict = field(repr=False)
    loop_check: LoopCheck | None = field(repr=False)
    design_time: float
    plant_data: FrequencyData | None = field(default=None, repr=False)
    reference: ct.LTI | None = field(default=None, repr=False)
    denoise: DenoiseReport | None = field(default=None, repr=False)
    plants: tuple = field(default=(), repr=False)

    @cached_property
    def tracking(self) -> TrackingPrediction | None:
        """The loop's step-tracking ISE predicted from the data alone (computed once).

        :func:`hlddc_opt.tracking_ise` of the controller on the design's plant data;
        None when the data cannot give it (they stop below Nyquist, or ``M(0) != 1``,
        or the loop is MIMO, which :func:`hlddc_opt.tracking_ise` does not handle).
        """
        if self.plant_data is None or self.reference is None:
            return None
        try:
            return tracking_ise(self.plant_data, self.reference, self.controller)
        except (ValueError, MIMONotImplementedError):
            return None

    @property
    def max_error(self) -> float:
        """Largest relative interpolation error on the target grid."""
        return float(np.max(self.error))

    @property
    def median_error(self) -> float:
        """Median relative interpolation error on the target grid."""
        return float(np.median(self.error))

    @property
    def poles(self) -> NDArray[np.complex128]:
        """Controller poles."""
        return np.atleast_1d(ct.poles(self.system))

    @property
    def zeros(self) -> NDArray[np.complex128]:
        """Controller zeros."""
        return np.atleast_1d(ct.zeros(self.controller))

    @property
    def grid(self) -> NDArray[np.float64]:
        """Target frequencies (rad/s)."""
        return self.target.omega

    def to_dict(self) -> dict:
        """How the controller was obtained, as plain data (the report's design entry;
        JSON-serialisable: the initial controller as ``{"num", "den", "dt"}``)."""
        fit = self.loewner.fit
        proj = self.loewner.projection
        red = self.loewner.reduction
        ref = self.refinement
        return jsonable(
            {
                "method": self.method,
                "order": self.order,
                "sampling_time": self.sampling_time,
                "design_time": self.design_time,
                "options": self.options,
                "data_usage": self.data_usage,
                "grid": {
                    "points": int(self.target.nfreq),
                    "band": [float(self.target.omega[0]), float(self.target.omega[-1])],
                },
                "interpolation_error": {"max": self.max_error, "median": self.median_error},
                "aliasing": self.aliasing.to_dict(),
                "loewner": {
                    "rank": fit.rank,
                    "mcmillan_degree": fit.mcmillan_degree,
                    "order": fit.order,
                    "descriptor_order": fit.descriptor_order,
                    "feedthrough_rank": fit.feedthrough_rank,
                    "tol": fit.tol,
                    "e_condition": fit.e_condition,
                    "singular_values": np.asarray(fit.singular_values),
                },
                "stable_projection": {
                    "stable_poles": proj.stable_poles,
                    "marginal_poles": proj.marginal_poles,
                    "unstable_poles": proj.unstable_poles,
                    "max_error": proj.max_error,
                    "median_error": proj.median_error,
                },
                "reduction": None
                if red is None
                else {"order": red.order, "error_bound": red.error_bound},
                "initial_controller": self.initial,
                "refinement": None
                if ref is None
                else {"type": type(ref).__name__, **ref.to_dict()},
                "denoise": None if self.denoise is None else self.denoise.to_dict(),
                "loop_check": None if self.loop_check is None else self.loop_check.to_dict(),
            }
        )

    def __repr__(self) -> str:
        return (
            f"DesignResult(method={self.method!r}, order={self.order}, T={self.sampling_time:g}, "
            f"max_error={self.max_error:.3g}, median_error={self.median_error:.3g}, "
            f"pole_radius={np.max(np.abs(self.poles)) if self.poles.size else 0:.4f})"
        )
