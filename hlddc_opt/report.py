"""Reports a person can read and trust: one JSON, one Markdown page and the figures.

The work is split in two steps so that the command line prints the same numbers
it writes:

1. :func:`assess` measures a list of :class:`Candidate` controllers (designs,
   baselines, the note's printed controllers): the exact sampled-data loop when
   a plant model is given (:func:`hlddc_opt.evaluate`), the data-based loop
   check otherwise and in addition (:func:`hlddc_opt.loop_check`), and the
   relative interpolation errors on each :class:`Target`;
2. :func:`write_report` writes ``report.json`` (strict JSON: no NaN/Infinity,
   ``null`` instead; complex numbers as ``[re, im]``), ``report.md`` (tables and
   the figures embedded by relative path) and the PNG figures of
   :mod:`hlddc_opt.plots`.

:func:`comparison_table` formats the assessments as the fixed-width table that
``hlddc demo`` and ``hlddc design`` print.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
import os
import platform
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import control as ct
import numpy as np
from numpy.typing import NDArray

from .analysis.sampled import Evaluation, evaluate
from .data import FrequencyData
from .ideal import ideal_continuous
from .loop import LoopCheck, loop_check, loop_plant

__all__ = [
    "Assessment",
    "Candidate",
    "ReportFiles",
    "Target",
    "assess",
    "comparison_table",
    "jsonable",
    "versions",
    "write_report",
]

#: Python distributions whose versions a report records.
VERSION_PACKAGES = (
    "hlddc_opt",
    "numpy",
    "scipy",
    "control",
    "cvxpy",
    "casadi",
    "clarabel",
    "matplotlib",
)

#: Attributes of a refinement result copied into the report, when present.
REFINEMENT_FIELDS = (
    "method",
    "solver",
    "status",
    "success",
    "iterations",
    "initial_objective",
    "final_objective",
    "objective",
    "solve_time",
    "message",
    "guarantees",
)


# ===================================================================== inputs
@dataclass(frozen=True, eq=False)
class Candidate:
    """A controller to assess, or a design that could not be made.

    Attributes
    ----------
    label : str
        Name in tables and legends.
    controller : control.LTI or None
        Discrete SISO controller (dt = T); ``None`` when `failure` is set.
    result : DesignResult or None
        The design that produced it, when there is one (diagnostics).
    failure : str or None
        Why there is no controller (``"n/a: ..."``).
    kind : str
        ``"design"``, ``"baseline"`` or ``"note"`` (printed in the note).
    """

    label: str
    controller: ct.LTI | None = field(default=None, repr=False)
    result: Any = field(default=None, repr=False)
    failure: str | None = None
    kind: str = "design"

    @classmethod
    def from_result(cls, label: str, result: Any, *, kind: str = "design") -> Candidate:
        """Candidate from a :class:`~hlddc_opt.DesignResult`."""
        return cls(label=label, controller=result.controller, result=result, kind=kind)

    @property
    def available(self) -> bool:
        """True when there is a controller."""
        return self.controller is not None


@dataclass(frozen=True, eq=False)
class Target:
    """Discrete target data the interpolation errors are measured on.

    Attributes
    ----------
    key : str
        Identifier in JSON (``"note"``, ``"aliasing_aware"`` ...).
    title : str
        Description for a person.
    symbol : str
        Column symbol in tables (``"e"``, ``"e*"``).
    data : FrequencyData
        ``K_d*(e^{jω_iT})`` (``DesignResult.target``).
    short : str
        Short name for legends (default: `key`).
    """

    key: str
    title: str
    symbol: str
    data: FrequencyData = field(repr=False)
    short: str = ""


@dataclass(frozen=True, eq=False)
class Assessment:
    """What is known about one candidate.

    Attributes
    ----------
    candidate : Candidate
    evaluation : Evaluation or None
        Exact hybrid loop (only with a plant model).
    loop : LoopCheck or None
        Data-based loop check (only with plant data).
    loop_reasons : list of str
        Why the data-based check is approximate (the check's own reasons and
        those of the discrete plant computed for it).
    errors : dict of str to ndarray
        Relative interpolation error per frequency, by target key.
    notes : list of str
        Problems met while assessing (a failed simulation, ...).
    """

    candidate: Candidate
    evaluation: Evaluation | None = field(default=None, repr=False)
    loop: LoopCheck | None = field(default=None, repr=False)
    loop_reasons: list = field(default_factory=list)
    errors: dict = field(default_factory=dict, repr=False)
    notes: list = field(default_factory=list)

    @property
    def label(self) -> str:
        """The candidate's label."""
        return self.candidate.label


