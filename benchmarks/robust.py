"""One controller for several plants, hard bounds, margins from data (issue 20): every
figure of the issue's "Must show" from one run.

1. The flexible transmission with its first mode moved by the load,
   ``P_ℓ(s) = 0.03616 ℓ² (s − 140.5)(s − 40)³ / ((s² + 1.071 ℓ s + 157.9 ℓ²)(s² + 3.172 s
   + 1936))``, ℓ = 1, 0.85, 0.7: data of 2000 points on ``logspace(−1, log10(10π/T))``,
   T = 0.02 s, order 8, default options. Three nominal designs (one data set each) and the
   robust one (``ho.design([d1, d2, d3], ...)``), each measured on the three TRUE models:
   the exact sampled-data loop (``ho.evaluate``: stable, spectral radius, ISE over 4 s)
   and the modulus margin ``min |1 + P_d⁻ K|`` of the exact loop (``ho.discretize`` of the
   true model on a dense grid, the minimum polished). With the note's reference ``M`` and
   with the slower one ``M_5 = 25 A(s)/(s + 5)²``, ``A`` the all-pass part of the note's
   ``M = 100 A(s)/(s + 10)²`` (the same as ``M (s + 10)²/(s + 5)² / 4``, checked).
2. A process family ``k e^{−s}/(τ s + 1)``, k ∈ {0.5, 1, 2}, τ ∈ {5, 10, 20}: the delay as
   irrational data (1500 points on ``logspace(−3, log10(50π/T))``), T = 0.5 s, order 3,
   reference ``M = Padé₁(e^{−s})/(5 s + 1)²`` (unit static gain; the delay's first-order
   Padé, as ``benchmarks/margins.py``). Nine nominal designs and the robust one with
   ``modulus_margin=0.5`` (a hard bound), each on the nine true loops: the delay of 1 s
   is exactly two periods, so the exact loop is ``k/(τ s + 1)`` with the controller
   ``K z⁻²`` (``ho.evaluate``, ISE over its default horizon 20/0.2 = 100 s, and over
   2000 s), checked against ``ho.loop_spectral_radius(..., input_delay=1)``.
3. Hard bounds on the DC motor (T = 0.9 s, order 2 and 3, ``measured_data(2000)``):
   ``|S| <= 1.2`` (``sensitivity_weight=1/1.2``) and a high-pass bound on the control
   effort ``|W2 K S| <= 1``, ``W2(s) = s/(2.2 (s + 2))`` (``|K S| <= 2.2`` at high
   frequency; ``K S -> 1/P_d(1) ≈ 10`` at DC whatever the controller), each alone and
   both together: the nominal design violates each, the bounded designs meet them on
   an independent grid 10× denser than the loop grid (20 000 points, the exact
   discretised model), within 1 %; the ISE cost (``ho.evaluate``, default horizon 20 s).
   ``|S| <= 1/1.05`` everywhere (impossible for any controller: Bode's integral,
   ``∫ log|S| >= 0`` over the circle for a stable plant) and a constant ``W2 = 1/8``
   (below ``|P_d(1)| ≈ 0.1``) give the errors that name them.
4. ``ho.margins`` from data against python-control's ``stability_margins`` on the true
   loops: the 9 SISO loops of ``benchmarks/margins.py`` (its own functions) and the
   robust design of item 1 on its three plants (there python-control's polynomial route
   on ``ct.c2d(P) K`` fails numerically, recorded; the reference is python-control's
   ``stability_margins`` on the FRD of the exact loop on 40 000 points); the delay margin
   confirmed by the exact loop with a fractional input delay just below and above.
5. 5 % complex Gaussian relative noise on the family of item 1, ``std=0.05`` given, 20
   draws, the robust design with ``modulus_margin=0.5``: the share stable on the three
   true models and the modulus margin there against 0.9 × 0.5.
6. Time: the robust design of item 1 (note's reference) against one nominal design of
   the same data (ℓ = 1), best of 3 each, in this run; a cProfile of one robust design.

Run:  OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/robust.py [--draws N]
Writes benchmarks/results/robust.json; exit code 1 if a check fails.
"""

from __future__ import annotations

import argparse
import cProfile
import platform
import pstats
import sys
import time
import warnings
from datetime import UTC, datetime
from pathlib import Path

import control as ct
import numpy as np
import scipy.optimize as spo

import hlddc_opt as ho
from hlddc_opt._json import versions, write

sys.path.insert(0, str(Path(__file__).resolve().parent))
import margins as margins_bench

RESULTS = Path(__file__).resolve().parent / "results"
s = ct.tf("s")
#: dense grid of the independent checks: 10× the loop grid (defaults.LOOP_GRID = 2000)
DENSE = 20_000
#: the bounds are met "within 1 %"
BOUND_TOL = 0.01
LOADS = (1.0, 0.85, 0.7)
FLEX_T = 0.02
FLEX_T_FINAL = 4.0
PROC_T = 0.5
PROC_GAINS = (0.5, 1.0, 2.0)
PROC_TAUS = (5.0, 10.0, 20.0)
PROC_LAMBDA = 5.0
DC_T = 0.9
NOISE = 0.05
MARGIN = 0.5


