"""Noise averaged out of measured data (`hlddc_opt.denoise`) and its use in `design`."""

from __future__ import annotations

import warnings

import control as ct
import numpy as np
import pytest

import hlddc_opt as ho
from hlddc_opt.denoise import denoise

W = np.logspace(-2, 2, 400)
LAG = ct.tf([1], [1, 3, 3, 1])  # 1/(s+1)^3
REF = ct.tf([1], [1, 1]) ** 3  # a reference the lag can follow


def _noisy(sys, sigma, seed=0, w=W):
    rng = np.random.default_rng(seed)
    h = np.asarray(sys(1j * w), dtype=complex).ravel()
    e = (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)) / np.sqrt(2)
    return ho.FrequencyData(w, h * (1 + sigma * e))


def test_exact_rational_data_are_kept():
    data = ho.FrequencyData(W, np.asarray(LAG(1j * W)).ravel())
    out, rep = denoise(data)
    assert not rep.applied
    assert out is data
    assert rep.noise_level < 1e-4
    assert rep.reason.startswith("kept")


def test_noisy_data_are_replaced_and_the_noise_level_is_estimated():
    data = _noisy(LAG, 0.02)
    out, rep = denoise(data)
    assert rep.applied
    assert rep.order == 3
    # the RMS relative residual estimates the noise's RMS level (0.02)
    assert 0.015 < rep.noise_level < 0.025
    assert abs(rep.correlation) < 0.3
    exact = np.asarray(LAG(1j * W)).ravel()
    err_in = np.abs(data.siso / exact - 1)
    err_out = np.abs(out.siso / exact - 1)
    assert np.sqrt(np.mean(err_out**2)) < 0.2 * np.sqrt(np.mean(err_in**2))
    np.testing.assert_array_equal(out.omega, data.omega)


def test_a_delay_the_fit_cannot_follow_is_kept():
    # exact data of a delayed lag on a wide band: a rational fit leaves a smooth,
    # correlated residual, which is not noise
    w = np.logspace(-2, 3, 400)
    h = np.exp(-0.5j * w) / (1j * w + 1)
    out, rep = denoise(ho.FrequencyData(w, h))
    assert not rep.applied
    assert out.siso is not None
    assert np.array_equal(out.siso, h)


def test_force_replaces_and_stated_std_decides():
    exact = ho.FrequencyData(W, np.asarray(LAG(1j * W)).ravel())
    _, rep = denoise(exact, force=True)
    assert rep.applied
    assert rep.reason.startswith("replaced")
    assert "forced" in rep.reason
    noisy = _noisy(LAG, 0.02)
    stated = ho.FrequencyData(noisy.omega, noisy.siso, std=np.full(W.size, 0.02))
    _, rep = denoise(stated)
    assert rep.applied
    assert "stated std" in rep.reason


def test_mimo_and_short_data_pass_through():
    short = ho.FrequencyData(W[:10], np.asarray(LAG(1j * W[:10])).ravel())
    out, rep = denoise(short)
    assert out is short
    assert not rep.applied


