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
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

import hlddc_opt as ho
from hlddc_opt import catalogue
from hlddc_opt._json import dumps, versions
from hlddc_opt.report.figures import plot_sweep, save_figure

RESULTS = Path(__file__).resolve().parent / "results"

CASES = {
    "dc-motor": {
        "example": ho.examples.dc_motor,
        "periods": np.round(np.linspace(0.1, 1.2, 12), 4),
        "order": catalogue.EXAMPLE_ORDERS["dc-motor"],
        "grid_points": 50,
        "claim_beats_tustin": True,  # issue: convex-aa beats Tustin at every T (DC motor)
    },
    "flexible-transmission": {
        "example": ho.examples.flexible_transmission,
        "periods": np.round(np.linspace(0.005, 0.06, 12), 4),
        "order": catalogue.EXAMPLE_ORDERS["flexible-transmission"],
        "grid_points": 200,
        "claim_beats_tustin": False,  # measured and reported, not claimed
    },
}


def checks(name: str, result: ho.SweepResult, claim: bool) -> list[tuple[str, bool | None, str]]:
    """The issue's claims on this sweep, measured."""
    out = []
    radius = 0.98
    for label in ("convex", "nonlinear", "convex-aa", "nonlinear-aa"):
        rows = result.select(label)
        if not rows:
            continue
        ok_rows = [r for r in rows if r.ok]
        stable = all(r.stable for r in ok_rows) and len(ok_rows) == len(rows)
        inside = all(r.free_pole_radius <= radius * (1 + 1e-9) for r in ok_rows)
        worst = max((r.free_pole_radius for r in ok_rows), default=math.nan)
        out.append(
            (
                f"{name}: {label} designed, stable and poles inside {radius} at every T",
                bool(stable and inside),
                f"{len(ok_rows)}/{len(rows)} designed, max free |p| {worst:.5f}, "
                f"max rho {max((r.spectral_radius for r in ok_rows), default=math.nan):.4f}",
            )
        )
    tus = {r.sampling_time: r for r in result.select("tustin")}
    cvx = {r.sampling_time: r for r in result.select("convex-aa")}
    if tus and cvx:
        ratios = [
            cvx[t].ise / tus[t].ise
            for t in cvx
            if cvx[t].ok and tus.get(t) is not None and tus[t].ok and tus[t].ise > 0
        ]
        beats = len(ratios) == len(cvx) and all(q < 1 for q in ratios)
        out.append(
            (
                f"{name}: convex-aa ISE below the Tustin baseline's at every T",
                bool(beats) if claim else None,
                f"ISE ratio convex-aa/tustin: max {max(ratios):.3g}, median "
                f"{np.median(ratios):.3g} over {len(ratios)} periods",
            )
        )
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 periods per case (smoke run)")
    parser.add_argument("--cases", default=",".join(CASES), help="comma-separated case names")
    args = parser.parse_args(argv)
    RESULTS.mkdir(parents=True, exist_ok=True)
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
        result = ho.sampling_sweep(
            data,
            ex.reference,
            periods,
            order=spec["order"],
            plant=ex.plant,
            grid_points=spec["grid_points"],
            grid_low=float(ex.omega[0]),
            progress=True,
        )
        elapsed = time.perf_counter() - t0
        print(f"\n== {name}: order {spec['order']}, {len(periods)} periods, {elapsed:.1f} s ==")
        print(result.table())
        png = save_figure(
            plot_sweep(result, title=f"{name} sweep"), RESULTS / f"sampling_sweep_{name}.png"
        )
        found = checks(name, result, spec["claim_beats_tustin"])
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
