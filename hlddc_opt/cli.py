"""Command line: ``hlddc demo``, ``hlddc design`` and ``hlddc sweep``.

Every subcommand has ``--help``. Malformed input (a file that cannot be read,
units that do not add up, a reference that is not proper or not stable, a
non-positive period, an unknown method, a design that fails) gives one line on
stderr, ``hlddc: error: ...``, and exit code 2, never a traceback; set the
environment variable ``HLDDC_TRACEBACK=1`` to see one anyway. Warnings of the
toolbox are printed as ``hlddc: warning: ...`` lines after a successful run.

Examples
--------
::

    hlddc demo dc-motor --out report/
    hlddc design --data plant.csv --reference "second-order wn=1 zeta=1" \\
        --sampling-time 0.9 --order 2 --out report/
    hlddc sweep --data plant.csv --reference "[1]/[1, 2, 1]" --order 2 \\
        --period-range 0.1:1:5 --methods tustin,loewner,loewner-aa --out sweep/
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import control as ct
import numpy as np

from . import examples
from .data import FrequencyData
from .design import METHODS, design, tustin_baseline
from .ideal import ideal_discrete
from .io import (
    DataFileError,
    ReferenceSpecError,
    parse_plant,
    parse_reference,
    read_frequency_data,
)
from .report import (
    Assessment,
    Candidate,
    Target,
    assess,
    comparison_table,
    jsonable,
    versions,
    write_report,
)
from .sweep import DEFAULT_METHODS, sampling_sweep, target_grid

__all__ = ["DEMO_ORDERS", "EXAMPLES", "DemoDesign", "build_parser", "demo_designs", "main"]

EXAMPLES = {"dc-motor": examples.dc_motor, "flexible-transmission": examples.flexible_transmission}
#: Controller order of each demo (the note's orders).
DEMO_ORDERS = {"dc-motor": 2, "flexible-transmission": 8}
#: Points of the measured data of the demos (log-spaced over the example's band).
DEMO_MEASURED_POINTS = 2000
#: Exceptions that mean "the input is not acceptable" (exit code 2, one line).
INPUT_ERRORS = (ValueError, TypeError, NotImplementedError, ImportError, KeyError)
#: Exceptions of a computation that failed (exit code 1, one line).
RUN_ERRORS = (RuntimeError, ArithmeticError)

NOTE_TARGET_TITLE = "the note's target (P(jω)R(jω) and M(jω), aliasing 0)"
AA_TARGET_TITLE = "the aliasing-aware target (exact P_d⁻ from the data, ZOH-sampled M)"


class CLIError(Exception):
    """An error for the user: one line on stderr and exit code `code`."""

    def __init__(self, message: str, code: int = 2) -> None:
        super().__init__(message)
        self.code = code


class _Unavailable(Exception):
    """A demo design that cannot be made in this installation (refinement not there)."""


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _exc_line(exc: BaseException) -> str:
    msg = _one_line(str(exc))
    if isinstance(exc, DataFileError | ReferenceSpecError | CLIError) or not msg:
        return msg or type(exc).__name__
    return msg


# ====================================================================== demo
class DemoDesign(NamedTuple):
    """One row of the demo: label, how to build it, what it is."""

    label: str
    build: Callable[[], Any]
    kind: str = "design"


def _optional(build: Callable[[], Any]) -> Callable[[], Any]:
    """Guard a refinement design: not available yet, or failed, is a row, not a crash."""

    def run() -> Any:
        try:
            return build()
        except (NotImplementedError, ImportError) as exc:
            raise _Unavailable(f"n/a (not available: {type(exc).__name__}: {exc})") from exc
        except (ValueError, RuntimeError, ArithmeticError, np.linalg.LinAlgError) as exc:
            raise _Unavailable(f"n/a (failed: {type(exc).__name__}: {exc})") from exc

    return run


def _demo_grid(ex: examples.Example, measured: FrequencyData) -> np.ndarray:
    """The note's target grid rule on the measured data: `len(ex.omega)` data
    frequencies log-spread over ``[ex.omega[0], 0.95 π/T]``."""
    return target_grid(measured.band(ex.omega[0]), ex.sampling_time, ex.omega.size)


def demo_designs(ex: examples.Example, order: int, measured: FrequencyData) -> list[DemoDesign]:
    """Every design the demo compares, in one place.

    Parameters
    ----------
    ex : Example
        The note's example.
    order : int
        Controller order.
    measured : FrequencyData
        The plant measured over a wide band (``ex.measured_data(...)``), for the
        aliasing-aware designs.

    Returns
    -------
    list of DemoDesign
        ``(label, build, kind)``; ``build()`` returns a controller or a
        :class:`~hlddc_opt.DesignResult`. The refinement rows are guarded: if
        ``design(..., method="convex"|"nonlinear")`` is not available (or
        fails), their row says ``n/a`` and the others are still computed.
    """
    T, M = ex.sampling_time, ex.reference
    aa = {
        "grid": _demo_grid(ex, measured),
        "aliasing": "auto",
        "reference_sampling": "zoh",
    }

    def note(method: str) -> Callable[[], Any]:
        if method == "loewner":  # the note's Algorithm 1 on the note's own data
            return lambda: design(ex.data, M, T, order, method=method)
        # refinements: the note's target on the note's grid, but from the wide-band
        # data so that the loop condition covers the whole (0, π/T)
        return lambda: design(measured, M, T, order, method=method, grid=ex.omega)

    def aware(method: str, **extra: Any) -> Callable[[], Any]:
        return lambda: design(measured, M, T, order, method=method, **aa, **extra)

    return [
        DemoDesign("tustin (note)", lambda: ex.tustin_note, "note"),
        DemoDesign(
            "tustin (ours)", lambda: tustin_baseline(ex.data_lddc, M, T, order), "baseline"
        ),
        DemoDesign("hlddc (note)", lambda: ex.hlddc_note, "note"),
        DemoDesign("loewner", note("loewner")),
        DemoDesign("loewner-aa", aware("loewner")),
        DemoDesign("convex", _optional(note("convex"))),
        DemoDesign("convex-aa", _optional(aware("convex"))),
        DemoDesign("nonlinear", _optional(note("nonlinear"))),
        DemoDesign("nonlinear-aa", _optional(aware("nonlinear"))),
        DemoDesign("convex-aa mm", _optional(aware("convex", weight="model_matching"))),
    ]


def _candidate(label: str, build: Callable[[], Any], kind: str) -> Candidate:
    try:
        obj = build()
    except _Unavailable as exc:
        return Candidate(label=label, failure=str(exc), kind=kind)
    if isinstance(obj, ct.LTI):
        return Candidate(label=label, controller=obj, kind=kind)
    return Candidate.from_result(label, obj, kind=kind)


@dataclass(frozen=True, eq=False)
class DemoRun:
    """Everything the demo computed (for the table and the report)."""

    example: examples.Example
    order: int
    measured: FrequencyData
    assessments: list[Assessment]
    targets: list[Target]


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
    T = ex.sampling_time
    measured = ex.measured_data(DEMO_MEASURED_POINTS)
    cands = [_candidate(*d) for d in demo_designs(ex, order, measured)]
    targets = [
        Target(
            "note",
            NOTE_TARGET_TITLE,
            "e",
            ideal_discrete(ex.data, ex.reference, T),
            short="note's target",
        ),
        Target(
            "aliasing_aware",
            AA_TARGET_TITLE,
            "e*",
            ideal_discrete(
                measured,
                ex.reference,
                T,
                grid=_demo_grid(ex, measured),
                aliasing="auto",
                reference_sampling="zoh",
            ),
            short="aliasing-aware target",
        ),
    ]
    assessments = assess(
        cands,
        sampling_time=T,
        reference=ex.reference,
        plant=ex.plant,
        data=measured,
        targets=targets,
    )
    return DemoRun(ex, order, measured, assessments, targets)


def _model_inputs(tf: ct.LTI) -> dict:
    t = tf if isinstance(tf, ct.TransferFunction) else ct.tf(tf)
    return {"num": np.asarray(t.num[0][0]), "den": np.asarray(t.den[0][0])}


def _data_inputs(data: FrequencyData) -> dict:
    return {
        "points": data.nfreq,
        "band_rad_s": [float(data.omega[0]), float(data.omega[-1])],
        "shape": list(data.shape),
    }


def _cmd_demo(args: argparse.Namespace) -> int:
    ex = EXAMPLES[args.example]()
    print(f"{ex.description}; T = {ex.sampling_time} s; order {DEMO_ORDERS[args.example]}")
    run = run_demo(args.example)
    print(comparison_table(run.assessments, run.targets))
    if args.out:
        inputs = {
            "command": "demo",
            "example": ex.name,
            "description": ex.description,
            "plant_model": _model_inputs(ex.plant),
            "reference": _model_inputs(ex.reference),
            "sampling_time": ex.sampling_time,
            "order": run.order,
            "data_note_grid": _data_inputs(ex.data),
            "data_lddc": _data_inputs(ex.data_lddc),
            "data_measured": _data_inputs(run.measured),
            "aliasing_aware_options": {
                "aliasing": "auto",
                "reference_sampling": "zoh",
                "grid_points": int(run.targets[1].data.nfreq),
            },
        }
        files = write_report(
            args.out,
            run.assessments,
            sampling_time=ex.sampling_time,
            reference=ex.reference,
            inputs=inputs,
            targets=run.targets,
            data=run.measured,
            title=f"hlddc demo: {ex.name}",
        )
        _print_files(files)
    return 0


def _print_files(files: Any) -> None:
    names = [files.json.name, files.markdown.name, *(p.name for p in files.figures.values())]
    print(f"\nreport written to {files.directory}: {', '.join(names)}")


# ==================================================================== design
def _read_inputs(args: argparse.Namespace) -> tuple[FrequencyData, ct.LTI, ct.LTI | None]:
    data = read_frequency_data(args.data, units=args.units)
    if not data.issiso:
        raise CLIError(
            f"{args.data}: the data are {data.shape[0]}x{data.shape[1]}; "
            "the command line designs SISO controllers only."
        )
    reference = parse_reference(args.reference)
    plant = parse_plant(args.plant_model) if args.plant_model else None
    return data, reference, plant


def _lddc_data(data: FrequencyData, n: int = 200) -> FrequencyData:
    """The data thinned to `n` points, for the continuous L-DDC of the Tustin baseline."""
    if data.nfreq <= n:
        return data
    return data.select(np.unique(np.linspace(0, data.nfreq - 1, n).astype(int)))


def _design_grid(
    data: FrequencyData, T: float, aliasing: int | str, grid_points: int | None
) -> np.ndarray | None:
    """Target grid: `grid_points` data frequencies below 0.95 π/T if asked; else all
    the data for the note's formula when they stay below Nyquist, else 50 of them."""
    if grid_points is not None:
        return target_grid(data, T, grid_points)
    if aliasing == 0 and data.omega[-1] < np.pi / T:
        return None
    return target_grid(data, T, 50)


