"""Accuracy and cost of the data-only tracking-ISE predictor (issue 13), one run.

``tracking_ise(data, M, K)`` (hlddc_opt.tracking: no plant model) against the exact
step-tracking ISE of the hybrid loop, ``evaluate(plant, M, K, t_final).ise`` (exact
sampled-data simulation, horizon 100 s for the DC motor and 40 s for the flexible
transmission; the change to twice the horizon is printed), for both examples of the
note and five controllers each with an exact integrator (catalogue routes ``tustin``,
``note-loewner``, ``exact-loewner``, ``exact-convex-relative``,
``exact-nonlinear-relative``; designs on the measured data of the other benchmarks,
2000 log-spaced points in [0.01, 1e4] rad/s).

Data settings:

* ``grid``: the prototype's data, on the folded frequencies themselves
  (``tracking_grid``, nothing interpolated): DC motor 20 points per Nyquist band to 5x
  Nyquist, 50 to 10x, 50 to Nyquist only (the point at Nyquist added: the predictor
  needs data reaching it); flexible transmission the same reaches with the automatic
  number of base points (its resonance needs ~590 per band).
* ``measured``: log-spaced, 250 points per decade from 0.01 rad/s to 1, 3, 5, 10x
  Nyquist, automatic base grid.

Also: the evaluation cost (``TrackingObjective.ise`` on precomputed ``T_u``, ``value``
from a controller, ``from_data``, ``tracking_ise``), the pointwise lower bound, and
the ZOH ``P_d`` in place of ``P_d⁻`` on the biproper plant.

Run:  .venv/bin/python benchmarks/tracking_accuracy.py
Writes benchmarks/results/tracking_accuracy.json.
"""

from __future__ import annotations

import platform
import sys
import time
import warnings
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path

import control as ct
import numpy as np

import hlddc_opt as ho
from hlddc_opt._json import dumps, versions
from hlddc_opt._models import discrete_response
from hlddc_opt.studies import catalogue
from hlddc_opt.tracking import (
    TrackingAccuracyWarning,
    TrackingObjective,
    tracking_grid,
    tracking_ise,
)

RESULTS = Path(__file__).resolve().parent / "results"
ROUTES = (
    "tustin",
    "note-loewner",
    "exact-loewner",
    "exact-convex-relative",
    "exact-nonlinear-relative",
)
CASES = {
    "dc-motor": {"example": ho.examples.dc_motor, "horizon": 100.0, "grid_base": (20, 50, 50)},
    "flexible-transmission": {
        "example": ho.examples.flexible_transmission,
        "horizon": 40.0,
        "grid_base": (None, None, None),  # None: the automatic base grid of the data
    },
}
#: The prototype's rows (issue 13): reach in multiples of Nyquist, worst error there
PROTOTYPE = {5.0: "0.9 %", 10.0: "0.05 %", 1.0: "24-47 %"}


def controllers(ex, order: int, measured: ho.FrequencyData) -> dict:
    """The five routes' controllers (those with an exact integrator)."""
    out = {}
    for label in ROUTES:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = catalogue.build_example(catalogue.route(label), ex, order, measured)
        K = res if isinstance(res, ct.LTI) else res.controller
        if np.min(np.abs(np.atleast_1d(ct.poles(K)) - 1.0)) <= 1e-6:
            out[label] = K
        else:
            print(f"  (skipped {label}: no exact integrator)")
    return out


def settings(ex, measured: ho.FrequencyData, grid_base: tuple) -> list[dict]:
    """The data settings of the module docs."""
    T, wn = ex.sampling_time, np.pi / ex.sampling_time
    auto = TrackingObjective.from_data(measured, ex.reference, T, loop=False).n_base
    out = []
    for reach, n in zip((5.0, 10.0, 1.0), grid_base, strict=True):
        n = auto if n is None else n
        w = tracking_grid(T, n, reach * wn)
        if reach == 1.0:
            w = np.r_[w, wn]  # the predictor needs data reaching Nyquist
        data = ho.FrequencyData.from_model(ex.plant, w)
        label = f"grid {reach:g}x, {n}/band"
        out.append({"label": label, "kind": "grid", "reach": reach, "data": data, "n_base": n})
    for reach in (1.0, 3.0, 5.0, 10.0):
        top = reach * wn
        w = np.logspace(-2, np.log10(top), int(250 * np.log10(top / 1e-2)))
        data = ho.FrequencyData.from_model(ex.plant, w)
        label = f"measured {reach:g}x, N={w.size}"
        out.append(
            {"label": label, "kind": "measured", "reach": reach, "data": data, "n_base": None}
        )
    return out


def predict(setting: dict, ex, K) -> dict:
    """One prediction, timed, with the warnings it raised."""
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TrackingAccuracyWarning)
        pred = tracking_ise(setting["data"], ex.reference, K, n_base=setting["n_base"])
    return {
        "prediction": pred,
        "seconds": time.perf_counter() - t0,
        "warned": any(issubclass(w.category, TrackingAccuracyWarning) for w in caught),
    }


