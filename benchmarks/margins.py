"""Margins from data against python-control on the true models, delay margins confirmed (issue 20).

For each loop: ``ho.margins(data, K)`` (the plant known only from frequency data: the
discrete plant ``P_d⁻`` by the aliasing sum) against python-control's
``stability_margins`` on the loop built from the true models, ``P_d⁻ K`` with ``P_d⁻``
from ``ct.c2d(P, T, "zoh")`` (for a biproper plant the feedthrough moved by one sample,
``− P∞ (1 − z⁻¹)``: the sampler reads ``y(kT⁻)``; for the delay plant ``z⁻²`` times the
ZOH model of its rational part). Compared: the gain margin python-control picks (the
crossing closest to 1 in ``|log g|``), the phase margin, the modulus margin
``min |1 + L|``, and the gain-crossover frequency. The delay margin (the largest extra
input delay that keeps the loop stable, computed from the data by the delayed
aliasing sum) is confirmed by the exact sampled-data loop: the spectral radius of the
closed loop with the continuous plant model and a fractional input delay (the
modified z-transform, ``ho.loop_spectral_radius``) just below (< 1) and just above (> 1).

Loops: the note's DC motor (T = 0.9 s) with its printed Tustin and HLDDC controllers
and with a design of ours (order 2); the flexible transmission (T = 0.02 s, biproper)
with the printed HLDDC controller and a design (order 8); the integrating plant
1/(s(s+1)) (T = 0.2 s, order 2), the lightly damped 1/(s² + 0.1 s + 1) (T = 0.1 s,
order 4) and the delay plant e^{−s}/(s + 1) given as irrational data (T = 0.5 s, order
3) of ``benchmarks/defaults.py``; a conditionally stable loop (1/(s(s+1)) with
16 (z − 0.8)²/(z(z − 1)), T = 0.1 s: a lower gain margin inside the band). Designs are
``ho.design`` with its defaults on the data. Data: the DC motor and the flexible
transmission 2000 log-spaced points in [0.01, 10⁴] rad/s (``measured_data``); the
others 1500 log-spaced points from 10⁻³ rad/s to 50× Nyquist (``defaults.py``), the
delay plant's margins on a uniform grid (0.05 rad/s to 2000 rad/s, 320× Nyquist: the
alias tail of a delay decays only as 1/k). A square MIMO loop (the quadruple tank,
T = 1 s, a diagonal PI, data 2000 points in [10⁻⁴, 10³] rad/s): its multiloop disk
margin against a direct search over the complex perturbation disc, its
loop-at-a-time gain and delay margins and the common delay margin against the exact
closed loop.

Run:  OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/margins.py
Writes benchmarks/results/margins.json; exit code 1 if a check fails.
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
import scipy.optimize as spo

import hlddc_opt as ho
from hlddc_opt._json import dumps, versions

RESULTS = Path(__file__).resolve().parent / "results"
#: agreement with python-control (the issue's figure)
RTOL = 1e-3
#: the delay margin is confirmed this close below and above
DELAY_RTOL = 1e-3
s = ct.tf("s")


# ----------------------------------------------------------------- the loops
def _log_data(plant, T: float, fn=None, n: int = 1500) -> ho.FrequencyData:
    """``benchmarks/defaults.py``'s data: n log-spaced points, 10⁻³ rad/s to 50× Nyquist."""
    w = np.logspace(-3, np.log10(50 * np.pi / T), n)
    return ho.FrequencyData.from_model(fn or plant, w)


def _design(data: ho.FrequencyData, reference, T: float, order: int) -> ct.LTI:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ho.design(data, reference, T, order=order).controller


def _pd_minus(plant: ct.TransferFunction, T: float) -> ct.TransferFunction:
    """``P_d⁻`` from python-control alone: ``c2d(P) − P∞ (1 − z⁻¹)``."""
    pd = ct.c2d(plant, T, "zoh")
    num, den = (np.trim_zeros(np.atleast_1d(x[0][0]), "f") for x in (plant.num, plant.den))
    if num.size < den.size:
        return pd
    return pd - float(num[0] / den[0]) * ct.tf([1, -1], [1, 0], T)


