"""Coefficient rounding: direct form against second-order sections.

For the note's printed controllers and our own designs (flexible transmission,
T = 0.02 s, order 8; DC motor, T = 0.9 s, order 2), round the implemented
coefficients (float32, 6 and 4 significant digits, 4 decimals as the note prints)
in direct form (difference equation) and in SOS form (integrator in its own
section), rebuild the controller and report its largest pole modulus (integrator
apart), the integrator's drift, the exact closed-loop spectral radius with the
plant model (ZOH, the toolbox's convention) and the frequency-response error.

Run: ``.venv/bin/python benchmarks/quantization.py``; writes
``benchmarks/results/quantization.json``.
"""

from __future__ import annotations

import datetime as _dt
import time
from pathlib import Path

import control as ct
import numpy as np

import hlddc_opt as ho
from hlddc_opt._json import versions, write
from hlddc_opt.analysis import quantization_check
from hlddc_opt.export import to_json

ROUNDINGS = ("float64", "float32", 6, 4, "4dec")
RESULTS = Path(__file__).resolve().parent / "results"


def cases() -> list[tuple[str, str, ct.LTI, ct.LTI]]:
    """``(example, label, controller, plant)`` for every controller of the benchmark."""
    out = []
    for ex, order in ((ho.examples.flexible_transmission(), 8), (ho.examples.dc_motor(), 2)):
        res = ho.design(ex.data, ex.reference, ex.sampling_time, order=order)
        out += [
            (ex.name, "note K_d (as printed)", ex.hlddc_note, ex.plant),
            (ex.name, "note Tustin (as printed)", ex.tustin_note, ex.plant),
            (ex.name, f"design order {order} (loewner)", res.controller, ex.plant),
        ]
    return out


def main() -> dict:
    t0 = time.perf_counter()
    doc_cases = []
    labels: tuple[str, ...] = ()
    for example, label, K, plant in cases():
        rep = quantization_check(K, plant, roundings=ROUNDINGS)
        labels = rep.roundings
        order = len(np.trim_zeros(np.atleast_1d(K.den[0][0]), "f")) - 1
        print(f"\n== {example}: {label}, order {order}, T = {K.dt:g} s ==")
        print(
            f"integrator: {'yes' if rep.integrator else 'no'}; closed-loop spectral radius "
            f"as given {rep.nominal_spectral_radius:.6f}"
        )
        print(rep.table())
        doc_cases.append(
            {
                "example": example,
                "controller": label,
                "order": order,
                "dt": float(K.dt),
                **rep.to_dict(),
                "export": to_json(K, name=f"{example}: {label}"),
            }
        )
    flex_note = doc_cases[0]
    row = next(r for r in flex_note["rows"] if r["form"] == "tf" and r["rounding"] == "4 dec")
    print(
        "\nThe note's flexible-transmission K_d as printed (4 decimals, direct form): "
        f"controller pole |z| = {row['max_pole_modulus']:.6f} (outside the unit circle), "
        f"closed-loop spectral radius {row['spectral_radius']:.6f}."
    )
    elapsed = time.perf_counter() - t0
    doc = {
        "benchmark": "quantization",
        "description": __doc__.strip().splitlines()[0],
        "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "versions": versions(),
        "roundings": list(labels),
        "columns": {
            "max_pole_modulus": "largest controller pole modulus, integrator excepted",
            "integrator_drift": "|integrator pole| - 1 after rounding (0: exactly at 1)",
            "spectral_radius": "closed-loop spectral radius with the ZOH-discretised plant",
            "stable": "spectral_radius < 1",
            "controller_stable": "max_pole_modulus < 1",
            "response_error": "max relative error of K(e^{j theta}), theta in [1e-3, pi]",
        },
        "elapsed_s": elapsed,
        "cases": doc_cases,
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / "quantization.json"
    write(out, doc)
    print(f"\nwrote {out.relative_to(Path.cwd()) if out.is_relative_to(Path.cwd()) else out}")
    return doc


if __name__ == "__main__":
    main()