def cost(ex, measured: ho.FrequencyData, K, repeat: int = 2000) -> dict:
    """Wall-clock costs (median of repeats) of the objective's evaluations."""

    def per_call(f, n):
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(n):
                f()
            times.append((time.perf_counter() - t0) / n)
        return float(np.median(times))

    T = ex.sampling_time
    out = {}
    obj = TrackingObjective.from_data(measured, ex.reference, T, loop=False)
    tu = obj.response(K)
    out["n_base"] = obj.n_base
    out["ise_us"] = 1e6 * per_call(lambda: obj.ise(tu), repeat)
    out["value_us"] = 1e6 * per_call(lambda: obj.value(K), repeat // 10)
    out["from_data_s"] = per_call(
        lambda: TrackingObjective.from_data(measured, ex.reference, T, loop=False), 1
    )
    out["from_data_with_loop_s"] = per_call(
        lambda: TrackingObjective.from_data(measured, ex.reference, T), 1
    )
    out["tracking_ise_s"] = per_call(lambda: tracking_ise(measured, ex.reference, K), 1)
    return out


def run_case(name: str, spec: dict) -> dict:
    ex = spec["example"]()
    order = catalogue.EXAMPLE_ORDERS[name]
    measured = ex.measured_data(2000)
    T = ex.sampling_time
    print(f"\n== {name}: T = {T}, order {order} ==")
    ks = controllers(ex, order, measured)
    exact, drift = {}, 0.0
    for label, K in ks.items():
        exact[label] = ho.evaluate(ex.plant, ex.reference, K, t_final=spec["horizon"]).ise
        longer = ho.evaluate(ex.plant, ex.reference, K, t_final=2 * spec["horizon"]).ise
        drift = max(drift, abs(longer / exact[label] - 1))
    print(f"exact ISE (evaluate, {spec['horizon']:g} s; change to twice that <= {drift:.1e}):")
    for label in ks:
        print(f"  {label:14s} {exact[label]:.6e}")
    rows, summary = [], []
    for s in settings(ex, measured, spec["grid_base"]):
        errs, accs, warned = [], [], False
        for label, K in ks.items():
            r = predict(s, ex, K)
            p = r["prediction"]
            err = p.ise / exact[label] - 1
            errs.append(abs(err))
            accs.append(p.accuracy)
            warned |= r["warned"]
            rows.append(
                {
                    "setting": s["label"],
                    "controller": label,
                    "exact": exact[label],
                    "relative_error": err,
                    "seconds": r["seconds"],
                    "warned": r["warned"],
                    **p.to_dict(),
                }
            )
        conservative = sum(e <= a for e, a in zip(errs, accs, strict=True))
        summary.append(
            {
                "setting": s["label"],
                "kind": s["kind"],
                "reach": s["reach"],
                "points": s["data"].nfreq,
                "n_base": rows[-1]["n_base"],
                "worst_error": max(errs),
                "largest_accuracy_estimate": max(accs),
                "error_within_estimate": f"{conservative}/{len(errs)}",
                "warned": warned,
            }
        )
    print(f"\n{'data':28s} {'n_base':>6s} {'worst |err|':>11s} {'max est.':>9s} "
          f"{'err<=est':>8s} {'warned':>6s}  prototype")  # fmt: skip
    for r in summary:
        proto = PROTOTYPE.get(r["reach"], "") if r["kind"] == "grid" and name == "dc-motor" else ""
        print(
            f"{r['setting']:28s} {r['n_base']:6d} {r['worst_error']:11.2e} "
            f"{r['largest_accuracy_estimate']:9.2e} {r['error_within_estimate']:>8s} "
            f"{r['warned']!s:>6s}  {proto}"
        )
    print("\nper controller, data to 5x Nyquist (relative error / accuracy estimate):")
    for r in rows:
        if "5x" in r["setting"]:
            print(f"  {r['setting']:28s} {r['controller']:14s} {r['relative_error']:+.2e} / "
                  f"{r['accuracy']:.2e}")  # fmt: skip
    first = next(iter(ks.values()))
    obj = TrackingObjective.from_data(measured, ex.reference, T, loop=False)
    zoh = discrete_response(ct.c2d(ex.plant, T, "zoh"), obj.omega)[0, 0]
    zoh_error = replace(obj, plant=zoh).value(first) / exact[next(iter(ks))] - 1
    c = cost(ex, measured, first)
    print(
        f"\nlower bound (pointwise, non-causal): {obj.lower_bound:.4e}; "
        f"ZOH P_d in place of P_d⁻: ISE off by {zoh_error:+.2%}"
    )
    print(
        f"cost (n_base {c['n_base']}): ise(T_u) {c['ise_us']:.1f} µs, value(K) "
        f"{c['value_us']:.0f} µs, from_data {c['from_data_s'] * 1e3:.0f} ms "
        f"({c['from_data_with_loop_s'] * 1e3:.0f} ms with the loop plant), tracking_ise "
        f"{c['tracking_ise_s'] * 1e3:.0f} ms"
    )
    return {
        "sampling_time": T,
        "order": order,
        "horizon": spec["horizon"],
        "horizon_change": drift,
        "exact": exact,
        "summary": summary,
        "rows": rows,
        "lower_bound": obj.lower_bound,
        "zoh_plant_error": zoh_error,
        "cost": c,
    }


def main() -> int:
    RESULTS.mkdir(parents=True, exist_ok=True)
    report = {
        "script": "benchmarks/tracking_accuracy.py",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "machine": platform.platform(),
        "versions": versions(),
        "prototype": PROTOTYPE,
        "cases": {name: run_case(name, spec) for name, spec in CASES.items()},
    }
    checks = []
    for name, case in report["cases"].items():
        five = [r for r in case["summary"] if r["reach"] == 5.0]
        worst = max(r["worst_error"] for r in five)
        checks.append((f"{name}: within 1 % with data to 5x Nyquist", worst < 1e-2, worst))
    print("\n== checks ==")
    for claim, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {claim}: worst {value:.2e}")
    report["checks"] = [{"claim": c, "holds": ok, "measured": v} for c, ok, v in checks]
    out = RESULTS / "tracking_accuracy.json"
    out.write_text(dumps(report, indent=1))
    print(f"\nwrote {out.relative_to(RESULTS.parent.parent)}")
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
