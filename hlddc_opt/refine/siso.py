"""The SISO backend of the refinement driver: ``K(z) = N(z)/(F(z) D(z))``.

What a SISO refinement does differently from a MIMO one (:mod:`.mimo`), behind the
interface :mod:`.driver` calls: the structure (order, the integrator ``F = z − 1``,
properness), the problem (:class:`.problem.Problem`: weights, the model-matching or
tracking loop terms), the low-gain central controller, the convex iterations in a
partial-fraction basis (:mod:`.convex`) and the nonlinear model with its poles inside
the radius by construction (:mod:`.nonlinear`).
"""

from __future__ import annotations

from collections.abc import Callable

import control as ct
import numpy as np

from ..context import PlantContext
from ..exceptions import RefinementError
from ..tracking_objective import TrackingObjective
from .backend import Backend
from .bounds import loop_bounds
from .convex import SisoIterations
from .problem import LoopTerms, Problem, resolve_weight
from .structure import Structure

__all__ = ["SisoRefinement"]


def _tracking_terms(
    plant: PlantContext, reference: ct.LTI | None, structure: Structure, n_base: int | None
) -> LoopTerms:
    """The folded tracking objective of the plant data (issue 13)."""
    if plant.data is None or reference is None:
        raise ValueError("`objective='tracking'` needs the plant data and the reference.")
    if not structure.integrator and plant.integrators == 0:
        raise ValueError(
            "`objective='tracking'` needs integral action: the ISE of a step response is "
            "finite only with an integrator in the loop; use integrator=True (or 'auto' "
            "with a reference of unit static gain)."
        )
    return LoopTerms.tracking(
        TrackingObjective.from_data(
            plant.data,
            reference,
            plant.sampling_time,
            n_base=n_base,
            loop=False,
            noise=plant.noise,
        )
    )


def _loop_radius(plant: PlantContext, options, pd) -> np.ndarray | None:
    """``r = k · std · |P_d|`` on the loop grid, the measured data's ``std`` interpolated
    in log frequency (clamped at the ends); None without a std or with ``k = 0``."""
    std = plant.measured.std if plant.measured is not None else None
    k = float(options.std_radius)
    if std is None or k <= 0:
        return None
    w = plant.measured.omega
    s = np.interp(np.log(pd.omega), np.log(w), std)
    return k * s * np.abs(pd.siso)


class SisoRefinement(Backend):
    """A SISO refinement: structure, problem, centrals, convex and nonlinear steps
    (the parameters of :class:`.backend.Backend`)."""

    integrator_note = "integrator exactly at z = 1"
    condition_note = "with the discrete plant from the data"
    check_note = "(winding number; modulus margin {margin:.3g}, imposed >= {imposed:.3g})"

    iterations_class = SisoIterations
    nonlinear_module = ".nonlinear"

    def build(
        self, plant: PlantContext, order: int, reference, integrator: bool, radius
    ) -> Problem:
        """The SISO problem: structure, weights, loop terms, loop plant and counts."""
        options, loop_on = self.options, self.loop_on
        st = Structure.from_order(order, 1, integrator, bool(options.strictly_proper))
        target = plant.target
        weights = resolve_weight(options.weight, target, plant.plant_grid, plant.reference_grid)
        pd, reasons = plant.loop if loop_on else (None, [])
        bounds = loop_bounds(plant, options, pd.omega) if loop_on else None
        terms = (
            _tracking_terms(plant, reference, st, self.tracking_base)
            if options.objective == "tracking"
            else None
        )
        return Problem(
            target=target,
            structure=st,
            weights=weights,
            objective=options.objective,
            stability_radius=radius,
            plant_grid=plant.plant_grid,
            reference_grid=plant.reference_grid,
            loop_plant=pd,
            loop_exact=loop_on and not reasons,
            loop_reasons=list(reasons),
            loop_terms=terms,
            plant_unstable=plant.unstable_poles,
            plant_integrators=plant.integrators,
            bounds=bounds,
            loop_radius=_loop_radius(plant, options, pd) if loop_on else None,
        )

    def low_gain(self) -> Callable[[], ct.LTI] | None:
        """``K = g (z/(z − 1))^f``: the structure's fixed factor with a small gain.

        For a stable plant a small enough gain of the right sign stabilises the loop
        (the loop gain is small except near ``z = 1``, where the sign makes it turn the
        right way), so that a central controller exists whatever the other candidates
        do. The sign and the scale come from the discrete plant on the loop grid; the
        gain is lowered by 3× until the loop check passes (8 tries). None for an
        unstable plant.
        """
        problem = self.problem
        if problem.plant_unstable:
            return None

        def build() -> ct.LTI:
            T = problem.sampling_time
            st = problem.structure
            w = problem.loop_plant.omega
            z = np.exp(1j * w * T)
            fixed = np.polyval(st.fixed, z) / z ** (st.fixed.size - 1)  # (1 − z⁻¹)^f
            unit = problem.loop_plant.siso / fixed
            z0 = z[0]
            lead = unit[0] * (z0 - 1) ** (st.fixed.size - 1 + problem.plant_integrators)
            sign = 1.0 if lead.real >= 0 else -1.0
            g = sign / max(float(np.max(np.abs(unit[w > 0.1 * w[-1]]))), 1e-300)
            den = st.fixed
            num = np.zeros(den.size)
            for _ in range(8):
                num[0] = g
                k = ct.tf(num, den, T)
                if problem.loop_ok(k).winding_stable:
                    return k
                g /= 3.0
            raise RefinementError("no small gain stabilises the loop (is the plant unstable?)")

        return build
