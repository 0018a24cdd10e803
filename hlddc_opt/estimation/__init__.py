"""Frequency-response data from time series: periodic, arbitrary and closed-loop experiments.

:func:`estimate_frequency_data` turns the samples of an experiment (the input ``u``
held by a zero-order hold at the experiment's period Ts, the output ``y`` read at
the same instants) into a :class:`~hlddc_opt.FrequencyData` with a ``std`` per
frequency, ready for :func:`hlddc_opt.design`:

* **periodic excitation** (``periods=P``, a multisine from
  :func:`hlddc_opt.multisine`): the first ``transient`` periods are dropped (the
  plant's transient), the DFT of each remaining period is taken at the excited
  lines, and the estimate is the ratio of the spectra averaged over the periods,
  ``Ĝ = Ȳ/Ū``; its variance is the sample variance over the periods of the
  residual ``Y_p − Ĝ U_p``, divided by ``P |Ū|²`` (Pintelon & Schoukens, 2012,
  ch. 2). With the lines on the DFT grid of a period the estimate is leakage-free:
  exact to rounding on noise-free data once the transient has decayed;
* **arbitrary excitation** (``periods=None``, a chirp or noise): Welch's averaged,
  Hann-windowed, half-overlapping segments (:func:`scipy.signal.csd`,
  :func:`scipy.signal.welch`; Welch, 1967), the H1 estimate ``Ĝ = S_yu/S_uu`` and
  its coherence-based variance ``|Ĝ|² (1 − γ²)/(n γ²)`` (Bendat & Piersol, 2010,
  ch. 9), n the number of averages corrected for the overlap. Leakage and the
  transient bias this estimate; the ``std`` does not contain them;
* **closed loop** (``excitation=r``: the signal injected in the loop, a reference
  or a signal added to the plant input): the indirect estimate ``Ĝ = S_yr/S_ur``
  (Welch), or for a periodic r the ratio ``Ȳ/Ū`` of the spectra averaged over the
  periods at r's lines; the noise that the loop feeds back into ``u`` is
  uncorrelated with r and averages out, and the residual variance above accounts
  for the noise on both u and y. The existing controller can be given to
  ``design(..., initial=...)``;
* **several inputs**: ``u`` of shape (E, n, m) and ``y`` (E, n, p), E experiments.
  Periodic: E >= m experiments whose input spectra at every line form a full-rank
  m × E matrix U (the orthogonal multisines of ``multisine(inputs=m)``), and
  ``Ĝ = Y U⁺`` line by line (Pintelon & Schoukens, ch. 2; Dobrowiecki et al., 2006).
  Welch: the matrix H1 estimate ``S_yz S_uz⁻¹`` over the segments of every
  experiment (one experiment is enough when the inputs are independent noises).
  The ``std`` of MIMO data is relative to the Frobenius norm,
  ``√(Σ_ij var Ĝ_ij)/‖Ĝ‖_F``.

The hold
--------
The input is held at Ts: what the samples measure is the plant under its own hold,
the discrete ``P_Ts(e^{jωTs})`` (with the toolbox's convention ``y_k = y(kTs⁻)``,
:mod:`hlddc_opt.sampling`), not ``P(jω)``. ``kind="discrete"`` returns exactly
that (discrete data, ``sampling_time = Ts``). By default (``kind="continuous"``)
the estimate is corrected to ``P(jω)`` by the hold's response:

    P̂(jω) = (P_Ts(e^{jωTs}) − P∞ e^{−jωTs}) / R(jω) + P∞,   R(s) = (1 − e^{−sTs})/(sTs),

exact for the term ``k = 0`` of the aliasing sum ``P_Ts = Σ_k (P(jω_k) − P∞) R(jω_k)
+ P∞ e^{−jωTs}`` (``ω_k = ω + 2πk/Ts``). The error left is the alias terms
``k ≠ 0``: for a plant ``~ s^{−d}`` at high frequency, relatively
``|Σ_{k≠0} (x/(x + k))^{d+1}|``, ``x = ωTs/(2π)``, about ``3.3 x²`` for d = 1 and
``6.5 x⁴`` for d = 2 (for an even d the terms of k and −k cancel to leading order);
at an eighth of the sampling frequency (the top of the default plan's band)
5.3e-2 for d = 1 and 1.7e-3 for d = 2, measured on four plants in
``benchmarks/experiment.py`` (1.7e-3 to 2e-3; 1.7e-2 for the biproper flexible
transmission, whose remainder ``P − P∞`` rolls off as 1/s).
:class:`EstimationReport` gives an estimate of it per frequency (``alias_error``,
from the slope of the data at the top of the band), and ``benchmarks/experiment.py``
checks it. Sample fast (:func:`hlddc_opt.experiment_plan`) to keep it below the
noise. A biproper plant's feedthrough ``P∞`` enters with half a sample of the
hold's delay: it is estimated from the top of the band when the data do not decay
there (``feedthrough="auto"``), or given.

The exact alternative is :func:`discrete_plant_from_fast`: the discrete plant at
the controller's period ``T = N Ts`` from the fast discrete data, a finite sum of N
folds with no alias tail.

References
----------
R. Pintelon and J. Schoukens, *System Identification: A Frequency Domain Approach*,
2nd ed., Wiley-IEEE Press, 2012, ch. 2 (FRF measurements with periodic and random
excitations, in open and closed loop). P. D. Welch, "The use of fast Fourier
transform for the estimation of power spectra: a method based on time averaging
over short, modified periodograms", IEEE Trans. Audio Electroacoust. 15(2), 1967.
J. S. Bendat and A. G. Piersol, *Random Data: Analysis and Measurement Procedures*,
4th ed., Wiley, 2010, ch. 9. P. E. Wellstead, "Non-parametric methods of system
identification", Automatica 17(1), 1981 (closed loop, the indirect estimate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._json import jsonable
from ..data import FrequencyData, check_sampling_time
from ._estimators import LINE_SNR as LINE_SNR
from ._estimators import LINE_THRESHOLD as LINE_THRESHOLD
from ._estimators import MAX_CONDITION as MAX_CONDITION
from ._estimators import PSD_THRESHOLD as PSD_THRESHOLD
from ._estimators import TRANSIENT_RATIO as TRANSIENT_RATIO
from ._estimators import _periodic, _welch
from ._fast import discrete_plant_from_fast
from ._hold import _check_feedthrough, _to_continuous

__all__ = [
    "EstimationReport",
    "discrete_plant_from_fast",
    "estimate_frequency_data",
]


# ================================================================ the report
@dataclass(frozen=True, eq=False)
class EstimationReport:
    """How :func:`estimate_frequency_data` obtained its data, and what they carry.

    Attributes
    ----------
    method : str
        ``"periodic"`` (averaged spectra over periods) or ``"welch"`` (H1, or the
        indirect estimate in closed loop).
    closed_loop : bool
        True when an `excitation` signal was given (indirect estimate).
    kind : str
        ``"continuous"`` (hold-corrected ``P(jω)``) or ``"discrete"`` (``P_Ts``).
    sampling_time : float
        The experiment's period Ts (s).
    omega : ndarray, shape (F,)
        The frequencies of the estimate (rad/s).
    lines : ndarray of int or None
        The DFT bins of one period (periodic method).
    period_samples : int or None
        Samples of one period (periodic method).
    transient_periods : int
        Periods dropped at the start of each experiment (periodic method; 0 for Welch).
    averages : float
        Periods averaged (periodic), or the effective number of independent Welch
        averages (segments of every experiment, corrected for their overlap).
    experiments : int
        E.
    nperseg : int or None
        Welch segment length.
    std_channels : ndarray, shape (p, m, F)
        Absolute standard deviation of each entry of the returned response
        (``√E|Ĝ − G|²``, complex).
    coherence : ndarray, shape (F,), or None
        Welch, SISO: the (ordinary) coherence between the instrument (u, or r in
        closed loop) and y.
    feedthrough : ndarray, shape (p, m)
        ``P∞`` used by the hold correction (zeros for ``kind="discrete"``).
    feedthrough_source : list of str
        Per channel (row-major): ``"given"``, ``"estimated"`` or
        ``"strictly proper (slope s)"``.
    alias_error : ndarray, shape (F,), or None
        Estimated relative error of the hold correction (the alias terms ``k ≠ 0``,
        extrapolated from the data's slope at the top of the band); None for
        ``kind="discrete"``.
    transient_ratio : float or None
        Periodic, at least 3 periods kept: the first kept period's deviation from
        the others over what the noise explains (about 1 when the transient has
        decayed; a :class:`~hlddc_opt.exceptions.TransientWarning` above 4).
    """

    method: str
    closed_loop: bool
    kind: str
    sampling_time: float
    omega: NDArray = field(repr=False)
    lines: NDArray | None = field(repr=False)
    period_samples: int | None
    transient_periods: int
    averages: float
    experiments: int
    nperseg: int | None
    std_channels: NDArray = field(repr=False)
    coherence: NDArray | None = field(repr=False)
    feedthrough: NDArray = field(repr=False)
    feedthrough_source: list = field(repr=False)
    alias_error: NDArray | None = field(repr=False)
    transient_ratio: float | None

    def to_dict(self) -> dict:
        """The report as plain data (arrays summarised, the feedthrough in full)."""
        return jsonable({
            "method": self.method,
            "closed_loop": self.closed_loop,
            "kind": self.kind,
            "sampling_time": self.sampling_time,
            "frequencies": int(self.omega.size),
            "omega_range": [float(self.omega[0]), float(self.omega[-1])],
            "period_samples": self.period_samples,
            "transient_periods": self.transient_periods,
            "averages": self.averages,
            "experiments": self.experiments,
            "nperseg": self.nperseg,
            "feedthrough": self.feedthrough.tolist(),
            "feedthrough_source": list(self.feedthrough_source),
            "max_alias_error": None if self.alias_error is None
            else float(np.max(self.alias_error)),
            "transient_ratio": self.transient_ratio,
        })  # fmt: skip


# ===================================================================== inputs
def _as_channels(x: ArrayLike, name: str) -> NDArray:
    """Samples as (E, n, c): (n,) → (1, n, 1), (n, c) → (1, n, c), (E, n, c) as is."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(
            f"`{name}` must be an array of real samples, shape (n,), (n, channels) or "
            "(experiments, n, channels)."
        ) from None
    if a.ndim == 1:
        a = a[None, :, None]
    elif a.ndim == 2:
        a = a[None]
    elif a.ndim != 3:
        raise ValueError(
            f"`{name}` must have shape (n,), (n, channels) or (experiments, n, channels), "
            f"got {a.shape}."
        )
    if 0 in a.shape:
        raise ValueError(f"`{name}` is empty (shape {a.shape}).")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"`{name}` must be finite (no NaN or inf samples).")
    return a


