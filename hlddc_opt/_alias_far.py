"""The far alias terms of the aliasing sum, interpolated in frequency.

In :func:`hlddc_opt.sampled_plant`'s sum, the terms ``|k| > NEAR`` are evaluated at
``ω + k 2π/T`` with ``k 2π/T`` far above the target band ``(0, π/T)``: their sum

    F(ω) = Σ_{NEAR < |k| <= K} r(j(ω + kω_s)) / (j(ω + kω_s)T),    r = P − G_a in the band,

is as smooth in ω as the plant is over ``|ω| >= NEAR ω_s`` (its features are at least
``NEAR ω_s`` away, relative scale ``1/NEAR``). It is evaluated at ``m + 1`` Chebyshev
points of the target band and interpolated (barycentric formula) to the targets, with an
a posteriori estimate, the difference from the interpolant on every other point. ``m``
doubles from :data:`FAR_NODES` ``[0]`` until the estimate is below :data:`FAR_RTOL` of the
sum's value at every target, else the caller sums the terms at every target. On the
note's examples, with K = 256 terms from 2000 measured points, the estimate (and the
true error against the direct sum) is 6e-17 (4e-18) for the DC motor, 6e-11 (5e-11) for
the flexible transmission (whose terms go beyond the data band) and 8e-14 (1e-13) for
the quadruple tank, relative, from 33 nodes instead of 848, 1399 and 642 targets.
The same nodes serve the tracking objective's folded sums
(:func:`hlddc_opt.tracking_objective._fold`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "FAR_NODES",
    "FAR_RTOL",
    "NEAR",
    "barycentric",
    "chebyshev_nodes",
    "far_applies",
    "far_terms",
    "from_nodes",
]

#: alias terms ``|k| <= NEAR`` are summed at every target frequency
NEAR = 16
#: Chebyshev intervals tried for the far terms, in order
FAR_NODES = (32, 64, 128)
#: largest estimated interpolation error of the far terms, relative to the sum's value
FAR_RTOL = 1e-11


def far_applies(n_targets: int, k_terms: int) -> bool:
    """The far terms are interpolated: four times more targets than the first node set
    (a failed interpolation costs at most 1.8 times the direct sum), and the outer half
    of the terms (the truncation estimate) all beyond :data:`NEAR`."""
    return k_terms >= 2 * NEAR and n_targets > 4 * FAR_NODES[0]


def chebyshev_nodes(m: int, lo: float, hi: float) -> NDArray[np.float64]:
    """``m + 1`` Chebyshev points of the second kind on ``[lo, hi]``, increasing."""
    x = -np.cos(np.pi * np.arange(m + 1) / m)
    return lo + (hi - lo) * (x + 1.0) / 2.0


def barycentric(nodes: NDArray, values: NDArray, w: NDArray) -> NDArray:
    """The polynomial through ``(nodes, values)`` (Chebyshev points) at `w`
    (barycentric formula of the second kind; exact at the nodes)."""
    m = nodes.size - 1
    lam = (-1.0) ** np.arange(m + 1)
    lam[0] *= 0.5
    lam[-1] *= 0.5
    d = w[:, None] - nodes[None, :]
    hit = d == 0
    d[hit] = 1.0
    c = lam / d
    out = (c @ values) / c.sum(axis=1)
    rows, cols = np.nonzero(hit)
    out[rows] = values[cols]
    return out


def far_terms(
    ch: Any, top: float, t: float, w: NDArray, k_terms: int, scale: NDArray, errors: bool
) -> dict | None:
    """The far terms ``NEAR < |k| <= k_terms`` of one channel at the targets `w`.

    Parameters
    ----------
    ch : aliasing._Channel
        The channel (values in the band and asymptote).
    top : float
        Highest data frequency (rad/s).
    t : float
        T (s).
    w : ndarray
        Target frequencies (rad/s), increasing.
    k_terms : int
        K.
    scale : ndarray
        ``|P_d⁻|`` at the targets (the near terms' value): the estimate's reference.
    errors : bool
        Also the spline's error estimate of the far terms.

    Returns
    -------
    dict or None
        In the units of ``P_d⁻``: ``sum`` (``(1 − z⁻¹) F``, the far part of the value),
        ``outer`` (its part of the terms ``|k| > K/2``, the truncation estimate),
        ``interp`` (the spline's error estimate of the far terms) and ``estimate`` (the
        interpolation's); ``counts`` (pairs in the band and beyond it) and ``nodes``.
        None when no node set meets :data:`FAR_RTOL`.
    """
    ws = 2 * np.pi / t
    ks = np.r_[-k_terms:-NEAR, NEAR + 1 : k_terms + 1]
    outer = np.abs(ks) > k_terms / 2
    hold = 1 - np.exp(-1j * w * t)  # R(jω_k) = (1 − z⁻¹)/(jω_kT) for every k
    fac = np.abs(hold)

    def at(x: NDArray) -> dict:
        W = x[:, None] + ks[None, :] * ws
        vals, err, _, inside, asym = ch._evaluate(top, W, errors)
        r = np.where(inside, vals - asym, 0.0) / (1j * W * t)
        g = (err / np.abs(W * t)).sum(axis=1) if errors else np.zeros(x.size)
        return {"sum": r.sum(axis=1), "outer": (r * outer[None, :]).sum(axis=1), "g": g}

    found = from_nodes(at, w, lambda key, _: FAR_RTOL * scale / fac if key == "sum" else None)
    if found is None:
        return None
    fine, estimate, m = found
    return {
        "sum": hold * fine["sum"],
        "outer": hold * fine["outer"],
        "interp": fac * np.abs(fine["g"]),
        "estimate": fac * estimate["sum"],
        "counts": _counts(w, ks, ws, top),
        "nodes": m + 1,
    }


def from_nodes(
    evaluate: Callable[[NDArray], dict], w: NDArray, bound: Callable[[str, NDArray], Any]
) -> tuple[dict, dict, int] | None:
    """Smooth functions of ω interpolated to `w` from Chebyshev nodes of ``[w[0], w[-1]]``.

    For ``m`` in :data:`FAR_NODES` with ``m + 1`` nodes fewer than the targets (more
    would cost more than evaluating at the targets): ``evaluate(x)`` gives the functions
    (a dict of arrays) at the ``m + 1`` nodes ``x``; each is interpolated to `w`
    (:func:`barycentric`) and its estimate is the difference from the interpolant on
    every other node. The first ``m`` whose estimates are within ``bound(key,
    interpolated)`` (an array, or None for a function not checked) for every key wins.

    Returns
    -------
    tuple or None
        The interpolated functions, their estimates (of the checked keys) and ``m``;
        None when no node set meets the bounds.
    """
    for m in FAR_NODES:
        if m + 1 >= w.size:
            break
        x = chebyshev_nodes(m, w[0], w[-1])
        fine, estimate, ok = {}, {}, True
        for key, f in evaluate(x).items():
            fine[key] = barycentric(x, f, w)
            tol = bound(key, fine[key])
            if tol is not None:
                estimate[key] = np.abs(fine[key] - barycentric(x[::2], f[::2], w))
                ok = ok and bool(np.all(estimate[key] <= tol))
        if ok:
            return fine, estimate, m
    return None


def _counts(w: NDArray, ks: NDArray, ws: float, top: float) -> tuple[int, int]:
    """Pairs (target, far term) inside the data band and beyond it."""
    lim = top * (1 + 1e-9)
    pos, neg = ks[ks > 0], -ks[ks < 0]
    # |w + kω_s| = w + kω_s for k > 0; |w − kω_s| = kω_s − w for k > 0
    out = np.sum(w.size - np.searchsorted(w, lim - pos * ws, side="right"))
    out += np.sum(np.searchsorted(w, neg * ws - lim, side="left"))
    total = w.size * ks.size
    return int(total - out), int(out)
