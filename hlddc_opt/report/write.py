"""Report files a person can read and trust: one JSON, one Markdown page and the figures.

:func:`write_report` writes what :func:`~hlddc_opt.analysis.assess` measured:
``report.json`` (strict JSON through :mod:`hlddc_opt._json`: no NaN/Infinity,
``null`` instead; complex numbers as ``[re, im]``), ``report.md`` (tables and the
figures embedded by relative path) and the PNG figures of
:mod:`hlddc_opt.report.figures`. :func:`write_sweep` writes a sampling-period
sweep (``sweep.json`` and ``sweep.png``); :func:`write_controller_files` a
controller's implementation files beside a report (``hlddc ... --export``).
Nothing is measured here: the numbers come from the assessments' and the
results' ``to_dict()``. The document of ``report.json`` is built by
:mod:`hlddc_opt.report.document` (:class:`PlantSection`, :func:`model_summary` and
:func:`data_summary` are re-exported here), ``report.md`` by
:mod:`hlddc_opt.report.markdown`; this module draws the figures and writes the files.

One controller for several plants (``hlddc design --data a.csv --data b.csv``, a
:class:`PlantSection` per plant): the comparison table of each plant, the table of the
design's margins on each (gain, phase, modulus, disk and delay margins with their
frequencies, the predicted tracking ISE, the peaks of the hard bounds ``|W·X|``), the
step responses on each plant with a model, and one figure of the Nyquist curves with
their modulus-margin circles and ``|S|``, ``|K S|``, ``|T|`` against ``1/|W|``
(:func:`~hlddc_opt.report.figures.margins_figure`). A single plant gets the margins
table and figure too.

Square p × p designs (MIMO) get the same files: the step responses channel by
channel (a grid of panels), the controllers' entries in the frequency-response
figure, the ISE per reference channel and the interaction in the tables, each
controller's state space, and the loop check read as the winding of
``det(I + L)``; the interpolation errors are relative Frobenius norms.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import control as ct
import numpy as np

from .._json import PlainData, jsonable, versions, write
from ..analysis.assess import Assessment, Target
from ..data import FrequencyData
from ..export import write_c, write_json, write_sos_csv
from ..ideal import ideal_continuous
from ..studies.sweep import SweepResult
from . import figures
from .document import CONVENTIONS as CONVENTIONS  # re-exported: the report's constants
from .document import MIMO_CONVENTIONS as MIMO_CONVENTIONS
from .document import PlantSection, _document, data_summary, model_summary
from .markdown import CAPTIONS as CAPTIONS
from .markdown import _markdown

__all__ = [
    "CONTROLLER_FILES",
    "OUTPUT_FILES",
    "PlantSection",
    "ReportFiles",
    "data_summary",
    "model_summary",
    "write_controller_files",
    "write_report",
    "write_sweep",
]


@dataclass(frozen=True)
class ReportFiles(PlainData):
    """Paths written by :func:`write_report`.

    Attributes
    ----------
    directory : pathlib.Path
    json : pathlib.Path
        ``report.json``.
    markdown : pathlib.Path
        ``report.md``.
    figures : dict of str to pathlib.Path
        The PNG files by figure key (``step_response``, ...).
    """

    directory: Path
    json: Path
    markdown: Path
    figures: dict


#: The files :func:`write_report`, :func:`write_sweep` and :func:`write_controller_files`
#: write into a directory (glob patterns): what ``hlddc ... --out DIR`` owns there.
OUTPUT_FILES = (
    "report.json",
    "report.md",
    "sweep.json",
    "sweep.png",
    "controller.c",
    "controller_sos.csv",
    "controller.json",
    "step_response.png",
    "step_response_*.png",
    "frequency_response.png",
    "singular_values.png",
    "interpolation_error.png",
    "margins.png",
)


def owned_files(directory: str | os.PathLike) -> list[Path]:
    """The files of `directory` that a report, a sweep or an export writes.

    Parameters
    ----------
    directory : str or path-like
        A directory (a missing one has none).

    Returns
    -------
    list of pathlib.Path
        Those matching :data:`OUTPUT_FILES`, sorted.
    """
    d = Path(directory)
    if not d.is_dir():
        return []
    found = {f for pattern in OUTPUT_FILES for f in d.glob(pattern) if f.is_file()}
    return sorted(found)


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


# ==================================================================== figures
def _step_makers(
    groups: Sequence[tuple[str, Sequence[Assessment]]], name: str, T: float, colors: dict
) -> dict[str, Callable[[], figures.Figure]]:
    """The step-response figures: one (``step_response``), or one per plant with a model
    when there are several (``step_response_1``, ...)."""
    makers: dict[str, Callable[[], figures.Figure]] = {}
    several = len(groups) > 1
    for i, (label, group) in enumerate(groups):
        evs = [(a.label, a.evaluation) for a in group
               if a.candidate.available and a.evaluation is not None]  # fmt: skip
        if not evs:
            continue
        key = f"step_response_{i + 1}" if several else "step_response"
        where = f" on {label}" if several else ""
        makers[key] = lambda evs=evs, where=where: figures.plot_step_responses(
            evs, colors=colors, title=f"{name}: step responses{where} (T = {T:g} s)"
        )
    return makers


def _figure_makers(
    assessments: Sequence[Assessment],
    *,
    sampling_time: float,
    targets: Sequence[Target],
    ideal: FrequencyData | None,
    name: str,
    sections: Sequence[PlantSection] = (),
    weights: Mapping[str, Any] | None = None,
) -> dict[str, Callable[[], figures.Figure]]:
    """The report's figures, by key, as functions that draw them (in report order)."""
    name = name.replace("$", r"\$")  # a file name is not mathtext
    T = sampling_time
    avail = [a for a in assessments if a.candidate.available]
    colors = figures.design_colors([a.label for a in assessments])
    several = len(sections) > 1
    # (assessments, targets) per plant: the sections' with several plants
    groups = [(s.label, s.assessments, s.targets) for s in sections] if several else [
        ("", assessments, targets)
    ]  # fmt: skip
    makers = _step_makers([(g[0], g[1]) for g in groups], name, T, colors)
    all_targets = [(lab, t) for lab, _, ts in groups for t in ts]
    makers["frequency_response"] = lambda: figures.plot_frequency_responses(
        T,
        controllers=[(a.label, a.candidate.controller) for a in avail],
        ideal=ideal,
        targets=[
            (f"target Ψ·R, {t.short or t.key}" + (f" ({lab})" if several else ""), t.data)
            for lab, t in all_targets
        ],
        colors=colors,
        title=f"{name}: frequency responses (T = {T:g} s)",
    )
    # each design with its own order; designs sharing one fit are one curve (figures/fits.py)
    fits = [(a.label, a.candidate.result.loewner.fit, a.candidate.result.order) for a in avail
            if a.candidate.result is not None]  # fmt: skip
    if fits:
        makers["singular_values"] = lambda: figures.plot_singular_values(
            fits, colors=colors, title=f"{name}: Loewner singular values (normalised)"
        )
    panels = []
    for lab, group, ts in groups:
        ok = [a for a in group if a.candidate.available]
        for t in ts:
            curves = [(a.label, t.data.omega, a.errors[t.key]) for a in ok if t.key in a.errors]
            if curves:
                where = f", {lab}" if several else ""
                panels.append((f"on {t.title}{where} ({t.symbol})", curves))
    if panels:
        makers["interpolation_error"] = lambda: figures.plot_interpolation_errors(
            panels,
            sampling_time=T,
            colors=colors,
            title=f"{name}: relative interpolation error " + r"$|K(z_i)-\Psi_i|/|\Psi_i|$",
        )
    loops = [(s.label, s.margins) for s in sections if s.margins is not None]
    if loops:
        design = next((s.design for s in sections if s.design), "the design")
        makers["margins"] = lambda: figures.margins_figure(
            loops,
            weights=weights,
            title=f"{name}: margins of {design} on each plant (T = {T:g} s)",
        )
    return makers


