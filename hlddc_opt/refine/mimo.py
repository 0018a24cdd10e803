"""The MIMO backend of the refinement driver: square ``p × p`` controllers ``K = N Σ⁻¹``.

What a MIMO refinement does differently from a SISO one (:mod:`.siso`), behind the
interface :mod:`.driver` calls: right matrix fractions of the requested McMillan degree
(:mod:`.mimo_problem`), the convex iterations with a semidefinite loop condition
(:mod:`.mimo_convex`) and, for ``method="nonlinear"``, IPOPT on the exact objective
(:mod:`.mimo_nonlinear`); the a posteriori checks (eigenvalues of the controller, the
winding of ``det(I + L)`` on the dense loop grid from the data) and the rule that
nothing worse than an admissible start is returned are the driver's.
"""

from __future__ import annotations

from collections.abc import Callable

import control as ct
import numpy as np

from ..context import PlantContext
from ..exceptions import RefinementError
from .backend import Backend
from .mimo_convex import MimoIterations
from .mimo_problem import MimoProblem, MimoStructure, MimoTerms

__all__ = ["MimoRefinement"]


class MimoRefinement(Backend):
    """A MIMO refinement: structure, problem, centrals, convex and nonlinear steps
    (the parameters of :class:`.backend.Backend`)."""

    check_note = (
        "by the winding of det(I + L) (modulus margin min σ_min(I + L) {margin:.3g}, "
        "imposed >= {imposed:.3g})"
    )

    iterations_class = MimoIterations
    nonlinear_module = ".mimo_nonlinear"

    def build(
        self, plant: PlantContext, order: int, reference, integrator: bool, radius
    ) -> MimoProblem:
        """The MIMO problem: matrix-fraction structure, objective terms, loop plant."""
        options, loop_on = self.options, self.loop_on
        target = plant.target
        p = target.shape[0]
        st = MimoStructure.from_order(order, p, integrator, bool(options.strictly_proper))
        if not isinstance(options.weight, str):
            raise ValueError(
                "`weight` for a MIMO controller must be 'relative', 'uniform' or 'model_matching'."
            )
        terms = MimoTerms.build(
            options.objective, options.weight, target, plant.plant_grid, plant.reference_grid
        )
        pd, reasons = plant.loop if loop_on else (None, [])
        self.integrator_note = f"one integrator per channel exactly at z = 1 ({p})"
        self.condition_note = (
            f"(a {2 * p}x{2 * p} semidefinite cone per point, Herm(V Q) ⪰ m|σ| I) with the "
            "discrete plant from the data"
        )
        return MimoProblem(
            structure=st,
            terms=terms,
            target=target,
            stability_radius=radius,
            loop_plant=pd,
            loop_exact=loop_on and not reasons,
            loop_reasons=list(reasons),
            plant_unstable=plant.unstable_poles,
            plant_integrators=plant.integrators,
        )

    def low_gain(self) -> Callable[[], ct.LTI] | None:
        """``K = g P_0⁻¹ (z/(z − 1))^f``: integral (or static) control decoupled at low
        frequency; stabilising for a small enough ``g`` on a stable plant (Davison).
        ``g`` is lowered by 3× until the loop check passes (8 tries). None for an
        unstable or integrating plant."""
        problem = self.problem
        if problem.plant_unstable or problem.plant_integrators:
            return None

        def build() -> ct.LTI:
            st, pd = problem.structure, problem.loop_plant
            T, p = problem.sampling_time, st.p
            p0 = pd.response[:, :, 0].real
            p0inv = np.linalg.inv(p0)
            w = pd.omega
            hi = np.moveaxis(pd.response[:, :, w > 0.1 * w[-1]], -1, 0) @ p0inv
            g = 1.0 / max(float(np.max(np.linalg.norm(hi, 2, axis=(1, 2)))), 1e-300)
            for _ in range(8):
                if st.integrator:
                    k = ct.ss(np.eye(p), np.eye(p), g * p0inv, g * p0inv, T)
                else:
                    k = ct.ss(np.zeros((0, 0)), np.zeros((0, p)), np.zeros((p, 0)), g * p0inv, T)
                if problem.loop_ok(k).winding_stable:
                    return k
                g /= 3.0
            raise RefinementError("no small gain stabilises the loop (is the plant unstable?)")

        return build
