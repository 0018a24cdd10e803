"""Fixed-order refinement of a discrete controller under explicit stability constraints.

:func:`refine` (in :mod:`.driver`) fits ``K(z) = N(z)/(F(z) D(z))`` to the ideal
controller data by convex (cvxpy + Clarabel, :mod:`.convex`) or nonlinear (CasADi +
IPOPT, :mod:`.nonlinear`) optimisation; :mod:`.problem` holds what both share and
:mod:`.options` the validated options. Normally reached through
:func:`hlddc_opt.design`. This package ``__init__`` only re-exports.
"""

from ..exceptions import LoopGuaranteeWarning, RefinementError, RefinementWarning
from ..ideal import needs_integrator
from .driver import refine
from .options import DEFAULT_MODULUS_MARGIN, RefineOptions
from .shared import RefinementResult
from .structure import Structure, fits_structure, structure_parameters

__all__ = [
    "DEFAULT_MODULUS_MARGIN",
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