def _write_figures(
    out: Path, makers: Mapping[str, Callable[[], figures.Figure]]
) -> tuple[dict[str, str], list[str]]:
    """Draw and save each figure as ``<key>.png``; a figure that fails is a problem line."""
    figs: dict[str, str] = {}
    problems: list[str] = []
    for key, make in makers.items():
        filename = f"{key}.png"
        try:
            figures.save_figure(make(), out / filename)
            figs[key] = filename
        except (ValueError, np.linalg.LinAlgError, OverflowError) as exc:
            problems.append(f"figure {filename} not drawn: {_one_line(exc)}")
    return figs, problems


# ===================================================================== write
def write_report(
    out_dir: str | os.PathLike,
    assessments: Sequence[Assessment],
    *,
    sampling_time: float,
    reference: ct.LTI,
    inputs: Mapping[str, Any],
    targets: Sequence[Target] = (),
    data: FrequencyData | None = None,
    title: str = "hlddc report",
    extra: Mapping[str, Any] | None = None,
    plants: Sequence[PlantSection] | None = None,
    weights: Mapping[str, Any] | None = None,
) -> ReportFiles:
    """Write ``report.json``, ``report.md`` and the PNG figures into `out_dir`.

    Parameters
    ----------
    out_dir : str or path-like
        Directory, created if needed.
    assessments : sequence of Assessment
        From :func:`~hlddc_opt.analysis.assess`.
    sampling_time : float
        Sampling period T (s).
    reference : control.LTI
        Continuous reference model M (recorded with the inputs).
    inputs : mapping
        What the report was made from: data file, band and points, the
        reference's text, T, options... (JSON-able; written as given).
    targets : sequence of Target
        The targets of the interpolation errors (drawn in the figures).
    data : FrequencyData, optional
        Continuous plant data, for ``K*(jω)`` in the frequency-response figure.
    title : str, optional
        Title of the Markdown page and prefix of the figure titles.
    extra : mapping, optional
        More JSON-able content, stored under ``"extra"``.
    plants : sequence of PlantSection, optional
        One section per plant (module notes): the design's margins on each (a table
        and the ``margins`` figure), and with several plants the comparison table and
        the step responses of each. `assessments` and `targets` are then the first
        plant's (the top-level ``designs`` of ``report.json``).
    weights : mapping, optional
        The hard bounds' weights ``{"S": W1, "KS": W2, "T": W3}`` (any subset), drawn
        as ``1/|W|`` in the margins figure.

    Returns
    -------
    ReportFiles

    Raises
    ------
    OSError
        When `out_dir` cannot be written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ideal, problems = None, []
    if data is not None:
        try:  # the ideal controller drawn in the frequency-response figure
            ideal = ideal_continuous(data, reference)
        except (ValueError, np.linalg.LinAlgError) as exc:
            problems.append(f"K*(jω) not computed: {_one_line(exc)}")
    sections = list(plants or ())
    makers = _figure_makers(
        assessments,
        sampling_time=sampling_time,
        targets=targets,
        ideal=ideal,
        name=title,
        sections=sections,
        weights=weights,
    )
    figs, fig_problems = _write_figures(out, makers)
    doc = _document(
        title,
        assessments,
        sampling_time=sampling_time,
        reference=reference,
        inputs=inputs,
        targets=targets,
        figs=figs,
        problems=problems + fig_problems,
        extra=extra,
        sections=sections,
    )
    clean = jsonable(doc)
    json_path = write(out / "report.json", clean)
    md_path = out / "report.md"
    md_path.write_text(_markdown(title, clean, assessments, targets, sections), encoding="utf-8")
    return ReportFiles(
        directory=out,
        json=json_path,
        markdown=md_path,
        figures={k: out / v for k, v in figs.items()},
    )


def write_sweep(
    out_dir: str | os.PathLike,
    result: SweepResult,
    *,
    inputs: Mapping[str, Any],
    title: str | None = None,
) -> tuple[Path, Path]:
    """Write ``sweep.json`` (inputs, the sweep, versions) and ``sweep.png`` into `out_dir`.

    Parameters
    ----------
    out_dir : str or path-like
        Directory, created if needed.
    result : SweepResult
        From :func:`~hlddc_opt.sampling_sweep`.
    inputs : mapping
        What the sweep was made from (JSON-able; written as given).
    title : str, optional
        Title of the figure (:func:`~hlddc_opt.report.figures.plot_sweep`).

    Returns
    -------
    (pathlib.Path, pathlib.Path)
        The JSON file and the figure.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = {"inputs": dict(inputs), **result.to_dict(), "versions": versions()}
    json_path = write(out / "sweep.json", doc)
    png = figures.save_figure(figures.plot_sweep(result, title=title), out / "sweep.png")
    return json_path, png


