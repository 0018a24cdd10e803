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

This module is the parser's subcommands and :func:`main` only: the option types are
in :mod:`hlddc_opt.cli.argtypes`, the options of ``design`` and ``estimate`` in
:mod:`hlddc_opt.cli.parser_design` and :mod:`hlddc_opt.cli.parser_estimate`, the demo in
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
import os
import sys
import warnings
from collections.abc import Sequence
from typing import Any

from .. import defaults
from ..studies.catalogue import EXAMPLE_ORDERS, SWEEP
from .argtypes import (
    _exports,
    _grid_points,
    _int_at_least,
    _methods,
    _nonnegative_int,
    _order,
    _period_range,
    _periods,
    _std_level,
)
from .commands import cmd_demo, cmd_design, cmd_estimate, cmd_samples, cmd_sweep
from .errors import INPUT_ERRORS, RUN_ERRORS, CLIError, exc_line, one_line
from .parser_design import (
    GRID_HELP,
    add_bound_options,
    add_reference_auto_options,
    add_route_options,
)
from .parser_estimate import add_estimate_options

__all__ = ["build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"hlddc: error: {one_line(message)} (see '{self.prog} --help')\n")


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
    add_route_options(p)
    _grid_argument(p, None, GRID_HELP)
    add_reference_auto_options(p)
    add_bound_options(p)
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
    add_estimate_options(p)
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
