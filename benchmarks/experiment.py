"""From the experiment to the controller (issue 22): every figure of the issue from one run.

Each plant is continuous and simulated exactly under a zero-order hold at the
experiment's period ``Ts = T/20`` (:func:`hlddc_opt.simulate_zoh`: the matrix
exponential of the plant, the delay of ``e^{−s}`` a whole number of samples), the
output read just before the hold switches; white Gaussian output noise of 1 % and 5 %
of the output's RMS, 20 draws per level:

1. **The estimate** (:func:`hlddc_opt.estimate_frequency_data`, periodic, corrected
   to ``P(jω)`` for the hold) against the true ``P(jω)``: its relative error per
   frequency, and the calibration of its ``std`` (per frequency the RMS error over
   the draws over the RMS std, its median over the band, which should lie in
   [0.8, 1.25]). Noise-free: the error of the hold correction (the alias terms at Ts),
   against the estimate the report gives, and the exact route
   (:func:`hlddc_opt.discrete_plant_from_fast` on a folded multisine) against the
   exact ``P_d⁻`` at T.
2. **The design** from each estimate (``ho.design(data, M, T, order=n)``, default
   options) against the design from exact data on the same lines: the loop on the true
   plant (closed-loop poles of the exact ZOH loop, ``ho.evaluate``; for the delay plant
   ``ho.evaluate(G, M, K z^{−10})``, which is the loop with ``e^{−s}G`` exactly since
   the delay is 10 periods of T), stable in every draw, and the median ISE ratio. At
   1 %, diagnostics: the same estimates designed without their ``std``; for the delay
   plant, a multisine whose amplitudes rise with ω (``amplitudes=``).
3. **Multisine against chirp + Welch** of the same length and RMS (the chirp a log
   sweep over the same band, Welch's H1 with segments as long as the multisine's
   period; and white noise of the same RMS, Welch): the median error of each, Welch's
   at its bins nearest the multisine's lines (the same log-spread frequencies).
4. **A closed-loop experiment** on ``1/((s − 1)(s + 2))`` under a PI at Ts (the
   multisine injected as the reference): the indirect estimate, ``unstable_poles=1``,
   then a design at T = 0.1 with ``M = (a s + 1)/(0.25 s + 1)³``, ``a`` such that the
   ZOH-sampled ``M_d(e^{T}) = 1`` (DESIGN.md §8), started from the PI in place run at T
   (``design(..., initial=)``), stable on the true plant; the same designs without
   ``initial=`` as a diagnostic.
5. **A .mat round trip**: one estimate saved with :func:`scipy.io.savemat`, read back
   by :func:`hlddc_opt.io.read_frequency_data`, designed again: the same controller.

Usage: ``python benchmarks/experiment.py [--draws K]``; writes
``benchmarks/results/experiment.json``. Serial, a few minutes.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from datetime import UTC, datetime
from pathlib import Path

import control as ct
import numpy as np
import scipy.io

import hlddc_opt as ho
from hlddc_opt import _json

RESULTS = Path(__file__).resolve().parent / "results"
NOISE = (0.01, 0.05)
N_OVER = 20  # Ts = T/20
S = ct.tf("s")
DELAY = 1.0


def cases() -> list[dict]:
    """The plants: name, model, delay, T, reference, order, the band's bottom, the settling
    time the plan drops, the lines, the slowest time constant."""
    dc, fx = ho.examples.dc_motor(), ho.examples.flexible_transmission()
    return [
        {"name": "dc-motor", "plant": dc.plant, "delay": 0.0, "T": 0.9,
         "reference": dc.reference, "order": 2, "low": 0.05, "settling": 5.0, "lines": 150,
         "tau": 0.5},
        {"name": "flexible-transmission", "plant": fx.plant, "delay": 0.0, "T": 0.02,
         "reference": fx.reference, "order": 8, "low": 0.5, "settling": 20.0, "lines": 150,
         "tau": 1.87},
        {"name": "delay e^-s/(s+1)^2", "plant": 1 / (S + 1) ** 2, "delay": DELAY, "T": 0.1,
         "reference": ct.tf(*ct.pade(DELAY, 1)) / (0.7 * S + 1) ** 2, "order": 3,
         "low": 0.05, "settling": 15.0, "lines": 150, "tau": 1.0,
         "shaped": lambda w: 1 + w},
        {"name": "lightly damped 1/(s^2+0.1s+1)", "plant": 1 / (S**2 + 0.1 * S + 1),
         "delay": 0.0, "T": 0.1, "reference": 1 / (0.7 * S + 1) ** 2, "order": 4,
         "low": 0.02, "settling": 150.0, "lines": 200, "tau": 20.0},
    ]  # fmt: skip


def true_response(case: dict, omega: np.ndarray) -> np.ndarray:
    """``P(jω)``, the delay exactly."""
    s = 1j * omega
    return case["plant"](s) * np.exp(-case["delay"] * s)


def true_discrete(case: dict, t: float, omega: np.ndarray) -> np.ndarray:
    """The exact ``P_d⁻(e^{jωT})``: the delay a whole number of periods (z⁻ᵈ)."""
    d = round(case["delay"] / t)
    assert abs(d * t - case["delay"]) < 1e-12
    z = np.exp(1j * omega * t)
    return ho.discretize(case["plant"], t)(z) * z ** (-d)


def evaluate(case: dict, controller: ct.LTI) -> ho.Evaluation:
    """The exact hybrid loop with the true plant (delay: K z⁻ᵈ with the delay-free plant)."""
    t = float(controller.dt)
    d = round(case["delay"] / t)
    k = controller if d == 0 else controller * ct.tf([1.0], [1.0] + [0.0] * d, t)
    return ho.evaluate(case["plant"], case["reference"], k)


def _design(data: ho.FrequencyData, case: dict) -> dict:
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            extra = {"initial": case["initial"]} if "initial" in case else {}
            res = ho.design(data, case["reference"], case["T"], order=case["order"], **extra)
        except (ValueError, RuntimeError, ArithmeticError, np.linalg.LinAlgError) as exc:
            return {"ok": False, "error": f"{type(exc).__name__}: {exc}", "stable": False}
    ev = evaluate(case, res.controller)
    return {
        "ok": True,
        "stable": bool(ev.stable),
        "rho": float(ev.spectral_radius),
        "ise": float(ev.ise),
        "time": time.perf_counter() - t0,
        "warnings": sorted({w.category.__name__ for w in caught}),
        "num": np.asarray(res.controller.num[0][0], dtype=float),
        "den": np.asarray(res.controller.den[0][0], dtype=float),
    }


def _nearest(data: ho.FrequencyData, omega: np.ndarray) -> ho.FrequencyData:
    """The Welch bins nearest the multisine's lines: the same log-spread frequencies."""
    idx = np.abs(data.omega[None, :] - omega[:, None]).argmin(axis=1)
    return data.select(np.unique(idx))


