"""The commands of ``hlddc``: what each subcommand does once its arguments are parsed.

:mod:`hlddc_opt.cli` builds the parser and runs :func:`hlddc_opt.cli.main`; the
commands here read the inputs, design, assess, print and write. The numerical modules
load python-control, the solvers and matplotlib, so each command imports them when it
runs and ``hlddc --help`` stays fast.
"""

from __future__ import annotations

import argparse
import contextlib
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._format import readable
from ..studies.catalogue import SWEEP, Route, build, route

if TYPE_CHECKING:
    import control as ct

    from ..analysis import Candidate
    from ..data import FrequencyData
    from ..synthesis import DesignResult

__all__ = [
    "EXPORT_KINDS",
    "INPUT_ERRORS",
    "RUN_ERRORS",
    "CLIError",
    "cmd_demo",
    "cmd_design",
    "cmd_estimate",
    "cmd_samples",
    "cmd_sweep",
]

#: Exceptions that mean "the input is not acceptable" (exit code 2, one line).
INPUT_ERRORS = (ValueError, TypeError, NotImplementedError, ImportError, KeyError)
#: Exceptions of a computation that failed (exit code 2, one line: "computation failed").
RUN_ERRORS = (RuntimeError, ArithmeticError)
#: What ``--export`` accepts (the files of ``report.write.CONTROLLER_FILES``).
EXPORT_KINDS = ("c", "sos", "json")


class CLIError(Exception):
    """An error for the user: one line on stderr and exit code `code`."""

    def __init__(self, message: str, code: int = 2) -> None:
        super().__init__(message)
        self.code = code


def one_line(text: str) -> str:
    return " ".join(str(text).split())


def exc_line(exc: BaseException) -> str:
    return one_line(str(exc)) or type(exc).__name__


def _print_files(files: Any) -> None:
    names = [files.json.name, files.markdown.name, *(p.name for p in files.figures.values())]
    print(f"\nreport written to {files.directory}: {', '.join(names)}")


def _check_export(args: argparse.Namespace) -> None:
    """``--export`` writes beside the report: it needs ``--out`` (checked before any work)."""
    if args.export and not args.out:
        raise CLIError(
            "--export needs --out DIR: the controller files are written beside the report."
        )


def _print_export(args: argparse.Namespace, label: str, files: dict, why: str = "") -> None:
    names = ", ".join(p.name for p in files.values())
    print(f"controller {label!r}{why} exported to {Path(args.out)}: {names}")


# ====================================================================== demo
def cmd_demo(args: argparse.Namespace) -> int:
    """Run ``hlddc demo``: every design of the note's example, the table, the report.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of the subcommand.

    Returns
    -------
    int
        The exit code (0).
    """
    # the demo loads python-control, the solvers and matplotlib: not for `--help`
    from ..report import comparison_table
    from .demo import DEMO_ORDERS, EXAMPLES, export_best_design, run_demo, write_demo_report

    _check_export(args)
    earlier = _check_out(args)
    ex = EXAMPLES[args.example]()
    print(f"{ex.description}; T = {ex.sampling_time} s; order {DEMO_ORDERS[args.example]}")
    run = run_demo(args.example)
    print(comparison_table(run.assessments, run.targets))
    if args.out:
        _clear_out(args, earlier)
        _print_files(write_demo_report(run, args.out))
    if args.export:
        label, files = export_best_design(run, args.out, args.export)
        _print_export(args, label, files, " (the lowest ISE of the stable designs)")
    return 0


# ==================================================================== design
def _check_out(args: argparse.Namespace) -> list[Path]:
    """``--out DIR``: the earlier output it holds (the files hlddc writes there), refused
    unless ``--force``; checked before any work. Returns what ``--force`` will remove."""
    if not getattr(args, "out", None):
        return []
    from ..report.write import owned_files  # matplotlib: not for `--help`

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise CLIError(f"cannot write the output: --out {args.out} is a file, not a directory.")
    earlier = owned_files(out)
    if earlier and not getattr(args, "force", False):
        raise CLIError(
            f"--out {args.out} holds an earlier output ({_names(earlier)}): give another "
            "directory, or --force to replace it (hlddc then removes its own files there)."
        )
    return earlier


def _names(files: list[Path], most: int = 6) -> str:
    names = [f.name for f in files]
    return ", ".join(names[:most]) + (
        f" and {len(names) - most} more" if len(names) > most else ""
    )


