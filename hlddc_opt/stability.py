"""Stable projection (additive L2 decomposition) and stability checks.

Discrete time: with the modes split as ``H = D + H_s + H_u`` (``|p| < 1`` in
``H_s``, ``|p| > 1`` in ``H_u``), the L2 projection of ``H`` onto the causal,
stable functions on the unit circle keeps ``H_s`` and the causal constant of
``H_u``: expanding ``C_u (zI − A_u)⁻¹ B_u = −Σ_k C_u A_u^{−(k+1)} B_u z^k``, its
``z⁰`` term ``−C_u A_u⁻¹ B_u`` goes into ``D`` (dropping it loses accuracy).
Continuous time: the anti-stable part has no constant term and is dropped.

Everything is written with the matrices ``(A, B, C, D)``, so MIMO models (any p × m)
go through unchanged: ``D`` and the causal constant are p × m.

Marginal poles, within ``marginal_tol`` of the boundary (the integrator at
``z = 1`` or ``s = 0``), are kept as an explicit, reported choice; real ones near
``z = 1`` (``s = 0``) are snapped onto it so the integrator is exact.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import NDArray

from ._json import PlainData
from ._models import ss_matrices
from .data import FrequencyData
from .realization import block_diagonal_split, conditioned_realization

__all__ = ["ProjectionResult", "is_marginal", "pole_radius", "stable_projection"]

DEFAULT_MARGINAL_TOL = 1e-5


def is_marginal(p: complex, discrete: bool, tol: float) -> bool:
    """Pole within `tol` of the stability boundary.

    Parameters
    ----------
    p : complex
        The pole.
    discrete : bool
        Unit circle (True) or imaginary axis (False).
    tol : float
        ``||p| − 1|`` (discrete) or ``|Re p|/max(1, |p|)`` (continuous) bound.

    Returns
    -------
    bool
    """
    if discrete:
        return abs(abs(p) - 1.0) <= tol
    return abs(p.real) <= tol * max(1.0, abs(p))


def _as_state_space(sys: ct.LTI) -> ct.StateSpace:
    """A state space of `sys`; a MIMO transfer function through
    :func:`conditioned_realization` (python-control 0.10 needs slycot for it)."""
    if isinstance(sys, ct.StateSpace):
        return sys
    if sys.ninputs == 1 and sys.noutputs == 1:
        return ct.ss(sys)
    return ct.ss(*conditioned_realization(sys), sys.dt)


def _is_stable(p: complex, discrete: bool) -> bool:
    return abs(p) < 1.0 if discrete else p.real < 0.0


def pole_radius(sys: ct.LTI) -> float:
    """Stability figure of a model: ``< 1`` (discrete) or ``< 0`` (continuous) when stable.

    Parameters
    ----------
    sys : control.LTI
        Continuous or discrete model.

    Returns
    -------
    float
        The largest pole modulus of a discrete model; for a continuous model the
        spectral abscissa, the largest real part of its poles.
    """
    poles = np.atleast_1d(ct.poles(sys))
    if poles.size == 0:
        return 0.0 if ct.isdtime(sys, strict=True) else -np.inf
    return float(np.max(np.abs(poles)) if ct.isdtime(sys, strict=True) else np.max(poles.real))


def _integrator_poles(a: NDArray, count: int, origin: float, tol: float) -> list[complex]:
    """The `count` real eigenvalues of `a` closest to `origin` and within `tol` of it."""
    if count <= 0 or a.size == 0:
        return []
    eig = np.linalg.eigvals(a)
    real = eig[np.abs(eig.imag) <= 1e-12 * np.maximum(1.0, np.abs(eig))]
    near = sorted((p for p in real if abs(p - origin) <= tol), key=lambda p: abs(p - origin))
    return [complex(p.real) for p in near[:count]]


def _snap(a: NDArray, target: float, tol: float) -> list[tuple[float, float]]:
    """Put real 1x1 Schur blocks within `tol` of `target` exactly on it (in place)."""
    snapped = []
    n = a.shape[0]
    for i in range(n):
        lower = i + 1 < n and a[i + 1, i] != 0
        upper = i > 0 and a[i, i - 1] != 0
        if not lower and not upper and abs(a[i, i] - target) <= tol:
            snapped.append((float(a[i, i]), target))
            a[i, i] = target
    return snapped


@dataclass(frozen=True, eq=False)
class ProjectionResult(PlainData):
    """Result of :func:`stable_projection`.

    Attributes
    ----------
    system : control.StateSpace
        Stable part, marginal modes (if kept) and, in discrete time, the causal
        constant of the unstable part.
    stable_poles, marginal_poles, unstable_poles : ndarray
        Poles kept, kept as marginal, and removed.
    causal_constant : ndarray, shape (p, m)
        ``−C_u A_u⁻¹ B_u`` added to ``D`` (zero in continuous time).
    snapped : list of (float, float)
        Marginal poles moved onto ``z = 1`` / ``s = 0``: (before, after).
    error : ndarray or None
        Relative error of ``system`` on the data passed, per frequency.
    error_before : ndarray or None
        The same for the model before projection.
    """

    system: ct.StateSpace = field(repr=False)
    stable_poles: NDArray
    marginal_poles: NDArray
    unstable_poles: NDArray
    causal_constant: NDArray = field(repr=False)
    snapped: list
    error: NDArray | None = field(repr=False, default=None)
    error_before: NDArray | None = field(repr=False, default=None)

    @property
    def max_error(self) -> float:
        """Largest relative error on the data (NaN without data)."""
        return float(np.max(self.error)) if self.error is not None else float("nan")

    @property
    def median_error(self) -> float:
        """Median relative error on the data (NaN without data)."""
        return float(np.median(self.error)) if self.error is not None else float("nan")


def stable_projection(
    sys: ct.StateSpace,
    *,
    marginal_tol: float = DEFAULT_MARGINAL_TOL,
    keep_marginal: bool = True,
    snap: bool = True,
    data: FrequencyData | None = None,
    integrators: int | None = None,
    integrator_tol: float | None = None,
) -> ProjectionResult:
    """Project a model onto its stable (and, by choice, marginal) part.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous or discrete model, SISO or MIMO (a MIMO transfer function is
        realised without slycot, :func:`hlddc_opt.conditioned_realization`).
    marginal_tol : float, optional
        Poles within this distance of the boundary (``||p| − 1|`` discrete,
        ``|Re p|/max(1, |p|)`` continuous) are marginal.
    keep_marginal : bool, optional
        Keep marginal poles (default); else treat them as unstable.
    snap : bool, optional
        Move real marginal poles near ``z = 1`` (``s = 0``) exactly onto it.
    data : FrequencyData, optional
        Data on which to report the projection error.
    integrators : int, optional
        The number of integrators the model must keep (structure known in advance,
        :func:`hlddc_opt.integral_action`). With it, only that many real poles
        closest to ``s = 0`` / ``z = 1`` (and within `integrator_tol` of it) are kept
        as marginal and snapped onto it; every other pole is kept only if it is
        strictly stable, whatever its distance to the boundary (no other pole is
        ever kept as "marginal"). Default: every pole within `marginal_tol` of the
        boundary is marginal (`keep_marginal`).
    integrator_tol : float, optional
        Largest distance ``|p − 1|`` (discrete) or ``|p|`` (continuous) of a pole
        taken as an integrator; default `marginal_tol`.

    Returns
    -------
    ProjectionResult

    Examples
    --------
    >>> import control as ct, hlddc_opt as ho
    >>> H = ct.ss(ct.tf([1, 0.5], [1, -2.5, 1], 1.0))  # poles 2 and 0.5
    >>> res = ho.stable_projection(H)
    >>> res.unstable_poles
    array([2.])
    """
    sys = _as_state_space(sys)
    discrete = ct.isdtime(sys, strict=True)
    a, b, c, d = ss_matrices(sys)
    tol = float(marginal_tol)
    origin = 1.0 if discrete else 0.0
    if integrators is None:

        def marg(p: complex) -> bool:
            return keep_marginal and is_marginal(p, discrete, tol)

        def good(p: complex) -> bool:
            return _is_stable(p, discrete) and not is_marginal(p, discrete, tol)

    else:
        chosen = _integrator_poles(a, int(integrators), origin, integrator_tol or tol)

        def marg(p: complex) -> bool:
            return any(abs(p - q) <= 1e-9 * max(1.0, abs(q)) for q in chosen)

        def good(p: complex) -> bool:
            return _is_stable(p, discrete) and not marg(p)

    (as_, bs, cs), (ar, br, cr) = block_diagonal_split(a, b, c, good)
    (am, bm, cm), (au, bu, cu) = block_diagonal_split(ar, br, cr, marg)
    am = am.copy()
    snap_tol = tol if integrators is None else max(integrator_tol or tol, tol)
    snapped = _snap(am, origin, snap_tol) if snap else []
    if discrete and au.size:
        const = -cu @ np.linalg.solve(au, bu)
    else:
        const = np.zeros_like(d)
    A = np.block(
        [[as_, np.zeros((as_.shape[0], am.shape[0]))], [np.zeros((am.shape[0], as_.shape[0])), am]]
    )
    B = np.vstack([bs, bm])
    C = np.hstack([cs, cm])
    out = ct.ss(A, B, C, d + const, sys.dt)
    err = before = None
    if data is not None:
        err = data.relative_error(out)
        before = data.relative_error(sys)
    eig = lambda x: np.linalg.eigvals(x) if x.size else np.zeros(0, dtype=complex)  # noqa: E731
    return ProjectionResult(
        system=out,
        stable_poles=eig(as_),
        marginal_poles=eig(am),
        unstable_poles=eig(au),
        causal_constant=const,
        snapped=snapped,
        error=err,
        error_before=before,
    )