def _calibration(errs: list, stds: list) -> tuple[float, np.ndarray]:
    ratio = np.sqrt(np.mean(np.square(errs), 0)) / np.sqrt(np.mean(np.square(stds), 0))
    return float(np.median(ratio)), ratio


def exact_route(case: dict) -> dict:
    """Noise-free, a folded multisine: the N-fold discrete plant at T against the exact one,
    and the continuous estimate's hold correction against P(jω)."""
    t = case["T"]
    ts = t / N_OVER
    period = N_OVER * int(np.ceil(2 * np.pi / (case["low"] * 4 * ts) / N_OVER))
    # the transient down to e^-28 (1e-12) before the two averaged periods
    periods = 2 + int(np.ceil((28 * case["tau"] + case["delay"]) / (period * ts)))
    exc = ho.multisine(ts, (case["low"] * 4, 0.9 * np.pi / t), lines=25, periods=periods,
                       fold=N_OVER, period_samples=period, seed=11)  # fmt: skip
    y = ho.simulate_zoh(case["plant"], exc.signal, ts, delay=case["delay"])
    tr = periods - 2
    fast = ho.estimate_frequency_data(exc.signal, y, ts, periods=periods, transient=tr,
                                      lines=exc.lines, kind="discrete")  # fmt: skip
    slow = ho.discrete_plant_from_fast(fast, t)
    exact = true_discrete(case, t, slow.omega)
    err = np.abs(slow.siso - exact) / np.abs(exact)
    return {"frequencies": slow.nfreq, "max_error": float(np.max(err)),
            "lines": int(exc.lines.size), "periods": periods}  # fmt: skip


