"""Speed of the default designs (issue 21): this tree against the commit before the work.

Each workload runs in a fresh interpreter (``python benchmarks/speed.py --worker NAME``)
with a tree first on ``PYTHONPATH``: this tree, and the base commit (default
``a7ebe49``, the commit before the speed work) checked out in a temporary ``git
worktree``, removed afterwards. The two trees alternate, ``--repeat`` times each; the
figure is the best wall time of the workload itself (a small design first loads
cvxpy, Clarabel and CasADi, untimed). Workloads:

* the default design (``ho.design(data, M, T, order=n)``) of the DC motor (2000 points,
  order 2), the flexible transmission (2000 points, order 8) and the quadruple tank
  (1000 points, order 6);
* ``sampling_sweep`` of the DC motor (2000 points) over the 12 periods of
  ``benchmarks/sampling_sweep.py`` with every route of the catalogue's sweep: each
  tree's own ``DEFAULT_METHODS`` (the same 9 routes; the base has the labels before
  issue 18, mapped by ``benchmarks/compare_results.py``'s ``RENAMED``);
* 20 noisy designs of the measured-data study (``benchmarks/measured_data.py``'s noise
  and seeds): 10 draws × the two examples at 2 %, 1000 points, ``method="convex"``.

Per row: each tree's time and their ratio, the ISE of the true loop (``ho.evaluate``
of the true plant; summed over the sweep's rows and the noisy draws, each compared
alone) with the largest relative difference, and whether the guarantees agree (the
design's ``loop_check.stable``, the keys of ``refinement.guarantees``; the sweep's
``ok``, ``stable`` and ``loop_check_stable`` per row). Checks (exit code 1 when one
fails): each design at most 0.25× the base's time, the sweep and the noisy study at most
0.3× (the median of the adjacent runs' ratios, below), every ISE within 1 %, the
guarantees unchanged. A row whose ISE differs by more
than 1 % is run once more on the base with this tree's Clarabel gap tolerances
(:data:`TIGHT_GAP`; the base used Clarabel's defaults through cvxpy), untimed: how far
the base's own designs move when only its solver's stopping point moves. Where they
move by more than 1 % themselves (the noisy study: the Sanathanan–Koerner iterates of a
noisy fit, and so the iteration's stopping, follow the solver's stopping point), a
design's ISE is not decided to 1 % by its problem, and the row's ISE check is then
that of a noise floor (:func:`ise_check`): each difference from the base within the
base's own largest move, and the mean signed relative difference within 1 % (a
systematic change). Also checked
in this tree alone: the fast denoising decision on exact data equals the full one, and
no noisy data set takes the fast path.

The time checked is the median over the runs of the ratio of each adjacent (base, this
tree) pair, which share the machine's moment; the best of each tree's runs, the table's
"ratio", is reported too. The best of each can come from two different moments: on the
shared 2-core host of issue 21, the base's noisy study took 24.7–73.0 s within one run
and this tree's 7.5–18.7 s, so that three runs (fa160d4 once, 011a576 twice, the same
designs) put the best-of ratios over 0.16–0.29 (flexible transmission), 0.20–0.33 (DC
motor) and 0.25–0.39 (noisy study), while the adjacent pairs' medians stayed within
0.19–0.20, 0.20–0.24 and 0.25–0.26. ``--from JSON`` prints and checks a stored run
again (its own figures: nothing is measured).

Usage: ``python benchmarks/speed.py [--base REV] [--repeat N] [--rows a,b] [--where]``
(``--where``: each single design of both trees once more under cProfile, its steps'
cumulative times, and this tree's time by module under a stack sampler);
writes ``benchmarks/results/speed.json`` (``--output``).
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import warnings
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "benchmarks" / "results"
sys.path.insert(0, str(REPO / "benchmarks"))
from compare_results import RENAMED  # noqa: E402 (the label map of issue 18)

#: name -> (kind, the limit on time(this tree) / time(base))
ROWS = {
    "dc-motor": ("design", 0.25),
    "flexible-transmission": ("design", 0.25),
    "quadruple-tank": ("design", 0.25),
    "sweep": ("sweep", 0.3),
    "noisy": ("noisy", 0.3),
}
DESIGNS = {"dc-motor": (2000, 2), "flexible-transmission": (2000, 8), "quadruple-tank": (1000, 6)}
SWEEP_PERIODS = np.round(np.linspace(0.1, 1.2, 12), 4)
NOISE, DRAWS, NOISY_POINTS = 0.02, 10, 1000
ISE_RTOL = 0.01
MARK = "@@speed@@"
#: Clarabel's gap tolerances of this tree (hlddc_opt/refine/conic.py TOLERANCES; its
#: defaults, 1e-8, in the base): a row whose ISE differs by more than ISE_RTOL is run
#: once more on the base with these (HLDDC_SPEED_TIGHT_GAP=1), untimed, to tell a changed
#: design from a base design that its solver's stopping point decided
TIGHT_GAP = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-10}
THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


# ---------------------------------------------------------------- in the worker
def _example(ho, name: str):
    return {
        "dc-motor": ho.examples.dc_motor,
        "flexible-transmission": ho.examples.flexible_transmission,
        "quadruple-tank": ho.examples.quadruple_tank,
    }[name]()


def _noisy(ex, draw: int):
    """``benchmarks/measured_data.py``'s ``noisy_data`` (complex Gaussian, relative)."""
    data = ex.measured_data(NOISY_POINTS)
    rng = np.random.default_rng(1000 * draw + round(1e4 * NOISE))
    n = (rng.standard_normal(data.nfreq) + 1j * rng.standard_normal(data.nfreq)) / np.sqrt(2)
    return data.with_response(data.siso * (1 + NOISE * n))


