"""The demo: the note's example designed every way, assessed and reported (``hlddc demo``).

:func:`run_demo` makes every row of :data:`hlddc_opt.studies.catalogue.DEMO` for one of the
note's examples (the note's printed controllers, our Tustin baseline, the Loewner
design on the note's target and on the aliasing-aware one, the convex and
nonlinear refinements), measures them all with
:func:`~hlddc_opt.analysis.assess` and returns a :class:`DemoRun`;
:func:`write_demo_report` writes its report.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import control as ct
import numpy as np

from ..analysis.assess import Assessment, Candidate, Target, assess
from ..data import FrequencyData, target_grid
from ..examples import Example, dc_motor, flexible_transmission
from ..ideal import ideal_discrete
from ..report.write import (
    ReportFiles,
    data_summary,
    model_summary,
    write_controller_files,
    write_report,
)
from ..studies.catalogue import AWARE_TARGET, DEMO, EXAMPLE_ORDERS, Route, build_example, routes

__all__ = [
    "DEMO_ORDERS",
    "EXAMPLES",
    "DemoDesign",
    "DemoRun",
    "best_design",
    "demo_designs",
    "export_best_design",
    "run_demo",
    "write_demo_report",
]

#: The note's examples by name (functions of :mod:`hlddc_opt.examples`).
EXAMPLES: dict[str, Callable[[], Example]] = {
    "dc-motor": dc_motor,
    "flexible-transmission": flexible_transmission,
}
#: Controller order of each demo (the note's orders).
DEMO_ORDERS: dict[str, int] = {name: EXAMPLE_ORDERS[name] for name in EXAMPLES}
#: Points of the measured data of the demos (log-spaced over the example's band).
DEMO_MEASURED_POINTS = 2000

NOTE_TARGET_TITLE = "the note's target (P(jω)R(jω) and M(jω), aliasing 0)"
AA_TARGET_TITLE = "the aliasing-aware target (exact P_d⁻ from the data, ZOH-sampled M)"

#: What makes a refinement row "n/a (failed: ...)" rather than stopping the demo.
_REFINEMENT_FAILURES = (ValueError, RuntimeError, ArithmeticError, np.linalg.LinAlgError)


class DemoDesign(NamedTuple):
    """One row of the demo: label, how to build it, what it is.

    Parameters
    ----------
    label : str
        Name in the table.
    build : callable
        ``build()`` returns a controller or a :class:`~hlddc_opt.DesignResult`.
    kind : str
        ``"design"``, ``"baseline"`` or ``"note"``.
    """

    label: str
    build: Callable[[], Any]
    kind: str = "design"


class _Failed(Exception):
    """A refinement row that could not be made: its message is the row's text."""


def _guarded(build: Callable[[], Any]) -> Callable[[], Any]:
    """A refinement that fails is a row, not a crash."""

    def run() -> Any:
        try:
            return build()
        except _REFINEMENT_FAILURES as exc:
            raise _Failed(f"n/a (failed: {type(exc).__name__}: {exc})") from exc

    return run


def _demo_grid(ex: Example, measured: FrequencyData) -> np.ndarray:
    """The note's target grid rule on the measured data: `len(ex.omega)` data
    frequencies log-spread over ``[ex.omega[0], 0.95 π/T]``."""
    return target_grid(measured.band(ex.omega[0]), ex.sampling_time, ex.omega.size)


def demo_designs(ex: Example, order: int, measured: FrequencyData) -> list[DemoDesign]:
    """Every design the demo compares, in one place (:data:`hlddc_opt.studies.catalogue.DEMO`).

    Parameters
    ----------
    ex : Example
        The note's example.
    order : int
        Controller order.
    measured : FrequencyData
        The plant measured over a wide band (``ex.measured_data(...)``), for the
        aliasing-aware designs and the refinements.

    Returns
    -------
    list of DemoDesign
        ``(label, build, kind)``; ``build()`` returns a controller or a
        :class:`~hlddc_opt.DesignResult`. The refinement rows are guarded: if
        ``design(..., method="convex"|"nonlinear")`` fails, their row says
        ``n/a (failed: ...)`` and the others are still computed.
    """
    grid = _demo_grid(ex, measured)

    def row(spec: Route) -> DemoDesign:
        def build() -> Any:
            return build_example(spec, ex, order, measured, aware_grid=grid)

        return DemoDesign(spec.label, _guarded(build) if spec.refined else build, spec.kind)

    return [row(spec) for spec in routes(DEMO)]


def _candidate(label: str, build: Callable[[], Any], kind: str) -> Candidate:
    try:
        obj = build()
    except _Failed as exc:
        return Candidate(label=label, failure=str(exc), kind=kind)
    if isinstance(obj, ct.LTI):
        return Candidate(label=label, controller=obj, kind=kind)
    return Candidate.from_result(label, obj, kind=kind)