def study(case: dict, draws: int) -> dict:
    """Noise-free and noisy experiments of one plant: estimates, designs, chirps."""
    t = case["T"]
    plan = ho.experiment_plan(t, (case["low"], 5 * np.pi / t), lines=case["lines"],
                              averaged_periods=4, settling_time=case["settling"])  # fmt: skip
    ts = plan.experiment_sampling_time
    exc = plan.multisine(seed=1)
    y0 = ho.simulate_zoh(case["plant"], exc.signal, ts, delay=case["delay"])
    rms = float(np.sqrt(np.mean(y0**2)))
    kw = {"periods": plan.periods, "transient": plan.transient_periods, "lines": exc.lines}
    clean, rep = ho.estimate_frequency_data(exc.signal, y0, ts, full_output=True, **kw)
    w = clean.omega
    truth = true_response(case, w)
    hold_err = np.abs(clean.siso - truth) / np.abs(truth)
    if case["delay"]:
        exact_data = ho.FrequencyData(w, truth)
    else:
        exact_data = ho.FrequencyData.from_model(case["plant"], w)
    exact = _design(exact_data, case)
    out = {
        "name": case["name"],
        "T": t,
        "order": case["order"],
        "plan": plan.to_dict(),
        "multisine": exc.to_dict(),
        "frequencies": int(w.size),
        "hold_error_max": float(np.max(hold_err)),
        "hold_error_below_nyquist": float(np.max(hold_err[w < np.pi / t])),
        "hold_error_estimate_max": float(np.max(rep.alias_error)),
        "feedthrough": float(rep.feedthrough[0, 0]),
        "feedthrough_source": rep.feedthrough_source[0],
        "exact_design": exact,
        "exact_route": exact_route(case),
        "levels": [],
    }
    chirp = ho.chirp(ts, (case["low"], 5 * np.pi / t), exc.signal.size, rms=exc.rms)
    yc0 = ho.simulate_zoh(case["plant"], chirp.signal, ts, delay=case["delay"])
    rms_c = float(np.sqrt(np.mean(yc0**2)))
    white = exc.rms * np.random.default_rng(7).standard_normal(exc.signal.size)
    yr0 = ho.simulate_zoh(case["plant"], white, ts, delay=case["delay"])
    rms_r = float(np.sqrt(np.mean(yr0**2)))
    nperseg = 2 ** int(np.ceil(np.log2(plan.period_samples)))
    for level in NOISE:
        rng = np.random.default_rng([int(1000 * level), len(case["name"])])
        errs, stds, designs, c_errs, c_stds, bare, r_errs = [], [], [], [], [], [], []
        mat_check = None
        for k in range(draws):
            yn = y0 + level * rms * rng.standard_normal(y0.size)
            data = ho.estimate_frequency_data(exc.signal, yn, ts, **kw)
            errs.append(np.abs(data.siso - truth) / np.abs(truth))
            stds.append(data.std)
            designs.append(_design(data, case))
            if level == NOISE[0]:  # diagnostic: the same estimate without its std
                bare.append(_design(ho.FrequencyData(data.omega, data.response), case))
            if k == 0 and level == NOISE[0]:
                mat_check = mat_round_trip(data, case, designs[-1])
            yc = yc0 + level * rms_c * rng.standard_normal(yc0.size)
            wel = ho.estimate_frequency_data(chirp.signal, yc, ts, nperseg=nperseg,
                                             band=(case["low"], 5 * np.pi / t))  # fmt: skip
            wel = _nearest(wel, w)
            tw = true_response(case, wel.omega)
            c_errs.append(np.abs(wel.siso - tw) / np.abs(tw))
            c_stds.append(wel.std)
            yr = yr0 + level * rms_r * rng.standard_normal(yr0.size)
            noise = ho.estimate_frequency_data(white, yr, ts, nperseg=nperseg,
                                               band=(case["low"], 5 * np.pi / t))  # fmt: skip
            noise = _nearest(noise, w)
            tr = true_response(case, noise.omega)
            r_errs.append(np.abs(noise.siso - tr) / np.abs(tr))
        calib, ratio = _calibration(errs, stds)
        c_calib, _ = _calibration(c_errs, c_stds)
        ise = np.array([d["ise"] if d["ok"] else np.inf for d in designs])
        ratios = ise / exact["ise"]
        out["levels"].append({
            "noise": level,
            "median_error": float(np.median(errs)),
            "p90_error": float(np.percentile(errs, 90)),
            "median_std": float(np.median(stds)),
            "calibration": calib,
            "calibration_p10_p90": [float(np.percentile(ratio, 10)),
                                    float(np.percentile(ratio, 90))],
            "designs": len(designs),
            "failures": sum(not d["ok"] for d in designs),
            "stable_rate": float(np.mean([d["stable"] for d in designs])),
            "median_ise_ratio": float(np.median(ratios)),
            "p90_ise_ratio": float(np.percentile(ratios, 90)),
            "max_ise_ratio": float(np.max(ratios)),
            "max_rho": float(max(d.get("rho", np.inf) for d in designs)),
            "warnings": sorted({x for d in designs for x in d.get("warnings", [])}),
            "chirp_welch_median_error": float(np.median(c_errs)),
            "chirp_welch_p90_error": float(np.percentile(c_errs, 90)),
            "chirp_welch_calibration": c_calib,
            "chirp_frequencies": int(c_errs[0].size),
            "noise_welch_median_error": float(np.median(r_errs)),
            "design_time_median": float(np.median([d.get("time", np.nan) for d in designs])),
            "without_std": None if not bare else {
                "stable_rate": float(np.mean([d["stable"] for d in bare])),
                "median_ise_ratio": float(np.median(
                    [d["ise"] / exact["ise"] if d["ok"] else np.inf for d in bare])),
            },
            "rows": [{k: v for k, v in d.items() if k not in ("num", "den")} for d in designs],
            "per_frequency": {
                "omega": w,
                "rms_error": np.sqrt(np.mean(np.square(errs), 0)),
                "rms_std": np.sqrt(np.mean(np.square(stds), 0)),
                "chirp_omega": wel.omega,
                "chirp_rms_error": np.sqrt(np.mean(np.square(c_errs), 0)),
            },
        })  # fmt: skip
        if mat_check is not None:
            out["mat_round_trip"] = mat_check
    if "shaped" in case:
        out["shaped"] = shaped_study(case, plan, draws)
    return out