def progress(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


#: the warnings of each design, by id of its result (``quiet_design``)
_WARNINGS: dict[int, list[str]] = {}


def quiet_design(*args, **kwargs) -> ho.DesignResult:
    """``ho.design`` with its warnings recorded (:func:`_warnings_of`)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = ho.design(*args, **kwargs)
    _WARNINGS[id(res)] = sorted({f"{type(w.message).__name__}: {w.message}" for w in caught})
    return res


def _warnings_of(res: ho.DesignResult) -> list[str]:
    return _WARNINGS.get(id(res), [])


def _coeffs(K: ct.LTI) -> dict:
    return {"num": np.asarray(K.num[0][0]).tolist(), "den": np.asarray(K.den[0][0]).tolist()}


# ----------------------------------------------------------- exact true loops
def dense_grid(T: float, low: float, n: int = DENSE) -> np.ndarray:
    """``n`` points over ``(low, π/T)``: log-spaced to π/(2T), linear above."""
    nyq = np.pi / T
    lg = np.logspace(np.log10(low), np.log10(0.5 * nyq), n // 2, endpoint=False)
    return np.unique(np.r_[lg, np.linspace(0.5 * nyq, nyq * (1 - 1e-9), n - n // 2)])


class TrueLoop:
    """A true continuous plant (with an input delay of whole periods) and its exact
    ``P_d⁻`` on the dense grid, reused for every controller."""

    def __init__(
        self, name: str, plant: ct.LTI, T: float, *, delay_steps: int = 0, low: float = 1e-3
    ) -> None:
        self.name, self.plant, self.T, self.delay_steps = name, plant, T, delay_steps
        self.pd = ho.discretize(plant, T, input_delay=delay_steps * T)
        self.w = dense_grid(T, low)
        self.z = np.exp(1j * self.w * T)
        self.p = np.asarray(self.pd(self.z)).ravel()

    def _pz(self, w: float) -> complex:
        return complex(np.asarray(self.pd(np.exp(1j * w * self.T))).ravel()[0])

    def modulus_margin(self, K: ct.LTI) -> tuple[float, float]:
        """``min |1 + P_d⁻ K|`` on the dense grid, polished around the grid minimum."""
        f = np.abs(1 + self.p * np.asarray(K(self.z)).ravel())
        i = int(np.argmin(f))
        lo, hi = self.w[max(i - 1, 0)], self.w[min(i + 1, self.w.size - 1)]
        if hi <= lo:
            return float(f[i]), float(self.w[i])

        def g(w: float) -> float:
            return abs(1 + self._pz(w) * complex(np.asarray(K(np.exp(1j * w * self.T)))))

        r = spo.minimize_scalar(
            g, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10 * hi}
        )
        return (float(r.fun), float(r.x)) if r.fun < f[i] else (float(f[i]), float(self.w[i]))

    def measure(
        self, K: ct.LTI, M: ct.LTI, t_final: float | None = None, long: float | None = None
    ) -> dict:
        """The exact sampled-data loop of this plant with `K`: ``ho.evaluate`` (the
        delay as ``z^{−d}`` in front of the controller, exact for whole periods)."""
        Ke = K * ct.tf([1.0], [1.0] + [0.0] * self.delay_steps, self.T) if self.delay_steps else K
        ev = ho.evaluate(self.plant, M, Ke, t_final=t_final)
        rho = ho.loop_spectral_radius(self.plant, K, input_delay=self.delay_steps * self.T)
        mm, mm_w = self.modulus_margin(K)
        out = {
            "plant": self.name,
            "stable": bool(ev.stable),
            "spectral_radius": float(ev.spectral_radius),
            "spectral_radius_delay_check": float(rho),
            "ise": float(ev.ise),
            "t_final": float(ev.t_final),
            "modulus_margin": mm if ev.stable else float("nan"),
            "min_abs_1_plus_L": mm,
            "modulus_margin_frequency": mm_w,
        }
        if long is not None:
            out["ise_long"] = float(ho.evaluate(self.plant, M, Ke, t_final=long).ise)
            out["t_long"] = float(long)
        return out


def summary(rows: list[dict]) -> dict:
    """Worst ISE, smallest modulus margin, all stable."""
    return {
        "all_stable": all(r["stable"] for r in rows),
        "worst_ise": max(r["ise"] for r in rows),
        "worst_plant": max(rows, key=lambda r: r["ise"])["plant"],
        "min_modulus_margin": min(r["modulus_margin"] for r in rows)
        if all(r["stable"] for r in rows)
        else float("nan"),
        "max_spectral_radius": max(r["spectral_radius"] for r in rows),
    }


# --------------------------------------------------------- 1. the load family
def flex_plant(ell: float) -> ct.TransferFunction:
    return (
        0.03616
        * ell**2
        * (s - 140.5)
        * (s - 40) ** 3
        / ((s**2 + 1.071 * ell * s + 157.9 * ell**2) * (s**2 + 3.172 * s + 1936))
    )


def flex_grid() -> np.ndarray:
    return np.logspace(-1, np.log10(10 * np.pi / FLEX_T), 2000)


def slow_reference(M: ct.TransferFunction) -> tuple[ct.TransferFunction, dict]:
    """``25 A(s)/(s + 5)²`` from the note's ``M = 100 A(s)/(s + 10)²``: the all-pass part
    ``A`` (M's zeros over its poles other than the double pole at −10), checked."""
    zeros, poles = ct.zeros(M), ct.poles(M)
    keep = np.abs(poles + 10.0) > 1e-6
    if np.count_nonzero(~keep) != 2:
        raise RuntimeError(f"the note's reference has no double pole at -10: {poles}")
    num_a, den_a = np.real(np.poly(zeros)), np.real(np.poly(poles[keep]))
    A = ct.tf(num_a, den_a) * (np.polyval(den_a, 0) / np.polyval(num_a, 0))
    w = np.logspace(-2, 4, 400)
    a_mag = np.abs(np.asarray(A(1j * w)).ravel())
    m_back = 100 * A / (s + 10) ** 2
    slow = ct.tf(25 * A.num[0][0], np.polymul(A.den[0][0], [1.0, 10.0, 25.0]))
    lead = M * (s + 10) ** 2 / (s + 5) ** 2 * 0.25
    m_slow, m_lead = (np.asarray(x(1j * w)).ravel() for x in (slow, lead))
    m_note, m_rebuilt = (np.asarray(x(1j * w)).ravel() for x in (M, m_back))
    check = {
        "allpass_max_deviation": float(np.max(np.abs(a_mag - 1))),
        "note_rebuilt_rel_error": float(np.max(np.abs(m_rebuilt - m_note) / np.abs(m_note))),
        "vs_M_times_(s+10)^2/(s+5)^2/4": float(np.max(np.abs(m_slow - m_lead) / np.abs(m_lead))),
        "static_gain": float(np.real(np.asarray(slow(0.0)).ravel()[0])),
        "poles": np.sort_complex(ct.poles(slow)).tolist(),
    }
    return slow, check


def flex_family(M: ct.TransferFunction, label: str) -> dict:
    plants = [flex_plant(ell) for ell in LOADS]
    data = [ho.FrequencyData.from_model(P, flex_grid()) for P in plants]
    loops = [
        TrueLoop(f"l={ell:g}", P, FLEX_T, low=0.05) for ell, P in zip(LOADS, plants, strict=True)
    ]
    designs = {}
    for ell, d in zip(LOADS, data, strict=True):
        progress(f"flexible family ({label}): nominal design l = {ell:g}")
        t0 = time.perf_counter()
        res = quiet_design(d, M, FLEX_T, order=8)
        dt = time.perf_counter() - t0
        rows = [lp.measure(res.controller, M, FLEX_T_FINAL) for lp in loops]
        designs[f"nominal l={ell:g}"] = {
            "rows": rows,
            "summary": summary(rows),
            "seconds": dt,
            "warnings": _warnings_of(res),
            "controller": _coeffs(res.controller),
        }
    progress(f"flexible family ({label}): robust design of the three data sets")
    t0 = time.perf_counter()
    res = quiet_design(data, M, FLEX_T, order=8)
    dt = time.perf_counter() - t0
    rows = [lp.measure(res.controller, M, FLEX_T_FINAL) for lp in loops]
    for r, pr in zip(rows, res.plants, strict=True):
        r["data_modulus_margin"] = float(pr.loop_check.modulus_margin)
        r["data_stable"] = bool(pr.loop_check.winding_stable)
    designs["robust"] = {
        "rows": rows,
        "summary": summary(rows),
        "seconds": dt,
        "status": res.refinement.status,
        "objectives": list(res.refinement.objectives),
        "warnings": _warnings_of(res),
        "controller": _coeffs(res.controller),
    }
    return {
        "reference": label,
        "designs": designs,
        "robust_result": res,
        "data": data,
        "plants": plants,
    }


# ------------------------------------------------------- 2. the process family
def process_family() -> dict:
    T = PROC_T
    M = ct.tf(*ct.pade(1.0, 1)) / (PROC_LAMBDA * s + 1) ** 2
    w = np.logspace(-3, np.log10(50 * np.pi / T), 1500)
    fam = [(k, tau) for k in PROC_GAINS for tau in PROC_TAUS]

    def response(k: float, tau: float):
        return lambda x: k * np.exp(-x) / (tau * x + 1)

    data = [ho.FrequencyData.from_model(response(k, tau), w) for k, tau in fam]
    loops = [
        TrueLoop(f"k={k:g},tau={tau:g}", k / (tau * s + 1), T, delay_steps=2, low=1e-4)
        for k, tau in fam
    ]
    designs = {}
    for (k, tau), d in zip(fam, data, strict=True):
        progress(f"process family: nominal design k = {k:g}, tau = {tau:g}")
        t0 = time.perf_counter()
        res = quiet_design(d, M, T, order=3)
        dt = time.perf_counter() - t0
        rows = [lp.measure(res.controller, M, long=2000.0) for lp in loops]
        designs[f"nominal k={k:g},tau={tau:g}"] = {
            "rows": rows,
            "summary": summary(rows),
            "seconds": dt,
            "warnings": _warnings_of(res),
            "controller": _coeffs(res.controller),
        }
    progress("process family: robust design of the nine data sets (modulus_margin=0.5)")
    t0 = time.perf_counter()
    res = quiet_design(data, M, T, order=3, modulus_margin=MARGIN)
    dt = time.perf_counter() - t0
    rows = [lp.measure(res.controller, M, long=2000.0) for lp in loops]
    for r, pr, obj in zip(rows, res.plants, res.refinement.objectives, strict=True):
        r["data_modulus_margin"] = float(pr.loop_check.modulus_margin)
        r["design_objective"] = float(obj)
        r["tracking_ise_predicted"] = float(pr.tracking.ise) if pr.tracking else None
    designs["robust"] = {
        "rows": rows,
        "summary": summary(rows),
        "seconds": dt,
        "status": res.refinement.status,
        "objectives": list(res.refinement.objectives),
        "warnings": _warnings_of(res),
        "controller": _coeffs(res.controller),
        "controller_poles": np.asarray(ct.poles(res.controller)).tolist(),
    }
    # the design's own tracking objective (n_base of the design) against the converged one
    from hlddc_opt.tracking import TrackingObjective

    quad = []
    for (k, tau), d in zip(fam, data, strict=True):
        row = {"plant": f"k={k:g},tau={tau:g}"}
        for nb in (None, 128, 512, 2048):
            obj = TrackingObjective.from_data(d, M, T, n_base=nb, loop=False)
            row[f"n_base={obj.n_base}"] = float(obj.value(res.controller))
        quad.append(row)
    designs["robust"]["objective_vs_n_base"] = quad
    for v in designs.values():
        v["summary"]["worst_ise_long"] = max(r["ise_long"] for r in v["rows"])
    return {
        "sampling_time": T,
        "reference": f"Pade1(e^-s)/({PROC_LAMBDA:g} s + 1)^2",
        "reference_tf": _coeffs(M),
        "data": "1500 points, logspace(-3, log10(50 pi/T)), the exact irrational response",
        "designs": designs,
    }


# ------------------------------------------------------------ 3. hard bounds
def _w2() -> ct.TransferFunction:
    return s / (2.2 * (s + 2))


def dc_bounds() -> dict:
    ex = ho.examples.dc_motor()
    T = ex.sampling_time
    data = ex.measured_data(2000)
    loop = TrueLoop("dc motor", ex.plant, T, low=1e-3)
    w2 = np.abs(np.asarray(_w2()(1j * loop.w)).ravel())
    cases = {
        "nominal": {},
        "|S| <= 1.2": {"sensitivity_weight": 1 / 1.2},
        "|W2 K S| <= 1": {"control_weight": _w2()},
        "both": {"sensitivity_weight": 1 / 1.2, "control_weight": _w2()},
    }
    out = {
        "sampling_time": T,
        "grid_points": int(loop.w.size),
        "W2": "s/(2.2 (s + 2))",
        "orders": {},
    }
    for order in (2, 3):
        rows = {}
        for name, kw in cases.items():
            progress(f"DC motor: order {order}, {name}")
            t0 = time.perf_counter()
            res = quiet_design(data, ex.reference, T, order=order, **kw)
            dt = time.perf_counter() - t0
            k = np.asarray(res.controller(loop.z)).ravel()
            S = 1 / (1 + loop.p * k)
            ev = ho.evaluate(ex.plant, ex.reference, res.controller)
            rows[name] = {
                "max_S": float(np.max(np.abs(S))),
                "max_S_at": float(loop.w[np.argmax(np.abs(S))]),
                "max_W1S": float(np.max(np.abs(S)) / 1.2),
                "max_W2KS": float(np.max(w2 * np.abs(k * S))),
                "max_W2KS_at": float(loop.w[np.argmax(w2 * np.abs(k * S))]),
                "ise": float(ev.ise),
                "stable": bool(ev.stable),
                "t_final": float(ev.t_final),
                "seconds": dt,
                "status": None if res.refinement is None else res.refinement.status,
                "package_bound": None if res.refinement is None else res.refinement.bound,
                "warnings": _warnings_of(res),
                "controller": _coeffs(res.controller),
            }
        nominal = rows["nominal"]["ise"]
        for r in rows.values():
            r["ise_cost"] = r["ise"] / nominal
        out["orders"][order] = rows
    refused = {}
    for name, kw in (
        ("|S| <= 1/1.05 (Bode: impossible)", {"sensitivity_weight": 1.05}),
        ("constant W2 = 1/8", {"control_weight": 1 / 8}),
    ):
        progress(f"DC motor: order 2, {name} (must raise)")
        t0 = time.perf_counter()
        try:
            quiet_design(data, ex.reference, T, order=2, **kw)
            refused[name] = {"raised": False, "seconds": time.perf_counter() - t0}
        except ho.RefinementError as exc:
            refused[name] = {
                "raised": True,
                "type": type(exc).__name__,
                "message": str(exc),
                "seconds": time.perf_counter() - t0,
            }
    out["refused"] = refused
    return out


# ----------------------------------------------------------------- 4. margins
def margins_rows(flex: dict) -> dict:
    progress("margins: the loops of benchmarks/margins.py")
    rows = [margins_bench.run_siso(c) for c in margins_bench.loops()]
    for r in rows:
        r["source"] = "benchmarks/margins.py"
    res = flex["robust_result"]
    extra, polynomial = [], []
    for ell, P, d in zip(LOADS, flex["plants"], flex["data"], strict=True):
        progress(f"margins: the robust design on l = {ell:g}")
        pd = ho.discretize(P, FLEX_T)
        w = dense_grid(FLEX_T, 1e-2, 40_000)
        frd = ct.frd(np.asarray(pd(np.exp(1j * w * FLEX_T))).ravel(), w, dt=FLEX_T)
        case = {
            "plant": f"flexible family l={ell:g}",
            "controller": "robust, order 8",
            "T": FLEX_T,
            "data": d,
            "K": res.controller,
            "model": P,
            "pd": frd,
        }
        row = margins_bench.run_siso(case)
        # the same margins from the model (exact ZOH, no data) and the exact scan
        mm = ho.margins(P, res.controller)
        row["delay_margin_from_model"] = float(mm.delay_margin)
        row["rho_at_model_delay_margin_1e-3"] = [
            ho.loop_spectral_radius(P, res.controller, input_delay=mm.delay_margin * f)
            for f in (1 - 1e-3, 1 + 1e-3)
        ]
        row["source"] = (
            "python-control stability_margins on the FRD of the exact loop (40 000 points)"
        )
        extra.append(row)
        gm, pm, sm, _, wgc, _ = ct.stability_margins(
            margins_bench._pd_minus(P, FLEX_T) * res.controller
        )
        polynomial.append(
            {
                "plant": f"l={ell:g}",
                "gm": float(gm),
                "pm": float(pm),
                "sm": float(sm),
                "wgc": float(wgc),
                "toolbox_pm": row["margins"]["phase_margin"],
                "toolbox_mm": row["margins"]["modulus_margin"],
            }
        )
    return {"rows": rows + extra, "python_control_polynomial_route": polynomial}


# ------------------------------------------------------------------- 5. noise
def noise(draws: int) -> dict:
    M = ho.examples.flexible_transmission().reference
    plants = [flex_plant(ell) for ell in LOADS]
    clean = [ho.FrequencyData.from_model(P, flex_grid()) for P in plants]
    loops = [
        TrueLoop(f"l={ell:g}", P, FLEX_T, low=0.05) for ell, P in zip(LOADS, plants, strict=True)
    ]
    rows = []
    for draw in range(draws):
        progress(f"noise: draw {draw + 1}/{draws}")
        rng = np.random.default_rng(2000 + draw)
        data = []
        for c in clean:
            n = (rng.standard_normal(c.nfreq) + 1j * rng.standard_normal(c.nfreq)) / np.sqrt(2)
            data.append(c.with_response(c.siso * (1 + NOISE * n), std=NOISE))
        t0 = time.perf_counter()
        try:
            res = quiet_design(data, M, FLEX_T, order=8, modulus_margin=MARGIN)
        except ho.RefinementError as exc:
            rows.append({"draw": draw, "error": str(exc), "seconds": time.perf_counter() - t0})
            continue
        dt = time.perf_counter() - t0
        true = [lp.measure(res.controller, M, FLEX_T_FINAL) for lp in loops]
        rows.append(
            {
                "draw": draw,
                "seconds": dt,
                "status": res.refinement.status,
                "stable": [r["stable"] for r in true],
                "spectral_radius": [r["spectral_radius"] for r in true],
                "ise": [r["ise"] for r in true],
                "modulus_margin": [r["modulus_margin"] for r in true],
                "data_modulus_margin": [float(p.loop_check.modulus_margin) for p in res.plants],
                "denoised": [bool(p.denoise.applied) if p.denoise else False for p in res.plants],
                "warnings": _warnings_of(res),
            }
        )
    ok = [r for r in rows if "error" not in r]
    return {
        "sigma": NOISE,
        "draws": draws,
        "modulus_margin_asked": MARGIN,
        "rows": rows,
        "errors": len(rows) - len(ok),
        "stable_rate": sum(all(r["stable"]) for r in ok) / draws if draws else float("nan"),
        "min_modulus_margin": min((min(r["modulus_margin"]) for r in ok), default=float("nan")),
        "worst_ise": max((max(r["ise"]) for r in ok), default=float("nan")),
        "min_data_modulus_margin": min(
            (min(r["data_modulus_margin"]) for r in ok), default=float("nan")
        ),
        "warnings": sorted({w for r in ok for w in r["warnings"]}),
    }


# -------------------------------------------------------------------- 6. time
def timing(repeats: int) -> dict:
    M = ho.examples.flexible_transmission().reference
    data = [ho.FrequencyData.from_model(flex_plant(ell), flex_grid()) for ell in LOADS]

    def best(fn) -> tuple[float, list[float]]:
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
        return min(times), times

    progress(f"time: one nominal design (l = 1), best of {repeats}")
    t_nom, all_nom = best(lambda: quiet_design(data[0], M, FLEX_T, order=8))
    progress(f"time: the robust design (three plants), best of {repeats}")
    t_rob, all_rob = best(lambda: quiet_design(data, M, FLEX_T, order=8))
    progress("time: cProfile of one robust design and of one nominal design")
    res, prof_rob = _profiled(lambda: quiet_design(data, M, FLEX_T, order=8))
    nom, prof_nom = _profiled(lambda: quiet_design(data[0], M, FLEX_T, order=8))

    def solver(entries: list[dict]) -> dict:
        found = [e for e in entries if "DefaultSolver" in e["function"]]
        return found[0] if found else {"ncalls": 0, "tottime": 0.0}

    return {
        "repeats": repeats,
        "nominal_seconds": t_nom,
        "nominal_all": all_nom,
        "robust_seconds": t_rob,
        "robust_all": all_rob,
        "ratio": t_rob / t_nom,
        "robust_iterations": res.refinement.iterations,
        "nominal_iterations": nom.refinement.iterations,
        "robust_solve_time": res.refinement.solve_time,
        "nominal_solve_time": nom.refinement.solve_time,
        "robust_clarabel": solver(prof_rob),
        "nominal_clarabel": solver(prof_nom),
        "profile_total": max(e["cumtime"] for e in prof_rob),
        "nominal_profile_total": max(e["cumtime"] for e in prof_nom),
        "profile_tottime": sorted(prof_rob, key=lambda e: -e["tottime"])[:20],
        "profile_cumtime": sorted(prof_rob, key=lambda e: -e["cumtime"])[:40],
        "nominal_profile_cumtime": sorted(prof_nom, key=lambda e: -e["cumtime"])[:25],
    }


def _profiled(fn) -> tuple[object, list[dict]]:
    """``fn()`` under cProfile: its result and every function's calls and times."""
    prof = cProfile.Profile()
    prof.enable()
    out = fn()
    prof.disable()
    entries = []
    for (file, line, name), (_, nc, tt, cum, _) in pstats.Stats(prof).stats.items():
        short = file.split("site-packages/")[-1].split("hlddc_opt/")[-1]
        entries.append(
            {"function": f"{short}:{line}({name})", "ncalls": nc, "tottime": tt, "cumtime": cum}
        )
    return out, entries


# --------------------------------------------------------------------- table
def _fmt_rows(name: str, rows: list[dict], extra: str = "") -> str:
    cells = []
    for r in rows:
        mm = "  —  " if not r["stable"] else f"{r['modulus_margin']:.3f}"
        cells.append(
            f"{'S' if r['stable'] else 'U'} {r['spectral_radius']:.4f} {r['ise']:8.2e} {mm}"
        )
    return f"  {name:<22} " + " | ".join(cells) + extra


def print_flex(f: dict) -> None:
    print(
        f"\nFlexible transmission, load family, reference: {f['reference']}, T = 0.02 s, "
        f"order 8, ISE over {FLEX_T_FINAL:g} s"
    )
    print(
        f"  {'design':<22} "
        + " | ".join(f"{'l = ' + format(x, 'g'):<25}" for x in LOADS)
        + "  worst ISE   design s"
    )
    print(f"  {'':<22} " + " | ".join(f"{'st rho    ISE      MM':<25}" for _ in LOADS))
    for name, d in f["designs"].items():
        sm = d["summary"]
        print(_fmt_rows(name, d["rows"], f"  {sm['worst_ise']:9.2e}   {d['seconds']:6.2f}"))
    rob = f["designs"]["robust"]["rows"]
    print(
        "  robust, modulus margin from the data: "
        + ", ".join(f"{r['data_modulus_margin']:.3f}" for r in rob)
    )


def print_process(p: dict) -> None:
    print(
        f"\nProcess family k e^-s/(tau s + 1), T = {p['sampling_time']:g} s, order 3, "
        f"reference {p['reference']}; ISE over 100 s (evaluate's default) and 2000 s"
    )
    print(
        f"  {'design':<24} {'all stable':>10} {'max rho':>8} {'min MM':>7} "
        f"{'worst ISE':>10} {'(at)':<15} {'worst 2000s':>11} {'s':>5}"
    )
    for name, d in p["designs"].items():
        sm = d["summary"]
        print(
            f"  {name:<24} {sm['all_stable']!s:>10} {sm['max_spectral_radius']:8.5f} "
            f"{sm['min_modulus_margin']:7.3f} {sm['worst_ise']:10.3g} {sm['worst_plant']:<15} "
            f"{sm['worst_ise_long']:11.3g} {d['seconds']:5.1f}"
        )
    rob = p["designs"]["robust"]
    print("  robust, per plant: ISE (2000 s) / design objective / MM true / MM data:")
    for r in rob["rows"]:
        print(
            f"    {r['plant']:<15} {r['ise_long']:8.3g} / {r['design_objective']:8.3g} / "
            f"{r['modulus_margin']:.3f} / {r['data_modulus_margin']:.3f}"
        )
    print(
        "  robust: the design's own tracking objective (n_base chosen by the design) "
        "against finer quadratures:"
    )
    for q in rob["objective_vs_n_base"]:
        print(
            "    "
            + q["plant"].ljust(15)
            + " "
            + ", ".join(f"{k} {v:.4g}" for k, v in q.items() if k != "plant")
        )
    print(
        "  robust controller poles: "
        + ", ".join(f"{abs(x):.5f}∠{np.angle(x):+.4f}" for x in rob["controller_poles"])
    )


def print_dc(dc: dict) -> None:
    print(
        f"\nDC motor, T = {dc['sampling_time']:g} s: hard bounds checked on {dc['grid_points']} "
        f"points (exact discretised model), W2 = {dc['W2']}"
    )
    print(
        f"  {'order':>5} {'bounds':<16} {'max|S|':>7} {'max|W2KS|':>9} {'ISE':>10} "
        f"{'cost':>6} {'s':>5}  package's worst bound"
    )
    for order, rows in dc["orders"].items():
        for name, r in rows.items():
            b = r["package_bound"]
            pb = f"{b['what']} {b['value']:.4f} at {b['omega']:.3f} rad/s" if b else ""
            print(
                f"  {order:>5} {name:<16} {r['max_S']:7.4f} {r['max_W2KS']:9.4f} "
                f"{r['ise']:10.4e} {r['ise_cost']:6.2f} {r['seconds']:5.1f}  {pb}"
            )
    for name, r in dc["refused"].items():
        print(
            f"  order 2, {name}: "
            + (f"{r['type']}: {r['message']}" if r["raised"] else "NOT refused")
        )


def print_margins(m: dict) -> None:
    print("\nMargins from data against python-control on the true loops")
    print(
        f"  {'plant':<36} {'controller':<22} {'GM':>7} {'PM deg':>7} {'MM':>6} "
        f"{'max rel err':>11} {'tau_max s':>10} {'rho-':>8} {'rho+':>8}"
    )
    for r in m["rows"]:
        mg = r["margins"]
        print(
            f"  {r['plant']:<36} {r['controller']:<22} {r['gain_margin_compared']:7.4g} "
            f"{mg['phase_margin']:7.3f} {mg['modulus_margin']:6.4f} "
            f"{r['max_relative_error']:11.1e} {r['delay_margin']:10.5g} "
            f"{r['rho_below']:8.6f} {r['rho_above']:8.6f}"
        )
    for r in m["rows"]:
        if "delay_margin_from_model" in r:
            lo, hi = r["rho_at_model_delay_margin_1e-3"]
            print(
                f"  {r['plant']}: delay margin from the data {r['delay_margin']:.5g} s, from "
                f"the model {r['delay_margin_from_model']:.5g} s (exact rho at 0.999/1.001 of "
                f"it: {lo:.6f}/{hi:.6f}); data-based reason: "
                + "; ".join(r["margins"].get("reasons", []))
            )
    print("  python-control's polynomial route (stability_margins(c2d(P) K)) on the robust loops:")
    for r in m["python_control_polynomial_route"]:
        print(
            f"    {r['plant']}: gm {r['gm']:.4g}, pm {r['pm']:.4g} deg, sm {r['sm']:.4g} "
            f"(toolbox, FRD: pm {r['toolbox_pm']:.4g} deg, mm {r['toolbox_mm']:.4g})"
        )


def print_noise(nz: dict) -> None:
    print(
        f"\n{100 * nz['sigma']:.0f} % noise, std given, {nz['draws']} draws, robust design "
        f"with modulus_margin={nz['modulus_margin_asked']:g} (true models, ISE over "
        f"{FLEX_T_FINAL:g} s)"
    )
    print(
        f"  {'draw':>4} {'stable':<18} {'MM true':<20} {'MM data':<20} {'worst ISE':>9} {'s':>5}"
    )
    for r in nz["rows"]:
        if "error" in r:
            print(f"  {r['draw']:>4} ERROR {r['error']}")
            continue
        st = ",".join("S" if x else "U" for x in r["stable"])
        mm = ",".join(f"{x:.3f}" for x in r["modulus_margin"])
        md = ",".join(f"{x:.3f}" for x in r["data_modulus_margin"])
        print(
            f"  {r['draw']:>4} {st:<18} {mm:<20} {md:<20} {max(r['ise']):9.2e} {r['seconds']:5.1f}"
        )
    print(
        f"  stable on all three: {nz['stable_rate']:.0%}, smallest true modulus margin "
        f"{nz['min_modulus_margin']:.3f}, errors {nz['errors']}"
    )
    print(
        f"  the results' own loop checks (on the data as measured): smallest modulus margin "
        f"{nz['min_data_modulus_margin']:.3f}, warnings: {nz['warnings'] or 'none'}"
    )


def print_time(t: dict) -> None:
    print(
        f"\nTime (best of {t['repeats']}): nominal {t['nominal_seconds']:.2f} s "
        f"({t['nominal_iterations']} iterations), robust {t['robust_seconds']:.2f} s "
        f"({t['robust_iterations']} iterations): ratio {t['ratio']:.2f}"
    )
    print(
        f"  cProfile of one robust design ({t['profile_total']:.1f} s under the profiler), "
        "top cumulative:"
    )
    for e in t["profile_cumtime"][:25]:
        print(
            f"    {e['cumtime']:6.2f} s cum {e['tottime']:6.2f} s own {e['ncalls']:>7}  "
            f"{e['function']}"
        )
    for who in ("robust", "nominal"):
        c = t[f"{who}_clarabel"]
        print(f"  Clarabel solves ({who}): {c['ncalls']} calls, {c['tottime']:.2f} s")
    print("  top own time:")
    for e in t["profile_tottime"][:10]:
        print(f"    {e['tottime']:6.2f} s own {e['ncalls']:>7}  {e['function']}")


# ---------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=20, help="noise draws (item 5)")
    ap.add_argument("--repeats", type=int, default=3, help="timing repeats (item 6)")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    M = ho.examples.flexible_transmission().reference
    M5, slow_check = slow_reference(M)
    flex = flex_family(M, "the note's M (poles -10)")
    slow = flex_family(M5, "M_5 = 25 A(s)/(s+5)^2 (poles -5)")
    proc = process_family()
    dc = dc_bounds()
    mg = margins_rows(flex)
    nz = noise(args.draws)
    tm = timing(args.repeats)
    total = time.perf_counter() - t_start

    print_flex(flex)
    print_flex(slow)
    print(
        "  slower reference check: |A(jw)| - 1 <= "
        f"{slow_check['allpass_max_deviation']:.1e}, against M (s+10)^2/(s+5)^2/4: "
        f"{slow_check['vs_M_times_(s+10)^2/(s+5)^2/4']:.1e} relative, static gain "
        f"{slow_check['static_gain']:.12g}"
    )
    print_process(proc)
    print_dc(dc)
    print_margins(mg)
    print_noise(nz)
    print_time(tm)

    def nominal_worsts(f: dict) -> dict:
        return {k: v["summary"]["worst_ise"] for k, v in f["designs"].items() if k != "robust"}

    fr, sr = flex["designs"]["robust"]["summary"], slow["designs"]["robust"]["summary"]
    own = [
        flex["designs"][f"nominal l={ell:g}"]["rows"][i]["stable"] for i, ell in enumerate(LOADS)
    ]
    slow_085 = slow["designs"]["nominal l=0.85"]["summary"]["worst_ise"]
    pr = proc["designs"]["robust"]["summary"]
    proc_nominal = {k: v["summary"] for k, v in proc["designs"].items() if k != "robust"}
    dc_ok, dc_viol = [], []
    for rows in dc["orders"].values():
        nom = rows["nominal"]
        dc_viol.append(nom["max_S"] > 1.2 and nom["max_W2KS"] > 1)
        for name in ("|S| <= 1.2", "|W2 K S| <= 1", "both"):
            r = rows[name]
            need_s = name in ("|S| <= 1.2", "both")
            need_u = name in ("|W2 K S| <= 1", "both")
            dc_ok.append(
                (not need_s or r["max_W1S"] <= 1 + BOUND_TOL)
                and (not need_u or r["max_W2KS"] <= 1 + BOUND_TOL)
                and r["stable"]
            )
    bode = dc["refused"]["|S| <= 1/1.05 (Bode: impossible)"]
    bench_rows = [r for r in mg["rows"] if r["source"] == "benchmarks/margins.py"]
    own_rows = [r for r in mg["rows"] if r["source"] != "benchmarks/margins.py"]
    checks = [
        (
            "load family: each nominal design stable on its own plant",
            all(own),
            [bool(x) for x in own],
        ),
        (
            "load family (note's M): the robust design stable on the three true models",
            fr["all_stable"],
            f"max rho {fr['max_spectral_radius']:.5f}",
        ),
        (
            "load family (note's M): robust worst ISE below every nominal design's worst",
            all(fr["worst_ise"] < v for v in nominal_worsts(flex).values()),
            f"robust {fr['worst_ise']:.3e}; nominal "
            + ", ".join(f"{k[8:]} {v:.3e}" for k, v in nominal_worsts(flex).items()),
        ),
        (
            "load family (poles -5): robust modulus margin >= 0.5 on the three true models",
            sr["all_stable"] and sr["min_modulus_margin"] >= MARGIN,
            f"min {sr['min_modulus_margin']:.4f}",
        ),
        (
            "load family (poles -5): robust worst ISE <= the l = 0.85 nominal design's worst",
            sr["worst_ise"] <= slow_085,
            f"robust {sr['worst_ise']:.3e}, nominal {slow_085:.3e}",
        ),
        (
            "slower reference: 25 A/(s+5)^2 equals M (s+10)^2/(s+5)^2/4 (1e-9 relative)",
            slow_check["vs_M_times_(s+10)^2/(s+5)^2/4"] < 1e-9
            and slow_check["allpass_max_deviation"] < 1e-9,
            f"{slow_check['vs_M_times_(s+10)^2/(s+5)^2/4']:.1e}",
        ),
        (
            "process family: robust design stable on all 9 true loops, modulus margin >= 0.5 "
            f"(within {BOUND_TOL:.0%}) on each",
            pr["all_stable"] and pr["min_modulus_margin"] >= MARGIN * (1 - BOUND_TOL),
            f"min MM {pr['min_modulus_margin']:.4f}, max rho {pr['max_spectral_radius']:.5f}",
        ),
        (
            "process family: the exact loop by z^-2 agrees with loop_spectral_radius(delay 1 s)",
            all(
                abs(r["spectral_radius"] - r["spectral_radius_delay_check"]) < 1e-8
                for d in proc["designs"].values()
                for r in d["rows"]
            ),
            max(
                abs(r["spectral_radius"] - r["spectral_radius_delay_check"])
                for d in proc["designs"].values()
                for r in d["rows"]
            ),
        ),
        (
            "DC motor: the nominal design violates |S| <= 1.2 and |W2 K S| <= 1 (orders 2, 3)",
            all(dc_viol),
            ", ".join(
                f"order {o}: max|S| {r['nominal']['max_S']:.4f}, max|W2KS| "
                f"{r['nominal']['max_W2KS']:.4f}"
                for o, r in dc["orders"].items()
            ),
        ),
        (
            f"DC motor: every bounded design meets its bounds within {BOUND_TOL:.0%} on "
            f"{dc['grid_points']} points (10x the loop grid), stable",
            all(dc_ok),
            ", ".join(
                f"order {o} {n}: "
                + "/".join(
                    f"{what} {r[key]:.4f}"
                    for what, key in (("|W1 S|", "max_W1S"), ("|W2 K S|", "max_W2KS"))
                    if (key == "max_W1S") == (n != "|W2 K S| <= 1") or n == "both"
                )
                for o, rows in dc["orders"].items()
                for n, r in rows.items()
                if n != "nominal"
            ),
        ),
        (
            "DC motor: |S| <= 1/1.05 (impossible) raises RefinementError naming the bound, "
            "the plant and the frequency",
            bode["raised"]
            and "|W1 S|" in bode.get("message", "")
            and "plant" in bode.get("message", "")
            and "rad/s" in bode.get("message", ""),
            bode.get("message", "not raised"),
        ),
        (
            f"margins: the {len(bench_rows)} SISO loops of benchmarks/margins.py (at least 6) "
            "within 1e-3 of python-control on the true loop",
            len(bench_rows) >= 6
            and all(r["max_relative_error"] <= margins_bench.RTOL for r in bench_rows),
            f"worst {max(r['max_relative_error'] for r in bench_rows):.2e}",
        ),
        (
            "margins: their delay margins confirmed by the exact loop with a fractional delay "
            "(stable at 0.999 tau, unstable at 1.001 tau)",
            all(r["delay_confirmed"] for r in bench_rows),
            f"{sum(r['delay_confirmed'] for r in bench_rows)}/{len(bench_rows)}",
        ),
        (
            "margins: the robust design of the load family on its 3 data sets within 1e-3 of "
            "python-control (FRD of the exact loop)",
            all(r["max_relative_error"] <= margins_bench.RTOL for r in own_rows),
            f"worst {max(r['max_relative_error'] for r in own_rows):.2e}",
        ),
        (
            "margins: the robust design's delay margins from the data confirmed by the exact "
            "loop (stable at 0.999 tau, unstable at 1.001 tau)",
            all(r["delay_confirmed"] for r in own_rows),
            ", ".join(
                f"{r['plant'][16:]}: data {r['delay_margin']:.5g} s, model "
                f"{r['delay_margin_from_model']:.5g} s, rho(1.001 tau) {r['rho_above']:.5f}"
                for r in own_rows
            ),
        ),
        (
            f"{100 * NOISE:.0f} % noise, std given, {args.draws} draws: 100 % of the robust "
            "designs stable on the three true models",
            nz["stable_rate"] == 1 and not nz["errors"],
            f"{nz['stable_rate']:.0%} stable, {nz['errors']} errors",
        ),
        (
            f"{100 * NOISE:.0f} % noise: true modulus margin >= 0.9 x {MARGIN:g} on every "
            "plant of every draw",
            nz["min_modulus_margin"] >= 0.9 * MARGIN,
            f"min {nz['min_modulus_margin']:.4f}",
        ),
        (
            "time: the robust design of the three plants at most 3x one nominal design",
            tm["ratio"] <= 3.0,
            f"{tm['ratio']:.2f}x ({tm['robust_seconds']:.2f} s / {tm['nominal_seconds']:.2f} s)",
        ),
    ]
    comparisons = [
        (
            "process family: robust worst ISE (100 s) against each nominal design's worst",
            f"robust {pr['worst_ise']:.3g} (min MM {pr['min_modulus_margin']:.3f}); nominal "
            + ", ".join(
                f"{k[8:]} {v['worst_ise']:.3g} (MM {v['min_modulus_margin']:.3f})"
                for k, v in proc_nominal.items()
            ),
        ),
    ]
    print("\n== comparisons (reported, not required) ==")
    for claim, value in comparisons:
        print(f"[--] {claim}: {value}")
    print("\n== checks ==")
    for claim, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {claim}: {value}")
    print(f"\nrun time {total:.0f} s")
    for f in (flex, slow):
        del f["robust_result"], f["data"], f["plants"]
    report = {
        "script": "benchmarks/robust.py",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "machine": platform.platform(),
        "versions": versions(),
        "command": "OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/robust.py "
        + " ".join(argv if argv is not None else sys.argv[1:]),
        "run_seconds": total,
        "flexible_family": flex,
        "flexible_family_slow": slow,
        "slow_reference_check": slow_check,
        "process_family": proc,
        "dc_motor_bounds": dc,
        "margins": mg,
        "noise": nz,
        "time": tm,
        "comparisons": [{"claim": c, "measured": v} for c, v in comparisons],
        "checks": [{"claim": c, "holds": bool(ok), "measured": v} for c, ok, v in checks],
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = write(RESULTS / "robust.json", report)
    print(f"wrote {out.relative_to(RESULTS.parent.parent)}")
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
