"""Margins of a square MIMO loop at the plant input: modulus and multiloop disk margins.

``L_i = K P_d⁻`` (m × m): the modulus margin ``min σ_min(I + L_i)``, the balanced
multiloop disk margin ``1/max_ω μ_Δ((T_i − S_i)/2)`` (``Δ`` diagonal complex, ``μ``
from its D-scaled upper bound :func:`mu_upper_bound`), the unstructured one
``1/max_ω σ̄((T_i − S_i)/2)``, and the loop-at-a-time loops
``l_j = L_jj − L_jr (I + L_rr)⁻¹ L_rj``. The definitions are those of
:mod:`hlddc_opt.loop_margins`, which re-exports :func:`mu_upper_bound`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import scipy.optimize as spo
from numpy.typing import NDArray

from ._crossings import _refine_extremum

__all__ = ["mu_upper_bound"]


def mu_upper_bound(m: NDArray, *, polish: float = 0.9) -> NDArray[np.float64]:
    """D-scaled upper bound of μ for a diagonal complex structure, ``inf_D σ̄(D M D⁻¹)``.

    Parameters
    ----------
    m : ndarray, shape (N, p, p)
        Matrices, one per frequency.
    polish : float, optional
        For p ≥ 3: the entries whose bound is at least `polish` times the largest
        are polished by a Nelder–Mead search on ``log D`` (the peak is what a disk
        margin needs); the others keep the coordinate-search bound.

    Returns
    -------
    ndarray, shape (N,)
        The bound: exact for p = 2 (closed form: the scaling that balances the
        off-diagonal moduli minimises the Frobenius part of ``σ̄²``); for p ≥ 3 from
        the Perron scaling of ``|M|`` refined by coordinate search on ``log D``
        (``σ̄(D M D⁻¹)`` is convex in ``log D``). Any D gives an upper bound of μ.

    Examples
    --------
    >>> import numpy as np
    >>> from hlddc_opt.loop_margins import mu_upper_bound
    >>> M = np.array([[[1.0, 4.0], [0.25, 1.0]]])  # σ̄ = 4.25, μ = 2 (rank one after scaling)
    >>> np.round(mu_upper_bound(M), 12)
    array([2.])
    """
    m = np.asarray(m, dtype=complex)
    p = m.shape[-1]
    if p == 1:
        return np.abs(m[:, 0, 0])
    if p == 2:
        a = np.abs(m[:, 0, 0]) ** 2 + np.abs(m[:, 1, 1]) ** 2
        f = a + 2 * np.abs(m[:, 0, 1]) * np.abs(m[:, 1, 0])
        det = np.abs(m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0])
        return np.sqrt((f + np.sqrt(np.maximum(f**2 - 4 * det**2, 0.0))) / 2)

    def sig(logd: NDArray) -> NDArray:
        d = np.exp(logd)
        x = d[:, :, None] * m / d[:, None, :]
        return np.linalg.svd(x, compute_uv=False)[:, 0]

    # start: the Perron scaling of |M| (d_i = sqrt(y_i/x_i), right and left Perron
    # vectors by power iteration), exact for rank one; then golden sections on each
    # log d_i in turn (σ̄(D M D⁻¹) is convex in log D) until they stop improving
    a = np.abs(m) + 1e-300
    x = np.ones(m.shape[:2])
    y = np.ones(m.shape[:2])
    for _ in range(200):
        x = np.einsum("nij,nj->ni", a, x)
        x /= np.max(x, axis=1, keepdims=True)
        y = np.einsum("nji,nj->ni", a, y)
        y /= np.max(y, axis=1, keepdims=True)
    logd = 0.5 * np.log(y / x)
    logd -= logd[:, -1:]
    best = np.minimum(sig(logd), np.linalg.svd(m, compute_uv=False)[:, 0])
    g = (math.sqrt(5) - 1) / 2
    for _ in range(6):
        before = best.copy()
        for i in range(p - 1):
            lo, hi = logd[:, i] - 3.0, logd[:, i] + 3.0
            x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)

            def at(v: NDArray, i: int = i) -> NDArray:
                ld = logd.copy()
                ld[:, i] = v
                return sig(ld)

            f1, f2 = at(x1), at(x2)
            for _ in range(48):
                left = f1 < f2
                hi = np.where(left, x2, hi)
                lo = np.where(left, lo, x1)
                x2n = np.where(left, x1, lo + g * (hi - lo))
                x1n = np.where(left, hi - g * (hi - lo), x2)
                x1, x2 = x1n, x2n
                f1, f2 = at(x1), at(x2)
            xm = (lo + hi) / 2
            fm = at(xm)
            better = fm < best
            logd[better, i] = xm[better]
            best = np.minimum(best, fm)
        if np.all(before - best <= 1e-13 * before):
            break
    for k in np.flatnonzero(best >= polish * np.max(best)):
        res = spo.minimize(
            lambda v, k=k: _sig_one(m[k], v),
            logd[k, :-1],
            method="Nelder-Mead",
            options={"xatol": 1e-10, "fatol": 1e-14 * best[k], "maxiter": 4000},
        )
        best[k] = min(best[k], float(res.fun))
    return best


def _sig_one(m: NDArray, logd: NDArray) -> float:
    """``σ̄(D M D⁻¹)`` with ``D = diag(e^{logd}, 1)``."""
    d = np.exp(np.r_[logd, 0.0])
    return float(np.linalg.svd(d[:, None] * m / d[None, :], compute_uv=False)[0])


def _input_loop(kr: NDArray, pd: NDArray) -> NDArray:
    """``L_i = K P`` (m, m, N) from the controller (m, p, N) and plant (p, m, N)."""
    return np.einsum("ijn,jkn->ikn", kr, pd)


def _mimo(w: NDArray, li: NDArray, lfun: Callable) -> dict:
    """Modulus and disk margins of a square loop at the plant input."""
    eye = np.eye(li.shape[0])

    def rd(l3: NDArray) -> NDArray:
        return eye + np.moveaxis(l3, -1, 0)  # (N, m, m)

    def half_minus_s(l3: NDArray) -> NDArray:
        return 0.5 * eye - np.linalg.inv(rd(l3))

    smin = np.linalg.svd(rd(li), compute_uv=False)[:, -1]
    mm, mm_w = _refine_extremum(
        smin, lambda x: float(np.linalg.svd(rd(lfun(np.array([x]))), compute_uv=False)[0, -1]),
        w, 1.0,
    )  # fmt: skip
    full = np.linalg.svd(half_minus_s(li), compute_uv=False)[:, 0]
    fd, _ = _refine_extremum(
        full, lambda x: float(np.linalg.svd(half_minus_s(lfun(np.array([x]))),
                                            compute_uv=False)[0, 0]),
        w, -1.0,
    )  # fmt: skip
    mu = mu_upper_bound(half_minus_s(li))
    dk, dk_w = _refine_extremum(
        mu, lambda x: float(mu_upper_bound(half_minus_s(lfun(np.array([x]))))[0]), w, -1.0
    )
    return {
        "modulus_margin": mm,
        "modulus_margin_frequency": mm_w,
        "disk_margin": 1.0 / dk if dk > 0 else math.inf,
        "disk_margin_frequency": dk_w,
        "full_disk_margin": 1.0 / fd if fd > 0 else math.inf,
    }


def _loop_at_a_time(li: NDArray, j: int) -> NDArray:
    """``l_j = L_jj − L_jr (I + L_rr)⁻¹ L_rj`` (N,), from the input loop (m, m, N)."""
    r = [k for k in range(li.shape[0]) if k != j]
    lrr = np.moveaxis(li[np.ix_(r, r)], -1, 0)
    ljr = np.moveaxis(li[np.ix_([j], r)], -1, 0)
    lrj = np.moveaxis(li[np.ix_(r, [j])], -1, 0)
    inner = np.linalg.solve(np.eye(len(r)) + lrr, lrj)
    return li[j, j] - (ljr @ inner)[:, 0, 0]