#: The implementation files :func:`write_controller_files` can write, by kind.
CONTROLLER_FILES = {
    "c": "controller.c",
    "sos": "controller_sos.csv",
    "json": "controller.json",
}


def write_controller_files(
    out_dir: str | os.PathLike,
    controller: ct.LTI,
    kinds: Sequence[str],
    *,
    name: str | None = None,
    metadata: Mapping[str, Any] | None = None,
) -> dict[str, Path]:
    """Write a discrete controller's implementation files beside a report.

    ``"c"``: ``controller.c``, C99 source of the SOS cascade
    (:func:`hlddc_opt.export.write_c`, double precision, names
    ``hlddc_controller_step``/``_reset``); ``"sos"``: ``controller_sos.csv``, the
    second-order sections, gain and difference equation
    (:func:`hlddc_opt.export.write_sos_csv`); ``"json"``: ``controller.json``, every
    form, checked against each other when read back
    (:func:`hlddc_opt.export.write_json` / :func:`~hlddc_opt.export.from_json`).
    A p × m controller has no second-order sections: ``"c"`` and ``"json"`` hold
    its state space.

    Parameters
    ----------
    out_dir : str or path-like
        Directory, created if needed.
    controller : control.TransferFunction or control.StateSpace
        Discrete SISO controller (a state space gives better-conditioned sections),
        or a p × m one (exported as its state space).
    kinds : sequence of {"c", "sos", "json"}
        Files to write (:data:`CONTROLLER_FILES`).
    name : str, optional
        The design's label, stored in the JSON document.
    metadata : mapping, optional
        What the controller was made from, stored in the JSON document.

    Returns
    -------
    dict of str to pathlib.Path
        The file written for each kind, in the order of `kinds`.

    Examples
    --------
    >>> import tempfile, hlddc_opt as ho
    >>> from hlddc_opt.export import from_json
    >>> from hlddc_opt.report.write import write_controller_files
    >>> K = ho.examples.dc_motor().hlddc_note
    >>> files = write_controller_files(tempfile.mkdtemp(), K, ["json", "c"], name="note")
    >>> sorted(p.name for p in files.values())
    ['controller.c', 'controller.json']
    >>> from_json(files["json"]).den[0][0].tolist()
    [1.0, -0.1295, -0.8705]
    """
    bad = [k for k in kinds if k not in CONTROLLER_FILES]
    if bad:
        raise ValueError(f"`kinds` must be among {list(CONTROLLER_FILES)}, got {bad}.")
    if "sos" in kinds and (controller.noutputs, controller.ninputs) != (1, 1):
        raise ValueError(
            f"`kinds`: 'sos' is a SISO form; the {controller.noutputs}x{controller.ninputs} "
            "controller is exported as its state space ('c' and 'json')."
        )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    for kind in dict.fromkeys(kinds):
        path = out / CONTROLLER_FILES[kind]
        if kind == "c":
            written[kind] = write_c(controller, path)
        elif kind == "sos":
            written[kind] = write_sos_csv(controller, path)
        else:
            meta = None if metadata is None else dict(metadata)
            written[kind] = write_json(controller, path, name=name, metadata=meta)
    return written
