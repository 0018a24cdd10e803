"""Sampled-data analysis: the hybrid loop sampler -> K_d -> zero-order hold -> P.

The loop follows the toolbox's sampling convention (:mod:`hlddc_opt.sampling`):
the sampler reads ``y(kT⁻)``, and the discrete plant is ``P_d⁻``. The loop is
stable iff the spectral radius of the discrete closed loop is < 1. Between the
instants the plant is integrated exactly under the held input (matrix
exponentials), and the integral square error against the reference's step
response is computed exactly (Van Loan's formula), not by quadrature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import NDArray

from .._models import check_continuous_model, check_discrete_model, dc_gain, ss_matrices
from ..exceptions import MIMONotImplementedError
from ..sampling import discretize

__all__ = ["DiscreteLoop", "Evaluation", "closed_loop", "evaluate"]


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Sampled-data closed loop of a discrete controller with a continuous plant.

    Attributes
    ----------
    stable : bool
        Spectral radius of the discrete closed loop < 1.
    spectral_radius : float
        Largest modulus of the closed-loop eigenvalues (exact, from the model).
    ise : float
        ``∫_0^{t_final} (y(t) − y_M(t))² dt`` for a unit step, intersample
        behaviour included, computed exactly.
    overshoot : float
        Peak overshoot of the continuous output, in percent of its final value.
    settling_time : float
        Last time the continuous output leaves the 2 % band around its final
        value (s); ``inf`` if it has not settled by ``t_final``.
    u_max : float
        Largest ``|u_k|``.
    final_value : float
        Steady-state output (from the closed loop's static gain when stable).
    t, y, u : ndarray
        Fine time grid (s), continuous plant output and held control signal.
    y_reference : ndarray
        Step response of the reference on ``t``.
    t_samples, y_samples, u_samples : ndarray
        Sampling instants ``kT``, ``y(kT⁻)`` and ``u_k``.
    closed_loop : control.StateSpace
        Discrete closed loop from the step reference to ``y_k``.
    """

    stable: bool
    spectral_radius: float
    ise: float
    overshoot: float
    settling_time: float
    u_max: float
    final_value: float
    sampling_time: float
    t_final: float
    t: NDArray = field(repr=False)
    y: NDArray = field(repr=False)
    u: NDArray = field(repr=False)
    y_reference: NDArray = field(repr=False)
    t_samples: NDArray = field(repr=False)
    y_samples: NDArray = field(repr=False)
    u_samples: NDArray = field(repr=False)
    closed_loop: ct.StateSpace = field(repr=False)

    def to_dict(self) -> dict[str, float | bool]:
        """The scalar metrics as a plain dict (JSON-friendly)."""
        return {
            "stable": bool(self.stable),
            "spectral_radius": float(self.spectral_radius),
            "ise": float(self.ise),
            "overshoot": float(self.overshoot),
            "settling_time": float(self.settling_time),
            "u_max": float(self.u_max),
        }


def _default_t_final(reference: ct.LTI, sampling_time: float) -> float:
    poles = np.atleast_1d(ct.poles(reference))
    rate = np.min(np.abs(poles.real)) if poles.size else 1.0
    rate = rate if rate > 0 else 1.0
    return max(20.0 / rate, 20 * sampling_time)


