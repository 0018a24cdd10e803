"""Rational least squares at fixed poles and pole relocation (vector fitting).

Given poles ``c_k`` closed under conjugation, a real rational function is written in
real partial fractions,

    H(x) = d + Σ_k β_k φ_k(x),   φ_k = 1/(x − c) (real c),
    2(x − α)/|x − c|², −2β/|x − c|² (a pair α ± jβ),

with ``x = e^{jωT}`` or ``x = jω`` (scaled); ``(d, β)`` is then a linear least-squares
problem on all the data: the step that averages measurement noise over every
frequency, which an interpolant cannot do. The poles are relocated by the
Sanathanan–Koerner / vector-fitting iteration (Gustavsen and Semlyen, 1999): fit
``H σ ≈ h`` with ``σ = 1 + Σ γ_k φ_k`` linear in ``(d, β, γ)``, and take the zeros of
``σ``, ``eig(A − b γᵀ)``, as the next poles. Every least-squares problem has its
columns scaled to unit norm and is solved by SVD (``lstsq``). Poles outside the
stability region are kept: a target may have them (the stable projection comes
later).

The relocation is a fixed-point iteration, not a minimisation: on noisy data it can
stall at poles whose residual is several times the optimum (measured: the flexible
transmission's true order 4 at 5 % noise, χ 0.2–0.4 against 0.05 at the optimum).
:func:`varpro_fit` then minimises the residual over the poles themselves, the residues
eliminated by the linear least squares at each step (variable projection, Golub and
Pereyra, 1973), with :func:`scipy.optimize.least_squares`.

Plain NumPy/SciPy: the refinement's constrained version lives in :mod:`hlddc_opt.refine`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from ._json import PlainData

__all__ = ["RationalFit", "fit_residues", "relocate_poles", "varpro_fit", "vector_fit"]

PAIR_TOL = 1e-9  # |Im p| below which a pole counts as real (relative to max(1, |p|))


def _split_poles(poles: NDArray) -> tuple[NDArray, NDArray]:
    """Real poles and the upper members of the pairs (a conjugate-closed set)."""
    poles = np.atleast_1d(np.asarray(poles, dtype=complex))
    tol = PAIR_TOL * np.maximum(1.0, np.abs(poles))
    real = poles[np.abs(poles.imag) <= tol].real
    pairs = poles[poles.imag > tol]
    return np.sort(real), pairs


def _realization(real: NDArray, pairs: NDArray) -> tuple[NDArray, NDArray]:
    """``(A₀, b₀)`` with ``(xI − A₀)⁻¹ b₀`` the real partial fractions of the poles."""
    n = real.size + 2 * pairs.size
    a = np.zeros((n, n))
    b = np.zeros(n)
    a[np.arange(real.size), np.arange(real.size)] = real
    b[: real.size] = 1.0
    k = real.size
    for p in pairs:
        a[k : k + 2, k : k + 2] = [[p.real, p.imag], [-p.imag, p.real]]
        b[k] = 2.0
        k += 2
    return a, b


def _basis(x: NDArray, real: NDArray, pairs: NDArray) -> NDArray[np.complex128]:
    """Columns ``φ_k(x)``, shape (N, n), in the order of :func:`_realization`."""
    cols = [1.0 / (x - c) for c in real]
    for p in pairs:
        q = (x - p) * (x - np.conj(p))
        cols += [2 * (x - p.real) / q, -2 * p.imag / q]
    if not cols:
        return np.zeros((x.size, 0), dtype=complex)
    return np.stack(cols, axis=1)


def _lstsq(m: NDArray[np.complex128], rhs: NDArray[np.complex128]) -> NDArray[np.float64]:
    """Real solution of ``min ‖m y − rhs‖`` (real and imaginary parts stacked)."""
    a = np.vstack([m.real, m.imag])
    b = np.concatenate([rhs.real, rhs.imag])
    scale = np.linalg.norm(a, axis=0)
    scale[scale == 0] = 1.0
    return np.linalg.lstsq(a / scale, b, rcond=None)[0] / scale


@dataclass(frozen=True, eq=False)
class RationalFit(PlainData):
    """A real rational fit ``D + C (xI − A)⁻¹ B`` and its weighted residual.

    Attributes
    ----------
    a, b, c, d : ndarray
        Real state-space matrices (block-diagonal ``A``: one block per real pole or
        pair), shapes (n, n), (n, 1), (1, n), (1, 1).
    poles : ndarray
        The poles.
    chi : float
        RMS of the weighted residual ``w_i (H(x_i) − h_i)``.
    """

    a: NDArray
    b: NDArray
    c: NDArray
    d: NDArray
    poles: NDArray
    chi: float

    def __call__(self, x: NDArray) -> NDArray[np.complex128]:
        """Values at the points `x`."""
        real, pairs = _split_poles(self.poles)
        return self.d[0, 0] + _basis(np.asarray(x, dtype=complex), real, pairs) @ self.c[0]


def fit_residues(
    x: NDArray, h: NDArray, w: NDArray, poles: NDArray, *, proper: bool = True
) -> RationalFit:
    """Weighted least-squares ``(d, β)`` at fixed poles.

    Parameters
    ----------
    x : ndarray, shape (N,)
        Points (``e^{jωT}`` or scaled ``jω``); the data are taken as closed under
        conjugation (real coefficients).
    h : ndarray, shape (N,)
        Values.
    w : ndarray, shape (N,)
        Positive weights.
    poles : ndarray
        Poles, closed under conjugation.
    proper : bool, optional
        Fit a constant ``d`` (else ``d = 0``).

    Returns
    -------
    RationalFit
    """
    real, pairs = _split_poles(poles)
    phi = _basis(x, real, pairs)
    cols = np.hstack([np.ones((x.size, 1)), phi]) if proper else phi
    y = _lstsq(w[:, None] * cols, w * h)
    d = float(y[0]) if proper else 0.0
    beta = y[1:] if proper else y
    a, b = _realization(real, pairs)
    fit_values = d + phi @ beta
    chi = float(np.sqrt(np.mean(np.abs(w * (fit_values - h)) ** 2)))
    return RationalFit(
        a=a,
        b=b[:, None],
        c=beta[None, :],
        d=np.array([[d]]),
        poles=np.concatenate([real, pairs, np.conj(pairs)]).astype(complex),
        chi=chi,
    )


def relocate_poles(
    x: NDArray, h: NDArray, w: NDArray, poles: NDArray, *, proper: bool = True
) -> NDArray[np.complex128]:
    """One Sanathanan–Koerner relocation: the zeros of ``σ`` in ``H σ ≈ h``.

    Parameters
    ----------
    x, h, w : ndarray, shape (N,)
        Points, values and weights.
    poles : ndarray
        Current poles, closed under conjugation.
    proper : bool, optional
        With a constant term in ``H σ``.

    Returns
    -------
    ndarray
        New poles (conjugate-closed).
    """
    real, pairs = _split_poles(poles)
    phi = _basis(x, real, pairs)
    cols = np.hstack([np.ones((x.size, 1)), phi]) if proper else phi
    m = np.hstack([w[:, None] * cols, -(w * h)[:, None] * phi])
    gamma = _lstsq(m, w * h)[cols.shape[1] :]
    a, b = _realization(real, pairs)
    new = np.linalg.eigvals(a - np.outer(b, gamma)) if a.size else np.zeros(0, dtype=complex)
    # exact conjugate closure (eigvals returns pairs to rounding)
    r, p = _split_poles(new)
    return np.concatenate([r, p, np.conj(p)]).astype(complex)


def vector_fit(
    x: NDArray,
    h: NDArray,
    w: NDArray,
    poles: NDArray,
    *,
    n_iter: int = 8,
    proper: bool = True,
) -> RationalFit:
    """Vector fitting from starting `poles`: the best of `n_iter` relocations.

    Parameters
    ----------
    x, h, w : ndarray, shape (N,)
        Points, values and weights.
    poles : ndarray
        Starting poles, closed under conjugation.
    n_iter : int, optional
        Relocations.
    proper : bool, optional
        With a constant term.

    Returns
    -------
    RationalFit
        The iterate with the smallest weighted residual (the start included).

    Examples
    --------
    >>> import numpy as np
    >>> from hlddc_opt.vectfit import vector_fit
    >>> x = 1j * np.linspace(0.1, 10, 200)
    >>> h = (x + 3) / ((x + 1) * (x + 2))
    >>> fit = vector_fit(x, h, np.ones(200), np.array([-0.5, -5.0]))
    >>> np.sort(fit.poles.real).round(6).tolist(), fit.chi < 1e-10
    ([-2.0, -1.0], True)
    """
    best = fit_residues(x, h, w, poles, proper=proper)
    current = best.poles
    for _ in range(n_iter):
        try:
            current = relocate_poles(x, h, w, current, proper=proper)
        except np.linalg.LinAlgError:
            break
        if not np.all(np.isfinite(current)):
            break
        fit = fit_residues(x, h, w, current, proper=proper)
        if fit.chi < best.chi:
            best = fit
    return best


def _pole_params(poles: NDArray) -> tuple[NDArray, int]:
    """Real parameters of a conjugate-closed pole set: the real poles, then (α, β) of
    each pair; and the number of real poles."""
    real, pairs = _split_poles(poles)
    return np.concatenate([real, pairs.real, pairs.imag]), real.size


def _params_poles(theta: NDArray, n_real: int) -> NDArray[np.complex128]:
    n_pairs = (theta.size - n_real) // 2
    upper = theta[n_real : n_real + n_pairs] + 1j * theta[n_real + n_pairs :]
    return np.concatenate([theta[:n_real], upper, np.conj(upper)]).astype(complex)


def varpro_fit(
    x: NDArray,
    h: NDArray,
    w: NDArray,
    poles: NDArray,
    *,
    proper: bool = True,
    max_nfev: int | None = None,
) -> RationalFit:
    """The weighted least-squares rational fit, minimised over the poles from `poles`.

    The residual ``w (H(x; poles, β(poles)) − h)``, with the residues ``β(poles)`` of
    :func:`fit_residues`, is minimised over the real parameters of the poles (each
    real pole, and ``α``, ``β`` of each pair ``α ± jβ``; the pole structure is kept) by
    :func:`scipy.optimize.least_squares` (trust-region reflective, the analytic Jacobian
    of :class:`_Projection`): variable projection. For Gaussian errors with standard deviations
    ``1/w`` this is the maximum-likelihood fit of the given order.

    Parameters
    ----------
    x, h, w : ndarray, shape (N,)
        Points, values and weights.
    poles : ndarray
        Starting poles, closed under conjugation.
    proper : bool, optional
        With a constant term.
    max_nfev : int, optional
        Largest number of residual evaluations (default ``20 · (parameters + 1)``: a
        start that needs more is far from any optimum worth having).

    Returns
    -------
    RationalFit
        The fit at the optimal poles, or the start's when the optimiser did not
        improve it.

    Examples
    --------
    >>> import numpy as np
    >>> from hlddc_opt.vectfit import varpro_fit
    >>> x = 1j * np.linspace(0.1, 10, 200)
    >>> h = 2 / ((x + 1) * (x + 0.2 - 3j) * (x + 0.2 + 3j))
    >>> fit = varpro_fit(x, h, np.ones(200), np.array([-2.0, -0.5 + 2j, -0.5 - 2j]))
    >>> fit.chi < 1e-8
    True
    """
    start = fit_residues(x, h, w, poles, proper=proper)
    theta0, n_real = _pole_params(start.poles)
    if theta0.size == 0:
        return start
    proj = _Projection(x, h, w, n_real, proper)
    typical = np.maximum(np.abs(theta0), 1e-3 * max(1.0, float(np.max(np.abs(theta0)))))
    try:
        sol = least_squares(
            proj.residual,
            theta0,
            jac=proj.jacobian,
            x_scale=typical,
            max_nfev=max_nfev or 20 * (theta0.size + 1),
        )
    except (np.linalg.LinAlgError, ValueError):
        return start
    if not np.all(np.isfinite(sol.x)):
        return start
    best = fit_residues(x, h, w, _params_poles(sol.x, n_real), proper=proper)
    return best if best.chi < start.chi else start


class _Projection:
    """Residual and Jacobian of the variable-projection problem of :func:`varpro_fit`.

    At poles ``θ`` the weighted columns ``A(θ)`` (real and imaginary parts stacked,
    scaled to unit norm) have the SVD ``U S Vᵀ``; the residues are ``y = A⁺ b`` and the
    residual ``r = A y − b = −P⊥ b`` with ``P⊥ = I − U Uᵀ``. The Jacobian is Golub and
    Pereyra's, ``J_k = P⊥ (∂A/∂θ_k) y − (A⁺)ᵀ (∂A/∂θ_k)ᵀ r``, from the same SVD and the
    analytic derivatives of the partial fractions: one factorisation per point instead
    of one residual per parameter.
    """

    def __init__(self, x: NDArray, h: NDArray, w: NDArray, n_real: int, proper: bool):
        self.x, self.w, self.n_real, self.proper = x, w, n_real, proper
        wh = w * h
        self.b = np.concatenate([wh.real, wh.imag])
        self._theta: NDArray | None = None

    def _factor(self, theta: NDArray) -> None:
        if self._theta is not None and np.array_equal(theta, self._theta):
            return
        # the columns in the parameter order (not re-split: a pair whose β nears 0
        # must keep its two columns, or the Jacobian's layout would not match)
        n_pairs = (theta.size - self.n_real) // 2
        real = theta[: self.n_real]
        pairs = theta[self.n_real : self.n_real + n_pairs] + 1j * theta[self.n_real + n_pairs :]
        phi = _basis(self.x, real, pairs)
        x = self.x
        cols = np.hstack([np.ones((x.size, 1)), phi]) if self.proper else phi
        wc = self.w[:, None] * cols
        a = np.vstack([wc.real, wc.imag])
        scale = np.linalg.norm(a, axis=0)
        scale[scale == 0] = 1.0
        u, sv, vt = np.linalg.svd(a / scale, full_matrices=False)
        keep = sv > sv[0] * np.finfo(float).eps * max(a.shape)
        u, sv, vt = u[:, keep], sv[keep], vt[keep]
        y = (vt.T @ ((u.T @ self.b) / sv)) / scale
        self._theta, self._u, self._pairs = theta.copy(), u, pairs
        self._sv, self._vt, self._scale = sv, vt, scale
        self._y = y[1:] if self.proper else y
        self._r = a @ y - self.b

    def residual(self, theta: NDArray) -> NDArray:
        self._factor(theta)
        return self._r

    def jacobian(self, theta: NDArray) -> NDArray:
        self._factor(theta)
        x, beta, n_real, off = self.x, self._y, self.n_real, int(self.proper)
        # ∂φ/∂θ_k of the (one or two) columns each parameter moves: (column, derivative)
        moves: list[list[tuple[int, NDArray]]] = [
            [(off + i, 1.0 / (x - c) ** 2)] for i, c in enumerate(theta[:n_real])
        ]
        by_alpha, by_beta = [], []
        for j, p in enumerate(self._pairs):
            al, be = p.real, p.imag
            q = (x - al) ** 2 + be**2
            d1a = (-2 * q + 4 * (x - al) ** 2) / q**2
            d1b = -4 * be * (x - al) / q**2  # = ∂φ₂/∂α
            d2b = (-2 * q + 4 * be**2) / q**2
            col = off + n_real + 2 * j
            by_alpha.append([(col, d1a), (col + 1, d1b)])
            by_beta.append([(col, d1b), (col + 1, d2b)])
        moves += by_alpha + by_beta
        coef = np.concatenate([[0.0], beta]) if self.proper else beta
        n_coef = coef.size
        r = self._r
        cols_dy, cols_g = [], []
        for mv in moves:
            dy = sum(coef[c] * d for c, d in mv) * self.w
            cols_dy.append(np.concatenate([dy.real, dy.imag]))
            g = np.zeros(n_coef)
            for c, d in mv:
                wd = self.w * d
                g[c] = float(np.dot(wd.real, r[: x.size]) + np.dot(wd.imag, r[x.size :]))
            cols_g.append(g)
        dk = np.stack(cols_dy, axis=1)
        kaufman = dk - self._u @ (self._u.T @ dk)
        # Golub–Pereyra's second term, −(A⁺)ᵀ (∂A/∂θ_k)ᵀ r, with A⁺ᵀ = U S⁻¹ Vᵀ diag(1/scale)
        g = np.stack(cols_g, axis=1) / self._scale[:, None]
        return kaufman - self._u @ ((self._vt @ g) / self._sv[:, None])