@pytest.mark.slow
def test_design_uses_the_fit_on_noisy_data_and_reports_it():
    T = 0.5
    noisy = _noisy(LAG, 0.03, seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = ho.design(noisy, REF, T, order=3)
        raw = ho.design(noisy, REF, T, order=3, denoise=False)
    assert res.denoise is not None
    assert res.denoise.applied
    assert res.options["denoise"]["applied"] is True
    assert res.to_dict()["denoise"]["order"] == 3
    assert raw.denoise is None
    # the loop check and the stored data are the measured data, not the fit
    assert np.array_equal(res.plant_data.siso, noisy.siso)
    ev = ho.evaluate(LAG, REF, res.controller)
    ev_raw = ho.evaluate(LAG, REF, raw.controller)
    assert ev.stable
    assert ev.ise <= ev_raw.ise * 1.0001 or not ev_raw.stable


@pytest.mark.slow
def test_the_final_loop_check_is_on_the_measured_data_not_the_fit():
    """Issue 18: denoised and refined, ``res.loop_check`` is the loop on the data as
    measured (as ``ho.loop_check(noisy, K)``), while the refinement's own check ran on
    the fit (the two differ in the second digit of the modulus margin here)."""
    noisy = _noisy(LAG, 0.03, seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = ho.design(noisy, REF, 0.5, order=3)
        measured = ho.loop_check(noisy, res.controller)
        fitted = ho.loop_check(denoise(noisy)[0], res.controller)
    assert res.denoise.applied
    assert res.method == "convex"
    chk = res.loop_check
    np.testing.assert_array_equal(chk.omega, measured.omega)
    np.testing.assert_allclose(chk.loop, measured.loop, rtol=1e-9, atol=1e-12)
    assert chk.modulus_margin == pytest.approx(measured.modulus_margin, rel=1e-9)
    assert chk.stable is measured.stable is True
    assert abs(chk.modulus_margin - fitted.modulus_margin) > 1e-3  # the fit's loop differs
    assert res.refinement.loop_check.modulus_margin == pytest.approx(
        fitted.modulus_margin, rel=1e-6
    )


def test_design_on_exact_data_does_not_denoise():
    data = ho.FrequencyData(W, np.asarray(LAG(1j * W)).ravel())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = ho.design(data, REF, 0.5, order=3)
    assert res.denoise is not None
    assert not res.denoise.applied


@pytest.mark.parametrize("bad", ["x", 1, None])
def test_design_denoise_argument_is_checked(bad):
    data = ho.FrequencyData(W, np.asarray(LAG(1j * W)).ravel())
    with pytest.raises(ValueError, match="`denoise`"):
        ho.design(data, REF, 0.5, order=3, denoise=bad)


@pytest.mark.slow
def test_mimo_data_are_denoised_entry_by_entry():
    ex = ho.examples.quadruple_tank()
    data = ex.measured_data(600)
    rng = np.random.default_rng(0)
    shape = data.response.shape
    e = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2)
    noisy = data.with_response(data.response * (1 + 0.01 * e))
    out, rep = denoise(noisy)
    assert rep.applied
    assert 0.008 < rep.noise_level < 0.012
    assert rep.reason.count("replaced") == 5  # the decision and one per entry
    err_in = np.abs(noisy.response / data.response - 1)
    err_out = np.abs(out.response / data.response - 1)
    assert np.sqrt(np.mean(err_out**2)) < 0.2 * np.sqrt(np.mean(err_in**2))
    # exact data: kept; a structural zero stays zero and does not block the others
    kept, rep = denoise(data)
    assert not rep.applied
    assert kept is data
    diag = noisy.response.copy()
    diag[0, 1] = diag[1, 0] = 0
    out, rep = denoise(noisy.with_response(diag))
    assert rep.applied
    assert not np.any(out.response[0, 1])


@pytest.mark.slow
def test_mimo_design_on_noisy_data_uses_the_fit():
    ex = ho.examples.quadruple_tank()
    data = ex.measured_data(600)
    rng = np.random.default_rng(1)
    shape = data.response.shape
    e = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2)
    noisy = data.with_response(data.response * (1 + 0.01 * e))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = ho.design(noisy, ex.reference, ex.sampling_time, order=6, method="loewner")
    assert res.denoise.applied
    ev = ho.evaluate(ex.plant, ex.reference, res.controller)
    assert ev.stable
    # the noise-free design's summed ISE is 4.3e-6; the raw noisy data gave 23
    assert ev.ise < 1e-4


