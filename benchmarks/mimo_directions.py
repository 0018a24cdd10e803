"""Tangential directions of the MIMO Loewner pencil (issue 12): which, and why.

The exact targets (aliasing sum of the plant data, ZOH-sampled reference, integrators
factored out: ``Ψ (1 − z⁻¹)``) of two 2 × 2 plants, fitted by the dense Loewner
interpolant (``ho.Loewner(..., directions=kind).fit``) with every choice of directions
(``hlddc_opt.interpolation.DIRECTIONS``):

* Johansson's quadruple tank at its minimum-phase point, as printed in the paper
  (T = 2, 5, 10 s);
* Skogestad's LV distillation column (condition number 142, T = 5 s), whose weak
  direction a poor choice of directions never sees;

on N = 40, 100 and 200 target points, with the order read by the singular-value gap
(``order_rule="gap"``, ``tol=1e-10``, the route's setting) and by the plain tolerance
rule at 1e-8. Reported per fit: the order and D-rank found, the condition of the
regular part of E, the singular-value gap, the largest relative error on the data and
on 1000 held-out points of the band (against the model-based target), the largest pole
radius and the time. The table in ``hlddc_opt/interpolation.py``'s module docs is the
summary of this run.

Usage: ``python benchmarks/mimo_directions.py`` (about a minute); writes
``benchmarks/results/mimo_directions.json``.
"""

from __future__ import annotations

import json
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import control as ct
import numpy as np

import hlddc_opt as ho
from hlddc_opt._json import jsonable, versions
from hlddc_opt.ideal import model_matching_controller
from hlddc_opt.interpolation import DIRECTIONS

RESULTS = Path(__file__).resolve().parent / "results"
#: the quadruple tank at P−, as printed in Johansson (2000)
TANK = ct.tf(
    [[[2.6], [1.5]], [[1.4], [2.8]]],
    [[[62, 1], np.polymul([23, 1], [62, 1])], [np.polymul([30, 1], [90, 1]), [90, 1]]],
)
#: Skogestad's LV distillation column (Multivariable Feedback Control, eq. 3.81)
COLUMN = ct.tf([[[87.8], [-86.4]], [[108.2], [-109.6]]], [[[75, 1]] * 2] * 2)
REFERENCE = ct.tf([[[1], [0]], [[0], [1]]], [[[900, 60, 1], [1]], [[1], [900, 60, 1]]])
CASES = (("quadruple tank", TANK, 2.0), ("quadruple tank", TANK, 5.0),
         ("quadruple tank", TANK, 10.0), ("distillation LV", COLUMN, 5.0))  # fmt: skip
TRUE_ORDER = {"quadruple tank": 6, "distillation LV": 4}
SIZES = (40, 100, 200)
RULES = ((1e-10, "gap"), (1e-8, "tol"))


def held_out(plant: ct.LTI, T: float) -> ho.FrequencyData:
    """The model-based target ``K_d (1 − z⁻¹)`` on 1000 points of the band."""
    Pd, Md = ho.discretize(plant, T), ho.discretize(REFERENCE, T)
    w = np.logspace(-4, np.log10(0.95 * np.pi / T), 1000)
    z = np.exp(1j * w * T)
    k = model_matching_controller(
        np.asarray(Pd(z, squeeze=False)), np.asarray(Md(z, squeeze=False)), w
    )
    return ho.FrequencyData(w, k * (1 - 1 / z), T)


def one_fit(target: ho.FrequencyData, held: ho.FrequencyData, kind: str, tol, rule) -> dict:
    t0 = time.perf_counter()
    lw = ho.Loewner(target, directions=kind)
    try:
        fit = lw.fit(tol=tol, order_rule=rule)
    except ValueError as exc:
        return {"error": str(exc).splitlines()[0]}
    dt = time.perf_counter() - t0
    sv = lw.singular_values_L
    n = fit.mcmillan_degree
    return {
        "order": int(fit.order),
        "rank": int(fit.rank),
        "feedthrough": int(fit.feedthrough_rank),
        "e_condition": float(fit.e_condition),
        "sv_gap": float(sv[n - 1] / sv[n]) if n < sv.size else float("inf"),
        "data_error": float(np.max(target.relative_error(fit.system))),
        "held_error": float(np.max(held.relative_error(fit.system))),
        "pole_radius": float(np.max(np.abs(np.linalg.eigvals(fit.system.A)))),
        "seconds": dt,
    }