def _cmd_design(args: argparse.Namespace) -> int:
    data, reference, plant = _read_inputs(args)
    T, order, method = args.sampling_time, args.order, args.method
    aliasing = args.aliasing
    refine: dict[str, Any] = {}
    if args.integrator is not None:
        if method == "loewner":
            if args.integrator != "auto":
                raise CLIError(
                    "--integrator on/off applies to --method convex or nonlinear; the "
                    "Loewner route keeps an integrator when the data show one."
                )
        else:
            refine["integrator"] = {"auto": "auto", "on": True, "off": False}[args.integrator]
    grid = _design_grid(data, T, aliasing, args.grid_points)
    try:
        res = design(
            data,
            reference,
            T,
            order,
            method=method,
            grid=grid,
            aliasing=aliasing,
            reference_sampling=args.reference_sampling,
            **refine,
        )
    except (NotImplementedError, ImportError) as exc:
        raise CLIError(
            f"--method {method} is not available in this installation "
            f"({type(exc).__name__}: {_one_line(exc)})"
        ) from exc
    except (ValueError, TypeError) as exc:
        raise CLIError(f"design failed: {_exc_line(exc)}") from exc
    try:
        tustin = Candidate(
            label="tustin (L-DDC)",
            controller=tustin_baseline(_lddc_data(data), reference, T, order),
            kind="baseline",
        )
    except (ValueError, np.linalg.LinAlgError) as exc:
        tustin = Candidate(
            label="tustin (L-DDC)", failure=f"n/a ({_exc_line(exc)})", kind="baseline"
        )
    exact = aliasing != 0 or args.reference_sampling == "zoh"
    label = method + ("-aa" if exact else "")
    target = Target(
        "design",
        AA_TARGET_TITLE if exact else NOTE_TARGET_TITLE,
        "e",
        res.target,
        short="aliasing-aware target" if exact else "note's target",
    )
    assessments = assess(
        [tustin, Candidate.from_result(label, res)],
        sampling_time=T,
        reference=reference,
        plant=plant,
        data=data,
        targets=[target],
    )
    nyq = np.pi / T
    print(
        f"data: {args.data}, {data.nfreq} points in [{data.omega[0]:.4g}, "
        f"{data.omega[-1]:.4g}] rad/s; T = {T:g} s (Nyquist {nyq:.4g} rad/s)"
    )
    print(
        f"design: method {method}, order {res.order}, target on {res.target.nfreq} points in "
        f"[{res.target.omega[0]:.4g}, {res.target.omega[-1]:.4g}] rad/s, aliasing terms "
        f"{res.aliasing.aliasing}, reference sampling {args.reference_sampling}"
    )
    if res.order != order:
        print(f"note: the data support order {res.order} only (asked for {order}).")
    print(comparison_table(assessments, [target]))
    if args.out:
        inputs = {
            "command": "design",
            "data_file": str(Path(args.data)),
            "units": args.units,
            "data": _data_inputs(data),
            "reference_spec": args.reference,
            "reference": _model_inputs(reference),
            "plant_model_spec": args.plant_model,
            "plant_model": None if plant is None else _model_inputs(plant),
            "sampling_time": T,
            "order": order,
            "method": method,
            "integrator": args.integrator,
            "aliasing": aliasing,
            "reference_sampling": args.reference_sampling,
            "grid_points": args.grid_points,
            "target_grid": {
                "points": int(res.target.nfreq),
                "band_rad_s": [float(res.target.omega[0]), float(res.target.omega[-1])],
            },
        }
        files = write_report(
            args.out,
            assessments,
            sampling_time=T,
            reference=reference,
            inputs=inputs,
            targets=[target],
            data=data,
            title=f"hlddc design: {Path(args.data).name}",
        )
        _print_files(files)
    return 0


