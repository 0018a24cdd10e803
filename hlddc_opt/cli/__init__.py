"""Command line: ``hlddc demo``, ``design``, ``sweep``, ``estimate`` and ``samples``.

Every subcommand has ``--help``. Any error (bad input, a failed design or
computation, any unexpected exception) is one line on stderr, ``hlddc: error:
...``, and exit code 2, never a traceback (``HLDDC_TRACEBACK=1`` shows one);
Ctrl-C is ``hlddc: error: interrupted``, exit code 130. Warnings of the toolbox
are printed as ``hlddc: warning: ...`` lines at the end of the run.

``--data sample:NAME`` reads a sample file of the package (``hlddc samples``,
:mod:`hlddc_opt.samples`). ``--export c,sos,json`` (with ``--out``) writes the
controller's files beside the report
(:func:`hlddc_opt.report.write.write_controller_files`); for ``demo``, those of
its best design (:func:`hlddc_opt.cli.demo.best_design`).

This module is argparse and :func:`main` only: the demo lives in
:mod:`hlddc_opt.cli.demo`, the designs in :mod:`hlddc_opt.studies.catalogue`, the tables and
files in :mod:`hlddc_opt.report`. Those load python-control, the solvers and
matplotlib, so each command imports them when it runs and ``hlddc --help`` stays
fast.

Examples
--------
::

    hlddc demo dc-motor --out report/
    hlddc design --data plant.csv --reference "second-order wn=1 zeta=1" \\
        --sampling-time 0.9 --order 2 --out report/
    hlddc design --data sample:dc-motor --reference "second-order wn=1 zeta=1" \\
        --sampling-time 0.9 --order 2 --out report/ --export c,sos,json
    hlddc sweep --data plant.csv --reference "[1]/[1, 2, 1]" --order 2 \\
        --period-range 0.1:1:5 --methods tustin,loewner,exact-loewner --out sweep/
    hlddc design --data sample:quadruple-tank \\
        --reference "diag(second-order wn=0.1 zeta=1)" --sampling-time 1 --order 4 \\
        --method loewner --out report/ --export c,json
    hlddc estimate --time-series exp.csv --sampling-time 1e-3 --periods 6 --out data.csv
    hlddc design --data exp.mat --reference "[1]/[1, 2, 1]" --sampling-time 0.9 --order 2
    hlddc design --data light.csv --data heavy.csv --reference "[1]/[1, 2, 1]" -T 0.9 \
        --order 2 --modulus-margin 0.5 --sensitivity-weight "[0.5, 0.05]/[1, 0.0005]"
    hlddc design --data unstable.csv --unstable-poles 1 --reference auto --bandwidth 4 \
        -T 0.1 --order 3

Several ``--data`` files are one plant each (loads, operating points): ``design`` gives
one controller for all of them (the worst case by default, ``--aggregate``), with the
table, the margins and the report per plant; ``--plant-model`` is then given once per
``--data``, in the same order. ``--out DIR`` refuses a directory holding an earlier
report or controller files unless ``--force`` (which removes them first), and
``estimate --out FILE`` an existing file.

Square MIMO data (an NPZ ``response`` of shape (p, p, N), or a CSV in long form
``omega,output,input,re,im``) need a p × p reference, ``diag(...)`` or
``matrix(...)`` (:mod:`hlddc_opt.specs`); ``hlddc design`` then designs a p × p
controller (``--method loewner``; the refined methods follow the API's
:func:`~hlddc_opt.design`), exported as its state space (``--export c,json``).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from .. import defaults
from ..studies.catalogue import EXAMPLE_ORDERS, SWEEP, design_methods
from .commands import (
    EXPORT_KINDS,
    INPUT_ERRORS,
    RUN_ERRORS,
    CLIError,
    cmd_demo,
    cmd_design,
    cmd_estimate,
    cmd_samples,
    cmd_sweep,
    exc_line,
    one_line,
)

__all__ = ["build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"hlddc: error: {one_line(message)} (see '{self.prog} --help')\n")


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


def _nonnegative_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {v}")
    return v


def _std_level(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a relative standard deviation (a number, e.g. 0.02), got {text!r}"
        ) from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return v


def _positive_number(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return v


def _modulus_margin(text: str) -> float | str:
    if text.strip().lower() == "auto":
        return "auto"
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected 'auto' or a margin min|1 + L| in [0, 1), got {text!r}"
        ) from None
    if not (math.isfinite(v) and 0 <= v < 1):
        raise argparse.ArgumentTypeError(f"must be 'auto' or in [0, 1), got {text!r}")
    return v


def _exports(text: str) -> list[str]:
    kinds = [p for p in (x.strip().lower() for x in text.split(",")) if p]
    bad = [k for k in kinds if k not in EXPORT_KINDS]
    if bad or not kinds:
        raise argparse.ArgumentTypeError(
            f"expected a comma-separated subset of {','.join(EXPORT_KINDS)}, got {text!r}"
            + (f" (unknown: {', '.join(bad)})" if bad else "")
        )
    return list(dict.fromkeys(kinds))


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
        action="append",
        metavar="FILE",
        help="plant frequency response: CSV (omega,re,im | omega,mag,phase_deg | freq_hz,...; "
        "an optional std column, read and used; '#' comments; square MIMO in long form "
        "omega,output,input,re,im), NPZ (arrays omega, response of shape (N,) or (p, p, N)) "
        "or MAT (w/Frequency, H/ResponseData, MATLAB's ny x nu x N); sample:NAME for a "
        "sample file of the package (hlddc samples). Repeat for several plants (loads, "
        "operating points): one controller for all of them",
    )
    p.add_argument(
        "--unstable-poles",
        type=_nonnegative_int,
        action="append",
        default=None,
        metavar="N",
        help="the plant's number of poles in the right half-plane (the loop checks count "
        "them); once for every --data, or once per --data in order",
    )
    p.add_argument(
        "--std",
        type=_std_level,
        action="append",
        default=None,
        metavar="LEVEL",
        help="relative standard deviation of the data (e.g. 0.02 for 2 %% noise), replacing "
        "the file's std column if it has one; once for every --data, or once per --data",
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
        "'second-order wn=1 zeta=1' or 'first-order tau=0.5' (proper and stable); for "
        "p x p data 'diag(S)' (S on every channel), 'diag(S1; S2)' or "
        "'matrix(S11; S12 | S21; S22)'; design: 'auto' with --bandwidth, a reference "
        "that meets the plant's interpolation conditions (hlddc_opt.admissible_reference: "
        "its RHP zeros, unstable poles, integrators)",
    )
    p.add_argument(
        "--order", required=True, type=_order, metavar="N", help="controller order (>= 1)"
    )
    p.add_argument(
        "--plant-model",
        metavar="SPEC",
        action="append",
        default=None,
        help="plant model (same syntax, need not be stable; matrix(...) for MIMO data): the "
        "hybrid loop is then simulated exactly (step response, ISE, overshoot ...); with "
        "several --data, once per --data in the same order",
    )


def _grid_argument(p: argparse.ArgumentParser, default: int | None, text: str) -> None:
    p.add_argument("--grid-points", type=_grid_points, default=default, metavar="N", help=text)


def _out_argument(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument(
        "--out",
        metavar="DIR",
        help=f"write {what}; a directory holding an earlier report or controller files is "
        "refused unless --force",
    )
    _force_argument(p, "--out DIR's earlier report and controller files")


def _force_argument(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--force", action="store_true", help=f"replace {what} (removed before writing)")


def _export_argument(p: argparse.ArgumentParser, which: str) -> None:
    p.add_argument(
        "--export",
        type=_exports,
        default=None,
        metavar="c,sos,json",
        help=f"write {which} into --out (required): controller.c (C99), controller_sos.csv "
        "(second-order sections, difference equation), controller.json (every form)",
    )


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
    _export_argument(p, "the best design's files (lowest ISE of the stable designs)")
    p.set_defaults(func=cmd_demo)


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
        default=None,
        help="loewner: the note's Algorithm 1; convex (default) or nonlinear: refined at "
        "fixed order under stability constraints (the API's defaults: see --target)",
    )
    p.add_argument(
        "--target",
        choices=("exact", "note"),
        default="exact",
        help="exact (default): the discrete plant from the data beyond Nyquist and the "
        "ZOH-sampled reference, refined on the loop's tracking error when the data reach "
        "3x Nyquist; note: the note's Algorithm 1 (P(jω)R(jω), M(jω), method loewner)",
    )
    p.add_argument(
        "--integrator",
        choices=("auto", "on", "off"),
        default=None,
        help="integral action of the refined controller (convex/nonlinear only)",
    )
    p.add_argument(
        "--denoise",
        choices=("auto", "on", "off"),
        default=None,
        help="replace the plant data by a rational fit when they are noisy: auto "
        "(default) when the fit's residual is white noise, on: always, off: never",
    )
    p.add_argument(
        "--aliasing",
        type=_aliasing,
        default=None,
        metavar="K|auto",
        help="alias terms of the discrete plant: 0 is the note's formula P(jω)R(jω); "
        "'auto' uses the data beyond Nyquist (default: from --target)",
    )
    p.add_argument(
        "--reference-sampling",
        choices=("note", "zoh"),
        default=None,
        help="M(jω) as in the note or the ZOH-sampled reference (default: from --target)",
    )
    _grid_argument(
        p,
        None,
        f"target grid: N data frequencies log-spread below {defaults.TARGET_BAND:g} π/T "
        f"(default: the data below it, at most {defaults.MAX_GRID} of them; one --data only)",
    )
    auto = p.add_argument_group("--reference auto")
    auto.add_argument(
        "--bandwidth",
        type=_positive_number,
        default=None,
        metavar="W",
        help="the admissible reference's bandwidth (rad/s): the natural frequency of its "
        "poles (above the plant's unstable poles)",
    )
    auto.add_argument(
        "--damping",
        type=_positive_number,
        default=None,
        metavar="Z",
        help="the damping of its dominant pole pair, in (0, 1] (default 1)",
    )
    bounds = p.add_argument_group(
        "hard bounds and margins (refined designs: --method convex or nonlinear), on every "
        "plant's loop up to Nyquist; met, or the design fails naming the bound"
    )
    for flag, what in (
        ("--sensitivity-weight", "W1: |W1 S| <= 1, S = 1/(1 + P_d K) (sensitivity)"),
        ("--control-weight", "W2: |W2 K S| <= 1 (control effort)"),
        ("--complementary-weight", "W3: |W3 T| <= 1, T = 1 - S (multiplicative uncertainty)"),
    ):
        bounds.add_argument(
            flag,
            default=None,
            metavar="W",
            help=f"{what}; a number (a constant weight) or a continuous model as for "
            "--reference, e.g. '[0.5, 0.05]/[1, 0.0005]' (need not be stable)",
        )
    bounds.add_argument(
        "--modulus-margin",
        type=_modulus_margin,
        default=None,
        metavar="auto|M",
        help="min |1 + L| >= M on every plant (a number is a hard bound; 0.5: the classical "
        "6 dB); auto (default): 0.5 where the stabilising start allows it",
    )
    bounds.add_argument(
        "--delay-margin",
        type=_positive_number,
        default=None,
        metavar="SECONDS",
        help="the loops stay stable with an extra input delay up to this many seconds",
    )
    bounds.add_argument(
        "--aggregate",
        choices=("worst", "mean"),
        default=None,
        help="several --data: minimise the worst plant's objective (default) or their mean",
    )
    _out_argument(p, _REPORT_FILES)
    _export_argument(p, "the controller's files")
    p.set_defaults(func=cmd_design)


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
    _grid_argument(
        p, defaults.SWEEP_GRID, f"target grid size at each period (default {defaults.SWEEP_GRID})"
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=_int_at_least(1),
        default=None,
        metavar="N",
        help="run the designs on a local Dask cluster of N worker processes, one thread "
        "each (default: one after the other in this process)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the designs on a running Dask cluster, e.g. tcp://10.0.0.5:8786",
    )
    _out_argument(p, "sweep.json and sweep.png")
    p.set_defaults(func=cmd_sweep)


def _feedthrough(text: str) -> float | str:
    if text.strip().lower() == "auto":
        return "auto"
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected 'auto' or the plant's feedthrough P(j∞) (a number), got {text!r}"
        ) from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return v


def _columns(text: str) -> list[str]:
    names = [p for p in (x.strip() for x in text.split(",")) if p]
    if not names:
        raise argparse.ArgumentTypeError("expected column names, comma-separated")
    return names


def _add_estimate(sub: Any) -> None:
    p = sub.add_parser(
        "estimate",
        help="frequency-response data (with a std column) from an experiment's time series",
        description="Estimate the plant's frequency response from the samples of an "
        "experiment: input u held at the sampling period, output y read at the same "
        "instants. With --periods: a periodic excitation (multisine), averaged over the "
        "periods after the transient ones; without: Welch's H1 estimate. With "
        "--excitation-column: a closed-loop experiment (the indirect estimate from the "
        "signal injected in the loop). The estimate is corrected to the continuous P(jω) "
        "for the hold, and written with its relative standard deviation per frequency.",
    )
    p.add_argument(
        "--time-series",
        required=True,
        action="append",
        metavar="FILE",
        help="the record: CSV with a header (e.g. t,u,y) or MAT-file (one variable per "
        "signal); repeat for several experiments (MIMO: one per input)",
    )
    p.add_argument(
        "--sampling-time",
        type=_positive_float,
        default=None,
        metavar="Ts",
        help="the experiment's sampling period (s); default: from a time column t/time or "
        "a MAT variable Ts (must agree if both)",
    )
    p.add_argument(
        "--input-column",
        type=_columns,
        default=["u"],
        metavar="NAMES",
        help="the plant input column(s), comma-separated for several inputs (default u)",
    )
    p.add_argument(
        "--output-column",
        type=_columns,
        default=["y"],
        metavar="NAMES",
        help="the plant output column(s) (default y)",
    )
    p.add_argument(
        "--excitation-column",
        type=_columns,
        default=None,
        metavar="NAMES",
        help="closed loop: the signal(s) injected in the loop (reference or added input)",
    )
    p.add_argument(
        "--periods",
        type=_int_at_least(2),
        default=None,
        metavar="P",
        help="periodic excitation: the number of periods in each record (whole periods)",
    )
    p.add_argument(
        "--transient",
        type=_int_at_least(0),
        default=1,
        metavar="N",
        help="periods dropped at the start of each record (default 1)",
    )
    p.add_argument(
        "--nperseg",
        type=_int_at_least(16),
        default=None,
        metavar="N",
        help="Welch (no --periods): segment length (default: about an eighth of the record)",
    )
    p.add_argument(
        "--feedthrough",
        type=_feedthrough,
        default="auto",
        metavar="auto|P_INF",
        help="the plant's feedthrough P(j∞) for the hold correction: auto (default: "
        "estimated when the data do not decay at the top of the band) or a number",
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        help="the frequency data: CSV (omega,re,im,std) or NPZ (by the extension); an "
        "existing file is refused unless --force",
    )
    _force_argument(p, "an existing --out file")
    p.set_defaults(func=cmd_estimate)


def _add_samples(sub: Any) -> None:
    p = sub.add_parser(
        "samples",
        help="list the sample data files shipped with the package",
        description="List the sample data files (--data sample:NAME reads one) with the "
        "command that designs from each; with NAME, print that file's path only.",
    )
    p.add_argument("name", nargs="?", default=None, metavar="NAME", help="a sample's name")
    p.set_defaults(func=cmd_samples)


def build_parser() -> argparse.ArgumentParser:
    """The ``hlddc`` argument parser (subcommands demo, design, sweep, estimate, samples).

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
        "the traceback. Sample data: 'hlddc samples', then --data sample:NAME.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_demo(sub)
    _add_design(sub)
    _add_sweep(sub)
    _add_estimate(sub)
    _add_samples(sub)
    return parser