@dataclass(frozen=True, eq=False)
class DemoRun:
    """Everything the demo computed (for the table and the report).

    Attributes
    ----------
    example : Example
        The note's example.
    order : int
        Controller order.
    measured : FrequencyData
        The wide-band plant data.
    assessments : list of Assessment
        One per row of :func:`demo_designs`.
    targets : list of Target
        The note's target and the aliasing-aware one.
    """

    example: Example
    order: int
    measured: FrequencyData
    assessments: list[Assessment]
    targets: list[Target]


def _targets(ex: Example, measured: FrequencyData) -> list[Target]:
    T = ex.sampling_time
    note = ideal_discrete(ex.data, ex.reference, T)
    aware = ideal_discrete(
        measured, ex.reference, T, grid=_demo_grid(ex, measured), **AWARE_TARGET
    )
    return [
        Target("note", NOTE_TARGET_TITLE, "e", note, short="note's target"),
        Target("aliasing_aware", AA_TARGET_TITLE, "e*", aware, short="aliasing-aware target"),
    ]


def run_demo(name: str) -> DemoRun:
    """Design, simulate and check every demo row of example `name`.

    Parameters
    ----------
    name : {"dc-motor", "flexible-transmission"}
        The note's example.

    Returns
    -------
    DemoRun
        The example, the order, the measured data, one assessment per row of
        :func:`demo_designs` and the two targets (the note's and the
        aliasing-aware one).
    """
    if name not in EXAMPLES:
        raise ValueError(f"`name` must be one of {sorted(EXAMPLES)}, got {name!r}.")
    ex = EXAMPLES[name]()
    order = DEMO_ORDERS[name]
    measured = ex.measured_data(DEMO_MEASURED_POINTS)
    cands = [_candidate(*d) for d in demo_designs(ex, order, measured)]
    targets = _targets(ex, measured)
    assessments = assess(
        cands,
        sampling_time=ex.sampling_time,
        reference=ex.reference,
        plant=ex.plant,
        data=measured,
        targets=targets,
    )
    return DemoRun(ex, order, measured, assessments, targets)


def best_design(run: DemoRun) -> Assessment:
    """The demo's best design of the toolbox: the lowest ISE of the stable loops.

    Only the toolbox's own designs compete (kind ``"design"``: not the note's
    printed controllers nor the Tustin baseline); the ISE is that of the exact
    hybrid loop with the example's plant (:func:`~hlddc_opt.analysis.assess`). This is
    the controller ``hlddc demo --export`` writes.

    Parameters
    ----------
    run : DemoRun
        From :func:`run_demo`.

    Returns
    -------
    Assessment

    Raises
    ------
    ValueError
        When no design of the run has a stable loop.
    """
    stable = [
        a
        for a in run.assessments
        if a.candidate.kind == "design"
        and a.candidate.available
        and a.evaluation is not None
        and a.evaluation.stable
        and np.isfinite(a.evaluation.ise)
    ]
    if not stable:
        raise ValueError("`run` has no design with a stable loop: nothing to export.")
    return min(stable, key=lambda a: a.evaluation.ise)


def export_best_design(
    run: DemoRun, out_dir: str | os.PathLike, kinds: Sequence[str]
) -> tuple[str, dict[str, Path]]:
    """Write the implementation files of :func:`best_design` (``hlddc demo --export``).

    Parameters
    ----------
    run : DemoRun
        From :func:`run_demo`.
    out_dir : str or path-like
        Directory, created if needed.
    kinds : sequence of {"c", "sos", "json"}
        Files to write (:func:`~hlddc_opt.report.write.write_controller_files`).

    Returns
    -------
    label : str
        The design exported.
    files : dict of str to pathlib.Path
        The file written for each kind.
    """
    best = best_design(run)
    res = best.candidate.result
    ex = run.example
    meta = {"command": "demo", "example": ex.name, "sampling_time": ex.sampling_time}
    meta.update(order=run.order, ise=best.evaluation.ise, chosen_as="lowest ISE, stable")
    controller = res.system if res is not None else best.candidate.controller
    return best.label, write_controller_files(
        out_dir, controller, kinds, name=best.label, metadata=meta
    )


def write_demo_report(run: DemoRun, out_dir: str | os.PathLike) -> ReportFiles:
    """Write the report of a demo run (:func:`~hlddc_opt.report.write_report`).

    Parameters
    ----------
    run : DemoRun
        From :func:`run_demo`.
    out_dir : str or path-like
        Directory, created if needed.

    Returns
    -------
    ReportFiles
    """
    ex = run.example
    inputs = {
        "command": "demo",
        "example": ex.name,
        "description": ex.description,
        "plant_model": model_summary(ex.plant),
        "reference": model_summary(ex.reference),
        "sampling_time": ex.sampling_time,
        "order": run.order,
        "data_note_grid": data_summary(ex.data),
        "data_lddc": data_summary(ex.data_lddc),
        "data_measured": data_summary(run.measured),
        "aliasing_aware_options": {
            **AWARE_TARGET,
            "grid_points": int(run.targets[1].data.nfreq),
        },
    }
    return write_report(
        out_dir,
        run.assessments,
        sampling_time=ex.sampling_time,
        reference=ex.reference,
        inputs=inputs,
        targets=run.targets,
        data=run.measured,
        title=f"hlddc demo: {ex.name}",
    )
