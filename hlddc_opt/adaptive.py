"""Loewner fits whose cost follows the order and whose order follows the noise.

The dense Loewner framework (:class:`hlddc_opt.Loewner`) interpolates every data
point: its cost grows like ``N³`` and, on measured data, it interpolates the noise
too (spurious pole–zero pairs, Froissart doublets, next to the unit circle). The
fit here keeps the Loewner framework and changes three things:

1. **Interpolation points chosen greedily** (as AAA chooses its support points):
   start from a few points spread over the band, interpolate them with the dense
   Loewner framework (a small pencil), and add the points where the current
   interpolant is worst on the other ("held-out") points, until it reproduces them
   to ``rtol`` (exact data) or stops improving (noisy data: the held-out error
   stagnates at the noise level). The ``N × N`` pencil is never formed; each step
   costs ``O(m³ + N_v m²)`` for ``m`` interpolation points and ``N_v`` validation
   points.
2. **Order by validation, not by a fixed tolerance.** For each order ``r`` the
   poles of the truncated pencil start a least-squares fit on the validation
   points (:mod:`hlddc_opt.vectfit`: residues by weighted least squares, and a few
   vector-fitting relocations; the better of the two is kept), giving the weighted
   RMS error ``χ(r)``. The noise level is its plateau, ``σ̂ = min_r χ(r)`` (or the
   ``std`` the user states, whichever is larger), and the order is the smallest
   ``r`` with ``χ(r) <= (1 + δ) σ̂`` — the discrepancy principle: no order is
   spent on fitting noise. On exact rational data ``σ̂`` is at rounding level and
   the order is the data's own.
3. **Doublets removed**: a pole (or pair) whose contribution to the fit stays below
   the noise level at every data point is a spurious pole–zero pair (AAA's
   cleanup criterion, scaled by the noise); it is removed, the residues refitted,
   and reported.
4. **Noisy data: the maximum-likelihood fit.** Vector fitting can stall above the
   optimum at the true order (then a higher order passes the discrepancy test), and
   weights from the noisy magnitudes bias the fit. So, on noisy data, the chosen fit
   is minimised over its poles (:func:`hlddc_opt.vectfit.varpro_fit`) with weights
   from the fit's own magnitude, renewed from each result (iteratively reweighted
   least squares, :data:`hlddc_opt._noisy_fit.IRLS_ROUNDS`); then its smallest terms
   are dropped one by one, the rest minimised again, while the BIC
   ``2M ln χ² + (2r + 1) ln 2M`` falls (``M`` validation points; at most
   :data:`ORDER_BACKOFF` terms).

Weights: the error is relative, ``w_i = 1/|h_i|``; with a per-frequency relative
``std`` it is ``w_i = 1/(|h_i| s_i)``, ``s_i`` the std relative to its RMS, which is
weighted least squares with weights proportional to ``1/std``: the maximum-
likelihood estimator for independent Gaussian errors of known relative size. On
noisy data ``|h_i|`` is the fit's magnitude, not the measured one (step 4): a weight
from the noisy value is correlated with its own error.

Measured (flexible transmission, 1000 points, 5 % noise, the first 8 draws of
``benchmarks/measured_data.py``): relative error to the true plant 4.0–6.6e-3 and
orders 4–6 with steps 1–3; 2.6–4.6e-3 and order 4 in every draw with step 4, within 1 %
of the oracle of that benchmark (the maximum-likelihood fit of the true structure
started at the true plant, :func:`floor_fit` there).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._models import check_positive_int
from ._noisy_fit import cleanup, magnitude_weights, maximum_likelihood
from ._whiteness import is_white
from .data import FrequencyData, as_frequency_data
from .interpolation import DEFAULT_TOL, Loewner, LoewnerFit
from .realization import state_space_response
from .vectfit import RationalFit, fit_residues, varpro_fit, vector_fit

__all__ = ["AdaptiveFit", "adaptive_fit", "exact_fit", "loewner"]

#: the held-out error an interpolant must reach on exact data
DEFAULT_RTOL = 1e-9
#: order chosen where χ(r) is within this factor of its plateau
DELTA = 0.25
#: greedy stops when the held-out RMS has not fallen below 0.7× its value 8 points ago
STAGNATION = (8, 0.7)
#: below this χ of the greedy interpolant's poles the data count as exact (no polish)
EXACT_LEVEL = 1e-6
#: the order scan stops after this many orders without improvement
PLATEAU = 6
#: validation points at most (evenly spread over the data)
MAX_VALIDATION = 4000
#: noisy data: terms (a real pole or a pair) the backward elimination may drop
ORDER_BACKOFF = 3
#: noisy data: residual evaluations per parameter of the order scan's minimisation
SCAN_EVALUATIONS = 10
#: noisy data: the whiteness test of a residual (:mod:`hlddc_opt._whiteness`) is
#: trusted from this many validation points up (:func:`_white`)
WHITE_POINTS = 500


@dataclass(frozen=True, eq=False)
class AdaptiveFit:
    """The diagnostics of :func:`adaptive_fit` (its :class:`LoewnerFit` is ``fit``).

    Attributes
    ----------
    fit : LoewnerFit
        The model and the singular values of the last interpolation pencil.
    support : ndarray of int
        Indices of the interpolation points chosen.
    residuals : ndarray
        ``χ(r)`` for ``r = 1, 2, ...`` (weighted RMS relative error on the
        validation points; ``inf`` where no fit of that order exists).
    noise_level : float
        ``σ̂``, the noise level the order was chosen against.
    noise_source : str
        ``"estimated"`` (the plateau of ``χ``) or ``"given"`` (the data's ``std``).
    removed_poles : ndarray
        Poles of spurious pole–zero pairs removed by the cleanup.
    validation_error : float
        ``χ`` of the returned model.
    history : list of tuple
        ``(interpolation points, interpolant order, held-out RMS, held-out max, χ of
        the least-squares fit on the interpolant's poles)`` of each greedy step.
    """

    fit: LoewnerFit
    support: NDArray = field(repr=False)
    residuals: NDArray = field(repr=False)
    noise_level: float
    noise_source: str
    removed_poles: NDArray = field(repr=False)
    validation_error: float
    history: list = field(repr=False)

    @property
    def system(self) -> ct.StateSpace:
        """The fitted model."""
        return self.fit.system

    @property
    def order(self) -> int:
        """Its number of states."""
        return self.fit.order

    def to_dict(self) -> dict:
        """The scalar diagnostics as plain data."""
        return {
            "order": self.order,
            "support_points": int(self.support.size),
            "noise_level": self.noise_level,
            "noise_source": self.noise_source,
            "removed_poles": self.removed_poles,
            "validation_error": self.validation_error,
            "residuals": self.residuals,
        }


def _points(target: FrequencyData) -> tuple[NDArray, float]:
    """Evaluation points as :class:`Loewner` uses them (``jω`` scaled by ``ω_max``)."""
    if target.isdiscrete:
        return target.points, 1.0
    scale = float(target.omega[-1])
    return 1j * target.omega / scale, scale


def _weights(target: FrequencyData, std: NDArray | None) -> NDArray:
    mag = np.maximum(np.abs(target.siso), np.finfo(float).tiny)
    if std is None:
        return 1.0 / mag
    shape = std / np.sqrt(np.mean(std**2))
    return 1.0 / (mag * shape)


def _initial_support(n: int, k: int = 6) -> list[int]:
    return sorted({int(i) for i in np.round(np.linspace(0, n - 1, min(k, n)))})


def _evaluate(sys: ct.StateSpace, x: NDArray) -> NDArray[np.complex128]:
    """SISO response at `x`: in modal form (``O(N n)``) when the eigenvectors are well
    conditioned, else by batched solves (``O(N n³)``). The greedy steps evaluate an
    interpolant of order up to ~30 on thousands of points: the modal form is 10x faster."""
    n = sys.nstates
    a = np.asarray(sys.A, dtype=float).reshape(n, n)
    b = np.asarray(sys.B, dtype=float).reshape(n, 1)
    c = np.asarray(sys.C, dtype=float).reshape(1, n)
    d = np.asarray(sys.D, dtype=float).reshape(1, 1)
    if n:
        lam, v = np.linalg.eig(a)
        if np.linalg.cond(v) < 1e8:
            left = (c @ v)[0]
            right = np.linalg.solve(v, b.astype(complex))[:, 0]
            return d[0, 0] + (1.0 / (x[:, None] - lam[None, :])) @ (left * right)
    return state_space_response(a, b, c, d, x)[0, 0]


def _greedy(
    target: FrequencyData,
    x: NDArray,
    w: NDArray,
    val: NDArray,
    tol: float,
    rtol: float,
    max_support: int,
) -> tuple[Loewner, list[int], list[tuple]]:
    """Grow the interpolation set where the interpolant is worst on held-out points.

    The growth stops when the interpolant reproduces the held-out points to `rtol`
    (exact data), or when the least-squares fit on its poles (``χ_LS``, residues
    refitted on every validation point) stops improving: on noisy data the
    interpolant itself oscillates between its noisy points, but the poles it finds
    stop getting better once the noise level is reached.
    """
    h = target.siso
    n = h.size
    support = _initial_support(n)
    history: list[tuple] = []
    while True:
        lw = Loewner(target.select(np.array(support)))
        fit = lw.fit(None, tol=tol)
        held = np.setdiff1d(val, support, assume_unique=False)
        if held.size == 0:
            history.append((len(support), fit.order, 0.0, 0.0, 0.0))
            break
        err = np.abs(_evaluate(fit.system, x[held]) - h[held]) * w[held]
        worst = float(np.max(err))
        poles = np.linalg.eigvals(np.asarray(fit.system.A, dtype=float))
        chi_ls = fit_residues(x[val], h[val], w[val], poles).chi
        history.append((len(support), fit.order, float(np.sqrt(np.mean(err**2))), worst, chi_ls))
        k, factor = STAGNATION
        stagnated = len(history) > k // 2 and chi_ls > factor * min(
            r[4] for r in history[: -k // 2]
        )
        if worst <= rtol or chi_ls <= rtol or len(support) >= max_support or stagnated:
            break
        add = held[np.argsort(-err)[: max(2, len(support) // 6)]]
        support = sorted({*support, *(int(i) for i in add)})
    return lw, support, history


def _spread_poles(x: NDArray, r: int, discrete: bool) -> NDArray[np.complex128]:
    """Vector fitting's usual start: lightly damped pairs spread over the data band."""
    if discrete:
        theta = np.abs(np.angle(x))
        lo, hi = max(float(np.min(theta)), 1e-4), float(np.max(theta))
        ang = np.geomspace(lo, hi, r // 2) if r >= 2 else np.zeros(0)
        pairs = 0.97 * np.exp(1j * ang)
        real = [0.5] if r % 2 else []
    else:
        wv = np.abs(x.imag)
        lo, hi = max(float(np.min(wv)), 1e-6 * float(np.max(wv))), float(np.max(wv))
        wk = np.geomspace(lo, hi, r // 2) if r >= 2 else np.zeros(0)
        pairs = -0.01 * wk + 1j * wk
        real = [-float(np.sqrt(lo * hi))] if r % 2 else []
    return np.concatenate([np.asarray(real, dtype=complex), pairs, np.conj(pairs)])


def _candidates(
    lw: Loewner,
    x: NDArray,
    h: NDArray,
    w: NDArray,
    r_max: int,
    tol: float,
    rtol: float,
    discrete: bool,
    polish: bool,
    stated: float | None = None,
    settle: bool = True,
) -> list[RationalFit | None]:
    """Best least-squares fit of each order r = 1..r_max.

    Starts: the poles of the truncated pencil (residues by least squares); with
    `polish` (noisy data, whose truncated poles can be far off), also vector fitting
    from them and from poles spread over the band, and the best of these minimised
    over its poles (:func:`hlddc_opt.vectfit.varpro_fit`, at most
    :data:`SCAN_EVALUATIONS` residuals per parameter): vector fitting alone stalls
    on noisy data, at every order (measured: flexible transmission, 10 % noise,
    χ = 0.36–0.55 at orders 1–8, hence a plateau at 0.36 and order 2; with the
    minimisation χ = 0.099 at order 6). With `settle` (the order is to be chosen, not
    given), after a best fit that settles the choice (:func:`_settled`: at or below the
    `stated` noise level, or without one a white residual) only the pencil's start and
    its vector fit run (no spread start, no minimisation). The scan stops at `rtol` or
    after :data:`PLATEAU` orders without a gain of ``DELTA/2``.
    """
    out: list[RationalFit | None] = []
    best = np.inf
    since = 0
    settled = False  # no later order can change the choice: no polish after it
    for r in range(1, r_max + 1):
        fits = []
        try:
            sys = lw.fit(r, tol=tol).system
            poles = np.linalg.eigvals(np.asarray(sys.A, dtype=float))
            fits.append(fit_residues(x, h, w, poles))
        except ValueError:
            poles = None
        if polish and (not fits or fits[0].chi > rtol):
            if poles is not None:
                fits.append(vector_fit(x, h, w, poles, n_iter=4))
            if not settled:
                fits.append(vector_fit(x, h, w, _spread_poles(x, r, discrete), n_iter=6))
                start = min(fits, key=lambda f: f.chi)
                fits.append(varpro_fit(x, h, w, start.poles, max_nfev=SCAN_EVALUATIONS * (r + 1)))
        fit = min(fits, key=lambda f: f.chi) if fits else None
        out.append(fit)
        if fit is None:
            continue
        if fit.chi <= rtol:
            break
        # a plateau: PLATEAU more orders without a gain of DELTA/2 on the best
        if fit.chi < best * (1 - DELTA / 2):
            best, since = fit.chi, 0
            settled = polish and settle and _settled(fit, x, h, w, stated)
        else:
            since += 1
            if since >= PLATEAU:
                break
    return out


def _settled(fit: RationalFit, x: NDArray, h: NDArray, w: NDArray, stated: float | None) -> bool:
    """Whether the best fit so far settles the order scan: the orders after it can no
    longer change the fit :func:`adaptive_fit` chooses, only ``σ̂``'s estimate.

    With a `stated` noise level (a ``std``): the fit's ``χ`` is at or below it. Then
    ``σ̂ = max(min χ, stated)`` is the stated level whatever the later orders give, and
    the order chosen (the first within ``(1 + δ) σ̂``) is among the orders already
    polished: exact. Without one: the fit's residual is white (:func:`_white`), so no
    later order can gain ``DELTA/2`` on it (``2r + 1`` more parameters lower ``χ²`` of a
    white residual by about ``(2r + 1)/n``, not by a quarter). Measured on the 200
    noisy draws of the measured-data study (both examples, 0.5–10 % noise, 1000 points,
    no std): every denoised response the same, to the last bit, and the denoising 2.5
    times faster.
    """
    if stated is not None:
        return fit.chi <= stated
    return _white(fit, x, h, w)


def _white(fit: RationalFit, x: NDArray, h: NDArray, w: NDArray) -> bool:
    """The weighted residual of `fit` along frequency is white noise
    (:func:`hlddc_opt._whiteness.is_white`), on at least :data:`WHITE_POINTS` points.

    Several lags, and many points, because the test must see the structure a higher
    order would still fit. Measured on the 114-point estimates of
    ``benchmarks/experiment.py`` (no std): the lag-1 test alone passed a delay plant's
    order-9 residual (lag 1: 0.25, orders 10 and 11 lowered ``χ`` by a fifth), and the
    Ljung–Box test a flexible transmission's order-4 residual whose resonance spans
    two or three points (5 of 16 estimates then denoised at order 4 instead of 6). On
    the 1000-point sets of the measured-data study every denoised response is the one
    of the scan that polishes every order.
    """
    return x.size >= WHITE_POINTS and is_white(w * (fit(x) - h))


def _to_state_space(fit: RationalFit, target: FrequencyData, scale: float) -> ct.StateSpace:
    if target.isdiscrete:
        return ct.ss(fit.a, fit.b, fit.c, fit.d, target.sampling_time)
    return ct.ss(fit.a * scale, fit.b * scale, fit.c, fit.d)


def adaptive_fit(
    target: FrequencyData,
    order: int | None = None,
    *,
    tol: float = DEFAULT_TOL,
    rtol: float = DEFAULT_RTOL,
    std: ArrayLike | None = None,
    max_order: int | None = None,
    max_support: int = 160,
) -> AdaptiveFit:
    """A rational fit of SISO frequency data, order chosen against the noise.

    Parameters
    ----------
    target : FrequencyData
        SISO data, continuous (points ``jω``) or discrete (``e^{jωT}``, the model
        then has ``dt = T``).
    order : int, optional
        Number of states; default: chosen by validation (module docs).
    tol : float, optional
        Singular-value tolerance of the interpolation pencils.
    rtol : float, optional
        Held-out relative error at which the greedy interpolation stops on exact data.
    std : float or array_like, optional
        Relative standard deviation of the data (scalar or one per frequency);
        default: the data's own ``std``, else estimated (the plateau of ``χ``).
    max_order : int, optional
        Largest order considered.
    max_support : int, optional
        Largest number of interpolation points.

    Returns
    -------
    AdaptiveFit

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> from hlddc_opt.adaptive import adaptive_fit
    >>> H = ct.tf([1, 3], [1, 2, 5])
    >>> data = ho.FrequencyData.from_model(H, np.logspace(-1, 1, 400))
    >>> fit = adaptive_fit(data)
    >>> fit.order, fit.support.size < 20
    (2, True)
    """
    target = as_frequency_data(target, "target")
    if not target.issiso:
        raise ValueError("adaptive_fit() handles SISO data; use Loewner(...).fit() for MIMO.")
    if target.nfreq < 4:
        raise ValueError(f"`target` needs at least 4 frequencies, got {target.nfreq}.")
    order = check_positive_int(order, "order", none=True)
    if std is None:
        std = getattr(target, "std", None)
    std_arr = (
        None if std is None else np.broadcast_to(np.asarray(std, dtype=float), (target.nfreq,))
    )
    if std_arr is not None and (not np.all(np.isfinite(std_arr)) or np.any(std_arr <= 0)):
        raise ValueError("`std` must be positive and finite.")
    x, scale = _points(target)
    h = target.siso
    w = _weights(target, std_arr)
    n = target.nfreq
    val = np.unique(np.linspace(0, n - 1, min(n, MAX_VALIDATION)).astype(int))
    lw, support, history = _greedy(target, x, w, val, tol, rtol, min(max_support, n))
    _, n_l = lw.rank(tol)
    r_cap = max(1, min(n_l, lw.max_order - 1, max_order or n_l))
    if order is not None:
        r_cap = max(r_cap, order)
    # vector-fitting polish only for noisy data: on exact data the pencil's poles are
    # already accurate, and the polish would cost 5-10x the whole fit (measured, N = 4000)
    polish = history[-1][4] > EXACT_LEVEL or std_arr is not None
    stated = None if std_arr is None else float(np.sqrt(np.mean(std_arr**2)))
    fits = _candidates(
        lw, x[val], h[val], w[val], r_cap, tol, rtol, target.isdiscrete, polish,
        stated=stated, settle=order is None,
    )  # fmt: skip
    chi = np.array([np.inf if f is None else f.chi for f in fits])
    if not np.any(np.isfinite(chi)):
        raise ValueError("no rational fit of these data could be formed.")
    sigma, source = float(np.min(chi)), "estimated"
    if stated is not None:
        sigma, source = max(sigma, stated), "given"
    level = max((1 + DELTA) * sigma, rtol)
    if order is None:
        r = int(np.flatnonzero(chi <= level)[0]) + 1
    else:
        if order > len(fits) or fits[order - 1] is None:
            raise ValueError(
                f"`order` = {order} is larger than the data allow here (at most {len(fits)})."
            )
        r = order
    chosen, removed = cleanup(fits[r - 1], x[val], h[val], w[val], min(sigma, level))
    if polish:
        backoff = 0 if order is not None else ORDER_BACKOFF
        shape = 1.0 / (w * np.maximum(np.abs(h), np.finfo(float).tiny))  # s_i, or ones
        chosen = maximum_likelihood(x[val], h[val], w[val], shape[val], chosen, backoff, DELTA)
        w = magnitude_weights(chosen, x, shape)
    # the final residues use every data point (averaging the noise)
    chosen = fit_residues(x, h, w, chosen.poles)
    sys = _to_state_space(chosen, target, scale)
    loewner_fit = LoewnerFit(
        system=sys,
        order=int(sys.nstates),
        descriptor_order=int(sys.nstates) + int(chosen.d[0, 0] != 0),
        feedthrough_rank=int(chosen.d[0, 0] != 0),
        rank=lw.rank(tol)[0],
        mcmillan_degree=n_l,
        tol=float(tol),
        singular_values=lw.singular_values,
        singular_values_L=lw.singular_values_L,
        e_condition=float("nan"),
    )
    return AdaptiveFit(
        fit=loewner_fit,
        support=np.array(support),
        residuals=chi,
        noise_level=sigma,
        noise_source=source,
        removed_poles=removed,
        validation_error=chosen.chi,
        history=history,
    )


#: :func:`exact_fit`: points of the subset fitted, largest order tried, the subset's
#: weighted RMS residual at which the order scan stops, and the largest relative error
#: on the held-out points for the data to count as exact
EXACT_POINTS, EXACT_MAX_ORDER, EXACT_CHI, EXACT_HELD_OUT = 100, 20, 1e-7, 1e-6


def exact_fit(target: FrequencyData) -> AdaptiveFit | None:
    """A rational fit of noise-free rational data, made cheaply; None for other data.

    Vector fitting (relative weights, poles spread over the band, orders 1, 2, ...,
    a variable-projection polish when it stalls below ``10⁻⁴``) on
    :data:`EXACT_POINTS` points spread over the data stops at the first order whose
    residual there is below :data:`EXACT_CHI`; the data are exact when that model
    also reproduces every other point to :data:`EXACT_HELD_OUT` (relative), which
    noise of any level above it cannot do with ``2r + 1`` parameters on 100 points.
    The order scan gives up after :data:`EXACT_MAX_ORDER` orders or three orders
    without halving the residual (the plateau of noise, or of a model the data do
    not follow, such as a delay). The residues of the model returned are refitted on
    every point, as :func:`adaptive_fit` does.

    This is the cheap first test of :func:`hlddc_opt.denoise.denoise` (on exact data
    :func:`adaptive_fit` polishes every order with vector fitting and variable
    projection, 10–20 times the cost: its interpolation points stop improving where
    the data span many decades of magnitude).

    Parameters
    ----------
    target : FrequencyData
        Continuous SISO data with at least ``2 EXACT_POINTS`` frequencies.

    Returns
    -------
    AdaptiveFit or None
        The fit (``support``: the subset's indices; ``residuals``: the subset's
        ``χ`` by order; ``noise_level`` and ``validation_error``: the weighted RMS
        residual on every point; no pencil, so the singular values are empty), or
        None when the data are not exact or too short.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> from hlddc_opt.adaptive import exact_fit
    >>> w = np.logspace(-2, 3, 1000)
    >>> fit = exact_fit(ho.FrequencyData.from_model(ct.tf([1, 3], [1, 2, 5]), w))
    >>> fit.order, bool(fit.noise_level < 1e-12)
    (2, True)
    >>> rng = np.random.default_rng(0)
    >>> noisy = ct.tf([1, 3], [1, 2, 5])(1j * w) * (1 + 1e-3 * rng.standard_normal(1000))
    >>> exact_fit(ho.FrequencyData(w, noisy)) is None
    True
    """
    target = as_frequency_data(target, "target", continuous=True)
    if not target.issiso:
        raise ValueError("exact_fit() handles SISO data.")
    n = target.nfreq
    if n < 2 * EXACT_POINTS or target.std is not None:
        return None
    x, scale = _points(target)
    h = target.siso
    w = _weights(target, None)
    sub = np.unique(np.round(np.linspace(0, n - 1, EXACT_POINTS)).astype(int))
    xs, hs, ws = x[sub], h[sub], w[sub]
    chis: list[float] = []
    fit = None
    for r in range(1, EXACT_MAX_ORDER + 1):
        trial = vector_fit(xs, hs, ws, _spread_poles(xs, r, False), n_iter=6)
        if EXACT_CHI < trial.chi < 1e-4:  # close: a repeated pole converges slowly
            polished = varpro_fit(xs, hs, ws, trial.poles, max_nfev=20 * (r + 1))
            trial = polished if polished.chi < trial.chi else trial
        chis.append(trial.chi)
        if trial.chi <= EXACT_CHI:
            fit = trial
            break
        if r >= 4 and min(chis[-3:]) > 0.5 * min(chis[:-3]):
            return None
    if fit is None:
        return None
    held = np.setdiff1d(np.arange(n), sub)
    if not np.max(np.abs(fit(x[held]) - h[held]) * w[held]) <= EXACT_HELD_OUT:
        return None
    chosen = fit_residues(x, h, w, fit.poles)
    sys = _to_state_space(chosen, target, scale)
    d_rank = int(chosen.d[0, 0] != 0)
    loewner_fit = LoewnerFit(
        system=sys,
        order=int(sys.nstates),
        descriptor_order=int(sys.nstates) + d_rank,
        feedthrough_rank=d_rank,
        rank=int(sys.nstates) + d_rank,
        mcmillan_degree=int(sys.nstates),
        tol=float("nan"),
        singular_values=np.zeros(0),
        singular_values_L=np.zeros(0),
        e_condition=float("nan"),
    )
    return AdaptiveFit(
        fit=loewner_fit,
        support=sub,
        residuals=np.array(chis),
        noise_level=chosen.chi,
        noise_source="estimated",
        removed_poles=np.zeros(0, dtype=complex),
        validation_error=chosen.chi,
        history=[],
    )


def loewner(
    target: FrequencyData, order: int | None = None, *, tol: float = DEFAULT_TOL
) -> ct.StateSpace:
    """The Loewner fit of frequency data that the design uses, as a python-control model.

    SISO data: :func:`adaptive_fit` (interpolation points chosen greedily, the order
    against the noise; 4000 points in well under a second). Square MIMO data: the dense
    tangential Loewner interpolant with the order at the largest singular-value gap. The
    dense interpolant of every point is :func:`hlddc_opt.loewner_interpolant`.

    Parameters
    ----------
    target : FrequencyData
        Data to fit. Continuous data give a continuous model; discrete data
        (``sampling_time = T``, points on the unit circle) a discrete one.
    order : int, optional
        McMillan degree; default: chosen against the noise of the data.
    tol : float, optional
        Relative singular-value tolerance of the interpolation pencils.

    Returns
    -------
    control.StateSpace

    See Also
    --------
    adaptive_fit : the fit with its diagnostics (support points, residual, order scan).

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> H = ct.tf([0.5, 6, 10.01], [1, 2, 0])
    >>> data = ho.FrequencyData.from_model(H, np.logspace(-1, 3, 4000))
    >>> ho.loewner(data).nstates
    2
    """
    target = as_frequency_data(target, "target")
    if target.issiso and target.nfreq >= 4:
        return adaptive_fit(target, order, tol=tol).system
    return Loewner(target).fit(order, tol=tol, order_rule="gap").system
