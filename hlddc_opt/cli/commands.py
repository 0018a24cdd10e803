"""The commands of ``hlddc``: what each subcommand does once its arguments are parsed.

:mod:`hlddc_opt.cli` builds the parser and runs :func:`hlddc_opt.cli.main`; the
commands here read the inputs, design, assess, print and write: ``demo``, ``sweep``,
``estimate`` and ``samples`` here, ``design`` in :mod:`hlddc_opt.cli.design_command`
(re-exported), their inputs in :mod:`hlddc_opt.cli.inputs`, what they share in
:mod:`hlddc_opt.cli.errors` and :mod:`hlddc_opt.cli.output` (``--out``, ``--export``).
The numerical modules load python-control, the solvers and matplotlib, so each command
imports them when it runs and ``hlddc --help`` stays fast.
"""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path
from typing import Any

from ..studies.catalogue import SWEEP
from .design_command import cmd_design
from .errors import INPUT_ERRORS, RUN_ERRORS, CLIError, exc_line
from .inputs import _Inputs, _inputs, _print_data, _reference
from .output import EXPORT_KINDS, check_export, check_out, clear_out, print_export, print_files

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

    check_export(args)
    earlier = check_out(args)
    ex = EXAMPLES[args.example]()
    print(f"{ex.description}; T = {ex.sampling_time} s; order {DEMO_ORDERS[args.example]}")
    run = run_demo(args.example)
    print(comparison_table(run.assessments, run.targets))
    if args.out:
        clear_out(args, earlier)
        print_files(write_demo_report(run, args.out))
    if args.export:
        label, files = export_best_design(run, args.out, args.export)
        print_export(args, label, files, " (the lowest ISE of the stable designs)")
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

    earlier = check_out(args)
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
        clear_out(args, earlier)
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