def loops() -> list[dict]:
    """name, data, controller, the true loop's ``P_d⁻`` and the model for the delay check."""
    dc, fx = ho.examples.dc_motor(), ho.examples.flexible_transmission()
    out = []
    d_dc, d_fx = dc.measured_data(2000), fx.measured_data(2000)
    for label, K in (
        ("note Tustin", dc.tustin_note),
        ("note HLDDC", dc.hlddc_note),
        ("design, order 2", _design(d_dc, dc.reference, 0.9, 2)),
    ):
        out.append({"plant": "dc motor", "controller": label, "T": 0.9, "data": d_dc, "K": K,
                    "model": dc.plant, "pd": _pd_minus(dc.plant, 0.9)})  # fmt: skip
    for label, K in (
        ("note HLDDC", fx.hlddc_note),
        ("design, order 8", _design(d_fx, fx.reference, 0.02, 8)),
    ):
        out.append({"plant": "flexible transmission", "controller": label, "T": 0.02,
                    "data": d_fx, "K": K, "model": fx.plant,
                    "pd": _pd_minus(fx.plant, 0.02)})  # fmt: skip
    for name, P, M, T, order in (
        ("integrating", 1 / (s * (s + 1)), 1 / (s + 1) ** 2, 0.2, 2),
        ("lightly damped (zeta 0.05)", 1 / (s**2 + 0.1 * s + 1), 1 / (0.7 * s + 1) ** 2, 0.1, 4),
    ):
        d = _log_data(P, T)
        out.append({"plant": name, "controller": f"design, order {order}", "T": T, "data": d,
                    "K": _design(d, M, T, order), "model": P, "pd": _pd_minus(P, T)})  # fmt: skip
    # the delay plant: e^{-s}/(s+1) as irrational data; the exact loop is z^-2 times
    # the ZOH model of 1/(s+1), and its delay check adds the plant's own 1 s
    T, G = 0.5, 1 / (s + 1)

    def fn(x):
        return np.exp(-x) / (x + 1)

    M = ct.tf(*ct.pade(1.0, 1)) / (s + 1) ** 2
    K = _design(_log_data(None, T, fn), M, T, 3)
    w = np.r_[np.logspace(-3, -1, 100, endpoint=False), np.arange(0.1, 2000.0, 0.05)]
    out.append({"plant": "delay e^-s/(s+1) (irrational data)", "controller": "design, order 3",
                "T": T, "data": ho.FrequencyData.from_model(fn, w), "K": K, "model": G,
                "pd": ct.c2d(G, T, "zoh") * ct.tf([1], [1, 0, 0], T),
                "own_delay": 1.0})  # fmt: skip
    T, P = 0.1, 1 / (s * (s + 1))
    out.append({"plant": "conditionally stable 1/(s(s+1))", "T": T, "data": _log_data(P, T),
                "controller": "16 (z-0.8)^2/(z(z-1))", "model": P, "pd": _pd_minus(P, T),
                "K": 16 * ct.tf(np.polymul([1, -0.8], [1, -0.8]), [1, -1, 0], T)})  # fmt: skip
    return out


# -------------------------------------------------------------- measurements
def _python_control(loop: ct.TransferFunction) -> dict:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gm, pm, sm, wpc, wgc, wms = ct.stability_margins(loop)
        every = ct.stability_margins(loop, returnall=True)
    return {
        "gm": float(gm), "pm": float(pm), "sm": float(sm), "wpc": float(wpc),
        "wgc": float(wgc), "wms": float(wms),
        "phase_crossovers": [[float(w), float(g)] for g, w in zip(every[0], every[3],
                                                                  strict=True)],
        "fell_back_to_frd": any("frd" in str(c.message) for c in caught),
    }  # fmt: skip


def _rel(a: float, b: float) -> float:
    if a == b:
        return 0.0
    return abs(a - b) / abs(b) if b else float("inf")


