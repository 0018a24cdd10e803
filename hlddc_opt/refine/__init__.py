"""Fixed-order refinement of a discrete controller under explicit stability constraints.

One driver (:mod:`.driver`: :func:`refine`, and :func:`~.driver.refine_plants` for the
plants of a design context) runs one algorithm over a backend per shape: :mod:`.siso`
(``K = N/(F D)``, partial fractions, :mod:`.convex`, :mod:`.nonlinear`) and :mod:`.mimo`
(right matrix fractions, :mod:`.mimo_convex`, :mod:`.mimo_nonlinear`). What the convex
routes share is :mod:`.iterations`, what the problems share :class:`.problem.ProblemBase`.
Normally reached through :func:`hlddc_opt.design`. This package ``__init__`` only
re-exports.
"""

from ..exceptions import LoopGuaranteeWarning, RefinementError, RefinementWarning
from ..ideal import needs_integrator
from ..options import RefineOptions
from .driver import refine
from .result import RefinementResult
from .structure import Structure, fits_structure, structure_parameters

__all__ = [
    "LoopGuaranteeWarning",
    "RefineOptions",
    "RefinementError",
    "RefinementResult",
    "RefinementWarning",
    "Structure",
    "fits_structure",
    "needs_integrator",
    "refine",
    "structure_parameters",
]