@pytest.mark.slow
def test_a_refinement_that_fails_on_the_fit_is_redone_on_the_measured_data(monkeypatch):
    from hlddc_opt import synthesis

    real = synthesis.refine_plants
    calls = []

    def refine_failing_on_the_fit(plants, *args, **kwargs):
        calls.append(plants[0].data)
        if len(calls) == 1:  # the first call works on the fit
            raise ho.RefinementError("no admissible controller (test)")
        return real(plants, *args, **kwargs)

    monkeypatch.setattr(synthesis, "refine_plants", refine_failing_on_the_fit)
    noisy = _noisy(LAG, 0.03, seed=1)
    with pytest.warns(ho.RefinementWarning, match="failed on the fit of the noisy data"):
        res = ho.design(noisy, REF, 0.5, order=3)
    assert len(calls) == 2
    assert not np.array_equal(calls[0].siso, noisy.siso)  # the fit, then the data
    assert np.array_equal(calls[1].siso, noisy.siso)
    assert not res.denoise.applied
    assert "no admissible controller (test)" in res.options["denoise"]["reason"]
    assert ho.evaluate(LAG, REF, res.controller).stable
    calls.clear()
    # forced: no retry; the default method returns the verified Loewner start instead
    with pytest.warns(ho.RefinementWarning, match=r"refinement failed \(no admissible"):
        res = ho.design(noisy, REF, 0.5, order=3, denoise=True)
    assert len(calls) == 1
    assert res.method == "loewner"
    calls.clear()
    with pytest.raises(ho.RefinementError, match="test"):  # the method asked: it raises
        ho.design(noisy, REF, 0.5, order=3, denoise=True, method="convex")


# ---------------------------------------------------------------- the exact fast path
S = ct.tf("s")


def _log_data(plant, top: float, n: int = 1500, low: float = 1e-3) -> ho.FrequencyData:
    return ho.FrequencyData.from_model(plant, np.logspace(np.log10(low), np.log10(top), n))


def _exact_cases():
    """Exact data the designs and benchmarks use: the examples' measured data, the
    plants of benchmarks/defaults.py (1500 log points from 10⁻³ rad/s to 50× Nyquist,
    as there) and of benchmarks/measured_data.py, and this module's lag."""
    dc, fx = ho.examples.dc_motor(), ho.examples.flexible_transmission()
    out = [("dc-motor", dc.measured_data(2000)), ("flexible-transmission", fx.measured_data(2000))]
    tank = ho.examples.quadruple_tank().measured_data(1000)
    for i in range(2):
        for j in range(2):
            out.append((f"quadruple-tank ({i},{j})", tank.with_response(tank.response[i, j])))
    for name, plant, t in (
        ("first-order lag", 1 / (S + 1), 0.1),
        ("third-order lag", 1 / (S + 1) ** 3, 0.2),
        ("non-minimum phase", (1 - S) / ((S + 1) * (2 * S + 1)), 0.2),
        ("lightly damped", 1 / (S**2 + 0.1 * S + 1), 0.1),
        ("integrating", 1 / (S * (S + 1)), 0.2),
        ("lead-lag", (S + 2) / ((S + 1) * (S + 3)), 0.05),
        ("two resonant modes", 1 / ((S**2 + 0.4 * S + 1) * (S**2 + S + 4)), 0.1),
    ):
        out.append((name, _log_data(plant, 50 * np.pi / t)))
    out.append(("integrating lag", _log_data(1 / (S * (S + 1) ** 2), 1e3, 600, 1e-4)))
    unstable = _log_data(1 / ((S - 1) * (S + 1) ** 2), 1e3, 800, 1e-2)
    out.append(("unstable, undeclared", unstable))
    out.append(("unstable, declared", unstable.with_response(unstable.siso, unstable_poles=1)))
    out.append(("lag of this module", ho.FrequencyData(W, np.asarray(LAG(1j * W)).ravel())))
    return out


@pytest.mark.slow
def test_the_fast_decision_on_exact_data_is_the_full_one():
    """Exact data: the fast path (a vector fit of 100 points checked on the others)
    decides as the full fit does, and its fit shows the same unstable poles."""
    from hlddc_opt.denoise import _full
    from hlddc_opt.ideal import unstable_plant_poles

    cases = _exact_cases()
    fast_taken = 0
    for name, data in cases:
        out, fast = denoise(data)
        _, full = _full(data, False)
        assert out is data, name
        assert not fast.applied, name
        assert not full.applied, name
        assert fast.noise_level < 1e-4, name
        if "exact data" in fast.reason:
            fast_taken += 1
            assert fast.noise_level < 1e-6, name
            if data.unstable_poles is None:  # the design's check of undeclared poles
                np.testing.assert_allclose(
                    np.sort_complex(unstable_plant_poles(data, fast.fit.system)),
                    np.sort_complex(unstable_plant_poles(data, full.fit.system)),
                    rtol=1e-6,
                    err_msg=name,
                )
    # all but the undeclared unstable plant (its fit shows a pole: the full fit decides)
    assert (len(cases), fast_taken) == (17, 16)