def evaluate(
    plant: ct.LTI,
    reference: ct.LTI,
    controller: ct.LTI,
    t_final: float | None = None,
    *,
    n_sub: int = 20,
) -> Evaluation:
    """Unit-step response and stability of the sampled-data loop.

    The controller ``K_d`` (dt = T) acts on ``e_k = r_k − y(kT⁻)``; its output is
    held over ``[kT, (k+1)T)`` and drives the continuous plant. The discrete closed
    loop is exact (ZOH discretisation, see the module convention); the continuous
    output between instants and the ISE are exact too.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace
        Continuous-time SISO plant model.
    reference : control.TransferFunction or control.StateSpace
        Continuous-time SISO reference model M.
    controller : control.TransferFunction or control.StateSpace
        Discrete-time SISO controller; its ``dt`` is the sampling period T.
    t_final : float, optional
        Horizon (s). Default: ``20/min|Re p(M)|`` (at least 20 periods).
    n_sub : int, optional
        Points per sampling period on the fine grid used for plots, overshoot
        and settling time (the ISE does not depend on it).

    Returns
    -------
    Evaluation

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> ev = ho.evaluate(ex.plant, ex.reference, ex.hlddc_note)
    >>> bool(ev.stable), ev.overshoot < 1.0
    (True, True)
    """
    check_continuous_model(plant, "plant")
    check_continuous_model(reference, "reference")
    check_discrete_model(controller, "controller")
    for sys, name in ((plant, "plant"), (reference, "reference"), (controller, "controller")):
        if sys.ninputs != 1 or sys.noutputs != 1:
            raise MIMONotImplementedError(f"`{name}` must be SISO for evaluate().")
    T = float(controller.dt)
    if t_final is None:
        t_final = _default_t_final(reference, T)
    t_final = float(t_final)
    if not np.isfinite(t_final) or t_final <= 0:
        raise ValueError(f"`t_final` must be a positive number (s), got {t_final!r}.")
    if int(n_sub) < 1:
        raise ValueError(f"`n_sub` must be >= 1, got {n_sub!r}.")
    loop = closed_loop(discretize(plant, T), controller)
    eig = np.linalg.eigvals(loop.a) if loop.a.size else np.zeros(0)
    rho = float(np.max(np.abs(eig))) if eig.size else 0.0
    stable = rho < 1.0
    if stable:
        zss = np.linalg.solve(np.eye(loop.a.shape[0]) - loop.a, loop.b)
        final = float((loop.c @ zss)[0, 0])
    else:
        final = float(dc_gain(reference)[0, 0].real)
    sim = _simulate(plant, reference, loop, T, t_final, int(n_sub))
    overshoot, settling = _step_metrics(sim.t, sim.y, final)
    keep = sim.t_samples <= t_final * (1 + 1e-12)
    return Evaluation(
        stable=bool(stable),
        spectral_radius=rho,
        ise=float(sim.ise) if np.isfinite(sim.ise) else math.inf,
        overshoot=float(overshoot),
        settling_time=float(settling),
        u_max=float(np.max(np.abs(sim.u_samples[keep]))),
        final_value=final,
        sampling_time=T,
        t_final=t_final,
        t=sim.t,
        y=sim.y,
        u=sim.u,
        y_reference=sim.y_reference,
        t_samples=sim.t_samples[keep],
        y_samples=sim.y_samples[keep],
        u_samples=sim.u_samples[keep],
        closed_loop=ct.ss(loop.a, loop.b, loop.c, np.zeros((1, 1)), T),
    )


@dataclass(frozen=True, eq=False)
class DiscreteLoop:
    """The discrete closed loop ``r → y_k`` of a strictly proper ``P_d⁻`` and a controller.

    State ``[x_P; x_K]`` (``x_P`` the state of :func:`hlddc_opt.discretize`, whose
    first states are the continuous plant's), input the reference samples ``r_k``,
    output ``y_k = y(kT⁻)``; the control is ``u_k = U z_k + u_r r_k``.

    Attributes
    ----------
    a, b, c : ndarray
        Closed-loop matrices.
    u_row, u_ref : ndarray
        ``U`` and ``u_r``.
    n_plant : int
        Number of states of ``P_d⁻``.
    """

    a: NDArray
    b: NDArray
    c: NDArray
    u_row: NDArray
    u_ref: NDArray
    n_plant: int

    @property
    def poles(self) -> NDArray[np.complex128]:
        """Closed-loop eigenvalues."""
        return np.linalg.eigvals(self.a) if self.a.size else np.zeros(0, dtype=complex)


def closed_loop(plant_d: ct.LTI, controller: ct.LTI) -> DiscreteLoop:
    """Close the loop ``e = r − y``, ``u = K e`` around a discrete plant.

    Parameters
    ----------
    plant_d : control.StateSpace
        Discrete plant with no direct feedthrough (``P_d⁻`` of
        :func:`hlddc_opt.discretize`: the sampler reads ``y(kT⁻)``).
    controller : control.LTI
        Discrete controller with the same dt.

    Returns
    -------
    DiscreteLoop

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> from hlddc_opt.analysis.sampled import closed_loop
    >>> ex = ho.examples.dc_motor()
    >>> loop = closed_loop(ho.discretize(ex.plant, 0.9), ex.tustin_note)
    >>> bool(np.max(np.abs(loop.poles)) < 1)
    True
    """
    ap, bp, cp, dp = ss_matrices(plant_d)
    if np.any(dp):
        raise ValueError("`plant_d` must have no direct feedthrough (the sampler reads y(kT⁻)).")
    ak, bk, ck, dk = ss_matrices(controller)
    n, nk = ap.shape[0], ak.shape[0]
    u_row = np.hstack([-dk @ cp, ck])
    a = np.block([[ap + bp @ u_row[:, :n], bp @ u_row[:, n:]], [-bk @ cp, ak]])
    b = np.vstack([bp @ dk, bk])
    c = np.hstack([cp, np.zeros((cp.shape[0], nk))])
    return DiscreteLoop(a=a, b=b, c=c, u_row=u_row, u_ref=dk, n_plant=n)


@dataclass(frozen=True, eq=False)
class _Trajectory:
    t: NDArray
    y: NDArray
    u: NDArray
    y_reference: NDArray
    t_samples: NDArray
    y_samples: NDArray
    u_samples: NDArray
    ise: float