@dataclass(frozen=True)
class ReportFiles:
    """Paths written by :func:`write_report`."""

    directory: Path
    json: Path
    markdown: Path
    figures: dict


# ================================================================ assessment
def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def assess(
    candidates: Sequence[Candidate],
    *,
    sampling_time: float,
    reference: ct.LTI,
    plant: ct.LTI | None = None,
    data: FrequencyData | None = None,
    targets: Sequence[Target] = (),
    t_final: float | None = None,
    loop_points: int = 2000,
) -> list[Assessment]:
    """Measure every candidate: exact loop, data-based loop check, interpolation errors.

    Parameters
    ----------
    candidates : sequence of Candidate
    sampling_time : float
        Sampling period T (s); every controller has dt = T.
    reference : control.LTI
        Continuous reference model M.
    plant : control.LTI, optional
        Continuous plant model; with it each loop is simulated exactly.
    data : FrequencyData, optional
        Continuous plant data (SISO); with them each loop is checked by the
        discrete Nyquist criterion, the discrete plant being computed once.
    targets : sequence of Target
        Target data for the interpolation errors.
    t_final : float, optional
        Horizon of the step responses (s).
    loop_points : int, optional
        Grid size of the data-based loop check over ``(0, π/T)``.

    Returns
    -------
    list of Assessment
        In the order of `candidates`.
    """
    pd, pd_reasons, pd_error = None, [], None
    if data is not None and any(c.available for c in candidates):
        try:
            pd, pd_reasons = loop_plant(data, sampling_time, n=loop_points)
        except (ValueError, np.linalg.LinAlgError) as exc:
            pd_error = f"data-based loop check not possible: {_one_line(exc)}"
    out = []
    for cand in candidates:
        if not cand.available:
            out.append(Assessment(candidate=cand))
            continue
        k = cand.controller
        notes: list[str] = []
        ev = None
        if plant is not None:
            try:
                ev = evaluate(plant, reference, k, t_final)
            except (ValueError, np.linalg.LinAlgError, ArithmeticError) as exc:
                notes.append(f"simulation failed: {_one_line(exc)}")
        chk, reasons = None, []
        if pd is not None:
            try:
                chk = loop_check(data, k, plant_discrete=pd)
                reasons = list(pd_reasons) + [r for r in chk.reasons if r not in pd_reasons]
            except (ValueError, np.linalg.LinAlgError) as exc:
                notes.append(f"loop check failed: {_one_line(exc)}")
        elif pd_error:
            notes.append(pd_error)
        errors = {}
        for tgt in targets:
            try:
                errors[tgt.key] = np.asarray(tgt.data.relative_error(k), dtype=float)
            except ValueError as exc:
                notes.append(f"error on {tgt.key} not computed: {_one_line(exc)}")
        out.append(
            Assessment(
                candidate=cand,
                evaluation=ev,
                loop=chk,
                loop_reasons=reasons,
                errors=errors,
                notes=notes,
            )
        )
    return out


# ===================================================================== table
def _f(x: Any, spec: str, width: int) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return f"{'-':>{width}}"
    if isinstance(x, float) and math.isinf(x):
        return f"{'inf':>{width}}"
    return f"{x:{width}{spec}}"


def _loop_word(a: Assessment) -> str:
    if a.loop is None:
        return "-"
    word = "yes" if a.loop.stable else "NO"
    return word + ("~" if a.loop_reasons or a.loop.approximate else "")


