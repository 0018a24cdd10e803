"""The plant's high-frequency asymptote: the control variate of the aliasing sum.

``G_a(s) = P∞ + Σ_i c_i (s + a)^{-(d+i)}`` (``d`` the estimated relative degree,
``a = π/T``, real ``c_i`` by least squares on the top half-decade of the data), removed
from every term of :func:`hlddc_opt.sampled_plant`'s sum and added back through its exact
ZOH discretisation, and the plant beyond the data (:mod:`hlddc_opt.aliasing` has the
rule; :mod:`hlddc_opt.tracking` the same asymptote for the tracking objective's tail).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._json import PlainData
from .realization import state_space_response
from .sampling import zoh_matrices

__all__ = ["HighFrequencyAsymptote", "fit_asymptote"]


@dataclass(frozen=True)
class HighFrequencyAsymptote(PlainData):
    """Model of the plant's high-frequency behaviour used for the aliasing tail.

    ``G_a(s) = P∞ + Σ_{i} c_i (s + a)^{-(d+i)}``, ``i = 0, 1, 2``, ``d >= 1``.

    Attributes
    ----------
    feedthrough : float
        ``P∞ = P(j∞)``; zero for a strictly proper plant.
    feedthrough_source : str
        ``"estimated"`` (from the data) or ``"given"``.
    relative_degree : int
        Estimated from the log-log slope over the fit band (0 for biproper).
    pole : float
        ``a`` (rad/s).
    coefficients : ndarray
        ``c_i``.
    fit_band : tuple of float
        Frequencies (rad/s) used for the fit.
    fit_residual : float
        Relative RMS residual of the fit over the band.
    slope : float
        Log-log slope of ``|P|`` over the band (−relative degree for a rational P).
    feedthrough_uncertainty : float
        Change of the estimated ``P∞`` when the fit drops its last basis term.
    top_residual : float
        Absolute residual ``|P(jω) − G_a(jω)|`` at the band's highest frequency.
    """

    feedthrough: float
    feedthrough_source: str
    relative_degree: int
    pole: float
    coefficients: NDArray = field(repr=False)
    fit_band: tuple[float, float]
    fit_residual: float
    slope: float
    feedthrough_uncertainty: float = 0.0
    top_residual: float = field(repr=False, default=0.0)

    @property
    def powers(self) -> NDArray[np.int64]:
        """Exponents ``d + i`` of the basis ``(s + a)^{-(d+i)}``."""
        return max(self.relative_degree, 1) + np.arange(self.coefficients.size)

    def __call__(self, s: ArrayLike) -> NDArray[np.complex128]:
        s = np.asarray(s, dtype=complex)
        if self.coefficients.size == 0:
            return np.full(s.shape, self.feedthrough, dtype=complex)
        # Horner in u = 1/(s + a): P∞ + u^d (c_0 + u (c_1 + u c_2 ...))
        u = 1.0 / (s + self.pole)
        acc = np.full(s.shape, self.coefficients[-1], dtype=complex)
        for c in self.coefficients[-2::-1]:
            acc = acc * u + c
        for _ in range(int(self.powers[0])):
            acc = acc * u
        return acc + self.feedthrough

    def strictly_proper_part(self) -> ct.StateSpace:
        """``G_a − P∞`` as a continuous state-space model (Jordan chain at −a)."""
        return ct.ss(*_chain(*self._key), np.zeros((1, 1)))

    @property
    def _key(self) -> tuple[float, tuple, tuple]:
        """``(a, c_i, d + i)``: what the strictly proper part depends on (hashable)."""
        return (float(self.pole), tuple(map(float, self.coefficients)),
                tuple(map(int, self.powers)))  # fmt: skip

    def sampled(self, omega: NDArray, sampling_time: float) -> NDArray[np.complex128]:
        """Exact ``(G_a)_d⁻(e^{jωT})`` under the module's convention."""
        ad, bd, c = _sampled_matrices(*self._key, float(sampling_time))
        z = np.exp(1j * omega * sampling_time)
        vals = state_space_response(ad, bd, c, np.zeros((1, 1)), z)[0, 0]
        return vals + self.feedthrough / z


