"""hlddc_opt: Hybrid Loewner data-driven design of digital controllers.

From frequency-response data of a continuous plant, a reference model and a
sampling period, build a fixed-order, stable, discrete controller whose
sampled-data loop behaves like the reference model (Vuillemin, Kergus and
Poussot-Vassal, "Hybrid Loewner Data Driven Control"), then refine it by convex
or nonlinear optimisation under explicit stability constraints.

The package is imported lazily: ``import hlddc_opt`` loads nothing heavy, and each
public name imports its module on first use (python-control, which every module
needs, itself imports matplotlib; cvxpy and CasADi are loaded only by a
refinement). See ARCHITECTURE.md for where each step lives; every default is in
:mod:`hlddc_opt.defaults`.

>>> import hlddc_opt as ho
>>> ex = ho.examples.dc_motor()
>>> res = ho.design(ex.measured_data(), ex.reference, ex.sampling_time, order=2)
>>> ev = ho.evaluate(ex.plant, ex.reference, res.controller)
>>> bool(ev.stable), round(ev.ise, 4)
(True, 0.0012)

Data
----

``FrequencyData``    frequency-response data: one (p, m, N) layout, validated once
``target_grid``      the target grid rule: data frequencies log-spread below 0.95 π/T

Experiments
-----------

``experiment_plan``            the excitation, sampling and record length for a design at T
``ExperimentPlan``             that plan, readable, its multisine
``multisine``                  periodic multisine on the DFT grid (folds, orthogonal MIMO)
``chirp``                      a swept sine
``Excitation``                 an excitation signal and its lines
``simulate_zoh``               exact ZOH samples of a model's response, with delays
``estimate_frequency_data``    frequency data with a std from input/output records
``EstimationReport``           how the estimate was made, its hold-correction error
``discrete_plant_from_fast``   the exact discrete plant at T from data sampled faster

Designs
-------

``design``              the hybrid design: exact target, Loewner start, refinement
``DesignResult``        a controller and how it was obtained
``design_lddc``         the continuous L-DDC controller
``tustin_baseline``     the usual route: L-DDC, then Tustin
``RefineOptions``       the refinement's options (unset: hlddc_opt.defaults)
``RefinementResult``    a refined controller and the story of its solve
``to_transfer_function``    a SISO model as a transfer function, monic denominator

Targets and the sampled plant
-----------------------------

``ideal_discrete``            the ideal discrete controller data Ψ on e^{jωT}
``ideal_continuous``          the ideal continuous controller data K*(jω)
``sampled_plant``             the exact discrete plant P_d⁻ from continuous data
``alias_grid``                the frequencies of each alias term
``AliasingReport``            how the discrete plant was obtained, its error
``HighFrequencyAsymptote``    the fitted asymptote beyond the data
``discretize``                P_d⁻ of a model: ZOH, the y(kT⁻) convention
``holder``                    R(s) = (1 − e^{−sT})/(sT)

Loewner fits, projection, reduction
-----------------------------------

``loewner``                    the Loewner fit the design uses (greedy, order against the noise)
``loewner_interpolant``        the dense Loewner interpolant of every point
``Loewner``                    the Loewner framework (cached pencils, tangential MIMO)
``LoewnerFit``                 a Loewner realisation and its singular values
``stable_projection``          the stable part, causal constants kept
``ProjectionResult``           what the projection kept and moved
``pole_radius``                largest pole modulus (discrete) or real part (continuous)
``balanced_truncation``        discrete balanced truncation, integrators kept
``hankel_singular_values``     of the stable part
``ReductionResult``            the reduced model and its error bound
``conditioned_realization``    a well-conditioned state space of a model

Plant facts and references
--------------------------

``plant_facts``              what the data say of the plant: integrators, zeros, validated poles
``PlantFacts``               those facts
``plant_integrators``        the plant's integrators, from the low-frequency slope
``plant_zeros_at_origin``    the plant's zeros at s = 0
``unstable_plant_poles``     validated unstable poles of the data
``rhp_plant_zeros``          validated right-half-plane zeros of the data
``compare_declared``         the declared unstable poles against the data's
``integral_action``          the integrators of the ideal controller, and why
``IntegralAction``           their count and the reason
``needs_integrator``         whether the ideal controller has one
``interpolation_conditions``        the conditions the plant puts on a reference
``check_interpolation_conditions``  the same, raising when one is violated
``InterpolationConditions``  the report, with a proposed reference
``Condition``                one condition
``admissible_reference``     a reference of a bandwidth that meets the conditions

Loop checks from data
---------------------

``loop_check``       stability of the sampled-data loop from plant data
``loop_plant``       P_d⁻ on the loop grid over (0, π/T)
``nyquist_check``    the discrete Nyquist criterion on a discrete plant
``LoopCheck``        the verdict, the winding, the modulus margin
``margins``          gain, phase, modulus, disk and delay margins of the sampled loop
``Margins``          those margins, their frequencies, the loop-at-a-time ones (MIMO)
``loop_spectral_radius``    the exact closed loop of a model, with an input delay

Analysis
--------

``evaluate``              the exact hybrid loop of a plant model: step, ISE, ρ
``Evaluation``            its metrics and trajectories
``FamilyEvaluation``      the loops of one controller with several plants, the worst case
``closed_loop``           the discrete closed loop of a model and a controller
``DiscreteLoop``          its matrices and poles
``tracking_ise``          the loop's true step-tracking ISE, predicted from data
``TrackingPrediction``    the prediction and its accuracy
``FamilyTracking``        the predictions on several plants, the worst case
``TrackingObjective``     the folded quadratic of the tracking objective
``tracking_grid``         its frequency grid

Studies
-------

``sampling_sweep``    the catalogue's designs over sampling periods
``SweepResult``       its rows, a table, plain data

Exceptions and warnings
-----------------------

``InterpolationConditionError``    a reference violates the plant's interpolation conditions
``DesignError``                no route gives a controller the data show stable
``RefinementError``            a refinement solve failed or is infeasible
``ResourceLimitError``         a refinement would need more memory than the limit
``DataFileError``              a frequency-data file cannot be read
``ModelSpecError``             a model given as text cannot be parsed
``MIMONotImplementedError``    SISO only
``RefinementWarning``          a refinement stopped early or did not improve
``LoopGuaranteeWarning``       the loop condition is only approximate
``UnstableLoopWarning``        the design's loop is not stable on the data
``UnstablePlantWarning``       the data show undeclared unstable poles
``TargetWarning``              the exact target was asked, the data stop below Nyquist
``AliasingWarning``            the aliasing sum used values the data lack
``TrackingAccuracyWarning``    the tracking prediction is less accurate than asked
``TransientWarning``           the kept periods of an experiment still show the transient

Modules
-------

``analysis``    the exact hybrid loop, quantisation, the one assessment
``examples``    the note's plants and references
``export``      second-order sections, JSON, C code
``io``          frequency-data files
``refine``      the refinement driver and its SISO and MIMO backends
``report``      tables, figures, report files
``specs``       models given as text
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: public name -> module (relative to the package) that defines it, grouped as above
_NAMES: dict[str, str] = {
    # data
    "FrequencyData": "data",
    "target_grid": "data",
    # experiments: excitation signals and estimates
    "estimate_frequency_data": "estimation",
    "EstimationReport": "estimation",
    "discrete_plant_from_fast": "estimation",
    "experiment_plan": "excitation",
    "ExperimentPlan": "excitation",
    "Excitation": "excitation",
    "multisine": "excitation",
    "chirp": "excitation",
    "simulate_zoh": "excitation",
    # designs
    "design": "synthesis",
    "DesignResult": "design_result",
    "design_lddc": "synthesis",
    "tustin_baseline": "synthesis",
    "RefineOptions": "options",
    "RefinementResult": "refine.result",
    "to_transfer_function": "_models",
    # targets and the sampled plant
    "ideal_discrete": "ideal",
    "ideal_continuous": "ideal",
    "sampled_plant": "aliasing",
    "alias_grid": "aliasing",
    "AliasingReport": "aliasing",
    "HighFrequencyAsymptote": "aliasing",
    "discretize": "sampling",
    "holder": "sampling",
    # loewner fits, projection, reduction
    "loewner": "adaptive",
    "loewner_interpolant": "interpolation",
    "Loewner": "interpolation",
    "LoewnerFit": "interpolation",
    "stable_projection": "stability",
    "ProjectionResult": "stability",
    "pole_radius": "stability",
    "balanced_truncation": "reduction",
    "hankel_singular_values": "reduction",
    "ReductionResult": "reduction",
    "conditioned_realization": "realization",
    # plant facts
    "plant_integrators": "plant",
    "unstable_plant_poles": "plant",
    "plant_facts": "plant",
    "PlantFacts": "plant",
    "plant_zeros_at_origin": "plant",
    "rhp_plant_zeros": "plant",
    "compare_declared": "plant",
    "interpolation_conditions": "conditions",
    "check_interpolation_conditions": "conditions",
    "InterpolationConditions": "conditions",
    "Condition": "conditions",
    "admissible_reference": "conditions",
    "integral_action": "ideal",
    "IntegralAction": "ideal",
    "needs_integrator": "ideal",
    # loop checks from data
    "loop_check": "loop",
    "loop_plant": "loop",
    "nyquist_check": "loop",
    "LoopCheck": "loop",
    "margins": "loop_margins",
    "Margins": "loop_margins",
    "loop_spectral_radius": "loop_margins",
    # analysis
    "evaluate": "analysis.sampled",
    "Evaluation": "analysis.sampled",
    "FamilyEvaluation": "analysis.sampled",
    "closed_loop": "analysis.sampled",
    "DiscreteLoop": "analysis.sampled",
    "tracking_ise": "tracking",
    "TrackingPrediction": "tracking",
    "FamilyTracking": "tracking",
    "TrackingObjective": "tracking",
    "tracking_grid": "tracking",
    # studies
    "sampling_sweep": "studies.sweep",
    "SweepResult": "studies.sweep",
    # exceptions and warnings
    "InterpolationConditionError": "exceptions",
    "DesignError": "exceptions",
    "RefinementError": "exceptions",
    "ResourceLimitError": "exceptions",
    "DataFileError": "exceptions",
    "ModelSpecError": "exceptions",
    "MIMONotImplementedError": "exceptions",
    "RefinementWarning": "exceptions",
    "LoopGuaranteeWarning": "exceptions",
    "UnstableLoopWarning": "exceptions",
    "UnstablePlantWarning": "exceptions",
    "TargetWarning": "exceptions",
    "AliasingWarning": "exceptions",
    "TrackingAccuracyWarning": "exceptions",
    "TransientWarning": "exceptions",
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
    from .adaptive import (  # noqa: F401
        loewner,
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
        FamilyEvaluation,
        closed_loop,
        evaluate,
    )
    from .conditions import (  # noqa: F401
        Condition,
        InterpolationConditions,
        admissible_reference,
        check_interpolation_conditions,
        interpolation_conditions,
    )
    from .data import (  # noqa: F401
        FrequencyData,
        target_grid,
    )
    from .design_result import DesignResult  # noqa: F401
    from .estimation import (  # noqa: F401
        EstimationReport,
        discrete_plant_from_fast,
        estimate_frequency_data,
    )
    from .exceptions import (  # noqa: F401
        AliasingWarning,
        DataFileError,
        DesignError,
        InterpolationConditionError,
        LoopGuaranteeWarning,
        MIMONotImplementedError,
        ModelSpecError,
        RefinementError,
        RefinementWarning,
        ResourceLimitError,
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
    )
    from .interpolation import (  # noqa: F401
        Loewner,
        LoewnerFit,
        loewner_interpolant,
    )
    from .loop import (  # noqa: F401
        LoopCheck,
        loop_check,
        loop_plant,
        nyquist_check,
    )
    from .loop_margins import (  # noqa: F401
        Margins,
        loop_spectral_radius,
        margins,
    )
    from .options import (  # noqa: F401
        RefineOptions,
    )
    from .plant import (  # noqa: F401
        PlantFacts,
        compare_declared,
        plant_facts,
        plant_integrators,
        plant_zeros_at_origin,
        rhp_plant_zeros,
        unstable_plant_poles,
    )
    from .realization import (  # noqa: F401
        conditioned_realization,
    )
    from .reduction import (  # noqa: F401
        ReductionResult,
        balanced_truncation,
        hankel_singular_values,
    )
    from .refine.result import (  # noqa: F401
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
    from .studies.sweep import (  # noqa: F401
        SweepResult,
        sampling_sweep,
    )
    from .synthesis import (  # noqa: F401
        design,
        design_lddc,
        tustin_baseline,
    )
    from .tracking import (  # noqa: F401
        FamilyTracking,
        TrackingObjective,
        TrackingPrediction,
        tracking_grid,
        tracking_ise,
    )
