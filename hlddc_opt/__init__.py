"""hlddc_opt: Hybrid Loewner data-driven design of digital controllers.

From frequency-response data of a continuous plant, a reference model and a
sampling period, build a fixed-order, stable, discrete controller whose
sampled-data loop behaves like the reference model (Vuillemin, Kergus and
Poussot-Vassal, "Hybrid Loewner Data Driven Control"), then refine it by convex
or nonlinear optimisation under explicit stability constraints.

>>> import hlddc_opt as ho
>>> ex = ho.examples.dc_motor()
>>> res = ho.design(ex.data, ex.reference, ex.sampling_time, order=2)
>>> ev = ho.evaluate(ex.plant, ex.reference, res.controller)
>>> bool(ev.stable)
True
"""

from . import examples, export, io, plots, report
from .aliasing import (
    AliasingReport,
    AliasingWarning,
    HighFrequencyAsymptote,
    alias_grid,
    sampled_plant,
)
from .analysis.sampled import Evaluation, evaluate
from .data import FrequencyData
from .design import DesignResult, design, design_lddc, to_transfer_function, tustin_baseline
from .ideal import ideal_continuous, ideal_discrete
from .loewner import Loewner, LoewnerFit, loewner
from .loop import LoopCheck, loop_check, loop_plant
from .reduction import ReductionResult, balanced_truncation, hankel_singular_values
from .refine import (  # the subpackage stays reachable as hlddc_opt.refine
    LoopGuaranteeWarning,
    RefinementError,
    RefinementResult,
    RefinementWarning,
    needs_integrator,
)
from .sampling import discretize, holder
from .stability import ProjectionResult, pole_radius, stable_projection
from .sweep import SweepResult, sampling_sweep, target_grid

__version__ = "0.1.0"

__all__ = [
    "AliasingReport",
    "AliasingWarning",
    "DesignResult",
    "Evaluation",
    "FrequencyData",
    "HighFrequencyAsymptote",
    "Loewner",
    "LoewnerFit",
    "LoopCheck",
    "LoopGuaranteeWarning",
    "ProjectionResult",
    "ReductionResult",
    "RefinementError",
    "RefinementResult",
    "RefinementWarning",
    "SweepResult",
    "alias_grid",
    "balanced_truncation",
    "design",
    "design_lddc",
    "discretize",
    "evaluate",
    "examples",
    "export",
    "hankel_singular_values",
    "holder",
    "ideal_continuous",
    "ideal_discrete",
    "io",
    "loewner",
    "loop_check",
    "loop_plant",
    "needs_integrator",
    "plots",
    "pole_radius",
    "report",
    "sampled_plant",
    "sampling_sweep",
    "stable_projection",
    "target_grid",
    "to_transfer_function",
    "tustin_baseline",
]