def _chain(pole: float, coefficients: tuple, powers: tuple) -> tuple[NDArray, ...]:
    """``A, B, C`` of ``Σ_i c_i (s + a)^{-q_i}`` as a Jordan chain at ``−a``."""
    qmax = int(powers[-1])
    a = -pole * np.eye(qmax) + np.eye(qmax, k=1)
    b = np.zeros((qmax, 1))
    b[-1, 0] = 1.0
    c = np.zeros((1, qmax))
    for coef, q in zip(coefficients, powers, strict=True):
        c[0, qmax - q] += coef  # state i carries 1/(s+a)^(qmax-i)
    return a, b, c


@lru_cache(maxsize=64)
def _sampled_matrices(
    pole: float, coefficients: tuple, powers: tuple, sampling_time: float
) -> tuple[NDArray, NDArray, NDArray]:
    """The ZOH matrices of the strictly proper part and its ``C`` (read-only), kept: an
    aliasing sum asks for them once per chunk of frequencies (measured: 8 times in the
    DC motor's default design, each a ``StateSpace`` and a matrix exponential)."""
    a, b, c = _chain(pole, coefficients, powers)
    out = (*zoh_matrices(a, b, sampling_time), c)
    for m in out:
        m.flags.writeable = False
    return out


def fit_asymptote(
    omega: NDArray,
    h: NDArray,
    pole: float,
    *,
    feedthrough: float | None = None,
    nterms: int = 3,
) -> HighFrequencyAsymptote:
    """Fit the high-frequency asymptote of one SISO channel (see the module docs).

    Parameters
    ----------
    omega : ndarray, shape (N,)
        Data frequencies (rad/s).
    h : ndarray, shape (N,)
        The channel's response.
    pole : float
        ``a`` of the basis ``(s + a)^{-(d+i)}`` (rad/s).
    feedthrough : float, optional
        Known ``P∞``; default: estimated (zero for a strictly proper slope).
    nterms : int, optional
        Number of basis terms ``c_i``.

    Returns
    -------
    HighFrequencyAsymptote
    """
    w_max = omega[-1]
    band = omega >= w_max / np.sqrt(10.0)
    if band.sum() < 2 * nterms + 2:
        band = np.zeros(omega.size, dtype=bool)
        band[-min(omega.size, 2 * nterms + 2) :] = True
    wb, hb = omega[band], h[band]
    mag = np.abs(hb)
    if wb.size >= 2 and np.all(mag > 0):
        slope = float(np.polyfit(np.log(wb), np.log(mag), 1)[0])
    else:
        slope = -1.0
    if feedthrough is not None:
        p_inf = float(feedthrough)
        source = "given"
        d = 0 if p_inf != 0 else max(1, round(-slope))
        fit_const = False
    else:
        d = max(0, round(-slope))
        fit_const = d == 0
        p_inf, source = 0.0, "estimated"
    powers = max(d, 1) + np.arange(nterms)
    s = 1j * wb
    cols = [1.0 / (s + pole) ** q for q in powers]
    if fit_const:
        cols = [np.ones_like(s), *cols]
    basis = np.stack(cols, axis=1)
    rhs = hb - p_inf
    wt = 1.0 / np.maximum(mag, np.finfo(float).tiny)
    a_ls = np.vstack([(basis * wt[:, None]).real, (basis * wt[:, None]).imag])
    b_ls = np.concatenate([(rhs * wt).real, (rhs * wt).imag])
    scale = np.linalg.norm(a_ls, axis=0)
    scale[scale == 0] = 1.0
    coef = np.linalg.lstsq(a_ls / scale, b_ls, rcond=None)[0] / scale
    unc = 0.0
    if fit_const:
        p_inf, coef = float(coef[0]), coef[1:]
        k = a_ls.shape[1] - 1
        alt = np.linalg.lstsq(a_ls[:, :k] / scale[:k], b_ls, rcond=None)[0] / scale[:k]
        unc = abs(float(alt[0]) - p_inf)
    model = HighFrequencyAsymptote(
        feedthrough=p_inf,
        feedthrough_source=source,
        relative_degree=int(d),
        pole=float(pole),
        coefficients=np.asarray(coef, dtype=float),
        fit_band=(float(wb[0]), float(wb[-1])),
        fit_residual=0.0,
        slope=slope,
        feedthrough_uncertainty=unc,
    )
    res = np.abs(hb - model(s)) / np.maximum(mag, np.finfo(float).tiny)
    object.__setattr__(model, "fit_residual", float(np.sqrt(np.mean(res**2))))
    object.__setattr__(model, "top_residual", float(np.abs(hb[-1] - model(s[-1]))))
    return model
