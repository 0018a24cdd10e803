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
    ex = EXAMPLES[args.example]()
    print(f"{ex.description}; T = {ex.sampling_time} s; order {DEMO_ORDERS[args.example]}")
    run = run_demo(args.example)
    print(comparison_table(run.assessments, run.targets))
    if args.out:
        _print_files(write_demo_report(run, args.out))
    if args.export:
        label, files = export_best_design(run, args.out, args.export)
        _print_export(args, label, files, " (the lowest ISE of the stable designs)")
    return 0


# ==================================================================== design
def _read_inputs(args: argparse.Namespace) -> tuple[FrequencyData, ct.LTI, ct.LTI | None]:
    # python-control is loaded by the parsers: imported when a command runs
    from ..io import read_frequency_data
    from ..samples import resolve
    from ..specs import parse_plant, parse_reference

    data = read_frequency_data(resolve(args.data), units=args.units)  # or sample:NAME
    p, m = data.shape
    if p != m:
        raise CLIError(
            f"{args.data}: the data are {p}x{m} ({p} outputs, {m} inputs); the command line "
            "designs for square plants only (as many inputs as outputs)."
        )
    if p > 1 and getattr(args, "export", None) and "sos" in args.export:
        raise CLIError(
            f"--export sos: second-order sections are a SISO form; the {p}x{p} controller "
            "is exported as its state space (--export c,json)."
        )
    reference = parse_reference(args.reference, size=p)
    plant = parse_plant(args.plant_model, size=p) if args.plant_model else None
    return data, reference, plant


def _design_route(args: argparse.Namespace) -> Route:
    """The route asked for: method (None: design's default), target and options."""
    options: dict[str, Any] = {"target": args.target}
    if args.aliasing is not None:
        options["aliasing"] = args.aliasing
    if args.reference_sampling is not None:
        options["reference_sampling"] = args.reference_sampling
    method = args.method or ("loewner" if args.target == "note" else "default")
    if getattr(args, "denoise", None) is not None:
        options["denoise"] = {"auto": "auto", "on": True, "off": False}[args.denoise]
    if args.integrator is not None:
        if method == "loewner":
            if args.integrator != "auto":
                raise CLIError(
                    "--integrator on/off applies to refined designs (--method convex or "
                    "nonlinear); the Loewner route keeps the integrators the data show."
                )
        else:
            options["integrator"] = {"auto": "auto", "on": True, "off": False}[args.integrator]
    return Route(method, method, options)


def _label(res: DesignResult) -> str:
    """The design's row label: its target and method (``exact-convex``, ``note-loewner``)."""
    return ("exact-" if res.options["aliasing"] != 0 else "note-") + res.method


def _design_candidates(
    args: argparse.Namespace, data: FrequencyData, reference: ct.LTI, spec: Route
) -> tuple[DesignResult, list[Candidate]]:
    """The design asked for and the Tustin baseline (which may fail: then a row n/a)."""
    import numpy as np

    from ..analysis import Candidate
    from ..data import target_grid  # numerical modules: not for `--help`

    T, order = args.sampling_time, args.order
    grid = None if args.grid_points is None else target_grid(data, T, args.grid_points)
    try:
        res = build(spec, data, reference, T, order, grid=grid)
    except (ValueError, TypeError) as exc:
        raise CLIError(f"design failed: {exc_line(exc)}") from exc
    except NotImplementedError as exc:  # a method that does not handle MIMO data yet
        hint = " (MIMO data: --method loewner)" if not data.issiso else ""
        raise CLIError(f"design failed: {exc_line(exc)}{hint}") from exc
    label = "tustin (L-DDC)"
    try:
        k = build(route("tustin"), data, reference, T, order)
        if (k.noutputs, k.ninputs) != data.shape:
            raise ValueError(
                f"the baseline is {k.noutputs}x{k.ninputs} for {data.shape[0]}x{data.shape[1]} "
                "data"
            )
        tustin = Candidate(label=label, controller=k, kind="baseline")
    except (ValueError, NotImplementedError, np.linalg.LinAlgError) as exc:
        tustin = Candidate(label=label, failure=f"n/a ({exc_line(exc)})", kind="baseline")
    return res, [tustin, Candidate.from_result(_label(res), res)]