def comparison_table(assessments: Sequence[Assessment], targets: Sequence[Target] = ()) -> str:
    """The assessments as a fixed-width text table, then the controllers.

    Parameters
    ----------
    assessments : sequence of Assessment
        From :func:`assess`.
    targets : sequence of Target, optional
        One pair of error columns (largest, median) per target.

    Returns
    -------
    str
        Columns: exact-loop stability, spectral radius, ISE, overshoot (%),
        settling time (s) and ``max |u_k|`` (with a plant model; ``-``
        otherwise), the relative interpolation errors on each target, and the
        data-based loop check (``~``: approximate); then each controller's
        coefficients and a legend of the symbols.
    """
    head = (
        f"{'design':<18} {'stable':>6} {'rho':>7} {'ISE':>9} {'OS %':>6} {'t_s':>6} {'u_max':>7}"
    )
    for tgt in targets:
        head += f" {'max ' + tgt.symbol:>8} {'med ' + tgt.symbol:>8}"
    head += f" {'loop':>5}"
    lines = [head, "-" * len(head)]
    for a in assessments:
        c = a.candidate
        if not c.available:
            lines.append(f"{c.label:<18} {c.failure or 'n/a'}"[: len(head) + 40])
            continue
        m = a.evaluation.metrics() if a.evaluation is not None else {}
        row = (
            f"{c.label:<18} {str(m['stable']) if m else '-':>6} "
            f"{_f(m.get('spectral_radius'), '.4f', 7)} {_f(m.get('ise'), '.3e', 9)} "
            f"{_f(m.get('overshoot'), '.2f', 6)} {_f(m.get('settling_time'), '.2f', 6)} "
            f"{_f(m.get('u_max'), '.3f', 7)}"
        )
        for tgt in targets:
            e = a.errors.get(tgt.key)
            mx = None if e is None else float(np.max(e))
            md = None if e is None else float(np.median(e))
            row += f" {_f(mx, '.3f', 8)} {_f(md, '.4f', 8)}"
        row += f" {_loop_word(a):>5}"
        lines.append(row)
    lines.append("")
    for a in assessments:
        if not a.candidate.available:
            continue
        num, den = _num_den(a.candidate.controller)
        lines.append(f"{a.label:<18} num {_fmt_poly(num)}")
        lines.append(f"{'':<18} den {_fmt_poly(den)}")
    lines.append("")
    for tgt in targets:
        lines.append(f"{tgt.symbol}: relative interpolation error on {tgt.title}")
    lines.append(
        "loop: data-based discrete Nyquist check (no plant model used); ~ approximate, "
        "see the report"
    )
    if not any(a.evaluation is not None for a in assessments):
        lines.append("stable..u_max: need a plant model (--plant-model)")
    return "\n".join(lines)


def _fmt_poly(c: Sequence[float]) -> str:
    return "[" + ", ".join(f"{x:.5g}" for x in np.atleast_1d(c)) + "]"


def _num_den(k: ct.LTI) -> tuple[NDArray, NDArray]:
    tf = k if isinstance(k, ct.TransferFunction) else ct.tf(k)
    return (
        np.atleast_1d(np.asarray(tf.num[0][0], dtype=float)),
        np.atleast_1d(np.asarray(tf.den[0][0], dtype=float)),
    )


# ====================================================================== JSON
def jsonable(x: Any, _depth: int = 0) -> Any:
    """Strict-JSON version of `x`: NaN/inf → None, complex → [re, im], arrays → lists.

    Dataclasses and ``SimpleNamespace`` objects become dicts of their fields
    (models and frequency data inside them are left out), SISO python-control models
    ``{"num", "den", "dt"}``; anything else unknown becomes its ``str``.
    """
    if _depth > 40:
        return str(x)
    d = _depth + 1
    if x is None or isinstance(x, bool | str):
        return x
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, complex | np.complexfloating):
        return [jsonable(float(x.real)), jsonable(float(x.imag))]
    if isinstance(x, np.ndarray):
        return [jsonable(v, d) for v in x.tolist()]
    if isinstance(x, Path):
        return str(x)
    if isinstance(x, Mapping):
        return {str(k): jsonable(v, d) for k, v in x.items()}
    if isinstance(x, list | tuple | set | frozenset):
        return [jsonable(v, d) for v in x]
    if isinstance(x, ct.TransferFunction | ct.StateSpace):
        if x.ninputs == 1 and x.noutputs == 1:
            num, den = _num_den(x)
            return {"num": jsonable(num), "den": jsonable(den), "dt": jsonable(x.dt)}
        return str(x)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        items = {f.name: getattr(x, f.name) for f in dataclasses.fields(x)}
    elif isinstance(x, SimpleNamespace):
        items = vars(x)
    else:
        return str(x)
    return {
        k: jsonable(v, d)
        for k, v in items.items()
        if not k.startswith("_") and not isinstance(v, ct.LTI | FrequencyData)
    }


