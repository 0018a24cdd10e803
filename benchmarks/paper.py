"""The note's two examples, reproduced and extended, with the claims of the issues checked.

For the DC motor (T = 0.9 s, order 2) and the flexible transmission (T = 0.02 s,
order 8): the note's printed Tustin and HLDDC controllers, our Tustin baseline
(L-DDC then Tustin), our Loewner design (Algorithm 1 of the note), the convex and
nonlinear refinements on the note's target, and the aliasing-aware designs
("-aa": exact discrete plant from the data and ZOH-sampled reference). For each:
coefficients, controller poles, closed-loop spectral radius, ISE, overshoot,
settling time, control peak, max and median relative interpolation error on the
note's target (e) and on the aliasing-aware one (e*), and design time.

Data: the note's grids (``ex.data``: the hybrid design grid; ``ex.data_lddc``: the
L-DDC grid) for the Tustin baseline and the note's Loewner design; the refinements
and the aliasing-aware designs take plant data as a user measures them (2000
log-spaced points in [0.01, 1e4] rad/s) with the target on the note's grid, so that
the loop condition covers the whole band (0, π/T). Loops are analysed exactly from
the plant model. Every ratio below is measured in this run.

Run:  .venv/bin/python benchmarks/paper.py     (writes benchmarks/results/paper.json)
"""

from __future__ import annotations

import platform
import sys
import time
import warnings
from datetime import UTC, datetime
from pathlib import Path

import control as ct
import numpy as np

import hlddc_opt as ho
from hlddc_opt._json import dumps, versions
from hlddc_opt.analysis import Candidate, Target, assess
from hlddc_opt.studies import catalogue

RESULTS = Path(__file__).resolve().parent / "results"
#: The rows of both cases (routes of hlddc_opt.studies.catalogue), then the flexible
#: transmission's model-matching rows.
ROWS = (
    "tustin (note)",
    "tustin",
    "hlddc (note)",
    "note-loewner",
    "note-convex",
    "note-nonlinear",
    "exact-loewner",
    "exact-convex-relative",
    "exact-nonlinear-relative",
)
MM_ROWS = ("note-convex-mm", "exact-convex-mm", "exact-nonlinear-mm")
#: The data-based loop check on 4000 points (twice the design's own loop grid).
LOOP_POINTS = 4000


def _exact_plant(P: ct.LTI, T: float, w: np.ndarray) -> np.ndarray:
    z = np.exp(1j * w * T)
    d = float(np.asarray(ct.ss(P).D)[0, 0])
    return np.asarray(ct.c2d(P, T, "zoh")(z)).ravel() - d * (1 - 1 / z)


def _timed(fn):
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = fn()
    return out, time.perf_counter() - t0, [f"{w.category.__name__}: {w.message}" for w in caught]


def _row(route: catalogue.Route, a, elapsed: float, warned: list[str]) -> dict:
    """One design's row: coefficients, poles, the assessment's numbers, the refinement."""
    d = a.to_dict()
    k = a.candidate.controller
    err = d["interpolation_error"]
    row = {
        "design": route.label,
        "num": np.asarray(k.num[0][0]).tolist(),
        "den": np.asarray(k.den[0][0]).tolist(),
        "poles": d["controller"]["poles"],
        "pole_radius": d["controller"]["pole_radius"],
        **a.evaluation.to_dict(),
        "max_error": err["note"]["max"],
        "median_error": err["note"]["median"],
        "max_error_exact": err["exact"]["max"],
        "median_error_exact": err["exact"]["median"],
        "modulus_margin": d["loop_check"]["modulus_margin"],
        "loop_check_stable": d["loop_check"]["stable"],
        "design_time": None if route.method == "note" else elapsed,
        "warnings": warned,
    }
    res = a.candidate.result
    if res is not None and res.refinement is not None:
        row["refinement"] = res.refinement.to_dict()
    return row


