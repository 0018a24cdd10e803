"""Sampled-data analysis: the hybrid loop sampler -> K_d -> zero-order hold -> P.

The loop follows the toolbox's sampling convention (:mod:`hlddc_opt.sampling`):
the sampler reads ``y(kT⁻)``, and the discrete plant is ``P_d⁻``. The loop is
internally stable iff the spectral radius of the discrete closed loop, every state
of the plant and of the controller kept, is < 1: its eigenvalues are the poles of all
four closed-loop maps (r → y, r → u, d → y, d → u), so a controller pole cancelling a
plant zero on or outside the circle (or the reverse) is seen. A closed-loop pole with
``|z| >= 1 − CIRCLE_TOL`` is not stable: an exact cancellation on the circle is
computed at rounding distance from it (``ρ = 1.000000000000`` for an integrator against
the zero at ``s = 0`` of ``s/(s + 1)``, on either side of 1). Between the
instants the plant is integrated exactly under the held input (matrix
exponentials), and the integral square error against the reference's step
response is computed exactly (Van Loan's formula), not by quadrature.

Every model is first given well-conditioned real coordinates
(:func:`hlddc_opt.realization.conditioned_realization`): on python-control's
companion form of a Padé(10) delay plant (``‖A‖ ≈ 1e15``) the matrix
exponentials overflow and the ISE came out infinite for a stable loop.

Square MIMO loops (p × p plant, reference and controller) are stepped one
reference channel at a time: ``y[i, j]`` is output i for a unit step on
reference channel j, against the reference's ``m_ij``.

Several plants (a family: one model per load or operating point, as
:func:`hlddc_opt.design` takes one data set per plant) give one :class:`Evaluation`
per plant, with the same controller and reference, and the worst case over them
(:class:`FamilyEvaluation`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import NDArray

from .._json import PlainData, jsonable
from .._models import check_continuous_model, check_discrete_model, dc_gain, ss_matrices
from ..realization import conditioned_realization
from ..sampling import _discrete_minus

__all__ = [
    "CIRCLE_TOL",
    "DiscreteLoop",
    "Evaluation",
    "FamilyEvaluation",
    "closed_loop",
    "evaluate",
]

#: closed-loop poles with ``|z| >= 1 − CIRCLE_TOL`` are not stable (on the circle to
#: rounding: a double root there is computed within ~1e-8)
CIRCLE_TOL = 1e-7

Quadruple = tuple[NDArray, NDArray, NDArray, NDArray]


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Sampled-data closed loop of a discrete controller with a continuous plant.

    For a SISO loop the arrays are 1-D over time and the metrics scalars. For a
    square p × p loop (p ≥ 2) the reference channels are stepped one at a time:
    the arrays have shape (p, p, N), index ``[i, j]`` = output (or input) i for a
    unit step on reference channel j.

    Attributes
    ----------
    stable : bool
        Internal stability: spectral radius of the discrete closed loop (all four maps)
        ``< 1 − CIRCLE_TOL``.
    spectral_radius : float
        Largest modulus of the closed-loop eigenvalues (exact, from the model).
    ise : float
        ``∫_0^{t_final} (y(t) − y_M(t))² dt`` for a unit step, intersample
        behaviour included, computed exactly; for MIMO the sum of `ise_channels`.
    overshoot : float
        Peak overshoot of the continuous output, in percent of its final value;
        for MIMO the worst of the diagonal channels ``y[j, j]``.
    settling_time : float
        Last time the continuous output leaves the 2 % band around its final
        value (s); ``inf`` if it has not settled by ``t_final``. MIMO: worst
        diagonal channel.
    u_max : float
        Largest ``|u_k|`` (over every input and channel).
    final_value : float or ndarray, shape (p, p)
        Steady-state output (from the closed loop's static gain when stable).
    interaction : float
        Worst off-diagonal peak ``max_{i≠j, t} |y_ij(t)|`` (0 for SISO).
    sampling_time, t_final : float
        Sampling period T and horizon (s).
    t : ndarray, shape (N,)
        Fine time grid (s).
    y, u : ndarray, shape (N,) or (p, p, N)
        Continuous plant output and held control signal on `t`.
    y_reference : ndarray, shape (N,) or (p, p, N)
        Step responses of the reference on `t`.
    t_samples : ndarray, shape (K,)
        Sampling instants ``kT``.
    y_samples, u_samples : ndarray, shape (K,) or (p, p, K)
        ``y(kT⁻)`` and ``u_k``.
    ise_channels : ndarray, shape (p, p)
        ISE of output i for a step on reference channel j ((1, 1) for SISO).
    closed_loop : control.StateSpace
        Discrete closed loop from the reference samples to ``y_k``.
    """

    stable: bool
    spectral_radius: float
    ise: float
    overshoot: float
    settling_time: float
    u_max: float
    final_value: float | NDArray
    interaction: float
    sampling_time: float
    t_final: float
    t: NDArray = field(repr=False)
    y: NDArray = field(repr=False)
    u: NDArray = field(repr=False)
    y_reference: NDArray = field(repr=False)
    t_samples: NDArray = field(repr=False)
    y_samples: NDArray = field(repr=False)
    u_samples: NDArray = field(repr=False)
    ise_channels: NDArray = field(repr=False)
    closed_loop: ct.StateSpace = field(repr=False)

    def to_dict(self) -> dict[str, float | bool | list]:
        """The scalar metrics, and `ise_channels` as nested lists, as a plain dict."""
        return {
            "stable": bool(self.stable),
            "spectral_radius": float(self.spectral_radius),
            "ise": float(self.ise),
            "overshoot": float(self.overshoot),
            "settling_time": float(self.settling_time),
            "u_max": float(self.u_max),
            "ise_channels": np.asarray(self.ise_channels, dtype=float).tolist(),
            "interaction": float(self.interaction),
        }


