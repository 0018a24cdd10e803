"""What :func:`hlddc_opt.design` chooses when the user does not say: the best the data allow.

Measured on main (December 2026) before these defaults: on 12 textbook plants the
note's target lost to the Tustin baseline in 28 of 44 cases while the exact target with
refinement beat it in 46 of 46; the model-matching weight gave the lowest ISE wherever
it was run. So, by default:

* **target** ``"exact"``: the discrete plant from the aliasing sum of the data beyond
  Nyquist (``aliasing="auto"``) and the ZOH-sampled reference
  (``reference_sampling="zoh"``). Data that stop below Nyquist cannot give it: the
  note's approximation is used, with a :class:`~hlddc_opt.exceptions.TargetWarning`
  saying how far the data would need to reach. ``target="note"`` is the note's
  Algorithm 1 (``P(jω)R(jω)``, ``M(jω)``, method ``"loewner"``);
* **grid**: the data's own frequencies below ``0.95 π/T``, at most
  :data:`MAX_GRID` of them, log-spread (the rest still feed the aliasing sum);
* **method** ``"convex"`` (the refinement at fixed order under stability constraints,
  cvxpy + Clarabel): verified, and about as good as ``"nonlinear"`` at a fraction of
  its time (DC motor, T = 0.9 s: ISE 1.2198e-3 against 1.2172e-3, 0.7 s each;
  flexible transmission: 1.51e-7 against 1.50e-7, 1.7 s against 6.5 s);
* **objective** ``"tracking"`` (the loop's true continuous tracking error, predicted
  from the data, :func:`hlddc_opt.tracking_ise`) when the data reach three times the
  Nyquist frequency and the loop has integral action; else the interpolation
  objective with ``weight="model_matching"`` (``|(1 − M)² P|``, the first-order
  effect of a controller error on the loop);
* the controller's poles no slower than a fiftieth of the reference's slowest mode
  (``stability_radius="auto"``, :class:`~hlddc_opt.refine.RefineOptions`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .data import FrequencyData
from .exceptions import TargetWarning
from .ideal import check_grid
from .plant import plant_integrators

__all__ = ["MAX_GRID", "TRACKING_COVERAGE", "DesignChoices", "resolve"]

#: most target frequencies taken from the data by default
MAX_GRID = 500
#: data reaching this many times the Nyquist frequency make "tracking" the objective
TRACKING_COVERAGE = 3.0
TARGETS = ("exact", "note")


@dataclass(frozen=True)
class DesignChoices:
    """What a design uses, given or chosen, and why.

    Attributes
    ----------
    method : str
    target : str
        ``"exact"`` or ``"note"``, as asked.
    aliasing : int or str
    reference_sampling : str
    grid : ndarray
        Target frequencies (rad/s).
    usage : dict
        Which data frequencies fed the target and which the aliasing terms.
    refine_options : dict
        The refinement options, defaults filled in.
    reasons : list of str
        Each default chosen, in words.
    """

    method: str
    target: str
    aliasing: int | str
    reference_sampling: str
    grid: NDArray = field(repr=False)
    usage: dict = field(repr=False)
    refine_options: dict = field(repr=False)
    reasons: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """The choices as plain data."""
        return {
            "method": self.method,
            "target": self.target,
            "aliasing": self.aliasing,
            "reference_sampling": self.reference_sampling,
            "grid_size": int(self.grid.size),
            "refine_options": {
                k: v for k, v in self.refine_options.items() if k != "solver_options"
            },
            "reasons": list(self.reasons),
        }


def _sources(
    data: FrequencyData, t: float, target: str, aliasing: Any, reference_sampling: Any
) -> tuple[int | str, str, list[str]]:
    nyq = np.pi / t
    reasons = []
    if aliasing is None:
        if target == "note":
            aliasing = 0
        elif data.omega[-1] > nyq:
            aliasing = "auto"
            reasons.append(
                f"exact target: the data reach {data.omega[-1] / nyq:.3g}× the Nyquist "
                "frequency, which the aliasing sum uses"
            )
        else:
            aliasing = 0
            warnings.warn(
                f"the data stop at {data.omega[-1]:.4g} rad/s, below the Nyquist frequency "
                f"π/T = {nyq:.4g} rad/s: the target is the note's approximation P(jω)R(jω) "
                "(band-limited signals assumed) and the loop cannot be checked beyond the "
                f"data. Measure up to 3π/T = {3 * nyq:.4g} rad/s or more "
                "(hlddc_opt.alias_grid lists the frequencies of each alias term) for the "
                "exact target and the tracking objective.",
                TargetWarning,
                stacklevel=4,
            )
            reasons.append("note's approximation: the data stop below Nyquist")
    if reference_sampling is None:
        reference_sampling = "zoh" if target == "exact" and aliasing != 0 else "note"
    return aliasing, reference_sampling, reasons


def _grid(data: FrequencyData, grid: ArrayLike | None, t: float, aliasing: int | str):
    nyq = np.pi / t
    if grid is not None:
        return check_grid(grid, t)
    if aliasing == 0 and data.omega[-1] < nyq:
        return data.omega  # the note's own data, every one below Nyquist
    below = data.omega < 0.95 * nyq
    if not np.any(below):
        raise ValueError(
            f"`data` has no frequency below 0.95 π/T = {0.95 * nyq:.6g} rad/s for the "
            "target; pass `grid=`."
        )
    # the target on at most MAX_GRID data frequencies (log-spread): the rest of the data
    # still feed the aliasing sum and the loop checks, and the cost of the target stays
    # bounded whatever N (measured: 10⁵ points)
    return data.select(below).log_spread(MAX_GRID).omega


def _usage(data: FrequencyData, w: NDArray, aliasing: int | str) -> dict:
    in_grid = np.isin(data.omega, w)
    return {
        "grid_from_data": int(np.sum(np.isin(w, data.omega))),
        "grid_interpolated": int(w.size - np.sum(np.isin(w, data.omega))),
        "data_on_grid": int(in_grid.sum()),
        "data_for_aliasing": int(0 if aliasing == 0 else data.nfreq),
        "data_unused": int(np.sum(~in_grid) if aliasing == 0 else 0),
        "data_band": (float(data.omega[0]), float(data.omega[-1])),
        "grid_band": (float(w[0]), float(w[-1])),
    }


def _objective(
    data: FrequencyData, t: float, target: str, aliasing: Any, integrators: int, opts: dict
) -> tuple[dict, list[str]]:
    opts = dict(opts)
    if target != "exact" or "objective" in opts or "weight" in opts:
        return opts, []
    coverage = data.omega[-1] / (np.pi / t)
    if not data.issiso:
        opts["weight"] = "model_matching"
        return opts, ["model-matching weight (MIMO: the tracking objective is SISO for now)"]
    controller_integral = integrators > 0 and opts.get("integrator", "auto") is not False
    integral = controller_integral or plant_integrators(data) > 0
    if aliasing != 0 and coverage >= TRACKING_COVERAGE and integral:
        opts["objective"] = "tracking"
        why = (
            f"tracking objective: the data reach {coverage:.3g}× Nyquist, enough to "
            "predict the loop's true tracking error"
        )
    else:
        opts["weight"] = "model_matching"
        why = (
            "model-matching weight: the data reach "
            f"{coverage:.3g}× Nyquist (< {TRACKING_COVERAGE:g}× for the tracking objective)"
            + ("" if integral else ", and the loop has no integral action")
        )
    return opts, [why]


def resolve(
    data: FrequencyData,
    sampling_time: float,
    *,
    method: str | None,
    target: str,
    grid: ArrayLike | None,
    aliasing: int | str | None,
    reference_sampling: str | None,
    refine_options: dict,
    integrators: int,
) -> DesignChoices:
    """The design's choices: what the user gave, the defaults of the module docs otherwise.

    Parameters
    ----------
    data : FrequencyData
        Continuous plant data.
    sampling_time : float
        Sampling period T (s).
    method : str or None
        ``None``: ``"loewner"`` for the note's target, else ``"convex"``.
    target : {"exact", "note"}
        The target family.
    grid : array_like or None
        Target frequencies; None: chosen from the data.
    aliasing, reference_sampling : optional
        None: from `target`.
    refine_options : dict
        The refinement options given.
    integrators : int
        Integrators of the ideal controller (:func:`hlddc_opt.integral_action`).

    Returns
    -------
    DesignChoices
    """
    if target not in TARGETS:
        raise ValueError(f"`target` must be 'exact' or 'note', got {target!r}.")
    if method is None:
        method = "loewner" if target == "note" else "convex"
    aliasing, reference_sampling, reasons = _sources(
        data, sampling_time, target, aliasing, reference_sampling
    )
    w = _grid(data, grid, sampling_time, aliasing)
    opts, why = (
        _objective(data, sampling_time, target, aliasing, integrators, refine_options)
        if method != "loewner"
        else (dict(refine_options), [])
    )
    return DesignChoices(
        method=method,
        target=target,
        aliasing=aliasing,
        reference_sampling=reference_sampling,
        grid=w,
        usage=_usage(data, w, aliasing),
        refine_options=opts,
        reasons=reasons + why,
    )
