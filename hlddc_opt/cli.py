"""Command line: ``hlddc demo``, ``hlddc design`` and ``hlddc sweep``.

Every subcommand has ``--help``. Malformed input (a file that cannot be read,
units that do not add up, a reference that is not proper or not stable, a
non-positive period, an unknown method, a design that fails) gives one line on
stderr, ``hlddc: error: ...``, and exit code 2, never a traceback; set the
environment variable ``HLDDC_TRACEBACK=1`` to see one anyway. Warnings of the
toolbox are printed as ``hlddc: warning: ...`` lines after a successful run.

This module is argparse and :func:`main` only: the demo lives in
:mod:`hlddc_opt.demo`, the designs in :mod:`hlddc_opt.catalogue`, the tables and
files in :mod:`hlddc_opt.report`. Those load python-control, the solvers and
matplotlib, so each command imports them when it runs and ``hlddc --help`` stays
fast.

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
import math
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .catalogue import EXAMPLE_ORDERS, SWEEP, Route, build, design_methods, route

if TYPE_CHECKING:
    import control as ct
    import numpy as np

    from .analysis import Candidate
    from .data import FrequencyData
    from .synthesis import DesignResult

__all__ = ["build_parser", "main"]

#: Exceptions that mean "the input is not acceptable" (exit code 2, one line).
INPUT_ERRORS = (ValueError, TypeError, NotImplementedError, ImportError, KeyError)
#: Exceptions of a computation that failed (exit code 1, one line).
RUN_ERRORS = (RuntimeError, ArithmeticError)


class CLIError(Exception):
    """An error for the user: one line on stderr and exit code `code`."""

    def __init__(self, message: str, code: int = 2) -> None:
        super().__init__(message)
        self.code = code


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _exc_line(exc: BaseException) -> str:
    return _one_line(str(exc)) or type(exc).__name__


def _print_files(files: Any) -> None:
    names = [files.json.name, files.markdown.name, *(p.name for p in files.figures.values())]
    print(f"\nreport written to {files.directory}: {', '.join(names)}")


# ====================================================================== demo
def _cmd_demo(args: argparse.Namespace) -> int:
    # the demo loads python-control, the solvers and matplotlib: not for `--help`
    from .demo import DEMO_ORDERS, EXAMPLES, run_demo, write_demo_report
    from .report import comparison_table

    ex = EXAMPLES[args.example]()
    print(f"{ex.description}; T = {ex.sampling_time} s; order {DEMO_ORDERS[args.example]}")
    run = run_demo(args.example)
    print(comparison_table(run.assessments, run.targets))
    if args.out:
        _print_files(write_demo_report(run, args.out))
    return 0


# ==================================================================== design
def _read_inputs(args: argparse.Namespace) -> tuple[FrequencyData, ct.LTI, ct.LTI | None]:
    # python-control is loaded by the parsers: imported when a command runs
    from .io import read_frequency_data
    from .specs import parse_plant, parse_reference

    data = read_frequency_data(args.data, units=args.units)
    if not data.issiso:
        raise CLIError(
            f"{args.data}: the data are {data.shape[0]}x{data.shape[1]}; "
            "the command line designs SISO controllers only."
        )
    reference = parse_reference(args.reference)
    plant = parse_plant(args.plant_model) if args.plant_model else None
    return data, reference, plant


def _design_grid(
    data: FrequencyData, T: float, aliasing: int | str, grid_points: int | None
) -> np.ndarray | None:
    """Target grid: `grid_points` data frequencies below 0.95 π/T if asked; else all
    the data for the note's formula when they stay below Nyquist, else 50 of them."""
    from .sweep import target_grid  # numerical modules: not for `--help`

    if grid_points is not None:
        return target_grid(data, T, grid_points)
    if aliasing == 0 and data.omega[-1] < math.pi / T:
        return None
    return target_grid(data, T, 50)


def _design_route(args: argparse.Namespace) -> Route:
    """The route asked for: method, target options and the refinement's integrator."""
    method = args.method
    options: dict[str, Any] = {
        "aliasing": args.aliasing,
        "reference_sampling": args.reference_sampling,
    }
    if args.integrator is not None:
        if method == "loewner":
            if args.integrator != "auto":
                raise CLIError(
                    "--integrator on/off applies to --method convex or nonlinear; the "
                    "Loewner route keeps an integrator when the data show one."
                )
        else:
            options["integrator"] = {"auto": "auto", "on": True, "off": False}[args.integrator]
    exact = args.aliasing != 0 or args.reference_sampling == "zoh"
    return Route(method + ("-aa" if exact else ""), method, options)