def run_siso(case: dict) -> dict:
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("error", ho.UnstableLoopWarning)
        mg = ho.margins(case["data"], case["K"])
    seconds = time.perf_counter() - t0
    loop = case["pd"] * case["K"]
    pc = _python_control(loop)
    # python-control's choice: the crossing closest to 1 in |log g|, among the finite
    # ones (with integrators it also reports ω ≈ 0 crossings where |L| > 1e6: the
    # indentation's arc at infinity, or phase noise around −180°); it stops below π/T,
    # so a crossing there is compared with −1/L(−1) of the true loop
    found = [(g, w) for w, g in pc["phase_crossovers"] if g > 1e-6]
    cands = [(mg.gain_margin, mg.gain_margin_frequency),
             (mg.lower_gain_margin, mg.lower_gain_margin_frequency)]  # fmt: skip
    g, g_w = min((c for c in cands if 0 < c[0] < np.inf), key=lambda c: abs(np.log(c[0])))
    if found:
        ref_g, ref_w = min(found, key=lambda c: abs(np.log(c[0])))
        source = "python-control"
    else:
        ref_g, ref_w = -1.0 / float(np.real(loop(-1.0))), np.pi / case["T"]
        source = "-1/L(-1) of the true loop (python-control finds no finite crossing)"
    err = {
        "gain_margin": _rel(g, ref_g),
        "phase_crossover_frequency": _rel(g_w, ref_w) if ref_w > 0 else abs(g_w),
        "phase_margin": _rel(mg.phase_margin, pc["pm"]),
        "modulus_margin": _rel(mg.modulus_margin, pc["sm"]),
        "gain_crossover_frequency": _rel(mg.phase_margin_frequency, pc["wgc"]),
    }
    own = case.get("own_delay", 0.0)
    tau = mg.delay_margin

    def rho(f: float) -> float:
        return ho.loop_spectral_radius(case["model"], case["K"], input_delay=own + tau * f)

    below, above = rho(1 - DELAY_RTOL), rho(1 + DELAY_RTOL)
    return {
        "plant": case["plant"],
        "controller": case["controller"],
        "T": case["T"],
        "data_points": case["data"].nfreq,
        "data_top_over_nyquist": float(case["data"].omega[-1] * case["T"] / np.pi),
        "margins": mg.to_dict(),
        "python_control": pc,
        "gain_margin_compared": g,
        "gain_margin_reference": ref_g,
        "gain_margin_reference_source": source,
        "relative_errors": err,
        "max_relative_error": max(v for v in err.values() if v is not None and v == v),
        "delay_margin": tau,
        "delay_margin_estimate": mg.delay_margin_estimate,
        "rho_below": below,
        "rho_above": above,
        "rho_below_1e-4": rho(1 - 1e-4),
        "rho_above_1e-4": rho(1 + 1e-4),
        "delay_confirmed": bool(below < 1 < above),
        "seconds": seconds,
    }


def _disc_search(m: np.ndarray) -> float:
    """``1/μ`` of a 2 × 2 ``M`` (diagonal complex Δ) by direct search over ``δ₁`` on a
    polar grid of the disc, ``δ₂`` solved from ``det(I + M Δ) = 0``."""
    r = np.linspace(0.0, 3.0, 3001)[:, None]
    th = np.linspace(0.0, 2 * np.pi, 2880, endpoint=False)[None, :]
    d1 = r * np.exp(1j * th)
    det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    d2 = -(1 + m[0, 0] * d1) / (m[1, 1] + det * d1)
    return float(np.min(np.maximum(np.abs(d1), np.abs(d2))))


