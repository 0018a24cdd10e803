"""Where the interpolation conditions sit: the sampled plant's zeros on or outside the
unit circle (:func:`sampled_plant_zeros`), the unstable poles a check uses, one
representative per conjugate pair, and the Taylor coefficients of a discrete model at
``z = 1`` (the integrator condition of the sampled reference). Shared by the check and
by :func:`hlddc_opt.admissible_reference`; re-exported by :mod:`hlddc_opt.conditions`.
"""

from __future__ import annotations

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..data import FrequencyData
from ..plant import PlantFacts
from ..sampling import discretize


def _groups(values: NDArray) -> list[complex]:
    """One representative per real value or conjugate pair (the upper member)."""
    out = []
    for v in np.atleast_1d(np.asarray(values, dtype=complex)):
        if v.imag >= -1e-9 * max(1.0, abs(v)):
            out.append(complex(v.real) if abs(v.imag) <= 1e-9 * max(1.0, abs(v)) else complex(v))
    return out


def _taylor_at_one(model: ct.LTI, n: int, step: float) -> NDArray:
    """First `n` Taylor coefficients of a discrete SISO model at ``z = 1`` in the
    variable ``(z − 1)/step``: ``c_j = (−step)^j C (I − A)^{−(j+1)} B`` (+ ``D`` for j = 0)."""
    a, b, c, d = (np.asarray(x, dtype=float) for x in (model.A, model.B, model.C, model.D))
    out = np.zeros(n)
    if a.size == 0:
        out[0] = d[0, 0]
        return out
    inv = np.linalg.inv(np.eye(a.shape[0]) - a)
    v = inv @ b
    for j in range(n):
        out[j] = (-step) ** j * float((c @ v)[0, 0]) + (d[0, 0] if j == 0 else 0.0)
        v = inv @ v
    return out


def sampled_plant_zeros(facts: PlantFacts, sampling_time: float) -> NDArray[np.complex128]:
    """Zeros of the sampled plant ``P_d⁻`` on or outside the unit circle, from the data's
    validated fit (:attr:`PlantFacts.fit`, discretised exactly): the images of the
    right-half-plane zeros and the sampling zeros a ZOH creates (relative degree >= 3 at
    small T, or ``z = −1`` for a double integrator). Empty without a validated fit.

    Parameters
    ----------
    facts : PlantFacts
        :func:`hlddc_opt.plant_facts` of the data.
    sampling_time : float
        T (s).

    Returns
    -------
    ndarray
        The zeros, ``|ζ| >= 1 − 10⁻⁹``, those at ``z = 1`` (the plant's zeros at
        ``s = 0``) and beyond ``10⁸`` (numerically at infinity: a vanishing leading
        coefficient) left out.
    """
    if facts.fit is None:
        return np.zeros(0, dtype=complex)
    zd = np.atleast_1d(ct.zeros(discretize(facts.fit, sampling_time))).astype(complex)
    zd = zd[np.isfinite(zd) & (np.abs(zd) < 1e8)]  # beyond: a vanishing coefficient
    keep = (np.abs(zd) >= 1 - 1e-9) & (np.abs(zd - 1) > 1e-6)
    return zd[keep]


def _unstable_positions(
    data: FrequencyData, facts: PlantFacts, given: ArrayLike | None
) -> tuple[NDArray, int | None]:
    """The unstable poles to use, and the declared count left unlocated (if any)."""
    if given is not None:
        p = np.atleast_1d(np.asarray(given, dtype=complex))
        if p.size and (not np.all(np.isfinite(p)) or np.any(p.real <= 0)):
            raise ValueError(
                f"`unstable_poles` must be in the open right half-plane, got {p.tolist()}."
            )
        return p, None
    declared = data.unstable_poles
    if declared and not facts.determined:
        return np.zeros(0, dtype=complex), int(declared)
    return facts.unstable_poles, None