def _design_entry(ho, ex, res) -> dict:
    ref = res.refinement
    return {
        "ise": float(ho.evaluate(ex.plant, ex.reference, res.controller).ise),
        "loop_stable": None if res.loop_check is None else res.loop_check.stable,
        "guarantees": None if ref is None else sorted(ref.guarantees),
    }


def _warm_up(ho) -> None:
    """Load the solvers (cvxpy, Clarabel, CasADi) with two small designs, untimed."""
    ex = ho.examples.dc_motor()
    data = ex.measured_data(300)
    for method in ("convex", "nonlinear"):
        ho.design(data, ex.reference, ex.sampling_time, order=2, method=method)


def _tight_gap() -> None:
    """Give the base's cvxpy solves with Clarabel the gap tolerances :data:`TIGHT_GAP`."""
    import cvxpy as cp

    solve = cp.Problem.solve

    def tight(self, *args, **kwargs):
        if kwargs.get("solver") == cp.CLARABEL:
            kwargs = {**TIGHT_GAP, **kwargs}
        return solve(self, *args, **kwargs)

    cp.Problem.solve = tight


def worker(name: str) -> dict:
    """Run workload `name` with the hlddc_opt on ``sys.path``; its time and results."""
    import hlddc_opt as ho

    warnings.simplefilter("ignore")
    if os.environ.get("HLDDC_SPEED_TIGHT_GAP") == "1":
        _tight_gap()
    # both trees take `order` by keyword (the base also positionally: recorded)
    positional = inspect.signature(ho.design).parameters["order"].kind.name
    _warm_up(ho)
    kind = ROWS[name][0]
    if kind == "design":
        n, order = DESIGNS[name]
        ex = _example(ho, name)
        data = ex.measured_data(n)
        t0 = time.perf_counter()
        res = ho.design(data, ex.reference, ex.sampling_time, order=order)
        elapsed = time.perf_counter() - t0
        entries = {name: _design_entry(ho, ex, res)}
    elif kind == "sweep":
        ex = ho.examples.dc_motor()
        data = ex.measured_data(2000)
        t0 = time.perf_counter()
        sw = ho.sampling_sweep(data, ex.reference, SWEEP_PERIODS, order=2, plant=ex.plant,
                               grid_points=50, grid_low=float(ex.omega[0]))  # fmt: skip
        elapsed = time.perf_counter() - t0
        entries = {
            f"T={r.sampling_time:g} {RENAMED.get(r.label, r.label)}": {
                "ok": bool(r.ok),
                "ise": float(r.ise) if r.ok else None,
                "stable": r.stable,
                "loop_stable": r.loop_check_stable,
                "status": r.status,
            }
            for r in sw.rows
        }
    else:
        cases = []
        for exname, order in (("dc-motor", 2), ("flexible-transmission", 8)):
            ex = _example(ho, exname)
            cases += [(f"{exname} draw {d}", ex, order, _noisy(ex, d)) for d in range(DRAWS)]
        entries, elapsed = {}, 0.0
        for label, ex, order, data in cases:
            t0 = time.perf_counter()
            res = ho.design(data, ex.reference, ex.sampling_time, order=order, method="convex")
            elapsed += time.perf_counter() - t0
            entries[label] = _design_entry(ho, ex, res)
    return {"time": elapsed, "entries": entries, "package": ho.__file__, "order": positional}


