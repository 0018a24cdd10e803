"""``report.md``: the report's document rendered as Markdown, one section at a time.

:func:`_markdown` writes the page from the strict-JSON document of
:mod:`hlddc_opt.report.document` and the assessments: the head and the inputs, the
comparison (one table per plant when there are several) and its notes, the margins on
each plant, the controllers (with their design and refinement), the figures with their
captions (:data:`CAPTIONS`) and the versions.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._format import readable
from ..analysis.assess import Assessment, Target
from .document import PlantSection
from .tables import fmt_poly, markdown_table

__all__ = ["CAPTIONS"]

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
