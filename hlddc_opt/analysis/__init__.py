"""Analysis of designed controllers: the exact sampled-data loop and its assessment.

* :mod:`.sampled`: :func:`evaluate`, the exact hybrid loop (step response,
  intersample behaviour, ISE) from a plant model;
* :mod:`.quantization`: poles and loop after the coefficients are rounded;
* :mod:`.assess`: one assessment path (exact loop, data-based loop check,
  interpolation errors) used by the reports, the sweeps, the demo and the
  benchmarks.
"""

from .assess import Assessment, Candidate, Target, assess
from .quantization import QuantizationReport, QuantizationRow, quantization_check
from .sampled import DiscreteLoop, Evaluation, FamilyEvaluation, closed_loop, evaluate

__all__ = [
    "Assessment",
    "Candidate",
    "DiscreteLoop",
    "Evaluation",
    "FamilyEvaluation",
    "QuantizationReport",
    "QuantizationRow",
    "Target",
    "assess",
    "closed_loop",
    "evaluate",
    "quantization_check",
]