# ------------------------------------------------------------------ the driver
def run_tree(tree: Path, name: str, tight_gap: bool = False) -> dict:
    env = {**os.environ, **THREADS, "PYTHONPATH": str(tree)}
    env["HLDDC_SPEED_TIGHT_GAP"] = "1" if tight_gap else "0"
    out = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--worker", name],
        capture_output=True, text=True, env=env, cwd=tempfile.gettempdir(),
    )  # fmt: skip
    lines = [x for x in out.stdout.splitlines() if x.startswith(MARK)]
    if out.returncode != 0 or not lines:
        raise RuntimeError(f"{name} on {tree} failed:\n{out.stderr[-3000:]}")
    got = json.loads(lines[-1][len(MARK) :])
    if not Path(got["package"]).resolve().is_relative_to(tree.resolve()):
        raise RuntimeError(f"{name}: imported {got['package']}, not the tree {tree}")
    return got


def _rel(a: float | None, b: float | None) -> float:
    if a is None or b is None:
        return 0.0 if a is b else math.inf
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.inf
    return abs(a - b) / max(abs(a), abs(b))


def compare_entries(base: dict, new: dict) -> dict:
    """The largest relative ISE difference, and the entries whose guarantees differ."""
    if set(base) != set(new):
        return {"ise_rel": math.inf, "guarantees_differ": sorted(set(base) ^ set(new)),
                "ise_base": math.nan, "ise_new": math.nan}  # fmt: skip
    worst, worst_entry, differ, status = 0.0, None, [], []
    for key in base:
        a, b = base[key], new[key]
        rel = _rel(a.get("ise"), b.get("ise"))
        if rel > worst:
            worst, worst_entry = rel, {"entry": key, "base": a.get("ise"), "new": b.get("ise")}
        # the guarantees: ok, the verdicts, the guarantee keys; the solver's status text
        # is reported apart (this tree says more: "convex result kept", ...)
        facts = [{k: v for k, v in e.items() if k not in ("ise", "status")} for e in (a, b)]
        if facts[0] != facts[1]:
            differ.append(key)
        if a.get("status") != b.get("status"):
            status.append(f"{key}: {a.get('status')!r} -> {b.get('status')!r}")
    total = [
        sum(e["ise"] for e in d.values() if e.get("ise") is not None and math.isfinite(e["ise"]))
        for d in (base, new)
    ]
    return {"ise_rel": worst, "ise_worst": worst_entry, "guarantees_differ": differ,
            "status_differ": status, "ise_base": total[0], "ise_new": total[1]}  # fmt: skip


def _signed(base: dict, new: dict) -> list[float]:
    """``(new − base)/base`` of each entry's ISE (``{entry: ISE}``; those finite in both)."""
    out = []
    for key, x in base.items():
        y = new.get(key)
        if x is not None and y is not None and math.isfinite(x) and math.isfinite(y) and x:
            out.append((y - x) / abs(x))
    return out