def versions() -> dict[str, str | None]:
    """Versions of Python, the platform and the packages of :data:`VERSION_PACKAGES`.

    Returns
    -------
    dict of str to str or None
        ``None`` for a package that is not installed. Read from the installed
        distributions' metadata: nothing is imported.
    """
    out: dict[str, str | None] = {
        "python": platform.python_version(),
        "platform": platform.platform(),
    }
    for name in VERSION_PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def _controller_entry(k: ct.LTI) -> dict:
    num, den = _num_den(k)
    poles = np.atleast_1d(ct.poles(k))
    zeros = np.atleast_1d(ct.zeros(k))
    return {
        "num": num,
        "den": den,
        "dt": float(k.dt),
        "order": int(den.size - 1),
        "poles": poles,
        "zeros": zeros,
        "pole_radius": float(np.max(np.abs(poles))) if poles.size else 0.0,
    }


def _loop_entry(a: Assessment) -> dict | None:
    if a.loop is None:
        return None
    chk = a.loop
    return {
        "stable": chk.stable,
        "winding": chk.winding,
        "unstable_controller_poles": chk.unstable_controller_poles,
        "circle_poles": chk.circle_poles,
        "modulus_margin": chk.modulus_margin,
        "approximate": bool(chk.approximate or a.loop_reasons),
        "reasons": a.loop_reasons,
        "grid_points": int(chk.omega.size) if chk.omega is not None else None,
    }


def _refinement_entry(ref: Any) -> dict | None:
    if ref is None:
        return None
    out = {"type": type(ref).__name__}
    missing = object()
    for name in REFINEMENT_FIELDS:
        try:
            value = getattr(ref, name, missing)
        except Exception as exc:  # a property of foreign code: record, do not fail
            value = f"unavailable ({_one_line(exc)})"
        if value is not missing:
            out[name] = value
    return out


def _design_entry(res: Any) -> dict:
    fit = res.loewner.fit
    proj = res.loewner.projection
    red = res.loewner.reduction
    return {
        "method": res.method,
        "order": res.order,
        "sampling_time": res.sampling_time,
        "design_time": res.design_time,
        "options": res.options,
        "data_usage": res.data_usage,
        "grid": {
            "points": int(res.target.nfreq),
            "band": [float(res.target.omega[0]), float(res.target.omega[-1])],
        },
        "interpolation_error": {"max": res.max_error, "median": res.median_error},
        "aliasing": res.aliasing.summary(),
        "loewner": {
            "rank": fit.rank,
            "mcmillan_degree": fit.mcmillan_degree,
            "order": fit.order,
            "descriptor_order": fit.descriptor_order,
            "feedthrough_rank": fit.feedthrough_rank,
            "tol": fit.tol,
            "e_condition": fit.e_condition,
            "singular_values": np.asarray(fit.singular_values),
        },
        "stable_projection": {
            "stable_poles": proj.stable_poles,
            "marginal_poles": proj.marginal_poles,
            "unstable_poles": proj.unstable_poles,
            "max_error": proj.max_error,
            "median_error": proj.median_error,
        },
        "reduction": None if red is None else {"order": red.order, "error_bound": red.error_bound},
        "initial_controller": res.initial,
        "refinement": _refinement_entry(res.refinement),
    }