def _clear_out(args: argparse.Namespace, earlier: list[Path]) -> None:
    """Remove the earlier output of ``--out`` (``--force``), just before writing."""
    for f in earlier:
        f.unlink(missing_ok=True)
    if earlier:
        print(f"--force: removed the earlier output in {Path(args.out)}: {_names(earlier)}")


def _per_data(values: list | None, n: int, flag: str) -> list:
    """An option given once for every ``--data``, or once per ``--data`` (in order)."""
    if values is None:
        return [None] * n
    if len(values) == 1:
        return list(values) * n
    if len(values) != n:
        raise CLIError(
            f"{flag} is given {len(values)} times for {n} --data files: give it once (for "
            "every file) or once per --data, in the same order."
        )
    return list(values)


class _Inputs:
    """The data sets of the command (with ``--std`` and ``--unstable-poles`` applied),
    their files, where their std comes from, and the plant models."""

    def __init__(self, args: argparse.Namespace) -> None:
        # python-control is loaded by the parsers: imported when a command runs
        from ..data import FrequencyData
        from ..io import read_frequency_data
        from ..samples import resolve
        from ..specs import parse_plant

        self.files = list(args.data)
        n = len(self.files)
        stds = _per_data(getattr(args, "std", None), n, "--std")
        poles = _per_data(getattr(args, "unstable_poles", None), n, "--unstable-poles")
        self.data: list[FrequencyData] = []
        self.std_source: list[str | None] = []
        for path, std, up in zip(self.files, stds, poles, strict=True):
            d = read_frequency_data(resolve(path), units=args.units)  # or sample:NAME
            source = "file" if d.std is not None else None
            if std is not None or up is not None:
                d = FrequencyData(
                    d.omega,
                    d.response,
                    d.sampling_time,
                    std=d.std if std is None else std,
                    unstable_poles=d.unstable_poles if up is None else up,
                )
                source = f"--std {std:g}" if std is not None else source
            self.data.append(d)
            self.std_source.append(source)
        shapes = {d.shape for d in self.data}
        if len(shapes) > 1:
            listing = ", ".join(f"{f}: {d.shape[0]}x{d.shape[1]}" for f, d in self.items())
            raise CLIError(f"the --data files are plants of different shapes ({listing}).")
        p, m = self.data[0].shape
        if p != m:
            raise CLIError(
                f"{self.files[0]}: the data are {p}x{m} ({p} outputs, {m} inputs); the command "
                "line designs for square plants only (as many inputs as outputs)."
            )
        if p > 1 and getattr(args, "export", None) and "sos" in args.export:
            raise CLIError(
                f"--export sos: second-order sections are a SISO form; the {p}x{p} controller "
                "is exported as its state space (--export c,json)."
            )
        self.size = p
        self.plants = None
        if args.plant_model:
            if len(args.plant_model) != n:
                raise CLIError(
                    f"--plant-model is given {len(args.plant_model)} times for {n} --data "
                    "files: give one model per --data, in the same order."
                )
            self.plants = [parse_plant(spec, size=p) for spec in args.plant_model]

    @property
    def several(self) -> bool:
        return len(self.data) > 1

    @property
    def labels(self) -> list[str]:
        """The plants' names: the files' names (made unique)."""
        names = [Path(f).name if not f.startswith("sample:") else f for f in self.files]
        if len(set(names)) < len(names):
            names = [f"{i + 1}: {nm}" for i, nm in enumerate(names)]
        return names

    def items(self) -> list[tuple[str, FrequencyData]]:
        return list(zip(self.files, self.data, strict=True))

    def plant(self, i: int) -> ct.LTI | None:
        return None if self.plants is None else self.plants[i]

    def design_data(self) -> FrequencyData | list[FrequencyData]:
        """What ``design`` gets: the data set, or the list of them."""
        return list(self.data) if self.several else self.data[0]