def ise_check(row: dict) -> tuple[bool, str, dict]:
    """The ISE check of a row: (met, its value, the figures).

    Every design's ISE within :data:`ISE_RTOL` of the base's. Where that fails and the
    base's own designs, run again with only its Clarabel gap tightened (the row's
    ``tight_gap``), move by more than :data:`ISE_RTOL` from the base's (their ISE is
    decided by the solver's stopping point, not by the problem): each difference within
    the base's own largest move, and the mean of the signed relative differences within
    :data:`ISE_RTOL` (a systematic change would shift the mean; the stopping point's
    scatter does not).
    """
    if row["ise_rel"] <= ISE_RTOL:
        return True, f"max {row['ise_rel']:.1e}", {"criterion": "each"}
    tg = row.get("tight_gap")
    if not tg or tg["against_base"] <= ISE_RTOL:
        return False, f"max {row['ise_rel']:.1e}", {"criterion": "each"}
    ours, own = _signed(tg["ise_base"], tg["ise_new"]), _signed(tg["ise_base"], tg["ise"])
    mean = float(np.mean(ours))
    figures = {
        "criterion": "noise floor", "max_abs": float(np.max(np.abs(ours))),
        "base_own_max_abs": float(np.max(np.abs(own))), "mean_signed": mean,
        "mean_abs": float(np.mean(np.abs(ours))), "base_own_mean_abs": float(np.mean(np.abs(own))),
        "beyond_rtol": int(np.sum(np.abs(ours) > ISE_RTOL)), "entries": len(ours),
    }  # fmt: skip
    ok = figures["max_abs"] <= figures["base_own_max_abs"] and abs(mean) <= ISE_RTOL
    value = (f"max {figures['max_abs']:.1e} ({figures['beyond_rtol']} of {len(ours)} beyond "
             f"{ISE_RTOL:.0%}) within the base's own move {figures['base_own_max_abs']:.1e}; "
             f"mean {mean:+.1e}, mean |.| {figures['mean_abs']:.1e} against the base's own "
             f"{figures['base_own_mean_abs']:.1e}")  # fmt: skip
    return ok, value, figures


def measure(base_tree: Path, names: list[str], repeat: int) -> list[dict]:
    rows = []
    for name in names:
        runs: dict[str, list[dict]] = {"base": [], "new": []}
        for _ in range(repeat):  # alternating: the load of the machine hits both
            runs["base"].append(run_tree(base_tree, name))
            runs["new"].append(run_tree(REPO, name))
        tb = min(r["time"] for r in runs["base"])
        tn = min(r["time"] for r in runs["new"])
        cmp = compare_entries(runs["base"][0]["entries"], runs["new"][0]["entries"])
        # the trees are deterministic: every run of a tree gives the same designs
        steady = all(compare_entries(runs[t][0]["entries"], r["entries"])["ise_rel"] == 0
                     for t in runs for r in runs[t])  # fmt: skip
        if cmp["ise_rel"] > ISE_RTOL:  # the base with this tree's solver tolerances
            tight = run_tree(base_tree, name, tight_gap=True)
            t_cmp = compare_entries(tight["entries"], runs["new"][0]["entries"])
            moved = compare_entries(runs["base"][0]["entries"], tight["entries"])["ise_rel"]
            cmp["tight_gap"] = {"ise_rel": t_cmp["ise_rel"], "ise_worst": t_cmp["ise_worst"],
                                "against_base": moved,
                                "ise": {k: e.get("ise") for k, e in tight["entries"].items()},
                                "ise_base": {k: e.get("ise") for k, e in
                                             runs["base"][0]["entries"].items()},
                                "ise_new": {k: e.get("ise") for k, e in
                                            runs["new"][0]["entries"].items()}}  # fmt: skip
        kind, limit = ROWS[name]
        rows.append({
            "name": name, "kind": kind, "limit": limit, "base_s": tb, "new_s": tn,
            "ratio": tn / tb, "base_runs_s": [r["time"] for r in runs["base"]],
            "new_runs_s": [r["time"] for r in runs["new"]], "repeatable": steady,
            "entries": len(runs["new"][0]["entries"]), "base_order": runs["base"][0]["order"],
            **cmp,
        })  # fmt: skip
        _paired(rows[-1])  # the runs alternate: each pair shares the machine's moment
        print(f"  {name}: base {tb:.2f} s, this tree {tn:.2f} s ({tn / tb:.2f}x)", flush=True)
    return rows