def run_mimo() -> dict:
    ex = ho.examples.quadruple_tank()
    T = 1.0
    pi = ct.tf([1.05, -1.0], [1, -1], T)

    def ctrl(g=(1.0, 1.0)) -> ct.StateSpace:
        return ct.append(ct.ss(g[0] * pi), ct.ss(g[1] * pi))

    P, K = ex.plant, ctrl()
    data = ex.measured_data(2000)
    t0 = time.perf_counter()
    mg = ho.margins(data, K)
    seconds = time.perf_counter() - t0
    pd = ho.discretize(P, T)
    grid = mg.disk_margin_frequency * np.linspace(0.95, 1.05, 41)
    direct = []
    for wk in grid:
        z = np.exp(1j * wk * T)
        li = np.asarray(K(z)) @ np.asarray(pd(z))
        direct.append(_disc_search(np.linalg.inv(np.eye(2) + li) @ li - 0.5 * np.eye(2)))
    # polished: max(|δ₁|, |δ₂|) minimised over (ω, δ₁) from the best grid point
    k = int(np.argmin(direct))

    def worst(x: np.ndarray) -> float:
        z = np.exp(1j * x[0] * T)
        li = np.asarray(K(z)) @ np.asarray(pd(z))
        m = np.linalg.inv(np.eye(2) + li) @ li - 0.5 * np.eye(2)
        d1 = x[1] + 1j * x[2]
        det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
        return float(max(abs(d1), abs((1 + m[0, 0] * d1) / (m[1, 1] + det * d1))))

    z = np.exp(1j * grid[k] * T)
    li = np.asarray(K(z)) @ np.asarray(pd(z))
    m0 = np.linalg.inv(np.eye(2) + li) @ li - 0.5 * np.eye(2)
    r = np.linspace(0.0, 3.0, 3001)[:, None]
    th = np.linspace(0.0, 2 * np.pi, 2880, endpoint=False)[None, :]
    d1 = r * np.exp(1j * th)
    det = m0[0, 0] * m0[1, 1] - m0[0, 1] * m0[1, 0]
    obj = np.maximum(np.abs(d1), np.abs((1 + m0[0, 0] * d1) / (m0[1, 1] + det * d1)))
    i, j = np.unravel_index(np.argmin(obj), obj.shape)
    res = spo.minimize(worst, [grid[k], d1[i, j].real, d1[i, j].imag], method="Nelder-Mead",
                       options={"xatol": 1e-12, "fatol": 1e-14, "maxiter": 20000})  # fmt: skip
    alpha_direct = min(min(direct), float(res.fun))
    lo, hi = mg.disk_gain_range
    inside = [(lo * 1.01, lo * 1.01), (hi * 0.99, hi * 0.99), (lo * 1.01, hi * 0.99)]
    channels = []
    for j, sub in enumerate(mg.loop_at_a_time):
        g_lo, g_hi = np.ones(2), np.ones(2)
        g_lo[j], g_hi[j] = sub.gain_margin * (1 - 1e-4), sub.gain_margin * (1 + 1e-4)
        tau = np.zeros(2)
        tau[j] = sub.delay_margin
        channels.append({
            "gain_margin": sub.gain_margin,
            "phase_margin": sub.phase_margin,
            "delay_margin": sub.delay_margin,
            "gain_confirmed": bool(ho.loop_spectral_radius(P, ctrl(g_lo)) < 1
                                   < ho.loop_spectral_radius(P, ctrl(g_hi))),
            "delay_confirmed": bool(
                ho.loop_spectral_radius(P, K, input_delay=tau * (1 - DELAY_RTOL)) < 1
                < ho.loop_spectral_radius(P, K, input_delay=tau * (1 + DELAY_RTOL))),
        })  # fmt: skip
    tau = mg.delay_margin
    return {
        "plant": "quadruple tank (2x2)",
        "controller": "diagonal PI 1.05 - 1/z over 1 - 1/z",
        "T": T,
        "margins": mg.to_dict(),
        "disk_margin": mg.disk_margin,
        "disk_margin_direct_search": alpha_direct,
        "disk_relative_error": _rel(mg.disk_margin, alpha_direct),
        "full_disk_margin": mg.full_disk_margin,
        "gains_inside_the_disk_stable": all(
            ho.loop_spectral_radius(P, ctrl(g)) < 1 for g in inside
        ),
        "loop_at_a_time": channels,
        "delay_margin": tau,
        "delay_confirmed": bool(
            ho.loop_spectral_radius(P, K, input_delay=tau * (1 - DELAY_RTOL))
            < 1
            < ho.loop_spectral_radius(P, K, input_delay=tau * (1 + DELAY_RTOL))
        ),
        "seconds": seconds,
    }