def shaped_study(case: dict, plan: ho.ExperimentPlan, draws: int) -> dict:
    """Diagnostic, 1 %: the multisine's amplitudes rising with ω (``amplitudes=``), an
    even output signal-to-noise ratio for a plant that rolls off steeply."""
    t, ts = case["T"], plan.experiment_sampling_time
    exc = ho.multisine(ts, plan.band, period_samples=plan.period_samples, lines=plan.lines,
                       periods=plan.periods, amplitudes=case["shaped"], seed=1)  # fmt: skip
    y0 = ho.simulate_zoh(case["plant"], exc.signal, ts, delay=case["delay"])
    rms = float(np.sqrt(np.mean(y0**2)))
    kw = {"periods": plan.periods, "transient": plan.transient_periods, "lines": exc.lines}
    w = exc.omega
    exact = _design(ho.FrequencyData(w, true_response(case, w)), case)
    rng = np.random.default_rng(33)
    errs, stds, designs = [], [], []
    for _ in range(draws):
        data = ho.estimate_frequency_data(
            exc.signal, y0 + NOISE[0] * rms * rng.standard_normal(y0.size), ts, **kw
        )
        errs.append(np.abs(data.siso - true_response(case, w)) / np.abs(true_response(case, w)))
        stds.append(data.std)
        designs.append(_design(data, case))
    rms_std = np.sqrt(np.mean(np.square(stds), 0))
    at = np.argmin(np.abs(w - 1.3 * np.pi / t))
    return {
        "noise": NOISE[0],
        "calibration": _calibration(errs, stds)[0],
        "std_at_1.3_nyquist": float(rms_std[at]),
        "stable_rate": float(np.mean([d["stable"] for d in designs])),
        "median_ise_ratio": float(
            np.median([d["ise"] / exact["ise"] for d in designs if d["ok"]])
        ),
    }


