"""Sampling-period study: every method at every T, for both examples of the note.

Plant data as a user measures them: 2000 log-spaced points in [0.01, 1e4] rad/s,
well beyond the Nyquist frequency of every period. Targets on the note's grids:
50 (DC motor) and 200 (flexible transmission) data frequencies log-spread in
[0.1, 0.95 π/T]. Methods: the Tustin baseline (L-DDC on the data thinned to 200
points, then Tustin), and Loewner / convex / nonlinear on the note's target and on
the aliasing-aware one ("-aa": exact discrete plant from the data, ZOH-sampled
reference). Loops are analysed exactly from the plant model.

Run:  .venv/bin/python benchmarks/sampling_sweep.py [--quick]

Writes benchmarks/results/sampling_sweep.json and sampling_sweep_<case>.png.

With ``--cluster`` it measures instead the same sweep run serially and on a local
Dask cluster (DC motor, 12 periods x tustin, exact-loewner, exact-convex-relative,
exact-nonlinear-relative, two worker processes of one thread each), checks that the rows
are identical and writes the wall times and the speed-up to benchmarks/results/sweep_cluster.json:

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/sampling_sweep.py --cluster
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import os
import platform
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

import hlddc_opt as ho
from hlddc_opt._json import dumps, versions
from hlddc_opt.report.figures import plot_sweep, save_figure
from hlddc_opt.studies import catalogue
from hlddc_opt.studies.parallel import dask_executor

RESULTS = Path(__file__).resolve().parent / "results"

CASES = {
    "dc-motor": {
        "example": ho.examples.dc_motor,
        "periods": np.round(np.linspace(0.1, 1.2, 12), 4),
        "order": catalogue.EXAMPLE_ORDERS["dc-motor"],
        "grid_points": 50,
        # issue: exact-convex-relative beats Tustin at every T (DC motor)
        "claim_beats_tustin": True,
    },
    "flexible-transmission": {
        "example": ho.examples.flexible_transmission,
        "periods": np.round(np.linspace(0.005, 0.06, 12), 4),
        "order": catalogue.EXAMPLE_ORDERS["flexible-transmission"],
        "grid_points": 200,
        "claim_beats_tustin": False,  # measured and reported, not claimed
    },
}


def checks(
    name: str, result: ho.SweepResult, claim: bool, reference=None
) -> list[tuple[str, bool | None, str]]:
    """The issues' claims on this sweep, measured."""
    out = []
    ref = ho.examples.dc_motor().reference if reference is None else reference
    slowest = float(np.min(np.abs(np.atleast_1d(ref.poles()))))
    for label in (
        "note-convex",
        "note-nonlinear",
        "exact-convex-relative",
        "exact-nonlinear-relative",
        "default",
        "exact-convex-tracking",
    ):
        rows = result.select(label)
        if not rows:
            continue
        ok_rows = [r for r in rows if r.ok]
        stable = all(r.stable for r in ok_rows) and len(ok_rows) == len(rows)
        # stability_radius="auto": e^{-σT}, σ = 0.02 × the reference's slowest pole
        inside = all(
            r.free_pole_radius <= np.exp(-0.02 * slowest * r.sampling_time) * (1 + 1e-9)
            for r in ok_rows
        )
        worst = max((r.free_pole_radius for r in ok_rows), default=math.nan)
        out.append(
            (
                f"{name}: {label} designed, stable and free poles inside e^(-σT) at every T",
                bool(stable and inside),
                f"{len(ok_rows)}/{len(rows)} designed, max free |p| {worst:.5f}, "
                f"max rho {max((r.spectral_radius for r in ok_rows), default=math.nan):.4f}",
            )
        )
    tus = {r.sampling_time: r for r in result.select("tustin")}
    cvx = {r.sampling_time: r for r in result.select("exact-convex-relative")}
    if tus and cvx:
        ratios = [
            cvx[t].ise / tus[t].ise
            for t in cvx
            if cvx[t].ok and tus.get(t) is not None and tus[t].ok and tus[t].ise > 0
        ]
        beats = len(ratios) == len(cvx) and all(q < 1 for q in ratios)
        out.append(
            (
                f"{name}: exact-convex-relative ISE below the Tustin baseline's at every T",
                bool(beats) if claim else None,
                f"ISE ratio exact-convex-relative/tustin: max {max(ratios):.3g}, median "
                f"{np.median(ratios):.3g} over {len(ratios)} periods",
            )
        )
    default = result.select("default")
    if default:
        worse = [
            r.sampling_time for r in default if not (r.ok and r.ise <= r.start_ise * (1 + 1e-9))
        ]
        out.append(
            (
                f"{name}: the default design's ISE <= its Loewner start's at every T",
                not worse,
                "at every period" if not worse else f"not at T = {worse}",
            )
        )
    track = {r.sampling_time: r for r in result.select("exact-convex-tracking")}
    if track:
        lost = []
        for r in result.rows:
            t = track.get(r.sampling_time)
            # "default" is the tracking design itself on these data (they reach 3x
            # Nyquist), on its own grid (the data below Nyquist) instead of the sweep's:
            # the ISE differs by up to 2 % (flexible transmission), either way
            rival = r.label not in ("exact-convex-tracking", "default") and r.ok and r.stable
            rival = rival and t is not None
            if rival and not (t.ok and t.stable and t.ise <= r.ise * (1 + 1e-6)):
                lost.append(f"{r.label}@{r.sampling_time:g}")
        unstable = [t for t, r in track.items() if not (r.ok and r.stable)]
        out.append(
            (
                f"{name}: the tracking design stable, lowest ISE of all other methods at every T",
                not lost and not unstable,
                "at every period"
                if not (lost or unstable)
                else f"unstable at {unstable}; beaten by {lost}",
            )
        )
    return out