def _worst(values: Sequence[float], largest: bool = True) -> float:
    """The worst of `values` (the largest, or the smallest); NaN when one is NaN."""
    vals = [float(v) for v in values]
    if any(math.isnan(v) for v in vals):
        return math.nan
    return max(vals) if largest else min(vals)


@dataclass(frozen=True, eq=False)
class FamilyEvaluation:
    """The sampled-data loops of one controller with several plants, and the worst case.

    :func:`evaluate` returns it for a sequence of plant models. It is a sequence of the
    plants' :class:`Evaluation` (``len``, indexing, iteration, in the order of the
    plants), and its scalar metrics, named as :class:`Evaluation`'s, are the worst case
    over them: with one plant they equal that plant's.

    Attributes
    ----------
    evaluations : tuple of Evaluation
        One per plant, in order.
    stable : bool
        Every loop internally stable.
    spectral_radius : float
        The largest closed-loop spectral radius.
    ise, overshoot, settling_time, u_max, interaction : float
        The largest over the plants (``ise``: the worst-case ISE).
    mean_ise : float
        The mean ISE over the plants (``inf`` if one loop is unstable).
    worst : int
        Index of the worst plant: the one with the largest spectral radius when a loop
        is unstable, else the one with the largest ISE.
    sampling_time, t_final : float
        Sampling period T and horizon (s), common to every loop.
    """

    evaluations: tuple[Evaluation, ...] = field(repr=False)
    stable: bool
    spectral_radius: float
    ise: float
    mean_ise: float
    overshoot: float
    settling_time: float
    u_max: float
    interaction: float
    worst: int
    sampling_time: float
    t_final: float

    @classmethod
    def of(cls, evaluations: Sequence[Evaluation]) -> FamilyEvaluation:
        """The worst case of `evaluations` (one per plant, same controller and horizon).

        Parameters
        ----------
        evaluations : sequence of Evaluation
            Non-empty.

        Returns
        -------
        FamilyEvaluation
        """
        evs = tuple(evaluations)
        if not evs:
            raise ValueError("`evaluations` must hold at least one Evaluation.")
        stable = all(e.stable for e in evs)
        rho = [e.spectral_radius for e in evs]
        ise = [e.ise for e in evs]
        if stable:
            worst = int(np.argmax(ise))
        else:
            worst = int(np.argmax(rho))
        return cls(
            evaluations=evs,
            stable=stable,
            spectral_radius=_worst(rho),
            ise=_worst(ise),
            mean_ise=float(np.mean(ise)),
            overshoot=_worst([e.overshoot for e in evs]),
            settling_time=_worst([e.settling_time for e in evs]),
            u_max=_worst([e.u_max for e in evs]),
            interaction=_worst([e.interaction for e in evs]),
            worst=worst,
            sampling_time=evs[0].sampling_time,
            t_final=evs[0].t_final,
        )

    def __len__(self) -> int:
        return len(self.evaluations)

    def __getitem__(self, i: int) -> Evaluation:
        return self.evaluations[i]

    def __iter__(self) -> Iterator[Evaluation]:
        return iter(self.evaluations)

    def to_dict(self) -> dict:
        """The worst-case metrics and each plant's (:meth:`Evaluation.to_dict`), plain data."""
        keys = ("stable", "spectral_radius", "ise", "mean_ise", "overshoot", "settling_time",
                "u_max", "interaction", "worst", "sampling_time", "t_final")  # fmt: skip
        out = {k: getattr(self, k) for k in keys}
        out["plants"] = [e.to_dict() for e in self.evaluations]
        return jsonable(out)


