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

__all__ = ["check_input_delay", "discretize", "holder", "split_delay", "zoh_matrices"]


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


def discretize(
    plant: ct.LTI, sampling_time: float, *, input_delay: float | ArrayLike = 0.0
) -> ct.StateSpace:
    """Discrete plant seen by the controller, ``P_d⁻(z)`` (module convention).

    The plant is first given well-conditioned real coordinates
    (:func:`hlddc_opt.realization.conditioned_realization`: real sections from
    poles and zeros, balanced), never python-control's companion form, whose
    matrix exponential fails on high-order plants such as Padé delays.

    With an input delay ``τ = (d + f) T`` (``d`` whole periods, ``0 <= f < 1``) the
    result is the modified z-transform of ``P(s) e^{−sτ}`` in state space, under the
    same convention: over ``[kT, (k+1)T)`` the delayed held input is ``u_{k−d−1}``
    until ``kT + fT`` and ``u_{k−d}`` after, so

        x_{k+1} = e^{AT} x_k + Γ_a u_{k−d−1} + Γ_b u_{k−d},
        y_k = y(kT⁻) = C x_k + P∞ u_{k−d−1},

    with ``Γ_b = ∫_0^{(1−f)T} e^{As} ds B`` and ``Γ_a = e^{A(1−f)T} ∫_0^{fT} e^{As} ds B``.
    The strictly proper part is continuous in ``τ``; the feedthrough path jumps from
    ``P∞ z^{−d}`` to ``P∞ z^{−(d+1)}`` at ``τ = dT`` (the output's jump moves from just
    before a sampling instant to the instant itself, where ``y(kT⁻)`` does not see
    it). A ``τ/T`` within 1e-10 relative of an integer counts as that integer.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace
        Continuous-time, proper plant, shape (p, m).
    sampling_time : float
        Sampling period T > 0 (s).
    input_delay : float or array_like of shape (m,), optional
        Extra input delay τ >= 0 (s), one for every input or one per input.

    Returns
    -------
    control.StateSpace
        ``x_{k+1} = A_d x_k + B_d u_k``, ``y_k = C x_k + P∞ u_{k-1}`` with dt = T
        (without delay). A biproper plant gets one extra state per input holding
        ``u_{k-1}``; a delay adds a shift register of past inputs per input (``d``
        states, ``d + 1`` when ``f > 0`` or the plant is biproper); the first states
        are those of the continuous plant's realisation.

    Raises
    ------
    ValueError
        A negative or non-finite `input_delay`, or one of the wrong shape.

    Examples
    --------
    >>> import control as ct, hlddc_opt as ho
    >>> Pd = ho.discretize(ct.tf([1], [1, 1]), 0.1)
    >>> Pd.dt
    0.1

    A delay of 2.5 periods: the modified z-transform of ``1/(s + 1)``.

    >>> Pd = ho.discretize(ct.tf([1], [1, 1]), 0.1, input_delay=0.25)
    >>> Pd.nstates, round(float(Pd.dcgain()), 12)
    (4, 1.0)
    """
    check_continuous_model(plant, "plant")
    t = check_sampling_time(sampling_time)
    delays = check_input_delay(input_delay, plant.ninputs)
    return _discrete_minus(*conditioned_realization(plant), t, delays)


