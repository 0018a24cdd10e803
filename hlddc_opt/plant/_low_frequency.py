"""The plant's integrators and zeros at ``s = 0`` from the low-frequency slope of its data.

:func:`plant_integrators` and :func:`plant_zeros_at_origin`: the least-squares slope of
``log|P|`` against ``log ω`` over the lowest half-decade (of ``log|det P|``, the sum of
the singular values' slopes, for square MIMO data). Re-exported by
:mod:`hlddc_opt.plant`, whose notes give the rule.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..data import FrequencyData


# ----------------------------------------------------------------- slopes at s = 0
def _low_frequency_points(w: NDArray) -> int:
    """Points in the lowest half-decade of `w`, at least 5 (all of them if fewer)."""
    return max(int(np.sum(w <= w[0] * 10**0.5)), min(5, w.size))


def _low_frequency_slope(data: FrequencyData) -> float:
    """Least-squares slope of ``log|P|`` against ``log ω`` over the lowest half-decade.

    At least 5 points (and all of them if fewer), so that noise averages out."""
    w = data.omega
    mag = np.abs(data.siso)
    k = _low_frequency_points(w)
    if k < 2 or np.any(mag[:k] <= 0):
        return 0.0
    return float(np.polyfit(np.log(w[:k]), np.log(mag[:k]), 1)[0])


def _singular_value_slopes(data: FrequencyData) -> NDArray[np.float64]:
    """Least-squares slopes of ``log σ_i(P)`` against ``log ω`` over the lowest
    half-decade (the points of :func:`_low_frequency_slope`), decreasing σ."""
    w = data.omega
    sv = np.linalg.svd(np.moveaxis(data.response, -1, 0), compute_uv=False)  # (N, min(p, m))
    k = _low_frequency_points(w)
    if k < 2 or np.any(sv[:k] <= 0):
        return np.zeros(sv.shape[1])
    return np.polyfit(np.log(w[:k]), np.log(sv[:k]), 1)[0]


def _integrators_of(slope: float) -> int:
    return max(0, round(-slope)) if slope < -0.5 else 0


def _zeros_of(slope: float) -> int:
    return max(0, round(slope)) if slope > 0.5 else 0


def _check_square(data: FrequencyData) -> None:
    p, m = data.shape
    if p != m:
        raise ValueError(
            f"`data` is {p}x{m} ({p} outputs, {m} inputs): square plants are required "
            "(as many inputs as outputs), since the ideal controller K* = P⁻¹M(I − M)⁻¹ "
            "inverts the plant."
        )


def _slope(data: FrequencyData) -> float:
    """The SISO slope, or that of ``log|det P|`` (sum of the singular values') for MIMO."""
    if data.issiso:
        return _low_frequency_slope(data)
    _check_square(data)
    return float(np.sum(_singular_value_slopes(data)))


def plant_integrators(data: FrequencyData) -> int:
    """The plant's integrators (poles at ``s = 0``), from the low-frequency slope of its data.

    Parameters
    ----------
    data : FrequencyData
        Continuous plant data, SISO or square, reaching low enough for the slope to
        settle.

    Returns
    -------
    int
        ``round(−slope)`` of ``log|P|`` over the lowest half-decade when it is below
        −0.5, else 0. For square MIMO data the slope is that of ``log|det P|``
        (the sum of the singular values' slopes): the plant's poles at ``s = 0``
        counted with multiplicity, as the generalised Nyquist criterion needs them
        (``p ℓ`` for ``P = P̃/s^ℓ``).

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> w = np.logspace(-4, 2, 300)
    >>> ho.plant_integrators(ho.FrequencyData.from_model(ct.tf([1], [1, 2, 1, 0]), w))
    1
    """
    return _integrators_of(_slope(data))


def plant_zeros_at_origin(data: FrequencyData) -> int:
    """The plant's zeros at ``s = 0``, from the low-frequency slope of its data.

    A plant with ``m`` zeros at ``s = 0`` has ``|P| ∝ ω^m`` at low frequency: no
    controller makes it track a step (the loop map must vanish at ``s = 0``), and a
    controller integrator would cancel the zero (a closed-loop pole at ``z = 1``).

    Parameters
    ----------
    data : FrequencyData
        Continuous plant data, SISO or square (then the slope of ``log|det P|``).

    Returns
    -------
    int
        ``round(slope)`` when the slope is above 0.5, else 0.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> w = np.logspace(-3, 2, 300)
    >>> ho.plant_zeros_at_origin(ho.FrequencyData.from_model(ct.tf([1, 0], [1, 1]), w))
    1
    """
    return _zeros_of(_slope(data))
