"""The default path (issue 10): ``design(data, M, T, order=n)`` with no other argument.

On the note's two examples and nine more plants (lags, non-minimum phase, lightly
damped, integrating, a delay given as irrational data, ...), in one run: the default
design and the Tustin baseline (continuous L-DDC then Tustin) from the same measured
data, every loop analysed exactly with the plant model (``hlddc_opt.evaluate``), and
the default design's own Loewner start (``DesignResult.initial``) for the refinement
claim. Required: every default loop stable, its ISE no larger than Tustin's wherever
Tustin's loop is stable, and no larger than its start's.

Usage: ``python benchmarks/defaults.py``; writes ``benchmarks/results/defaults.json``.
"""

from __future__ import annotations

import json
import sys
import time
import warnings
from datetime import UTC, datetime
from pathlib import Path

import control as ct
import numpy as np

import hlddc_opt as ho
from hlddc_opt._json import jsonable, versions

RESULTS = Path(__file__).resolve().parent / "results"


def _tf(num, den):
    return ct.tf(num, den)


def _pade_delay(tau: float, n: int = 10) -> ct.TransferFunction:
    return ct.tf(*ct.pade(tau, n))


def cases() -> list[dict]:
    """``name, plant model (evaluation), data source, reference, T, order``."""
    dc, fx = ho.examples.dc_motor(), ho.examples.flexible_transmission()
    s = ct.tf("s")
    delay = 0.5
    out = [
        {
            "name": "dc-motor (note)",
            "plant": dc.plant,
            "reference": dc.reference,
            "T": 0.9,
            "order": 2,
        },
        {
            "name": "flexible transmission (note)",
            "plant": fx.plant,
            "reference": fx.reference,
            "T": 0.02,
            "order": 8,
        },
        {
            "name": "first-order lag",
            "plant": 1 / (s + 1),
            "reference": 1 / (0.5 * s + 1) ** 2,
            "T": 0.1,
            "order": 2,
        },
        {
            "name": "third-order lag",
            "plant": 1 / (s + 1) ** 3,
            "reference": 1 / (0.5 * s + 1) ** 3,
            "T": 0.2,
            "order": 3,
        },
        {
            "name": "non-minimum phase",
            "plant": (1 - s) / ((s + 1) * (2 * s + 1)),
            "reference": (1 - s) / (0.5 * s + 1) ** 2 / (s + 1),
            "T": 0.2,
            "order": 3,
        },
        {
            "name": "lightly damped (zeta 0.05)",
            "plant": 1 / (s**2 + 0.1 * s + 1),
            "reference": 1 / (0.7 * s + 1) ** 2,
            "T": 0.1,
            "order": 4,
        },
        {
            "name": "integrating",
            "plant": 1 / (s * (s + 1)),
            "reference": 1 / (s + 1) ** 2,
            "T": 0.2,
            "order": 2,
        },
        {
            "name": "delay 0.5 s (irrational data)",
            "plant": _pade_delay(delay) / (s + 1),
            "data_fn": lambda z: np.exp(-delay * z) / (z + 1),
            "reference": _pade_delay(delay, 1) / (0.5 * s + 1) ** 2,
            "T": 0.1,
            "order": 3,
        },
        {
            "name": "lead-lag",
            "plant": (s + 2) / ((s + 1) * (s + 3)),
            "reference": 1 / (0.3 * s + 1) ** 2,
            "T": 0.05,
            "order": 2,
        },
        {
            "name": "two resonant modes",
            "plant": 1 / ((s**2 + 0.4 * s + 1) * (s**2 + s + 4)),
            "reference": 1 / (s + 1) ** 3,
            "T": 0.1,
            "order": 4,
        },
        {
            "name": "fifth-order lag",
            "plant": 1 / (s + 1) ** 5,
            "reference": 1 / (1.5 * s + 1) ** 3,
            "T": 0.5,
            "order": 4,
        },
    ]
    return out


def measured(case: dict) -> ho.FrequencyData:
    """1500 log-spaced points from 10⁻³ rad/s to 50× the Nyquist frequency."""
    w = np.logspace(-3, np.log10(50 * np.pi / case["T"]), 1500)
    if "data_fn" in case:
        return ho.FrequencyData.from_model(case["data_fn"], w)
    return ho.FrequencyData.from_model(case["plant"], w)


