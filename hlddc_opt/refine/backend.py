"""What the SISO and MIMO backends of the refinement driver share.

A backend (:class:`~.siso.SisoRefinement`, :class:`~.mimo.MimoRefinement`) holds one
refinement's problem and does what depends on the controller's shape: the structure,
the problem, the low-gain central, the iterations' state, the nonlinear model and the
result's shape-specific fields. The rest of a backend's interface is written here once:
building it from the plants of a design context, and running the convex iterations
(:func:`.iterations.solve_iterations`) over its iterations' state.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import control as ct

from ..context import PlantContext
from ..ideal import IntegralAction
from ..options import RefineOptions
from .iterations import ConvexOutcome, Iterations, solve_iterations

__all__ = ["Backend"]


class Backend:
    """The shape-independent part of a refinement backend.

    Parameters
    ----------
    plants : sequence of PlantContext
        The plants of the design context (one, for now).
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
    """

    #: what the guarantees say of the integrator, the loop condition and its check
    integrator_note = ""
    condition_note = ""
    check_note = ""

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
    ) -> None:
        if len(plants) != 1:
            raise NotImplementedError("a refinement for several plants is not available yet.")
        self.options, self.loop_on, self.method = options, loop_on, method
        order = initial.nstates if order is None else order
        self.problem = self.build(plants[0], int(order), reference, action)

    def build(
        self,
        plant: PlantContext,
        order: int,
        reference: ct.LTI | None,
        action: IntegralAction | None,
    ) -> Any:
        """The problem of one plant (the backend's)."""
        raise NotImplementedError

    def iterations(self, initial: ct.LTI, opts: dict) -> Iterations:
        """The convex iterations' state from `initial` (the backend's)."""
        raise NotImplementedError

    def convex(
        self,
        centrals: Iterable[tuple[str, ct.LTI]],
        initial: ct.LTI,
        *,
        best_initial: float,
        max_iter: int,
        rtol: float,
        modulus_margin: float,
        solver_options: dict | None,
    ) -> ConvexOutcome:
        """The convex iterations from the first stabilising central that is feasible.

        Parameters
        ----------
        centrals : iterable of (name, controller)
            Stabilising controllers, in order.
        initial : control.LTI
            The starting controller.
        best_initial : float
            Objective of `initial` when admissible (nothing worse is returned).
        max_iter, rtol : int, float
            Stopping rules (:func:`.iterations.run_iterations`).
        modulus_margin : float
            Target of ``min σ_min(I + P_d K)``.
        solver_options : dict or None
            Clarabel options.

        Returns
        -------
        ConvexOutcome
        """
        return solve_iterations(
            self.iterations(initial, dict(solver_options or {})),
            centrals,
            self.problem.objective_of,
            best_initial=best_initial,
            max_iter=max_iter,
            rtol=rtol,
            modulus_margin=modulus_margin,
        )
