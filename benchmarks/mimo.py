"""MIMO end to end (issue 12): Johansson's quadruple tank at three sampling periods.

The plant ``ho.examples.quadruple_tank()`` (2 × 2, minimum-phase point P−, diagonal
reference, data measured on 2000 log-spaced points in ``[10⁻⁴, 10³]`` rad/s), at
T = 0.5, 1 and 2 s (``ex.periods``) and at two orders: 6, the McMillan degree of
the ideal controller, and 4, a reduced order where the refinement has work to do.
At each (T, order): the Tustin baseline (continuous L-DDC on 200 of the points,
then Tustin) and ``design(..., method, target=target)`` for method ``loewner``,
``convex``, ``nonlinear`` and target ``exact`` (aliasing-aware, ZOH-sampled
reference) and ``note``. For each design: the loop on the exact check with the
plant model (``evaluate``: stable, spectral radius, ISE per channel and summed,
the worst off-diagonal peak), the data-based check (``loop_check``: winding of
det(I + L), modulus margin), the design time (wall clock and ``design_time``),
the refinement's status, iterations and objectives, and the warnings.

A measured block: T = 1 s, order 6, 1 % complex Gaussian relative noise on the
plant data, 5 seeded draws, the exact-target designs and Tustin on the same noisy
data: stable rate and median ISE.

Required (the issue): the exact-target refined designs (convex, nonlinear, both
orders) are stable on the exact check at every period, and their summed ISE is no
worse than Tustin's at the same order and period. With ``--check-paper``, also
that the SISO benchmark is unchanged: ``benchmarks/paper.py`` is run from a git
worktree of HEAD and from a copy of the current tree's script (each with its
own tree first on ``PYTHONPATH``, the current tree's copy writing under /tmp so
that ``benchmarks/results/paper.json`` is not overwritten), and the rows,
timings excluded, must be identical.

Usage: ``python benchmarks/mimo.py [--check-paper [--paper-base REV]]``; writes
``benchmarks/results/mimo.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

import hlddc_opt as ho
from hlddc_opt._json import jsonable, versions

RESULTS = Path(__file__).resolve().parent / "results"
REPO = Path(__file__).resolve().parent.parent
POINTS = 2000
ORDERS = (6, 4)
METHODS = ("loewner", "convex", "nonlinear")
TARGETS = ("exact", "note")
REFINED = ("convex", "nonlinear")
DRAWS = 5
NOISE = 0.01
HEAD_TREE = Path("/tmp/head_paper")
#: paper.py figures may move this much (relative) and count as unchanged: the
#: maximum-likelihood fit of noisy-looking data (28150cd) polishes the Tustin baseline's
#: continuous fit of the flexible transmission, moving its figures by at most 2e-5
PAPER_RTOL = 1e-4
#: Fields of a paper.py row (and of its refinement) that are timings.
TIMING_FIELDS = ("design_time", "solve_time", "run_time")


def _message(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}".splitlines()[0][:300]


def _loop_numbers(ex: ho.examples.Example, k) -> dict:
    ev = ho.evaluate(ex.plant, ex.reference, k)
    ch = np.asarray(ev.ise_channels, dtype=float)
    return {
        "stable": bool(ev.stable),
        "spectral_radius": float(ev.spectral_radius),
        "ise": float(ev.ise),
        "ise_channels": ch.tolist(),
        "ise_step": ch.sum(axis=0).tolist(),  # column j: the step on reference j
        "interaction": float(ev.interaction),
        "overshoot": float(ev.overshoot),
        "settling_time": float(ev.settling_time),
        "u_max": float(ev.u_max),
    }


def _data_check(chk) -> dict:
    if chk is None:
        return {"loop_check_stable": None, "modulus_margin": None}
    # the verdict as given: True, False, or None (undecided: the data cannot decide)
    return {
        "loop_check_stable": None if chk.stable is None else bool(chk.stable),
        "loop_check_verdict": chk.verdict,
        "modulus_margin": float(chk.modulus_margin),
    }


def run_design(
    ex: ho.examples.Example,
    data: ho.FrequencyData,
    T: float,
    order: int,
    method: str,
    target: str | None,
) -> dict:
    """One design and its checks; every failure is a row with the message."""
    row = {"T": T, "order": order, "method": method, "target": target, "ok": False}
    row["error"] = None
    res = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t0 = time.perf_counter()
        try:
            if method == "tustin":
                k = ho.tustin_baseline(data.thin(200), ex.reference, T, order=order)
            else:
                res = ho.design(data, ex.reference, T, order=order, method=method, target=target)
                k = res.controller
        except Exception as exc:  # a row, with the message
            k = None
            row["error"] = _message(exc)
        row["time"] = time.perf_counter() - t0
        if k is not None:
            row["ok"] = True
            row["design_time"] = None if res is None else float(res.design_time)
            try:
                row["order_found"] = int(k.nstates)
                poles = np.atleast_1d(np.linalg.eigvals(np.asarray(k.A, dtype=float)))
                row["pole_radius"] = float(np.max(np.abs(poles))) if poles.size else 0.0
            except Exception as exc:
                row["pole_error"] = _message(exc)
            try:
                chk = ho.loop_check(data, k) if res is None else res.loop_check
                row.update(_data_check(chk))
            except Exception as exc:
                row["loop_check_error"] = _message(exc)
            try:
                row.update(_loop_numbers(ex, k))
            except Exception as exc:
                row["evaluate_error"] = _message(exc)
            ref = None if res is None else res.refinement
            if ref is not None:
                row["refinement"] = {
                    "status": ref.status,
                    "iterations": int(ref.iterations),
                    "initial_objective": float(ref.initial_objective),
                    "final_objective": float(ref.final_objective),
                    "solver": ref.solver,
                    "solve_time": float(ref.solve_time),
                }
    row["warnings"] = sorted({w.category.__name__ for w in caught})
    row["warning_messages"] = sorted(
        {f"{w.category.__name__}: {str(w.message)[:160]}" for w in caught}
    )
    return row


def main_study(ex: ho.examples.Example, data: ho.FrequencyData) -> list[dict]:
    rows = []
    for T in ex.periods:
        for order in ORDERS:
            rows.append(run_design(ex, data, T, order, "tustin", None))
            for target in TARGETS:
                for method in METHODS:
                    rows.append(run_design(ex, data, T, order, method, target))
            print(f"  T = {T} s, order {order}: done", file=sys.stderr, flush=True)
    return rows


def noisy(data: ho.FrequencyData, draw: int) -> ho.FrequencyData:
    """The plant data with 1 % complex Gaussian relative noise, seeded by the draw."""
    rng = np.random.default_rng(draw)
    h = np.asarray(data.response)
    n = (rng.standard_normal(h.shape) + 1j * rng.standard_normal(h.shape)) / np.sqrt(2)
    return ho.FrequencyData(data.omega, h * (1 + NOISE * n))


def measured_study(ex: ho.examples.Example, data: ho.FrequencyData) -> list[dict]:
    rows = []
    T, order = ex.sampling_time, 6
    for draw in range(DRAWS):
        d = noisy(data, draw)
        for method in (*METHODS, "tustin"):
            row = run_design(ex, d, T, order, method, None if method == "tustin" else "exact")
            row["draw"] = draw
            rows.append(row)
        print(f"  noise draw {draw}: done", file=sys.stderr, flush=True)
    return rows


def measured_cells(rows: list[dict], base: list[dict], T: float) -> list[dict]:
    cells = []
    for method in (*METHODS, "tustin"):
        sel = [r for r in rows if r["method"] == method]
        ok = [r for r in sel if r["ok"] and "ise" in r]
        stable = [r for r in ok if r["stable"]]
        data_stable = [r for r in ok if r.get("loop_check_stable")]
        ise = np.array([r["ise"] for r in stable])
        ref = [
            r
            for r in base
            if r["T"] == T
            and r["order"] == 6
            and r["method"] == method
            and r["target"] in ("exact", None)
        ]
        cells.append(
            {
                "method": method,
                "n": len(sel),
                "success_rate": len(ok) / len(sel),
                "stable_rate": len(stable) / len(sel),
                "data_check_stable_rate": len(data_stable) / len(sel),
                "median_ise": float(np.median(ise)) if ise.size else math.nan,
                "max_ise": float(np.max(ise)) if ise.size else math.nan,
                "noise_free_ise": ref[0].get("ise", math.nan) if ref else math.nan,
                "errors": sorted({r["error"] for r in sel if r["error"]})[:3],
                "warnings": sorted({w for r in sel for w in r["warnings"]}),
            }
        )
    return cells


def _f(x, spec: str, width: int) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return f"{'-':>{width}}"
    return f"{x:{width}{spec}}"


def _b(x) -> str:
    return "-" if x is None else ("yes" if x else "NO")


def table(rows: list[dict]) -> str:
    head = (
        f"{'T':>4} {'n':>2} {'design':<9} {'target':<6} {'exact':>5} {'rho':>7} "
        f"{'data':>4} {'MM':>6} {'ISE r1':>10} {'ISE r2':>10} {'ISE sum':>10} "
        f"{'interact':>9} {'wall s':>7} {'design s':>8}  warnings"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lead = f"{r['T']:4.1f} {r['order']:>2} {r['method']:<9} {r['target'] or '-':<6} "
        if not r["ok"]:
            lines.append(lead + f"FAILED ({r['time']:.2f} s): {r['error']}")
            continue
        if "ise" not in r:
            lines.append(lead + f"evaluate failed: {r.get('evaluate_error')}")
            continue
        s1, s2 = r["ise_step"]
        lines.append(
            lead + f"{_b(r['stable']):>5} {r['spectral_radius']:7.4f} "
            f"{_b(r.get('loop_check_stable')):>4} "
            f"{_f(r.get('modulus_margin'), '.3f', 6)} {s1:10.3e} {s2:10.3e} {r['ise']:10.3e} "
            f"{r['interaction']:9.2e} {r['time']:7.2f} {_f(r['design_time'], '.2f', 8)}  "
            + (",".join(w.replace("Warning", "") for w in r["warnings"]) or "-")
        )
    return "\n".join(lines)


def refinement_table(rows: list[dict]) -> str:
    head = (
        f"{'T':>4} {'n':>2} {'design':<9} {'target':<6} {'J0 (Loewner)':>12} {'J final':>12} "
        f"{'J/J0':>8} {'it':>4} {'solve s':>7}  status"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        ref = r.get("refinement")
        if ref is None:
            continue
        j0, j1 = ref["initial_objective"], ref["final_objective"]
        ratio = j1 / j0 if j0 > 0 else math.nan
        lines.append(
            f"{r['T']:4.1f} {r['order']:>2} {r['method']:<9} {r['target']:<6} {j0:12.4e} "
            f"{j1:12.4e} {_f(ratio, '.4f', 8)} {ref['iterations']:4d} {ref['solve_time']:7.2f}  "
            f"{ref['status']}"
        )
    return "\n".join(lines)


def measured_table(cells: list[dict]) -> str:
    head = (
        f"{'design':<9} {'n':>2} {'ok %':>5} {'stable %':>8} {'data %':>6} "
        f"{'median ISE':>11} {'max ISE':>10} {'noise-free':>10}  warnings / errors"
    )
    lines = [head, "-" * len(head)]
    for c in cells:
        lines.append(
            f"{c['method']:<9} {c['n']:>2} {100 * c['success_rate']:5.0f} "
            f"{100 * c['stable_rate']:8.0f} {100 * c['data_check_stable_rate']:6.0f} "
            f"{_f(c['median_ise'], '.3e', 11)} {_f(c['max_ise'], '.3e', 10)} "
            f"{_f(c['noise_free_ise'], '.3e', 10)}  "
            + "; ".join([",".join(c["warnings"])] + c["errors"]).strip("; ")
        )
    return "\n".join(lines)


# ---------------------------------------------------------------- paper.py comparison


def _strip_timing(x):
    if isinstance(x, dict):
        return {k: _strip_timing(v) for k, v in x.items() if k not in TIMING_FIELDS}
    if isinstance(x, list):
        return [_strip_timing(v) for v in x]
    return x


def _git(*args: str) -> str:
    out = subprocess.run(
        ["git", "-C", str(REPO), *args], check=True, capture_output=True, text=True
    )
    return out.stdout.strip()


def _run_paper(tree: Path, script: Path) -> dict:
    """``script`` with ``tree`` first on PYTHONPATH; the module location, rows, time."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    where = subprocess.run(
        [sys.executable, "-c", "import hlddc_opt; print(hlddc_opt.__file__)"],
        env=env,
        cwd=script.parent,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, str(script)], env=env, cwd=script.parent, capture_output=True, text=True
    )
    elapsed = time.perf_counter() - t0
    out = {"tree": str(tree), "script": str(script), "hlddc_opt": where}
    out.update(returncode=proc.returncode, time=elapsed)
    out["checks"] = [ln for ln in proc.stdout.splitlines() if ln.startswith(("[ok]", "[FAIL]"))]
    if proc.returncode != 0:
        out["stderr"] = proc.stderr[-2000:]
        return out
    doc = json.loads((script.parent / "results" / "paper.json").read_text())
    out["rows"] = {
        f"{case}: {row['design']}": row for case, c in doc["cases"].items() for row in c["rows"]
    }
    return out


