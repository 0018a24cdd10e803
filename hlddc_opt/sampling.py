"""The sampling convention of the toolbox: sampler, zero-order hold, ``P_d⁻``.

One convention everywhere (targets, loop checks, refinement, analysis): the
sampler reads the plant output just before the hold switches,
``y_k = y(kT⁻) = C x(kT) + P∞ u_{k-1}``, so a biproper plant forms no algebraic
loop. Under this convention the discrete plant is

    P_d⁻(z) = P_d(z) − P∞ (1 − z⁻¹),

where ``P_d`` is the ZOH discretisation of ``P`` and ``P∞ = P(j∞)``; for a strictly
proper plant ``P_d⁻ = P_d``. ``ct.c2d(P, T, "zoh")`` gives ``P_d``, not ``P_d⁻``,
which is why :func:`discretize` is written here.
"""

from __future__ import annotations

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import ArrayLike, NDArray

from ._models import check_continuous_model
from .data import check_sampling_time
from .realization import conditioned_realization

__all__ = ["discretize", "holder", "zoh_matrices"]


def holder(s: ArrayLike, sampling_time: float) -> NDArray[np.complex128]:
    """Frequency response of sampler and hold, ``R(s) = (1 − e^{−sT})/(sT)``.

    This is the ideal sampler (1/T) times the zero-order hold, the factor that
    filters the plant in the note's equation (kdstar); ``R(0) = 1``.

    Parameters
    ----------
    s : array_like
        Complex frequencies (``jω`` for a frequency response).
    sampling_time : float
        Sampling period T (s).

    Returns
    -------
    ndarray
        ``R(s)``, same shape as `s`.

    Examples
    --------
    >>> import numpy as np, hlddc_opt as ho
    >>> complex(ho.holder(0.0, 0.5))
    (1+0j)
    >>> bool(abs(ho.holder(2j * np.pi / 0.5, 0.5)) < 1e-15)  # zero at the sampling frequency
    True
    """
    s = np.asarray(s, dtype=complex)
    x = s * sampling_time
    with np.errstate(divide="ignore", invalid="ignore"):
        r = -np.expm1(-x) / x
    return np.where(np.abs(x) < 1e-300, 1.0 + 0j, r)


def zoh_matrices(a: NDArray, b: NDArray, tau: float) -> tuple[NDArray, NDArray]:
    """``(e^{Aτ}, ∫_0^τ e^{At} dt B)`` from one block matrix exponential.

    Parameters
    ----------
    a, b : ndarray
        Continuous ``A`` (n, n) and ``B`` (n, m).
    tau : float
        Hold interval (s).

    Returns
    -------
    ad, bd : ndarray
        The ZOH-discretised ``A`` and ``B``.
    """
    n, m = b.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n] = a * tau
    blk[:n, n:] = b * tau
    e = spla.expm(blk)
    return e[:n, :n], e[:n, n:]


def discretize(plant: ct.LTI, sampling_time: float) -> ct.StateSpace:
    """Discrete plant seen by the controller, ``P_d⁻(z)`` (module convention).

    The plant is first given well-conditioned real coordinates
    (:func:`hlddc_opt.realization.conditioned_realization`: real sections from
    poles and zeros, balanced), never python-control's companion form, whose
    matrix exponential fails on high-order plants such as Padé delays.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace
        Continuous-time, proper plant, shape (p, m).
    sampling_time : float
        Sampling period T > 0 (s).

    Returns
    -------
    control.StateSpace
        ``x_{k+1} = A_d x_k + B_d u_k``, ``y_k = C x_k + P∞ u_{k-1}`` with dt = T.
        A biproper plant gets one extra state per input holding ``u_{k-1}``;
        the first states are those of the continuous plant's realisation.

    Examples
    --------
    >>> import control as ct, hlddc_opt as ho
    >>> Pd = ho.discretize(ct.tf([1], [1, 1]), 0.1)
    >>> Pd.dt
    0.1
    """
    check_continuous_model(plant, "plant")
    t = check_sampling_time(sampling_time)
    return _discrete_minus(*conditioned_realization(plant), t)


def _discrete_minus(a: NDArray, b: NDArray, c: NDArray, d: NDArray, t: float) -> ct.StateSpace:
    """``P_d⁻`` of the continuous realisation ``(A, B, C, D)``, in its coordinates."""
    ad, bd = zoh_matrices(a, b, t)
    if not np.any(d):
        return ct.ss(ad, bd, c, np.zeros_like(d), t)
    n, m = b.shape
    p = c.shape[0]
    A = np.block([[ad, np.zeros((n, m))], [np.zeros((m, n)), np.zeros((m, m))]])
    B = np.vstack([bd, np.eye(m)])
    C = np.hstack([c, d])
    return ct.ss(A, B, C, np.zeros((p, m)), t)
