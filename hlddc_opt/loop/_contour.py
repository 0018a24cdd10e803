"""The contour of the data-based Nyquist count: the discrete plant on and below the data.

:class:`_Contour` gives ``P_d`` anywhere on the upper half circle: the measured grid
points, a spline of ``log|P_d|`` and its phase between them, and below the data
(``ω < ω_min``) the plant's low-frequency asymptote :class:`_LowAsymptote`
(``(z − 1)^{−n}(c₀ + c₁(z − 1))``), each with its estimated relative error. The
contour's grid (:func:`_contour_grid`: the band below the data, the data grid, points
around controller poles and zeros near the circle), the loop's values on it
(:func:`_loop_values`) and the test of a plant zero on the circle
(:func:`_vanishes`) are here too. The rules they serve are in the notes of
:mod:`hlddc_opt.loop`; :func:`hlddc_opt.nyquist_check` (:mod:`hlddc_opt.loop._nyquist`)
uses them. Private.
"""

from __future__ import annotations

import control as ct
import numpy as np
from numpy.typing import NDArray

from .._memo import Kept
from .._models import discrete_response
from ..aliasing import _BodeSpline
from ..data import FrequencyData

#: points per decade of the contour below the data
LOW_BAND_DENSITY = 40
#: contours kept for the latest plants (:func:`contour_for`)
CONTOUR_CACHE = 8
_CONTOURS = Kept(CONTOUR_CACHE)


# ------------------------------------------------------------------ the contour
class _LowAsymptote:
    """Entry-wise ``P(z) ≈ (z − 1)^{−n}(c₀ + c₁(z − 1))`` from the lowest half-decade of
    `pd` (real ``c`` by least squares; ``n`` given, the plant's integrators less its zeros
    at ``s = 0``, or for MIMO the entry's log-log slope against ``|z − 1|``), and its estimated
    relative error at each point below the data: the next term, ``|c₂ u²/(c₀ + c₁ u)|``
    (``u = z − 1``, ``c₂`` from a three-term fit on twice as many points), plus the fit's
    own residual on its points."""

    def __init__(self, pd: FrequencyData, t: float, order: int | None = None) -> None:
        self.t = t
        w = pd.omega
        k = max(int(np.sum(w <= w[0] * 10**0.5)), min(8, w.size))  # the lowest half-decade
        u = np.exp(1j * w * t) - 1.0
        p, m = pd.shape
        self.n = np.zeros((p, m), dtype=int)
        self.c = np.zeros((p, m, 2))
        self.c2 = np.zeros((p, m))
        self.residual = 0.0
        for i in range(p):
            for j in range(m):
                h = pd.response[i, j]
                mag = np.abs(h[:k])
                if np.any(mag <= 0) or k < 3:
                    continue
                if order is None:  # the entry's own slope
                    slope = float(np.polyfit(np.log(np.abs(u[:k])), np.log(mag), 1)[0])
                    nij = round(-slope)
                else:  # the plant's integrators less its zeros at s = 0 (SISO)
                    nij = int(order)
                self.n[i, j] = nij
                self.c[i, j] = self._fit(h[:k], u[:k], nij, 2)
                k2 = min(2 * k, w.size)
                self.c2[i, j] = self._fit(h[:k2], u[:k2], nij, 3)[2] if k2 >= 4 else 0.0
                res = np.abs(self._eval(self.c[i, j], u[:k], nij) - h[:k]) / mag
                self.residual = max(self.residual, float(np.max(res)))

    @staticmethod
    def _fit(h: NDArray, u: NDArray, n: int, terms: int) -> NDArray:
        g = h * u**n
        basis = np.stack([u**q for q in range(terms)], axis=1) / np.abs(g)[:, None]
        rhs = g / np.abs(g)
        a = np.vstack([basis.real, basis.imag])
        b = np.concatenate([rhs.real, rhs.imag])
        return np.linalg.lstsq(a, b, rcond=None)[0]

    @staticmethod
    def _eval(c: NDArray, u: NDArray, n: int) -> NDArray:
        return (c[0] + c[1] * u) * u ** (-float(n))

    def __call__(self, omega: NDArray) -> tuple[NDArray, NDArray]:
        """Values (p, m, N) and relative error estimates (N,) at `omega`."""
        u = np.exp(1j * omega * self.t) - 1.0
        p, m = self.n.shape
        out = np.empty((p, m, omega.size), dtype=complex)
        err = np.full(omega.size, self.residual)
        for i in range(p):
            for j in range(m):
                c = self.c[i, j]
                out[i, j] = self._eval(c, u, int(self.n[i, j]))
                lead = np.maximum(np.abs(c[0] + c[1] * u), np.finfo(float).tiny)
                err = np.maximum(err, self.residual + np.abs(self.c2[i, j] * u**2) / lead)
        return out, err

    def error_at(self, omega: float) -> float:
        """The estimated relative error at `omega` (the largest below the data)."""
        return float(self(np.array([omega]))[1][0])


