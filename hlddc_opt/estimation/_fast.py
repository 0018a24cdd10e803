"""The exact discrete plant at the controller's period ``T = N Ts`` from fast discrete
data: :func:`discrete_plant_from_fast` (a finite sum of N folds, no alias tail).
Re-exported by :mod:`hlddc_opt.estimation`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..data import FrequencyData, _check_omega, check_sampling_time


# ============================================================ the exact route
def discrete_plant_from_fast(
    data: FrequencyData,
    sampling_time: float,
    *,
    omega: ArrayLike | None = None,
) -> FrequencyData:
    """The discrete plant at ``T = N Ts`` from discrete data at the experiment's Ts, exactly.

    An experiment at ``Ts = T/N`` measures ``P_Ts``, the plant under its own hold.
    The controller's hold at T is a hold of N fast samples (the fast input is the
    slow one repeated N times: zeros inserted, then filtered by
    ``H_N(z) = Σ_{m=0}^{N−1} z^{−m}``), and its sampler keeps every N-th fast
    sample, so (DESIGN.md §8)

        P_T(e^{jωT}) = (1/N) Σ_{k=0}^{N−1} P_Ts(e^{jω_k Ts}) H_N(e^{jω_k Ts}),  ω_k = ω + 2πk/T:

    a finite sum, with no alias tail and no hold correction. The sampler
    convention carries over: from ``P_Ts⁻`` (``y(kTs⁻)``) it gives ``P_T⁻``.
    The fast data are needed at every ``ω_k`` (folded into ``(0, π/Ts)`` by
    conjugation): excite them with ``multisine(..., fold=N)``.

    Parameters
    ----------
    data : FrequencyData
        Discrete data at Ts (``data.sampling_time``), e.g.
        ``estimate_frequency_data(..., kind="discrete")``.
    sampling_time : float
        T, an integer multiple N of Ts.
    omega : array_like, optional
        Frequencies of the result (rad/s), below ``π/T``; each needs its N folds in
        the data. Default: every data frequency below ``π/T`` whose folds are there.

    Returns
    -------
    FrequencyData
        Discrete data with ``sampling_time = T``; ``std`` propagated,
        ``σ_T² = (1/N²) Σ_k |H_N|² σ_k²`` (independent lines), and
        ``unstable_poles`` kept (``e^{pTs}`` and ``e^{pT}`` are outside the unit
        circle together).

    Raises
    ------
    ValueError
        T not a multiple of Ts, continuous data, a fold missing from the data.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> from hlddc_opt.excitation import fold_lines
    >>> P, T, N, L = ct.tf([1.0], [1.0, 1.0, 1.0]), 0.5, 5, 200
    >>> ts = T / N
    >>> w = 2 * np.pi * fold_lines(np.arange(1, 20), L, N) / (L * ts)
    >>> fast = ho.FrequencyData.from_model(ho.discretize(P, ts), w)
    >>> slow = ho.discrete_plant_from_fast(fast, T)
    >>> exact = slow.evaluate(ho.discretize(P, T))[0, 0]
    >>> bool(np.max(np.abs(slow.siso - exact) / np.abs(exact)) < 1e-12)
    True
    """
    if not isinstance(data, FrequencyData):
        raise TypeError(f"`data` must be a FrequencyData, got {type(data).__name__}.")
    if not data.isdiscrete:
        raise ValueError(
            "`data` must be discrete data at the experiment's period Ts "
            "(estimate_frequency_data(..., kind='discrete')), got continuous data."
        )
    ts = float(data.sampling_time)
    t = check_sampling_time(sampling_time)
    ratio = t / ts
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise ValueError(
            f"`sampling_time` = {t!r} must be an integer multiple of the data's sampling "
            f"time {ts!r} (ratio {ratio:.12g})."
        )
    wd = data.omega
    ws = 2 * np.pi / t

    def folds(w: NDArray) -> tuple[NDArray, NDArray]:
        wk = w[:, None] + ws * np.arange(n)[None, :]
        mirror = wk * ts > np.pi
        return np.where(mirror, 2 * np.pi / ts - wk, wk), mirror

    def find(wf: NDArray) -> NDArray:
        pos = np.clip(np.searchsorted(wd, wf), 1, wd.size - 1)
        near = np.where(np.abs(wd[pos - 1] - wf) <= np.abs(wd[pos] - wf), pos - 1, pos)
        near = np.where(wd.size == 1, 0, near)
        ok = np.abs(wd[near] - wf) <= 1e-9 * np.maximum(wf, wd[near])
        return np.where(ok, near, -1)

    nyq = np.pi / t
    if omega is None:
        cand = wd[wd < nyq]
        if cand.size == 0:
            raise ValueError(f"`data` has no frequency below π/T = {nyq:.6g} rad/s.")
        idx = find(folds(cand)[0])
        keep = np.all(idx >= 0, axis=1)
        if not np.any(keep):
            raise ValueError(
                f"`data` do not hold the {n} folds ω + 2πk/T of any frequency below π/T: "
                f"excite them with multisine(..., fold={n})."
            )
        w = cand[keep]
    else:
        w = _check_omega(omega)
        if w[-1] >= nyq:
            raise ValueError(f"`omega` must lie below π/T = {nyq:.6g} rad/s.")
    wf, mirror = folds(w)
    idx = find(wf)
    if np.any(idx < 0):
        i, k = np.argwhere(idx < 0)[0]
        raise ValueError(
            f"`data` lack the fold ω + 2π·{k}/T = {w[i] + ws * k:.8g} rad/s of ω = "
            f"{w[i]:.8g} (at {wf[i, k]:.8g} rad/s in (0, π/Ts)): excite the folds "
            f"(multisine(..., fold={n}))."
        )
    h = data.response[:, :, idx]  # (p, m, F, N)
    h = np.where(mirror[None, None], np.conj(h), h)
    theta = (w[:, None] + ws * np.arange(n)[None, :]) * ts
    hn = (1 - np.exp(-1j * n * theta)) / (1 - np.exp(-1j * theta))
    resp = np.sum(h * hn[None, None], axis=-1) / n
    std = None
    if data.std is not None:
        sig = data.std[idx] * np.sqrt(np.sum(np.abs(h) ** 2, axis=(0, 1)))  # (F, N)
        sig_t = np.sqrt(np.sum(np.abs(hn) ** 2 * sig**2, axis=1)) / n
        norm = np.sqrt(np.sum(np.abs(resp) ** 2, axis=(0, 1)))
        std = np.maximum(sig_t / np.maximum(norm, np.finfo(float).tiny), np.finfo(float).eps)
    return FrequencyData(w, resp, t, std=std, unstable_poles=data.unstable_poles)
