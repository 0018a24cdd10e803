"""What the SISO and MIMO backends of the refinement driver share.

A backend (:class:`~.siso.SisoRefinement`, :class:`~.mimo.MimoRefinement`) holds one
refinement's problem and does what depends on the controller's shape: the problem
(structure, objective terms, loop plant), the low-gain central, the iterations' state
class and the nonlinear model's module. The rest of a backend is written here once:
building it from the plants of a design context, deciding the integrator, accepting a
central candidate, running the convex iterations (:func:`.iterations.solve_iterations`)
and IPOPT, and the result's shape-dependent fields.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import control as ct
import numpy as np

from .. import defaults
from .._models import to_transfer_function
from ..context import PlantContext
from ..exceptions import MIMONotImplementedError, ResourceLimitError
from ..ideal import IntegralAction, needs_integrator
from ..options import RefineOptions
from .bounds import check_integral_limits
from .iterations import ConvexOutcome, Iterations, solve_iterations
from .plant_set import PlantSet
from .result import resolve_radius

__all__ = ["Backend", "use_integrator"]


def use_integrator(
    option: bool | str, action: IntegralAction | None, plant: PlantContext, channels: int
) -> bool:
    """Whether the structure fixes the integral action (``integrator`` resolved).

    Parameters
    ----------
    option : bool or "auto"
        The ``integrator`` option.
    action : IntegralAction or None
        The ideal controller's integrators (None without a reference and plant data).
    plant : PlantContext
        The plant (its target, when `action` is None: SISO data only).
    channels : int
        p: the MIMO structure fixes at most one integrator per channel.

    Returns
    -------
    bool

    Raises
    ------
    ValueError
        ``"auto"`` for a MIMO refinement without a reference and plant data, or an ideal
        controller with more integrators per channel than the MIMO structure holds.
    """
    if option != "auto":
        return bool(option)
    if action is None:
        if channels > 1:
            raise ValueError(
                "a MIMO refinement with integrator='auto' needs `plant` and `reference`."
            )
        return needs_integrator(target=plant.target)
    if channels > 1 and action.count > 1:
        raise ValueError(
            f"the ideal controller has {action.count} integrators per channel "
            f"({action.reason}); the MIMO refinement fixes at most one: use method='loewner'."
        )
    return action.count > 0


#: copies of the largest dense matrix a convex program holds (its rows normalised,
#: stacked, Clarabel's sparse form and factor), measured: 0.2 GB peak at order 50
COPIES = 8


def refinement_memory(
    order: int, channels: int, n_target: int, n_loop: int, n_plants: int, method: str
) -> float:
    """An upper estimate of the memory (bytes) of a refinement, before it is built.

    The convex program's constraint matrix dominates: ``(1 + p) p (n + 1)`` parameters
    (``p`` channels, order ``n``) against the objective's ``2 p² N_t`` rows, the
    controller condition's ``256 + 32 n + 60`` and the loop condition's ``9 (p + 1)²``
    rows for every fourth of ``N_loop`` points, per plant, in float64, :data:`COPIES`
    times; the nonlinear model adds CasADi's expression graph, about 100 bytes per
    parameter and point.

    Parameters
    ----------
    order, channels : int
        The controller's order and channels.
    n_target, n_loop, n_plants : int
        Target and loop frequencies, and plants.
    method : str
        ``"convex"`` or ``"nonlinear"``.

    Returns
    -------
    float
    """
    p = channels
    n_x = (1 + p) * p * (order + 1)
    rows = n_plants * (2 * p * p * n_target + 9 * (p + 1) ** 2 * (n_loop // 4 + 1))
    rows += 256 + 32 * order + 60
    out = 8.0 * n_x * rows * COPIES
    if method == "nonlinear":
        out += 100.0 * n_x * n_plants * (n_target + n_loop)
    return out


def check_memory(
    order: int, channels: int, plants: Sequence[PlantContext], options: Any, method: str
) -> None:
    """Raise :class:`~hlddc_opt.exceptions.ResourceLimitError` when
    :func:`refinement_memory` exceeds :data:`hlddc_opt.defaults.MEMORY_LIMIT`."""
    n_target = max(p.target.nfreq for p in plants)
    n_loop = int(options.loop_grid_size)
    need = refinement_memory(order, channels, n_target, n_loop, len(plants), method)
    limit = defaults.MEMORY_LIMIT
    if need > limit:
        raise ResourceLimitError(
            f"a {method} refinement of order {order} ({channels} channel(s), {n_target} "
            f"target and {n_loop} loop frequencies, {len(plants)} plant(s)) would need "
            f"about {need / 2**30:.1f} GiB, above the limit of {limit / 2**30:.3g} "
            "GiB (hlddc_opt.defaults.MEMORY_LIMIT): lower `order`, the data points or "
            "`loop_grid_size`."
        )


class Backend:
    """The shape-independent part of a refinement backend.

    Parameters
    ----------
    plants : sequence of PlantContext
        The plants of the design context (several: SISO only, one problem per plant in a
        :class:`~.plant_set.PlantSet`).
    initial : control.LTI
        The starting controller.
    order : int or None
        The order (None: that of `initial`).
    reference : control.LTI or None
        The reference model.
    action : IntegralAction or None
        The ideal controller's integrators.
    options : RefineOptions
        Resolved options.
    loop_on : bool
        Whether the loop condition is imposed.
    method : str
        ``"convex"`` or ``"nonlinear"``.
    tracking_base : int, optional
        Base points of the tracking objective (default: its own rule); the driver asks
        for more when the result's poles are slower than the quadrature resolves.
    """

    #: what the guarantees say of the integrator, the loop condition and its check
    integrator_note = ""
    condition_note = ""
    check_note = ""
    #: the class of the convex iterations' state, and the module of the nonlinear model
    iterations_class: type[Iterations] = Iterations
    nonlinear_module = ""

    def __init__(
        self,
        plants: Sequence[PlantContext],
        initial: ct.LTI,
        order: int | None,
        reference: ct.LTI | None,
        action: IntegralAction | None,
        options: RefineOptions,
        loop_on: bool,
        method: str,
        tracking_base: int | None = None,
    ) -> None:
        self.tracking_base = tracking_base
        self.plants, self.reference = tuple(plants), reference
        self.options, self.loop_on, self.method = options, loop_on, method
        plant = plants[0]
        self.channels = plant.target.shape[0]
        if len(plants) > 1 and self.channels > 1:
            raise MIMONotImplementedError(
                "a refinement for several MIMO plants is not available: give one data set "
                "(several SISO data sets are refined together)."
            )
        order = initial.nstates if order is None else order
        integrator = use_integrator(options.integrator, action, plant, self.channels)
        t = plant.sampling_time
        radius = min(
            resolve_radius(options.stability_radius, reference, t, p.data) for p in plants
        )
        check_memory(int(order), self.channels, plants, options, method)
        parts = [self.build(p, int(order), reference, integrator, radius) for p in plants]
        for i, (part, p) in enumerate(zip(parts, plants, strict=True)):
            check_integral_limits(
                getattr(part, "bounds", None),
                part.loop_plant,
                loop_integral=integrator or p.integrators > 0,
                controller_integral=integrator and p.integrators == 0,
                plant=i,
            )
        self.problem = parts[0] if len(parts) == 1 else PlantSet(tuple(parts), options.aggregate)

    def build(
        self,
        plant: PlantContext,
        order: int,
        reference: ct.LTI | None,
        integrator: bool,
        radius: float,
    ) -> Any:
        """The problem of one plant (the backend's)."""
        raise NotImplementedError

    def low_gain(self) -> Callable[[], ct.LTI] | None:
        """A low-gain central candidate, or None (the backend's)."""
        raise NotImplementedError

    def accepts(self, k: ct.LTI | None) -> ct.LTI | None:
        """A candidate central of the plant's shape (a p × p one as a state space), or
        None when it is missing or of another shape."""
        p = self.channels
        if k is None or (k.noutputs, k.ninputs) != (p, p):
            return None
        return k if p == 1 or isinstance(k, ct.StateSpace) else ct.ss(k)

    def convex(
        self,
        centrals: Iterable[tuple[str, ct.LTI]],
        initial: ct.LTI,
        *,
        best_initial: float,
        max_iter: int,
        rtol: float,
        modulus_margin: float,
        hard_margin: bool = False,
        solver_options: dict | None,
        exact_start: bool = False,
    ) -> ConvexOutcome:
        """The convex iterations from the first stabilising central that is feasible.

        Parameters
        ----------
        centrals : iterable of (name, controller)
            Stabilising controllers, in order.
        initial : control.LTI
            The starting controller (the first basis and linearisation).
        best_initial : float
            Objective of `initial` when admissible (nothing worse is returned).
        max_iter, rtol : int, float
            Stopping rules (:func:`.iterations.run_iterations`).
        modulus_margin : float
            Target of ``min σ_min(I + P_d K)``.
        hard_margin : bool, optional
            `modulus_margin` is the user's: imposed as asked, not lowered to the
            central's.
        solver_options : dict or None
            Clarabel options.
        exact_start : bool, optional
            `initial` is admissible and exact to the rounding level: nothing is solved
            (:func:`.iterations.solve_iterations`).

        Returns
        -------
        ConvexOutcome
        """
        return solve_iterations(
            self.iterations_class(self.problem, initial, dict(solver_options or {})),
            centrals,
            self.problem.objective_of,
            best_initial=best_initial,
            max_iter=max_iter,
            rtol=rtol,
            modulus_margin=modulus_margin,
            hard_margin=hard_margin,
            exact_start=exact_start,
        )

    def nonlinear(self, conv: ConvexOutcome, best: ct.LTI, extra: dict) -> Any:
        """IPOPT from `best` on the backend's nonlinear model (CasADi, imported here).

        Parameters
        ----------
        conv : ConvexOutcome
            The convex result (its loop grid and modulus margin).
        best : control.LTI
            The start.
        extra : dict
            IPOPT options, before the user's.

        Returns
        -------
        NonlinearOutcome
        """
        opts = self.options
        model = importlib.import_module(self.nonlinear_module, __package__)
        return model.solve_nonlinear(
            self.problem,
            best,
            loop=self.loop_on,
            loop_stride=conv.grids.loop_stride,
            modulus_margin=conv.margin,
            solver_options={**extra, **(opts.solver_options or {})},
            parametrization=opts.parametrization,
            hessian=opts.hessian,
        )

    def describe(self, sys: ct.StateSpace) -> dict:
        """The result's shape-dependent fields: the controller (a transfer function for
        SISO, the state space itself for MIMO), the structure, the weights on the target
        grid (1 for MIMO), the interpolation error."""
        problem = self.problem
        siso = self.channels == 1
        return {
            "controller": to_transfer_function(sys) if siso else sys,
            "structure": problem.structure.as_structure(),
            "weights": problem.weights if siso else np.ones(problem.target.nfreq),
            "error": problem.interpolation_error(sys),
        }
