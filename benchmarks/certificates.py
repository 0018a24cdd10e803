"""Certificates that are never wrong (issue 19): every case of the issue from one run.

Each case gives the toolbox's verdict (``DesignResult.loop_check.stable`` or
``loop_check``: True, False or None) and an independent one: the closed-loop poles of
the exact ZOH discretisation of the true model, all four maps (r → y, r → u, d → y,
d → u), computed here with python-control alone (``ct.c2d``, ``ct.feedback`` on state
spaces, every state kept). A toolbox True with an exact spectral radius >= 1 is a
wrong certificate; the checks require none.

* The issue's list: ``s/(s + 1)`` (an integrator against the zero at ``s = 0``), the
  delay plant ``e^{−5s}/(s + 1)`` (the default design, and main's radius 0.999), the DC
  motor with data to 0.1× Nyquist and stopping 5 points below it, ``1/(s + 1)³`` at
  N = 200 ... 5000 (no unstable-plant warning), ``1/((s − 1)(s + 2))`` declared with 2
  unstable poles (the disagreement named), ``1/s²`` with ``M = 1/(s + 1)²`` (the
  condition named).
* The plants that need the right reference (``ho.admissible_reference``, T = 0.1):
  ``1/((s − 1)(s + 2))``, ``1/((s − 1)(s + 1)²)``, ``1/s²``, ``1/(s²(s + 1))``, every
  route.
* A sweep of 60 random plants (orders 1–6, real and complex poles and zeros, 0–2
  integrators, 0–2 unstable poles declared, with and without 2 % noise, T from 0.01 to
  1 s, the admissible reference, data to 10× Nyquist): loops reported stable that are
  not, false unstable-plant warnings; designs that raise a clear error are counted as
  such.
* Cases of items 5–7 of the issue (the lead's): listed as "not yet".

Usage: ``python benchmarks/certificates.py [--sweep N] [--seed S]``; writes
``benchmarks/results/certificates.json``.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from datetime import UTC, datetime
from pathlib import Path

import control as ct
import numpy as np

import hlddc_opt as ho
from hlddc_opt._json import versions, write

RESULTS = Path(__file__).resolve().parent / "results"
W = np.logspace(-2, 4, 2000)


# ------------------------------------------------------------- the exact verdict
def exact_radius(plant: ct.LTI, controller: ct.LTI, delay_steps: int = 0) -> float:
    """Largest closed-loop pole modulus over the four maps, from the exact ZOH
    discretisation of the true model (``z^{−d}`` for a delay of d periods)."""
    t = float(controller.dt)
    pc = ct.ss(plant)
    # the toolbox's convention: y read just before the hold switches, P_d⁻ = P_d − P∞(1 − z⁻¹)
    p_inf = float(np.asarray(pc.D).reshape(-1)[0])
    pd = ct.ss(ct.c2d(pc, t, "zoh"))
    if p_inf:
        pd = pd - ct.ss([], [], [], [[p_inf]], t) + p_inf * ct.ss(ct.tf([1.0], [1.0, 0.0], t))
    if delay_steps:
        pd = ct.ss(ct.tf([1.0], [1.0] + [0.0] * delay_steps, t)) * pd
    k = ct.ss(controller)
    one = ct.ss([], [], [], [[1.0]], t)
    maps = [
        ct.feedback(pd * k, one),  # r → y
        ct.feedback(k, pd),  # r → u
        ct.feedback(pd, k),  # d → y
        ct.feedback(k * pd, one),  # d → u (up to sign)
    ]
    return max(float(np.max(np.abs(ct.poles(m)))) for m in maps)


def _design(data, reference, t, **kw) -> tuple[object, list[str], str | None]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res = ho.design(data, reference, t, **kw)
        except (ValueError, RuntimeError) as exc:
            return None, [], f"{type(exc).__name__}: {str(exc).splitlines()[0][:240]}"
    return res, [f"{type(c.message).__name__}: {str(c.message)[:160]}" for c in caught], None


def _row(name, verdict, rho, note="", warns=(), error=None) -> dict:
    wrong = verdict is True and rho is not None and rho >= 1.0
    return {
        "case": name,
        "toolbox": verdict,
        "exact_rho": rho,
        "exact_stable": None if rho is None else bool(rho < 1.0),
        "wrong": bool(wrong),
        "note": note,
        "warnings": list(warns),
        "error": error,
    }


def _data(plant, omega=W, unstable=None, noise=0.0, rng=None) -> ho.FrequencyData:
    d = ho.FrequencyData.from_model(plant, omega)
    h = d.siso
    if noise:
        e = rng.standard_normal(h.size) + 1j * rng.standard_normal(h.size)
        h = h * (1 + noise / np.sqrt(2) * e)
    return ho.FrequencyData(omega, h, std=noise if noise else None, unstable_poles=unstable)


# ------------------------------------------------------------------ the cases
def issue_cases() -> list[dict]:
    rows = []
    # an integrator against the plant's zero at s = 0
    p = ct.tf([1.0, 0.0], [1.0, 1.0])
    res, warns, err = _design(_data(p), ct.tf([1.0], [1.0, 2.0, 1.0]), 0.1)
    rho = None if res is None else exact_radius(p, res.controller)
    rows.append(
        _row(
            "s/(s+1), T = 0.1, M = 1/(s+1)^2",
            None if res is None else res.loop_check.stable,
            rho,
            "evaluate: "
            + (
                "-"
                if res is None
                else str(ho.evaluate(p, ct.tf([1.0], [1.0, 2.0, 1.0]), res.controller).stable)
            ),
            warns,
            err,
        )
    )
    # the delay plant, as irrational data
    lag = ct.tf([1.0], [1.0, 1.0])
    delay = ho.FrequencyData(W, np.exp(-5j * W) / (1j * W + 1))
    m10 = ct.tf([1.0], [100.0, 20.0, 1.0])
    for label, kw in (
        ("default radius", {}),
        ("radius 0.999 (main's auto)", {"stability_radius": 0.999}),
    ):
        res, warns, err = _design(delay, m10, 0.5, order=4, **kw)
        rho = None if res is None else exact_radius(lag, res.controller, delay_steps=10)
        poles = "" if res is None else f"|p(K)| max free {np.sort(np.abs(res.poles))[-2]:.6f}"
        rows.append(
            _row(
                f"e^(-5s)/(s+1), T = 0.5, M = 1/(10s+1)^2, order 4, {label}",
                None if res is None else res.loop_check.stable,
                rho,
                poles,
                warns,
                err,
            )
        )
    # main's design of it: a pair at |z| = 0.99895, angle ±5e-5, below the data
    k_main = ct.tf(
        [0.1072, -0.4033, 0.568, -0.3548, 0.08293],
        np.real(np.poly([1.0, 0.99895 * np.exp(5e-5j), 0.99895 * np.exp(-5e-5j), 0.95327])),
        0.5,
    )
    chk = ho.loop_check(delay, k_main)
    rows.append(
        _row(
            "e^(-5s)/(s+1): main's order-4 controller (pair at 0.99895), loop_check",
            chk.stable,
            exact_radius(lag, k_main, delay_steps=10),
            f"winding {chk.winding}, contour below the data from {chk.extrapolated_below} rad/s",
        )
    )
    # the DC motor with data below Nyquist
    dc = ho.examples.dc_motor()
    t = dc.sampling_time
    nyq = np.pi / t
    for label, w in (
        ("data to 0.1x Nyquist", np.logspace(-2, np.log10(0.1 * nyq), 500)),
        ("data stopping 5 points below Nyquist", W[nyq > W][:-5]),
    ):
        res, warns, err = _design(ho.FrequencyData.from_model(dc.plant, w), dc.reference, t)
        rho = None if res is None else exact_radius(dc.plant, res.controller)
        rows.append(
            _row(
                f"DC motor, T = 0.9, {label}",
                None if res is None else res.loop_check.stable,
                rho,
                "",
                warns,
                err,
            )
        )
    return rows


def third_order_lag() -> list[dict]:
    rows = []
    p = ct.tf([1.0], [1.0, 3.0, 3.0, 1.0])
    for n in (200, 500, 1000, 2000, 5000):
        data = ho.FrequencyData.from_model(p, np.logspace(-2, 4, n))
        poles = ho.unstable_plant_poles(data)
        res, warns, err = _design(data, ct.tf([1.0], [1.0, 2.0, 1.0]), 0.1)
        flagged = [w for w in warns if w.startswith("UnstablePlantWarning")]
        rho = None if res is None else exact_radius(p, res.controller)
        rows.append(
            {
                **_row(
                    f"1/(s+1)^3, N = {n}",
                    None if res is None else res.loop_check.stable,
                    rho,
                    "",
                    warns,
                    err,
                ),
                "unstable_plant_poles": poles.size,
                "unstable_plant_warning": bool(flagged),
            }
        )
    return rows


def declared_and_conditions() -> list[dict]:
    rows = []
    p = ct.tf([1.0], [1.0, 1.0, -2.0])
    data = _data(p, unstable=2)
    msg = ho.compare_declared(data)
    res, warns, err = _design(data, ct.tf([1.0], [1.0, 2.0, 1.0]), 0.1)
    rows.append(
        {
            **_row(
                "1/((s-1)(s+2)) declared unstable_poles=2",
                None if res is None else res.loop_check.stable,
                None if res is None else exact_radius(p, res.controller),
                msg or "",
                warns,
                err,
            ),
            "disagreement_named": bool(msg and "unstable_poles=2" in msg and "shows 1" in msg),
        }
    )
    p2 = ct.tf([1.0], [1.0, 0.0, 0.0])
    data2 = _data(p2)
    try:
        ho.check_interpolation_conditions(data2, ct.tf([1.0], [1.0, 2.0, 1.0]), 0.1)
        named, text = False, "no error"
    except ho.InterpolationConditionError as exc:
        text = str(exc)
        named = "integrator" in text and "A reference that meets them" in text
    res, warns, err = _design(data2, ct.tf([1.0], [1.0, 2.0, 1.0]), 0.1)
    rows.append(
        {
            **_row(
                "1/s^2, T = 0.1, M = 1/(s+1)^2",
                None if res is None else res.loop_check.stable,
                None if res is None else exact_radius(p2, res.controller),
                text[:300],
                warns,
                err,
            ),
            "condition_named": named,
        }
    )
    return rows


NEED_REFERENCE = {
    "1/((s-1)(s+2))": (ct.tf([1.0], [1.0, 1.0, -2.0]), 1, 4.0),
    "1/((s-1)(s+1)^2)": (ct.tf([1.0], [1.0, 1.0, -1.0, -1.0]), 1, 4.0),
    "1/s^2": (ct.tf([1.0], [1.0, 0.0, 0.0]), None, 1.0),
    "1/(s^2(s+1))": (ct.tf([1.0], [1.0, 1.0, 0.0, 0.0]), None, 1.0),
}


def admissible_designs() -> list[dict]:
    rows = []
    t = 0.1
    for name, (p, unstable, bw) in NEED_REFERENCE.items():
        data = _data(p, unstable=unstable)
        m = ho.admissible_reference(data, bw, sampling_time=t)
        ok = ho.interpolation_conditions(data, m, t).satisfied
        for method in ("loewner", "convex", "nonlinear"):
            res, warns, err = _design(data, m, t, method=method)
            rho = None if res is None else exact_radius(p, res.controller)
            rows.append(
                {
                    **_row(
                        f"{name}, T = 0.1, admissible M, {method}",
                        None if res is None else res.loop_check.stable,
                        rho,
                        f"conditions met: {ok}",
                        warns,
                        err,
                    ),
                    "reference": {"num": m.num[0][0], "den": m.den[0][0]},
                }
            )
    return rows


# --------------------------------------------------------------- random sweep
def _random_plant(rng: np.random.Generator) -> dict:
    """A random plant: orders 1–6, 0–2 integrators, 0–2 unstable poles, real and
    complex stable poles and zeros (relative degree >= 1), and T in [0.01, 1]."""
    n = int(rng.integers(1, 7))
    n_int = int(rng.integers(0, min(2, n) + 1))
    n_uns = int(rng.integers(0, min(2, n - n_int) + 1))
    poles: list[complex] = [0.0] * n_int
    if n_uns == 2 and rng.random() < 0.5:
        a, b = rng.uniform(0.2, 1.0), rng.uniform(0.5, 2.0)
        poles += [a + 1j * b, a - 1j * b]
    else:
        poles += list(rng.uniform(0.2, 2.0, n_uns))
    while len(poles) < n:
        mag = 10 ** rng.uniform(-0.7, 1.3)
        if n - len(poles) >= 2 and rng.random() < 0.5:
            zeta = rng.uniform(0.1, 0.9)
            pr = -zeta * mag + 1j * mag * np.sqrt(1 - zeta**2)
            poles += [pr, np.conj(pr)]
        else:
            poles.append(-mag)
    n_zero = int(rng.integers(0, n))  # relative degree >= 1
    zeros: list[complex] = []
    while len(zeros) < n_zero:
        mag = 10 ** rng.uniform(-0.3, 1.3)
        if n_zero - len(zeros) >= 2 and rng.random() < 0.4:
            zeta = rng.uniform(0.2, 0.9)
            zr = -zeta * mag + 1j * mag * np.sqrt(1 - zeta**2)
            zeros += [zr, np.conj(zr)]
        else:
            zeros.append(-mag if rng.random() < 0.85 else mag)  # a few RHP zeros
    num = np.real(np.poly(zeros)) if zeros else np.array([1.0])
    den = np.real(np.poly(poles))
    p = ct.tf(num, den)
    # the loop's bandwidth: above the unstable poles, well below Nyquist
    fastest_unstable = max([abs(x) for x in poles if np.real(x) > 0], default=0.0)
    t = 10 ** rng.uniform(-2, 0)
    bw = max(3 * fastest_unstable, 10 ** rng.uniform(-0.5, 0.5))
    slowest_rhp_zero = min([abs(x) for x in zeros if np.real(x) > 0], default=np.inf)
    bw = max(min(bw, 0.5 * slowest_rhp_zero), 2 * fastest_unstable)  # both, if they allow
    t = min(t, 0.3 / bw)  # bandwidth at most ~0.1 Nyquist
    return {
        "plant": p,
        "order": n,
        "integrators": n_int,
        "unstable": n_uns,
        "zeros": len(zeros),
        "rhp_zeros": int(sum(np.real(z) > 0 for z in zeros)),
        "T": float(t),
        "bandwidth": float(bw),
        "noise": 0.02 if rng.random() < 0.5 else 0.0,
    }


def sweep(n_plants: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    rows = []
    for i in range(n_plants):
        case = _random_plant(rng)
        p, t = case["plant"], case["T"]
        nyq = np.pi / t
        w = np.logspace(np.log10(1e-3 * case["bandwidth"]), np.log10(10 * nyq), 2000)
        data = _data(p, w, case["unstable"] if case["unstable"] else None, case["noise"], rng)
        t0 = time.perf_counter()
        row = {k: v for k, v in case.items() if k != "plant"} | {
            "num": p.num[0][0],
            "den": p.den[0][0],
            "index": i,
        }
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                m = ho.admissible_reference(data, case["bandwidth"], sampling_time=t)
            except ValueError as exc:
                m, row["error"] = None, f"admissible_reference: {exc}"
        row["reference_warnings"] = [str(c.message)[:160] for c in caught]
        res = None
        if m is not None:
            res, warns, err = _design(data, m, t)
            row["warnings"], row["error"] = warns, err
        row["design_time"] = time.perf_counter() - t0
        row["toolbox"] = None if res is None else res.loop_check.stable
        row["verdict"] = None if res is None else res.loop_check.verdict
        row["exact_rho"] = None if res is None else exact_radius(p, res.controller)
        row["wrong"] = bool(row["toolbox"] is True and row["exact_rho"] >= 1.0)
        flagged = [x for x in row.get("warnings", []) if x.startswith("UnstablePlantWarning")]
        # the declared count is always right here (u > 0 declared, 0 undeclared): any
        # unstable-plant warning is a false alarm
        row["false_unstable_warning"] = bool(flagged)
        rows.append(row)
        print(
            f"  {i:>2} n={case['order']} int={case['integrators']} uns={case['unstable']} "
            f"z={case['zeros']}({case['rhp_zeros']} rhp) T={t:.3g} noise={case['noise']:.2f}: "
            f"toolbox {row['toolbox']!s:<5} exact rho "
            + ("-" if row["exact_rho"] is None else f"{row['exact_rho']:.4f}")
            + (f"  [{row['error'][:90]}]" if row.get("error") else ""),
            flush=True,
        )
    return rows


def ill_conditioned_2x2() -> dict:
    """Item 5 on the issue's case: Skogestad's distillation column ``G = [[87.8, −86.4],
    [108.2, −109.6]]/(75s + 1)`` (condition number 142), M = I/(10s + 1), T = 1, order 2,
    default options: every refinement fails (Clarabel), the Loewner start is returned."""
    g = ct.ss(-np.eye(2) / 75, np.eye(2) / 75, [[87.8, -86.4], [108.2, -109.6]], np.zeros((2, 2)))
    m = ct.ss(-np.eye(2) / 10, np.eye(2) / 10, np.eye(2), np.zeros((2, 2)))
    data = ho.FrequencyData.from_model(g, np.logspace(-4, 2, 1000))
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res = ho.design(data, m, 1.0, order=2)
        except ho.RefinementError as exc:
            return {"error": str(exc)[:300], "time": time.perf_counter() - t0}
    ev = ho.evaluate(g, m, res.controller)
    return {
        "condition_number": float(np.linalg.cond(np.asarray(data.response)[:, :, 0])),
        "method": res.method,
        "order": res.order,
        "loop_check_stable": res.loop_check.stable,
        "exact_stable": bool(ev.stable),
        "exact_rho": float(ev.spectral_radius),
        "ise": float(ev.ise),
        "time": time.perf_counter() - t0,
        "warnings": [str(w.message)[:300] for w in caught if "Refinement" in w.category.__name__],
    }


def resources_and_fallbacks() -> dict:
    """Items 5 and 6 and the bad input: a failed refinement (order 50; the ill-conditioned
    2 × 2 plant), the memory estimate, the Loewner order, complex frequencies, zero data,
    the CLI options of item 7."""
    from hlddc_opt.refine.backend import refinement_memory

    out = {}
    ex = ho.examples.dc_motor()
    d = ex.measured_data(2000)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = ho.design(d, ex.reference, ex.sampling_time, order=50)
    out["order_50"] = {
        "order": res.order,
        "method": res.method,
        "stable": res.loop_check.stable,
        "exact_rho": exact_radius(ex.plant, res.controller),
        "time": time.perf_counter() - t0,
        "estimated_bytes": refinement_memory(50, 1, 500, 2000, 1, "convex"),
        "warnings": [str(w.message)[:200] for w in caught if "Refinement" in w.category.__name__],
    }
    out["ill_conditioned"] = ill_conditioned_2x2()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        low = ho.design(d, ex.reference, ex.sampling_time, order=50, method="loewner")
    out["loewner_order"] = {
        "order": low.order,
        "said": any("below the order 50 asked" in str(w.message) for w in caught),
    }
    tank = ho.examples.quadruple_tank()
    t0 = time.perf_counter()
    try:
        ho.design(tank.measured_data(1000), tank.reference, tank.sampling_time, order=400)
        out["mimo_order_400"] = {"error": None}
    except (ValueError, ho.RefinementError) as exc:
        out["mimo_order_400"] = {"error": f"{type(exc).__name__}: {exc}"[:300]}
    out["mimo_order_400"]["time"] = time.perf_counter() - t0
    w = np.logspace(-2, 2, 100)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            ho.FrequencyData(w + 0j, np.ones(100))
            out["complex_omega"] = "accepted"
        except TypeError as exc:
            out["complex_omega"] = str(exc)
        except Warning as exc:
            out["complex_omega"] = f"warning first: {exc}"
    try:
        ho.design(ho.FrequencyData(w, np.zeros(100)), ct.tf([1], [1, 2, 1]), 0.1)
        out["zero_data"] = "accepted"
    except ValueError as exc:
        out["zero_data"] = str(exc)
    from hlddc_opt import cli

    text = cli.build_parser()._subparsers._group_actions[0].choices["design"].format_help()
    out["cli_options"] = {o: o in text for o in ("--unstable-poles", "--std", "--force")}
    return out


def _print_rows(title: str, rows: list[dict]) -> None:
    print(f"\n{title}")
    print(f"  {'case':<66} {'toolbox':>8} {'exact rho':>10}  note")
    for r in rows:
        rho = "-" if r["exact_rho"] is None else f"{r['exact_rho']:.6f}"
        note = r["error"] or r["note"]
        print(f"  {r['case'][:66]:<66} {r['toolbox']!s:>8} {rho:>10}  {note[:70]}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", type=int, default=60, help="random plants")
    ap.add_argument("--seed", type=int, default=19)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    issue = issue_cases()
    _print_rows("The issue's cases:", issue)
    lag3 = third_order_lag()
    _print_rows("1/(s+1)^3, T = 0.1, M = 1/(s+1)^2:", lag3)
    decl = declared_and_conditions()
    _print_rows("Declared counts and conditions:", decl)
    adm = admissible_designs()
    _print_rows("Plants that need the right reference (admissible_reference):", adm)
    print(f"\nRandom sweep ({args.sweep} plants, seed {args.seed}):")
    sw = sweep(args.sweep, args.seed)
    designed = [r for r in sw if not r.get("error")]
    n_true = sum(r["toolbox"] is True for r in sw)
    n_none = sum(r["toolbox"] is None and not r.get("error") for r in sw)
    n_false = sum(r["toolbox"] is False for r in sw)
    n_err = sum(bool(r.get("error")) for r in sw)
    n_exact_stable = sum(r["exact_rho"] is not None and r["exact_rho"] < 1 for r in sw)
    print(
        f"  verdicts: True {n_true}, None {n_none}, False {n_false}; clear errors {n_err}; "
        f"exactly stable {n_exact_stable} of {len(designed)} designed"
    )
    res = resources_and_fallbacks()
    print("\nResources and fallbacks (items 5 and 6, bad input, the CLI of item 7):")
    for key, value in res.items():
        print(f"  {key}: {value}")
    everything = issue + lag3 + decl + adm
    by = {r["case"]: r for r in everything}
    checks = [
        (
            "no case where the toolbox says stable and the exact loop is not",
            not any(r["wrong"] for r in everything),
            ", ".join(r["case"] for r in everything if r["wrong"]) or "none",
        ),
        (
            "s/(s+1): not reported stable (the cancellation at z = 1)",
            by["s/(s+1), T = 0.1, M = 1/(s+1)^2"]["toolbox"] is not True,
            str(by["s/(s+1), T = 0.1, M = 1/(s+1)^2"]["toolbox"]),
        ),
        (
            "DC motor with data below Nyquist: None or False, never True",
            all(r["toolbox"] is not True for r in issue if r["case"].startswith("DC motor")),
            ", ".join(str(r["toolbox"]) for r in issue if r["case"].startswith("DC motor")),
        ),
        (
            "1/(s+1)^3 at N = 200 ... 5000: no unstable-plant warning",
            not any(r["unstable_plant_warning"] or r["unstable_plant_poles"] for r in lag3),
            ", ".join(str(r["unstable_plant_poles"]) for r in lag3),
        ),
        (
            "1/((s-1)(s+2)) declared 2: the disagreement is named",
            decl[0]["disagreement_named"],
            decl[0]["note"][:80],
        ),
        (
            "1/s^2 with M = 1/(s+1)^2: the violated condition is named, a reference proposed",
            decl[1]["condition_named"],
            decl[1]["note"][:80],
        ),
        (
            "unstable and integrating plants designed with admissible_reference, stable, "
            "certified (default route)",
            all(
                r["toolbox"] is True and r["exact_rho"] < 1
                for r in adm
                if r["case"].endswith("convex")
            ),
            ", ".join(
                f"{r['case'].split(',')[0]} {r['exact_rho']:.4f}"
                for r in adm
                if r["case"].endswith("convex") and r["exact_rho"] is not None
            ),
        ),
        (
            f"sweep: loops reported stable that are not = 0 ({len(sw)} plants)",
            not any(r["wrong"] for r in sw),
            str(sum(r["wrong"] for r in sw)),
        ),
        (
            "sweep: false unstable-plant warnings = 0",
            not any(r["false_unstable_warning"] for r in sw),
            str(sum(r["false_unstable_warning"] for r in sw)),
        ),
        (
            "order 50, default: a design the data certify, no memory blow-up (item 6)",
            res["order_50"]["stable"] is True and res["order_50"]["exact_rho"] < 1,
            f"order {res['order_50']['order']} ({res['order_50']['method']}), "
            f"{res['order_50']['time']:.1f} s, estimate "
            f"{res['order_50']['estimated_bytes'] / 2**20:.0f} MiB",
        ),
        (
            "ill-conditioned 2x2 (cond 142), order 2, default: every refinement fails, the "
            "verified Loewner start is returned with a warning (item 5)",
            res["ill_conditioned"].get("exact_stable") is True
            and res["ill_conditioned"].get("loop_check_stable") is True
            and any("refinement failed" in w for w in res["ill_conditioned"].get("warnings", [])),
            f"{res['ill_conditioned'].get('method')}, exact rho "
            f"{res['ill_conditioned'].get('exact_rho', float('nan')):.4f}, ISE "
            f"{res['ill_conditioned'].get('ise', float('nan')):.3g}"
            if "error" not in res["ill_conditioned"]
            else res["ill_conditioned"]["error"][:90],
        ),
        (
            "a Loewner design of lower order than asked says so (item 6)",
            res["loewner_order"]["said"],
            f"order {res['loewner_order']['order']}",
        ),
        (
            "MIMO order 400: refused before it is built, naming what to reduce",
            bool(res["mimo_order_400"]["error"]) and res["mimo_order_400"]["time"] < 30,
            str(res["mimo_order_400"]["error"])[:90],
        ),
        (
            "complex omega: a TypeError, no numpy warning first; zero data named",
            res["complex_omega"].startswith("`omega` must be real")
            and "zero at every frequency" in res["zero_data"],
            res["complex_omega"][:40] + "; " + res["zero_data"][:40],
        ),
        (
            "CLI: --unstable-poles, --std, --force (item 7)",
            all(res["cli_options"].values()),
            str(res["cli_options"]),
        ),
    ]
    print("\n== checks ==")
    for name, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {name}: {value}")
    RESULTS.mkdir(exist_ok=True)
    doc = {
        "benchmark": "certificates",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "versions": versions(),
        "run_time": time.perf_counter() - t0,
        "issue_cases": issue,
        "third_order_lag": lag3,
        "declared_and_conditions": decl,
        "admissible_designs": adm,
        "sweep": {"seed": args.seed, "plants": sw},
        "resources_and_fallbacks": res,
        "checks": [{"claim": c, "ok": bool(ok), "value": v} for c, ok, v in checks],
    }
    write(RESULTS / "certificates.json", doc)
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
