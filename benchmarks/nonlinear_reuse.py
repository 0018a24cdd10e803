"""The nonlinear route's program re-solved across designs (issue 21), against a build per design.

The SISO and several-plant IPOPT programs take their data as CasADi parameters and are
kept for the latest ``hlddc_opt.refine.ipopt.CACHE_SIZE`` structures: a design whose
program has the structure and data shapes of a recent one re-solves it. Here each
workload runs in this process twice per round, with the cache (``CACHE_SIZE`` = 8 kept) and
without (0 kept: a build per design, the code before), the order alternating over
``--repeat`` rounds; the figure is the best round of each. Workloads (``method=
"nonlinear"``, the default options otherwise):

* 20 noisy draws (1 %, complex Gaussian, relative) of the DC motor, 600 points, order 2;
* 10 noisy draws of the flexible transmission, 500 points, order 4 (the target grid's
  size moves with the draw: few programs have the same shapes);
* 10 designs of the DC motor from one data set (600 points) with the references of 10
  bandwidths;
* 6 noisy draw pairs of the DC motor and a second load as one several-plant design;
* 6 designs of the quadruple tank (MIMO, 400 points, order 4), its gains scaled by
  0.97-1.03.

Per workload: the builds and re-solves with the cache, the time of the nonlinear step
(``solve_nonlinear``: the data, the build, IPOPT) and of the whole designs, each with and
without the cache and their ratio, and whether every controller is bitwise the same.
Checks (exit code 1 when one fails): every controller bitwise the same with and without
the cache; on the DC motor's draws, at least 15 of 20 designs re-solve a kept program
and the nonlinear step takes at most 0.8 times as long.

Usage: ``python benchmarks/nonlinear_reuse.py [--repeat N] [--rows a,b]``; writes
``benchmarks/results/nonlinear_reuse.json`` (``--output``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from datetime import UTC, datetime
from pathlib import Path

import control as ct
import numpy as np

import hlddc_opt as ho
from hlddc_opt.refine import ipopt
from hlddc_opt.refine import mimo_nonlinear as mnl
from hlddc_opt.refine import nonlinear as nl

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "benchmarks" / "results"
NOISE = 0.01
#: checks on the DC motor's draws: re-solves at least, nonlinear-step time ratio at most
MIN_RESOLVES, MAX_RATIO = 15, 0.8


def _noisy(data: ho.FrequencyData, seed: int) -> ho.FrequencyData:
    rng = np.random.default_rng(seed)
    e = (rng.standard_normal(data.nfreq) + 1j * rng.standard_normal(data.nfreq)) / np.sqrt(2)
    return data.with_response(data.siso * (1 + NOISE * e))


def _second_load(dc) -> ct.TransferFunction:
    """The DC motor, its mechanical time constant scaled by 0.8 (tests/refine/test_robust.py)."""
    num, den = dc.plant.num[0][0], dc.plant.den[0][0]
    return ct.tf(num, [den[0] * 0.8, den[1] * np.sqrt(0.8), den[2]])


def workloads() -> dict:
    """name -> list of (data, reference, T, order) of the designs."""
    dc, fx = ho.examples.dc_motor(), ho.examples.flexible_transmission()
    d600, f500 = dc.measured_data(600), fx.measured_data(500)
    T = dc.sampling_time
    # the reference's bandwidth scaled (its poles and zeros by the same factor)
    m = ct.tf(dc.reference)
    refs = []
    for k in np.linspace(0.8, 1.25, 10):
        num, den = m.num[0][0], m.den[0][0]
        scale_n = k ** np.arange(num.size)
        scale_d = k ** np.arange(den.size)
        refs.append(ct.tf(num * scale_n[::-1] * k ** (den.size - num.size), den * scale_d[::-1]))
    grid = d600.omega
    second = ho.FrequencyData.from_model(_second_load(dc), grid)
    qt = ho.examples.quadruple_tank()
    tank = qt.measured_data(400)
    tank_reference, tank_t = qt.reference, qt.sampling_time
    return {
        "dc-motor draws": [(_noisy(d600, s), dc.reference, T, 2) for s in range(20)],
        "flexible draws": [
            (_noisy(f500, s), fx.reference, fx.sampling_time, 4) for s in range(10)
        ],
        "dc-motor references": [(d600, r, T, 2) for r in refs],
        "two plants draws": [
            ([_noisy(d600, s), _noisy(second, 100 + s)], dc.reference, T, 2) for s in range(6)
        ],
        "tank gains": [
            (tank.with_response(tank.response * g), tank_reference, tank_t, 4)
            for g in np.linspace(0.97, 1.03, 6)
        ],
    }


class _Meter:
    """Time in ``solve_nonlinear`` (SISO and MIMO) and the programs built."""

    def __init__(self) -> None:
        self.step, self.builds, self.solves = 0.0, 0, 0
        self._solves = {m: m.solve_nonlinear for m in (nl, mnl)}
        self._init = ipopt.Program.__init__

    def __enter__(self) -> _Meter:
        def timed(solve):
            def run(*args, **kwargs):
                t0 = time.perf_counter()
                try:
                    return solve(*args, **kwargs)
                finally:
                    self.step += time.perf_counter() - t0
                    self.solves += 1

            return run

        def init(program, *args, **kwargs):
            self.builds += 1
            self._init(program, *args, **kwargs)

        for module, solve in self._solves.items():
            module.solve_nonlinear = timed(solve)
        ipopt.Program.__init__ = init
        return self

    def __exit__(self, *exc) -> None:
        for module, solve in self._solves.items():
            module.solve_nonlinear = solve
        ipopt.Program.__init__ = self._init


def run(designs: list, cache: bool) -> dict:
    """The designs with or without the cache: times, builds, the controllers."""
    ipopt._PROGRAMS.clear()
    ipopt._PROGRAMS.size = ipopt.CACHE_SIZE if cache else 0
    coefficients = []
    with _Meter() as meter:
        t0 = time.perf_counter()
        for data, ref, T, order in designs:
            res = ho.design(data, ref, T, order=order, method="nonlinear")
            k = res.controller
            if isinstance(k, ct.StateSpace):
                parts = [np.ravel(m) for m in (k.A, k.B, k.C, k.D)]
            else:
                parts = [k.num[0][0], k.den[0][0]]
            coefficients.append(np.concatenate(parts))
        total = time.perf_counter() - t0
    ipopt._PROGRAMS.size = ipopt.CACHE_SIZE
    return {
        "total_s": total,
        "step_s": meter.step,
        "builds": meter.builds,
        "solves": meter.solves,
        "coefficients": coefficients,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="rounds (best is kept)")
    ap.add_argument("--rows", default="", help="comma-separated workload names")
    ap.add_argument("--output", type=Path, default=RESULTS / "nonlinear_reuse.json")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    # load the solvers, untimed
    dc = ho.examples.dc_motor()
    ho.design(dc.measured_data(300), dc.reference, dc.sampling_time, order=2, method="nonlinear")
    all_loads = workloads()
    names = [n for n in all_loads if not args.rows or n in args.rows.split(",")]
    rows, failures = [], []
    for name in names:
        runs: dict[bool, list] = {True: [], False: []}
        for r in range(args.repeat):
            for cache in (True, False) if r % 2 == 0 else (False, True):
                runs[cache].append(run(all_loads[name], cache))
        on = min(runs[True], key=lambda x: x["step_s"])
        off = min(runs[False], key=lambda x: x["step_s"])
        same = all(
            np.array_equal(a, b)
            for x in runs[True] + runs[False]
            for a, b in zip(x["coefficients"], off["coefficients"], strict=True)
        )
        row = {
            "workload": name,
            "designs": len(all_loads[name]),
            "solves": on["solves"],
            "builds": on["builds"],
            "resolves": on["solves"] - on["builds"],
            "step_cache_s": on["step_s"],
            "step_build_s": off["step_s"],
            "step_ratio": on["step_s"] / off["step_s"],
            "total_cache_s": min(x["total_s"] for x in runs[True]),
            "total_build_s": min(x["total_s"] for x in runs[False]),
            "bitwise_same": same,
        }
        row["total_ratio"] = row["total_cache_s"] / row["total_build_s"]
        rows.append(row)
        if not same:
            failures.append(f"{name}: a controller differs with the cache")
        if name == "dc-motor draws":
            if row["resolves"] < MIN_RESOLVES:
                failures.append(f"{name}: {row['resolves']} re-solves < {MIN_RESOLVES}")
            if row["step_ratio"] > MAX_RATIO:
                failures.append(f"{name}: step ratio {row['step_ratio']:.2f} > {MAX_RATIO}")
    head = ("workload", "designs", "builds", "re-solves", "step cache/build (s)", "ratio",
            "designs cache/build (s)", "ratio", "bitwise")  # fmt: skip
    print(" | ".join(head))
    for r in rows:
        print(
            f"{r['workload']} | {r['designs']} | {r['builds']} | {r['resolves']} | "
            f"{r['step_cache_s']:.2f}/{r['step_build_s']:.2f} | {r['step_ratio']:.2f} | "
            f"{r['total_cache_s']:.2f}/{r['total_build_s']:.2f} | {r['total_ratio']:.2f} | "
            f"{r['bitwise_same']}"
        )
    for f in failures:
        print("FAILED:", f)
    out = {
        "benchmark": "nonlinear_reuse",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "repeat": args.repeat,
        "rows": rows,
        "checks": {"min_resolves": MIN_RESOLVES, "max_step_ratio": MAX_RATIO},
        "failures": failures,
        "ok": not failures,
    }
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(out, indent=2) + "\n")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