def _differences(a, b, path: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'head' if k in a else 'current'}")
            else:
                out += _differences(a[k], b[k], f"{path}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [
            d
            for i, (x, y) in enumerate(zip(a, b, strict=True))
            for d in _differences(x, y, f"{path}[{i}]")
        ]
    if a == b:
        return []
    if isinstance(a, float) and isinstance(b, float):
        rel = abs(a - b) / max(abs(a), abs(b), 1e-300)
        return [f"{path}: {a!r} vs {b!r} (relative {rel:.1e})"]
    return [f"{path}: {str(a)[:80]!r} vs {str(b)[:80]!r}"]


def paper_comparison(base: str = "HEAD") -> dict:
    """paper.py from a worktree of `base` and from the current tree; rows compared."""
    head = _git("rev-parse", base)
    listed = _git("worktree", "list", "--porcelain")
    if f"worktree {HEAD_TREE}" in listed.splitlines():
        _git("worktree", "remove", "--force", str(HEAD_TREE))
    _git("worktree", "add", "--detach", str(HEAD_TREE), head)
    tmp = Path(tempfile.mkdtemp(prefix="cur_paper_"))
    try:
        (tmp / "benchmarks").mkdir()
        script = tmp / "benchmarks" / "paper.py"
        shutil.copy2(REPO / "benchmarks" / "paper.py", script)
        runs = {
            "head": _run_paper(HEAD_TREE, HEAD_TREE / "benchmarks" / "paper.py"),
            "current": _run_paper(REPO, script),
        }
        script_changed = (REPO / "benchmarks" / "paper.py").read_bytes() != (
            HEAD_TREE / "benchmarks" / "paper.py"
        ).read_bytes()
    finally:
        _git("worktree", "remove", "--force", str(HEAD_TREE))
        shutil.rmtree(tmp, ignore_errors=True)
    out = {"head_commit": head, "paper_script_changed": script_changed}
    out["runs"] = {k: {f: v for f, v in r.items() if f != "rows"} for k, r in runs.items()}
    a, b = runs["head"].get("rows"), runs["current"].get("rows")
    if a is None or b is None:
        out.update(identical=False, differences=["a paper.py run failed"], n_rows=0)
        return out
    diffs = []
    for key in sorted(set(a) | set(b), key=lambda k: (k not in a, k)):
        if key not in a or key not in b:
            diffs.append(f"{key}: only in {'head' if key in a else 'current'}")
            continue
        diffs += [f"{key}{d}" for d in _differences(_strip_timing(a[key]), _strip_timing(b[key]))]
    same = [k for k in a if k in b and _strip_timing(a[k]) == _strip_timing(b[k])]
    rel = [float(d.rsplit("(relative ", 1)[1][:-1]) for d in diffs if d.endswith(")")]
    out.update(
        identical=not diffs,
        # every difference a float's, and the largest of them (relative)
        float_only=len(rel) == len(diffs),
        max_relative=max(rel, default=0.0),
        differences=diffs,
        n_rows=len(a),
        n_identical=len(same),
        loaded_from_own_tree=(
            runs["head"]["hlddc_opt"].startswith(str(HEAD_TREE))
            and runs["current"]["hlddc_opt"].startswith(str(REPO))
        ),
    )
    return out