def study() -> list[dict]:
    rows = []
    for name, plant, T in CASES:
        data = ho.FrequencyData.from_model(plant, np.logspace(-4, np.log10(40 * np.pi / T), 1500))
        held = held_out(plant, T)
        for n in SIZES:
            grid = np.logspace(-4, np.log10(0.95 * np.pi / T), n)
            psi = ho.ideal_discrete(
                data, REFERENCE, T, grid=grid, aliasing="auto", reference_sampling="zoh"
            )
            target = psi.with_response(psi.response * (1 - 1 / psi.points))
            for kind in DIRECTIONS:
                for tol, rule in RULES:
                    row = {"plant": name, "T": T, "N": n, "directions": kind, "tol": tol}
                    row["rule"] = rule
                    rows.append({**row, **one_fit(target, held, kind, tol, rule)})
    return rows


def _table(rows: list[dict]) -> str:
    head = (
        f"{'plant':>15} {'T':>4} {'N':>4} {'directions':>10} {'rule':>4} {'order':>5} {'D':>2} "
        f"{'cond(E1)':>9} {'gap':>8} {'data err':>9} {'held err':>9} {'radius':>7} {'s':>6}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        tag = f"{r['plant']:>15} {r['T']:4g} {r['N']:4d} {r['directions']:>10} {r['rule']:>4}"
        if "error" in r:
            lines.append(f"{tag}  failed: {r['error'][:60]}")
            continue
        lines.append(
            f"{tag} {r['order']:5d} {r['feedthrough']:2d} {r['e_condition']:9.3g} "
            f"{r['sv_gap']:8.3g} {r['data_error']:9.2e} {r['held_error']:9.2e} "
            f"{r['pole_radius']:7.4f} {r['seconds']:6.3f}"
        )
    return "\n".join(lines)


def _checks(rows: list[dict]) -> list[tuple[str, bool, str]]:
    gap = [r for r in rows if r["rule"] == "gap"]
    svd = [r for r in gap if r["directions"] == "svd"]
    svd_ok = all("error" not in r and r["order"] == TRUE_ORDER[r["plant"]] for r in svd)
    ratios = []
    for r in svd:
        (u,) = [
            x
            for x in gap
            if x["directions"] == "unit"
            and (x["plant"], x["T"], x["N"]) == (r["plant"], r["T"], r["N"])
        ]
        ratios.append(r["e_condition"] / u["e_condition"])
    dom = [r for r in gap if r["directions"] == "dominant" and r["plant"] == "distillation LV"]
    return [
        (
            "svd directions find the true order (6 tank, 4 column) in every case",
            svd_ok,
            f"{sum(r.get('order') == TRUE_ORDER[r['plant']] for r in svd)}/{len(svd)}",
        ),
        (
            "svd directions: cond(E1) within 1.5x of unit vectors'",
            max(ratios) <= 1.5,
            f"ratio {min(ratios):.2f}-{max(ratios):.2f}",
        ),
        (
            "dominant directions alone miss the column's weak direction (order < 4)",
            all("error" in r or r["order"] < 4 for r in dom),
            ", ".join(str(r.get("order", "failed")) for r in dom),
        ),
    ]


def main() -> int:
    t0 = time.perf_counter()
    rows = study()
    print(_table(rows))
    checks = _checks(rows)
    print("\n== checks ==")
    for claim, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {claim}: {value}")
    print(f"\n{len(rows)} fits in {time.perf_counter() - t0:.0f} s")
    RESULTS.mkdir(exist_ok=True)
    doc = {
        "benchmark": "mimo_directions",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "versions": versions(),
        "rows": rows,
        "checks": [{"claim": c, "ok": ok, "value": v} for c, ok, v in checks],
    }
    (RESULTS / "mimo_directions.json").write_text(json.dumps(jsonable(doc), indent=2) + "\n")
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
