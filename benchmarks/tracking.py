"""The tracking-optimal design (issue 13): every figure of the issue from one run.

* DC motor, T = 0.9 s, order 2: the tracking design's ISE (``evaluate``), its
  prediction from the data (``tracking_ise``) and its design time.
* Flexible transmission, T = 0.02 s, order 8: every route of the catalogue, the
  tracking design against all of them.
* Both sampling sweeps, 12 periods each (the periods of ``sampling_sweep.py``): the
  tracking design against every other method at every period.
* 2 % noise, 20 draws, data to 10x Nyquist (DC motor, as the issue's prototype; the
  flexible transmission reported as well): the true ISE of the tracking design from the
  noisy data against the noise-free one, and the stability of every loop.
* The predictor against ``evaluate``: 5 controllers x 2 examples, data to 5x Nyquist
  (``tracking_accuracy.run_case``).

Usage: ``python benchmarks/tracking.py [--workers N]``; writes
``benchmarks/results/tracking.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
import warnings
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

import hlddc_opt as ho
from hlddc_opt._json import jsonable, versions
from hlddc_opt.studies import catalogue
from hlddc_opt.studies.parallel import dask_executor

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sampling_sweep
import tracking_accuracy

RESULTS = Path(__file__).resolve().parent / "results"
SWEEP_METHODS = (
    "tustin",
    "exact-loewner",
    "exact-convex-relative",
    "exact-nonlinear-relative",
    "exact-convex-mm",
    "exact-convex-tracking",
)
FLEX_ROUTES = (
    "tustin",
    "note-loewner",
    "exact-loewner",
    "note-convex",
    "exact-convex-relative",
    "exact-nonlinear-relative",
    "exact-convex-mm",
    "exact-nonlinear-mm",
    "default",
    "exact-convex-tracking",
    "exact-nonlinear-tracking",
)


def dc_motor() -> dict:
    ex = ho.examples.dc_motor()
    data = ex.measured_data(2000)
    out = {}
    for method in ("convex", "nonlinear"):
        t0 = time.perf_counter()
        res = ho.design(
            data, ex.reference, ex.sampling_time, order=2, method=method, objective="tracking"
        )
        dt = time.perf_counter() - t0
        ev = ho.evaluate(ex.plant, ex.reference, res.controller, t_final=100.0)
        pred = ho.tracking_ise(data, ex.reference, res.controller)
        out[method] = {
            "ise": ev.ise,
            "predicted": pred.ise,
            "accuracy": pred.accuracy,
            "time": dt,
            "stable": bool(ev.stable),
            "num": res.controller.num[0][0],
            "den": res.controller.den[0][0],
        }
    return out


def flexible() -> dict:
    ex = ho.examples.flexible_transmission()
    measured = ex.measured_data(2000)
    out = {}
    for label in FLEX_ROUTES:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            made = catalogue.build_example(catalogue.route(label), ex, 8, measured)
        k = getattr(made, "controller", made)
        ev = ho.evaluate(ex.plant, ex.reference, k)
        out[label] = {"ise": ev.ise, "stable": bool(ev.stable)}
    return out


def sweeps(executor) -> dict:
    out = {}
    for name, spec in sampling_sweep.CASES.items():
        ex = spec["example"]()
        result = ho.sampling_sweep(
            ex.measured_data(2000),
            ex.reference,
            spec["periods"],
            order=spec["order"],
            methods=SWEEP_METHODS,
            plant=ex.plant,
            grid_points=spec["grid_points"],
            grid_low=float(ex.omega[0]),
            progress=True,
            executor=executor,
        )
        out[name] = result
    return out


def noise(draws: int = 20, sigma: float = 0.02) -> dict:
    out = {}
    for name, make, order in (
        ("dc-motor", ho.examples.dc_motor, 2),
        ("flexible-transmission", ho.examples.flexible_transmission, 8),
    ):
        ex = make()
        top = 10 * np.pi / ex.sampling_time
        w = np.logspace(-2, np.log10(top), 1000)
        clean = ho.FrequencyData.from_model(ex.plant, w)
        base = ho.design(clean, ex.reference, ex.sampling_time, order=order, objective="tracking")
        ise0 = ho.evaluate(ex.plant, ex.reference, base.controller).ise
        rows = []
        for d in range(draws):
            rng = np.random.default_rng(7 + d)
            n = (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)) / np.sqrt(2)
            data = clean.with_response(clean.siso * (1 + sigma * n))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = ho.design(
                    data, ex.reference, ex.sampling_time, order=order, objective="tracking"
                )
            ev = ho.evaluate(ex.plant, ex.reference, res.controller)
            rows.append({"ise": ev.ise, "stable": bool(ev.stable), "ratio": ev.ise / ise0})
        ratios = np.array([r["ratio"] for r in rows])
        out[name] = {
            "noise_free_ise": ise0,
            "rows": rows,
            "mean_ratio": float(np.mean(ratios)),
            "worst_ratio": float(np.max(ratios)),
            "stable_rate": float(np.mean([r["stable"] for r in rows])),
        }
    return out


def accuracy() -> dict:
    out = {}
    for name, spec in tracking_accuracy.CASES.items():
        case = tracking_accuracy.run_case(name, spec)
        five = [s for s in case["summary"] if s["reach"] == 5.0]
        out[name] = {
            "worst_error_5x": max(s["worst_error"] for s in five),
            "settings": [s["setting"] for s in five],
            "controllers": len(case["exact"]),
        }
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=0, help="Dask workers for the sweeps")
    args = ap.parse_args(argv)
    dc, flex = dc_motor(), flexible()
    with contextlib.ExitStack() as stack:
        executor = stack.enter_context(dask_executor(args.workers)) if args.workers else None
        sw = sweeps(executor)
    nz, acc = noise(), accuracy()

    print("\nDC motor, T = 0.9 s, order 2, tracking objective:")
    for m, r in dc.items():
        print(
            f"  {m:<9} ISE {r['ise']:.5e} (predicted {r['predicted']:.5e}), "
            f"design {r['time']:.2f} s"
        )
    print("\nFlexible transmission, T = 0.02 s, order 8:")
    for label, r in sorted(flex.items(), key=lambda kv: kv[1]["ise"]):
        print(f"  {label:<26} ISE {r['ise']:.4e}  stable {r['stable']}")
    for name, result in sw.items():
        print(f"\nsweep {name}:")
        print(result.table())
    print("\n2 % noise, 20 draws, data to 10x Nyquist (tracking design):")
    for name, r in nz.items():
        print(
            f"  {name:<22} noise-free ISE {r['noise_free_ise']:.4e}, mean ratio "
            f"{r['mean_ratio']:.4f}, worst {r['worst_ratio']:.4f}, stable {r['stable_rate']:.0%}"
        )

    best_flex = min(flex, key=lambda k: flex[k]["ise"])
    checks = [
        (
            "DC motor: ISE <= 1.25e-3 (convex and nonlinear)",
            all(r["ise"] <= 1.25e-3 and r["stable"] for r in dc.values()),
            ", ".join(f"{m} {r['ise']:.5e}" for m, r in dc.items()),
        ),
        (
            "DC motor: tracking_ise agrees with evaluate to 1 %",
            all(abs(r["predicted"] / r["ise"] - 1) <= 0.01 for r in dc.values()),
            ", ".join(f"{m} {r['predicted'] / r['ise'] - 1:+.2e}" for m, r in dc.items()),
        ),
        (
            "DC motor: design time under 2 s",
            all(r["time"] < 2 for r in dc.values()),
            ", ".join(f"{m} {r['time']:.2f} s" for m, r in dc.items()),
        ),
        (
            "flexible transmission: a tracking design has the lowest ISE of all routes",
            best_flex in ("exact-convex-tracking", "exact-nonlinear-tracking", "default"),
            f"lowest: {best_flex} {flex[best_flex]['ise']:.4e}",
        ),
    ]
    for name, result in sw.items():
        ref = sampling_sweep.CASES[name]["example"]().reference
        found = sampling_sweep.checks(name, result, False, ref)
        checks += [c for c in found if "tracking design" in c[0]]
    dcn = nz["dc-motor"]
    checks.append(
        (
            "2 % noise (DC motor): mean ISE within 5 % of the noise-free design, 100 % stable",
            dcn["mean_ratio"] <= 1.05 and dcn["stable_rate"] == 1,
            f"mean ratio {dcn['mean_ratio']:.4f}, stable {dcn['stable_rate']:.0%}",
        )
    )
    checks.append(
        (
            "tracking_ise against evaluate: 5 controllers x 2 examples within 1 %, data "
            "to 5x Nyquist",
            all(a["worst_error_5x"] <= 0.01 for a in acc.values()),
            ", ".join(f"{n} worst {a['worst_error_5x']:.2e}" for n, a in acc.items()),
        )
    )
    print("\n== checks ==")
    for name, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {name}: {value}")
    RESULTS.mkdir(exist_ok=True)
    doc = {
        "benchmark": "tracking",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "versions": versions(),
        "dc_motor": dc,
        "flexible": flex,
        "sweeps": {k: v.to_dict() for k, v in sw.items()},
        "noise": nz,
        "accuracy": acc,
        "checks": [{"claim": c, "ok": ok, "value": v} for c, ok, v in checks],
    }
    (RESULTS / "tracking.json").write_text(json.dumps(jsonable(doc), indent=2) + "\n")
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