def run_case(name: str, ex: ho.examples.Example, order: int) -> dict:
    T = ex.sampling_time
    measured = ex.measured_data(2000)
    target_note = ho.ideal_discrete(ex.data, ex.reference, T)
    target_exact = ho.ideal_discrete(
        measured, ex.reference, T, grid=ex.omega, **catalogue.AWARE_TARGET
    )
    routes = catalogue.routes(ROWS + (MM_ROWS if name == "flexible-transmission" else ()))
    cands, timing = [], []
    for route in routes:
        out, elapsed, warned = _timed(
            lambda route=route: catalogue.build_example(route, ex, order, measured)
        )
        if isinstance(out, ho.DesignResult):
            cands.append(Candidate.from_result(route.label, out))
        else:
            cands.append(Candidate(route.label, out))
        timing.append((elapsed, warned))
    assessments = assess(
        cands,
        sampling_time=T,
        reference=ex.reference,
        plant=ex.plant,
        data=measured,
        targets=[Target("note", "", "e", target_note), Target("exact", "", "e*", target_exact)],
        loop_points=LOOP_POINTS,
    )
    rows = [_row(route, a, *tw) for route, a, tw in zip(routes, assessments, timing, strict=True)]
    results = {
        a.label: (a.candidate.controller, a.candidate.result, a.evaluation) for a in assessments
    }
    return {"rows": rows, "_results": results, "targets": (target_note, target_exact)}


