"""The note's route from ideal controller data to a controller: fit, project, reduce.

Algorithm 1 of the note, with the integrators treated as structure:

1. the integrators of the ideal controller (:func:`hlddc_opt.integral_action`) are
   factored out of the data, exactly: on the unit circle ``Ψ'(z) = Ψ(z)(1 − z⁻¹)^k``
   is finite at ``z = 1``;
2. ``Ψ'`` is fitted, its order chosen against the noise of the data
   (:func:`hlddc_opt.adaptive.adaptive_fit`, or the dense Loewner interpolant of
   every point, ``interpolation="dense"``);
3. the fit (integrators back in) is projected onto its stable part (unstable modes
   keep their causal constant) — no pole is kept because it is close to the circle:
   every pole but the integrators is either strictly stable or projected;
4. balanced truncation to ``order`` states, the integrators kept;
5. the integrators go back in exactly, ``K = K' (z/(z − 1))^k`` with poles exactly at
   1, before the projection (so that it is L2-optimal for the target itself) and are
   the only modes kept as marginal by the projection and the truncation.

In continuous time (L-DDC) there is no exact finite factor for ``1/s``; there the
``k`` real poles of the fit closest to ``s = 0``, within a tenth of the lowest data
frequency (indistinguishable from an integrator on the data), are snapped onto it
and kept, and no other pole near the axis is.

Square MIMO targets (p × p, p ≥ 2). The integral structure is the same in every
channel (:func:`hlddc_opt.integral_action` refuses any other): ``K* ∝ (1 − z⁻¹)^{−k} I``
near ``z = 1``, so ``(1 − z⁻¹)^k`` is factored out of every entry of Ψ, and
``(z/(z − 1))^k I`` is put back after the fit, on the controller's input side:
``k p`` integrator states, all exactly at 1, which the projection and the truncation
keep (``order`` counts them: it must be at least ``k p``). The fit is the dense
tangential Loewner interpolant (directions: the singular vectors of the data,
:class:`hlddc_opt.Loewner`), its order read at the largest gap of the singular values
(``order_rule="gap"``); the adaptive fit is SISO only, so ``interpolation`` is
ignored for MIMO targets (a few hundred points cost well under a second).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import control as ct
import numpy as np

from ._json import PlainData
from ._models import ss_matrices
from .adaptive import AdaptiveFit, adaptive_fit
from .data import FrequencyData
from .interpolation import Loewner, LoewnerFit
from .reduction import ReductionResult, balanced_truncation
from .stability import ProjectionResult, stable_projection

__all__ = ["Interpolation", "LoewnerRoute", "loewner_route"]

Interpolation = Literal["adaptive", "dense"]


@dataclass(frozen=True, eq=False)
class LoewnerRoute(PlainData):
    """The steps of the note's route and their diagnostics.

    Attributes
    ----------
    fit : LoewnerFit
        The fit of the data with the integrators factored out.
    projection : ProjectionResult
        Its stable projection.
    reduction : ReductionResult or None
        The balanced truncation to the requested order (None when not needed).
    system : control.StateSpace
        The resulting controller, integrators included.
    integrators : int
        The integrators factored out and put back exactly, per channel (a p × p
        controller has ``integrators × p`` integrator states).
    adaptive : AdaptiveFit or None
        The adaptive fit's diagnostics (noise level, interpolation points, removed
        pole–zero pairs); None for the dense interpolant.
    """

    fit: LoewnerFit
    projection: ProjectionResult
    reduction: ReductionResult | None
    system: ct.StateSpace = field(repr=False)
    integrators: int = 0
    adaptive: AdaptiveFit | None = None


def _with_integrators(sys: ct.StateSpace, k: int) -> ct.StateSpace:
    """``sys (z/(z − 1))^k I`` with the integrator states last (one per input and
    factor), their poles exactly at 1."""
    a, b, c, d = ss_matrices(sys)
    m = b.shape[1]
    for _ in range(k):
        n = a.shape[0]
        # x_I+ = x_I + e, v = x_I + e; then sys driven by v
        a = np.block([[a, b], [np.zeros((m, n)), np.eye(m)]])
        b = np.vstack([b, np.eye(m)])
        c = np.hstack([c, d])
    return ct.ss(a, b, c, d, sys.dt)


def _fit(
    target: FrequencyData, tol: float, interpolation: Interpolation
) -> tuple[LoewnerFit, AdaptiveFit | None]:
    if interpolation == "adaptive" and target.issiso and target.nfreq >= 4:
        ad = adaptive_fit(target, tol=tol)
        return ad.fit, ad
    if not target.issiso:
        return Loewner(target).fit(None, tol=tol, order_rule="gap"), None
    return Loewner(target).fit(None, tol=tol), None


def _order_error(order: int, k: int, why: str, channels: int = 1) -> ValueError:
    each = "" if channels == 1 else f" in each of its {channels} channels"
    return ValueError(
        f"`order` = {order} cannot hold the {k} integrator(s) of the ideal controller{each} "
        f"({why}); ask for order >= {k * channels}, or use a reference with M(0) != "
        f"{'1' if channels == 1 else 'I'} to design a steady-state error in."
    )


def loewner_route(
    target: FrequencyData,
    order: int | None,
    *,
    tol: float,
    integrators: int = 0,
    integrators_reason: str = "",
    interpolation: Interpolation = "adaptive",
) -> LoewnerRoute:
    """Fit, stable projection, balanced truncation, integrators back in.

    Parameters
    ----------
    target : FrequencyData
        Ideal controller data, discrete (the hybrid design) or continuous (L-DDC),
        SISO or square p × p.
    order : int or None
        Order of the controller, integrators included; None: that of the stable part.
    tol : float
        Singular-value tolerance of the interpolation pencils.
    integrators : int, optional
        Integrators of the ideal controller in each channel
        (:attr:`hlddc_opt.IntegralAction.count`); a p × p target gets ``integrators × p``
        integrator states.
    integrators_reason : str, optional
        Why, for the message when `order` is too small.
    interpolation : {"adaptive", "dense"}, optional
        The fit: order chosen against the noise (default), or the dense Loewner
        interpolant of every point (the note's).

    Returns
    -------
    LoewnerRoute

    Raises
    ------
    ValueError
        `order` is smaller than the number of integrator states, or the target is
        not square.
    """
    k = int(integrators)
    p, m = target.shape
    if p != m:
        raise ValueError(
            f"`target` is {p}x{m}: the route needs the ideal controller of a square plant."
        )
    if order is not None and order < k * m:
        why = integrators_reason or "the reference and the plant data"
        raise _order_error(order, k, why, m)
    # a conjugate-closed Loewner pencil of N points has size 2⌊N/2⌋, one state of
    # which may be the D-term
    most = 2 * (target.nfreq // 2) - 1
    if order is not None and order > most:
        raise ValueError(
            f"`order` = {order} is larger than the data allow: {target.nfreq} frequencies "
            f"support at most {max(most, 0)} states."
        )
    if target.isdiscrete:
        return _discrete_route(target, order, tol, k, interpolation)
    return _continuous_route(target, order, tol, k, interpolation)


def _discrete_route(
    target: FrequencyData, order: int | None, tol: float, k: int, interpolation: Interpolation
) -> LoewnerRoute:
    z = target.points
    factored = target
    if k and target.issiso:
        factored = target.with_response(target.siso * (1 - 1 / z) ** k, std=target.std)
    elif k:  # every entry: K* ∝ (1 − z⁻¹)^{−k} I near z = 1
        factored = target.with_response(target.response * (1 - 1 / z) ** k, std=target.std)
    fit, ad = _fit(factored, tol, interpolation)
    # the integrators back in before the projection, exactly at z = 1: the projection
    # is then L2-optimal for the target itself (projecting the factored fit instead
    # weights the error by |1 − z⁻¹|; measured: 1.8× the ISE on the flexible
    # transmission, note's target)
    full = _with_integrators(fit.system, k)
    n_int = k * target.shape[1]
    proj = stable_projection(full, integrators=n_int, integrator_tol=1e-9, data=target)
    sys, red = proj.system, None
    if order is not None and sys.nstates > order:
        # the only marginal modes are the integrators, exactly at 1
        red = balanced_truncation(sys, order, marginal_tol=1e-12, data=target)
        sys = red.system
    return LoewnerRoute(
        fit=fit, projection=proj, reduction=red, system=sys, integrators=k, adaptive=ad
    )


def _continuous_route(
    target: FrequencyData, order: int | None, tol: float, k: int, interpolation: Interpolation
) -> LoewnerRoute:
    fit, ad = _fit(target, tol, interpolation)
    proj = stable_projection(
        fit.system,
        integrators=k * target.shape[1],
        integrator_tol=0.1 * float(target.omega[0]),
        data=target,
    )
    sys, red = proj.system, None
    if order is not None and sys.nstates > order:
        # only the snapped integrators (exactly at s = 0) are marginal
        red = balanced_truncation(sys, order, marginal_tol=0.0, data=target)
        sys = red.system
    return LoewnerRoute(
        fit=fit, projection=proj, reduction=red, system=sys, integrators=k, adaptive=ad
    )