# ------------------------------------------------------- the denoising decision
def denoise_comparison() -> dict:
    """This tree: the fast decision against the full fit's on exact data, and the fast
    path's exactness test on the measured-data study's noisy draws (all of them)."""
    import control as ct

    import hlddc_opt as ho
    from hlddc_opt.adaptive import exact_fit
    from hlddc_opt.denoise import _full, denoise

    warnings.simplefilter("ignore")
    s = ct.tf("s")
    exact = []
    for name, n in (("dc-motor", 2000), ("flexible-transmission", 2000), ("quadruple-tank", 1000)):
        ex = _example(ho, name)
        for m in (500, n, 10_000):
            d = ex.measured_data(m)
            if d.issiso:
                exact.append((f"{name} {m}", d))
            else:
                exact += [(f"{name} {m} ({i},{j})", d.with_response(d.response[i, j]))
                          for i in range(2) for j in range(2)]  # fmt: skip
    plants = {
        "first-order lag": (1 / (s + 1), 0.1),
        "third-order lag": (1 / (s + 1) ** 3, 0.2),
        "non-minimum phase": ((1 - s) / ((s + 1) * (2 * s + 1)), 0.2),
        "lightly damped": (1 / (s**2 + 0.1 * s + 1), 0.1),
        "integrating": (1 / (s * (s + 1)), 0.2),
        "lead-lag": ((s + 2) / ((s + 1) * (s + 3)), 0.05),
        "two resonant modes": (1 / ((s**2 + 0.4 * s + 1) * (s**2 + s + 4)), 0.1),
        "fifth-order lag": (1 / (s + 1) ** 5, 0.5),
    }
    for name, (plant, t) in plants.items():
        w = np.logspace(-3, np.log10(50 * np.pi / t), 1500)
        exact.append((name, ho.FrequencyData.from_model(plant, w)))
    unstable = ho.FrequencyData.from_model(1 / ((s - 1) * (s + 1) ** 2), np.logspace(-2, 3, 800))
    lag = ho.FrequencyData.from_model(1 / (s * (s + 1) ** 2), np.logspace(-4, 3, 600))
    exact += [("unstable, undeclared", unstable),
              ("unstable, declared", unstable.with_response(unstable.siso, unstable_poles=1)),
              ("integrating lag", lag)]  # fmt: skip
    for tau in (0.5, 1.0):
        w = np.logspace(-3, np.log10(50 * np.pi / 0.1), 1500)
        exact.append((f"delay {tau} s", ho.FrequencyData(w, np.exp(-tau * 1j * w) / (1j * w + 1))))
    rows, t_fast, t_full = [], 0.0, 0.0
    for name, d in exact:
        t0 = time.perf_counter()
        _, fast = denoise(d)
        t1 = time.perf_counter()
        _, full = _full(d, False)
        t2 = time.perf_counter()
        t_fast, t_full = t_fast + t1 - t0, t_full + t2 - t1
        rows.append({"case": name, "fast_path": "exact data" in fast.reason,
                     "same": fast.applied == full.applied, "applied": fast.applied,
                     "fast_s": t1 - t0, "full_s": t2 - t1})  # fmt: skip
    claimed = []
    n_noisy = 0
    for name in ("dc-motor", "flexible-transmission"):
        ex = _example(ho, name)
        for sigma in (0.005, 0.01, 0.02, 0.05, 0.10):
            for draw in range(20):
                data = ex.measured_data(NOISY_POINTS)
                rng = np.random.default_rng(1000 * draw + round(1e4 * sigma))
                e = rng.standard_normal(data.nfreq) + 1j * rng.standard_normal(data.nfreq)
                noisy = data.with_response(data.siso * (1 + sigma * e / np.sqrt(2)))
                n_noisy += 1
                if exact_fit(noisy) is not None:
                    claimed.append(f"{name} {sigma} {draw}")
    return {"exact": rows, "exact_fast_s": t_fast, "exact_full_s": t_full,
            "noisy_cases": n_noisy, "noisy_claimed_exact": claimed}  # fmt: skip


