"""Report files a person can read and trust: one JSON, one Markdown page and the figures.

:func:`write_report` writes what :func:`~hlddc_opt.analysis.assess` measured:
``report.json`` (strict JSON through :mod:`hlddc_opt._json`: no NaN/Infinity,
``null`` instead; complex numbers as ``[re, im]``), ``report.md`` (tables and the
figures embedded by relative path) and the PNG figures of
:mod:`hlddc_opt.report.figures`. :func:`write_sweep` writes a sampling-period
sweep (``sweep.json`` and ``sweep.png``); :func:`write_controller_files` a
controller's implementation files beside a report (``hlddc ... --export``).
Nothing is measured here: the numbers come from the assessments' and the
results' ``to_dict()``.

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

import datetime as _dt
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control as ct
import numpy as np

from .._format import readable
from .._json import PlainData, jsonable, versions, write
from .._models import ss_matrices
from ..analysis.assess import Assessment, Target
from ..data import FrequencyData
from ..export import write_c, write_json, write_sos_csv
from ..ideal import ideal_continuous
from ..loop_margins import Margins
from ..studies.sweep import SweepResult
from . import figures
from .tables import fmt_poly, markdown_table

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

#: Captions of the figures in ``report.md``.
CAPTIONS = {
    "step_response": "Step responses: reference, continuous outputs (sample instants "
    "marked) and held control signals.",
    "frequency_response": "Frequency responses of the ideal continuous controller "
    "K\\* and of the discrete controllers completed with the response of the ideal holder "
    "R(jω) = (1 − e^{−jωT})/(jωT); Nyquist frequency dashed.",
    "singular_values": "Normalised singular values of the Loewner pencil [𝕃 σ𝕃], the "
    "tolerance and the controller order.",
    "interpolation_error": "Relative interpolation error on the target data.",
    "margins": "The design's loop on each plant (from its data): the Nyquist curve of "
    "L = K P_d⁻ (its mirror dotted) with the modulus-margin circle around −1, and |S|, "
    "|K S|, |T| with the bounds 1/|W| asked for.",
}


def _caption(key: str) -> str:
    """The caption of a figure key (``step_response_2``: the step responses on plant 2)."""
    if key.startswith("step_response_"):
        return f"{CAPTIONS['step_response']} Plant {key.rsplit('_', 1)[1]}."
    return CAPTIONS.get(key, "")


#: What the conventions say for square p × p designs, in place of the SISO wording.
MIMO_CONVENTIONS = {
    "interpolation_error": "||K(z_i) - Psi_i||_F / ||Psi_i||_F (Frobenius norms)",
    "step_responses": "y[i][j]: output i for a unit step on reference channel j",
    "loop_check": "winding of det(I + P_d-(z) K(z)) around 0 on the unit circle",
}

#: How the report's numbers are to be read (recorded in ``report.json``).
CONVENTIONS = {
    "sampler": "y_k = y(kT-), just before the hold switches",
    "discrete_plant": "P_d-(z) = P_d(z) - P_inf (1 - z^-1)",
    "holder": "R(s) = (1 - exp(-sT))/(sT)",
    "interpolation_error": "|K(z_i) - Psi_i| / |Psi_i|",
    "complex_numbers": "[re, im]",
}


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


@dataclass(frozen=True, eq=False)
class PlantSection:
    """One plant of a report: the candidates assessed on it and the design's margins.

    A report of one controller for several plants has one section per plant; a single
    plant may have one too (its margins table and figure).

    Attributes
    ----------
    label : str
        The plant's name in tables and legends (the data file's name).
    assessments : sequence of Assessment
        The candidates on this plant (its model and its data,
        :func:`~hlddc_opt.analysis.assess`), in the order of the report's candidates.
    targets : sequence of Target
        This plant's targets (their keys unique in the report).
    margins : Margins or None
        The design's loop on this plant (:attr:`hlddc_opt.PlantResult.margins`).
    design : str or None
        The label of the design the margins are of.
    tracking_ise : float or None
        The design's step-tracking ISE predicted from this plant's data.
    bounds : dict
        The hard bounds' peaks on this plant's loop grid, by key (``"S"``, ``"KS"``,
        ``"T"``): ``{"what", "peak", "omega"}`` (``|W·X|`` at most 1 when met).
    data : FrequencyData or None
        The plant data.
    """

    label: str
    assessments: Sequence[Assessment] = field(default=(), repr=False)
    targets: Sequence[Target] = field(default=(), repr=False)
    margins: Margins | None = field(default=None, repr=False)
    design: str | None = None
    tracking_ise: float | None = None
    bounds: dict = field(default_factory=dict)
    data: FrequencyData | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """The plant's name, data, candidates, margins, tracking ISE and bounds, plain."""
        return jsonable(
            {
                "label": self.label,
                "data": None if self.data is None else data_summary(self.data),
                "designs": [a.to_dict() for a in self.assessments],
                "design": self.design,
                "margins": None if self.margins is None else self.margins.to_dict(),
                "tracking_ise": self.tracking_ise,
                "bounds": self.bounds,
            }
        )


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


