"""One refinement over several plants: a :class:`~.problem.Problem` per plant, the
objective aggregated over them (the worst case, or the mean), every loop condition and
check on every plant (issue 20)."""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np
from numpy.typing import NDArray

from ..loop import LoopCheck
from .problem import ProblemBase

__all__ = ["PlantSet"]


@dataclass(frozen=True, eq=False)
class PlantSet(ProblemBase):
    """One refinement over several plants: a :class:`Problem` per plant (one structure,
    one radius), the objective aggregated over them, every loop condition and check on
    every plant.

    Attributes the plants share (the structure, the radius, the sampling period, the
    condition circles) are read from the first plant's problem.

    Parameters
    ----------
    parts : tuple of Problem
        The plants' problems.
    aggregate : {"worst", "mean"}
        ``J = max_ℓ J_ℓ`` (the default of a robust design) or ``J = mean_ℓ J_ℓ``.
    """

    parts: tuple
    aggregate: str = "worst"

    def __getattr__(self, name: str):
        if name.startswith("__") or name in ("parts", "aggregate"):
            raise AttributeError(name)
        return getattr(self.parts[0], name)

    def objectives(self, controller: ct.LTI) -> list[float]:
        """``J_ℓ`` of every plant."""
        return [p.objective_of(controller) for p in self.parts]

    def objective_of(self, controller: ct.LTI) -> float:
        """``J`` aggregated over the plants."""
        js = self.objectives(controller)
        return float(max(js)) if self.aggregate == "worst" else float(np.mean(js))

    def objective_value(self, x: NDArray) -> float:
        """``J`` aggregated over the plants, from structure parameters."""
        js = [p.objective_value(x) for p in self.parts]
        return float(max(js)) if self.aggregate == "worst" else float(np.mean(js))

    def loop_checks(self, controller: ct.LTI) -> list[LoopCheck | None]:
        """The loop check on every plant."""
        return [p.loop_ok(controller) for p in self.parts]

    def loop_ok(self, controller: ct.LTI) -> LoopCheck | None:
        """The worst plant's loop check: the first whose count fails, else the one with
        the smallest modulus margin; None when a plant has no loop data."""
        checks = []
        for part in self.parts:  # the plants after a failing one are not needed
            check = part.loop_ok(controller)
            if check is None or not check.winding_stable:
                return check
            checks.append(check)
        return min(checks, key=lambda c: c.modulus_margin)

    def checked_margin(self, controller: ct.LTI, check: LoopCheck) -> float:
        """The smallest margin an iterate is judged on, over the plants."""
        return min(p.checked_margin(controller, p.loop_ok(controller)) for p in self.parts)

    def robust_margin(self, controller: ct.LTI) -> float | None:
        """The smallest robust margin over the plants (None: no plant has a radius)."""
        ms = [m for m in (p.robust_margin(controller) for p in self.parts) if m is not None]
        return min(ms) if ms else None

    def margin_of(self, controller: ct.LTI, stride: int) -> float:
        """The smallest margin over the plants."""
        return min(p.margin_of(controller, stride) for p in self.parts)