def _design_candidates(
    args: argparse.Namespace, data: FrequencyData, reference: ct.LTI, spec: Route
) -> tuple[DesignResult, list[Candidate]]:
    """The design asked for and the Tustin baseline (which may fail: then a row n/a)."""
    import numpy as np

    from .analysis import Candidate

    T, order = args.sampling_time, args.order
    grid = _design_grid(data, T, args.aliasing, args.grid_points)
    try:
        res = build(spec, data, reference, T, order, grid=grid)
    except (ValueError, TypeError) as exc:
        raise CLIError(f"design failed: {_exc_line(exc)}") from exc
    label = "tustin (L-DDC)"
    try:
        k = build(route("tustin"), data, reference, T, order)
        tustin = Candidate(label=label, controller=k, kind="baseline")
    except (ValueError, np.linalg.LinAlgError) as exc:
        tustin = Candidate(label=label, failure=f"n/a ({_exc_line(exc)})", kind="baseline")
    return res, [tustin, Candidate.from_result(spec.label, res)]


def _print_design(args: argparse.Namespace, data: FrequencyData, res: DesignResult) -> None:
    T = args.sampling_time
    print(
        f"data: {args.data}, {data.nfreq} points in [{data.omega[0]:.4g}, "
        f"{data.omega[-1]:.4g}] rad/s; T = {T:g} s (Nyquist {math.pi / T:.4g} rad/s)"
    )
    print(
        f"design: method {args.method}, order {res.order}, target on {res.target.nfreq} points "
        f"in [{res.target.omega[0]:.4g}, {res.target.omega[-1]:.4g}] rad/s, aliasing terms "
        f"{res.aliasing.aliasing}, reference sampling {args.reference_sampling}"
    )
    if res.order != args.order:
        print(f"note: the data support order {res.order} only (asked for {args.order}).")


def _inputs(
    command: str, args: argparse.Namespace, data: FrequencyData, reference: ct.LTI
) -> dict:
    """What ``report.json`` / ``sweep.json`` record first of a command on a data file."""
    from .report import data_summary, model_summary  # python-control: not for `--help`

    return {
        "command": command,
        "data_file": str(Path(args.data)),
        "units": args.units,
        "data": data_summary(data),
        "reference_spec": args.reference,
        "reference": model_summary(reference),
        "plant_model_spec": args.plant_model,
    }


def _design_inputs(
    args: argparse.Namespace,
    data: FrequencyData,
    reference: ct.LTI,
    plant: ct.LTI | None,
    res: DesignResult,
) -> dict:
    """What ``report.json`` records of a design command."""
    from .report import model_summary  # python-control: not for `--help`

    return {
        **_inputs("design", args, data, reference),
        "plant_model": None if plant is None else model_summary(plant),
        "sampling_time": args.sampling_time,
        "order": args.order,
        "method": args.method,
        "integrator": args.integrator,
        "aliasing": args.aliasing,
        "reference_sampling": args.reference_sampling,
        "grid_points": args.grid_points,
        "target_grid": {
            "points": int(res.target.nfreq),
            "band_rad_s": [float(res.target.omega[0]), float(res.target.omega[-1])],
        },
    }


def _cmd_design(args: argparse.Namespace) -> int:
    # the analysis and the report load python-control and matplotlib: not for `--help`
    from .analysis import Target, assess
    from .demo import AA_TARGET_TITLE, NOTE_TARGET_TITLE
    from .report import comparison_table, write_report

    data, reference, plant = _read_inputs(args)
    spec = _design_route(args)
    res, candidates = _design_candidates(args, data, reference, spec)
    exact = spec.aliasing_aware or args.reference_sampling == "zoh"
    target = Target(
        "design",
        AA_TARGET_TITLE if exact else NOTE_TARGET_TITLE,
        "e",
        res.target,
        short="aliasing-aware target" if exact else "note's target",
    )
    assessments = assess(
        candidates,
        sampling_time=args.sampling_time,
        reference=reference,
        plant=plant,
        data=data,
        targets=[target],
    )
    _print_design(args, data, res)
    print(comparison_table(assessments, [target]))
    if args.out:
        files = write_report(
            args.out,
            assessments,
            sampling_time=args.sampling_time,
            reference=reference,
            inputs=_design_inputs(args, data, reference, plant, res),
            targets=[target],
            data=data,
            title=f"hlddc design: {Path(args.data).name}",
        )
        _print_files(files)
    return 0


