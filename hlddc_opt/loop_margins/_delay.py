"""The delay margin of the sampled-data loop, and its exact check.

:func:`_delay_margin` finds the smallest extra input delay at which the delayed
loop's Nyquist count changes (the definition and the method are in the notes of
:mod:`hlddc_opt.loop_margins`): :class:`_DelayedLoop` holds the return-difference
polygon of one delay, refined where it passes close to 0, and its count; the scan
in ``τ`` is guarded so that no crossing of 0 is stepped over, then bisection on the
count and a root solve of ``det(I + L_τ(ω)) = 0`` in ``(ω, τ)``.

:func:`loop_spectral_radius` is the independent check: the spectral radius of the
exact discrete closed loop with the delay (the modified z-transform), no grid, no
data. :mod:`hlddc_opt.loop_margins` re-exports it.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import scipy.linalg as spla
import scipy.optimize as spo
from numpy.typing import ArrayLike, NDArray

from .._models import check_discrete_model, discrete_response, ss_matrices
from ..data import FrequencyData
from ..loop import nyquist_check
from ..realization import conditioned_realization
from ..sampling import _discrete_minus, check_input_delay, split_delay
from ._multiloop import _input_loop
from ._sources import _Source

__all__ = ["loop_spectral_radius"]


# ===================================================================== delay margin
class _Curve:
    """The polygon ``f(ω) = det(I + L_τ(e^{jωT}))`` of one delay, on a refined grid."""

    __slots__ = ("f", "lp", "tau", "w")

    def __init__(self, tau: float, w: NDArray, f: NDArray, lp: NDArray) -> None:
        self.tau, self.w, self.f, self.lp = tau, w, f, lp


class _DelayedLoop:
    """The loop with delays ``τ`` on the inputs `mask`: its return-difference polygon,
    refined where it passes close to 0, and the Nyquist count on it."""

    #: most points a refinement adds, and its levels of bisection
    BUDGET, LEVELS = 4000, 14

    def __init__(self, src: _Source, controller: ct.LTI, mask: NDArray) -> None:
        self.src, self.K, self.mask = src, controller, mask.astype(float)
        self.T = src.T
        self.omega = getattr(src, "scan_omega", src.omega)
        self.kr = discrete_response(controller, self.omega)
        self.siso = src.shape == (1, 1)

    # ------------------------------------------------------------- evaluation
    def _loop(self, pd: NDArray, kr: NDArray) -> NDArray:
        return pd[0, 0] * kr[0, 0] if self.siso else _input_loop(kr, pd)

    def _f(self, lp: NDArray) -> NDArray:
        if self.siso:
            return 1 + lp
        return np.linalg.det(np.eye(lp.shape[0]) + np.moveaxis(lp, -1, 0))

    def at(self, tau: float, w: NDArray) -> tuple[NDArray, NDArray]:
        """``(f, L)`` at the frequencies `w` (the exact delayed sum)."""
        if w.size == 0:
            shape = () if self.siso else self.kr.shape[:1] * 2
            return np.zeros(0, complex), np.zeros((*shape, 0), complex)
        lp = self._loop(self.src.at(w, tau * self.mask), discrete_response(self.K, w))
        return self._f(lp), lp

    def grid_curve(self, tau: float) -> _Curve:
        lp = self._loop(self.src.delayed(tau * self.mask), self.kr)
        return _Curve(tau, self.omega, self._f(lp), lp)

    def on(self, tau: float, w: NDArray) -> _Curve:
        """The curve at `tau` on the points `w` (the scan grid and extra points)."""
        on_grid = np.isin(w, self.omega, assume_unique=True)
        g = self.grid_curve(tau)
        if on_grid.all():
            return g
        fx, lx = self.at(tau, w[~on_grid])
        f = np.empty(w.size, complex)
        lp = np.empty((*g.lp.shape[:-1], w.size), complex)
        f[on_grid], lp[..., on_grid] = g.f, g.lp
        f[~on_grid], lp[..., ~on_grid] = fx, lx
        return _Curve(tau, w, f, lp)

    def refine(self, c: _Curve) -> _Curve:
        """Bisect the chords that pass close to 0 (chord longer than half its distance
        from 0, or a phase turn above 45°) with exact values, level after level."""
        w, f, lp = c.w, c.f, c.lp
        added = 0
        for _ in range(self.LEVELS):
            d = np.abs(np.diff(f))
            with np.errstate(invalid="ignore", divide="ignore"):
                turn = np.abs(np.angle(f[1:] / f[:-1]))
            need = ((d > 0.5 * _segment_distance(f)) | (turn > np.pi / 4)) & (
                np.diff(w) > 1e-12 * w[1:]
            )
            idx = np.flatnonzero(need)
            if not idx.size or added >= self.BUDGET:
                break
            idx = idx[: self.BUDGET - added]
            mid = 0.5 * (w[idx] + w[idx + 1])
            fm, lm = self.at(c.tau, mid)
            order = np.argsort(np.r_[w, mid], kind="stable")
            w = np.r_[w, mid][order]
            f = np.r_[f, fm][order]
            lp = np.concatenate([lp, lm], axis=-1)[..., order]
            added += mid.size
        return _Curve(c.tau, w, f, lp)

    def curve(self, tau: float, extra: NDArray | None = None) -> _Curve:
        """The refined curve at `tau` (from the scan grid and the points `extra`)."""
        w = self.omega if extra is None else np.union1d(self.omega, extra)
        return self.refine(self.on(tau, w))

    # ---------------------------------------------------------------- verdicts
    def rate_floor(self, c: _Curve) -> NDArray:
        """Band-limited rate of change of ``det(I + L_τ)`` in τ: the derivative of
        ``det(I + e^{−jωδ} L_τ)`` at ``δ = 0``, ``ω |det(I + L) tr((I + L)⁻¹ L)|``
        (SISO ``ω |L|``)."""
        if self.siso:
            return c.w * np.abs(c.lp)
        x = np.moveaxis(c.lp, -1, 0)
        rd = np.eye(x.shape[1]) + x
        tr = np.trace(np.linalg.solve(rd, x), axis1=1, axis2=2)
        return c.w * np.abs(np.linalg.det(rd) * tr)

    def check(self, c: _Curve, reasons: list | None = None):
        """The Nyquist count (:func:`hlddc_opt.nyquist_check`) on the refined curve."""
        pd = np.empty((*self.src.shape, c.w.size), complex)
        on_grid = np.isin(c.w, self.omega, assume_unique=True)
        pd[..., on_grid] = self.src.delayed(c.tau * self.mask)
        if (~on_grid).any():
            pd[..., ~on_grid] = self.src.at(c.w[~on_grid], c.tau * self.mask)
        return nyquist_check(
            FrequencyData(c.w, pd, self.T),
            self.K,
            reasons=reasons,
            plant_unstable=self.src.unstable,
            plant_integrators=self.src.integrators,
        )

    def stable(self, c: _Curve) -> bool:
        """The Nyquist count of the delayed loop is right (``winding_stable``): the delay
        margin is where the count changes; a verdict the data leave undecided (a band
        below the data, a marginal pole) is not a change of the count."""
        return bool(self.check(c).winding_stable)

    def stable_at(self, tau: float, extra: NDArray | None = None) -> tuple[bool, _Curve]:
        c = self.curve(tau, extra)
        return self.stable(c), c

    def return_difference(self, w: float, tau: float) -> complex:
        """``det(I + L_τ(e^{jωT}))`` at one frequency, from the exact delayed sum."""
        return complex(self.at(tau, np.array([w]))[0][0])


def _segment_distance(f: NDArray) -> NDArray:
    """Distance from 0 of each chord ``[f_i, f_{i+1}]`` of the polygon `f`, shape (N − 1,)."""
    a, b = f[:-1], f[1:]
    d = b - a
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.clip(np.where(d != 0, -(a * np.conj(d)).real / np.abs(d) ** 2, 0.0), 0.0, 1.0)
    return np.abs(a + s * d)


def _segment_max(v: NDArray) -> NDArray:
    """Largest of the two ends of each chord, shape (N − 1,)."""
    return np.maximum(v[:-1], v[1:])


def _delay_margin(dl: _DelayedLoop, estimate: float, limit: float | None) -> dict:
    """The smallest delay at which the delayed loop's Nyquist count changes.

    Guarded scan on the polygon of ``f = det(I + L_τ)`` (SISO ``1 + L_τ``), refined
    with exact values wherever it passes close to 0 (:meth:`_DelayedLoop.refine`): a
    step from ``τ`` to ``τ'`` is accepted without a count when no vertex moves by
    more than half the distance of its chords from 0 (then no chord sweeps over 0:
    the count cannot change); the step is half that distance over the rate of
    change (observed, and at least the band-limited ``ω|L|``). Where the guard fails
    at the smallest step the count decides; a change brackets the crossing for
    bisection, and a root solve of ``f(ω, τ) = 0`` on the exact delayed sum gives the
    final value and frequency.
    """
    t = dl.T
    out = {"delay_margin": math.nan, "delay_margin_frequency": math.nan, "reasons": []}
    if not dl.src.exact_delay:
        out["delay_margin"] = estimate
        out["delay_search_limit"] = math.inf
        out["reasons"].append(
            "discrete plant data know nothing between the samples: the delay margin is the "
            "phase-margin formula (exact for whole-sample delays, else band-limited)"
        )
        return out
    if limit is None:
        limit = max(3 * estimate + 4 * t, 20 * t) if np.isfinite(estimate) else 100 * t
    out["delay_search_limit"] = float(limit)
    bracket, cur, sample = _scan(dl, estimate, limit)
    if sample is not None:
        out["delay_margin"] = sample
        out["reasons"].append(
            f"the loop loses stability at τ = {sample:.6g} s = {round(sample / t)}T, where the "
            "biproper plant's feedthrough path gains a sample (y(kT⁻) convention)"
        )
        return out
    if bracket is None:
        ok, _ = dl.stable_at(cur.tau, cur.w)
        if ok:
            out["delay_margin"] = float(limit)
            out["reasons"].append(
                f"the loop stayed stable for every delay up to {limit:.6g} s (the scan limit): "
                "the delay margin is at least that"
            )
            return out
        bracket = (0.0, cur.tau)  # the guard missed a crossing: bisect from the start
    a, b, pts = _bisect(dl, *bracket, cur.w)
    out["delay_margin"], out["delay_margin_frequency"] = _crossing(dl, a, b, pts)
    return out


def _scan(
    dl: _DelayedLoop, estimate: float, limit: float
) -> tuple[tuple[float, float] | None, _Curve, float | None]:
    """The guarded scan in ``τ`` from 0 to `limit` (:func:`_delay_margin`'s notes).

    Returns ``(bracket, curve, sample)``: the delays ``(τ, τ')`` between which the count
    changed (None if it did not), the last curve of the scan, and the multiple of T at
    which a biproper plant's loop loses stability when its feedthrough path gains a
    sample (None if it does not).
    """
    t = dl.T
    breaks = t * np.arange(1, int(limit / t) + 2) if dl.src.feedthrough else np.array([])
    scale = min(estimate, limit) if np.isfinite(estimate) else t
    dmax = max(t, scale / 4)
    dmin = 1e-5 * max(scale, t)
    cur = dl.curve(0.0)
    h = 1e-4 * t
    rate = np.maximum(dl.rate_floor(cur), np.abs(dl.on(h, cur.w).f - cur.f) / h)
    while cur.tau < limit * (1 - 1e-12):
        tau = cur.tau
        dist = _segment_distance(cur.f)
        step = float(np.clip(0.5 * np.min(dist / _segment_max(rate)), dmin, dmax))
        nxt = min(tau + step, limit)
        jump = breaks[(breaks > tau * (1 + 1e-12)) & (breaks <= nxt)]
        if jump.size:
            nxt = max(float(jump[0] * (1 - 1e-9)), tau + 0.5 * dmin)
        new = dl.on(nxt, cur.w)  # the same points: vertex by vertex
        moved = np.abs(new.f - cur.f)
        dt = max(nxt - tau, 1e-300)
        if np.any(_segment_max(moved) > 0.5 * dist):
            if dt > 1.01 * dmin:  # too far for the guard: retry shorter
                rate = np.maximum(rate, 2 * moved / dt)
                continue
            ok, _ = dl.stable_at(nxt, cur.w)  # at the smallest step: the count decides
            if not ok:
                return (tau, nxt), cur, None
        rate_new = np.maximum(np.maximum(moved / dt, 0.5 * rate), dl.rate_floor(new))
        extra = cur.w[np.abs(cur.f) < 4 * np.median(np.abs(cur.f))]  # keep the close ones
        cur = dl.curve(nxt, extra)
        rate = np.maximum(np.interp(cur.w, new.w, rate_new), dl.rate_floor(cur))
        if jump.size:  # the feedthrough gains a sample at τ = dT: the count decides
            b = float(jump[0])
            ok, cur = dl.stable_at(b, cur.w)
            if not ok:
                return None, cur, b
            rate = np.maximum(np.interp(cur.w, new.w, rate_new), dl.rate_floor(cur))
    return None, cur, None


def _bisect(dl: _DelayedLoop, a: float, b: float, pts: NDArray) -> tuple[float, float, NDArray]:
    """Bisection on the count between the stable delay `a` and the unstable `b`, to
    ``1e-8`` relative; the points of the last unstable curve are kept."""
    while b - a > 1e-8 * b:
        c = 0.5 * (a + b)
        ok, cc = dl.stable_at(c, pts)
        if ok:
            a = c
        else:
            b = c
            pts = cc.w
    return a, b, pts


def _crossing(dl: _DelayedLoop, a: float, b: float, pts: NDArray) -> tuple[float, float]:
    """The crossing itself, ``(τ, ω)``: ``det(I + L_τ(ω)) = 0`` solved in ``(ω, τ)`` on the
    exact delayed sum from the bisection's bracket ``[a, b]``; when the solve fails or
    lands away from the bracket, ``a`` and the frequency closest to 0 on the curve."""
    t = dl.T
    cb = dl.curve(b, pts)
    w0 = float(cb.w[int(np.argmin(np.abs(cb.f)))])
    nyq = np.pi / t

    def eq(x: NDArray) -> list[float]:
        v = dl.return_difference(float(np.clip(x[0], 1e-9, 1.0)) * nyq, float(x[1]) * t)
        return [v.real, v.imag]

    try:
        with np.errstate(all="ignore"):
            sol = spo.root(eq, [w0 / nyq, a / t], method="hybr", options={"xtol": 1e-13})
        w_star, tau_star = float(sol.x[0]) * nyq, float(sol.x[1]) * t
        scale_f = max(float(np.median(np.abs(cb.f))), 1e-300)
        good = (
            sol.success
            and 0 < w_star <= nyq
            and abs(tau_star - a) <= max(1e-3 * a, 4 * (b - a))
            and abs(complex(*eq(sol.x))) < 1e-10 * scale_f
        )
    except (ValueError, np.linalg.LinAlgError):
        good = False
    if good:
        return tau_star, w_star
    return a, w0


def _delays(src, controller, mask, res, stable, delay, max_delay) -> dict:
    """The delay margin of the delays on the inputs `mask` (or why there is none)."""
    if not delay:
        return {"delay_margin": math.nan, "delay_margin_frequency": math.nan,
                "delay_search_limit": math.nan, "reasons": []}  # fmt: skip
    if not stable:
        return {"delay_margin": 0.0, "delay_margin_frequency": math.nan,
                "delay_search_limit": 0.0, "reasons": []}  # fmt: skip
    return _delay_margin(_DelayedLoop(src, controller, mask), res["delay_margin_estimate"],
                         max_delay)  # fmt: skip


# ================================================================ exact verification
def loop_spectral_radius(
    plant: ct.LTI, controller: ct.LTI, *, input_delay: float | ArrayLike = 0.0
) -> float:
    """Spectral radius of the exact discrete closed loop, with an extra input delay.

    The independent check of a delay margin: the continuous plant ``P(s) e^{−sτ}``
    discretised exactly under the toolbox's convention (:func:`hlddc_opt.discretize`
    with ``input_delay``: the modified z-transform in state space, fractional delays
    included) in negative feedback with the discrete controller; the loop is stable
    iff the result is < 1. No frequency grid, no data.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace
        Continuous plant model (p, m), or a discrete one (``P_d⁻``, dt = T; then
        `input_delay` must be a whole number of periods).
    controller : control.TransferFunction or control.StateSpace
        Discrete controller (m, p), dt = T.
    input_delay : float or array_like of shape (m,), optional
        Extra input delay (s), common or per input.

    Returns
    -------
    float
        ``max |eig(A_cl)|``.

    Raises
    ------
    ValueError
        Shapes or sampling periods that do not match, a fractional delay on a
        discrete plant.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> mg = ho.margins(ex.plant, ex.hlddc_note)
    >>> tau = mg.delay_margin
    >>> bool(ho.loop_spectral_radius(ex.plant, ex.hlddc_note, input_delay=0.999 * tau) < 1)
    True
    >>> bool(ho.loop_spectral_radius(ex.plant, ex.hlddc_note, input_delay=1.001 * tau) > 1)
    True
    """
    check_discrete_model(controller, "controller")
    t = float(controller.dt)
    if not isinstance(plant, ct.TransferFunction | ct.StateSpace):
        raise TypeError(
            f"`plant` must be a python-control TransferFunction or StateSpace, got "
            f"{type(plant).__name__}."
        )
    if (controller.noutputs, controller.ninputs) != (plant.ninputs, plant.noutputs):
        raise ValueError(
            f"`controller` must be {plant.ninputs}x{plant.noutputs} for a "
            f"{plant.noutputs}x{plant.ninputs} plant, got "
            f"{controller.noutputs}x{controller.ninputs}."
        )
    tau = check_input_delay(input_delay, plant.ninputs)
    if ct.isctime(plant, strict=True) or plant.dt is None:
        ap, bp, cp, dp = ss_matrices(_discrete_minus(*conditioned_realization(plant), t, tau))
    else:
        check_discrete_model(plant, "plant")
        if not np.isclose(float(plant.dt), t, rtol=1e-9, atol=0):
            raise ValueError(
                f"`plant` has dt = {plant.dt} but `controller` has dt = {t:g}: they must match."
            )
        ap, bp, cp, dp = ss_matrices(plant)
        whole = [split_delay(float(x), t) for x in tau]
        if any(f for _, f in whole):
            raise ValueError(
                "`input_delay` must be a whole number of periods for a discrete `plant` "
                "(a fractional delay needs the continuous plant)."
            )
        ap, bp, cp, dp = _shift_inputs(ap, bp, cp, dp, [d for d, _ in whole])
    ak, bk, ck, dk = conditioned_realization(controller)
    m = bp.shape[1]
    e = np.linalg.inv(np.eye(m) + dk @ dp)  # u = E (C_k x_k − D_k C_p x_p)
    u_x = np.hstack([-e @ dk @ cp, e @ ck])
    y_x = np.hstack([cp, np.zeros((cp.shape[0], ak.shape[0]))]) + dp @ u_x
    n = ap.shape[0]
    top = np.hstack([ap, np.zeros((n, ak.shape[0]))]) + bp @ u_x
    bottom = np.hstack([np.zeros((ak.shape[0], n)), ak]) - bk @ y_x
    a_cl = np.vstack([top, bottom])
    eig = spla.eigvals(a_cl) if a_cl.size else np.zeros(0)
    return float(np.max(np.abs(eig))) if eig.size else 0.0


def _shift_inputs(a, b, c, d, delays: list[int]) -> tuple:
    """A discrete plant with input j delayed by `delays[j]` samples (shift registers)."""
    n, m = b.shape
    sizes = list(delays)
    ntot = n + sum(sizes)
    A = np.zeros((ntot, ntot))
    B = np.zeros((ntot, m))
    A[:n, :n] = a
    C = np.hstack([c, np.zeros((c.shape[0], ntot - n))])
    D = np.zeros_like(d)
    off = n
    for j, dj in enumerate(sizes):
        if dj == 0:
            B[:n, j] = b[:, j]
            D[:, j] = d[:, j]
            continue
        B[off, j] = 1.0
        for i in range(1, dj):
            A[off + i, off + i - 1] = 1.0
        A[:n, off + dj - 1] = b[:, j]
        C[:, off + dj - 1] = d[:, j]
        off += dj
    return A, B, C, D