# ===================================================================== sweep
def _cmd_sweep(args: argparse.Namespace) -> int:
    data, reference, plant = _read_inputs(args)
    periods = args.periods if args.periods is not None else args.period_range
    methods = args.methods or [m[0] for m in DEFAULT_METHODS]
    result = sampling_sweep(
        data,
        reference,
        periods,
        order=args.order,
        methods=methods,
        plant=plant,
        grid_points=args.grid_points,
        progress=True,
    )
    print(result.table())
    if plant is None:
        print(_loop_table(result))
    if args.out:
        from .plots import plot_sweep

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        doc = {
            "inputs": {
                "command": "sweep",
                "data_file": str(Path(args.data)),
                "units": args.units,
                "data": _data_inputs(data),
                "reference_spec": args.reference,
                "reference": _model_inputs(reference),
                "plant_model_spec": args.plant_model,
                "order": args.order,
                "periods": list(periods),
                "methods": methods,
                "grid_points": args.grid_points,
            },
            **result.to_dict(),
            "versions": versions(),
        }
        (out / "sweep.json").write_text(
            json.dumps(jsonable(doc), indent=2, allow_nan=False) + "\n", encoding="utf-8"
        )
        plot_sweep(result, out / "sweep.png")
        print(f"\nsweep written to {out}: sweep.json, sweep.png")
    return 0


