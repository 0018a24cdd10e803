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
    "InterpolationConditionError",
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
    "warn",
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


class ResourceLimitError(ValueError):
    """A refinement would need more memory than :data:`hlddc_opt.defaults.MEMORY_LIMIT`:
    the message says what to reduce."""


class InterpolationConditionError(ValueError):
    """The reference breaks an interpolation condition of the plant (a zero at s = 0 or
    in the right half-plane where M does not vanish, integrators or unstable poles where
    1 − M does not), so no internally stabilising controller matches it; the message
    names the condition and proposes a reference that meets them."""


class TrackingAccuracyWarning(UserWarning):
    """The tracking-error prediction is less accurate than asked (data band, grid)."""


class TargetWarning(UserWarning):
    """The exact target was asked but the data stop below Nyquist: the note's
    approximation ``P(jω)R(jω)`` is used instead."""


class TransientWarning(UserWarning):
    """The periods a periodic estimate keeps still show the plant's transient: the
    first kept period differs from the others by more than the noise explains."""


def warn(message: str, category: type[Warning]) -> None:
    """``warnings.warn`` pointing at the first caller outside the package.

    The same warning can be raised several calls deep (a refinement inside
    :func:`hlddc_opt.design`, or called directly): the stack level is counted at run
    time, so that the warning always names the user's line (Python 3.12's
    ``skip_file_prefixes``).

    Parameters
    ----------
    message : str
        The warning's text.
    category : type
        A ``Warning`` subclass.
    """
    import os
    import sys
    import warnings

    package = os.path.dirname(os.path.abspath(__file__))
    level, frame = 2, sys._getframe(1)
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(package):
        frame = frame.f_back
        level += 1
    warnings.warn(message, category, stacklevel=level)
