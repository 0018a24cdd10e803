"""Every exception and warning the toolbox raises, in one place.

As in python-control's ``control/exception.py``, each class subclasses a builtin,
so a user may catch either the specific class or the builtin
(``except ValueError`` catches a :class:`DataFileError`).
"""

from __future__ import annotations

__all__ = [
    "AliasingWarning",
    "DataFileError",
    "DesignError",
    "LoopGuaranteeWarning",
    "MIMONotImplementedError",
    "ModelSpecError",
    "ReferenceSpecError",
    "RefinementError",
    "RefinementWarning",
    "TargetWarning",
    "TrackingAccuracyWarning",
    "TransientWarning",
    "UnstableLoopWarning",
    "UnstablePlantWarning",
]


class AliasingWarning(UserWarning):
    """The aliasing sum used plant values that the data do not contain."""


class RefinementError(RuntimeError):
    """A refinement solve failed or its problem is infeasible."""


class RefinementWarning(UserWarning):
    """A refinement stopped early (iteration limit) or could not improve."""


class LoopGuaranteeWarning(UserWarning):
    """The closed-loop constraint or check could only be imposed approximately."""


class DataFileError(ValueError):
    """A frequency-data file cannot be read (the message names file and line)."""


class ModelSpecError(ValueError):
    """A model given as text (reference or plant spec) cannot be parsed."""


#: Former name of :class:`ModelSpecError` (it is raised for plant specs too).
ReferenceSpecError = ModelSpecError


class MIMONotImplementedError(NotImplementedError):
    """The function handles SISO systems only and was given a MIMO one."""


class UnstablePlantWarning(UserWarning):
    """A rational fit of the plant data shows unstable poles that were not declared.

    Every stability check counts encirclements with the declared number of unstable
    plant poles (``FrequencyData(..., unstable_poles=k)``), 0 when none is declared.
    """


class UnstableLoopWarning(UserWarning):
    """A design's loop, checked from the data (discrete Nyquist criterion), is unstable
    or too close to instability to be trusted."""


class DesignError(RuntimeError):
    """No design route gives a controller whose loop the data show stable."""


class TrackingAccuracyWarning(UserWarning):
    """The tracking-error prediction is less accurate than asked (data band, grid)."""


class TargetWarning(UserWarning):
    """The exact target was asked but the data stop below Nyquist: the note's
    approximation ``P(jω)R(jω)`` is used instead."""


class TransientWarning(UserWarning):
    """The periods a periodic estimate keeps still show the plant's transient: the
    first kept period differs from the others by more than the noise explains."""
