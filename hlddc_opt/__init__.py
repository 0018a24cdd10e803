"""hlddc_opt: Hybrid Loewner data-driven design of digital controllers.

From frequency-response data of a continuous plant, a reference model and a
sampling period, build a fixed-order, stable, discrete controller whose
sampled-data loop behaves like the reference model (Vuillemin, Kergus and
Poussot-Vassal, "Hybrid Loewner Data Driven Control"), then refine it by convex
or nonlinear optimisation under explicit stability constraints.

The package is imported lazily: ``import hlddc_opt`` loads nothing heavy, and each
public name imports its module on first use (python-control, which every module
needs, itself imports matplotlib; cvxpy and CasADi are loaded only by a
refinement). See ARCHITECTURE.md for where each step lives.

>>> import hlddc_opt as ho
>>> ex = ho.examples.dc_motor()
>>> res = ho.design(ex.measured_data(), ex.reference, ex.sampling_time, order=2)
>>> ev = ho.evaluate(ex.plant, ex.reference, res.controller)
>>> bool(ev.stable), round(ev.ise, 4)
(True, 0.0012)
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: public name -> module (relative to the package) that defines it
_NAMES: dict[str, str] = {
    "AliasingReport": "aliasing",
    "HighFrequencyAsymptote": "aliasing",
    "alias_grid": "aliasing",
    "sampled_plant": "aliasing",
    "DiscreteLoop": "analysis.sampled",
    "Evaluation": "analysis.sampled",
    "closed_loop": "analysis.sampled",
    "evaluate": "analysis.sampled",
    "FrequencyData": "data",
    "EstimationReport": "estimation",
    "discrete_plant_from_fast": "estimation",
    "estimate_frequency_data": "estimation",
    "Excitation": "excitation",
    "ExperimentPlan": "excitation",
    "chirp": "excitation",
    "experiment_plan": "excitation",
    "multisine": "excitation",
    "simulate_zoh": "excitation",
    "AliasingWarning": "exceptions",
    "DataFileError": "exceptions",
    "DesignError": "exceptions",
    "UnstableLoopWarning": "exceptions",
    "UnstablePlantWarning": "exceptions",
    "LoopGuaranteeWarning": "exceptions",
    "MIMONotImplementedError": "exceptions",
    "ModelSpecError": "exceptions",
    "RefinementError": "exceptions",
    "RefinementWarning": "exceptions",
    "ideal_continuous": "ideal",
    "ideal_discrete": "ideal",
    "Loewner": "interpolation",
    "LoewnerFit": "interpolation",
    "loewner": "interpolation",
    "LoopCheck": "loop",
    "loop_check": "loop",
    "loop_plant": "loop",
    "nyquist_check": "loop",
    "ReductionResult": "reduction",
    "balanced_truncation": "reduction",
    "hankel_singular_values": "reduction",
    "RefineOptions": "refine.options",
    "RefinementResult": "refine.shared",
    "needs_integrator": "ideal",
    "integral_action": "ideal",
    "plant_integrators": "ideal",
    "unstable_plant_poles": "ideal",
    "IntegralAction": "ideal",
    "discretize": "sampling",
    "holder": "sampling",
    "ProjectionResult": "stability",
    "pole_radius": "stability",
    "stable_projection": "stability",
    "TrackingAccuracyWarning": "exceptions",
    "TransientWarning": "exceptions",
    "TargetWarning": "exceptions",
    "TrackingObjective": "tracking",
    "TrackingPrediction": "tracking",
    "tracking_grid": "tracking",
    "tracking_ise": "tracking",
    "conditioned_realization": "realization",
    "SweepResult": "sweep",
    "sampling_sweep": "sweep",
    "target_grid": "sweep",
    "DesignResult": "synthesis",
    "design": "synthesis",
    "design_lddc": "synthesis",
    "tustin_baseline": "synthesis",
    "to_transfer_function": "_models",
}

#: public subpackages and modules reachable as attributes (``ho.examples.dc_motor()``)
_MODULES = ("analysis", "examples", "export", "io", "refine", "report", "specs")

__all__ = sorted([*_NAMES, *_MODULES])


def __getattr__(name: str) -> Any:
    if name in _MODULES:
        return importlib.import_module(f".{name}", __name__)
    if name in _NAMES:
        value = getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
        globals()[name] = value  # later lookups do not come back here
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


if TYPE_CHECKING:  # for type checkers and IDEs: the same names, imported eagerly
    from . import analysis, examples, export, io, refine, report, specs  # noqa: F401
    from ._models import (  # noqa: F401
        to_transfer_function,
    )
    from .aliasing import (  # noqa: F401
        AliasingReport,
        HighFrequencyAsymptote,
        alias_grid,
        sampled_plant,
    )
    from .analysis.sampled import (  # noqa: F401
        DiscreteLoop,
        Evaluation,
        closed_loop,
        evaluate,
    )
    from .data import (  # noqa: F401
        FrequencyData,
    )
    from .estimation import (  # noqa: F401
        EstimationReport,
        discrete_plant_from_fast,
        estimate_frequency_data,
    )
    from .exceptions import (  # noqa: F401
        AliasingWarning,
        DataFileError,
        DesignError,
        LoopGuaranteeWarning,
        MIMONotImplementedError,
        ModelSpecError,
        RefinementError,
        RefinementWarning,
        TargetWarning,
        TrackingAccuracyWarning,
        TransientWarning,
        UnstableLoopWarning,
        UnstablePlantWarning,
    )
    from .excitation import (  # noqa: F401
        Excitation,
        ExperimentPlan,
        chirp,
        experiment_plan,
        multisine,
        simulate_zoh,
    )
    from .ideal import (  # noqa: F401
        IntegralAction,
        ideal_continuous,
        ideal_discrete,
        integral_action,
        needs_integrator,
        plant_integrators,
        unstable_plant_poles,
    )
    from .interpolation import (  # noqa: F401
        Loewner,
        LoewnerFit,
        loewner,
    )
    from .loop import (  # noqa: F401
        LoopCheck,
        loop_check,
        loop_plant,
        nyquist_check,
    )
    from .realization import (  # noqa: F401
        conditioned_realization,
    )
    from .reduction import (  # noqa: F401
        ReductionResult,
        balanced_truncation,
        hankel_singular_values,
    )
    from .refine.options import (  # noqa: F401
        RefineOptions,
    )
    from .refine.shared import (  # noqa: F401
        RefinementResult,
    )
    from .sampling import (  # noqa: F401
        discretize,
        holder,
    )
    from .stability import (  # noqa: F401
        ProjectionResult,
        pole_radius,
        stable_projection,
    )
    from .sweep import (  # noqa: F401
        SweepResult,
        sampling_sweep,
        target_grid,
    )
    from .synthesis import (  # noqa: F401
        DesignResult,
        design,
        design_lddc,
        tustin_baseline,
    )
    from .tracking import (  # noqa: F401
        TrackingObjective,
        TrackingPrediction,
        tracking_grid,
        tracking_ise,
    )