def _print_design(args: argparse.Namespace, data: FrequencyData, res: DesignResult) -> None:
    T = args.sampling_time
    o = res.options
    print(
        f"data: {args.data}, {data.nfreq} points in [{data.omega[0]:.4g}, "
        f"{data.omega[-1]:.4g}] rad/s; T = {T:g} s (Nyquist {math.pi / T:.4g} rad/s)"
    )
    objective = o.get("objective") or (f"weight {o['weight']}" if "weight" in o else "")
    print(
        f"design: method {res.method}, order {res.order}, target on {res.target.nfreq} points "
        f"in [{res.target.omega[0]:.4g}, {res.target.omega[-1]:.4g}] rad/s, aliasing terms "
        f"{res.aliasing.aliasing}, reference sampling {o['reference_sampling']}"
        + (f", objective {objective}" if objective else "")
    )
    if res.order != args.order:
        print(f"note: the data support order {res.order} only (asked for {args.order}).")
    if res.denoise is not None and res.denoise.applied:
        print(
            f"data: noisy (relative residual {res.denoise.noise_level:.2g}); the design used "
            f"their order-{res.denoise.order} fit, the loop checks the data (--denoise off: "
            "the data as they are)"
        )


def _inputs(
    command: str, args: argparse.Namespace, data: FrequencyData, reference: ct.LTI
) -> dict:
    """What ``report.json`` / ``sweep.json`` record first of a command on a data file."""
    from ..report import data_summary, model_summary  # python-control: not for `--help`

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
    from ..report import model_summary  # python-control: not for `--help`

    return {
        **_inputs("design", args, data, reference),
        "plant_model": None if plant is None else model_summary(plant),
        "sampling_time": args.sampling_time,
        "order": args.order,
        "method": res.method,
        "target": args.target,
        "integrator": args.integrator,
        "denoise": args.denoise,
        "aliasing": res.options["aliasing"],
        "reference_sampling": res.options["reference_sampling"],
        "grid_points": args.grid_points,
        "target_grid": {
            "points": int(res.target.nfreq),
            "band_rad_s": [float(res.target.omega[0]), float(res.target.omega[-1])],
        },
    }


def cmd_design(args: argparse.Namespace) -> int:
    """Run ``hlddc design``: the design asked for, the Tustin baseline, the table, the report.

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
    from ..report import comparison_table, write_report
    from .demo import AA_TARGET_TITLE, NOTE_TARGET_TITLE

    _check_export(args)
    data, reference, plant = _read_inputs(args)
    spec = _design_route(args)
    res, candidates = _design_candidates(args, data, reference, spec)
    exact = res.options["aliasing"] != 0 or res.options["reference_sampling"] == "zoh"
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
    if args.export:
        from ..report.write import write_controller_files

        meta = {"command": "design", "data_file": args.data, "reference_spec": args.reference}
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

    data, reference, plant = _read_inputs(args)
    if not data.issiso:
        raise CLIError(
            f"{args.data}: the data are {data.shape[0]}x{data.shape[1]}; hlddc sweep handles "
            "SISO data (hlddc design handles square MIMO data)."
        )
    periods = args.periods if args.periods is not None else args.period_range
    methods = args.methods or list(SWEEP)
    with contextlib.ExitStack() as stack:  # the Dask cluster is closed here, also on errors
        result = sampling_sweep(
            data,
            reference,
            periods,
            order=args.order,
            methods=methods,
            plant=plant,
            grid_points=args.grid_points,
            progress=True,
            executor=_sweep_executor(args, stack),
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
