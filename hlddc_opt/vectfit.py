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

Plain NumPy: the refinement's constrained version lives in :mod:`hlddc_opt.refine`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["RationalFit", "fit_residues", "relocate_poles", "vector_fit"]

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
class RationalFit:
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
