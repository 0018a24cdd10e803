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
>>> res = ho.design(ex.data, ex.reference, ex.sampling_time, order=2)
>>> ev = ho.evaluate(ex.plant, ex.reference, res.controller)
>>> bool(ev.stable)
True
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
    "AliasingWarning": "exceptions",
    "DataFileError": "exceptions",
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
    "RefinementResult": "refine.driver",
    "needs_integrator": "refine.structure",
    "discretize": "sampling",
    "holder": "sampling",
    "ProjectionResult": "stability",
    "pole_radius": "stability",
    "stable_projection": "stability",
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
    from ._models import to_transfer_function  # noqa: F401
    from .aliasing import (  # noqa: F401
        AliasingReport,
        HighFrequencyAsymptote,
        alias_grid,
        sampled_plant,
    )
    from .analysis.sampled import DiscreteLoop, Evaluation, closed_loop, evaluate  # noqa: F401
    from .data import FrequencyData  # noqa: F401
    from .exceptions import (  # noqa: F401
        AliasingWarning,
        DataFileError,
        LoopGuaranteeWarning,
        MIMONotImplementedError,
        ModelSpecError,
        RefinementError,
        RefinementWarning,
    )
    from .ideal import ideal_continuous, ideal_discrete  # noqa: F401
    from .interpolation import Loewner, LoewnerFit, loewner  # noqa: F401
    from .loop import LoopCheck, loop_check, loop_plant, nyquist_check  # noqa: F401
    from .reduction import ReductionResult, balanced_truncation, hankel_singular_values  # noqa: F401
    from .refine.driver import RefinementResult  # noqa: F401
    from .refine.options import RefineOptions  # noqa: F401
    from .refine.structure import needs_integrator  # noqa: F401
    from .sampling import discretize, holder  # noqa: F401
    from .stability import ProjectionResult, pole_radius, stable_projection  # noqa: F401
    from .sweep import SweepResult, sampling_sweep, target_grid  # noqa: F401
    from .synthesis import DesignResult, design, design_lddc, tustin_baseline  # noqa: F401
