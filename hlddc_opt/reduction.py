"""Balanced truncation, discrete or continuous, with the marginal modes kept.

python-control 0.10 ``balred`` calls SLICOT with ``dico='C'`` whatever the model
and drops ``dt``; it is wrong for discrete models. Here the Gramians come from
the Lyapunov equation of the model's own time domain (SciPy), the marginal
modes (the integrator) are split off first and kept exactly, and the strictly
stable rest is truncated by the square-root method.

For the stable part ``G`` of order ``n`` reduced to ``r``, the classical bound
``‖G − G_r‖_∞ <= 2 Σ_{i>r} σ_i`` holds in both time domains (``σ_i`` the Hankel
singular values). MIMO models go through unchanged (the Gramians of ``B Bᵀ`` and
``Cᵀ C``), the p integrators of a p × p controller kept as marginal modes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import NDArray

from ._json import PlainData
from ._models import check_positive_int, ss_matrices
from .data import FrequencyData
from .realization import block_diagonal_split
from .stability import DEFAULT_MARGINAL_TOL, _as_state_space, is_marginal

__all__ = ["ReductionResult", "balanced_truncation", "hankel_singular_values"]


def _factor(g: NDArray) -> NDArray:
    """``L`` with ``L Lᵀ = g`` for a symmetric positive semidefinite ``g``."""
    g = (g + g.T) / 2
    lam, u = np.linalg.eigh(g)
    return u * np.sqrt(np.clip(lam, 0.0, None))


def _gramians(a: NDArray, b: NDArray, c: NDArray, discrete: bool) -> tuple[NDArray, NDArray]:
    if discrete:
        p = spla.solve_discrete_lyapunov(a, b @ b.T)
        q = spla.solve_discrete_lyapunov(a.T, c.T @ c)
    else:
        p = spla.solve_continuous_lyapunov(a, -b @ b.T)
        q = spla.solve_continuous_lyapunov(a.T, -c.T @ c)
    return p, q


def hankel_singular_values(sys: ct.LTI) -> NDArray:
    """Hankel singular values of a strictly stable model, decreasing.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous or discrete, SISO or MIMO, all poles strictly stable (the Gramians
        are those of the model's own time domain; python-control's ``hsvd`` refuses
        discrete models).

    Returns
    -------
    ndarray

    Examples
    --------
    >>> import control as ct, hlddc_opt as ho
    >>> ho.hankel_singular_values(ct.tf([1], [1, 1])).round(6).tolist()
    [0.5]
    """
    sys = _as_state_space(sys)
    a, b, c, _ = ss_matrices(sys)
    p, q = _gramians(a, b, c, ct.isdtime(sys, strict=True))
    return np.linalg.svd(_factor(q).T @ _factor(p), compute_uv=False)


@dataclass(frozen=True, eq=False)
class ReductionResult(PlainData):
    """Result of :func:`balanced_truncation`.

    Attributes
    ----------
    system : control.StateSpace
        Reduced model: truncated stable part plus the marginal modes.
    order : int
        Its number of states.
    n_marginal : int
        Marginal modes kept exactly (not truncated).
    hankel_singular_values : ndarray
        Of the strictly stable part, decreasing.
    error_bound : float
        ``2 Σ_{i>r} σ_i``, bound on the H∞ error of the stable part.
    error : ndarray or None
        Relative error of ``system`` on the data passed, per frequency.
    """

    system: ct.StateSpace = field(repr=False)
    order: int
    n_marginal: int
    hankel_singular_values: NDArray = field(repr=False)
    error_bound: float
    error: NDArray | None = field(repr=False, default=None)


def balanced_truncation(
    sys: ct.StateSpace,
    order: int,
    *,
    marginal_tol: float = DEFAULT_MARGINAL_TOL,
    data: FrequencyData | None = None,
) -> ReductionResult:
    """Reduce a stable (possibly marginal) model to `order` states.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous or discrete, SISO or MIMO; all poles stable or marginal (project
        first, :func:`stable_projection`).
    order : int
        Number of states of the result, marginal modes included.
    marginal_tol : float, optional
        Tolerance that defines the marginal modes (see :func:`stable_projection`).
    data : FrequencyData, optional
        Data on which to report the error.

    Returns
    -------
    ReductionResult

    Examples
    --------
    >>> import control as ct, hlddc_opt as ho
    >>> G = ct.ss(ct.c2d(ct.tf([1], [1, 3, 3, 1]), 0.1)) * ct.ss(ct.tf([1], [1, -1], 0.1))
    >>> red = ho.balanced_truncation(G, 2)
    >>> red.order, red.n_marginal
    (2, 1)
    """
    sys = _as_state_space(sys)
    order = check_positive_int(order, "order")
    discrete = ct.isdtime(sys, strict=True)
    a, b, c, d = ss_matrices(sys)
    tol = float(marginal_tol)
    poles = np.linalg.eigvals(a) if a.size else np.zeros(0)
    bad = [
        p
        for p in poles
        if not is_marginal(p, discrete, tol) and (abs(p) >= 1 if discrete else p.real >= 0)
    ]
    if bad:
        raise ValueError(
            f"`sys` has unstable poles (e.g. {bad[0]:.6g}); apply stable_projection() first."
        )
    (am, bm, cm), (as_, bs, cs) = block_diagonal_split(
        a, b, c, lambda p: is_marginal(p, discrete, tol)
    )
    n_m = am.shape[0]
    r = int(order) - n_m
    if r < 0:
        raise ValueError(
            f"`order` = {order} is smaller than the {n_m} marginal modes kept (the integrator)."
        )
    if as_.shape[0] == 0:
        hsv = np.zeros(0)
        ar, br, cr = as_, bs, cs
    else:
        p, q = _gramians(as_, bs, cs, discrete)
        lp, lq = _factor(p), _factor(q)
        u, hsv, vt = np.linalg.svd(lq.T @ lp)
        if r >= as_.shape[0]:
            ar, br, cr = as_, bs, cs
        else:
            hsv_r = hsv[:r]
            if r and hsv_r[-1] <= 0:
                raise ValueError(
                    f"`order` = {order}: the stable part has only "
                    f"{int(np.sum(hsv > 0))} non-zero Hankel singular values."
                )
            s = 1.0 / np.sqrt(hsv_r)
            tr = lp @ vt[:r].T * s
            wr = lq @ u[:, :r] * s
            ar, br, cr = wr.T @ as_ @ tr, wr.T @ bs, cs @ tr
    A = spla.block_diag(am, ar) if (am.size or ar.size) else np.zeros((0, 0))
    B = np.vstack([bm, br])
    C = np.hstack([cm, cr])
    out = ct.ss(A, B, C, d, sys.dt)
    bound = float(2 * np.sum(hsv[r:])) if hsv.size > r else 0.0
    return ReductionResult(
        system=out,
        order=int(A.shape[0]),
        n_marginal=n_m,
        hankel_singular_values=hsv,
        error_bound=bound,
        error=None if data is None else data.relative_error(out),
    )
