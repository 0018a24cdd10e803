"""Every default of the toolbox, in one place, and why (python-control's ``config.py``).

An option left unset (``None``) anywhere in the toolbox takes its value from here; the
design context (:mod:`hlddc_opt.context`) resolves the choices that depend on the data
and reports each one with its reason (``DesignResult.options["defaults"]``). Measured on
main (December 2026) before these defaults: on 12 textbook plants the note's target lost
to the Tustin baseline in 28 of 44 cases while the exact target with refinement beat it
in 46 of 46; the model-matching weight gave the lowest ISE wherever it was run. So, by
default:

* **target** ``"exact"``: the discrete plant from the aliasing sum of the data beyond
  Nyquist (``aliasing="auto"``) and the ZOH-sampled reference
  (``reference_sampling="zoh"``). Data that stop below Nyquist cannot give it: the
  note's approximation is used, with a :class:`~hlddc_opt.exceptions.TargetWarning`
  saying how far the data would need to reach. ``target="note"`` is the note's
  Algorithm 1 (``P(jω)R(jω)``, ``M(jω)``, method ``"loewner"``);
* **grid** (:func:`hlddc_opt.data.target_grid`): the data's own frequencies below
  :data:`TARGET_BAND` ``× π/T``, at most :data:`MAX_GRID` of them, log-spread (the rest
  still feed the aliasing sum); :data:`SWEEP_GRID` of them in the sampling-period sweep
  and the command line's comparison tables;
* **method** ``"convex"`` (the refinement at fixed order under stability constraints,
  cvxpy + Clarabel): verified, and about as good as ``"nonlinear"`` at a fraction of its
  time;
* **objective** ``"tracking"`` (the loop's true continuous tracking error, predicted
  from the data, :func:`hlddc_opt.tracking_ise`) when the data reach
  :data:`TRACKING_COVERAGE` times the Nyquist frequency and the loop has integral
  action; else the interpolation objective with ``weight="model_matching"``
  (``|(1 − M)² P|``, the first-order effect of a controller error on the loop). A bare
  :func:`hlddc_opt.refine.refine` (no design context) fits the target with
  ``weight="relative"``;
* the controller's poles no slower than :data:`DECAY_FRACTION` of the reference's
  slowest mode (``stability_radius="auto"``);
* the loop checked and constrained on :data:`LOOP_GRID` frequencies over ``(0, π/T)``
  (the design's check and :func:`hlddc_opt.loop_check` use the same grid), with a
  modulus margin of :data:`MODULUS_MARGIN` where the central controller carries it
  (``modulus_margin="auto"``; a number the user gives is a hard bound).

This module imports nothing: every layer may read it.
"""

from __future__ import annotations

__all__ = [
    "DECAY_FRACTION",
    "LOOP_GRID",
    "LOWER_RADIUS",
    "MAX_GRID",
    "MEMORY_LIMIT",
    "MODULUS_MARGIN",
    "REFINE",
    "STD_RADIUS",
    "SWEEP_GRID",
    "TARGET_BAND",
    "TRACKING_COVERAGE",
]

#: the target grid stops below this fraction of the Nyquist frequency π/T (the note's)
TARGET_BAND = 0.95
#: most target frequencies taken from the data by :func:`hlddc_opt.design`
MAX_GRID = 500
#: target frequencies of the sampling-period sweep and the command line's comparisons
SWEEP_GRID = 50
#: frequencies of the loop grid over (0, π/T): loop conditions and every loop check
LOOP_GRID = 2000
#: data reaching this many times the Nyquist frequency make "tracking" the objective
TRACKING_COVERAGE = 3.0
#: ``σ`` of ``stability_radius="auto"`` relative to the reference's slowest pole
DECAY_FRACTION = 0.02
#: the smallest radius ``"auto"`` gives (very slow sampling)
LOWER_RADIUS = 0.5
#: ``min |1 + P_d K|`` imposed by the refinement with ``modulus_margin="auto"`` (``1/m``
#: bounds the peak sensitivity; 0.5 is the classical 6 dB)
MODULUS_MARGIN = 0.5

#: the memory a refinement may take (bytes, estimated before it is built:
#: :func:`hlddc_opt.refine.backend.refinement_memory`)
MEMORY_LIMIT = 4 * 2**30
#: ``k`` of the uncertainty disc ``k · std · |P_d|`` the loop conditions hold on
STD_RADIUS = 2.0

#: the refinement options' defaults (:class:`hlddc_opt.refine.RefineOptions`); the
#: objective and the weight are chosen by the design context (module docs), these are
#: what a bare :func:`hlddc_opt.refine.refine` uses
REFINE = {
    "integrator": "auto",
    "strictly_proper": False,
    "stability_radius": "auto",
    "weight": "relative",
    "objective": "interpolation",
    "loop": "auto",
    "max_iter": 30,
    "rtol": 2e-3,
    "solver_options": None,
    "loop_grid_size": LOOP_GRID,
    "parametrization": "reflection",
    "hessian": "exact",
    "modulus_margin": "auto",
    "aggregate": "worst",
    "sensitivity_weight": None,
    "control_weight": None,
    "complementary_weight": None,
    "std_radius": STD_RADIUS,
    "delay_margin": None,
}
