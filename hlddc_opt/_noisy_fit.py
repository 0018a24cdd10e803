"""The steps of a rational fit of noisy data after the order scan (private).

:func:`cleanup` removes the spurious pole–zero pairs of the chosen fit (AAA's cleanup
criterion scaled by the noise), and :func:`maximum_likelihood` is step 4 of
:mod:`hlddc_opt.adaptive`: the fit minimised over its poles with weights from its own
magnitude (iteratively reweighted, :data:`IRLS_ROUNDS`), then a BIC backward elimination
of its smallest terms. Plain NumPy on :mod:`hlddc_opt.vectfit`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .vectfit import RationalFit, _split_poles, fit_residues, varpro_fit

__all__ = ["IRLS_ROUNDS", "cleanup", "magnitude_weights", "maximum_likelihood"]

#: reweighting rounds with the fit's own magnitude
IRLS_ROUNDS = 2


def _smallest_term(fit: RationalFit, x: NDArray, w: NDArray) -> tuple[float, NDArray]:
    """The pole (or pair) of least weighted contribution ``max_i w_i |β_k φ_k(x_i)|``:
    its size and its poles."""
    real, pairs = _split_poles(fit.poles)
    beta = fit.c[0]
    terms = [
        (float(np.max(w * np.abs(beta[i] / (x - c)))), [complex(c)]) for i, c in enumerate(real)
    ]
    k = real.size
    for p in pairs:
        q = (x - p) * (x - np.conj(p))
        v = beta[k] * 2 * (x - p.real) / q - beta[k + 1] * 2 * p.imag / q
        terms.append((float(np.max(w * np.abs(v))), [p, np.conj(p)]))
        k += 2
    size, poles = min(terms, key=lambda t: t[0])
    return size, np.array(poles, dtype=complex)


def _without(poles: NDArray, drop: NDArray) -> NDArray[np.complex128]:
    return np.array([p for p in poles if not np.any(np.abs(p - drop) < 1e-12)], dtype=complex)


def cleanup(
    fit: RationalFit, x: NDArray, h: NDArray, w: NDArray, level: float
) -> tuple[RationalFit, NDArray]:
    """Remove poles whose weighted contribution stays below `level` everywhere.

    A removal is kept only if the refitted residual stays within the discrepancy
    level (``max(1.1 χ, level)``): a pole that matters is never dropped.
    """
    removed: list[complex] = []
    while fit.poles.size:
        size, drop = _smallest_term(fit, x, w)
        if size >= level:
            break
        trial = fit_residues(x, h, w, _without(fit.poles, drop))
        if trial.chi > max(1.1 * fit.chi, level):
            break
        removed += list(drop)
        fit = trial
    return fit, np.array(removed, dtype=complex)


def magnitude_weights(fit: RationalFit, x: NDArray, shape: NDArray) -> NDArray:
    """Weights ``1/(|H(x)| s)`` from a fit's own magnitude."""
    return 1.0 / (np.maximum(np.abs(fit(x)), np.finfo(float).tiny) * shape)


def _bic(fit: RationalFit, m: int) -> float:
    """BIC of a fit of order ``r`` on ``m`` complex points (``2r + 1`` parameters)."""
    k = 2 * fit.poles.size + 1
    return 2 * m * np.log(max(fit.chi, np.finfo(float).tiny) ** 2) + k * np.log(2 * m)


def maximum_likelihood(
    x: NDArray,
    h: NDArray,
    w0: NDArray,
    shape: NDArray,
    chosen: RationalFit,
    backoff: int,
    delta: float,
) -> RationalFit:
    """Step 4 of :mod:`hlddc_opt.adaptive`'s docs.

    The chosen fit is minimised over its poles with weights from its own magnitude;
    then, up to `backoff` times, its smallest term is dropped and the rest minimised
    again with the same weights, kept while the BIC falls (backward elimination); a
    smaller winner is reweighted once more. `w0` are the data's own weights
    (``hlddc_opt.adaptive._weights``): a result whose residual in them exceeds
    ``(1 + delta)`` times that of `chosen` (a reweighting from a poor fit) is not
    taken; `shape` is the std's shape ``s_i`` (ones without a std).
    """
    best = chosen
    for _ in range(IRLS_ROUNDS):
        w = magnitude_weights(best, x, shape)
        best = varpro_fit(x, h, w, best.poles)
    order = best.poles.size
    for _ in range(backoff):
        if best.poles.size <= 1:
            break
        trial = varpro_fit(x, h, w, _without(best.poles, _smallest_term(best, x, w)[1]))
        if _bic(trial, x.size) >= _bic(best, x.size):
            break
        best = trial
    if best.poles.size < order:
        best = varpro_fit(x, h, magnitude_weights(best, x, shape), best.poles)
    if fit_residues(x, h, w0, best.poles).chi > (1 + delta) * chosen.chi:
        return chosen
    return best