def _is_sequence(x: object) -> bool:
    return isinstance(x, Sequence) and not isinstance(x, str)


def _default_t_final(poles: NDArray, sampling_time: float) -> float:
    rate = np.min(np.abs(poles.real)) if poles.size else 1.0
    rate = rate if rate > 0 else 1.0
    return max(20.0 / rate, 20 * sampling_time)


def _check_square(plant: ct.LTI, reference: ct.LTI, controller: ct.LTI) -> int:
    """The common size p of a square loop, else a ValueError naming the argument."""
    p, m = plant.noutputs, plant.ninputs
    if p != m:
        raise ValueError(
            f"evaluate() requires a square plant (as many inputs as outputs); `plant` is {p}x{m}."
        )
    for sys, name in ((reference, "reference"), (controller, "controller")):
        if (sys.noutputs, sys.ninputs) != (p, p):
            raise ValueError(
                f"`{name}` must be {p}x{p} like the plant, got {sys.noutputs}x{sys.ninputs}."
            )
    return p


def evaluate(
    plant: ct.LTI | Sequence[ct.LTI],
    reference: ct.LTI,
    controller: ct.LTI,
    t_final: float | None = None,
    *,
    n_sub: int = 20,
) -> Evaluation | FamilyEvaluation:
    """Unit-step response and stability of the sampled-data loop.

    The controller ``K_d`` (dt = T) acts on ``e_k = r_k − y(kT⁻)``; its output is
    held over ``[kT, (k+1)T)`` and drives the continuous plant. The discrete closed
    loop is exact (ZOH discretisation, see the module convention); the continuous
    output between instants and the ISE are exact too. A square p × p loop is
    stepped on each reference channel in turn (:class:`Evaluation`).

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace, or a sequence of them
        Continuous-time plant model, SISO or square p × p; or one model per plant of a
        family (the loops of the one controller with each, :class:`FamilyEvaluation`).
    reference : control.TransferFunction or control.StateSpace
        Continuous-time reference model M, same shape (diagonal or full).
    controller : control.TransferFunction or control.StateSpace
        Discrete-time controller, same shape; its ``dt`` is the sampling period T.
    t_final : float, optional
        Horizon (s). Default: ``20/min|Re p(M)|`` (at least 20 periods).
    n_sub : int, optional
        Points per sampling period on the fine grid used for plots, overshoot,
        settling time and interaction (the ISE does not depend on it).

    Returns
    -------
    Evaluation or FamilyEvaluation
        For a sequence of plants, a :class:`FamilyEvaluation`: each plant's
        :class:`Evaluation` (the same horizon for all) and the worst case.

    Raises
    ------
    ValueError
        A non-square plant, or a reference or controller of another shape; an empty
        sequence of plants (a bad model of a sequence is named ``plant[i]``).

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> ev = ho.evaluate(ex.plant, ex.reference, ex.hlddc_note)
    >>> bool(ev.stable), ev.overshoot < 1.0
    (True, True)

    A 2 × 2 loop, stepped on each reference channel in turn:

    >>> import numpy as np, control as ct
    >>> G = ct.ss([[-1.0, 0.5], [0.3, -2.0]], np.eye(2), np.eye(2), np.zeros((2, 2)))
    >>> pi = [ct.ss(ct.tf([1.2, -1.0], [1, -1], 0.1)), ct.ss(ct.tf([0.8, -0.6], [1, -1], 0.1))]
    >>> M = ct.ss(-2 * np.eye(2), 2 * np.eye(2), np.eye(2), np.zeros((2, 2)))
    >>> ev = ho.evaluate(G, M, ct.append(*pi), t_final=5.0)
    >>> ev.y.shape[:2], ev.ise_channels.shape, bool(ev.stable), bool(ev.interaction > 0)
    ((2, 2), (2, 2), True, True)

    Several plants, one controller: each loop and the worst case.

    >>> heavy = ct.tf(ex.plant.num[0][0], [0.007, 0.07, 0.1001])  # a heavier load
    >>> fam = ho.evaluate([ex.plant, heavy], ex.reference, ex.hlddc_note)
    >>> len(fam), bool(fam.stable), fam.ise == max(e.ise for e in fam)
    (2, True, True)
    """
    if _is_sequence(plant):
        if len(plant) == 0:
            raise ValueError("`plant` must be a model or a non-empty sequence of models.")
        check_continuous_model(reference, "reference")
        check_discrete_model(controller, "controller")
        for i, pl in enumerate(plant):
            check_continuous_model(pl, f"plant[{i}]")
            try:
                _check_square(pl, reference, controller)
            except ValueError as exc:
                raise ValueError(f"`plant[{i}]`: {exc}") from None
        if t_final is None:  # one horizon for every loop: the reference's and T's
            ref_a = conditioned_realization(reference)[0]
            t_final = _default_t_final(np.linalg.eigvals(ref_a), float(controller.dt))
        return FamilyEvaluation.of(
            [evaluate(pl, reference, controller, t_final, n_sub=n_sub) for pl in plant]
        )
    check_continuous_model(plant, "plant")
    check_continuous_model(reference, "reference")
    check_discrete_model(controller, "controller")
    p = _check_square(plant, reference, controller)
    T = float(controller.dt)
    plant_q = conditioned_realization(plant)
    ref_q = conditioned_realization(reference)
    if t_final is None:
        t_final = _default_t_final(np.linalg.eigvals(ref_q[0]), T)
    t_final = float(t_final)
    if not np.isfinite(t_final) or t_final <= 0:
        raise ValueError(f"`t_final` must be a positive number (s), got {t_final!r}.")
    if int(n_sub) < 1:
        raise ValueError(f"`n_sub` must be >= 1, got {n_sub!r}.")
    loop = closed_loop(_discrete_minus(*plant_q, T), controller)
    eig = loop.poles
    rho = float(np.max(np.abs(eig))) if eig.size else 0.0
    stable = rho < 1.0 - CIRCLE_TOL
    if stable:
        final = loop.c @ np.linalg.solve(np.eye(loop.a.shape[0]) - loop.a, loop.b)
    else:
        final = dc_gain(reference).real
    sim = _simulate(plant_q, ref_q, loop, T, t_final, int(n_sub))
    diag = [_step_metrics(sim.t, sim.y[j, j], float(final[j, j])) for j in range(p)]
    off = ~np.eye(p, dtype=bool)
    interaction = float(np.max(np.abs(sim.y[off]))) if p > 1 else 0.0
    keep = sim.t_samples <= t_final * (1 + 1e-12)
    ise = np.where(np.isfinite(sim.ise), sim.ise, math.inf)
    siso = p == 1
    shape = (lambda x: x[0, 0]) if siso else (lambda x: x)
    return Evaluation(
        stable=bool(stable),
        spectral_radius=rho,
        ise=float(np.sum(ise)),
        overshoot=float(max(d[0] for d in diag)),
        settling_time=float(max(d[1] for d in diag)),
        u_max=float(np.max(np.abs(sim.u_samples[..., keep]))),
        final_value=float(final[0, 0]) if siso else np.asarray(final, dtype=float),
        interaction=interaction if np.isfinite(interaction) else math.inf,
        sampling_time=T,
        t_final=t_final,
        t=sim.t,
        y=shape(sim.y),
        u=shape(sim.u),
        y_reference=shape(sim.y_reference),
        t_samples=sim.t_samples[keep],
        y_samples=shape(sim.y_samples[..., keep]),
        u_samples=shape(sim.u_samples[..., keep]),
        ise_channels=ise,
        closed_loop=ct.ss(loop.a, loop.b, loop.c, np.zeros((p, p)), T),
    )