# ================================================================= the estimate
def estimate_frequency_data(
    u: ArrayLike,
    y: ArrayLike,
    sampling_time: float,
    *,
    periods: int | None = None,
    transient: int = 1,
    excitation: ArrayLike | None = None,
    lines: ArrayLike | None = None,
    nperseg: int | None = None,
    band: tuple[float, float] | None = None,
    kind: Literal["continuous", "discrete"] = "continuous",
    feedthrough: float | ArrayLike | Literal["auto"] = "auto",
    unstable_poles: int | None = None,
    full_output: bool = False,
) -> FrequencyData | tuple[FrequencyData, EstimationReport]:
    """Frequency-response data with a ``std`` from the samples of an experiment.

    See the module documentation for the methods and the error each carries.

    Parameters
    ----------
    u : array_like
        Plant input samples, held at Ts: shape (n,) for one input, (n, m), or
        (E, n, m) for E experiments.
    y : array_like
        Plant output samples ``y(kTs⁻)``, shape (n,), (n, p) or (E, n, p).
    sampling_time : float
        The experiment's period Ts (s).
    periods : int, optional
        Periods in each record for a periodic excitation (the records must hold whole
        periods); None (default): arbitrary excitation, Welch's estimate.
    transient : int, optional
        Periods dropped at the start of each record (default 1), periodic only.
    excitation : array_like, optional
        Closed loop: the signal r injected in the loop (reference, or a signal added
        to the plant input), shape like `u`. The estimate is then the indirect one.
    lines : array_like of int, optional
        Periodic: the excited DFT bins of one period (``Excitation.lines``). Default:
        the bins where the input (r in closed loop) stands out: amplitude at least
        :data:`LINE_THRESHOLD` of the largest and power :data:`LINE_SNR` times the
        variance of its mean.
    nperseg : int, optional
        Welch: the segment length (default: a power of 2 near n/8, about 15
        half-overlapping segments; the record is padded with zeros to a whole number
        of segments). The resolution is ``2π/(nperseg Ts)``.
    band : (float, float), optional
        Welch: keep the bins in this band (rad/s); in it, or everywhere by default,
        those where the instrument's power spectral density is at least
        :data:`PSD_THRESHOLD` of its maximum.
    kind : {"continuous", "discrete"}, optional
        ``"continuous"`` (default): corrected to ``P(jω)`` by the hold's response;
        ``"discrete"``: the plant under the experiment's hold, ``P_Ts(e^{jωTs})``,
        as discrete data with ``sampling_time = Ts``.
    feedthrough : "auto", float or array_like (p, m), optional
        ``P∞ = P(j∞)`` for the hold correction: ``"auto"`` (default) estimates it
        from the top of the band when the data do not decay there and the estimate
        stands out of its noise (four standard deviations), else 0; a number (0 for
        a strictly proper plant) when known.
    unstable_poles : int, optional
        Declared on the result (an unstable plant, measured in closed loop).
    full_output : bool, optional
        Also return the :class:`EstimationReport`.

    Returns
    -------
    FrequencyData
        ``std`` set: the relative standard deviation per frequency (floored at
        machine epsilon); continuous data, or discrete with ``dt = Ts``.
    EstimationReport
        Only with ``full_output=True``.

    Raises
    ------
    ValueError
        Records of different lengths, a `periods` that does not divide them, fewer
        than 2 kept periods, MIMO periodic data with fewer experiments than inputs,
        inputs that do not excite a line, a non-periodic `excitation`.
    TypeError
        Non-numeric samples or options of the wrong type.

    Warns
    -----
    TransientWarning
        The first kept period still shows the plant's transient.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> P = ct.tf([1.0], [1.0, 1.0])
    >>> exc = ho.multisine(0.01, (0.5, 50.0), lines=30, periods=4, seed=0)
    >>> y = ho.simulate_zoh(P, exc.signal, 0.01)
    >>> noisy = y + 0.01 * np.std(y) * np.random.default_rng(1).standard_normal(y.size)
    >>> data = ho.estimate_frequency_data(exc.signal, noisy, 0.01, periods=4, lines=exc.lines)
    >>> err = np.abs(data.siso - P(1j * data.omega)) / np.abs(P(1j * data.omega))
    >>> data.nfreq == exc.lines.size, bool(0.5 < np.median(err / data.std) < 2)
    (True, True)
    """
    ts = check_sampling_time(sampling_time)
    u3, y3 = _as_channels(u, "u"), _as_channels(y, "y")
    if u3.shape[:2] != y3.shape[:2]:
        raise ValueError(
            f"`u` and `y` must have the same experiments and samples, got {u3.shape[:2]} "
            f"and {y3.shape[:2]} (experiments, samples)."
        )
    r3 = None
    if excitation is not None:
        r3 = _as_channels(excitation, "excitation")
        if r3.shape[:2] != u3.shape[:2]:
            raise ValueError(
                f"`excitation` must have the experiments and samples of `u`, {u3.shape[:2]}, "
                f"got {r3.shape[:2]}."
            )
    if kind not in ("continuous", "discrete"):
        raise ValueError(f"`kind` must be 'continuous' or 'discrete', got {kind!r}.")
    p, m = y3.shape[2], u3.shape[2]
    fthrough = _check_feedthrough(feedthrough, (p, m))
    if periods is None:
        if lines is not None:
            raise ValueError("`lines` applies to periodic data: give `periods` too.")
        if band is not None:
            band = _band(band)
        res = _welch(u3, y3, r3, ts, nperseg, band)
        w = res["omega"]
        bins, length = None, None
    else:
        if nperseg is not None or band is not None:
            raise ValueError("`nperseg` and `band` apply to Welch's estimate (periods=None).")
        res = _periodic(u3, y3, r3, periods, transient, lines)
        bins, length = res["omega_bins"], res["length"]
        w = 2 * np.pi * bins / (length * ts)
    g, var = res["g"], res["var"]
    if kind == "continuous":
        g, var, p_inf, sources, alias = _to_continuous(w, g, var, ts, fthrough)
        dt = None
    else:
        p_inf, sources, alias, dt = np.zeros((p, m)), ["not applied"] * (p * m), None, ts
    norm = np.sqrt(np.sum(np.abs(g) ** 2, axis=(1, 2)))
    std = np.sqrt(np.sum(var, axis=(1, 2))) / np.maximum(norm, np.finfo(float).tiny)
    std = np.maximum(std, np.finfo(float).eps)
    data = FrequencyData(w, np.moveaxis(g, 0, -1), dt, std=std, unstable_poles=unstable_poles)
    if not full_output:
        return data
    report = EstimationReport(
        method=res["method"],
        closed_loop=r3 is not None,
        kind=kind,
        sampling_time=ts,
        omega=data.omega,
        lines=bins,
        period_samples=length,
        transient_periods=res["transient"],
        averages=res["averages"],
        experiments=u3.shape[0],
        nperseg=res["nperseg"],
        std_channels=np.moveaxis(np.sqrt(var), 0, -1),
        coherence=res["coherence"],
        feedthrough=p_inf,
        feedthrough_source=sources,
        alias_error=alias,
        transient_ratio=res["ratio"],
    )
    return data, report


def _band(band: object) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in band)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise TypeError(f"`band` must be a pair (low, high) in rad/s, got {band!r}.") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or not 0 <= lo < hi:
        raise ValueError(f"`band` must satisfy 0 <= low < high (rad/s), got {band!r}.")
    return lo, hi