# ===================================================================== inputs
def model_summary(model: ct.LTI) -> dict[str, Any]:
    """Numerator and denominator of a SISO model, for a report's inputs.

    Parameters
    ----------
    model : control.LTI
        SISO model; or a p × m one, summarised by its ``shape`` and, for a
        transfer matrix, the ``num`` and ``den`` of each entry (``entries``, p
        lists of m), for a state space its matrices (``state_space``).

    Returns
    -------
    dict
        ``{"num", "den"}`` (arrays); MIMO: ``{"shape", "entries"}`` or
        ``{"shape", "state_space"}``.

    Examples
    --------
    >>> import control as ct
    >>> from hlddc_opt.report import model_summary
    >>> m = ct.tf([[[1], [0]], [[0], [2]]], [[[1, 1], [1]], [[1], [1, 2]]])
    >>> s = model_summary(m)
    >>> s["shape"], s["entries"][1][1]["den"].tolist()
    ([2, 2], [1.0, 2.0])
    """
    if (model.noutputs, model.ninputs) != (1, 1):
        shape = [int(model.noutputs), int(model.ninputs)]
        if isinstance(model, ct.StateSpace):
            return {
                "shape": shape,
                "state_space": dict(zip("ABCD", ss_matrices(model), strict=True)),
            }
        return {
            "shape": shape,
            "entries": [
                [
                    {"num": np.asarray(n, dtype=float), "den": np.asarray(d, dtype=float)}
                    for n, d in zip(nr, dr, strict=True)
                ]
                for nr, dr in zip(model.num, model.den, strict=True)
            ],
        }
    t = model if isinstance(model, ct.TransferFunction) else ct.tf(model)
    return {"num": np.asarray(t.num[0][0]), "den": np.asarray(t.den[0][0])}


def data_summary(data: FrequencyData) -> dict[str, Any]:
    """Points, band and shape of frequency data, for a report's inputs.

    Parameters
    ----------
    data : FrequencyData
        The data.

    Returns
    -------
    dict
        ``{"points", "band_rad_s", "shape", "std", "unstable_poles"}``: ``std`` is None
        or the median and largest relative standard deviation (``{"median", "max"}``),
        ``unstable_poles`` the declared count (None: not declared).
    """
    std = None
    if data.std is not None:
        std = {"median": float(np.median(data.std)), "max": float(np.max(data.std))}
    return {
        "points": data.nfreq,
        "band_rad_s": [float(data.omega[0]), float(data.omega[-1])],
        "shape": list(data.shape),
        "std": std,
        "unstable_poles": data.unstable_poles,
    }