def _entry(a: Assessment, targets: Sequence[Target]) -> dict:
    c = a.candidate
    out: dict[str, Any] = {
        "label": c.label,
        "kind": c.kind,
        "available": c.available,
        "failure": c.failure,
    }
    if not c.available:
        return out
    out["controller"] = _controller_entry(c.controller)
    out["metrics"] = a.evaluation.metrics() if a.evaluation is not None else None
    if a.evaluation is not None:
        out["metrics"]["final_value"] = a.evaluation.final_value
        out["metrics"]["t_final"] = a.evaluation.t_final
    out["interpolation_error"] = {
        t.key: {
            "max": float(np.max(a.errors[t.key])),
            "median": float(np.median(a.errors[t.key])),
            "target": t.title,
        }
        for t in targets
        if t.key in a.errors
    }
    out["loop_check"] = _loop_entry(a)
    out["notes"] = a.notes
    out["design"] = _design_entry(c.result) if c.result is not None else None
    return out


# =================================================================== figures
def _figures(
    out: Path,
    assessments: Sequence[Assessment],
    *,
    sampling_time: float,
    targets: Sequence[Target],
    ideal: FrequencyData | None,
    name: str,
) -> tuple[dict[str, str], list[str]]:
    from . import plots

    name = name.replace("$", r"\$")  # a file name is not mathtext
    avail = [a for a in assessments if a.candidate.available]
    colors = plots.design_colors([a.label for a in assessments])
    figs: dict[str, str] = {}
    problems: list[str] = []

    def draw(key: str, filename: str, fn: Callable[[Path], object]) -> None:
        try:
            fn(out / filename)
            figs[key] = filename
        except (ValueError, np.linalg.LinAlgError, OverflowError) as exc:
            problems.append(f"figure {filename} not drawn: {_one_line(exc)}")

    evs = [(a.label, a.evaluation) for a in avail if a.evaluation is not None]
    if evs:
        draw(
            "step_response",
            "step_response.png",
            lambda p: plots.plot_step_responses(
                evs, p, colors=colors, title=f"{name}: step responses (T = {sampling_time:g} s)"
            ),
        )
    draw(
        "frequency_response",
        "frequency_response.png",
        lambda p: plots.plot_frequency_responses(
            p,
            sampling_time=sampling_time,
            controllers=[(a.label, a.candidate.controller) for a in avail],
            ideal=ideal,
            targets=[(f"target Ψ·R, {t.short or t.key}", t.data) for t in targets],
            colors=colors,
            title=f"{name}: frequency responses (T = {sampling_time:g} s)",
        ),
    )
    fits: list[tuple[list[str], Any, int]] = []
    for a in avail:
        res = a.candidate.result
        if res is None:
            continue
        sv = np.asarray(res.loewner.fit.singular_values)
        for group in fits:
            other = np.asarray(group[1].singular_values)
            if other.shape == sv.shape and np.allclose(other, sv, rtol=1e-9, atol=0):
                group[0].append(a.label)
                break
        else:
            fits.append(([a.label], res.loewner.fit, res.order))
    if fits:
        draw(
            "singular_values",
            "singular_values.png",
            lambda p: plots.plot_singular_values(
                [(" / ".join(labs), fit, order) for labs, fit, order in fits],
                p,
                colors={" / ".join(labs): colors[labs[0]] for labs, _, _ in fits},
                title=f"{name}: Loewner singular values (normalised)",
            ),
        )
    panels = []
    for t in targets:
        curves = [(a.label, t.data.omega, a.errors[t.key]) for a in avail if t.key in a.errors]
        if curves:
            panels.append((f"on {t.title} ({t.symbol})", curves))
    if panels:
        draw(
            "interpolation_error",
            "interpolation_error.png",
            lambda p: plots.plot_interpolation_errors(
                panels,
                p,
                sampling_time=sampling_time,
                colors=colors,
                title=f"{name}: relative interpolation error " + r"$|K(z_i)-\Psi_i|/|\Psi_i|$",
            ),
        )
    return figs, problems


# ================================================================== markdown
def _md_num(x: Any, spec: str = ".4g") -> str:
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "**NO**"
    if isinstance(x, float) and not math.isfinite(x):
        return "∞" if x > 0 else ("–" if math.isnan(x) else "−∞")
    if isinstance(x, int | float):
        return f"{x:{spec}}"
    return str(x)


def _md_complex(values: Sequence[complex]) -> str:
    parts = []
    for v in np.atleast_1d(values):
        v = complex(v)
        if abs(v.imag) < 1e-12 * max(1.0, abs(v)):
            parts.append(f"{v.real:.5g}")
        else:
            parts.append(f"{v.real:.5g}{v.imag:+.5g}j")
    return ", ".join(parts) if parts else "–"