# ---------------------------------------------------------------------------- checks


def checks(rows: list[dict], paper: dict | None) -> list[tuple[str, bool, str]]:
    out = []
    refined = [r for r in rows if r["method"] in REFINED and r["target"] == "exact"]
    stable = [r for r in refined if r.get("stable")]
    bad = [
        f"T={r['T']} n={r['order']} {r['method']}: "
        + (r["error"] or r.get("evaluate_error") or f"rho {r['spectral_radius']:.4f}")
        for r in refined
        if not r.get("stable")
    ]
    out.append(
        (
            "exact-target convex and nonlinear (orders 6 and 4) stable on the exact check "
            "at T = 0.5, 1, 2 s",
            len(stable) == len(refined) and len(refined) == 12,
            f"{len(stable)}/{len(refined)}" + (f" ({'; '.join(bad)})" if bad else ""),
        )
    )
    tustin = {(r["T"], r["order"]): r for r in rows if r["method"] == "tustin"}
    worse, unstable_tustin, ratios = [], 0, []
    for r in refined:
        t = tustin[(r["T"], r["order"])]
        t_ok = t["ok"] and t.get("stable")
        if not t_ok:
            unstable_tustin += 1
        if not r.get("stable"):
            worse.append(f"T={r['T']} n={r['order']} {r['method']}: not stable")
        elif t_ok:
            ratios.append(r["ise"] / t["ise"])
            if r["ise"] > t["ise"]:
                worse.append(
                    f"T={r['T']} n={r['order']} {r['method']}: {r['ise']:.3e} > {t['ise']:.3e}"
                )
    med = float(np.median(ratios)) if ratios else math.nan
    out.append(
        (
            "their summed ISE <= Tustin's at the same order and period",
            not worse,
            f"{len(refined) - len(worse)}/{len(refined)}, ISE/ISE_Tustin max "
            f"{max(ratios, default=math.nan):.3e}, median {med:.3e}"
            + (f", Tustin unstable or failed in {unstable_tustin}" if unstable_tustin else "")
            + (f" ({'; '.join(worse)})" if worse else ""),
        )
    )
    if paper is not None:
        d = paper["differences"]
        close = paper.get("float_only", False) and paper.get("max_relative", 1.0) <= PAPER_RTOL
        out.append(
            (
                "SISO unchanged: benchmarks/paper.py rows (timings excluded) identical to "
                f"HEAD {paper['head_commit'][:7]}, or every figure within {PAPER_RTOL:.0e} "
                "relative",
                (bool(paper["identical"]) or close) and bool(paper.get("loaded_from_own_tree")),
                f"{paper.get('n_identical', 0)}/{paper['n_rows']} rows identical, largest "
                f"relative difference {paper.get('max_relative', float('nan')):.1e}"
                + ("" if paper.get("loaded_from_own_tree", False) else ", WRONG import tree")
                + (f"; {len(d)} differences, first: {'; '.join(d[:3])}" if d else ""),
            )
        )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--check-paper",
        action="store_true",
        help="also run benchmarks/paper.py from --paper-base and from this tree and compare rows",
    )
    ap.add_argument(
        "--paper-base",
        default="HEAD",
        metavar="REV",
        help="the commit of the paper.py comparison (default HEAD; the commit before the "
        "MIMO work shows that it left the SISO results as they were)",
    )
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    ex = ho.examples.quadruple_tank()
    data = ex.measured_data(POINTS)
    with warnings.catch_warnings():  # one untimed warm-up: imports, first compilations
        warnings.simplefilter("ignore")
        with contextlib.suppress(Exception):
            ho.design(data.thin(300), ex.reference, ex.sampling_time, order=2, method="nonlinear")
    rows = main_study(ex, data)
    t_main = time.perf_counter() - t_start
    mrows = measured_study(ex, data)
    cells = measured_cells(mrows, rows, ex.sampling_time)
    t_designs = time.perf_counter() - t_start
    paper = None
    if args.check_paper:
        try:
            paper = paper_comparison(args.paper_base)
        except Exception as exc:  # reported as a failed check, the study is kept
            paper = {"head_commit": "?", "identical": False, "n_rows": 0, "runs": {}}
            paper["differences"] = [f"comparison failed: {_message(exc)}"]

    print(f"quadruple tank, {POINTS} data points in [1e-4, 1e3] rad/s")
    print(table(rows))
    print("\nrefinement (J: the refinement's objective, from the Loewner start):")
    print(refinement_table(rows))
    warned = [r for r in rows + mrows if r["warning_messages"]]
    if warned:
        print("\nwarnings:")
        for r in warned:
            tag = f"T={r['T']} n={r['order']} {r['method']} {r['target'] or ''}".strip()
            tag += f" draw {r['draw']}" if "draw" in r else ""
            for m in r["warning_messages"]:
                print(f"  {tag}: {m}")
    print(
        f"\nmeasured: T = {ex.sampling_time} s, order 6, {100 * NOISE:g} % complex Gaussian "
        f"relative noise, {DRAWS} draws (exact check with the true plant)"
    )
    print(measured_table(cells))
    if paper is not None:
        print(f"\npaper.py, {paper['head_commit'][:7]} vs current tree:")
        for k, r in paper["runs"].items():
            print(
                f"  {k:<7} hlddc_opt from {r['hlddc_opt']}, exit {r['returncode']}, "
                f"{r['time']:.0f} s, {sum(c.startswith('[ok]') for c in r['checks'])} ok / "
                f"{sum(c.startswith('[FAIL]') for c in r['checks'])} FAIL checks"
            )
        for d in paper["differences"][:20]:
            print(f"  diff {d}")
    found = checks(rows, paper)
    print("\n== checks ==")
    for name, ok, value in found:
        print(f"[{'ok' if ok else 'FAIL'}] {name}: {value}")
    if paper is None:
        print("(the paper.py comparison runs with --check-paper)")
    total = time.perf_counter() - t_start
    print(
        f"\n{len(rows) + len(mrows)} designs in {t_designs:.0f} s (main study {t_main:.0f} s)"
        + (f"; total with the paper.py comparison {total:.0f} s" if paper is not None else "")
    )
    RESULTS.mkdir(exist_ok=True)
    doc = {
        "benchmark": "mimo",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "versions": versions(),
        "example": ex.name,
        "points": POINTS,
        "periods": list(ex.periods),
        "orders": list(ORDERS),
        "rows": rows,
        "measured": {
            "sampling_time": ex.sampling_time,
            "order": 6,
            "noise": NOISE,
            "draws": DRAWS,
            "cells": cells,
            "rows": mrows,
        },
        "paper_comparison": paper,
        "time": {"main_study": t_main, "designs": t_designs, "total": total},
        "checks": [{"claim": c, "ok": ok, "value": v} for c, ok, v in found],
    }
    (RESULTS / "mimo.json").write_text(json.dumps(jsonable(doc), indent=2) + "\n")
    return 0 if all(ok for _, ok, _ in found) else 1


if __name__ == "__main__":
    sys.exit(main())
