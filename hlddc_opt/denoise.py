"""Measured plant data with their noise averaged out, when they are noisy.

A design uses the plant data everywhere: the ideal controller data, the aliasing sum of
the discrete plant, the loop checks and the tracking objective. Noise in them is noise
in all of these, and a fixed-order controller tuned on noisy data fits the noise (on the
flexible transmission with 2 % noise, the tracking design's ISE was 10–70× that of the
noise-free design; with the data replaced by their fit, 1.6–8×; DC motor at 5 %: 1.2–2.2×
against 1.00–1.02×).

:func:`denoise` fits the data with :func:`hlddc_opt.adaptive.adaptive_fit` (order
chosen against the noise) and replaces them by the fit on the same frequencies **only
when the residual is noise**: its level is between :data:`NOISE_FLOOR` and
:data:`NOISE_CEILING`, and it is white — the lag-1 correlation of the normalised
residual sequence along frequency is below :data:`WHITENESS` (measurement noise is
independent from one frequency to the next; a model that cannot follow the data, such
as a rational fit of a delay, leaves a smooth, correlated residual, and then the data
are kept as they are). With a ``std`` stated in the data, the residual is compared
with it instead.

Exact data are recognised first, cheaply (:func:`hlddc_opt.adaptive.exact_fit`: a
vector fit of 100 of the points that reproduces all the others to 10⁻⁶): their fit's
residual is then far below :data:`NOISE_FLOOR`, which is the decision the full fit
makes on them, at a tenth to a twentieth of its cost (measured on the examples'
measured data, 2000 points: 10–30 ms against 60–200 ms); every other data set goes
to the full fit. ``tests/test_denoise.py`` checks on the examples, the benchmark
plants, delays and noisy data of 0.5–10 % that both paths decide alike.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np

from ._whiteness import lag1_correlation
from .adaptive import AdaptiveFit, adaptive_fit, exact_fit
from .data import FrequencyData, as_frequency_data
from .ideal import unstable_plant_poles

__all__ = ["NOISE_FLOOR", "WHITENESS", "DenoiseReport", "denoise"]

#: below this relative residual the data count as exact (a model's rounding level)
NOISE_FLOOR = 1e-4
#: largest lag-1 correlation of the residual for it to count as white noise (measured:
#: |0.02–0.06| for noise of 0.5–10 % on the note's examples; 0.5–1.0 for the residuals of
#: fits of exact data that the fit cannot follow, a delay or a steep roll-off)
WHITENESS = 0.3
#: a relative residual above this is a fit that fails, not measurement noise
NOISE_CEILING = 0.3


@dataclass(frozen=True, eq=False)
class DenoiseReport:
    """What :func:`denoise` found.

    Attributes
    ----------
    applied : bool
        The data were replaced by the fit.
    noise_level : float
        RMS relative residual of the fit (the noise, when white).
    correlation : float
        Lag-1 correlation of the normalised residual along frequency.
    order : int
        Order of the fit (MIMO data: the largest order of an entry's fit).
    reason : str
        The decision in words.
    fit : AdaptiveFit or None
        The fit.
    """

    applied: bool
    noise_level: float
    correlation: float
    order: int
    reason: str
    fit: AdaptiveFit | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        """The decision as plain data."""
        return {
            "applied": self.applied,
            "noise_level": self.noise_level,
            "correlation": self.correlation,
            "order": self.order,
            "reason": self.reason,
        }


def denoise(data: FrequencyData, *, force: bool = False) -> tuple[FrequencyData, DenoiseReport]:
    """The data with their noise averaged out by a rational fit, when they are noisy.

    Parameters
    ----------
    data : FrequencyData
        Continuous plant data. MIMO data are fitted entry by entry and replaced only
        when every nonzero entry's residual is noise (an entry that is zero at every
        frequency stays zero).
    force : bool, optional
        Replace the data by the fit whatever the residual (the user knows the data
        are noisy and the plant rational).

    Returns
    -------
    FrequencyData
        The fit on the data's frequencies (``std`` and ``unstable_poles`` kept), or the
        data themselves.
    DenoiseReport

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> from hlddc_opt.denoise import denoise
    >>> w = np.logspace(-2, 3, 400)
    >>> rng = np.random.default_rng(0)
    >>> h = ct.tf([1], [1, 1])(1j * w) * (1 + 0.02 * rng.standard_normal(400))
    >>> clean, rep = denoise(ho.FrequencyData(w, h))
    >>> rep.applied, rep.order
    (True, 1)
    """
    data = as_frequency_data(data, "data", continuous=True)
    if data.nfreq < 20:
        return data, DenoiseReport(False, 0.0, 0.0, 0, "too few points")
    if not data.issiso:
        return _denoise_entries(data, force)
    if not force and data.std is None and (quick := _exact(data)) is not None:
        return data, quick
    return _full(data, force)


def _exact(data: FrequencyData) -> DenoiseReport | None:
    """The decision on exact data, from :func:`~hlddc_opt.adaptive.exact_fit` (None
    when the data are not exact). The fit's poles also serve the design's check of
    undeclared unstable poles; a fit that shows some (where none are declared) leaves
    that check, and the decision, to the full fit."""
    fit = exact_fit(data)
    if fit is None:
        return None
    # only a fit with a pole in the closed right half-plane can show undeclared unstable
    # poles: the validation (plant_facts, fits of subsets) runs only then
    rhp = np.any(np.real(ct.poles(fit.system)) >= 0)
    if data.unstable_poles is None and rhp and unstable_plant_poles(data, fit.system).size:
        return None
    level, corr = _residual(data, fit)
    n_sub = fit.support.size
    why = (
        f"exact data: a rational fit of order {fit.order} on {n_sub} of the {data.nfreq} "
        f"points reproduces the others (fit residual {level:.3g}, lag-1 correlation "
        f"{corr:.2f})"
    )
    return DenoiseReport(False, level, corr, fit.order, "kept: " + why, fit)


def _residual(data: FrequencyData, fit: AdaptiveFit) -> tuple[float, float]:
    """RMS relative residual of the fit and the lag-1 correlation of its normalised
    residual sequence."""
    rel = data.relative_error(fit.system)
    h = data.siso
    resid = (data.evaluate(fit.system)[0, 0] - h) / np.maximum(np.abs(h), np.finfo(float).tiny)
    return float(np.sqrt(np.mean(rel**2))), lag1_correlation(resid)


def _full(data: FrequencyData, force: bool) -> tuple[FrequencyData, DenoiseReport]:
    """The decision from :func:`~hlddc_opt.adaptive.adaptive_fit` (module docs)."""
    fit = adaptive_fit(data)
    level, corr = _residual(data, fit)
    if data.std is not None:
        stated = float(np.sqrt(np.mean(data.std**2)))
        noisy = level <= 2.0 * stated and stated >= NOISE_FLOOR
        why = f"stated std {stated:.3g}, fit residual {level:.3g}"
    else:
        noisy = NOISE_FLOOR <= level <= NOISE_CEILING and abs(corr) < WHITENESS
        why = f"fit residual {level:.3g} (lag-1 correlation {corr:.2f})"
    if force:
        noisy, why = True, "forced (denoise=True); " + why
    if not noisy:
        return data, DenoiseReport(False, level, corr, fit.order, "kept: " + why, fit)
    clean = FrequencyData(
        data.omega,
        data.evaluate(fit.system)[0, 0],
        std=data.std,
        unstable_poles=data.unstable_poles,
    )
    return clean, DenoiseReport(True, level, corr, fit.order, "replaced by the fit: " + why, fit)


def _denoise_entries(data: FrequencyData, force: bool) -> tuple[FrequencyData, DenoiseReport]:
    """:func:`denoise` of p × m data: each entry on its own, all replaced or none."""
    h = data.response
    out = h.copy()
    reports = []
    for i in range(h.shape[0]):
        for j in range(h.shape[1]):
            if not np.any(h[i, j]):
                continue  # a structural zero
            entry = FrequencyData(data.omega, h[i, j], std=data.std)
            fitted, rep = denoise(entry, force=force)
            out[i, j] = fitted.siso
            reports.append((f"({i + 1},{j + 1})", rep))
    applied = bool(reports) and all(r.applied for _, r in reports)
    level = float(np.sqrt(np.mean([r.noise_level**2 for _, r in reports]))) if reports else 0.0
    corr = max((abs(r.correlation) for _, r in reports), default=0.0)
    order = max((r.order for _, r in reports), default=0)
    entries = "; ".join(f"{name}: {r.reason}" for name, r in reports)
    if not applied:
        return data, DenoiseReport(False, level, corr, order, "kept (entry by entry): " + entries)
    clean = FrequencyData(data.omega, out, std=data.std, unstable_poles=data.unstable_poles)
    why = "replaced by the entries' fits: " + entries
    return clean, DenoiseReport(True, level, corr, order, why)