@dataclass(frozen=True, eq=False)
class DiscreteLoop(PlainData):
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

    A state-space `plant_d` keeps its coordinates (the loop's first states are
    its states); a transfer-function `plant_d` and the controller are realised
    in well-conditioned coordinates
    (:func:`hlddc_opt.realization.conditioned_realization`).

    Parameters
    ----------
    plant_d : control.StateSpace
        Discrete plant with no direct feedthrough (``P_d⁻`` of
        :func:`hlddc_opt.discretize`: the sampler reads ``y(kT⁻)``), shape (p, m).
    controller : control.LTI
        Discrete controller with the same dt, shape (m, p).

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
    if isinstance(plant_d, ct.StateSpace):
        ap, bp, cp, dp = ss_matrices(plant_d)
    else:
        ap, bp, cp, dp = conditioned_realization(plant_d)
    if np.any(dp):
        raise ValueError("`plant_d` must have no direct feedthrough (the sampler reads y(kT⁻)).")
    ak, bk, ck, dk = conditioned_realization(controller)
    n, nk = ap.shape[0], ak.shape[0]
    u_row = np.hstack([-dk @ cp, ck])
    a = np.block([[ap + bp @ u_row[:, :n], bp @ u_row[:, n:]], [-bk @ cp, ak]])
    b = np.vstack([bp @ dk, bk])
    c = np.hstack([cp, np.zeros((cp.shape[0], nk))])
    return DiscreteLoop(a=a, b=b, c=c, u_row=u_row, u_ref=dk, n_plant=n)