def _reference(args: argparse.Namespace, inp: _Inputs, sampling_time: float | None) -> ct.LTI:
    """``--reference SPEC``, or ``auto``: the admissible reference of the first data set
    (:func:`hlddc_opt.admissible_reference`), checked on the others."""
    from ..specs import parse_reference

    auto = args.reference.strip().lower() == "auto"
    bandwidth = getattr(args, "bandwidth", None)
    damping = getattr(args, "damping", None)
    if not auto:
        if bandwidth is not None or damping is not None:
            raise CLIError("--bandwidth and --damping apply to --reference auto.")
        return parse_reference(args.reference, size=inp.size)
    if sampling_time is None:
        raise CLIError(
            "--reference auto needs one sampling period (hlddc design): the reference is "
            "made for the sampled loop at T."
        )
    if bandwidth is None:
        raise CLIError(
            "--reference auto needs --bandwidth W (rad/s): the natural frequency of the "
            "reference's poles."
        )
    if damping is not None and damping > 1:
        raise CLIError(f"--damping must be in (0, 1], got {damping:g}.")
    from ..conditions import admissible_reference, check_interpolation_conditions

    kw = {} if damping is None else {"damping": damping}
    reference = admissible_reference(inp.data[0], bandwidth, sampling_time=sampling_time, **kw)
    for path, d in inp.items()[1:]:
        try:
            check_interpolation_conditions(d, reference, sampling_time)
        except ValueError as exc:
            raise CLIError(
                f"--reference auto, made for {inp.files[0]}, does not suit {path}: {exc_line(exc)}"
            ) from exc
    return reference


def _weight(text: str | None, flag: str) -> Any:
    """A weight option: a nonnegative number, or a continuous model as text."""
    if text is None:
        return None
    try:
        v = float(text)
    except ValueError:
        from ..specs import parse_transfer_function

        return parse_transfer_function(text, require_stable=False, name=flag, size=None)
    if not math.isfinite(v) or v < 0:
        raise CLIError(f"{flag} must be a nonnegative number or a model, got {text!r}.")
    return v


_BOUND_FLAGS = {
    "S": ("sensitivity_weight", "--sensitivity-weight", "|W1 S|"),
    "KS": ("control_weight", "--control-weight", "|W2 K S|"),
    "T": ("complementary_weight", "--complementary-weight", "|W3 T|"),
}


def _weights(args: argparse.Namespace, size: int) -> dict[str, Any]:
    """The hard bounds' weights asked for, by key (``"S"``, ``"KS"``, ``"T"``)."""
    out = {}
    for key, (dest, flag, _) in _BOUND_FLAGS.items():
        w = _weight(getattr(args, dest, None), flag)
        if w is not None:
            out[key] = w
    if out and size > 1:
        raise CLIError("the weight bounds (--sensitivity-weight, ...) are SISO for now.")
    return out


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


def _print_data(inp: _Inputs, T: float | None) -> None:
    """One line per data file: points, band, std (read or given), unstable poles."""
    import numpy as np

    for path, d, src in zip(inp.files, inp.data, inp.std_source, strict=True):
        line = f"data: {path}, {d.nfreq} points in [{d.omega[0]:.4g}, {d.omega[-1]:.4g}] rad/s"
        if d.std is not None:
            how = "std column read" if src == "file" else f"std from {src}"
            line += (
                f"; {how} (relative std median {readable(float(np.median(d.std)), '.2g')}, "
                f"max {readable(float(np.max(d.std)), '.2g')})"
            )
        if d.unstable_poles:
            line += f"; {d.unstable_poles} unstable pole(s) declared"
        print(line)
    if T is not None:
        print(f"T = {T:g} s (Nyquist {math.pi / T:.4g} rad/s)")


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


def _inputs(command: str, args: argparse.Namespace, inp: _Inputs, reference: ct.LTI) -> dict:
    """What ``report.json`` / ``sweep.json`` record first of a command on data files."""
    from ..report import data_summary, model_summary  # python-control: not for `--help`

    one = not inp.several
    return {
        "command": command,
        "data_file": str(Path(inp.files[0])) if one else [str(Path(f)) for f in inp.files],
        "units": args.units,
        "data": data_summary(inp.data[0]) if one else [data_summary(d) for d in inp.data],
        "std": inp.std_source[0] if one else inp.std_source,
        "unstable_poles": args.unstable_poles,
        "reference_spec": args.reference,
        "reference": model_summary(reference),
        "plant_model_spec": (args.plant_model[0] if args.plant_model else None)
        if one
        else args.plant_model,
    }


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

    _check_export(args)
    earlier = _check_out(args)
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
        _clear_out(args, earlier)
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
        _print_files(files)
    if args.export:
        from ..report.write import write_controller_files

        meta = {"command": "design", "data_file": args.data if inp.several else args.data[0],
                "reference_spec": args.reference}  # fmt: skip
        meta.update(sampling_time=args.sampling_time, order=res.order, method=res.method)
        files = write_controller_files(args.out, res.system, args.export, name=_label(res),
                                       metadata=meta)  # fmt: skip
        _print_export(args, _label(res), files)
    return 0


