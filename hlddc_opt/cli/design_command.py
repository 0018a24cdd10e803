"""``hlddc design``: the design asked for, the Tustin baseline, the tables, the report.

The route of the options (:func:`_design_route`), the two candidates, what is printed
(the data, the design, the comparison and the margins on each plant) and what
``report.json`` records of the command.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._format import readable
from ..studies.catalogue import Route, build, route
from .errors import CLIError, exc_line
from .inputs import _BOUND_FLAGS, _Inputs, _inputs, _print_data, _reference, _weights
from .output import check_export, check_out, clear_out, print_export, print_files

if TYPE_CHECKING:
    import control as ct

    from ..analysis import Candidate
    from ..synthesis import DesignResult

__all__ = ["cmd_design"]


def _design_route(args: argparse.Namespace, weights: dict | None = None) -> Route:
    """The route asked for: method (None: design's default), target and options."""
    options: dict[str, Any] = {"target": args.target}
    if args.aliasing is not None:
        options["aliasing"] = args.aliasing
    if args.reference_sampling is not None:
        options["reference_sampling"] = args.reference_sampling
    method = args.method or ("loewner" if args.target == "note" else "default")
    if getattr(args, "denoise", None) is not None:
        options["denoise"] = {"auto": "auto", "on": True, "off": False}[args.denoise]
    refined: dict[str, Any] = {}
    if args.integrator is not None and not (method == "loewner" and args.integrator == "auto"):
        refined["integrator"] = {"auto": "auto", "on": True, "off": False}[args.integrator]
    for key, w in (weights or {}).items():
        refined[_BOUND_FLAGS[key][0]] = w
    for dest in ("modulus_margin", "delay_margin", "aggregate"):
        if getattr(args, dest, None) is not None:
            refined[dest] = getattr(args, dest)
    if method == "loewner" and refined:
        flags = ", ".join("--" + k.replace("_", "-") for k in refined)
        raise CLIError(
            f"{flags}: refinement options; they apply to refined designs (--method convex or "
            "nonlinear), the Loewner route keeps the integrators the data show."
        )
    options.update(refined)
    return Route(method, method, options)


def _label(res: DesignResult) -> str:
    """The design's row label: its target and method (``exact-convex``, ``note-loewner``)."""
    return ("exact-" if res.options["aliasing"] != 0 else "note-") + res.method


def _design_candidates(
    args: argparse.Namespace, inp: _Inputs, reference: ct.LTI, spec: Route
) -> tuple[DesignResult, list[Candidate]]:
    """The design asked for and the Tustin baseline (which may fail: then a row n/a)."""
    import numpy as np

    from ..analysis import Candidate
    from ..data import target_grid  # numerical modules: not for `--help`

    T, order = args.sampling_time, args.order
    if args.grid_points is not None and inp.several:
        raise CLIError(
            "--grid-points applies to one --data; with several, each keeps its own grid "
            "(the data below 0.95 π/T, at most 500)."
        )
    data = inp.design_data()
    grid = None if args.grid_points is None else target_grid(data, T, args.grid_points)
    try:
        res = build(spec, data, reference, T, order, grid=grid)
    except (ValueError, TypeError) as exc:
        raise CLIError(f"design failed: {exc_line(exc)}") from exc
    except NotImplementedError as exc:  # a method that does not handle MIMO data yet
        hint = " (MIMO data: --method loewner)" if inp.size > 1 else ""
        raise CLIError(f"design failed: {exc_line(exc)}{hint}") from exc
    label = "tustin (L-DDC)"
    try:
        k = build(route("tustin"), data, reference, T, order)
        if (k.noutputs, k.ninputs) != inp.data[0].shape:
            raise ValueError(
                f"the baseline is {k.noutputs}x{k.ninputs} for {inp.size}x{inp.size} data"
            )
        tustin = Candidate(label=label, controller=k, kind="baseline")
    except (ValueError, NotImplementedError, np.linalg.LinAlgError) as exc:
        tustin = Candidate(label=label, failure=f"n/a ({exc_line(exc)})", kind="baseline")
    return res, [tustin, Candidate.from_result(_label(res), res)]


def _print_design(
    args: argparse.Namespace,
    inp: _Inputs,
    res: DesignResult,
    reference: ct.LTI,
    weights: dict[str, Any],
) -> None:
    o = res.options
    _print_data(inp, args.sampling_time)
    if args.reference.strip().lower() == "auto":
        from ..report.tables import fmt_poly

        damping = 1.0 if args.damping is None else args.damping
        print(
            f"reference: auto, admissible for {inp.files[0]} (bandwidth {args.bandwidth:g} "
            f"rad/s, damping {damping:g}): M(s) = {fmt_poly(reference.num[0][0])}/"
            f"{fmt_poly(reference.den[0][0])}"
        )
    objective = o.get("objective") or (f"weight {o['weight']}" if "weight" in o else "")
    print(
        f"design: method {res.method}, order {res.order}, target on {res.target.nfreq} points "
        f"in [{res.target.omega[0]:.4g}, {res.target.omega[-1]:.4g}] rad/s, aliasing terms "
        f"{res.aliasing.aliasing}, reference sampling {o['reference_sampling']}"
        + (f", objective {objective}" if objective else "")
        + (
            f", {len(inp.data)} plants, aggregate {o.get('aggregate', 'worst')}"
            if inp.several and res.method != "loewner"
            else ""
        )
    )
    if inp.several:
        print(
            f"one controller for the {len(inp.data)} plants (targets, checks and margins per "
            f"plant below); the Tustin baseline is designed on {inp.files[0]}"
        )
    asked = [f"{k} {v}" for k, v in (("modulus margin", args.modulus_margin),
             ("delay margin", args.delay_margin)) if v is not None]  # fmt: skip
    asked += [f"{_BOUND_FLAGS[k][2]} <= 1" for k in weights]
    if asked:
        print("hard bounds on every plant: " + ", ".join(asked))
    if res.order != args.order:
        print(f"note: the data support order {res.order} only (asked for {args.order}).")
    for path, pr in zip(inp.files, res.plants, strict=True):
        if pr.denoise is not None and pr.denoise.applied:
            where = f" {path}" if inp.several else ""
            print(
                f"data{where}: noisy (relative residual {pr.denoise.noise_level:.2g}); the "
                f"design used their order-{pr.denoise.order} fit, the loop checks the data "
                "(--denoise off: the data as they are)"
            )


def _bound_peaks(margins: Any, weights: dict[str, Any]) -> dict[str, dict]:
    """``max |W·X|`` of each hard bound on the loop grid of `margins` (SISO)."""
    if not weights:
        return {}
    import numpy as np

    from ..refine.bounds import weight_values

    w = margins.omega
    pd, kr = margins.plant_response[0, 0], margins.controller_response[0, 0]
    sens = 1.0 / (1.0 + pd * kr)
    maps = {"S": sens, "KS": kr * sens, "T": pd * kr * sens}
    out = {}
    for key, weight in weights.items():
        flag = _BOUND_FLAGS[key][1]
        vals = np.abs(weight_values(weight, w, margins.sampling_time, flag) * maps[key])
        i = int(np.argmax(vals))
        out[key] = {"what": _BOUND_FLAGS[key][2], "peak": float(vals[i]), "omega": float(w[i])}
    return out


def _at(value: float, omega: float, spec: str = ".3g", unit: str = "") -> str:
    if value is None or math.isnan(value):
        return "-"
    if math.isinf(value):
        return "inf"
    text = f"{readable(value, spec)}{unit}"
    if omega is not None and not math.isnan(omega):
        text += f" @{readable(omega, '.3g')}"
    return text


def _margins_table(
    label: str, labels: list[str], plants: list, checks: list, bounds: list[dict]
) -> str:
    """The design's margins on each plant, as text (frequencies in rad/s after @)."""
    keys = [k for k in _BOUND_FLAGS if any(k in b for b in bounds)]
    lw = max([8, *(len(x) + 1 for x in labels)])
    cols = [("loop", 10), ("gain margin", 16), ("phase margin", 17), ("modulus", 14),
            ("delay margin", 17), ("ISE (data)", 10)]  # fmt: skip
    cols += [(_BOUND_FLAGS[k][2], 15) for k in keys]
    head = f"{'plant':<{lw}}" + "".join(f" {name:>{w}}" for name, w in cols)
    lines = [
        "",
        f"margins of {label} on each plant, from its data (@: at ω rad/s):",
        head,
        "-" * len(head),
    ]
    from ..report.tables import verdict_word

    for name, pr, chk, bd in zip(labels, plants, checks, bounds, strict=True):
        m = pr.margins
        word = verdict_word(chk.stable, chk.verdict) if chk is not None else (
            "yes" if m.stable else "NO"
        )  # fmt: skip
        tr = pr.tracking
        cells = [
            word + ("~" if chk is not None and chk.approximate else ""),
            _at(m.gain_margin, m.gain_margin_frequency),
            _at(m.phase_margin, m.phase_margin_frequency, ".3g", "°"),
            _at(m.modulus_margin, m.modulus_margin_frequency),
            _at(m.delay_margin, m.delay_margin_frequency, ".3g", " s"),
            "-" if tr is None else readable(tr.ise, ".3e"),
            *(_at(bd[k]["peak"], bd[k]["omega"], ".3f") if k in bd else "-" for k in keys),
        ]
        lines.append(f"{name:<{lw}}" + "".join(f" {c:>{w}}" for c, (_, w) in
                                               zip(cells, cols, strict=True)))  # fmt: skip
    lines.append(
        "gain margin: the upper one (a factor on the loop gain); modulus: min |1 + L|; "
        "ISE (data): the step-tracking ISE predicted from the data"
        + ("; |W X|: the hard bound's peak (met when <= 1)" if keys else "")
    )
    return "\n".join(lines)


def _design_inputs(
    args: argparse.Namespace, inp: _Inputs, reference: ct.LTI, res: DesignResult
) -> dict:
    """What ``report.json`` records of a design command."""
    from ..report import model_summary  # python-control: not for `--help`

    models = None if inp.plants is None else [model_summary(p) for p in inp.plants]
    return {
        **_inputs("design", args, inp, reference),
        "plant_model": (None if models is None else models[0]) if not inp.several else models,
        "sampling_time": args.sampling_time,
        "order": args.order,
        "method": res.method,
        "target": args.target,
        "integrator": args.integrator,
        "denoise": args.denoise,
        "aliasing": res.options["aliasing"],
        "reference_sampling": res.options["reference_sampling"],
        "grid_points": args.grid_points,
        "bandwidth": args.bandwidth,
        "damping": args.damping,
        "sensitivity_weight": args.sensitivity_weight,
        "control_weight": args.control_weight,
        "complementary_weight": args.complementary_weight,
        "modulus_margin": args.modulus_margin,
        "delay_margin": args.delay_margin,
        "aggregate": args.aggregate,
        "target_grid": {
            "points": int(res.target.nfreq),
            "band_rad_s": [float(res.target.omega[0]), float(res.target.omega[-1])],
        },
    }


def cmd_design(args: argparse.Namespace) -> int:
    """Run ``hlddc design``: the design asked for, the Tustin baseline, the tables, the report.

    With several ``--data`` files (one plant each), one controller for all of them: the
    comparison table and the design's margins on each plant, and the report per plant.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of the subcommand.

    Returns
    -------
    int
        The exit code (0).
    """
    # the analysis and the report load python-control and matplotlib: not for `--help`
    from ..analysis import Target, assess
    from ..report import PlantSection, comparison_table, write_report
    from .demo import AA_TARGET_TITLE, NOTE_TARGET_TITLE

    check_export(args)
    earlier = check_out(args)
    inp = _Inputs(args)
    reference = _reference(args, inp, args.sampling_time)
    weights = _weights(args, inp.size)
    spec = _design_route(args, weights)
    res, candidates = _design_candidates(args, inp, reference, spec)
    exact = res.options["aliasing"] != 0 or res.options["reference_sampling"] == "zoh"
    labels = inp.labels
    sections, checks, bounds = [], [], []
    _print_design(args, inp, res, reference, weights)
    for i, (d, pr) in enumerate(zip(inp.data, res.plants, strict=True)):
        suffix = f" ({labels[i]})" if inp.several else ""
        target = Target(
            "design" if not inp.several else f"design{i + 1}",
            (AA_TARGET_TITLE if exact else NOTE_TARGET_TITLE) + suffix,
            "e",
            pr.target if pr.target is not None else res.target,
            short="aliasing-aware target" if exact else "note's target",
        )
        assessments = assess(
            candidates,
            sampling_time=args.sampling_time,
            reference=reference,
            plant=inp.plant(i),
            data=d,
            targets=[target],
        )
        if inp.several:
            print(f"\nplant {i + 1}: {labels[i]}")
        print(comparison_table(assessments, [target], details=i == 0))
        bd = _bound_peaks(pr.margins, weights) if inp.size == 1 else {}
        checks.append(assessments[-1].loop)
        bounds.append(bd)
        tr = pr.tracking
        sections.append(
            PlantSection(
                label=labels[i],
                assessments=assessments,
                targets=[target],
                margins=pr.margins,
                design=_label(res),
                tracking_ise=None if tr is None else tr.ise,
                bounds=bd,
                data=d,
            )
        )
    print(_margins_table(_label(res), labels, list(res.plants), checks, bounds))
    if args.out:
        clear_out(args, earlier)
        names = ", ".join(Path(f).name for f in inp.files)
        files = write_report(
            args.out,
            sections[0].assessments,
            sampling_time=args.sampling_time,
            reference=reference,
            inputs=_design_inputs(args, inp, reference, res),
            targets=sections[0].targets,
            data=inp.data[0],
            title=f"hlddc design: {names}",
            plants=sections,
            weights=weights or None,
        )
        print_files(files)
    if args.export:
        from ..report.write import write_controller_files

        meta = {"command": "design", "data_file": args.data if inp.several else args.data[0],
                "reference_spec": args.reference}  # fmt: skip
        meta.update(sampling_time=args.sampling_time, order=res.order, method=res.method)
        files = write_controller_files(args.out, res.system, args.export, name=_label(res),
                                       metadata=meta)  # fmt: skip
        print_export(args, _label(res), files)
    return 0