def _evaluate(case: dict, k) -> dict:
    ev = ho.evaluate(case["plant"], case["reference"], k)
    return {
        "stable": bool(ev.stable),
        "ise": float(ev.ise),
        "rho": ev.spectral_radius,
        "overshoot": ev.overshoot,
    }


def run(case: dict) -> dict:
    data = measured(case)
    M, T, n = case["reference"], case["T"], case["order"]
    row = {"name": case["name"], "T": T, "order": n}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t0 = time.perf_counter()
        try:
            res = ho.design(data, M, T, order=n)
            row["default"] = _evaluate(case, res.controller)
            row["default"]["time"] = time.perf_counter() - t0
            row["default"]["choices"] = list(res.options.get("defaults", []))
            row["start"] = _evaluate(case, res.initial)
            pred = res.tracking
            row["default"]["predicted_ise"] = None if pred is None else pred.ise
        except Exception as exc:
            row["default"] = {"error": f"{type(exc).__name__}: {exc}".splitlines()[0][:200]}
        try:
            row["tustin"] = _evaluate(case, ho.tustin_baseline(data.thin(200), M, T, order=n))
        except Exception as exc:
            row["tustin"] = {"error": f"{type(exc).__name__}: {exc}".splitlines()[0][:200]}
    row["warnings"] = sorted({f"{w.category.__name__}: {str(w.message)[:90]}" for w in caught})
    return row


def main() -> int:
    rows = [run(c) for c in cases()]
    head = (
        f"{'plant':<30} {'T':>5} {'n':>2} {'default ISE':>12} {'start ISE':>11} "
        f"{'Tustin ISE':>11} {'ratio':>8} {'stable':>6} {'OS %':>6} {'time s':>6}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        d, t, s = r["default"], r["tustin"], r.get("start", {})
        ratio = d.get("ise", np.nan) / t["ise"] if t.get("stable") else np.nan
        print(
            f"{r['name']:<30} {r['T']:5.3g} {r['order']:>2} {d.get('ise', np.nan):12.4e} "
            f"{s.get('ise', np.nan):11.4e} {t.get('ise', np.nan):11.4e} {ratio:8.4f} "
            f"{d.get('stable', d.get('error', '-'))!s:>6} {d.get('overshoot', np.nan):6.2f} "
            f"{d.get('time', np.nan):6.2f}"
        )
    stable = [r for r in rows if r["default"].get("stable")]
    vs_tustin = [r for r in rows if r["tustin"].get("stable")]
    beat = [r for r in vs_tustin if r["default"].get("ise", np.inf) <= r["tustin"]["ise"]]
    start = [r for r in rows if r.get("start", {}).get("stable")]
    no_worse = [
        r for r in start if r["default"].get("ise", np.inf) <= r["start"]["ise"] * (1 + 1e-9)
    ]
    checks = [
        (
            "every default design stable on the exact check",
            len(stable) == len(rows),
            f"{len(stable)}/{len(rows)}",
        ),
        (
            "default ISE <= Tustin's wherever Tustin is stable",
            len(beat) == len(vs_tustin),
            f"{len(beat)}/{len(vs_tustin)} (Tustin unstable in {len(rows) - len(vs_tustin)})",
        ),
        (
            "default ISE <= its own Loewner start's (stable starts)",
            len(no_worse) == len(start),
            f"{len(no_worse)}/{len(start)}",
        ),
    ]
    ratios = [r["default"]["ise"] / r["tustin"]["ise"] for r in beat]
    print(f"\nmedian ISE ratio to Tustin: {np.median(ratios):.4f} (max {np.max(ratios):.4f})")
    print("\n== checks ==")
    for name, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {name}: {value}")
    RESULTS.mkdir(exist_ok=True)
    doc = {
        "benchmark": "defaults",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "versions": versions(),
        "rows": rows,
        "checks": [{"claim": c, "ok": ok, "value": v} for c, ok, v in checks],
    }
    (RESULTS / "defaults.json").write_text(json.dumps(jsonable(doc), indent=2) + "\n")
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