def _augmented(plant: ct.LTI, reference: ct.LTI) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Continuous ``w = [x; x_M; u; r]`` over one hold interval: ``ẇ = F w``, and the
    rows giving the error ``e = y − y_M``, ``y`` and ``y_M``."""
    a, b, c, d = ss_matrices(plant)
    am, bm, cm, dm = ss_matrices(reference)
    n, nm = a.shape[0], am.shape[0]
    nw = n + nm + 2
    F = np.zeros((nw, nw))
    F[:n, :n] = a
    F[:n, n + nm] = b[:, 0]
    F[n : n + nm, n : n + nm] = am
    F[n : n + nm, n + nm + 1] = bm[:, 0]
    hy = np.zeros(nw)
    hy[:n] = c[0]
    hy[n + nm] = d[0, 0]
    hm = np.zeros(nw)
    hm[n : n + nm] = cm[0]
    hm[n + nm + 1] = dm[0, 0]
    return F, hy - hm, hy, hm


def _van_loan(F: NDArray, h: NDArray, tau: float) -> tuple[NDArray, NDArray]:
    """``(e^{Fτ}, ∫_0^τ e^{Fᵀt} hᵀh e^{Ft} dt)`` by Van Loan's block exponential."""
    nw = F.shape[0]
    blk = np.zeros((2 * nw, 2 * nw))
    blk[:nw, :nw] = -F.T
    blk[:nw, nw:] = np.outer(h, h)
    blk[nw:, nw:] = F
    e = spla.expm(blk * tau)
    phi = e[nw:, nw:]
    return phi, phi.T @ e[:nw, nw:]


def _simulate(
    plant: ct.LTI, reference: ct.LTI, loop: DiscreteLoop, T: float, t_final: float, n_sub: int
) -> _Trajectory:
    """Step response of the hybrid loop: exact samples, exact intersample output on a
    sub-grid of `n_sub` points per period, and the exact ISE (Van Loan)."""
    F, h, hy, hm = _augmented(plant, reference)
    n = ss_matrices(plant)[0].shape[0]
    nm = F.shape[0] - n - 2
    phiT, QT = _van_loan(F, h, T)
    taus = np.arange(n_sub) * (T / n_sub)
    phis = np.stack([spla.expm(F * tau) for tau in taus])  # (n_sub, nw, nw)
    n_full = math.floor(t_final / T + 1e-9)
    rem = t_final - n_full * T
    n_steps = n_full + (1 if rem > 1e-12 * T else 0)
    u_row, u_r = loop.u_row[0], float(loop.u_ref[0, 0])
    xm = np.zeros(nm)
    z = np.zeros(loop.a.shape[0])
    ise = 0.0
    t_fine, y_fine, ym_fine, u_fine = [], [], [], []
    ys, us = np.zeros(n_steps + 1), np.zeros(n_steps + 1)
    w_next = np.zeros(F.shape[0])
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(n_steps):
            ys[k] = float(loop.c[0] @ z)
            u_k = float(u_row @ z + u_r)
            us[k] = u_k
            w = np.concatenate([z[:n], xm, [u_k, 1.0]])
            if k < n_full:
                ise += float(w @ QT @ w)
                sub = phis
                w_next = phiT @ w
            else:
                _, Qr = _van_loan(F, h, rem)
                ise += float(w @ Qr @ w)
                sub = phis[taus < rem]
                w_next = spla.expm(F * rem) @ w
            ws = sub @ w
            t_fine.append(k * T + taus[: sub.shape[0]])
            y_fine.append(ws @ hy)
            ym_fine.append(ws @ hm)
            u_fine.append(np.full(sub.shape[0], u_k))
            xm = w_next[n : n + nm]
            z = loop.a @ z + loop.b[:, 0]
        ys[n_steps] = float(loop.c[0] @ z)
        us[n_steps] = float(u_row @ z + u_r)
        w_end = np.concatenate([z[:n], xm, [0.0, 1.0]])
    # y(t_final⁻): continuous state at t_final with the last held input
    y_end = float(hy @ w_next) if n_steps else 0.0
    return _Trajectory(
        t=np.concatenate([*t_fine, [t_final]]),
        y=np.concatenate([*y_fine, [y_end]]),
        u=np.concatenate([*u_fine, [us[n_steps - 1] if n_steps else 0.0]]),
        y_reference=np.concatenate([*ym_fine, [float(hm @ w_end)]]),
        t_samples=np.arange(n_steps + 1) * T,
        y_samples=ys,
        u_samples=us,
        ise=ise,
    )


def _step_metrics(t: NDArray, y: NDArray, final: float) -> tuple[float, float]:
    """Overshoot (% of the final value) and 2 % settling time of a step response."""
    if not (np.all(np.isfinite(y)) and final != 0.0):
        return math.inf, math.inf
    sgn = math.copysign(1.0, final)
    overshoot = max(0.0, (np.max(sgn * y) - abs(final)) / abs(final) * 100.0)
    outside = np.abs(y - final) > 0.02 * abs(final)
    if outside[-1]:
        return overshoot, math.inf
    if not np.any(outside):
        return overshoot, 0.0
    return overshoot, float(t[np.flatnonzero(outside)[-1] + 1])