# ===================================================================== sweep
def _sweep_executor(args: argparse.Namespace, stack: contextlib.ExitStack) -> Any:
    """The executor of ``--workers`` / ``--scheduler`` (closed by `stack`), else None."""
    if args.workers is None and args.scheduler is None:
        return None
    from ..studies.parallel import dask_executor  # dask.distributed: only when asked for

    try:
        return stack.enter_context(dask_executor(args.workers, scheduler=args.scheduler))
    except (OSError, ValueError) as exc:
        where = (
            f"reach the Dask scheduler at {args.scheduler!r}"
            if args.scheduler is not None
            else f"start a local Dask cluster of {args.workers} workers"
        )
        raise CLIError(f"cannot {where}: {exc_line(exc)}") from exc


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run ``hlddc sweep``: every method at every period, the table, the files.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of the subcommand.

    Returns
    -------
    int
        The exit code (0).
    """
    # the sweep and its report load python-control, the solvers and matplotlib
    from ..report import sweep_loop_table, write_sweep
    from ..studies.sweep import sampling_sweep

    earlier = _check_out(args)
    inp = _Inputs(args)
    reference = _reference(args, inp, None)
    if inp.size > 1:
        raise CLIError(
            f"{inp.files[0]}: the data are {inp.size}x{inp.size}; hlddc sweep handles SISO "
            "data (hlddc design handles square MIMO data)."
        )
    periods = args.periods if args.periods is not None else args.period_range
    methods = args.methods or list(SWEEP)
    with contextlib.ExitStack() as stack:  # the Dask cluster is closed here, also on errors
        result = sampling_sweep(
            inp.design_data(),
            reference,
            periods,
            order=args.order,
            methods=methods,
            plant=inp.plants,
            grid_points=args.grid_points,
            progress=True,
            executor=_sweep_executor(args, stack),
        )
    if inp.several or any(d.std is not None or d.unstable_poles for d in inp.data):
        _print_data(inp, None)  # what the table does not say: the files, std, poles
    print(result.table())
    if inp.plants is None:
        print(sweep_loop_table(result))
    if args.out:
        _clear_out(args, earlier)
        inputs = {
            **_inputs("sweep", args, inp, reference),
            "order": args.order,
            "periods": list(periods),
            "methods": methods,
            "grid_points": args.grid_points,
        }
        write_sweep(args.out, result, inputs=inputs)
        print(f"\nsweep written to {Path(args.out)}: sweep.json, sweep.png")
    return 0


# ================================================================== estimate
def _estimate_signals(args: argparse.Namespace) -> tuple[Any, Any, Any, float]:
    """u, y (and r) of every ``--time-series`` file, stacked as (E, n, c), and Ts."""
    import numpy as np

    from ..io import read_time_series
    from ..samples import resolve

    records = [read_time_series(resolve(path)) for path in args.time_series]  # or sample:NAME

    def pick(ts: Any, names: list[str], option: str) -> Any:
        cols = []
        for name in names:
            try:
                x = ts.column(name)
            except KeyError as exc:
                raise CLIError(f"{option}: {exc.args[0]}") from None
            cols.append(x[:, None] if x.ndim == 1 else x)
        return np.hstack(cols)

    steps = {r.sampling_time for r in records if r.sampling_time is not None}
    ts = args.sampling_time
    if ts is None:
        if not steps:
            raise CLIError(
                "--sampling-time is needed: the file(s) have no time column (t, time) and no Ts."
            )
        ts = steps.pop()
    for r in records:
        if r.sampling_time is not None and abs(r.sampling_time - ts) > 1e-6 * ts:
            raise CLIError(
                f"{r.path}: the time column steps by {r.sampling_time!r} s but "
                f"--sampling-time is {ts!r} s."
            )
    lengths = {r.samples for r in records}
    if len(lengths) > 1:
        raise CLIError(
            "the --time-series records have different lengths ("
            + ", ".join(f"{r.path}: {r.samples}" for r in records)
            + "); the experiments must be of the same length."
        )
    u = np.stack([pick(r, args.input_column, "--input-column") for r in records])
    y = np.stack([pick(r, args.output_column, "--output-column") for r in records])
    r = None
    if args.excitation_column is not None:
        r = np.stack([pick(x, args.excitation_column, "--excitation-column") for x in records])
    return u, y, r, ts


def cmd_estimate(args: argparse.Namespace) -> int:
    """Run ``hlddc estimate``: frequency data with a std from an experiment's time series.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of the subcommand.

    Returns
    -------
    int
        The exit code (0).
    """
    import numpy as np

    from ..estimation import estimate_frequency_data
    from ..io import write_frequency_data_csv, write_frequency_data_npz

    out = Path(args.out)
    if out.is_dir():
        raise CLIError(f"--out {args.out}: is a directory; give a file (data.csv or data.npz).")
    if out.exists() and not args.force:
        raise CLIError(f"--out {args.out} exists: give another file, or --force to overwrite it.")
    u, y, r, ts = _estimate_signals(args)
    if u.shape[0] == 1 and u.shape[2] == 1 and y.shape[2] == 1:
        u, y = u[0, :, 0], y[0, :, 0]  # one SISO record: the 1-D form
        r = None if r is None else r[0, :, 0] if r.shape[2] == 1 else r[0]
    elif u.shape[0] == 1:
        u, y, r = u[0], y[0], None if r is None else r[0]
    if args.periods is None and args.transient != 1:
        raise CLIError("--transient applies to periodic data: give --periods too.")
    if args.periods is not None and args.nperseg is not None:
        raise CLIError("--nperseg applies to Welch's estimate (no --periods).")
    data, rep = estimate_frequency_data(
        u,
        y,
        ts,
        periods=args.periods,
        transient=args.transient if args.periods is not None else 1,
        excitation=r,
        nperseg=args.nperseg,
        feedthrough=args.feedthrough,
        full_output=True,
    )
    method = {
        ("periodic", False): "periodic (averaged over periods)",
        ("periodic", True): "periodic, closed loop (indirect: averaged spectra at r's lines)",
        ("welch", False): "Welch H1",
        ("welch", True): "Welch, closed loop (indirect: S_yr/S_ur)",
    }[(rep.method, rep.closed_loop)]
    p, m = data.shape
    print(
        f"time series: {', '.join(args.time_series)}; {rep.experiments} experiment(s) of "
        f"{np.shape(u)[-2] if np.ndim(u) > 1 else np.size(u)} samples at Ts = {ts:g} s; "
        f"{p}x{m} plant"
    )
    extra = ""
    if rep.method == "periodic":
        extra = (
            f", {rep.period_samples} samples per period, {rep.transient_periods} dropped, "
            f"{rep.averages:g} averaged"
        )
    else:
        extra = f", segments of {rep.nperseg} samples, {rep.averages:.3g} effective averages"
    print(f"estimate: {method}{extra}")
    print(
        f"data: {data.nfreq} frequencies in [{data.omega[0]:.4g}, {data.omega[-1]:.4g}] "
        f"rad/s; relative std median {np.median(data.std):.2g}, max {np.max(data.std):.2g}"
    )
    sources = zip(rep.feedthrough.ravel(), rep.feedthrough_source, strict=True)
    p_inf = ", ".join(f"{v:.6g} ({s})" for v, s in sources)
    print(
        f"hold correction to P(jω): feedthrough {p_inf}; estimated alias error up to "
        f"{np.max(rep.alias_error):.2g} (relative)"
    )
    comment = [
        f"hlddc estimate: {method}{extra}",
        f"from {', '.join(args.time_series)}, Ts = {ts:.12g} s; corrected to P(jω) for the hold",
        "std: relative standard deviation of the response per frequency",
    ]
    if out.suffix.lower() == ".npz":
        write_frequency_data_npz(out, data)
    else:
        write_frequency_data_csv(out, data, comment=comment)
    print(f"written to {out}")
    return 0


# =================================================================== samples
def cmd_samples(args: argparse.Namespace) -> int:
    """Run ``hlddc samples``: list the sample data files, or show one.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of the subcommand.

    Returns
    -------
    int
        The exit code (0).
    """
    from ..samples import listing, path  # importlib.resources only: fast

    print(listing() if args.name is None else path(args.name))
    return 0