#: The cluster comparison: the DC motor's 12 periods, these methods, 2 workers.
CLUSTER_METHODS = ("tustin", "exact-loewner", "exact-convex-relative", "exact-nonlinear-relative")


def row_differences(a: ho.SweepResult, b: ho.SweepResult) -> list[str]:
    """Fields that differ between the rows of two sweeps (``==`` on floats, NaN == NaN),
    the wall time of each design left out."""
    out = []
    if len(a.rows) != len(b.rows):
        return [f"{len(a.rows)} rows against {len(b.rows)}"]
    for k, (ra, rb) in enumerate(zip(a.rows, b.rows, strict=True)):
        da, db = dataclasses.asdict(ra), dataclasses.asdict(rb)
        for key in da:
            x, y = da[key], db[key]
            nan = isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
            if key != "design_time" and not nan and x != y:
                out.append(f"row {k} ({ra.sampling_time:g} {ra.label}) {key}: {x!r} != {y!r}")
    return out


def cluster_benchmark(workers: int = 2) -> dict:
    """The DC-motor sweep serially, then on a local Dask cluster of `workers` processes."""
    spec = CASES["dc-motor"]
    ex = spec["example"]()
    data = ex.measured_data(2000)
    kw = {
        "order": spec["order"],
        "methods": list(CLUSTER_METHODS),
        "plant": ex.plant,
        "grid_points": spec["grid_points"],
        "grid_low": float(ex.omega[0]),
    }
    periods = spec["periods"]
    load = [os.getloadavg()[0]]
    t0, c0 = time.perf_counter(), time.process_time()
    serial = ho.sampling_sweep(data, ex.reference, periods, **kw)
    serial_s, serial_cpu_s = time.perf_counter() - t0, time.process_time() - c0
    t0 = time.perf_counter()
    with dask_executor(workers) as pool:
        start_s = time.perf_counter() - t0
        t1 = time.perf_counter()
        cold = ho.sampling_sweep(data, ex.reference, periods, executor=pool, **kw)
        cold_s = time.perf_counter() - t1
        t1 = time.perf_counter()
        warm = ho.sampling_sweep(data, ex.reference, periods, executor=pool, **kw)
        warm_s = time.perf_counter() - t1
    load.append(os.getloadavg()[0])
    diffs = row_differences(serial, cold) + row_differences(serial, warm)
    return {
        "case": "dc-motor",
        "periods": [float(t) for t in periods],
        "methods": list(CLUSTER_METHODS),
        "data_points": data.nfreq,
        "tasks": len(serial.rows),
        "workers": workers,
        "threads_per_worker": 1,
        "openblas_num_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "load_average_1min": load,
        "serial_s": serial_s,
        # CPU time of the serial run: below its wall time when other processes took the cores
        "serial_cpu_s": serial_cpu_s,
        "cluster_start_s": start_s,
        "cluster_first_sweep_s": cold_s,
        "cluster_second_sweep_s": warm_s,
        "speedup_first_sweep": serial_s / cold_s,
        "speedup_second_sweep": serial_s / warm_s,
        "speedup_with_start": serial_s / (start_s + cold_s),
        "design_time_sum_s": sum(r.design_time for r in serial.rows),
        "rows_identical": not diffs,
        "differences": diffs,
    }