# ====================================================================== main
def _error(message: str) -> None:
    sys.stderr.write(f"hlddc: error: {one_line(message)}\n")
    sys.stderr.flush()


def _describe(exc: Exception) -> str:
    """The one line that says what went wrong."""
    if isinstance(exc, KeyError):  # str(KeyError('x')) is only "'x'"
        return f"missing or unknown key {exc_line(exc)}"
    if isinstance(exc, (CLIError, *INPUT_ERRORS)):
        return exc_line(exc)
    if isinstance(exc, OSError):
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        return f"cannot write the output{where}: {exc.strerror or exc}"
    if isinstance(exc, MemoryError):
        return "out of memory: lower --order, the number of data points or the loop grid"
    what = "computation failed" if isinstance(exc, RUN_ERRORS) else "unexpected error (a bug?)"
    return f"{what}: {type(exc).__name__}: {exc_line(exc)}"


def _run(parser: argparse.ArgumentParser, argv: list[str] | None, debug: bool) -> int:
    """Parse and run the command: every exception is one line on stderr and exit code 2."""
    try:
        args = parser.parse_args(argv)
        return int(args.func(args))
    except SystemExit as exc:  # --help (0) and usage errors (2)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except KeyboardInterrupt:
        _error("interrupted")
        return 130
    except Exception as exc:  # the catch-all: never a traceback unless asked
        if debug:
            raise
        if isinstance(exc, BrokenPipeError):  # no second error when Python flushes stdout
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        _error(_describe(exc))
        return exc.code if isinstance(exc, CLIError) else 2


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hlddc`` console script; returns the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 130 when interrupted (Ctrl-C), 2 for any error: malformed
        input, a computation that failed or any unexpected exception, each as one
        line on stderr (``HLDDC_TRACEBACK=1`` raises it instead).
    """
    debug = os.environ.get("HLDDC_TRACEBACK", "") not in ("", "0")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = _run(build_parser(), None if argv is None else list(argv), debug)
    seen = set()
    for w in caught:
        line = f"{w.category.__name__}: {one_line(str(w.message))}"
        if line not in seen:
            seen.add(line)
            sys.stderr.write(f"hlddc: warning: {line}\n")
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