# ------------------------------------------------------------- where the time goes
#: the steps of a design (function names, the same in both trees), for ``--where``
STEPS = {
    "denoise": "denoise", "targets": "ideal_discrete", "loop plant": "loop_plant",
    "tracking objective": "from_data", "Loewner route": "loewner_route",
    "final check": "design_loop_check", "refinement": ("refine", "refine_plants"),
}  # fmt: skip


def profile(name: str) -> dict:
    """One design of `name` under cProfile (the cumulative time of each step of
    :data:`STEPS`; they nest: the refinement asks for the loop plant and the tracking
    objective), then under a stack sampler (the share of each module: the innermost
    hlddc_opt frame of each sample, ``refine/`` pooled)."""
    import cProfile
    import pstats
    import threading
    from collections import Counter

    import hlddc_opt as ho

    warnings.simplefilter("ignore")
    _warm_up(ho)
    n, order = DESIGNS[name]
    ex = _example(ho, name)
    data = ex.measured_data(n)
    prof = cProfile.Profile()
    prof.enable()
    ho.design(data, ex.reference, ex.sampling_time, order=order)
    prof.disable()
    stats = pstats.Stats(prof).stats
    steps = {}
    for step, fn in STEPS.items():
        names = (fn,) if isinstance(fn, str) else fn
        steps[step] = sum(v[3] for k, v in stats.items()
                          if k[2] in names and "/hlddc_opt/" in k[0])  # fmt: skip
    steps["design"] = sum(v[3] for k, v in stats.items() if k[2] == "design" and
                          k[0].endswith("synthesis.py"))  # fmt: skip
    main_thread, counts, stop = threading.get_ident(), Counter(), [False]

    def sample() -> None:
        while not stop[0]:
            f = sys._current_frames().get(main_thread)
            while f is not None and "/hlddc_opt/" not in f.f_code.co_filename:
                f = f.f_back
            if f is not None:
                mod = f.f_code.co_filename.split("/hlddc_opt/")[1]
                counts["refine/" if mod.startswith("refine/") else mod] += 1
            time.sleep(0.0005)

    th = threading.Thread(target=sample)
    th.start()
    ho.design(data, ex.reference, ex.sampling_time, order=order)
    stop[0] = True
    th.join()
    total = sum(counts.values()) or 1
    share = {k: v / total for k, v in counts.most_common()}
    return {"steps": steps, "share": share, "package": ho.__file__, "time": steps["design"],
            "entries": {}, "order": ""}  # fmt: skip


