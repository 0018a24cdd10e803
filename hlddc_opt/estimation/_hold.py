"""The hold correction: the discrete ``P_Ts`` under the experiment's hold to ``P(jω)``.

:func:`_to_continuous` divides out the hold's response ``R(jω)`` with the biproper
plant's feedthrough ``P∞`` (estimated from the top of the band or given) and
estimates the alias error left per frequency. The correction and its error are in
the notes of :mod:`hlddc_opt.estimation` ("The hold").
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..sampling import holder


# ================================================================ the hold
def _hold_factor(theta: NDArray) -> NDArray:
    """``e^{−jθ}/R − 1``: what the hold correction does to a constant (the feedthrough)."""
    r = holder(1j * theta, 1.0)
    return np.exp(-1j * theta) / r - 1


def _feedthrough_fit(
    w: NDArray, c0: NDArray, sigma: NDArray, ts: float
) -> tuple[float, str, float]:
    """``P∞`` of one channel from the top of its band: (value, source, top slope).

    The top half-decade of the hold-corrected data ``C₀ = P_Ts/R`` is fitted, each line
    weighted by its standard deviation `sigma`, by ``P∞ (1 + e^{−jθ}/R − 1) + Σ_q c_q
    (s + a)^{−q}`` (``q = 1, 2, 3``, ``a`` a tenth of the top frequency, real
    coefficients): the feedthrough as the hold correction leaves it, plus a strictly
    proper remainder. ``P∞`` is kept when the data do not decay at the top (log-log
    slope above −0.5) and the fit finds it above four of its standard deviations: a
    noise floor at the top of the band is not a feedthrough.
    """
    top = w >= w[-1] / np.sqrt(10.0)
    if top.sum() < 8:
        top = np.zeros(w.size, dtype=bool)
        top[-min(w.size, 8) :] = True
    wt, ct_, st = w[top], c0[top], sigma[top]
    mag = np.abs(ct_)
    if wt.size < 6 or np.any(mag == 0):
        return 0.0, "strictly proper (too few lines at the top of the band to tell)", -1.0
    slope = float(np.polyfit(np.log(wt), np.log(mag), 1)[0])
    if slope < -0.5:
        return 0.0, f"strictly proper (slope {slope:.2f} at the top of the band)", slope
    a = wt[-1] / 10
    s = 1j * wt
    basis = np.stack([1 + _hold_factor(wt * ts), *(1 / (s + a) ** q for q in (1, 2, 3))], axis=1)
    weight = np.sqrt(2.0) / np.maximum(st, np.finfo(float).eps * mag)  # re, im: σ²/2 each
    lhs = np.vstack([(basis * weight[:, None]).real, (basis * weight[:, None]).imag])
    rhs = np.concatenate([(ct_ * weight).real, (ct_ * weight).imag])
    scale = np.linalg.norm(lhs, axis=0)
    coef, *_ = np.linalg.lstsq(lhs / scale, rhs, rcond=None)
    cov = np.linalg.pinv((lhs / scale).T @ (lhs / scale))
    value, spread = coef[0] / scale[0], np.sqrt(max(cov[0, 0], 0.0)) / scale[0]
    if abs(value) <= 4 * spread:
        return (
            0.0,
            (
                f"strictly proper (a feedthrough of {value:.3g} ± {spread:.2g} is not "
                "significant at the top of the band)"
            ),
            slope,
        )
    return float(value), "estimated", slope


def _alias_estimate(w: NDArray, c: NDArray, p_inf: float, ts: float, slope: float) -> NDArray:
    """Absolute alias error of the hold correction of one channel, per frequency.

    ``|C_sp(jω_top)| ω_top^d |Σ_{k≠0} ω_k^{−d} ω/ω_k|``, the strictly proper part
    extrapolated as ``~ s^{−d}`` from the top of the band (d >= 1 the smallest integer
    above ``|slope| − 0.3``: a lag's slope approaches −d from above).
    """
    sp = c - p_inf
    d = max(1, math.ceil(-slope - 0.3)) if p_inf == 0 else 1
    k = np.concatenate([-np.arange(2000, 0, -1), np.arange(1, 2001)])
    wk = w[:, None] + k[None, :] * (2 * np.pi / ts)
    total = np.sum((w[-1] / wk) ** d * (w[:, None] / wk), axis=1)
    return np.abs(sp[-1]) * np.abs(total)


def _to_continuous(
    w: NDArray, g: NDArray, var: NDArray, ts: float, feedthrough
) -> tuple[NDArray, NDArray, NDArray, list, NDArray]:
    """The hold correction of every channel: (response, var, P∞, sources, alias error)."""
    f, p, m = g.shape
    r = holder(1j * w, ts)
    delay = np.exp(-1j * w * ts)
    c0 = g / r[:, None, None]
    sigma = np.sqrt(var) / np.abs(r)[:, None, None]
    p_inf = np.zeros((p, m))
    sources = []
    alias = np.zeros((f, p, m))
    out = np.empty_like(g)
    for i in range(p):
        for j in range(m):
            if isinstance(feedthrough, str):
                value, source, slope = _feedthrough_fit(w, c0[:, i, j], sigma[:, i, j], ts)
            else:
                value, source = float(feedthrough[i, j]), "given"
                top = w >= w[-1] / np.sqrt(10.0)
                mag = np.abs(c0[top, i, j])
                slope = (
                    float(np.polyfit(np.log(w[top]), np.log(mag), 1)[0])
                    if top.sum() >= 2 and np.all(mag > 0)
                    else -1.0
                )
            p_inf[i, j] = value
            sources.append(source)
            out[:, i, j] = (g[:, i, j] - value * delay) / r + value
            alias[:, i, j] = _alias_estimate(w, out[:, i, j], value, ts, slope)
    norm = np.sqrt(np.sum(np.abs(out) ** 2, axis=(1, 2)))
    rel_alias = np.sqrt(np.sum(alias**2, axis=(1, 2))) / np.maximum(norm, np.finfo(float).tiny)
    return out, var / np.abs(r)[:, None, None] ** 2, p_inf, sources, rel_alias


def _check_feedthrough(feedthrough: object, shape: tuple[int, int]):
    if isinstance(feedthrough, str):
        if feedthrough != "auto":
            raise ValueError(
                f"`feedthrough` must be 'auto', a real number P∞ or a (p, m) array, got "
                f"{feedthrough!r}."
            )
        return feedthrough
    try:
        d = np.broadcast_to(np.asarray(feedthrough, dtype=float), shape)
    except (TypeError, ValueError):
        raise TypeError(
            f"`feedthrough` must be 'auto', a real number P∞ or a {shape} array, got "
            f"{feedthrough!r}."
        ) from None
    if not np.all(np.isfinite(d)):
        raise ValueError("`feedthrough` must be finite.")
    return d
