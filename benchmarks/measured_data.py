"""Measured data (issue 9): noise, integrating and unstable plants, small periods, exact analysis.

In one run:

1. **Noise** (a Monte-Carlo study): both examples of the note, plant data measured
   over ``[10⁻², 10⁴]`` rad/s with complex Gaussian relative noise of 0, 0.5, 1, 2, 5
   and 10 %, 20 draws each; methods ``loewner``, ``convex``, ``nonlinear`` (exact
   target, the design defaults), the Tustin baseline and ``floor`` (the convex design
   on :func:`floor_fit`) on the same noisy data. Per cell: the success rate, the rate
   of loops stable on the exact check with the true plant, the median and 90th
   percentile of ISE / ISE of the noise-free design of the same method, and the
   designs whose true loop is unstable although they came back
   without an exception or a warning (must be 0). Then the flexible transmission at
   2 and 5 % with 1000 and 10 000 points (convex, 10 draws): whether the excess ISE
   is the data's statistical floor (it falls with N) or the design's fault; and the
   floor itself: the same design on the maximum-likelihood fit of the plant's true
   structure started at the true plant (:func:`floor_fit`, an oracle no user has: the
   best a fit-then-design route can do on these data).
2. **An integrating plant** 1/(s(s+1)²), reference 1/(s+1)³, data from 10⁻⁴ rad/s,
   T = 0.1 and 0.5, orders 2–4, every method: a stable loop or a clear error, never the
   marginal-modes message.
3. **Small and large periods**: the DC motor at T = 10⁻³, 10⁻² and 0.4 on both targets.
4. **An unstable plant** 1/((s − 1)(s + 1)²): with ``unstable_poles=1`` a design
   verified against the exact loop, or a clear error; without it, the warning.
5. **evaluate on a Padé(10) delay plant** against an independent simulation
   (``scipy.integrate.solve_ivp``, the held input piecewise constant).

Usage: ``python benchmarks/measured_data.py [--workers N] [--draws K]``; the study
runs on a local Dask cluster with ``--workers`` (``hlddc_opt.studies.parallel``), rows
identical to the serial run. Writes ``benchmarks/results/measured_data.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
import warnings
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import control as ct
import numpy as np
import scipy.linalg as spla
import scipy.signal as sig
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares

import hlddc_opt as ho
from hlddc_opt._json import jsonable, versions
from hlddc_opt.studies.parallel import dask_executor, map_tasks

RESULTS = Path(__file__).resolve().parent / "results"
NOISE = (0.0, 0.005, 0.01, 0.02, 0.05, 0.10)
#: "floor": the convex design on the oracle fit of the same noisy data (floor_fit)
METHODS = ("loewner", "convex", "nonlinear", "tustin", "floor")
EXAMPLES = {"dc-motor": 2, "flexible-transmission": 8}
POINTS = 1000
#: data sizes of the more-points study
SIZES = (POINTS, 10 * POINTS)


@dataclass(frozen=True)
class Task:
    """One noisy design (plain data: it travels to the workers by pickle)."""

    example: str
    sigma: float
    draw: int
    method: str
    points: int = POINTS


def _example(name: str) -> ho.examples.Example:
    return {
        "dc-motor": ho.examples.dc_motor,
        "flexible-transmission": ho.examples.flexible_transmission,
    }[name]()


def noisy_data(
    ex: ho.examples.Example, sigma: float, draw: int, points: int = POINTS
) -> ho.FrequencyData:
    """The plant measured with complex Gaussian relative noise, seeded by the draw."""
    data = ex.measured_data(points)
    if sigma == 0:
        return data
    rng = np.random.default_rng(1000 * draw + round(1e4 * sigma))
    n = (rng.standard_normal(data.nfreq) + 1j * rng.standard_normal(data.nfreq)) / np.sqrt(2)
    return data.with_response(data.siso * (1 + sigma * n))


def floor_fit(plant: ct.TransferFunction, data: ho.FrequencyData) -> ho.FrequencyData:
    """The oracle: the maximum-likelihood fit of the plant's own structure to `data`.

    Poles, residues and feedthrough of the true plant's modal form are the parameters
    (its order and pole structure known), the residual is weighted by ``1/|P(jω)|`` of
    the true plant (the noise's true relative size), and :func:`scipy.optimize.
    least_squares` starts at the true values: for Gaussian noise this is the efficient
    estimator, whose error no fit of the data can beat on average. Independent of
    :mod:`hlddc_opt`'s own fitting code.
    """
    omega = data.omega
    scale = float(omega[-1])
    x = 1j * omega / scale
    sys_ = ct.ss(plant)
    lam, v = np.linalg.eig(sys_.A)
    res = (sys_.C @ v).ravel() * np.linalg.solve(v, sys_.B).ravel()
    real = np.abs(lam.imag) <= 1e-12 * np.abs(lam)
    up = (lam.imag > 0) & ~real
    q0, s0 = lam[real].real / scale, res[real].real / scale  # real poles, residues
    p0, r0 = lam[up] / scale, res[up] / scale  # upper members of the pairs
    nq, k = q0.size, p0.size
    w = 1.0 / np.abs(ct.frequency_response(plant, omega).complex.ravel())
    h = data.siso

    def model(t: np.ndarray) -> np.ndarray:
        q, sr = t[:nq], t[nq : 2 * nq]
        u = t[2 * nq :]
        p = u[:k] + 1j * u[k : 2 * k]
        r = u[2 * k : 3 * k] + 1j * u[3 * k : 4 * k]
        pairs = np.sum(r / (x[:, None] - p) + np.conj(r) / (x[:, None] - np.conj(p)), 1)
        return t[-1] + np.sum(sr / (x[:, None] - q), 1) + pairs

    def resid(t: np.ndarray) -> np.ndarray:
        e = w * (model(t) - h)
        return np.concatenate([e.real, e.imag])

    t0 = np.concatenate([q0, s0, p0.real, p0.imag, r0.real, r0.imag, [float(sys_.D[0, 0])]])
    sol = least_squares(resid, t0, method="lm")
    return data.with_response(model(sol.x))


def run_task(task: Task) -> dict:
    """Design, then the exact check with the true plant; every failure is a row.

    ``method="floor"``: the convex design on :func:`floor_fit` of the noisy data.
    """
    ex = _example(task.example)
    order = EXAMPLES[task.example]
    data = noisy_data(ex, task.sigma, task.draw, task.points)
    out = {"task": task.__dict__, "ok": False, "error": None, "warnings": []}
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if task.method == "tustin":
                k = ho.tustin_baseline(data.thin(200), ex.reference, ex.sampling_time, order=order)
            elif task.method == "floor":
                fitted = floor_fit(ex.plant, data) if task.sigma else data
                T = ex.sampling_time
                k = ho.design(
                    fitted, ex.reference, T, order=order, method="convex", denoise=False
                ).controller
            else:
                k = ho.design(
                    data, ex.reference, ex.sampling_time, order=order, method=task.method
                ).controller
        except Exception as exc:  # a row, with the message
            out["error"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
            k = None
    out["warnings"] = sorted({w.category.__name__ for w in caught})
    out["time"] = time.perf_counter() - t0
    if k is None:
        return out
    ev = ho.evaluate(ex.plant, ex.reference, k)
    out.update(ok=True, stable=bool(ev.stable), ise=float(ev.ise), rho=ev.spectral_radius)
    return out


def _flagged(row: dict) -> bool:
    relevant = {
        "UnstableLoopWarning",
        "RefinementWarning",
        "LoopGuaranteeWarning",
        "UnstablePlantWarning",
        "TargetWarning",
    }
    return bool(set(row["warnings"]) & relevant)


def noise_study(draws: int, executor=None) -> tuple[list[dict], list[dict]]:
    tasks = [
        Task(name, s, d, m)
        for name in EXAMPLES
        for s in NOISE
        for d in (range(draws) if s else range(1))
        for m in METHODS
    ]
    rows = map_tasks(run_task, tasks, executor=executor, progress=True)
    ref = {(r["task"]["example"], r["task"]["method"]): r for r in rows if r["task"]["sigma"] == 0}
    cells = []
    for name in EXAMPLES:
        for s in NOISE:
            for m in METHODS:
                sel = [
                    r
                    for r in rows
                    if r["task"]["example"] == name
                    and r["task"]["sigma"] == s
                    and r["task"]["method"] == m
                ]
                base = ref[(name, m)].get("ise", np.nan)
                ok = [r for r in sel if r["ok"]]
                stable = [r for r in ok if r["stable"]]
                ratio = np.array([r["ise"] / base for r in stable]) if stable else np.array([])
                silent = [r for r in ok if not r["stable"] and not _flagged(r)]
                cells.append(
                    {
                        "example": name,
                        "sigma": s,
                        "method": m,
                        "n": len(sel),
                        "success_rate": len(ok) / len(sel),
                        "stable_rate": len(stable) / len(sel),
                        "median_ratio": float(np.median(ratio)) if ratio.size else np.nan,
                        "p90_ratio": float(np.quantile(ratio, 0.9)) if ratio.size else np.nan,
                        "silent_unstable": len(silent),
                        "errors": sorted({r["error"] for r in sel if r["error"]})[:3],
                    }
                )
    return rows, cells


def more_data_study(draws: int, executor=None) -> list[dict]:
    """The flexible transmission at 2 and 5 % noise with 1000 and 10 000 points (convex).

    The noise-free design matches the reference almost exactly (ISE 1.5e-7), so the
    ratio to it measures the noise's own contribution, which falls as 1/N: the test of
    whether a ratio above 2 at 1000 points is a floor of the data or a fault of the
    design. The ``floor`` rows are the same design on :func:`floor_fit` of the same
    draws (paired: the same noise).
    """
    sigmas, sizes = (0.02, 0.05), SIZES
    draws = min(draws, 10)
    tasks = [
        Task("flexible-transmission", s, d, m, n)
        for n in sizes
        for s in (0.0, *sigmas)
        for d in (range(draws) if s else range(1))
        for m in ("convex", "floor")
    ]
    rows = map_tasks(run_task, tasks, executor=executor, progress=True)

    def ratios(n, s, m, base):
        sel = [
            r
            for r in rows
            if r["task"]["points"] == n and r["task"]["sigma"] == s and r["task"]["method"] == m
        ]
        ok = np.array([r["ise"] / base for r in sel if r["ok"] and r["stable"]])
        return sel, ok

    cells = []
    for n in sizes:
        base = next(
            r
            for r in rows
            if r["task"]["points"] == n
            and r["task"]["sigma"] == 0
            and r["task"]["method"] == "convex"
        )
        for s in sigmas:
            sel, ratio = ratios(n, s, "convex", base["ise"])
            _, floor = ratios(n, s, "floor", base["ise"])
            cells.append(
                {
                    "points": n,
                    "sigma": s,
                    "n": len(sel),
                    "stable_rate": ratio.size / len(sel),
                    "median_ratio": float(np.median(ratio)) if ratio.size else np.nan,
                    "p90_ratio": float(np.quantile(ratio, 0.9)) if ratio.size else np.nan,
                    "floor_median_ratio": float(np.median(floor)) if floor.size else np.nan,
                    "floor_p90_ratio": float(np.quantile(floor, 0.9)) if floor.size else np.nan,
                    "base_ise": base["ise"],
                }
            )
    return cells


def integrating_plant() -> list[dict]:
    P = ct.tf([1.0], [1.0, 2.0, 1.0, 0.0])
    # relative degree 3, as the plant's: a reference with less roll-off asks for an
    # improper ideal controller, which no fixed-order causal design can follow
    M = ct.tf([1.0], [1.0, 3.0, 3.0, 1.0])
    data = ho.FrequencyData.from_model(P, np.logspace(-4, 3, 600))
    rows = []
    for T in (0.1, 0.5):
        for order in (2, 3, 4):
            for method in ("loewner", "convex", "nonlinear"):
                rows.append(
                    _case(
                        f"T={T} n={order}",
                        method,
                        P,
                        M,
                        lambda m=method, T=T, o=order: (
                            ho.design(data, M, T, order=o, method=m).controller
                        ),
                    )
                )
            rows.append(
                _case(
                    f"T={T} n={order}",
                    "tustin",
                    P,
                    M,
                    lambda T=T, o=order: ho.tustin_baseline(data.thin(200), M, T, order=o),
                )
            )
    return rows


def _case(label: str, method: str, plant, reference, build) -> dict:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            k = build()
        except Exception as exc:
            return {
                "case": label,
                "method": method,
                "ok": False,
                "error": f"{type(exc).__name__}: {exc}".splitlines()[0][:200],
                "warnings": sorted({w.category.__name__ for w in caught}),
            }
    ev = ho.evaluate(plant, reference, k)
    return {
        "case": label,
        "method": method,
        "ok": True,
        "stable": bool(ev.stable),
        "ise": ev.ise,
        "warnings": sorted({w.category.__name__ for w in caught}),
    }


def periods() -> list[dict]:
    ex = ho.examples.dc_motor()
    data = ex.measured_data(2000)
    rows = []
    for T in (1e-3, 1e-2, 0.4):
        for target in ("exact", "note"):
            for method in ("loewner", "convex"):
                rows.append(
                    _case(
                        f"T={T} {target}",
                        method,
                        ex.plant,
                        ex.reference,
                        lambda T=T, t=target, m=method: (
                            ho.design(
                                data, ex.reference, T, order=2, method=m, target=t
                            ).controller
                        ),
                    )
                )
    return rows


def unstable_plant() -> list[dict]:
    P = ct.tf([1.0], [1.0, 1.0, -1.0, -1.0])  # 1/((s - 1)(s + 1)^2)
    M = ct.tf([1.0], [0.25, 1.0, 1.0])
    data = ho.FrequencyData.from_model(P, np.logspace(-2, 3, 800))
    declared = data.with_response(data.siso, unstable_poles=1)
    rows = []
    for label, d in (("declared", declared), ("undeclared", data)):
        for method in ("loewner", "convex"):
            rows.append(
                _case(
                    label,
                    method,
                    P,
                    M,
                    lambda d=d, m=method: ho.design(d, M, 0.1, order=3, method=m).controller,
                )
            )
    return rows


def _balanced_tf2ss(sys):
    a, b, c, d = sig.tf2ss(sys.num[0][0], sys.den[0][0])
    _, (s, _) = spla.matrix_balance(a, permute=False, separate=True)
    return a * (s[None, :] / s[:, None]), b / s[:, None], c * s[None, :], d


def independent_ise(plant, reference, controller, t_final: float) -> float:
    """The hybrid loop's ISE by solve_ivp, interval by interval (an independent check)."""
    T = float(controller.dt)
    a, b, c, d = _balanced_tf2ss(plant)
    am, bm, cm, dm = _balanced_tf2ss(reference)
    n, nm = a.shape[0], am.shape[0]
    kd = np.asarray(controller.den[0][0], float)
    kn = np.asarray(controller.num[0][0], float)
    kn, kd = np.concatenate([np.zeros(kd.size - kn.size), kn]) / kd[0], kd / kd[0]
    e_past, u_past = np.zeros(kd.size), np.zeros(kd.size)
    x, u_prev = np.zeros(n + nm + 1), 0.0
    for k in range(int(np.ceil(t_final / T - 1e-9))):
        y = float(c[0] @ x[:n] + d[0, 0] * u_prev)
        e_past = np.roll(e_past, 1)
        e_past[0] = 1.0 - y
        u_past = np.roll(u_past, 1)
        u_past[0] = u_k = float(kn @ e_past - kd[1:] @ u_past[1:])

        def rhs(_, w, u_k=u_k):
            e = c[0] @ w[:n] + d[0, 0] * u_k - cm[0] @ w[n : n + nm] - dm[0, 0]
            return np.concatenate(
                [a @ w[:n] + b[:, 0] * u_k, am @ w[n : n + nm] + bm[:, 0], [e * e]]
            )

        t1 = min((k + 1) * T, t_final)
        x = solve_ivp(rhs, (k * T, t1), x, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
        u_prev = u_k
    return float(x[-1])


def pade_evaluate() -> dict:
    P = ct.tf(*ct.pade(0.5, 10)) * ct.tf([1.0], [1.0, 1.0])
    M = ct.tf([1.0], [0.25, 1.0, 1.0])
    K = ct.tf([0.4, -0.3], [1.0, -1.0], 0.1)
    ev = ho.evaluate(P, M, K, t_final=10.0)
    ref = independent_ise(P, M, K, 10.0)
    return {
        "ise": ev.ise,
        "independent": ref,
        "relative_error": abs(ev.ise - ref) / ref,
        "stable": bool(ev.stable),
    }


def _table(cells: list[dict]) -> str:
    head = (
        f"{'example':<22} {'noise':>5} {'method':<9} {'ok %':>5} {'stable %':>8} "
        f"{'med ISE/ISE0':>12} {'p90':>8} {'silent':>6}"
    )
    lines = [head, "-" * len(head)]
    for c in cells:
        lines.append(
            f"{c['example']:<22} {100 * c['sigma']:5.1f} {c['method']:<9} "
            f"{100 * c['success_rate']:5.0f} {100 * c['stable_rate']:8.0f} "
            f"{c['median_ratio']:12.3f} {c['p90_ratio']:8.3f} {c['silent_unstable']:6d}"
        )
    return "\n".join(lines)


def _checks(cells, more, integ, per, unst, pade) -> list[tuple[str, bool, str]]:
    out = []
    refined = [c for c in cells if c["method"] in ("convex", "nonlinear") and c["sigma"] <= 0.05]
    out.append(
        (
            "up to 5 % noise: 100 % of refined designs succeed and are stable",
            all(c["success_rate"] == 1 and c["stable_rate"] == 1 for c in refined),
            f"worst success {min(c['success_rate'] for c in refined):.2f}, stable "
            f"{min(c['stable_rate'] for c in refined):.2f}",
        )
    )
    worst = max(c["median_ratio"] for c in refined)
    out.append(
        (
            "up to 5 % noise: refined median ISE within 2x of the noise-free design",
            worst <= 2.0,
            f"worst median ratio {worst:.3f}",
        )
    )
    at_floor = []
    for c in refined:
        floor = next(
            f
            for f in cells
            if f["method"] == "floor" and f["example"] == c["example"] and f["sigma"] == c["sigma"]
        )
        ratio = c["median_ratio"] / floor["median_ratio"]
        at_floor.append((np.inf if np.isnan(ratio) else ratio, c, floor))  # nan: a failure
    worst_floor = max(at_floor, key=lambda t: t[0])
    out.append(
        (
            "up to 5 % noise: refined median ISE ratio within 1.25x of the statistical floor "
            "on the same draws (the convex design on the oracle maximum-likelihood fit)",
            worst_floor[0] <= 1.25,
            f"worst {worst_floor[0]:.3f} ({worst_floor[1]['example']}, "
            f"{100 * worst_floor[1]['sigma']:.1f} %, {worst_floor[1]['method']}: "
            f"{worst_floor[1]['median_ratio']:.3f}, floor {worst_floor[2]['median_ratio']:.3f})",
        )
    )
    for s in (0.02, 0.05):
        a, b = (next(c for c in more if c["sigma"] == s and c["points"] == n) for n in SIZES)
        out.append(
            (
                f"flexible transmission, {100 * s:.0f} % noise: the excess ISE "
                "(median ratio - 1) falls at least 3x with 10x the points",
                (b["median_ratio"] - 1) * 3 <= a["median_ratio"] - 1,
                f"median ratio {a['median_ratio']:.2f} at {SIZES[0]} points, "
                f"{b['median_ratio']:.2f} at {SIZES[1]}",
            )
        )
    for c in more:
        out.append(
            (
                f"flexible transmission, {100 * c['sigma']:.0f} % noise, {c['points']} points: "
                "refined median ISE ratio within 1.25x of the statistical floor (the oracle "
                "maximum-likelihood fit of the true structure)",
                c["median_ratio"] <= 1.25 * c["floor_median_ratio"],
                f"median ratio {c['median_ratio']:.2f}, floor {c['floor_median_ratio']:.2f}",
            )
        )
    ten = [c for c in cells if c["sigma"] == 0.10]
    # the Tustin baseline is the usual route, kept for comparison: it checks nothing
    silent = sum(c["silent_unstable"] for c in ten if c["method"] not in ("tustin", "floor"))
    silent_t = sum(c["silent_unstable"] for c in ten if c["method"] == "tustin")
    out.append(
        (
            "10 % noise: no unstable loop of a design (loewner, convex, nonlinear) without "
            "an exception or a warning",
            silent == 0,
            f"{silent} silent (the Tustin baseline, which checks nothing: {silent_t})",
        )
    )
    marginal = [r for r in integ if not r["ok"] and "marginal" in r["error"]]
    # the Tustin baseline is the comparison, not a design of ours: it does not warn
    bad = [
        r
        for r in integ
        if r["method"] != "tustin" and r["ok"] and not r["stable"] and not r["warnings"]
    ]
    ref_ok = all(r["ok"] and r["stable"] for r in integ if r["method"] in ("convex", "nonlinear"))
    out.append(
        (
            "integrating plant: refined designs stable; never the marginal-modes message; "
            "no silent unstable loop",
            ref_ok and not marginal and not bad,
            f"{len(marginal)} marginal, {len(bad)} silent unstable",
        )
    )
    per_ok = all(r["ok"] and r["stable"] for r in per)
    out.append(
        (
            "DC motor at T = 1e-3, 1e-2, 0.4, both targets: designs succeed and are stable",
            per_ok,
            ", ".join(
                f"{r['case']} {r['method']}: "
                f"{'stable' if r.get('stable') else r.get('error', 'UNSTABLE')}"
                for r in per
                if not (r["ok"] and r["stable"])
            )
            or "all",
        )
    )
    declared = [r for r in unst if r["case"] == "declared"]
    undeclared = [r for r in unst if r["case"] == "undeclared"]
    dec_ok = all((r["ok"] and r["stable"]) or (not r["ok"] and r["error"]) for r in declared)
    und_ok = all("UnstablePlantWarning" in r["warnings"] for r in undeclared)
    out.append(
        (
            "unstable plant: declared -> verified design or a clear error; undeclared -> "
            "the warning",
            dec_ok and und_ok,
            "; ".join(
                f"{r['case']} {r['method']}: "
                f"{'stable' if r.get('stable') else (r.get('error') or 'unstable')}"
                for r in unst
            ),
        )
    )
    out.append(
        (
            "evaluate on a Pade(10) delay plant within 1e-6 of an independent simulation",
            pade["relative_error"] <= 1e-6,
            f"relative error {pade['relative_error']:.2e}",
        )
    )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=0, help="local Dask workers (0: serial)")
    ap.add_argument("--draws", type=int, default=20, help="noise draws per level")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    with contextlib.ExitStack() as stack:
        executor = stack.enter_context(dask_executor(args.workers)) if args.workers else None
        rows, cells = noise_study(args.draws, executor)
        more = more_data_study(args.draws, executor)
    t_study = time.perf_counter() - t0
    integ, per, unst, pade = integrating_plant(), periods(), unstable_plant(), pade_evaluate()
    print(_table(cells))
    print("\nflexible transmission, convex, more points:")
    for c in more:
        print(
            f"  N = {c['points']:>5}  noise {100 * c['sigma']:.0f} %  stable "
            f"{100 * c['stable_rate']:.0f} %  median ISE/ISE0 {c['median_ratio']:.2f}  "
            f"p90 {c['p90_ratio']:.2f}  floor: median {c['floor_median_ratio']:.2f} "
            f"p90 {c['floor_p90_ratio']:.2f}  (ISE0 {c['base_ise']:.3e})"
        )
    print("\nintegrating plant 1/(s(s+1)^2), reference 1/(s+1)^3:")
    for r in integ:
        print(
            f"  {r['case']:<12} {r['method']:<9} "
            + (f"stable {r['stable']}, ISE {r['ise']:.3e}" if r["ok"] else r["error"])
            + (f"  warnings {r['warnings']}" if r["warnings"] else "")
        )
    print("\nDC motor, periods:")
    for r in per:
        print(
            f"  {r['case']:<14} {r['method']:<8} "
            + (f"stable {r['stable']}, ISE {r['ise']:.3e}" if r["ok"] else r["error"])
        )
    print("\nunstable plant 1/((s-1)(s+1)^2):")
    for r in unst:
        print(
            f"  {r['case']:<11} {r['method']:<8} "
            + (f"stable {r['stable']}" if r["ok"] else r["error"])
            + f"  warnings {r['warnings']}"
        )
    print(f"\nPade(10): evaluate ISE {pade['ise']:.10e}, independent {pade['independent']:.10e}")
    checks = _checks(cells, more, integ, per, unst, pade)
    print("\n== checks ==")
    for name, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {name}: {value}")
    print(
        f"\nnoise study: {len(rows)} designs in {t_study:.0f} s "
        f"({'serial' if not args.workers else f'{args.workers} Dask workers'})"
    )
    RESULTS.mkdir(exist_ok=True)
    doc = {
        "benchmark": "measured_data",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "versions": versions(),
        "points": POINTS,
        "draws": args.draws,
        "cells": cells,
        "rows": rows,
        "more_points": more,
        "integrating_plant": integ,
        "periods": per,
        "unstable_plant": unst,
        "pade10": pade,
        "study_time": t_study,
        "workers": args.workers,
        "checks": [{"claim": c, "ok": ok, "value": v} for c, ok, v in checks],
    }
    (RESULTS / "measured_data.json").write_text(json.dumps(jsonable(doc), indent=2) + "\n")
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
