"""Controller designs: L-DDC, the Tustin baseline and the hybrid design.

``design`` is Algorithm 1 of the note completed as the note suggests: Loewner
interpolant of the ideal discrete data (kdjwinterp), projection onto the stable
part (discrete, causal constants kept, integrator kept as a marginal mode) and
balanced truncation to the requested order. ``method="convex"`` and
``method="nonlinear"`` refine that controller at fixed order under explicit
stability constraints (:mod:`hlddc_opt.refine`).

Every step is a function of the layer below; nothing here is called back by them.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import Any, Literal

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._models import check_positive_int, check_same_dt, to_transfer_function
from .aliasing import AliasingReport
from .data import FrequencyData, as_frequency_data, check_sampling_time
from .exceptions import MIMONotImplementedError
from .ideal import check_grid, check_reference, ideal_continuous, ideal_discrete
from .interpolation import DEFAULT_TOL, Loewner, LoewnerFit
from .reduction import ReductionResult, balanced_truncation
from .refine import RefinementResult, RefineOptions, refine
from .stability import DEFAULT_MARGINAL_TOL, ProjectionResult, stable_projection

__all__ = ["DesignResult", "LoewnerRoute", "design", "design_lddc", "tustin_baseline"]

Method = Literal["loewner", "convex", "nonlinear"]
METHODS = ("loewner", "convex", "nonlinear")


def _check_order(order: Any) -> int | None:
    return check_positive_int(order, "order", none=True)


@dataclass(frozen=True, eq=False)
class LoewnerRoute:
    """The three steps of the note's route and their diagnostics.

    Attributes
    ----------
    fit : LoewnerFit
        The full-order Loewner interpolant.
    projection : ProjectionResult
        Its stable projection.
    reduction : ReductionResult or None
        The balanced truncation to the requested order (None when not needed).
    system : control.StateSpace
        The resulting controller.
    """

    fit: LoewnerFit
    projection: ProjectionResult
    reduction: ReductionResult | None
    system: ct.StateSpace = field(repr=False)


def _loewner_route(
    target: FrequencyData,
    order: int | None,
    tol: float,
    marginal_tol: float,
) -> LoewnerRoute:
    """Loewner interpolant (order from the SVD), stable projection, reduction to `order`.

    When the stable part has fewer states than `order`, it is kept as it is: the
    data do not support more (the result's order says so).
    """
    lw = Loewner(target)
    fit = lw.fit(None, tol=tol)
    if order is not None and order + fit.feedthrough_rank > lw.max_order:
        raise ValueError(
            f"`order` = {order} is larger than the data allow: {target.nfreq} frequencies "
            f"support at most {lw.max_order - fit.feedthrough_rank} states."
        )
    proj = stable_projection(fit.system, marginal_tol=marginal_tol, data=target)
    sys = proj.system
    red = None
    if order is not None and sys.nstates > order:
        red = balanced_truncation(sys, order, marginal_tol=marginal_tol, data=target)
        sys = red.system
    return LoewnerRoute(fit=fit, projection=proj, reduction=red, system=sys)


def design_lddc(
    data: FrequencyData,
    reference: ct.LTI,
    order: int | None = None,
    *,
    tol: float = DEFAULT_TOL,
    stabilize: bool = True,
    marginal_tol: float = DEFAULT_MARGINAL_TOL,
) -> ct.TransferFunction:
    """Continuous L-DDC controller: Loewner interpolant of ``K*(jω_i)``.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data.
    reference : control.TransferFunction or control.StateSpace
        Continuous reference model M.
    order : int, optional
        McMillan degree; default: found from the singular values at `tol`.
    tol : float, optional
        Relative singular-value tolerance.
    stabilize : bool, optional
        Project onto the stable part (integrator kept) and, with `order`,
        reduce by balanced truncation (default True).
    marginal_tol : float, optional
        Tolerance for marginal poles (the integrator).

    Returns
    -------
    control.TransferFunction
        Continuous controller (monic denominator).

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> K = ho.design_lddc(ex.data_lddc, ex.reference)
    >>> K.num[0][0].round(4).tolist(), K.den[0][0].round(4).tolist()
    ([0.5, 6.0, 10.01], [1.0, 2.0, 0.0])
    """
    order = _check_order(order)
    target = ideal_continuous(data, reference)
    if stabilize:
        sys = _loewner_route(target, order, tol, marginal_tol).system
    else:
        sys = Loewner(target).fit(order, tol=tol).system
    return to_transfer_function(sys)


def tustin_baseline(
    data: FrequencyData,
    reference: ct.LTI,
    sampling_time: float,
    order: int | None = None,
    *,
    tol: float = DEFAULT_TOL,
    marginal_tol: float = DEFAULT_MARGINAL_TOL,
) -> ct.TransferFunction:
    """The usual route: continuous L-DDC design, then Tustin discretisation.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data.
    reference : control.TransferFunction or control.StateSpace
        Continuous reference model M.
    sampling_time : float
        Sampling period T (s).
    order : int, optional
        McMillan degree of the continuous controller (stable projection and
        balanced truncation, see :func:`design_lddc`).
    tol : float, optional
        Relative singular-value tolerance of the Loewner step.
    marginal_tol : float, optional
        Tolerance for marginal poles (the integrator).

    Returns
    -------
    control.TransferFunction
        Discrete controller, dt = T.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> Kt = ho.tustin_baseline(ex.data_lddc, ex.reference, ex.sampling_time)
    >>> Kt.den[0][0].round(4).tolist()
    [1.0, -1.0526, 0.0526]
    """
    t = check_sampling_time(sampling_time)
    kc = design_lddc(data, reference, order, tol=tol, marginal_tol=marginal_tol)
    return to_transfer_function(ct.c2d(kc, t, "tustin"))


@dataclass(frozen=True, eq=False)
class DesignResult:
    """A discrete controller and how it was obtained.

    Attributes
    ----------
    controller : control.TransferFunction
        The controller ``K_d(z)``, dt = T, monic denominator.
    system : control.StateSpace
        The same controller as computed (better conditioned than the TF);
        ``state_space`` is its former name.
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
    initial : control.TransferFunction
        The controller the refinement started from (the Loewner design or the
        user's ``initial``); the controller itself for ``method="loewner"``.
    refinement : RefinementResult or None
        The refinement's story for convex/nonlinear.
    aliasing : AliasingReport
        How the discrete plant was obtained.
    options : dict
        The options used.
    data_usage : dict
        Which data frequencies fed the target and which the aliasing terms.
    design_time : float
        Wall-clock time of the design (s).
    """

    controller: ct.TransferFunction = field(repr=False)
    system: ct.StateSpace = field(repr=False)
    method: str
    sampling_time: float
    order: int
    target: FrequencyData = field(repr=False)
    plant_discrete: FrequencyData = field(repr=False)
    error: NDArray = field(repr=False)
    loewner: LoewnerRoute = field(repr=False)
    initial: ct.TransferFunction = field(repr=False)
    refinement: RefinementResult | None = field(repr=False)
    aliasing: AliasingReport = field(repr=False)
    options: dict = field(repr=False)
    data_usage: dict = field(repr=False)
    design_time: float

    @property
    def state_space(self) -> ct.StateSpace:
        """Former name of :attr:`system` (deprecated)."""
        warnings.warn(
            "DesignResult.state_space is deprecated; use DesignResult.system.",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.system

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
        """How the controller was obtained, as plain data (the report's design entry)."""
        fit = self.loewner.fit
        proj = self.loewner.projection
        red = self.loewner.reduction
        ref = self.refinement
        return {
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
            "refinement": None if ref is None else {"type": type(ref).__name__, **ref.to_dict()},
        }

    def __repr__(self) -> str:
        return (
            f"DesignResult(method={self.method!r}, order={self.order}, T={self.sampling_time:g}, "
            f"max_error={self.max_error:.3g}, median_error={self.median_error:.3g}, "
            f"pole_radius={np.max(np.abs(self.poles)) if self.poles.size else 0:.4f})"
        )


def _resolve_grid(
    data: FrequencyData, grid: ArrayLike | None, t: float, aliasing: int | str
) -> tuple[NDArray, dict]:
    nyq = np.pi / t
    if grid is None:
        if aliasing == 0:
            if data.omega[-1] >= nyq:
                raise ValueError(
                    f"`data` has {int(np.sum(data.omega >= nyq))} frequencies at or above the "
                    f"Nyquist frequency π/T = {nyq:.6g} rad/s, which the note's formula "
                    "(aliasing=0) cannot use: pass `aliasing=` (>0 or 'auto') so they feed "
                    "the aliasing terms, or `grid=` for the target."
                )
            w = data.omega
        else:
            w = data.omega[data.omega < 0.95 * nyq]
            if w.size == 0:
                raise ValueError(
                    f"`data` has no frequency below 0.95 π/T = {0.95 * nyq:.6g} rad/s for the "
                    "target; pass `grid=`."
                )
    else:
        w = check_grid(grid, t)
    in_grid = np.isin(data.omega, w)
    usage = {
        "grid_from_data": int(np.sum(np.isin(w, data.omega))),
        "grid_interpolated": int(w.size - np.sum(np.isin(w, data.omega))),
        "data_on_grid": int(in_grid.sum()),
        "data_for_aliasing": int(0 if aliasing == 0 else data.nfreq),
        "data_unused": int(np.sum(~in_grid) if aliasing == 0 else 0),
        "data_band": (float(data.omega[0]), float(data.omega[-1])),
        "grid_band": (float(w[0]), float(w[-1])),
    }
    return w, usage


def design(
    data: FrequencyData,
    reference: ct.LTI,
    sampling_time: float,
    order: int | None = None,
    method: Method = "loewner",
    *,
    grid: ArrayLike | None = None,
    aliasing: int | str = 0,
    reference_sampling: Literal["note", "zoh"] = "note",
    feedthrough: ArrayLike | None = None,
    tol: float = DEFAULT_TOL,
    marginal_tol: float = DEFAULT_MARGINAL_TOL,
    initial: ct.LTI | None = None,
    **refine_options: Any,
) -> DesignResult:
    """Hybrid L-DDC design of a discrete controller (Algorithm 1 of the note).

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data ``P(jω)``. They may reach beyond the Nyquist
        frequency when `aliasing` is used: the target lives on `grid`, the rest
        feeds the aliasing terms.
    reference : control.TransferFunction or control.StateSpace
        Continuous, proper, stable reference model M.
    sampling_time : float
        Sampling period T > 0 (s).
    order : int, optional
        McMillan degree of the controller (integrator included); default: the
        order of the stable part of the Loewner interpolant.
    method : {"loewner", "convex", "nonlinear"}, optional
        ``"loewner"``: Loewner, stable projection, balanced truncation (the
        note). ``"convex"`` (cvxpy + Clarabel) and ``"nonlinear"`` (CasADi +
        IPOPT) refine it at fixed order under stability constraints, see
        :func:`hlddc_opt.refine.refine`, whose keyword options
        (``integrator``, ``weight``, ``stability_radius``, ``loop`` ...) are
        accepted here.
    grid : array_like, optional
        Target frequencies (rad/s) below Nyquist. Default: the data's
        frequencies (all must be below Nyquist) for ``aliasing=0``, else the
        data's frequencies below ``0.95 π/T``.
    aliasing : int or "auto", optional
        Alias terms of the discrete plant (:func:`sampled_plant`); 0 (default)
        is the note's formula.
    reference_sampling : {"note", "zoh"}, optional
        ``M(jω)`` as in the note (default) or the ZOH-sampled reference.
    feedthrough : float, optional
        Known plant feedthrough ``P∞`` (default: estimated from the data).
    tol : float, optional
        Relative singular-value tolerance of the Loewner step.
    marginal_tol : float, optional
        Tolerance for marginal controller poles (the integrator).
    initial : control.LTI, optional
        Discrete controller (dt = T) to start the refinement from, instead of
        the Loewner design.
    **refine_options
        For ``method="convex"`` or ``"nonlinear"``: the fields of
        :class:`hlddc_opt.refine.RefineOptions` (``integrator``, ``weight``,
        ``stability_radius``, ``modulus_margin``, ``objective``, ``loop``,
        ``max_iter``, ``rtol``, ``solver_options`` ...).

    Returns
    -------
    DesignResult

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> res = ho.design(ex.data, ex.reference, ex.sampling_time, order=2)
    >>> res.order, res.controller.dt
    (2, 0.9)
    """
    t0 = time.perf_counter()
    data = as_frequency_data(data, "data", continuous=True)
    t = check_sampling_time(sampling_time)
    if not data.issiso:
        raise MIMONotImplementedError("design() handles SISO plants; `data` is MIMO.")
    check_reference(reference, data.shape[0])
    order = _check_order(order)
    if method not in METHODS:
        raise ValueError(f"`method` must be one of {METHODS}, got {method!r}.")
    if method == "loewner" and refine_options:
        raise TypeError(
            f"design(method='loewner') got refinement options {sorted(refine_options)}; "
            "they apply to method='convex' or 'nonlinear'."
        )
    opts = RefineOptions.from_kwargs("design()", **refine_options)
    if initial is not None:
        check_same_dt(initial, t, "initial")
    w, usage = _resolve_grid(data, grid, t, aliasing)
    target, info = ideal_discrete(
        data,
        reference,
        t,
        grid=w,
        aliasing=aliasing,
        reference_sampling=reference_sampling,
        feedthrough=feedthrough,
        full_output=True,
    )
    route = _loewner_route(target, order, tol, marginal_tol)
    sys = route.system
    refinement = None
    start = to_transfer_function(sys if initial is None else initial)
    if method != "loewner":

        def tustin() -> ct.TransferFunction:
            return tustin_baseline(data.thin(200), reference, t, order, tol=tol)

        centrals = [("loewner", sys), ("tustin", tustin)]
        if initial is not None:
            centrals.append(("initial", initial))
        refinement = refine(
            target,
            start,
            order=order if order is not None else sys.nstates,
            method=method,
            plant=data,
            plant_grid=info["plant"],
            reference_grid=info["reference"],
            reference=reference,
            centrals=centrals,
            feedthrough=feedthrough,
            options=opts,
        )
        sys = refinement.system
    options = {
        "method": method,
        "order": order,
        "grid_size": int(w.size),
        "aliasing": info["aliasing"].aliasing,
        "reference_sampling": reference_sampling,
        "feedthrough": None if feedthrough is None else np.asarray(feedthrough).tolist(),
        "tol": tol,
        "marginal_tol": marginal_tol,
        "initial": "user" if initial is not None else "loewner",
        **{k: v for k, v in refine_options.items() if k != "solver_options"},
    }
    system = sys if isinstance(sys, ct.StateSpace) else ct.ss(sys)
    return DesignResult(
        controller=to_transfer_function(sys),
        system=system,
        method=method,
        sampling_time=t,
        order=int(system.nstates),
        target=target,
        plant_discrete=info["plant"],
        error=target.relative_error(sys),
        loewner=route,
        initial=start,
        refinement=refinement,
        aliasing=info["aliasing"],
        options=options,
        data_usage=usage,
        design_time=time.perf_counter() - t0,
    )
