"""Exact zero-order-hold experiments: :func:`simulate_zoh`.

The samples ``y(kTs⁻)`` of a plant driven through a hold at Ts, from rest: the exact
discretisation (a fractional input delay by the modified z-transform,
:func:`_delay_model`) simulated in blocks (:func:`_block_simulate`). Re-exported by
:mod:`hlddc_opt.excitation`.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._models import check_continuous_model, ss_matrices
from ..data import check_sampling_time
from ..realization import conditioned_realization
from ..sampling import zoh_matrices

__all__ = ["simulate_zoh"]


# ================================================================= simulation
def _block_simulate(a: NDArray, b: NDArray, c: NDArray, d: NDArray, u: NDArray) -> NDArray:
    """``x_{k+1} = A x_k + B u_k``, ``y_k = C x_k + D u_k`` from rest; u (n, m) → y (n, p).

    In blocks of B samples: the zero-state response of every block at once (a
    block-Toeplitz product of Markov parameters), the block-start states by a
    recursion over the blocks. The same sums as the sample-by-sample recursion,
    a hundred times faster in NumPy.
    """
    n, m = u.shape
    p, nx = c.shape
    if nx == 0:
        return u @ d.T
    bl = min(256, n)
    nb = -(-n // bl)
    up = np.zeros((nb * bl, m))
    up[:n] = u
    powers = [np.eye(nx)]
    for _ in range(bl):
        powers.append(a @ powers[-1])
    markov = [d] + [c @ powers[j - 1] @ b for j in range(1, bl)]
    toep = np.zeros((bl, p, bl, m))
    for i in range(bl):
        for j in range(i + 1):
            toep[i, :, j, :] = markov[i - j]
    toep = toep.reshape(bl * p, bl * m)
    ub = up.reshape(nb, bl * m)
    y_zs = ub @ toep.T  # (nb, bl·p)
    obs = np.vstack([c @ powers[i] for i in range(bl)])  # (bl·p, nx)
    ctrb = np.hstack([powers[bl - 1 - j] @ b for j in range(bl)])  # (nx, bl·m)
    drive = ub @ ctrb.T  # (nb, nx)
    a_bl = powers[bl]
    x = np.zeros((nb, nx))
    for k in range(1, nb):
        x[k] = a_bl @ x[k - 1] + drive[k - 1]
    y = y_zs + x @ obs.T
    return y.reshape(nb * bl, p)[:n]


def _delay_model(
    a: NDArray, b: NDArray, c: NDArray, d: NDArray, ts: float, frac: float
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """The discrete model of ``y(kTs⁻)`` for an input held at Ts and delayed by ``f Ts``.

    With ``0 <= f < 1`` and ``w_k`` the held input: on ``[kTs, kTs + f Ts)`` the
    plant sees ``w_{k−1}``, then ``w_k``, so ``x_{k+1} = Φ x_k + Γ_0 w_k + Γ_1 w_{k−1}``,
    ``Γ_0 = ∫_0^{(1−f)Ts} e^{As} ds B``, ``Γ_1 = e^{A(1−f)Ts} ∫_0^{f Ts} e^{As} ds B``
    (the modified z-transform; Åström & Wittenmark, *Computer-Controlled Systems*,
    ch. 2), and ``y(kTs⁻) = C x_k + D w_{k−1}``. For ``f = 0`` this is ``P_d⁻`` of
    :func:`hlddc_opt.discretize`.
    """
    nx, m = b.shape
    late, g0 = zoh_matrices(a, b, (1 - frac) * ts)  # e^{A(1−f)Ts}, Γ_0
    if frac > 0:
        early, gf = zoh_matrices(a, b, frac * ts)
        phi, g1 = late @ early, late @ gf
    else:
        phi, g1 = late, np.zeros_like(b)
    if frac == 0 and not np.any(d):
        return phi, g0, c, np.zeros_like(d)
    big_a = np.block([[phi, g1], [np.zeros((m, nx)), np.zeros((m, m))]])
    big_b = np.vstack([g0, np.eye(m)])
    return big_a, big_b, np.hstack([c, d]), np.zeros_like(d)


def simulate_zoh(
    plant: ct.LTI,
    u: ArrayLike,
    sampling_time: float,
    *,
    delay: float | ArrayLike = 0.0,
) -> NDArray[np.float64]:
    """The samples ``y(k Ts⁻)`` of a plant driven through a zero-order hold, exactly.

    The input ``u_k`` is held on ``[k Ts, (k+1) Ts)``, the plant starts at rest, and
    the output is read just before the hold switches (the toolbox's sampling
    convention, :mod:`hlddc_opt.sampling`). A continuous plant is discretised
    exactly (matrix exponentials, well-conditioned coordinates); an input delay that
    is a multiple of Ts is a shift of the samples, any other is exact too (the
    modified z-transform: the held input switches inside the period). A discrete
    `plant` with ``dt = Ts`` is simulated as it stands.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace
        Continuous (proper, stable or not) or discrete with ``dt = sampling_time``,
        shape (p, m).
    u : array_like
        The held samples: shape (n,) for one input, (n, m), or (E, n, m) for E
        experiments (simulated one after the other, each from rest).
    sampling_time : float
        Ts (s).
    delay : float or array_like of shape (m,), optional
        Input delay (s), >= 0, the same on every input or one per input; continuous
        plants only.

    Returns
    -------
    ndarray
        ``y``: shape (n,) for a SISO plant and 1-D `u`, else (n, p) or (E, n, p).

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> P = ct.tf([1.0], [1.0, 1.0])
    >>> y = ho.simulate_zoh(P, np.ones(4), 0.5)  # a step through the hold
    >>> bool(np.allclose(y, 1 - np.exp(-0.5 * np.arange(4)), rtol=0, atol=1e-15))
    True
    """
    ts = check_sampling_time(sampling_time)
    if not isinstance(plant, ct.LTI):
        raise TypeError(f"`plant` must be a python-control LTI model, got {type(plant).__name__}.")
    try:
        arr = np.asarray(u, dtype=float)
    except (TypeError, ValueError):
        raise TypeError("`u` must be an array of real samples.") from None
    if arr.ndim not in (1, 2, 3) or arr.shape[-1 if arr.ndim > 1 else 0] == 0:
        raise ValueError(f"`u` must have shape (n,), (n, m) or (E, n, m), got {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise ValueError("`u` must be finite.")
    p, m = plant.noutputs, plant.ninputs
    u3 = arr.reshape(1, -1, 1) if arr.ndim == 1 else arr[None] if arr.ndim == 2 else arr
    if u3.shape[-1] != m:
        raise ValueError(f"`u` has {u3.shape[-1]} input channel(s); `plant` has {m} input(s).")
    delays = np.broadcast_to(np.asarray(delay, dtype=float), (m,))
    if not np.all(np.isfinite(delays)) or np.any(delays < 0):
        raise ValueError(f"`delay` must be >= 0 (s), got {delay!r}.")
    discrete = not ct.isctime(plant, strict=True)
    if discrete:
        if plant.dt is True or not np.isclose(float(plant.dt), ts, rtol=1e-12, atol=0):
            raise ValueError(
                f"`plant` is discrete with dt = {plant.dt}; it must be continuous or have "
                f"dt = sampling_time = {ts}."
            )
        if np.any(delays):
            raise ValueError("`delay` applies to a continuous `plant` only.")
        a, b, c, d = ss_matrices(plant)
        out = np.stack([_block_simulate(a, b, c, d, x) for x in u3])
    else:
        check_continuous_model(plant, "plant")
        a, b, c, d = conditioned_realization(plant)
        out = np.zeros((u3.shape[0], u3.shape[1], p))
        for j in range(m):
            steps = delays[j] / ts
            shift = math.floor(steps + 1e-9)
            frac = steps - shift
            if frac < 1e-9 or frac > 1 - 1e-9:
                frac = 0.0
                shift = round(steps)
            quad = _delay_model(a, b[:, [j]], c, d[:, [j]], ts, frac)
            for e, x in enumerate(u3):
                w = np.zeros((x.shape[0], 1))
                if shift < x.shape[0]:
                    w[shift:, 0] = x[: x.shape[0] - shift, j]
                out[e] += _block_simulate(*quad, w)
    if arr.ndim == 1 and p == 1:
        return out[0, :, 0]
    return out[0] if arr.ndim <= 2 else out