def where(base_tree: Path, names: list[str]) -> dict:
    """:func:`profile` of each design in both trees (one run each)."""
    return {name: {"base": run_tree(base_tree, "profile:" + name),
                   "new": run_tree(REPO, "profile:" + name)} for name in names}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="a7ebe49", help="the earlier commit (default a7ebe49)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per tree (best is kept)")
    ap.add_argument("--rows", default=",".join(ROWS), help="comma-separated workloads")
    ap.add_argument("--where", action="store_true", help="also profile both trees' designs")
    ap.add_argument("--output", default=str(RESULTS / "speed.json"), help="the JSON written")
    ap.add_argument("--from", dest="stored", help="check a stored run's JSON again")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        job = args.worker
        out = profile(job.split(":", 1)[1]) if job.startswith("profile:") else worker(job)
        print(MARK + json.dumps(out), flush=True)
        return 0
    if args.stored:
        return report(**_stored(Path(args.stored)), output=args.output)
    from hlddc_opt.refine.conic import TOLERANCES

    if TOLERANCES != TIGHT_GAP:
        raise SystemExit(f"TIGHT_GAP {TIGHT_GAP} is not this tree's TOLERANCES {TOLERANCES}")
    names = [x for x in args.rows.split(",") if x]
    unknown = set(names) - set(ROWS)
    if unknown:
        ap.error(f"unknown rows {sorted(unknown)}; known: {list(ROWS)}")
    base = subprocess.run(["git", "rev-parse", args.base], capture_output=True, text=True,
                          cwd=REPO, check=True).stdout.strip()  # fmt: skip
    head = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                          cwd=REPO, check=True).stdout.strip()  # fmt: skip
    load = [os.getloadavg()[0]]
    with tempfile.TemporaryDirectory(prefix="speed_base_") as tmp:
        wt = Path(tmp) / "tree"
        subprocess.run(["git", "worktree", "add", "--detach", str(wt), base], cwd=REPO,
                       check=True, capture_output=True)  # fmt: skip
        try:
            rows = measure(wt, names, args.repeat)
            prof = where(wt, [n for n in names if n in DESIGNS]) if args.where else None
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(wt)], cwd=REPO,
                           check=False, capture_output=True)  # fmt: skip
    load.append(os.getloadavg()[0])
    dn = denoise_comparison()
    from hlddc_opt._json import versions

    run = {"date": datetime.now(UTC).isoformat(timespec="seconds"), "base_commit": base,
           "tree_commit": head, "repeat": args.repeat, "load_average": load,
           "versions": versions()}  # fmt: skip
    return report(rows, dn, prof, run, output=args.output)


def _paired(row: dict) -> None:
    """The ratio of each adjacent (base, this tree) pair of runs: median and range."""
    pairs = [n / b for b, n in zip(row["base_runs_s"], row["new_runs_s"], strict=True)]
    row["paired_median"] = float(np.median(pairs))
    row["paired_range"] = [min(pairs), max(pairs)]


def _stored(path: Path) -> dict:
    """A stored run's rows, denoising comparison, profiles and run facts (``--from``)."""
    d = json.loads(path.read_text(encoding="utf-8"))
    for row in d["rows"]:
        _paired(row)
    keys = ("date", "base_commit", "tree_commit", "repeat", "load_average", "versions")
    run = {k: d[k] for k in keys}
    run["checked_again"] = datetime.now(UTC).isoformat(timespec="seconds")
    return {"rows": d["rows"], "dn": d["denoise"], "prof": d["where"], "run": run}