def _md_inputs(inputs: Mapping[str, Any]) -> list[str]:
    lines = ["| input | value |", "| --- | --- |"]
    for k, v in inputs.items():
        if isinstance(v, Mapping):
            v = ", ".join(f"{kk}={_md_value(vv)}" for kk, vv in v.items())
        else:
            v = _md_value(v)
        lines.append(f"| {k} | {v} |")
    return lines


def _md_value(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_md_value(x) for x in v) + "]"
    return "–" if v is None else str(v).replace("|", "\\|")


def _markdown(
    title: str,
    doc: dict,
    assessments: Sequence[Assessment],
    targets: Sequence[Target],
    figures: dict[str, str],
) -> str:
    lines = [f"# {title}", ""]
    lines += [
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
    has_ev = any(a.evaluation is not None for a in assessments)
    head = ["design"]
    if has_ev:
        head += ["stable", "ρ", "ISE", "overshoot %", "settling s", "max abs u"]
    for t in targets:
        head += [f"max {t.symbol}", f"median {t.symbol}"]
    head += ["loop check (data)", "modulus margin"]
    lines += ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for a in assessments:
        c = a.candidate
        if not c.available:
            rest = ["–"] * (len(head) - 2)
            lines.append("| " + " | ".join([c.label, c.failure or "n/a", *rest]) + " |")
            continue
        row = [c.label]
        if has_ev:
            m = a.evaluation.metrics() if a.evaluation is not None else {}
            row += [
                _md_num(m.get("stable")),
                _md_num(m.get("spectral_radius"), ".4f"),
                _md_num(m.get("ise"), ".3e"),
                _md_num(m.get("overshoot"), ".2f"),
                _md_num(m.get("settling_time"), ".2f"),
                _md_num(m.get("u_max"), ".3f"),
            ]
        for t in targets:
            e = a.errors.get(t.key)
            row += [
                _md_num(None if e is None else float(np.max(e)), ".3g"),
                _md_num(None if e is None else float(np.median(e)), ".3g"),
            ]
        if a.loop is None:
            row += ["–", "–"]
        else:
            word = "stable" if a.loop.stable else "**UNSTABLE**"
            if a.loop.approximate or a.loop_reasons:
                word += " (approximate)"
            row += [word, _md_num(a.loop.modulus_margin, ".3f")]
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    notes = []
    if has_ev:
        notes.append(
            "ρ: spectral radius of the discrete closed loop (stable iff < 1); ISE: "
            "∫(y − y_M)² dt for a unit step, intersample behaviour included; settling "
            "time: 2 % band; max abs u: largest |u_k|."
        )
    else:
        notes.append(
            "No plant model was given: the step response and the exact stability "
            "cannot be computed; the loop is checked from the data only."
        )
    for t in targets:
        notes.append(
            f"{t.symbol}: relative interpolation error |K(z_i) − Ψ_i|/|Ψ_i| on {t.title}."
        )
    notes.append(
        "Loop check (data): discrete Nyquist criterion on 1 + P_d⁻(e^{jωT}) K(e^{jωT}), with "
        "P_d⁻ computed from the plant data (aliasing sum); the modulus margin "
        "min |1 + L| says how fragile the verdict is. It assumes a stable plant."
    )
    lines += [f"* {n}" for n in notes]
    lines += ["", "## Controllers", ""]
    for a in assessments:
        c = a.candidate
        if not c.available:
            continue
        e = _controller_entry(c.controller)
        lines += [
            f"### {c.label}",
            "",
            f"* K(z) numerator: `{_fmt_poly(e['num'])}`",
            f"* K(z) denominator: `{_fmt_poly(e['den'])}`",
            f"* poles: {_md_complex(e['poles'])} (largest modulus {e['pole_radius']:.6g})",
            f"* zeros: {_md_complex(e['zeros'])}",
        ]
        res = c.result
        if res is not None:
            fit = res.loewner.fit
            lines.append(
                f"* design: method `{res.method}`, order {res.order}, target on "
                f"{res.target.nfreq} points in [{res.target.omega[0]:.4g}, "
                f"{res.target.omega[-1]:.4g}] rad/s, aliasing terms {res.aliasing.aliasing}, "
                f"reference sampling `{res.options.get('reference_sampling')}`; Loewner rank "
                f"{fit.rank} at tol {fit.tol:g}; {res.design_time:.3g} s"
            )
            ref = _refinement_entry(res.refinement)
            if ref is not None:
                bits = ", ".join(
                    f"{k} {_md_value(v)}"
                    for k, v in ref.items()
                    if k not in ("type", "guarantees")
                )
                lines.append(f"* refinement ({ref['type']}): {bits}")
                g = jsonable(ref.get("guarantees"))
                if isinstance(g, dict):
                    lines.append("* guarantees:")
                    lines += [f"    * {k}: {_md_value(v)}" for k, v in g.items()]
                elif g is not None:
                    lines.append(f"* guarantees: {_md_value(g)}")
        if a.loop_reasons:
            lines.append(f"* loop check approximate: {'; '.join(a.loop_reasons)}")
        for n in a.notes:
            lines.append(f"* note: {n}")
        lines.append("")
    if figures:
        lines += ["## Figures", ""]
        captions = {
            "step_response": "Step responses: reference, continuous outputs (sample instants "
            "marked) and held control signals.",
            "frequency_response": "Frequency responses of the ideal continuous controller "
            "K\\* and of the discrete controllers completed with the response of the ideal holder "
            "R(jω) = (1 − e^{−jωT})/(jωT); Nyquist frequency dashed.",
            "singular_values": "Normalised singular values of the Loewner pencil [𝕃 σ𝕃], the "
            "tolerance and the controller order.",
            "interpolation_error": "Relative interpolation error on the target data.",
        }
        for key, fname in figures.items():
            lines += [f"![{key.replace('_', ' ')}]({fname})", "", f"*{captions.get(key, '')}*", ""]
    lines += ["## Versions", "", "| package | version |", "| --- | --- |"]
    lines += [f"| {k} | {v or '–'} |" for k, v in doc["versions"].items()]
    lines += [
        "",
        "Sampling convention: the sampler reads y(kT⁻), just before the hold switches; "
        "the discrete plant is P_d⁻(z) = P_d(z) − P∞(1 − z⁻¹).",
        "",
    ]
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
) -> ReportFiles:
    """Write ``report.json``, ``report.md`` and the PNG figures into `out_dir`.

    Parameters
    ----------
    out_dir : str or path-like
        Directory, created if needed.
    assessments : sequence of Assessment
        From :func:`assess`.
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
        try:
            ideal = ideal_continuous(data, reference)
        except (ValueError, np.linalg.LinAlgError) as exc:
            problems.append(f"K*(jω) not computed: {_one_line(exc)}")
    figs, fig_problems = _figures(
        out,
        assessments,
        sampling_time=sampling_time,
        targets=targets,
        ideal=ideal,
        name=title,
    )
    problems += fig_problems
    num, den = _num_den(reference)
    doc = {
        "report": "hlddc_opt",
        "title": title,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "inputs": dict(inputs),
        "reference_model": {"num": num, "den": den},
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
        "figures": figs,
        "problems": problems,
        "versions": versions(),
        "conventions": {
            "sampler": "y_k = y(kT-), just before the hold switches",
            "discrete_plant": "P_d-(z) = P_d(z) - P_inf (1 - z^-1)",
            "holder": "R(s) = (1 - exp(-sT))/(sT)",
            "interpolation_error": "|K(z_i) - Psi_i| / |Psi_i|",
            "complex_numbers": "[re, im]",
        },
    }
    if extra:
        doc["extra"] = dict(extra)
    clean = jsonable(doc)
    json_path = out / "report.json"
    json_path.write_text(json.dumps(clean, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    md_path = out / "report.md"
    md_path.write_text(_markdown(title, clean, assessments, targets, figs), encoding="utf-8")
    return ReportFiles(
        directory=out,
        json=json_path,
        markdown=md_path,
        figures={k: out / v for k, v in figs.items()},
    )
