"""Sampled-data analysis: the hybrid loop sampler -> K_d -> zero-order hold -> P.

Convention (used everywhere in the toolbox: analysis, simulation and targets)
-----------------------------------------------------------------------------
The sampler reads the plant output just before the hold switches,
``y_k = y(kT⁻) = C x(kT) + P∞ u_{k-1}``, so a biproper plant forms no algebraic
loop. Under this convention the discrete plant is

    P_d⁻(z) = P_d(z) − P∞ (1 − z⁻¹),

where ``P_d`` is the ZOH discretisation of ``P`` and ``P∞ = P(j∞)``; for a strictly
proper plant ``P_d⁻ = P_d``. The loop is stable iff the spectral radius of the
discrete closed loop is < 1. Between the instants the plant is integrated exactly
under the held input (matrix exponentials), and the integral square error against
the reference's step response is computed exactly (Van Loan's formula), not by
quadrature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import ArrayLike, NDArray

from ._models import check_continuous_model, check_discrete_model, dc_gain, ss_matrices

__all__ = ["Evaluation", "discretize", "evaluate", "holder"]


def holder(s: ArrayLike, sampling_time: float) -> NDArray[np.complex128]:
    """Frequency response of sampler and hold, ``R(s) = (1 − e^{−sT})/(sT)``.

    This is the ideal sampler (1/T) times the zero-order hold, the factor that
    filters the plant in the note's equation (kdstar); ``R(0) = 1``.
    """
    s = np.asarray(s, dtype=complex)
    x = s * sampling_time
    with np.errstate(divide="ignore", invalid="ignore"):
        r = -np.expm1(-x) / x
    return np.where(np.abs(x) < 1e-300, 1.0 + 0j, r)


def _zoh_matrices(a: NDArray, b: NDArray, tau: float) -> tuple[NDArray, NDArray]:
    """``(e^{Aτ}, ∫_0^τ e^{At} dt B)`` from one matrix exponential."""
    n, m = b.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n] = a * tau
    blk[:n, n:] = b * tau
    e = spla.expm(blk)
    return e[:n, :n], e[:n, n:]


def discretize(plant: ct.LTI, sampling_time: float) -> ct.StateSpace:
    """Discrete plant seen by the controller, ``P_d⁻(z)`` (module convention).

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace
        Continuous-time, proper plant.
    sampling_time : float
        Sampling period T > 0 (s).

    Returns
    -------
    control.StateSpace
        ``x_{k+1} = A_d x_k + B_d u_k``, ``y_k = C x_k + P∞ u_{k-1}`` with dt = T.
        A biproper plant gets one extra state per input holding ``u_{k-1}``.

    Examples
    --------
    >>> import control as ct, hlddc_opt as ho
    >>> Pd = ho.discretize(ct.tf([1], [1, 1]), 0.1)
    >>> Pd.dt
    0.1
    """
    from .data import check_sampling_time

    check_continuous_model(plant, "plant")
    t = check_sampling_time(sampling_time)
    a, b, c, d = ss_matrices(plant)
    ad, bd = _zoh_matrices(a, b, t)
    if not np.any(d):
        return ct.ss(ad, bd, c, np.zeros_like(d), t)
    n, m = b.shape
    p = c.shape[0]
    A = np.block([[ad, np.zeros((n, m))], [np.zeros((m, n)), np.zeros((m, m))]])
    B = np.vstack([bd, np.eye(m)])
    C = np.hstack([c, d])
    return ct.ss(A, B, C, np.zeros((p, m)), t)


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

    def metrics(self) -> dict[str, float | bool]:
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
            raise ValueError(f"`{name}` must be SISO for evaluate().")
    T = float(controller.dt)
    if t_final is None:
        t_final = _default_t_final(reference, T)
    t_final = float(t_final)
    if not np.isfinite(t_final) or t_final <= 0:
        raise ValueError(f"`t_final` must be a positive number (s), got {t_final!r}.")
    if int(n_sub) < 1:
        raise ValueError(f"`n_sub` must be >= 1, got {n_sub!r}.")
    n_sub = int(n_sub)

    a, b, c, d = ss_matrices(plant)
    am, bm, cm, dm = ss_matrices(reference)
    ak, bk, ck, dk = ss_matrices(controller)
    n, nm, nk = a.shape[0], am.shape[0], ak.shape[0]
    ad, bd = _zoh_matrices(a, b, T)
    d0 = float(d[0, 0])

    # discrete closed loop, state z = [x; xi; u_{k-1}], input r
    nz = n + nk + 1
    ix, ik, iu = slice(0, n), slice(n, n + nk), n + nk
    Acl = np.zeros((nz, nz))
    Bcl = np.zeros((nz, 1))
    # e_k = r - C x - d0 u_prev ; u_k = ck xi + dk e_k
    e_row = np.zeros((1, nz))
    e_row[0, ix] = -c[0]
    e_row[0, iu] = -d0
    u_row = dk[0, 0] * e_row
    u_row[0, ik] += ck[0]
    u_r = float(dk[0, 0])
    Acl[ix] = ad @ np.eye(nz)[ix] + bd @ u_row
    Bcl[ix] = bd * u_r
    Acl[ik] = ak @ np.eye(nz)[ik] + bk @ e_row
    Bcl[ik] = bk * 1.0
    Acl[iu] = u_row[0]
    Bcl[iu] = u_r
    Ccl = np.zeros((1, nz))
    Ccl[0, ix] = c[0]
    Ccl[0, iu] = d0
    if d0 == 0.0:  # drop the u_{k-1} state: it only adds a zero eigenvalue
        keep = np.r_[0 : n + nk]
        Acl_m, Bcl_m, Ccl_m = Acl[np.ix_(keep, keep)], Bcl[keep], Ccl[:, keep]
    else:
        Acl_m, Bcl_m, Ccl_m = Acl, Bcl, Ccl
    eig = np.linalg.eigvals(Acl_m) if Acl_m.size else np.zeros(0)
    rho = float(np.max(np.abs(eig))) if eig.size else 0.0
    stable = rho < 1.0
    closed_loop = ct.ss(Acl_m, Bcl_m, Ccl_m, np.zeros((1, 1)), T)

    if stable:
        zss = np.linalg.solve(np.eye(nz) - Acl, Bcl)
        final = float((Ccl @ zss)[0, 0])
    else:
        final = float(dc_gain(reference)[0, 0].real)

    # continuous augmented state w = [x; x_M; u; r] on each interval
    nw = n + nm + 2
    F = np.zeros((nw, nw))
    F[:n, :n] = a
    F[:n, n + nm] = b[:, 0]
    F[n : n + nm, n : n + nm] = am
    F[n : n + nm, n + nm + 1] = bm[:, 0]
    H = np.zeros((1, nw))  # error e(t) = y - y_M
    H[0, :n] = c[0]
    H[0, n + nm] = d0
    H[0, n : n + nm] = -cm[0]
    H[0, n + nm + 1] = -dm[0, 0]
    Hy = np.zeros((1, nw))
    Hy[0, :n] = c[0]
    Hy[0, n + nm] = d0
    Hm = np.zeros((1, nw))
    Hm[0, n : n + nm] = cm[0]
    Hm[0, n + nm + 1] = dm[0, 0]

    def van_loan(tau: float) -> tuple[NDArray, NDArray]:
        blk = np.zeros((2 * nw, 2 * nw))
        blk[:nw, :nw] = -F.T
        blk[:nw, nw:] = H.T @ H
        blk[nw:, nw:] = F
        e = spla.expm(blk * tau)
        phi = e[nw:, nw:]
        return phi, phi.T @ e[:nw, nw:]

    phiT, QT = van_loan(T)
    taus = np.arange(n_sub) * (T / n_sub)
    phis = np.stack([spla.expm(F * tau) for tau in taus])  # (n_sub, nw, nw)

    n_full = math.floor(t_final / T + 1e-9)
    rem = t_final - n_full * T
    n_steps = n_full + (1 if rem > 1e-12 * T else 0)
    xm = np.zeros(nm)
    z = np.zeros(nz)
    ise = 0.0
    t_fine, y_fine, ym_fine, u_fine = [], [], [], []
    ys, us = np.zeros(n_steps + 1), np.zeros(n_steps + 1)
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(n_steps):
            ys[k] = float(Ccl[0] @ z)
            u_k = float(u_row[0] @ z + u_r)
            us[k] = u_k
            w = np.concatenate([z[ix], xm, [u_k, 1.0]])
            if k < n_full:
                ise += float(w @ QT @ w)
                sub = phis
                w_next = phiT @ w
            else:
                _, Qr = van_loan(rem)
                ise += float(w @ Qr @ w)
                sub = phis[taus < rem]
                w_next = spla.expm(F * rem) @ w
            ws = sub @ w
            t_fine.append(k * T + taus[: sub.shape[0]])
            y_fine.append(ws @ Hy[0])
            ym_fine.append(ws @ Hm[0])
            u_fine.append(np.full(sub.shape[0], u_k))
            xm = w_next[n : n + nm]
            z = Acl @ z + Bcl[:, 0]
        ys[n_steps] = float(Ccl[0] @ z)
        us[n_steps] = float(u_row[0] @ z + u_r)
        w_end = np.concatenate([z[ix], xm, [0.0, 1.0]])
    t = np.concatenate([*t_fine, [t_final]])
    # y(t_final⁻): continuous state at t_final with the last held input
    y_end = float(Hy[0] @ w_next) if n_steps else 0.0
    y = np.concatenate([*y_fine, [y_end]])
    y_ref = np.concatenate([*ym_fine, [float(Hm[0] @ w_end)]])
    u = np.concatenate([*u_fine, [us[n_steps - 1] if n_steps else 0.0]])
    t_samples = np.arange(n_steps + 1) * T
    keep_s = t_samples <= t_final * (1 + 1e-12)

    if np.all(np.isfinite(y)) and final != 0.0:
        sgn = math.copysign(1.0, final)
        overshoot = max(0.0, (np.max(sgn * y) - abs(final)) / abs(final) * 100.0)
        outside = np.abs(y - final) > 0.02 * abs(final)
        if outside[-1]:
            settling = math.inf
        elif not np.any(outside):
            settling = 0.0
        else:
            settling = float(t[np.flatnonzero(outside)[-1] + 1])
    else:
        overshoot, settling = math.inf, math.inf
    if not np.isfinite(ise):
        ise = math.inf
    return Evaluation(
        stable=bool(stable),
        spectral_radius=rho,
        ise=float(ise),
        overshoot=float(overshoot),
        settling_time=float(settling),
        u_max=float(np.max(np.abs(us[keep_s]))),
        final_value=final,
        sampling_time=T,
        t_final=t_final,
        t=t,
        y=y,
        u=u,
        y_reference=y_ref,
        t_samples=t_samples[keep_s],
        y_samples=ys[keep_s],
        u_samples=us[keep_s],
        closed_loop=closed_loop,
    )