def _irrational_cases():
    def delay(tau):
        return lambda x: np.exp(-tau * x) / (x + 1)

    return [
        ("delayed lag (this module)", _log_data(delay(0.5), 1e3, 400, 1e-2)),
        ("delay 0.5 s (benchmarks/defaults.py)", _log_data(delay(0.5), 50 * np.pi / 0.1)),
        ("delay 1 s (benchmarks/margins.py)", _log_data(delay(1.0), 100 * np.pi)),
        ("five-fold pole", _log_data(lambda x: 1 / (x + 1) ** 5, 100 * np.pi)),
    ]


def _noisy_cases():
    """benchmarks/measured_data.py's noise (complex Gaussian, relative, its seeds) on both
    examples at 0.5-10 %, this module's noisy lag and the tank's noisy entries."""
    out = []
    for ex in (ho.examples.dc_motor(), ho.examples.flexible_transmission()):
        data = ex.measured_data(1000)
        for sigma in (0.005, 0.01, 0.02, 0.05, 0.10):
            for draw in (0, 1):
                rng = np.random.default_rng(1000 * draw + round(1e4 * sigma))
                e = rng.standard_normal(data.nfreq) + 1j * rng.standard_normal(data.nfreq)
                noisy = data.with_response(data.siso * (1 + sigma * e / np.sqrt(2)))
                out.append((f"{ex.name} {sigma:.1%} draw {draw}", noisy))
    out += [(f"lag {s:.0%}", _noisy(LAG, s, seed)) for s, seed in ((0.02, 0), (0.03, 1))]
    tank = ho.examples.quadruple_tank().measured_data(600)
    rng = np.random.default_rng(0)
    shape = tank.response.shape
    e = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2)
    noisy = tank.response * (1 + 0.01 * e)
    for i in range(2):
        for j in range(2):
            out.append((f"tank ({i},{j}) 1%", tank.with_response(noisy[i, j])))
    return out


def test_the_fast_path_never_decides_on_noisy_or_irrational_data():
    """Noisy and irrational data never pass the exactness test, so their decision is the
    full fit's (the same code as before the fast path)."""
    from hlddc_opt.adaptive import exact_fit

    cases = _irrational_cases() + _noisy_cases()
    assert len(cases) == 30
    for name, data in cases:
        assert exact_fit(data) is None, name


def test_mimo_exact_data_take_the_fast_path_entry_by_entry():
    data = ho.examples.quadruple_tank().measured_data(600)
    kept, rep = denoise(data)
    assert kept is data
    assert not rep.applied
    assert rep.reason.count("exact data") == 4


def test_the_design_context_carries_the_noise_level_its_sums_stop_at():
    """The plant's noise is the denoising fit's residual when the fit replaced the data,
    the smallest stated std otherwise, 0 for exact data; the target's sum stops at a
    fraction of it (fewer alias terms than on exact data of the same plant)."""
    from hlddc_opt.context import design_context

    w = np.logspace(-2, 3, 600)  # to 80 alias terms at T = 0.5
    exact = ho.FrequencyData(w, np.asarray(LAG(1j * w)).ravel())
    noisy = _noisy(LAG, 0.02, w=w)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c_exact = design_context(exact, REF, 0.5, order=3)
        c_noisy = design_context(noisy, REF, 0.5, order=3)
        stated = noisy.with_response(noisy.siso, std=np.linspace(0.02, 0.05, w.size))
        c_std = design_context(stated, REF, 0.5, order=3, denoise=False)
        c_kept = design_context(noisy, REF, 0.5, order=3, denoise=False)
    assert c_exact.plants[0].noise == 0.0
    rep = c_noisy.plants[0].denoise
    assert rep.applied
    assert c_noisy.plants[0].noise == rep.noise_level
    assert c_std.plants[0].noise == 0.02  # the smallest stated std
    assert c_kept.plants[0].noise == 0.0  # not judged: summed as exact data
    assert c_noisy.plants[0].aliasing.aliasing < c_exact.plants[0].aliasing.aliasing