# ===================================================================== sweep
def _cmd_sweep(args: argparse.Namespace) -> int:
    # the sweep and its report load python-control, the solvers and matplotlib
    from .report import sweep_loop_table, write_sweep
    from .sweep import sampling_sweep

    data, reference, plant = _read_inputs(args)
    periods = args.periods if args.periods is not None else args.period_range
    methods = args.methods or list(SWEEP)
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
        print(sweep_loop_table(result))
    if args.out:
        inputs = {
            **_inputs("sweep", args, data, reference),
            "order": args.order,
            "periods": list(periods),
            "methods": methods,
            "grid_points": args.grid_points,
        }
        write_sweep(args.out, result, inputs=inputs)
        print(f"\nsweep written to {Path(args.out)}: sweep.json, sweep.png")
    return 0


# ============================================================ argument types
class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"hlddc: error: {_one_line(message)} (see '{self.prog} --help')\n")


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not math.isfinite(v) or v <= 0:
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
    import numpy as np  # numpy's logspace (the periods of the sweep, to the last bit)

    return [float(t) for t in np.logspace(np.log10(a), np.log10(b), n)]


def _methods(text: str) -> list[str]:
    known = list(SWEEP)
    labels = [p for p in (x.strip() for x in text.split(",")) if p]
    if not labels:
        raise argparse.ArgumentTypeError(f"expected labels among {', '.join(known)}")
    bad = [x for x in labels if x not in known]
    if bad:
        raise argparse.ArgumentTypeError(
            f"unknown method label(s) {', '.join(bad)}; known: {', '.join(known)}"
        )
    return labels


# ==================================================================== parser
def _data_arguments(p: argparse.ArgumentParser) -> None:
    """The inputs shared by ``design`` and ``sweep``: data, reference, order, plant."""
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


def _grid_argument(p: argparse.ArgumentParser, default: int | None, text: str) -> None:
    p.add_argument("--grid-points", type=_grid_points, default=default, metavar="N", help=text)


def _out_argument(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--out", metavar="DIR", help=f"write {what}")


_REPORT_FILES = "report.json, report.md and PNG figures"


def _add_demo(sub: Any) -> None:
    p = sub.add_parser(
        "demo",
        help="run an example of the note end to end and print the comparison table",
        description="Design the note's example with every method (the note's printed "
        "controllers, our Tustin baseline, the Loewner design on the note's target and on "
        "the aliasing-aware one, and the convex/nonlinear refinements when available), "
        "simulate the hybrid loops and print the comparison table.",
    )
    p.add_argument("example", nargs="?", default="dc-motor", choices=sorted(EXAMPLE_ORDERS))
    _out_argument(p, _REPORT_FILES)
    p.set_defaults(func=_cmd_demo)


def _add_design(sub: Any) -> None:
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
        choices=design_methods(),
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
    _grid_argument(
        p,
        None,
        "target grid: N data frequencies log-spread below 0.95 π/T (default: all data "
        "for the note's formula when they stay below Nyquist, else 50)",
    )
    _out_argument(p, _REPORT_FILES)
    p.set_defaults(func=_cmd_design)


def _add_sweep(sub: Any) -> None:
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
        help="comma-separated labels among " + ", ".join(SWEEP),
    )
    _grid_argument(p, 50, "target grid size at each period (default 50)")
    _out_argument(p, "sweep.json and sweep.png")
    p.set_defaults(func=_cmd_sweep)


def build_parser() -> argparse.ArgumentParser:
    """The ``hlddc`` argument parser (subcommands demo, design, sweep).

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = _Parser(
        prog="hlddc",
        description="Hybrid Loewner data-driven design of digital controllers: from "
        "frequency-response data of a continuous plant, a reference model M and a "
        "sampling period T, a discrete controller whose sampled-data loop behaves like M.",
        epilog="Errors are one line on stderr and exit code 2; HLDDC_TRACEBACK=1 shows "
        "the traceback.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_demo(sub)
    _add_design(sub)
    _add_sweep(sub)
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