def _loop_table(result: Any) -> str:
    """The data-based loop check of each sweep row (the table's exact columns are empty
    without a plant model)."""
    lines = [
        "",
        "data-based loop check (no plant model): stable? and modulus margin min|1 + L|",
        f"{'T':>7} {'method':<13} {'loop':>5} {'margin':>7}",
    ]
    for r in result.rows:
        if not r.ok:
            continue
        st = "-" if r.loop_check_stable is None else ("yes" if r.loop_check_stable else "NO")
        m = r.loop_modulus_margin
        ms = "-" if m is None or not np.isfinite(m) else f"{m:.3f}"
        lines.append(f"{r.sampling_time:7.4g} {r.label:<13} {st:>5} {ms:>7}")
    return "\n".join(lines)


# ==================================================================== parser
class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"hlddc: error: {_one_line(message)} (see '{self.prog} --help')\n")


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text!r}")
    return v


def _int_at_least(minimum: int) -> Callable[[str], int]:
    """argparse type: an integer >= `minimum`."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected an integer >= {minimum}, got {text!r}"
            ) from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {v}")
        return v

    return parse


_order = _int_at_least(1)
_grid_points = _int_at_least(2)


def _aliasing(text: str) -> int | str:
    if text.strip().lower() == "auto":
        return "auto"
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number of alias terms (integer >= 0) or 'auto', got {text!r}"
        ) from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0 or 'auto', got {v}")
    return v


def _periods(text: str) -> list[float]:
    parts = [p for p in (x.strip() for x in text.split(",")) if p]
    if not parts:
        raise argparse.ArgumentTypeError("expected periods T1,T2,... in seconds")
    return [_positive_float(p) for p in parts]


def _period_range(text: str) -> list[float]:
    parts = text.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(
            f"expected a:b:n (n log-spaced periods from a to b seconds), got {text!r}"
        )
    a, b = _positive_float(parts[0]), _positive_float(parts[1])
    try:
        n = int(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"the number of periods n in a:b:n must be an integer, got {parts[2]!r}"
        ) from None
    if n < 2 or n > 1000:
        raise argparse.ArgumentTypeError(f"n in a:b:n must be between 2 and 1000, got {n}")
    if not a < b:
        raise argparse.ArgumentTypeError(f"a < b is needed in a:b:n, got {text!r}")
    return [float(t) for t in np.logspace(np.log10(a), np.log10(b), n)]


def _methods(text: str) -> list[str]:
    known = [m[0] for m in DEFAULT_METHODS]
    labels = [p for p in (x.strip() for x in text.split(",")) if p]
    if not labels:
        raise argparse.ArgumentTypeError(f"expected labels among {', '.join(known)}")
    bad = [x for x in labels if x not in known]
    if bad:
        raise argparse.ArgumentTypeError(
            f"unknown method label(s) {', '.join(bad)}; known: {', '.join(known)}"
        )
    return labels


def _data_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--data",
        required=True,
        metavar="FILE",
        help="plant frequency response: CSV (omega,re,im | omega,mag,phase_deg | freq_hz,...; "
        "'#' comments) or NPZ (arrays omega, response)",
    )
    p.add_argument(
        "--units",
        choices=("rad/s", "hz"),
        default=None,
        help="units of the frequency column when the file does not say (must agree if it does)",
    )
    p.add_argument(
        "--reference",
        required=True,
        metavar="SPEC",
        help="reference model M: '[1]/[1, 2, 1]', 'zpk zeros=[] poles=[-1,-1] gain=1', "
        "'second-order wn=1 zeta=1' or 'first-order tau=0.5' (proper and stable)",
    )
    p.add_argument(
        "--order", required=True, type=_order, metavar="N", help="controller order (>= 1)"
    )
    p.add_argument(
        "--plant-model",
        metavar="SPEC",
        default=None,
        help="plant model (same syntax, need not be stable): the hybrid loop is then "
        "simulated exactly (step response, ISE, overshoot ...)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The ``hlddc`` argument parser (subcommands demo, design, sweep)."""
    parser = _Parser(
        prog="hlddc",
        description="Hybrid Loewner data-driven design of digital controllers: from "
        "frequency-response data of a continuous plant, a reference model M and a "
        "sampling period T, a discrete controller whose sampled-data loop behaves like M.",
        epilog="Errors are one line on stderr and exit code 2; HLDDC_TRACEBACK=1 shows "
        "the traceback.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "demo",
        help="run an example of the note end to end and print the comparison table",
        description="Design the note's example with every method (the note's printed "
        "controllers, our Tustin baseline, the Loewner design on the note's target and on "
        "the aliasing-aware one, and the convex/nonlinear refinements when available), "
        "simulate the hybrid loops and print the comparison table.",
    )
    p.add_argument("example", nargs="?", default="dc-motor", choices=sorted(EXAMPLES))
    p.add_argument("--out", metavar="DIR", help="write report.json, report.md and PNG figures")
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser(
        "design",
        help="design a controller from a data file",
        description="Design a discrete controller from plant frequency-response data. "
        "Without --plant-model the report says what the data tell (interpolation errors, "
        "data-based loop check); with it, the hybrid loop is also simulated.",
    )
    _data_arguments(p)
    p.add_argument(
        "--sampling-time",
        "-T",
        required=True,
        type=_positive_float,
        metavar="T",
        help="sampling period (s, > 0)",
    )
    p.add_argument(
        "--method",
        choices=METHODS,
        default="loewner",
        help="loewner: the note's Algorithm 1 (default); convex or nonlinear: refined at "
        "fixed order under stability constraints",
    )
    p.add_argument(
        "--integrator",
        choices=("auto", "on", "off"),
        default=None,
        help="integral action of the refined controller (convex/nonlinear only)",
    )
    p.add_argument(
        "--aliasing",
        type=_aliasing,
        default=0,
        metavar="K|auto",
        help="alias terms of the discrete plant: 0 (default) is the note's formula P(jω)R(jω); "
        "'auto' uses the data beyond Nyquist",
    )
    p.add_argument(
        "--reference-sampling",
        choices=("note", "zoh"),
        default="note",
        help="M(jω) as in the note (default) or the ZOH-sampled reference",
    )
    p.add_argument(
        "--grid-points",
        type=_grid_points,
        default=None,
        metavar="N",
        help="target grid: N data frequencies log-spread below 0.95 π/T (default: all data "
        "for the note's formula when they stay below Nyquist, else 50)",
    )
    p.add_argument("--out", metavar="DIR", help="write report.json, report.md and PNG figures")
    p.set_defaults(func=_cmd_design)

    p = sub.add_parser(
        "sweep",
        help="design with several methods at several sampling periods",
        description="Design with each method at each sampling period and measure the loops "
        "(exactly with --plant-model, else from the data).",
    )
    _data_arguments(p)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--periods", type=_periods, metavar="T1,T2,...", help="sampling periods (s)")
    g.add_argument(
        "--period-range",
        type=_period_range,
        metavar="a:b:n",
        help="n log-spaced sampling periods from a to b (s)",
    )
    p.add_argument(
        "--methods",
        type=_methods,
        default=None,
        metavar="LABELS",
        help="comma-separated labels among " + ", ".join(m[0] for m in DEFAULT_METHODS),
    )
    p.add_argument(
        "--grid-points",
        type=_grid_points,
        default=50,
        metavar="N",
        help="target grid size at each period (default 50)",
    )
    p.add_argument("--out", metavar="DIR", help="write sweep.json and sweep.png")
    p.set_defaults(func=_cmd_sweep)
    return parser


# ====================================================================== main
def _error(message: str) -> None:
    sys.stderr.write(f"hlddc: error: {_one_line(message)}\n")
    sys.stderr.flush()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hlddc`` console script; returns the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 for malformed input, 1 when a computation failed.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
    except SystemExit as exc:  # --help (0) and usage errors (2)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    debug = os.environ.get("HLDDC_TRACEBACK", "") not in ("", "0")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            code = int(args.func(args))
        except KeyboardInterrupt:
            _error("interrupted")
            return 130
        except CLIError as exc:
            if debug:
                raise
            _error(str(exc))
            return exc.code
        except INPUT_ERRORS as exc:
            if debug:
                raise
            _error(_exc_line(exc))
            return 2
        except OSError as exc:
            if debug:
                raise
            where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
            _error(f"cannot write the output{where}: {exc.strerror or exc}")
            return 2
        except RUN_ERRORS as exc:
            if debug:
                raise
            _error(f"computation failed: {type(exc).__name__}: {_exc_line(exc)}")
            return 1
    seen = set()
    for w in caught:
        line = f"{w.category.__name__}: {_one_line(str(w.message))}"
        if line not in seen:
            seen.add(line)
            sys.stderr.write(f"hlddc: warning: {line}\n")
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
