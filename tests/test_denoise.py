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
    with pytest.raises(ho.RefinementError, match="test"):  # forced: no retry
        ho.design(noisy, REF, 0.5, order=3, denoise=True)