def report(rows: list[dict], dn: dict, prof: dict | None, run: dict, output: str) -> int:
    """Print the table and the checks of a run, write its JSON; 1 when a check fails."""
    head_line = (f"{'workload':<22} {'base s':>8} {'this s':>8} {'ratio':>6} {'limit':>6} "
                 f"{'ISE base':>10} {'ISE this':>10} {'max rel':>8} {'guar.':>5}")  # fmt: skip
    print("\n" + head_line + "\n" + "-" * len(head_line))
    for r in rows:
        same = "same" if not r["guarantees_differ"] else "DIFF"
        print(f"{r['name']:<22} {r['base_s']:8.2f} {r['new_s']:8.2f} {r['ratio']:6.2f} "
              f"{r['limit']:6.2f} {r['ise_base']:10.4g} {r['ise_new']:10.4g} "
              f"{r['ise_rel']:8.1e} {same:>5}")  # fmt: skip
    print("(ISE: of the true loop, summed over the sweep's rows and the 20 noisy designs; "
          "max rel: the largest relative difference of one design's ISE)")  # fmt: skip
    print("ratio of adjacent runs (base, this tree), median [range], the checked figure: "
          + "; ".join(f"{r['name']} {r['paired_median']:.2f} [{r['paired_range'][0]:.2f}, "
                      f"{r['paired_range'][1]:.2f}]" for r in rows))  # fmt: skip
    for r in rows:
        w = r.get("ise_worst")
        if w and r["ise_rel"] > 0:
            print(f"  largest ISE difference, {r['name']}: {w['entry']}: "
                  f"{w['base']:.6g} -> {w['new']:.6g}")  # fmt: skip
        tg = r.get("tight_gap")
        if tg:
            w = tg["ise_worst"] or {"entry": "-", "base": math.nan, "new": math.nan}
            print(f"  {r['name']} against the base with Clarabel's gap {TIGHT_GAP}: largest "
                  f"ISE difference {tg['ise_rel']:.1e} ({w['entry']}: {w['base']:.6g} -> "
                  f"{w['new']:.6g}); the base moved {tg['against_base']:.1e}")  # fmt: skip
        for line in r.get("status_differ", []):
            print(f"  status text, {r['name']}: {line}")
    n_exact = len(dn["exact"])
    fast = [r for r in dn["exact"] if r["fast_path"]]
    n_fast = len(fast)
    t_fast, t_full = sum(r["fast_s"] for r in fast), sum(r["full_s"] for r in fast)
    print(f"\ndenoising decision on exact data: {n_fast} of {n_exact} data sets by the fast "
          f"path ({t_fast:.2f} s against {t_full:.2f} s for the full fits of the same data), "
          f"every decision the full one's: {all(r['same'] for r in dn['exact'])}; "
          f"{dn['noisy_cases']} noisy data sets, {len(dn['noisy_claimed_exact'])} taken for "
          "exact")  # fmt: skip
    if prof:
        print("\nwhere the time goes (cProfile, cumulative s; the refinement includes the loop "
              "plant and the tracking objective it asks for):")  # fmt: skip
        print(f"  {'design':<22} {'tree':<5} " + " ".join(f"{k[:11]:>11}" for k in
                                                         ["design", *STEPS]))  # fmt: skip
        for name, p in prof.items():
            for tree in ("base", "new"):
                st = p[tree]["steps"]
                print(f"  {name:<22} {tree:<5} " + " ".join(f"{st[k]:11.3f}" for k in
                                                             ["design", *STEPS]))  # fmt: skip
        print("this tree, share of samples by module (innermost hlddc_opt frame):")
        for name, p in prof.items():
            top = ", ".join(f"{k} {v:.0%}" for k, v in list(p["new"]["share"].items())[:8])
            print(f"  {name}: {top}")

    checks = []
    for r in rows:
        checks.append((f"{r['name']}: at most {r['limit']:g}x the base's time (median of "
                       "the adjacent runs' ratios)", r["paired_median"] <= r["limit"],
                       f"{r['paired_median']:.2f}x (best of each {r['ratio']:.2f}x)"))  # fmt: skip
        ok, value, r["ise_check"] = ise_check(r)
        claim = f"{r['name']}: every ISE within {ISE_RTOL:.0%} of the base's"
        if r["ise_check"]["criterion"] != "each":
            claim += (" (the base's own designs move more with its solver's tolerance: "
                      "within its own largest move, the mean within 1%)")  # fmt: skip
        checks.append((claim, ok, value))
        checks.append((f"{r['name']}: the guarantees unchanged", not r["guarantees_differ"],
                       ", ".join(r["guarantees_differ"][:4]) or "same"))  # fmt: skip
        checks.append((f"{r['name']}: each tree repeats its designs", r["repeatable"],
                       "yes" if r["repeatable"] else "NO"))  # fmt: skip
    checks.append(
        (
            "fast denoising decision = full decision on exact data",
            all(r["same"] for r in dn["exact"]),
            f"{n_exact} data sets, {n_fast} fast",
        )
    )
    checks.append(("no noisy data set takes the fast path", not dn["noisy_claimed_exact"],
                   f"{len(dn['noisy_claimed_exact'])} of {dn['noisy_cases']}"))  # fmt: skip
    print("\n== checks ==")
    for claim, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {claim}: {value}")

    from hlddc_opt._json import write

    RESULTS.mkdir(exist_ok=True)
    write(output, {
        "benchmark": "speed",
        **run,
        "rows": rows,
        "denoise": dn,
        "where": prof,
        "checks": [{"claim": c, "ok": bool(ok), "value": v} for c, ok, v in checks],
    })  # fmt: skip
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