# ==================================================================== entries
def _entry(a: Assessment, targets: Sequence[Target]) -> dict:
    """The assessment's plain data, the target titles and the design's diagnostics."""
    out = a.to_dict()
    if not out["available"]:
        return out
    titles = {t.key: t.title for t in targets}
    out["interpolation_error"] = {
        k: {**v, "target": titles.get(k)} for k, v in out["interpolation_error"].items()
    }
    res = a.candidate.result
    out["design"] = res.to_dict() if res is not None else None
    return out


def _document(
    title: str,
    assessments: Sequence[Assessment],
    *,
    sampling_time: float,
    reference: ct.LTI,
    inputs: Mapping[str, Any],
    targets: Sequence[Target],
    figs: dict[str, str],
    problems: list[str],
    extra: Mapping[str, Any] | None,
    sections: Sequence[PlantSection] = (),
) -> dict:
    mimo = (reference.noutputs, reference.ninputs) != (1, 1)
    if mimo:
        reference_model = model_summary(reference)
    else:
        num_den = jsonable(reference)
        reference_model = {"num": num_den["num"], "den": num_den["den"]}
    doc = {
        "report": "hlddc_opt",
        "title": title,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "inputs": dict(inputs),
        "reference_model": reference_model,
        "sampling_time": float(sampling_time),
        "nyquist_frequency": float(np.pi / sampling_time),
        "targets": [
            {
                "key": t.key,
                "title": t.title,
                "symbol": t.symbol,
                "points": int(t.data.nfreq),
                "band": [float(t.data.omega[0]), float(t.data.omega[-1])],
            }
            for t in targets
        ],
        "designs": [_entry(a, targets) for a in assessments],
        "plants": [sec.to_dict() for sec in sections],
        "figures": figs,
        "problems": problems,
        "versions": versions(),
        "conventions": {**CONVENTIONS, **(MIMO_CONVENTIONS if mimo else {})},
    }
    if extra:
        doc["extra"] = dict(extra)
    return doc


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
    # each design with its own order; designs sharing one fit are one curve (figures.py)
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


# =================================================================== markdown
def _md_complex(values: Sequence[complex]) -> str:
    parts = []
    for v in np.atleast_1d(values):
        v = complex(v)
        if abs(v.imag) < 1e-12 * max(1.0, abs(v)):
            parts.append(f"{v.real:.5g}")
        else:
            parts.append(f"{v.real:.5g}{v.imag:+.5g}j")
    return ", ".join(parts) if parts else "–"


def _md_value(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_md_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{k}={_md_value(x)}" for k, x in v.items()) + "}"
    return "–" if v is None else str(v).replace("|", "\\|")


def _md_inputs(inputs: Mapping[str, Any]) -> list[str]:
    lines = ["| input | value |", "| --- | --- |"]
    for k, v in inputs.items():
        if isinstance(v, Mapping):
            v = ", ".join(f"{kk}={_md_value(vv)}" for kk, vv in v.items())
        else:
            v = _md_value(v)
        lines.append(f"| {k} | {v} |")
    return lines