class _Contour:
    """The discrete plant on the contour: measured grid points, spline values between
    them, the low-frequency asymptote below them; and the error estimate of each."""

    def __init__(
        self, pd: FrequencyData, t: float, error: NDArray | None, order: int | None = None
    ) -> None:
        self.pd, self.t = pd, t
        self.w0 = float(pd.omega[0])
        self.low = _LowAsymptote(pd, t, order)
        self.error = None if error is None else np.asarray(error, dtype=float)
        self._splines = None

    def splines(self) -> list:
        if self._splines is None:
            p, m = self.pd.shape
            self._splines = [
                [_BodeSpline(self.pd.omega, self.pd.response[i, j]) for j in range(m)]
                for i in range(p)
            ]
        return self._splines

    def values(self, omega: NDArray) -> tuple[NDArray, NDArray]:
        """``P_d`` at `omega` (within ``(0, π/T)``) and the relative error estimate."""
        pd = self.pd
        p, m = pd.shape
        out = np.empty((p, m, omega.size), dtype=complex)
        err = np.zeros(omega.size)
        idx = np.clip(np.searchsorted(pd.omega, omega), 0, pd.nfreq - 1)
        exact = np.abs(pd.omega[idx] - omega) <= 1e-12 * omega
        below = omega < self.w0 * (1 - 1e-12)
        out[..., exact] = pd.response[..., idx[exact]]
        mid = ~exact & ~below
        if np.any(mid):
            sp = self.splines()
            wm = np.clip(omega[mid], pd.omega[0], pd.omega[-1])
            for i in range(p):
                for j in range(m):
                    out[i, j, mid] = sp[i][j](wm)
        if np.any(below):
            out[..., below], err[below] = self.low(omega[below])
        if self.error is not None:
            e = np.interp(omega, pd.omega, self.error)
            err[~below] = e[~below]
        return out, err


def contour_for(
    pd: FrequencyData, t: float, error: NDArray | None, order: int | None = None
) -> _Contour:
    """The :class:`_Contour` of these inputs, made once for the latest
    :data:`CONTOUR_CACHE` plants: a refinement checks every iterate on the same plant
    (its asymptote fit and splines do not depend on the controller).

    The plant's arrays are read-only (:class:`~hlddc_opt.FrequencyData`) and the entry
    holds the plant itself, so a hit is the same plant; `error` is compared by value.
    """
    key = (id(pd), float(t), None if order is None else int(order))
    hit = _CONTOURS.get(key)
    if hit is not None and hit[0] is pd and _same_error(hit[1], error):
        return hit[2]
    contour = _Contour(pd, t, error, order)
    kept = None if error is None else np.array(error, dtype=float)
    _CONTOURS.put(key, (pd, kept, contour))
    return contour


def _same_error(a: NDArray | None, b: NDArray | None) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return bool(np.array_equal(a, b))


def _loop_values(
    contour: _Contour, controller: ct.LTI, omega: NDArray, siso: bool
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """``L``, ``f = 1 + L`` (``det(I + L)``), ``|L|`` (``‖L‖₂``) and the error at `omega`."""
    p_val, err = contour.values(omega)
    k = discrete_response(controller, omega)
    if siso:
        loop = p_val[0, 0] * k[0, 0]
        return loop, 1.0 + loop, np.abs(loop), err
    loop = np.einsum("ijn,jkn->ikn", p_val, k)
    rd = np.eye(loop.shape[0]) + np.moveaxis(loop, -1, 0)
    size = np.linalg.norm(np.moveaxis(loop, -1, 0), ord=2, axis=(1, 2))
    return loop, np.linalg.det(rd), size, err


def _near_circle(values: NDArray, width: float = 0.1) -> list[tuple[float, float]]:
    """(angle, distance to the circle) of the upper-half values within `width` of it."""
    out = []
    for v in np.atleast_1d(values):
        if v.imag >= 0 and abs(abs(v) - 1.0) < width and np.isfinite(v):
            out.append((float(np.angle(v)), abs(abs(v) - 1.0)))
    return out


def _contour_grid(
    pd: FrequencyData, t: float, features: list[tuple[float, float]], low_from: float
) -> NDArray:
    """The contour's frequencies: below the data from `low_from`, the data grid, and
    ``±8`` distances around each feature (angle, distance) near the circle."""
    w0 = float(pd.omega[0])
    parts = [pd.omega]
    if low_from < w0:
        decades = np.log10(w0 / low_from)
        parts.append(np.geomspace(low_from, w0, max(2, int(LOW_BAND_DENSITY * decades)))[:-1])
    top = float(pd.omega[-1])
    for ang, dist in features:
        d = max(dist, 1e-9)
        pts = (ang + d * np.linspace(-8, 8, 33)) / t
        parts.append(pts[(pts > low_from) & (pts < top)])
    return np.unique(np.concatenate(parts))


def _vanishes(contour: _Contour, theta: float, t: float) -> bool:
    """Whether ``P_d`` (SISO) vanishes at ``e^{jθ}``: the slope of ``log|P_d|`` against
    ``log|θ − θ_p|`` over points approaching it exceeds 1/2."""
    pd = contour.pd
    nyq = np.pi / t
    w_p = theta / t
    if w_p < pd.omega[0] or w_p > nyq * (1 + 1e-9):
        return False
    if w_p >= pd.omega[-1]:  # at the top of the band (z = −1): the last points
        if pd.omega[-1] < 0.99 * nyq:
            return False  # the data stop short of it: nothing is known there
        dist = nyq - pd.omega[-8:]
        h = pd.siso[-8:]
    else:
        span = max(w_p * 1e-3, 1e-9)
        offs = span * np.geomspace(1e-3, 1.0, 8)
        w = np.concatenate([w_p - offs, w_p + offs])
        w = w[(w >= pd.omega[0]) & (w <= pd.omega[-1])]
        dist = np.abs(w - w_p)
        h = contour.values(w)[0][0, 0]
    ok = (dist > 0) & (np.abs(h) > 0)
    if np.sum(ok) < 3:
        return False
    slope = np.polyfit(np.log(dist[ok]), np.log(np.abs(h[ok])), 1)[0]
    return bool(slope > 0.5)
