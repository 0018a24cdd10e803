"""Crossings of a SISO loop's Nyquist curve and the margins read from them.

Gain margins (phase crossovers, the ends ``ω = 0`` and ``ω = π/T`` included), phase
margins (gain crossovers), the modulus and the balanced disk margin of one loop
``L(e^{jωT})`` given on a grid and as a function of ω; crossovers are located
between grid points and refined by ``brentq``, extrema by a bounded scalar
minimisation. The definitions are those of :mod:`hlddc_opt.loop_margins`, which
uses these for a SISO loop and for each loop-at-a-time channel of a MIMO one.
Private.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import scipy.optimize as spo
from numpy.typing import NDArray


# ======================================================================== crossings
def _roots(values: NDArray, fun: Callable[[float], float], w: NDArray) -> list[float]:
    """Roots of `fun` from the sign changes of its grid `values`, refined by brentq."""
    s = np.sign(values)
    out = [float(x) for x in w[s == 0]]
    for i in np.flatnonzero(s[:-1] * s[1:] < 0):
        try:
            out.append(float(spo.brentq(fun, w[i], w[i + 1], xtol=1e-13 * w[i + 1])))
        except ValueError:  # the interpolant has no sign change there after all
            out.append(float(w[i] if abs(values[i]) < abs(values[i + 1]) else w[i + 1]))
    return sorted(out)


def _refine_extremum(
    values: NDArray, fun: Callable[[float], float], w: NDArray, sign: float
) -> tuple[float, float]:
    """Minimum (sign = 1) or maximum (sign = −1) of `fun` near the grid extremum."""
    i = int(np.argmin(sign * values))
    best_w, best = float(w[i]), float(values[i])
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
    if hi > lo:
        res = spo.minimize_scalar(
            lambda x: sign * fun(x),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-12 * hi},
        )
        if np.isfinite(res.fun) and res.fun < sign * best:
            best_w, best = float(res.x), float(sign * res.fun)
    return best, best_w


def _disk_ranges(alpha: float) -> tuple[tuple[float, float], float]:
    """Gain range and phase (deg) implied by a balanced disk margin α."""
    if not alpha > 0:
        return (1.0, 1.0), 0.0
    lo = (1 - alpha / 2) / (1 + alpha / 2) if alpha < 2 else 0.0
    hi = (1 + alpha / 2) / (1 - alpha / 2) if alpha < 2 else math.inf
    return (float(lo), float(hi)), float(np.degrees(2 * np.arctan(alpha / 2)))


def _siso(
    w: NDArray, lg: NDArray, lfun: Callable, t: float, nyquist: float | None, at_zero
) -> dict:
    """The crossover-based margins of a SISO loop: `lg` on the grid `w`, `lfun` anywhere;
    `nyquist` π/T when the grid reaches it, `at_zero` ``L(1)`` when finite (else None)."""

    def one(x: float) -> complex:
        return complex(lfun(np.array([x]))[0])

    # gain crossovers |L| = 1 (log|L| changes sign)
    with np.errstate(divide="ignore"):
        logmag = np.log(np.abs(lg))
    wc = _roots(logmag, lambda x: math.log(max(abs(one(x)), 1e-300)), w)
    gain_x = []
    for x in wc:
        pm = float(np.remainder(np.degrees(np.angle(one(x))), 360.0) - 180.0)
        gain_x.append((x, pm))
    # phase crossovers: Im L/|L| changes sign with Re L < 0, and the ends of the band
    with np.errstate(invalid="ignore", divide="ignore"):
        sin_arg = np.where(np.abs(lg) > 0, lg.imag / np.abs(lg), 0.0)
    wp = _roots(sin_arg, lambda x: (lambda v: v.imag / max(abs(v), 1e-300))(one(x)), w)
    phase_x = []
    for x in wp:
        v = one(x)
        if v.real < 0 and np.isfinite(v.real):
            phase_x.append((x, float(-1.0 / v.real)))
    if at_zero is not None and np.isfinite(at_zero) and at_zero.real < 0:
        # the contour's crossing at z = 1 (a loop without pole there is real at ω = 0)
        phase_x.insert(0, (0.0, float(-1.0 / at_zero.real)))
    if nyquist is not None:
        v = complex(lfun(np.array([nyquist]))[0])
        if np.isfinite(v) and v.real < 0:
            phase_x.append((float(nyquist), float(-1.0 / v.real)))
    up = [(g, x) for x, g in phase_x if g > 1]
    down = [(g, x) for x, g in phase_x if g < 1]
    gm, gm_w = min(up) if up else (math.inf, math.nan)
    lgm, lgm_w = max(down) if down else (0.0, math.nan)
    if gain_x:
        pm, pm_w = min(((pm, x) for x, pm in gain_x), key=lambda q: abs(q[0]))
    else:
        pm, pm_w = math.inf, math.nan
    mm, mm_w = _refine_extremum(np.abs(1 + lg), lambda x: abs(1 + one(x)), w, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        dsk = np.abs(0.5 - 1.0 / (1.0 + lg))
    dk, dk_w = _refine_extremum(dsk, lambda x: abs(0.5 - 1.0 / (1.0 + one(x))), w, -1.0)
    est = math.inf
    for x, pm_c in gain_x:
        phi = np.radians(np.remainder(pm_c, 360.0))
        est = min(est, phi / x)
    return {
        "gain_margin": gm,
        "gain_margin_frequency": gm_w,
        "lower_gain_margin": lgm,
        "lower_gain_margin_frequency": lgm_w,
        "phase_margin": pm,
        "phase_margin_frequency": pm_w,
        "modulus_margin": mm,
        "modulus_margin_frequency": mm_w,
        "disk_margin": 1.0 / dk if dk > 0 else math.inf,
        "disk_margin_frequency": dk_w,
        "phase_crossovers": tuple(phase_x),
        "gain_crossovers": tuple(gain_x),
        "delay_margin_estimate": est,
    }
