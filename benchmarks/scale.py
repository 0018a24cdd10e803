"""Scale (issue 11): the Loewner step and the design on 200 to 100 000 measured points.

For N = 200, 1000, 4000, 20 000 and 100 000 points of the DC-motor target (the note's
hybrid target ``Ψ = M/(P R (1 − M))`` on N log-spaced frequencies of
``[0.1, 0.95 π/T]``, T = 0.9 s), in one run:

* the Loewner step (:func:`hlddc_opt.adaptive.adaptive_fit`) and scipy's AAA
  (``scipy.interpolate.AAA``, the same data closed under conjugation) fitted on the
  even-numbered points, timed, with their largest relative error on the odd-numbered
  (held-out) points, and the ratio of the times (each the best of three calls);
* the full ``design`` (method ``loewner`` and ``convex``, exact target) from N measured
  points of the plant over ``[10⁻², 10⁴]`` rad/s, timed, with its peak memory (each
  design in a fresh process: the resident-set high-water mark of that process);
* at N <= 1000, the same design with the dense Loewner interpolant of every point
  (``interpolation="dense"``): the ISE of both controllers on the exact loop.

Usage: ``python benchmarks/scale.py`` (about a minute); writes
``benchmarks/results/scale.json``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from scipy.interpolate import AAA

import hlddc_opt as ho
from hlddc_opt._json import jsonable, versions
from hlddc_opt.adaptive import adaptive_fit

RESULTS = Path(__file__).resolve().parent / "results"
SIZES = (200, 1000, 4000, 20_000, 100_000)
T = 0.9
#: each fit is timed as the best of this many calls (the first pays the imports)
REPEAT = 3

#: one design in a fresh process; prints time, ISE and peak resident memory as JSON
_CHILD = """
import json, resource, sys, time, warnings
import hlddc_opt as ho
warnings.simplefilter("ignore")
n, method, interpolation = int(sys.argv[1]), sys.argv[2], sys.argv[3]
ex = ho.examples.dc_motor()
data = ex.measured_data(n)
t0 = time.perf_counter()
res = ho.design(data, ex.reference, ex.sampling_time, 2, method, aliasing="auto",
                reference_sampling="zoh", interpolation=interpolation)
dt = time.perf_counter() - t0
ev = ho.evaluate(ex.plant, ex.reference, res.controller)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux
print(json.dumps({"time": dt, "ise": ev.ise, "stable": bool(ev.stable), "peak_mib": peak,
                  "order": res.order}))
"""


def _target(n: int) -> ho.FrequencyData:
    ex = ho.examples.dc_motor()
    w = np.logspace(-1, np.log10(0.95 * np.pi / T), n)
    s = 1j * w
    psi = ex.reference(s) / (ex.plant(s) * ho.holder(s, T) * (1 - ex.reference(s)))
    return ho.FrequencyData(w, psi, T)


def _best_of(run, repeat: int = REPEAT):
    """The result of `run` and its best wall time over `repeat` calls (as ``timeit``)."""
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = run()
        best = min(best, time.perf_counter() - t0)
    return out, best


def loewner_vs_aaa(n: int) -> dict:
    """Both fits on the even points, errors on the odd ones."""
    tgt = _target(n)
    train, test = tgt.select(np.arange(n) % 2 == 0), tgt.select(np.arange(n) % 2 == 1)
    fit, t_loewner = _best_of(lambda: adaptive_fit(train))
    e_loewner = float(np.max(test.relative_error(fit.system)))
    z = np.concatenate([train.points, np.conj(train.points)])
    f = np.concatenate([train.siso, np.conj(train.siso)])
    aaa, t_aaa = _best_of(lambda: AAA(z, f))
    e_aaa = float(np.max(np.abs(aaa(test.points) - test.siso) / np.abs(test.siso)))
    return {
        "n": n,
        "loewner_time": t_loewner,
        "loewner_order": fit.order,
        "loewner_support": int(fit.support.size),
        "loewner_heldout_error": e_loewner,
        "aaa_time": t_aaa,
        "aaa_support": int(aaa.support_points.size),
        "aaa_heldout_error": e_aaa,
        "time_ratio": t_loewner / t_aaa,
    }


def design_in_child(n: int, method: str, interpolation: str = "adaptive") -> dict:
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, str(n), method, interpolation],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    rows = []
    for n in SIZES:
        row = loewner_vs_aaa(n)
        for method in ("loewner", "convex"):
            row[f"design_{method}"] = design_in_child(n, method)
        if n <= 1000:
            row["design_loewner_dense"] = design_in_child(n, "loewner", "dense")
        rows.append(row)
        print(f"N = {n} done", file=sys.stderr, flush=True)

    head = (
        f"{'N':>7} {'Loewner s':>9} {'AAA s':>8} {'ratio':>6} {'err L':>8} {'err AAA':>8} "
        f"{'design L s':>10} {'design C s':>10} {'peak MiB':>8} {'ISE L':>10} {'ISE dense':>10}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        dl, dc_ = r["design_loewner"], r["design_convex"]
        dense = r.get("design_loewner_dense")
        print(
            f"{r['n']:>7} {r['loewner_time']:9.3f} {r['aaa_time']:8.3f} {r['time_ratio']:6.2f} "
            f"{r['loewner_heldout_error']:8.1e} {r['aaa_heldout_error']:8.1e} "
            f"{dl['time']:10.2f} {dc_['time']:10.2f} "
            f"{max(dl['peak_mib'], dc_['peak_mib']):8.0f} {dl['ise']:10.4e} "
            + (f"{dense['ise']:10.4e}" if dense else f"{'-':>10}")
        )
    by_n = {r["n"]: r for r in rows}
    checks = []
    for n in (4000, 20_000):
        r = by_n[n]
        checks.append(
            (
                f"Loewner step <= 2x AAA at N = {n}, held-out error <= 1e-6",
                r["time_ratio"] <= 2.0 and r["loewner_heldout_error"] <= 1e-6,
                f"ratio {r['time_ratio']:.2f}, error {r['loewner_heldout_error']:.1e}",
            )
        )
    big = by_n[100_000]
    worst_t = max(big["design_loewner"]["time"], big["design_convex"]["time"])
    worst_m = max(big["design_loewner"]["peak_mib"], big["design_convex"]["peak_mib"])
    checks.append(
        (
            "design at N = 100 000 under 10 s and 2 GiB",
            worst_t < 10 and worst_m < 2048,
            f"{worst_t:.2f} s, {worst_m:.0f} MiB peak",
        )
    )
    for n in (200, 1000):
        a, d = by_n[n]["design_loewner"]["ise"], by_n[n]["design_loewner_dense"]["ise"]
        checks.append(
            (
                f"N = {n}: adaptive and dense Loewner designs agree (ISE within 1 %)",
                abs(a - d) <= 0.01 * d,
                f"{a:.5e} vs {d:.5e} ({abs(a - d) / d:.2%})",
            )
        )
    print("\n== checks ==")
    for name, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {name}: {value}")
    RESULTS.mkdir(exist_ok=True)
    doc = {
        "benchmark": "scale",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "versions": versions(),
        "sampling_time": T,
        "rows": rows,
        "checks": [{"claim": c, "ok": ok, "value": v} for c, ok, v in checks],
    }
    (RESULTS / "scale.json").write_text(json.dumps(jsonable(doc), indent=2) + "\n")
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