@dataclass(frozen=True, eq=False)
class _Trajectory:
    """Step responses, channel by channel: arrays (p, p, ·), `ise` (p, p)."""

    t: NDArray
    y: NDArray
    u: NDArray
    y_reference: NDArray
    t_samples: NDArray
    y_samples: NDArray
    u_samples: NDArray
    ise: NDArray


def _augmented(plant_q: Quadruple, ref_q: Quadruple) -> tuple[NDArray, NDArray, NDArray]:
    """Continuous ``w = [x; x_M; u; r]`` over one hold interval: ``ẇ = F w``, and the
    rows (p, nw) giving ``y`` and ``y_M``."""
    a, b, c, d = plant_q
    am, bm, cm, dm = ref_q
    n, nm, p = a.shape[0], am.shape[0], c.shape[0]
    iu, ir = n + nm, n + nm + p
    F = np.zeros((ir + p, ir + p))
    F[:n, :n] = a
    F[:n, iu:ir] = b
    F[n:iu, n:iu] = am
    F[n:iu, ir:] = bm
    hy = np.zeros((p, ir + p))
    hy[:, :n] = c
    hy[:, iu:ir] = d
    hm = np.zeros((p, ir + p))
    hm[:, n:iu] = cm
    hm[:, ir:] = dm
    return F, hy, hm