def table(rows: list[dict]) -> str:
    head = (
        f"{'design':<24} {'stable':>6} {'rho':>7} {'ISE':>10} {'OS%':>6} {'t_s':>6} "
        f"{'u_max':>7} {'e max':>7} {'e med':>7} {'e* max':>7} {'e* med':>7} {'time s':>7}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        t = "-" if r["design_time"] is None else f"{r['design_time']:.3f}"
        lines.append(
            f"{r['design']:<24} {r['stable']!s:>6} {r['spectral_radius']:7.4f} {r['ise']:10.3e} "
            f"{r['overshoot']:6.2f} {r['settling_time']:6.2f} {r['u_max']:7.3f} "
            f"{r['max_error']:7.3f} {r['median_error']:7.4f} {r['max_error_exact']:7.3f} "
            f"{r['median_error_exact']:7.4f} {t:>7}"
        )
    lines.append("")
    for r in rows:
        lines.append(f"{r['design']:<24} num {np.round(r['num'], 5).tolist()}")
        lines.append(f"{'':<24} den {np.round(r['den'], 5).tolist()}")
        p = np.asarray(r["poles"])
        lines.append(f"{'':<24} poles {np.round(p, 4).tolist()}  (max |p| {r['pole_radius']:.5f})")
        if "refinement" in r:
            f = r["refinement"]
            lines.append(
                f"{'':<24} J {f['initial_objective']:.4g} -> {f['final_objective']:.4g} "
                f"({100 * f['improvement']:.1f} % lower), {f['iterations']} iterations, "
                f"status {f['status']}, modulus margin {r['modulus_margin']:.3f}"
            )
    return "\n".join(lines)


def checks_dc(case: dict, ex: ho.examples.Example) -> list[tuple[str, bool, str]]:
    rows = {r["design"]: r for r in case["rows"]}
    res = case["_results"]
    out = []
    T = ex.sampling_time
    # --- foundation
    tus = rows["tustin"]
    note_num, note_den = [2.751, 1.607, -0.09104], [1.0, -1.053, 0.05263]
    dev = max(
        np.max(np.abs(np.array(tus["num"]) / note_num - 1)),
        np.max(np.abs(np.array(tus["den"][1:]) / note_den[1:] - 1)),
    )
    out.append(
        (
            "Tustin baseline within 0.1 % of the note's coefficients",
            dev <= 1e-3,
            f"max relative deviation {dev:.2e}",
        )
    )
    kc = ho.design_lddc(ex.data_lddc, ex.reference)
    kerr = max(
        np.max(np.abs(np.asarray(kc.num[0][0]) - [0.5, 6.0, 10.01])),
        np.max(np.abs(np.asarray(kc.den[0][0]) - [1.0, 2.0, 0.0])),
    )
    order = len(kc.den[0][0]) - 1
    out.append(
        (
            "design_lddc finds order 2 and K* = (0.5s²+6s+10.01)/(s²+2s) to 1e-6",
            order == 2 and kerr <= 1e-6,
            f"order {order}, max coefficient error {kerr:.1e}",
        )
    )
    psi = ho.ideal_discrete(ex.data, ex.reference, T)
    full = ho.Loewner(psi).fit()
    rep = float(np.max(psi.relative_error(full.system)))
    out.append(
        (
            "full-order hybrid Loewner interpolant reproduces the 50 points to 1e-6",
            rep <= 1e-6,
            f"order {full.order}, max relative error {rep:.1e}",
        )
    )
    lw = rows["note-loewner"]
    poles = np.asarray(lw["poles"])
    integ = float(np.min(np.abs(poles - 1)))
    ok = (
        lw["pole_radius"] <= 1 + 1e-12
        and integ <= 1e-6
        and lw["stable"]
        and lw["overshoot"] <= 1.0
        and lw["max_error"] <= 0.35
    )
    out.append(
        (
            "loewner order 2: poles in the closed disk, integrator at 1, stable, OS <= 1 %, "
            "max error <= 0.35 (note's K_d: 0.32)",
            bool(ok),
            f"|p| {lw['pole_radius']:.6f}, |p-1| {integ:.1e}, rho {lw['spectral_radius']:.4f}, "
            f"OS {lw['overshoot']:.2f} %, max e {lw['max_error']:.3f} "
            f"(note K_d {rows['hlddc (note)']['max_error']:.3f})",
        )
    )
    tn, hn = rows["tustin (note)"], rows["hlddc (note)"]
    out.append(
        (
            "evaluate: note's Tustin overshoot in [4, 6] %, note's K_d below 1 %",
            4 <= tn["overshoot"] <= 6 and hn["overshoot"] < 1,
            f"{tn['overshoot']:.2f} %, {hn['overshoot']:.2f} %",
        )
    )
    # --- aliasing-aware
    aa = rows["exact-loewner"]
    ratio = aa["ise"] / tus["ise"]
    out.append(
        (
            "aliasing-aware design: ISE <= 0.1 x Tustin's (same run), OS <= 0.5 %, stable",
            ratio <= 0.1 and aa["overshoot"] <= 0.5 and aa["stable"],
            f"ISE {aa['ise']:.3e} / {tus['ise']:.3e} = {ratio:.3f}, OS {aa['overshoot']:.2f} %",
        )
    )
    for lab in ("exact-convex-relative", "exact-nonlinear-relative"):
        r = rows[lab]
        q = r["ise"] / tus["ise"]
        out.append(
            (
                f"{lab}: ISE <= 0.1 x Tustin's, OS <= 0.5 %, stable",
                q <= 0.1 and r["overshoot"] <= 0.5 and r["stable"],
                f"ratio {q:.3f}, OS {r['overshoot']:.2f} %",
            )
        )
    # --- refinement at the note's target
    for lab in ("note-convex", "note-nonlinear"):
        r = rows[lab]
        f = r["refinement"]
        out.append(
            (
                f"{lab}: objective >= 10 % below the Loewner design's at the same weight; "
                "stable; OS <= 1 %",
                f["improvement"] >= 0.10 and r["stable"] and r["overshoot"] <= 1.0,
                f"J {f['initial_objective']:.4g} -> {f['final_objective']:.4g} "
                f"({100 * f['improvement']:.1f} %), OS {r['overshoot']:.2f} %",
            )
        )
    for target, suffix in (("note", ""), ("exact", "-relative")):
        c = rows[f"{target}-convex{suffix}"]["refinement"]["final_objective"]
        n = rows[f"{target}-nonlinear{suffix}"]["refinement"]["final_objective"]
        out.append(
            (
                f"{target}-nonlinear{suffix} warm-started from {target}-convex{suffix} "
                "is no worse",
                n <= c * (1 + 1e-9),
                f"{n:.6g} vs {c:.6g}",
            )
        )
    for lab, limit in (("note-convex", 1.0), ("note-nonlinear", 3.0)):
        t = rows[lab]["design_time"]
        out.append((f"design time {lab} < {limit} s (benchmark figure)", t < limit, f"{t:.3f} s"))
    del res
    return out


def checks_flex(case: dict, ex: ho.examples.Example) -> list[tuple[str, bool, str]]:
    rows = {r["design"]: r for r in case["rows"]}
    out = []
    tus, lw = rows["tustin"], rows["note-loewner"]
    ok = tus["stable"] and lw["stable"]
    out.append(
        (
            "Tustin baseline and Loewner design both give a stable loop",
            bool(ok),
            f"rho {tus['spectral_radius']:.4f}, {lw['spectral_radius']:.4f}",
        )
    )
    out.append(
        (
            "Loewner median interpolation error below the Tustin baseline's",
            lw["median_error"] < tus["median_error"],
            f"{lw['median_error']:.4f} vs {tus['median_error']:.4f}",
        )
    )
    out.append(
        (
            "Loewner ISE within 2 x the Tustin baseline's",
            lw["ise"] <= 2 * tus["ise"],
            f"{lw['ise']:.3e} vs {tus['ise']:.3e} (ratio {lw['ise'] / tus['ise']:.2f})",
        )
    )
    for ref, labs in (
        ("note-loewner", ("note-convex", "note-nonlinear", "note-convex-mm")),
        (
            "exact-loewner",
            (
                "exact-convex-relative",
                "exact-nonlinear-relative",
                "exact-convex-mm",
                "exact-nonlinear-mm",
            ),
        ),
    ):
        base = rows[ref]["ise"]
        for lab in labs:
            r = rows[lab]
            out.append(
                (
                    f"{lab}: ISE no worse than {ref}'s; stable",
                    r["ise"] <= base * (1 + 1e-9) and r["stable"],
                    f"{r['ise']:.3e} vs {base:.3e}",
                )
            )
    for lab in (
        "note-convex",
        "note-nonlinear",
        "exact-convex-relative",
        "exact-nonlinear-relative",
    ):
        t = rows[lab]["design_time"]
        out.append(
            (f"design time {lab} (order 8, {ex.omega.size} points) < 15 s", t < 15, f"{t:.3f} s")
        )
    return out


def aliasing_checks() -> list[tuple[str, bool, str]]:
    out = []
    for ex in (ho.examples.dc_motor(), ho.examples.flexible_transmission()):
        T = ex.sampling_time
        w = ex.omega
        exact = _exact_plant(ex.plant, T, w)
        data = ho.FrequencyData.from_model(ex.plant, ho.alias_grid(w, T, 50))
        pd = ho.sampled_plant(data, T, aliasing=50, omega=w)
        err = float(np.max(np.abs(pd.siso - exact) / np.abs(exact)))
        note = float(
            np.max(np.abs(ho.sampled_plant(ex.data, T, aliasing=0).siso - exact) / np.abs(exact))
        )
        out.append(
            (
                f"{ex.name}: discrete plant from data with 50 alias terms within 1e-4 of "
                "c2d(zoh) with delayed feedthrough",
                err <= 1e-4,
                f"max relative error {err:.1e} (the note's k = 0 term: {note:.2f})",
            )
        )
        pdm, rep = ho.sampled_plant(ex.measured_data(2000), T, omega=w, full_output=True)
        errm = float(np.max(np.abs(pdm.siso - exact) / np.abs(exact)))
        out.append(
            (
                f"{ex.name}: same from 2000 log-spaced measured points (interpolated)",
                errm <= 1e-4,
                f"max relative error {errm:.1e}, estimated {rep.max_relative_error:.1e}, "
                f"{rep.aliasing} terms",
            )
        )
    return out


def main() -> int:
    RESULTS.mkdir(parents=True, exist_ok=True)
    # one untimed warm-up: imports and first compilations of cvxpy and CasADi
    ex0 = ho.examples.dc_motor()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ho.design(
            ex0.measured_data(300),
            ex0.reference,
            ex0.sampling_time,
            order=2,
            method="nonlinear",
            grid=ex0.omega,
        )
    report = {
        "script": "benchmarks/paper.py",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "machine": platform.platform(),
        "versions": versions(),
        "cases": {},
    }
    all_checks = []
    for name, make, fchecks in (
        ("dc-motor", ho.examples.dc_motor, checks_dc),
        ("flexible-transmission", ho.examples.flexible_transmission, checks_flex),
    ):
        ex, order = make(), catalogue.EXAMPLE_ORDERS[name]
        case = run_case(name, ex, order)
        print(f"\n== {name}: T = {ex.sampling_time} s, order {order} ==")
        print(table(case["rows"]))
        found = fchecks(case, ex)
        all_checks += found
        report["cases"][name] = {
            "sampling_time": ex.sampling_time,
            "order": order,
            "grid": ex.omega,
            "rows": case["rows"],
            "checks": [{"claim": c, "holds": ok, "measured": m} for c, ok, m in found],
        }
    found = aliasing_checks()
    all_checks += found
    report["aliasing_checks"] = [{"claim": c, "holds": ok, "measured": m} for c, ok, m in found]
    print("\n== checks ==")
    for claim, ok, measured in all_checks:
        print(f"[{'ok' if ok else 'FAIL'}] {claim}: {measured}")
    out = RESULTS / "paper.json"
    out.write_text(dumps(report, indent=1))
    print(f"\nwrote {out.relative_to(RESULTS.parent.parent)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