def mat_round_trip(data: ho.FrequencyData, case: dict, first: dict) -> dict:
    """savemat of an estimate (w, H, std), read back, the same design."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "estimate.mat"
        scipy.io.savemat(path, {"w": data.omega, "H": data.siso, "std": data.std})
        back = ho.io.read_frequency_data(path)
    again = _design(back, case)
    same = (
        again["ok"]
        and first["ok"]
        and np.allclose(again["num"], first["num"], rtol=1e-12, atol=0)
        and np.allclose(again["den"], first["den"], rtol=1e-12, atol=0)
    )
    return {
        "data_equal": bool(
            np.array_equal(back.omega, data.omega)
            and np.array_equal(back.response, data.response)
            and np.array_equal(back.std, data.std)
        ),
        "same_controller": bool(same),
        "ise": again.get("ise"),
        "ise_first": first.get("ise"),
    }


def closed_loop(draws: int) -> dict:
    """1/((s − 1)(s + 2)) under a PI at Ts = T/20, T = 0.1: indirect estimate, design."""
    t = 0.1
    plant = 1 / ((S - 1) * (S + 2))
    den = (0.25 * S + 1) ** 3
    z = np.exp(t)
    m0, m1 = ct.c2d(1 / den, t, "zoh")(z), ct.c2d(S / den, t, "zoh")(z)
    a = float(np.real((1 - m0) / m1))
    reference = (a * S + 1) / den
    # the controller in place, run at T: the start of the refinement (design(initial=))
    pi_t = ct.c2d(ct.tf([5.0, 1.0], [1.0, 0.0]), t, "tustin")
    case = {"plant": plant, "delay": 0.0, "T": t, "reference": reference, "order": 2,
            "initial": pi_t}  # fmt: skip
    plan = ho.experiment_plan(t, (0.05, 5 * np.pi / t), lines=150, averaged_periods=4,
                              settling_time=20.0)  # fmt: skip
    ts = plan.experiment_sampling_time
    pi = ct.ss(ct.c2d(ct.tf([5.0, 1.0], [1.0, 0.0]), ts, "tustin"))  # 5 + 1/s
    pd = ho.discretize(plant, ts)
    to_u, to_y = ct.feedback(pi, pd), ct.feedback(pi * pd, 1)
    rho_pi = float(np.max(np.abs(to_y.poles())))
    r = plan.multisine(seed=2).signal
    u0, y0 = ho.simulate_zoh(to_u, r, ts), ho.simulate_zoh(to_y, r, ts)
    rms = float(np.sqrt(np.mean(y0**2)))
    kw = {"periods": plan.periods, "transient": plan.transient_periods, "excitation": r,
          "unstable_poles": 1}  # fmt: skip
    clean = ho.estimate_frequency_data(u0, y0, ts, **kw)
    truth = plant(1j * clean.omega)
    exact = _design(ho.FrequencyData(clean.omega, truth, unstable_poles=1), case)
    rng = np.random.default_rng(22)
    errs, stds, designs, bare = [], [], [], []
    plain = {k: v for k, v in case.items() if k != "initial"}
    for _ in range(draws):
        v = NOISE[0] * rms * rng.standard_normal(r.size)  # output noise, fed back
        un = u0 + ho.simulate_zoh(to_u, -v, ts)
        yn = y0 + ho.simulate_zoh(to_y, -v, ts) + v
        data = ho.estimate_frequency_data(un, yn, ts, **kw)
        errs.append(np.abs(data.siso - truth) / np.abs(truth))
        stds.append(data.std)
        designs.append(_design(data, case))
        bare.append(_design(data, plain))  # diagnostic: without initial=
    calib, _ = _calibration(errs, stds)
    ise = np.array([d["ise"] if d["ok"] else np.inf for d in designs])
    return {
        "a": a,
        "md_at_e_T": complex(ct.c2d(reference, t, "zoh")(z)),
        "pi_loop_spectral_radius": rho_pi,
        "noise": NOISE[0],
        "noise_free_max_error": float(np.max(np.abs(clean.siso - truth) / np.abs(truth))),
        "median_error": float(np.median(errs)),
        "calibration": calib,
        "exact_design": {k: v for k, v in exact.items() if k not in ("num", "den")},
        "stable_rate": float(np.mean([d["stable"] for d in designs])),
        "failures": sum(not d["ok"] for d in designs),
        "max_rho": float(max(d.get("rho", np.inf) for d in designs)),
        "median_ise_ratio": float(np.median(ise / exact["ise"])),
        "max_ise_ratio": float(np.max(ise / exact["ise"])),
        "pi_at_T_stable": bool(
            np.max(np.abs(ct.feedback(pi_t * ho.discretize(plant, t)).poles())) < 1
        ),
        "without_initial": {
            "failures": sum(not d["ok"] for d in bare),
            "stable_rate": float(np.mean([d["stable"] for d in bare])),
            "errors": sorted({d["error"][:120] for d in bare if not d["ok"]}),
        },
        "rows": [{k: v for k, v in d.items() if k not in ("num", "den")} for d in designs],
    }


def _table(rows: list[dict]) -> str:
    head = (
        f"{'plant':<30} {'noise':>5} {'err med':>8} {'std med':>8} {'calib':>6} "
        f"{'stable':>7} {'ISE/ISE0':>8} {'p90':>6} {'max':>6} {'chirp err':>9} {'ch.cal':>6} "
        f"{'noise err':>9}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        for c in r["levels"]:
            lines.append(
                f"{r['name']:<30} {100 * c['noise']:>4.0f}% {c['median_error']:>8.2e} "
                f"{c['median_std']:>8.2e} {c['calibration']:>6.2f} "
                f"{100 * c['stable_rate']:>6.0f}% {c['median_ise_ratio']:>8.3f} "
                f"{c['p90_ise_ratio']:>6.2f} {c['max_ise_ratio']:>6.2f} "
                f"{c['chirp_welch_median_error']:>9.2e} {c['chirp_welch_calibration']:>6.2f} "
                f"{c['noise_welch_median_error']:>9.2e}"
            )
    return "\n".join(lines)


def _checks(rows: list[dict], loop: dict) -> list[tuple[str, bool, str]]:
    out = []
    for r in rows:
        for c in r["levels"]:
            tag = f"{r['name']}, {100 * c['noise']:.0f} %"
            out.append((f"{tag}: std calibration in [0.8, 1.25]",
                        0.8 <= c["calibration"] <= 1.25, f"{c['calibration']:.3f}"))  # fmt: skip
            out.append((f"{tag}: every design stable on the true plant",
                        c["stable_rate"] == 1.0 and c["failures"] == 0,
                        f"{100 * c['stable_rate']:.0f} % stable, {c['failures']} failed, "
                        f"max rho {c['max_rho']:.4f}"))  # fmt: skip
            if c["noise"] == 0.01:
                out.append((f"{tag}: median ISE within 1.5x of the exact-data design",
                            c["median_ise_ratio"] <= 1.5,
                            f"{c['median_ise_ratio']:.3f}"))  # fmt: skip
        out.append((f"{r['name']}: exact-data design stable", r["exact_design"]["stable"],
                    f"rho {r['exact_design']['rho']:.4f}"))  # fmt: skip
        out.append((f"{r['name']}: hold-correction error within 2x its estimate (noise-free)",
                    r["hold_error_max"] <= 2 * r["hold_error_estimate_max"] + 1e-9,
                    f"{r['hold_error_max']:.2e} vs estimate "
                    f"{r['hold_error_estimate_max']:.2e}"))  # fmt: skip
        out.append((f"{r['name']}: N-fold discrete plant at T exact (noise-free)",
                    r["exact_route"]["max_error"] <= 1e-8,
                    f"{r['exact_route']['max_error']:.2e}"))  # fmt: skip
    flex = next(r for r in rows if r["name"] == "flexible-transmission")
    out.append(("flexible transmission: feedthrough estimated within 1 % (0.03616)",
                abs(flex["feedthrough"] / 0.03616 - 1) <= 0.01,
                f"{flex['feedthrough']:.6f} ({flex['feedthrough_source']})"))  # fmt: skip
    dc = next(r for r in rows if r["name"] == "dc-motor")
    m = dc["mat_round_trip"]
    out.append((".mat round trip: same data, same controller",
                m["data_equal"] and m["same_controller"],
                f"ISE {m['ise']:.6e} vs {m['ise_first']:.6e}"))  # fmt: skip
    out.append(("closed loop: M_d(e^T) = 1", abs(loop["md_at_e_T"] - 1) < 1e-12,
                f"a = {loop['a']:.6f}"))  # fmt: skip
    out.append(("closed loop: std calibration in [0.8, 1.25]",
                0.8 <= loop["calibration"] <= 1.25, f"{loop['calibration']:.3f}"))  # fmt: skip
    out.append(("closed loop: every design stable on the true plant",
                loop["stable_rate"] == 1.0 and loop["failures"] == 0,
                f"{100 * loop['stable_rate']:.0f} %, max rho {loop['max_rho']:.4f}"))  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=20, help="noise draws per level")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    rows = []
    for case in cases():
        t1 = time.perf_counter()
        rows.append(study(case, args.draws))
        print(f"{case['name']}: {time.perf_counter() - t1:.0f} s", flush=True)
    loop = closed_loop(args.draws)
    elapsed = time.perf_counter() - t0
    print()
    print(_table(rows))
    print("\nexact-data designs (same lines), hold correction and the exact route (noise-free):")
    for r in rows:
        e = r["exact_design"]
        print(
            f"  {r['name']:<30} ISE0 {e['ise']:.4e} (rho {e['rho']:.3f}); {r['frequencies']} "
            f"lines to {r['plan']['coverage']:.1f}x pi/T at Ts = T/{N_OVER}; hold correction "
            f"max {r['hold_error_max']:.1e} (below pi/T {r['hold_error_below_nyquist']:.1e}, "
            f"estimated {r['hold_error_estimate_max']:.1e}); N-fold P_d at T "
            f"{r['exact_route']['max_error']:.1e}"
        )
    print(
        f"\nclosed loop 1/((s-1)(s+2)), PI 5 + 1/s at Ts (loop rho "
        f"{loop['pi_loop_spectral_radius']:.5f}), {100 * loop['noise']:.0f} % noise: median "
        f"error {loop['median_error']:.2e}, "
        f"calibration {loop['calibration']:.2f}; design (order 2, a = {loop['a']:.5f}) stable "
        f"{100 * loop['stable_rate']:.0f} %, max rho {loop['max_rho']:.3f}, median ISE/ISE0 "
        f"{loop['median_ise_ratio']:.3f} (ISE0 {loop['exact_design']['ise']:.3e}); with "
        f"initial= the PI at T (stable alone: {loop['pi_at_T_stable']}); without it "
        f"{loop['without_initial']['failures']} of {len(loop['rows'])} designs fail"
    )
    print("\ndiagnostic, 1 %: the same estimates designed without their std (median ISE/ISE0):")
    for r in rows:
        c = r["levels"][0]
        print(
            f"  {r['name']:<30} with std {c['median_ise_ratio']:.3f}, without "
            f"{c['without_std']['median_ise_ratio']:.3f} (stable "
            f"{100 * c['without_std']['stable_rate']:.0f} %)"
        )
    for r in rows:
        if "shaped" in r:
            sh, flat = r["shaped"], r["levels"][0]["per_frequency"]
            at = np.argmin(np.abs(np.asarray(flat["omega"]) - 1.3 * np.pi / r["T"]))
            print(
                f"  {r['name']}, multisine amplitudes 1 + ω: std at 1.3 pi/T "
                f"{sh['std_at_1.3_nyquist']:.2g} (flat: {flat['rms_std'][at]:.2g}), "
                f"calibration {sh['calibration']:.2f}, stable {100 * sh['stable_rate']:.0f} %, "
                f"median ISE/ISE0 {sh['median_ise_ratio']:.3f}"
            )
    m = next(r for r in rows if r["name"] == "dc-motor")["mat_round_trip"]
    print(f".mat round trip (DC motor, 1 %): same data {m['data_equal']}, same controller "
          f"{m['same_controller']}")  # fmt: skip
    checks = _checks(rows, loop)
    print("\n== checks ==")
    for name, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {name}: {value}")
    print(f"\n{args.draws} draws per level, {elapsed:.0f} s")
    RESULTS.mkdir(exist_ok=True)
    _json.write(RESULTS / "experiment.json", {
        "benchmark": "experiment",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "versions": _json.versions(),
        "draws": args.draws,
        "oversampling": N_OVER,
        "cases": rows,
        "closed_loop": loop,
        "time": elapsed,
        "checks": [{"claim": c, "ok": ok, "value": v} for c, ok, v in checks],
    })  # fmt: skip
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