# ---------------------------------------------------------------------- main
def main() -> int:
    RESULTS.mkdir(parents=True, exist_ok=True)
    rows = [run_siso(c) for c in loops()]
    print(f"{'plant':<36} {'controller':<22} {'GM':>7} {'PM deg':>7} {'MM':>6} "
          f"{'max rel err':>11} {'tau_max s':>10} {'PM/wc s':>8} {'rho-':>8} {'rho+':>8} "
          f"{'s':>5}")  # fmt: skip
    for r in rows:
        m = r["margins"]
        print(f"{r['plant']:<36} {r['controller']:<22} {r['gain_margin_compared']:7.4g} "
              f"{m['phase_margin']:7.3f} {m['modulus_margin']:6.4f} "
              f"{r['max_relative_error']:11.1e} {r['delay_margin']:10.5g} "
              f"{r['delay_margin_estimate']:8.4g} {r['rho_below']:8.6f} {r['rho_above']:8.6f} "
              f"{r['seconds']:5.1f}")  # fmt: skip
    mimo = run_mimo()
    print(f"\n{mimo['plant']}, {mimo['controller']}, T = {mimo['T']:g} s (from data, "
          f"{mimo['seconds']:.1f} s):")  # fmt: skip
    print(
        f"  multiloop disk margin {mimo['disk_margin']:.5f} (direct search over the disc "
        f"{mimo['disk_margin_direct_search']:.5f}), full-block {mimo['full_disk_margin']:.5f}"
    )
    for j, c in enumerate(mimo["loop_at_a_time"]):
        print(
            f"  channel {j}: gain margin {c['gain_margin']:.4g}, phase margin "
            f"{c['phase_margin']:.3f} deg, delay margin {c['delay_margin']:.4g} s"
        )
    print(f"  common delay margin {mimo['delay_margin']:.5g} s")
    checks = [
        (f"{len(rows)} SISO loops compared (at least 6)", len(rows) >= 6, len(rows)),
        (
            "gain, phase, modulus margins and crossover frequencies within 1e-3 of "
            "python-control on the true loop, every loop",
            all(r["max_relative_error"] <= RTOL for r in rows),
            max(r["max_relative_error"] for r in rows),
        ),
        (
            "delay margin confirmed by the exact sampled-data loop (fractional delay), "
            f"stable at (1 - {DELAY_RTOL:g}) tau and unstable at (1 + {DELAY_RTOL:g}) tau",
            all(r["delay_confirmed"] for r in rows),
            sum(r["delay_confirmed"] for r in rows),
        ),
        (
            "MIMO multiloop disk margin within 1e-3 of the direct search over the disc",
            mimo["disk_relative_error"] <= RTOL,
            mimo["disk_relative_error"],
        ),
        (
            "MIMO: gains inside the disk's range in both channels at once are stable",
            mimo["gains_inside_the_disk_stable"],
            mimo["gains_inside_the_disk_stable"],
        ),
        (
            "MIMO: loop-at-a-time gain and delay margins and the common delay margin "
            "confirmed by the exact closed loop",
            mimo["delay_confirmed"]
            and all(c["gain_confirmed"] and c["delay_confirmed"] for c in mimo["loop_at_a_time"]),
            mimo["delay_confirmed"],
        ),
    ]
    print("\n== checks ==")
    for claim, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {claim}: {value}")
    report = {
        "script": "benchmarks/margins.py",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "machine": platform.platform(),
        "versions": versions(),
        "rtol": RTOL,
        "delay_rtol": DELAY_RTOL,
        "siso": rows,
        "mimo": mimo,
        "checks": [{"claim": c, "holds": bool(ok), "measured": v} for c, ok, v in checks],
    }
    out = RESULTS / "margins.json"
    out.write_text(dumps(report, indent=1))
    print(f"\nwrote {out.relative_to(RESULTS.parent.parent)}")
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
