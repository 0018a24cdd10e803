"""Whiteness of a residual sequence along frequency (private; plain NumPy/SciPy).

Two statistics of a complex residual ``r_i`` (real and imaginary parts pooled):

* :func:`lag1_correlation`, the lag-1 correlation, which the denoising decision reads
  (:mod:`hlddc_opt.denoise`: measurement noise is white along frequency, a model the
  data do not follow leaves a smooth, correlated residual);
* :func:`is_white`, the Ljung–Box portmanteau test over several lags with a bound on
  the lag-1 correlation, which lets the order scan of :func:`hlddc_opt.adaptive.adaptive_fit`
  stop polishing: several lags, because the rational fit of a delay leaves a residual
  that oscillates along frequency, which lag 1 alone does not see.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.stats import chi2

__all__ = ["LAG1", "LAGS", "LEVEL", "is_white", "lag1_correlation"]

#: :func:`is_white`: lags of the Ljung–Box statistic, its significance level, and the
#: largest lag-1 correlation accepted (besides four standard errors)
LAGS, LEVEL, LAG1 = 20, 1e-3, 0.1


def lag1_correlation(r: NDArray[np.complex128]) -> float:
    """Lag-1 correlation of a residual sequence (real and imaginary parts pooled)."""
    x = np.concatenate([r.real, r.imag])
    a = np.concatenate([r.real[:-1], r.imag[:-1]])
    b = np.concatenate([r.real[1:], r.imag[1:]])
    den = float(np.sqrt(np.sum(a * a) * np.sum(b * b)))
    return float(np.sum(a * b) / den) if den > 0 and x.size > 2 else 0.0


def is_white(r: NDArray[np.complex128]) -> bool:
    """Whether `r` is white noise: the Ljung–Box statistic
    ``Q = n(n + 2) Σ_{k ≤ m} ρ_k²/(n − k)`` of the first ``m =`` :data:`LAGS` lags
    (the autocorrelations of the real and of the imaginary sequence pooled, ``n`` their
    samples) below the ``χ²(m)`` quantile of :data:`LEVEL`, and the lag-1 correlation
    below ``4/√n`` and :data:`LAG1`.

    Parameters
    ----------
    r : ndarray of complex
        The residual, in frequency order.

    Returns
    -------
    bool
        False also for a residual too short for the lags, or identically constant.
    """
    r = np.asarray(r, dtype=complex)
    if r.size <= 2 * LAGS:
        return False
    re, im = r.real - np.mean(r.real), r.imag - np.mean(r.imag)
    den = float(np.dot(re, re) + np.dot(im, im))
    if den == 0.0:
        return False
    lags = np.arange(1, LAGS + 1)
    rho = np.array([np.dot(re[:-k], re[k:]) + np.dot(im[:-k], im[k:]) for k in lags]) / den
    n = 2 * r.size
    q = n * (n + 2) * float(np.sum(rho**2 / (n - lags)))
    return q < float(chi2.isf(LEVEL, LAGS)) and abs(float(rho[0])) < min(4.0 / np.sqrt(n), LAG1)