def print_cluster(res: dict) -> None:
    """The cluster comparison as a table."""
    print(
        f"\n== {res['case']}: {len(res['periods'])} periods x {len(res['methods'])} methods = "
        f"{res['tasks']} designs, {res['workers']} Dask workers (1 thread each) =="
    )
    rows = [
        ("serial (this process)", res["serial_s"], 1.0),
        ("cluster start", res["cluster_start_s"], math.nan),
        ("cluster, 1st sweep (workers import)", res["cluster_first_sweep_s"],
         res["speedup_first_sweep"]),
        ("cluster, 2nd sweep", res["cluster_second_sweep_s"], res["speedup_second_sweep"]),
        ("cluster start + 1st sweep", res["cluster_start_s"] + res["cluster_first_sweep_s"],
         res["speedup_with_start"]),
    ]  # fmt: skip
    print(f"{'run':<38} {'wall s':>8} {'speed-up':>9}")
    for name, wall, up in rows:
        print(f"{name:<38} {wall:8.2f} {'-' if math.isnan(up) else f'{up:.2f}':>9}")
    print(
        f"rows identical to the serial run: {'yes' if res['rows_identical'] else 'NO'}; "
        f"OPENBLAS_NUM_THREADS={res['openblas_num_threads']}; serial CPU time "
        f"{res['serial_cpu_s']:.2f} s; "
        f"1-min load average before/after {res['load_average_1min'][0]:.2f}/"
        f"{res['load_average_1min'][1]:.2f}"
    )
    for d in res["differences"][:10]:
        print("  " + d)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 periods per case (smoke run)")
    parser.add_argument("--cases", default=",".join(CASES), help="comma-separated case names")
    parser.add_argument(
        "--cluster",
        action="store_true",
        help="only the serial vs Dask-cluster comparison (writes sweep_cluster.json)",
    )
    parser.add_argument(
        "--workers", type=int, default=2, help="local Dask workers (default 2; 0: serial)"
    )
    args = parser.parse_args(argv)
    RESULTS.mkdir(parents=True, exist_ok=True)
    if args.cluster:
        res = cluster_benchmark(args.workers)
        print_cluster(res)
        out = RESULTS / "sweep_cluster.json"
        doc = {
            "script": "benchmarks/sampling_sweep.py --cluster",
            "date": datetime.now(UTC).isoformat(timespec="seconds"),
            "machine": platform.platform(),
            "cpus": os.cpu_count(),
            "versions": versions(),
            **res,
        }
        out.write_text(dumps(doc, indent=1))
        print(f"\nwrote {out.relative_to(RESULTS.parent.parent)}")
        return 0 if res["rows_identical"] else 1
    report: dict = {
        "script": "benchmarks/sampling_sweep.py",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "machine": platform.platform(),
        "versions": versions(),
        "cases": {},
    }
    all_checks = []
    for name in args.cases.split(","):
        spec = CASES[name]
        ex = spec["example"]()
        periods = (
            spec["periods"][[0, len(spec["periods"]) // 2, -1]] if args.quick else spec["periods"]
        )
        data = ex.measured_data(2000)
        t0 = time.perf_counter()
        with contextlib.ExitStack() as stack:
            executor = stack.enter_context(dask_executor(args.workers)) if args.workers else None
            result = ho.sampling_sweep(
                data,
                ex.reference,
                periods,
                order=spec["order"],
                plant=ex.plant,
                grid_points=spec["grid_points"],
                grid_low=float(ex.omega[0]),
                progress=True,
                executor=executor,
            )
        elapsed = time.perf_counter() - t0
        print(f"\n== {name}: order {spec['order']}, {len(periods)} periods, {elapsed:.1f} s ==")
        print(result.table())
        png = save_figure(
            plot_sweep(result, title=f"{name} sweep"), RESULTS / f"sampling_sweep_{name}.png"
        )
        found = checks(name, result, spec["claim_beats_tustin"], ex.reference)
        all_checks += found
        report["cases"][name] = {
            "order": spec["order"],
            "grid_points": spec["grid_points"],
            "periods": [float(t) for t in periods],
            "data": {"points": data.nfreq, "band": [data.omega[0], data.omega[-1]]},
            "elapsed_s": elapsed,
            "figure": png.name,
            "checks": [{"claim": c, "holds": ok, "measured": m} for c, ok, m in found],
            **result.to_dict(),
        }
    print("\n== checks ==")
    for claim, ok, measured in all_checks:
        tag = "info" if ok is None else ("ok" if ok else "FAIL")
        print(f"[{tag}] {claim}: {measured}")
    suffix = "_quick" if args.quick else ""
    out = RESULTS / f"sampling_sweep{suffix}.json"
    out.write_text(dumps(report, indent=1))
    print(f"\nwrote {out.relative_to(RESULTS.parent.parent)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