def _md_cell(value: Any, omega: Any = None, unit: str = "", spec: str = ".4g") -> str:
    """A margin and its frequency: ``7.49 at 3.49 rad/s``; ``∞``, ``–`` when none."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, float) and math.isinf(value):
        return "∞" if value > 0 else "−∞"
    text = f"{readable(value, spec)}{unit}"
    if omega is not None and not (isinstance(omega, float) and math.isnan(omega)):
        text += f" at {readable(omega, '.4g')} rad/s"
    return text


#: The hard bounds, by key, as the margins table heads them.
_BOUND_HEADS = {"S": "max abs W1·S", "KS": "max abs W2·K·S", "T": "max abs W3·T"}


def _md_margins(doc: dict) -> list[str]:
    """The margins of the design on each plant (``report.json``'s ``plants``)."""
    plants = [p for p in doc.get("plants", []) if p.get("margins")]
    if not plants:
        return []
    keys = [k for k in _BOUND_HEADS if any(k in p.get("bounds", {}) for p in plants)]
    design = next((p["design"] for p in plants if p.get("design")), "the design")
    head = ["plant", "loop check", "gain margin", "lower gain margin", "phase margin",
            "modulus margin", "disk margin", "delay margin", "tracking ISE (data)",
            *(_BOUND_HEADS[k] for k in keys)]  # fmt: skip
    lines = [
        "",
        f"## Margins of `{design}` on each plant",
        "",
        "| " + " | ".join(head) + " |",
        "|" + " --- |" * len(head),
    ]
    notes = []
    for p in plants:
        m = p["margins"]
        mine = next((d for d in p["designs"] if d.get("label") == design), None)
        chk = None if mine is None else mine.get("loop_check")
        if chk is None:
            verdict = "stable" if m["stable"] else "**UNSTABLE**"
        else:
            verdict = _verdict_md(chk)
            if chk.get("verdict_reasons") and chk.get("stable") is not True:
                notes.append(f"* {p['label']}: loop {chk.get('verdict')}: "
                             + "; ".join(chk["verdict_reasons"]))  # fmt: skip
        cells = [
            p["label"],
            verdict,
            _md_cell(m["gain_margin"], m["gain_margin_frequency"]),
            _md_cell(m["lower_gain_margin"], m["lower_gain_margin_frequency"]),
            _md_cell(m["phase_margin"], m["phase_margin_frequency"], "°"),
            _md_cell(m["modulus_margin"], m["modulus_margin_frequency"]),
            _md_cell(m["disk_margin"], m["disk_margin_frequency"]),
            _md_cell(m["delay_margin"], m["delay_margin_frequency"], " s"),
            _md_cell(p.get("tracking_ise"), spec=".3e"),
        ]
        for k in keys:
            b = p.get("bounds", {}).get(k)
            cells.append("–" if b is None else _md_cell(b["peak"], b["omega"], spec=".3f"))
        lines.append("| " + " | ".join(cells) + " |")
        if m.get("approximate"):
            notes.append(f"* {p['label']}: margins approximate: " + "; ".join(m["reasons"]))
    lines += [
        "",
        "* From each plant's data (the sampled-data loop L = K P_d⁻, P_d⁻ by the aliasing "
        "sum): gain margins are factors on the loop gain (∞: no crossing), the phase margin "
        "the smallest at a gain crossover, the modulus margin min |1 + L|, the disk margin "
        "balanced (skew 0), the delay margin the largest extra input delay that keeps the "
        "loop stable (s); each at the frequency where it is reached."
        + (
            " max abs W·X: the peak of a hard bound on the loop grid (met when ≤ 1)."
            if keys
            else ""
        ),
        *notes,
    ]
    return lines


def _verdict_md(chk: dict) -> str:
    """The Markdown word of a loop check entry (stable, UNSTABLE, undecided, marginal)."""
    if chk.get("stable") is True:
        word = "stable"
    elif chk.get("stable") is False:
        word = "**UNSTABLE**"
    else:
        word = chk.get("verdict") if chk.get("verdict") in ("undecided", "marginal") else (
            "undecided"
        )  # fmt: skip
    return word + (" (approximate)" if chk.get("approximate") else "")


def _md_comparison(
    assessments: Sequence[Assessment],
    targets: Sequence[Target],
    sections: Sequence[PlantSection],
) -> list[str]:
    """The comparison table, or one per plant when there are several."""
    if len(sections) <= 1:
        return markdown_table(assessments, targets)
    lines: list[str] = []
    for i, sec in enumerate(sections):
        lines += [f"### Plant {i + 1}: {sec.label}", "", *markdown_table(sec.assessments,
                  sec.targets), ""]  # fmt: skip
    return lines


def _md_head(title: str, doc: dict) -> list[str]:
    return [
        f"# {title}",
        "",
        f"Written by hlddc_opt {doc['versions'].get('hlddc_opt') or ''} on {doc['created']}. "
        "The same numbers, with more digits, are in `report.json`.",
        "",
        "## Inputs",
        "",
        *_md_inputs(doc["inputs"]),
        "",
        "## Comparison",
        "",
    ]


def _md_notes_mimo(has_ev: bool, targets: Sequence[Target]) -> list[str]:
    """The notes under the table of a p × p design."""
    notes = []
    if has_ev:
        notes.append(
            "ρ: spectral radius of the discrete closed loop (stable iff < 1). Each reference "
            "channel j is stepped in turn: ISE is ∑_ij ∫(y_ij − m_ij)² dt over the outputs i "
            "and steps j, intersample behaviour included; ISE rj the sum over the outputs for "
            "the step on reference j; interaction: the worst off-diagonal peak "
            "max |y_ij(t)|, i ≠ j; overshoot and settling time (2 % band): the worst diagonal "
            "channel; max abs u: largest |u_k| of any input."
        )
    else:
        notes.append(
            "No plant model was given: the step responses and the exact stability cannot be "
            "computed; the loop is checked from the data only."
        )
    notes += [
        f"{t.symbol}: relative interpolation error ‖K(z_i) − Ψ_i‖_F/‖Ψ_i‖_F (Frobenius "
        f"norms) on {t.title}."
        for t in targets
    ]
    notes.append(
        "Loop check (data): generalised Nyquist criterion, the winding of "
        "det(I + P_d⁻(e^{jωT}) K(e^{jωT})) around 0, with P_d⁻ computed from the plant data "
        "(aliasing sum); the margin, min σ_min(I + L), says how fragile the verdict is."
    )
    return [f"* {n}" for n in notes]


def _md_notes(has_ev: bool, targets: Sequence[Target]) -> list[str]:
    if has_ev:
        notes = [
            "ρ: spectral radius of the discrete closed loop (stable iff < 1); ISE: "
            "∫(y − y_M)² dt for a unit step, intersample behaviour included; settling "
            "time: 2 % band; max abs u: largest |u_k|."
        ]
    else:
        notes = [
            "No plant model was given: the step response and the exact stability "
            "cannot be computed; the loop is checked from the data only."
        ]
    for t in targets:
        notes.append(
            f"{t.symbol}: relative interpolation error |K(z_i) − Ψ_i|/|Ψ_i| on {t.title}."
        )
    notes.append(
        "Loop check (data): discrete Nyquist criterion on 1 + P_d⁻(e^{jωT}) K(e^{jωT}), with "
        "P_d⁻ computed from the plant data (aliasing sum), the plant's declared unstable "
        "poles and its integrators counted; the modulus margin min |1 + L| says how "
        "fragile the verdict is. *undecided*: the data cannot decide it (they do not cover "
        "the band, alias terms extrapolated, a controller pole the grid cannot resolve); "
        "*marginal*: a closed-loop pole within a documented distance of the unit circle. "
        "Neither is a certificate of stability."
    )
    return [f"* {n}" for n in notes]


def _md_design(entry: dict) -> list[str]:
    """The design and refinement lines of a controller (from its JSON entry)."""
    d = entry["design"]
    grid = d["grid"]
    lines = [
        f"* design: method `{d['method']}`, order {d['order']}, target on "
        f"{grid['points']} points in [{grid['band'][0]:.4g}, {grid['band'][1]:.4g}] rad/s, "
        f"aliasing terms {d['aliasing']['aliasing']}, reference sampling "
        f"`{d['options'].get('reference_sampling')}`; Loewner rank {d['loewner']['rank']} at "
        f"tol {d['loewner']['tol']:g}; {d['design_time']:.3g} s"
    ]
    ref = d["refinement"]
    if ref is not None:
        bits = ", ".join(
            f"{k} {_md_value(v)}" for k, v in ref.items() if k not in ("type", "guarantees")
        )
        lines.append(f"* refinement ({ref['type']}): {bits}")
        g = ref.get("guarantees")
        if isinstance(g, dict):
            lines.append("* guarantees:")
            lines += [f"    * {k}: {_md_value(v)}" for k, v in g.items()]
        elif g is not None:
            lines.append(f"* guarantees: {_md_value(g)}")
    return lines


def _md_state_space(k: dict) -> list[str]:
    """A MIMO controller's lines: its state space (the matrices are in report.json)."""
    poles = [complex(*p) if isinstance(p, list) else complex(p) for p in k.get("poles", [])]
    shape = "×".join(str(x) for x in k.get("shape", ("?", "?")))
    return [
        f"* K(z): state space x_(k+1) = A x_k + B e_k, u_k = C x_k + D e_k, {k.get('order')} "
        f"states, {shape} (the matrices are in `report.json`)",
        f"* poles: {_md_complex(poles)} (largest modulus {k.get('pole_radius', math.nan):.6g})",
    ]


def _md_controllers(assessments: Sequence[Assessment], entries: Sequence[dict]) -> list[str]:
    lines = ["", "## Controllers", ""]
    for a, entry in zip(assessments, entries, strict=True):
        if not entry["available"]:
            continue
        k = entry["controller"]
        if "num" not in k:
            lines += [f"### {entry['label']}", "", *_md_state_space(k)]
        else:
            poles = [complex(*p) for p in k["poles"]]  # strict JSON keeps them as [re, im]
            zeros = [complex(*z) for z in k["zeros"]]
            lines += [
                f"### {entry['label']}",
                "",
                f"* K(z) numerator: `{fmt_poly(k['num'])}`",
                f"* K(z) denominator: `{fmt_poly(k['den'])}`",
                f"* poles: {_md_complex(poles)} (largest modulus {k['pole_radius']:.6g})",
                f"* zeros: {_md_complex(zeros)}",
            ]
        if entry["design"] is not None:
            lines += _md_design(entry)
        if a.loop_reasons:
            lines.append(f"* loop check approximate: {'; '.join(a.loop_reasons)}")
        if a.loop is not None and a.loop.stable is not True and a.loop.verdict_reasons:
            lines.append(f"* loop check {a.loop.verdict}: {'; '.join(a.loop.verdict_reasons)}")
        lines += [f"* note: {n}" for n in a.notes]
        lines.append("")
    return lines


def _md_figures(figs: Mapping[str, str]) -> list[str]:
    if not figs:
        return []
    lines = ["## Figures", ""]
    for key, fname in figs.items():
        lines += [f"![{key.replace('_', ' ')}]({fname})", "", f"*{_caption(key)}*", ""]
    return lines


def _md_versions(doc: dict) -> list[str]:
    lines = ["## Versions", "", "| package | version |", "| --- | --- |"]
    lines += [f"| {k} | {v or '–'} |" for k, v in doc["versions"].items()]
    return [
        *lines,
        "",
        "Sampling convention: the sampler reads y(kT⁻), just before the hold switches; "
        "the discrete plant is P_d⁻(z) = P_d(z) − P∞(1 − z⁻¹).",
        "",
    ]


def _markdown(
    title: str,
    doc: dict,
    assessments: Sequence[Assessment],
    targets: Sequence[Target],
    sections: Sequence[PlantSection] = (),
) -> str:
    """``report.md`` from the strict-JSON document and the assessments."""
    groups = [s.assessments for s in sections] if len(sections) > 1 else [assessments]
    has_ev = any(a.evaluation is not None for g in groups for a in g)
    lines = _md_head(title, doc)
    lines += _md_comparison(assessments, targets, sections)
    mimo = "shape" in doc["reference_model"]
    shown = [t for s in sections for t in s.targets] if len(sections) > 1 else targets
    lines += ["", *(_md_notes_mimo if mimo else _md_notes)(has_ev, shown)]
    lines += _md_margins(doc)
    lines += _md_controllers(assessments, doc["designs"])
    lines += _md_figures(doc["figures"])
    lines += _md_versions(doc)
    return "\n".join(lines)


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