def _van_loan(F: NDArray, h: NDArray, tau: float) -> tuple[NDArray, NDArray]:
    """``e^{Fτ}`` and, for each row ``h_i`` of `h` (p, nw), ``∫_0^τ e^{Fᵀt} h_iᵀh_i e^{Ft}
    dt`` (stacked, (p, nw, nw)), by Van Loan's block exponential."""
    nw = F.shape[0]
    blk = np.zeros((2 * nw, 2 * nw))
    blk[:nw, :nw] = -F.T
    blk[nw:, nw:] = F
    qs = []
    for hi in h:
        blk[:nw, nw:] = np.outer(hi, hi)
        e = spla.expm(blk * tau)
        qs.append(e[nw:, nw:].T @ e[:nw, nw:])
    return spla.expm(F * tau), np.stack(qs)


def _simulate(
    plant_q: Quadruple, ref_q: Quadruple, loop: DiscreteLoop, T: float, t_final: float, n_sub: int
) -> _Trajectory:
    """Step responses of the hybrid loop, one reference channel per column: exact
    samples, exact intersample output on a sub-grid of `n_sub` points per period,
    and the exact ISE of each output and channel (Van Loan)."""
    F, hy, hm = _augmented(plant_q, ref_q)
    n, p = plant_q[0].shape[0], hy.shape[0]
    nm = F.shape[0] - n - 2 * p
    phiT, QT = _van_loan(F, hy - hm, T)
    taus = np.arange(n_sub) * (T / n_sub)
    phis = np.stack([spla.expm(F * tau) for tau in taus])  # (n_sub, nw, nw)
    n_full = math.floor(t_final / T + 1e-9)
    rem = t_final - n_full * T
    n_steps = n_full + (1 if rem > 1e-12 * T else 0)
    r = np.eye(p)  # column j: unit step on reference channel j
    xm = np.zeros((nm, p))
    z = np.zeros((loop.a.shape[0], p))
    ise = np.zeros((p, p))
    t_fine, y_fine, ym_fine = [], [], []
    ys, us = np.zeros((p, p, n_steps + 1)), np.zeros((p, p, n_steps + 1))
    w_next = np.zeros((F.shape[0], p))
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(n_steps):
            ys[..., k] = loop.c @ z
            u_k = loop.u_row @ z + loop.u_ref @ r
            us[..., k] = u_k
            w = np.vstack([z[:n], xm, u_k, r])
            if k < n_full:
                phi, Q, sub = phiT, QT, phis
            else:
                phi, Q = _van_loan(F, hy - hm, rem)
                sub = phis[taus < rem]
            ise += np.einsum("iab,aj,bj->ij", Q, w, w)
            w_next = phi @ w
            ws = sub @ w  # (n_sub, nw, p)
            t_fine.append(k * T + taus[: sub.shape[0]])
            y_fine.append(hy @ ws)
            ym_fine.append(hm @ ws)
            xm = w_next[n : n + nm]
            z = loop.a @ z + loop.b @ r
        ys[..., n_steps] = loop.c @ z
        us[..., n_steps] = loop.u_row @ z + loop.u_ref @ r
        w_end = np.vstack([z[:n], xm, np.zeros((p, p)), r])

    held = [x.size for x in t_fine]  # u_k on its interval, the last one up to t_final
    held[-1] += 1

    def timeline(pieces: list[NDArray], end: NDArray) -> NDArray:
        return np.moveaxis(np.concatenate([*pieces, end[None]]), 0, -1)  # (p, p, N)

    return _Trajectory(
        t=np.concatenate([*t_fine, [t_final]]),
        # y(t_final⁻): continuous state at t_final with the last held input
        y=timeline(y_fine, hy @ w_next),
        u=np.repeat(us[..., :n_steps], held, axis=-1),
        y_reference=timeline(ym_fine, hm @ w_end),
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