def check_input_delay(input_delay: object, m: int, name: str = "input_delay") -> NDArray:
    """An input delay: a non-negative number, or one per input (shape (m,)).

    Parameters
    ----------
    input_delay : float or array_like
        The value given (s).
    m : int
        Number of plant inputs.
    name : str, optional
        Argument name, for the messages.

    Returns
    -------
    ndarray, shape (m,)
    """
    if isinstance(input_delay, bool):
        raise TypeError(f"`{name}` must be a non-negative number (s), got {input_delay!r}.")
    try:
        tau = np.asarray(input_delay, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(
            f"`{name}` must be a non-negative number (s) or one per input, got {input_delay!r}."
        ) from None
    if tau.ndim == 0:
        tau = np.full(m, float(tau))
    if tau.shape != (m,):
        raise ValueError(
            f"`{name}` must be a scalar or have one delay per input, shape ({m},); "
            f"got shape {tau.shape}."
        )
    if not np.all(np.isfinite(tau)) or np.any(tau < 0):
        raise ValueError(f"`{name}` must be finite and >= 0 (s), got {input_delay!r}.")
    return tau


def split_delay(tau: float, t: float) -> tuple[int, float]:
    """``τ = (d + f) T``: whole periods ``d`` and fraction ``0 <= f < 1``.

    A ``τ/T`` within 1e-10 relative of an integer counts as that integer (so that
    ``τ = 3 × 0.1`` is three periods, not 2.999...).

    Parameters
    ----------
    tau : float
        Delay (s), >= 0.
    t : float
        Sampling period (s).

    Returns
    -------
    d : int
    f : float
    """
    q = tau / t
    r = round(q)
    if abs(q - r) <= 1e-10 * max(1.0, q):
        return int(r), 0.0
    d = int(np.floor(q))
    return d, float(q - d)


def _discrete_minus(
    a: NDArray, b: NDArray, c: NDArray, d: NDArray, t: float, delays: NDArray | None = None
) -> ct.StateSpace:
    """``P_d⁻`` of the continuous realisation ``(A, B, C, D)``, in its coordinates, with
    the input delays `delays` (s, one per input; None: none)."""
    if delays is None or not np.any(delays):
        ad, bd = zoh_matrices(a, b, t)
        if not np.any(d):
            return ct.ss(ad, bd, c, np.zeros_like(d), t)
        n, m = b.shape
        p = c.shape[0]
        A = np.block([[ad, np.zeros((n, m))], [np.zeros((m, n)), np.zeros((m, m))]])
        B = np.vstack([bd, np.eye(m)])
        C = np.hstack([c, d])
        return ct.ss(A, B, C, np.zeros((p, m)), t)
    return _delayed_discrete(a, b, c, d, t, delays)


def _delayed_discrete(
    a: NDArray, b: NDArray, c: NDArray, d: NDArray, t: float, delays: NDArray
) -> ct.StateSpace:
    """The modified z-transform of :func:`discretize` in state space (see its notes).

    States: the plant's ``x``, then for each input ``j`` a shift register
    ``w_{j,1..r_j}`` holding ``u_{j,k−1}, ..., u_{j,k−r_j}``.
    """
    n, m = b.shape
    p = c.shape[0]
    phi = spla.expm(a * t) if n else np.zeros((0, 0))
    parts = []  # per input: (d_j, Γ_a column or None, Γ_b column, register length)
    for j in range(m):
        dj, fj = split_delay(float(delays[j]), t)
        bj = b[:, j : j + 1]
        if fj > 0:
            e1, gb = zoh_matrices(a, bj, (1 - fj) * t)
            ga = e1 @ zoh_matrices(a, bj, fj * t)[1]
        else:
            gb, ga = zoh_matrices(a, bj, t)[1], None
        uses_last = ga is not None or np.any(d[:, j])
        parts.append((dj, ga, gb, dj + 1 if uses_last else dj))
    sizes = [r for *_, r in parts]
    offs = np.concatenate([[n], n + np.cumsum(sizes)]).astype(int)
    ntot = int(offs[-1])
    A = np.zeros((ntot, ntot))
    B = np.zeros((ntot, m))
    C = np.zeros((p, ntot))
    A[:n, :n] = phi
    C[:, :n] = c
    for j, (dj, ga, gb, r) in enumerate(parts):
        o = offs[j]

        def slot(i: int, o: int = o) -> int:
            """State index of ``u_{j,k−i}`` (i >= 1)."""
            return o + i - 1

        # u_{k−d}: the input itself (d = 0) or register d
        if dj == 0:
            B[:n, j] += gb[:, 0]
        else:
            A[:n, slot(dj)] += gb[:, 0]
        if ga is not None:
            A[:n, slot(dj + 1)] += ga[:, 0]
        if np.any(d[:, j]):
            C[:, slot(dj + 1)] += d[:, j]
        if r:
            B[slot(1), j] = 1.0
            for i in range(2, r + 1):
                A[slot(i), slot(i - 1)] = 1.0
    return ct.ss(A, B, C, np.zeros((p, m)), t)
