"""Excitation signals, experiment plans and the exact ZOH simulation of experiments."""

import json

import control as ct
import numpy as np
import pytest
import scipy.signal as sps
from numpy.testing import assert_allclose

import hlddc_opt as ho
import hlddc_opt.samples
from hlddc_opt.defaults import TRACKING_COVERAGE
from hlddc_opt.excitation import DEFAULT_COVERAGE, crest_factor, fold_lines
from hlddc_opt.excitation._plan import _alias_error
from hlddc_opt.excitation._samples import _sample_record
from hlddc_opt.io import read_time_series

#: rounding of a DFT of a few thousand samples
TOL = 1e-12


# ---------------------------------------------------------------------- multisine
def test_multisine_is_on_the_dft_grid_and_periodic():
    exc = ho.multisine(0.01, (1.0, 100.0), lines=40, periods=3, rms=2.0, seed=1)
    n = exc.period_samples
    assert exc.signal.shape == (3 * n,)
    periods = exc.signal.reshape(3, n)
    assert_allclose(periods, np.broadcast_to(periods[0], (3, n)), rtol=0, atol=0)
    spec = np.fft.rfft(periods[0])
    amp = np.abs(spec[exc.lines])
    assert_allclose(amp, amp[0], rtol=TOL)  # one amplitude for every line
    assert np.max(np.abs(np.delete(spec, exc.lines))) < TOL * amp[0]  # nothing off the lines
    assert_allclose(np.sqrt(np.mean(exc.signal**2)), 2.0, rtol=TOL)
    assert_allclose(exc.omega, 2 * np.pi * exc.lines / (n * 0.01), rtol=1e-15)
    assert np.all(np.diff(exc.lines) > 0)
    # log-spaced from the bin nearest band[0] to the one nearest band[1]
    dw = 2 * np.pi / (n * 0.01)
    assert exc.lines[0] == round(1.0 / dw)
    assert exc.lines[-1] == round(100.0 / dw)
    ratios = exc.omega[1:] / exc.omega[:-1]
    assert ratios[-1] == pytest.approx(ratios[-5], rel=0.1)  # even on a log scale at the top
    assert exc.crest_factor == pytest.approx(crest_factor(periods[0]))
    assert exc.duration == pytest.approx(3 * n * 0.01)
    assert json.dumps(exc.to_dict(), allow_nan=False)


def test_multisine_seed_and_explicit_bins():
    a = ho.multisine(0.1, (0.5, 10.0), lines=10, seed=3)
    b = ho.multisine(0.1, (0.5, 10.0), lines=10, seed=3)
    c = ho.multisine(0.1, (0.5, 10.0), lines=10, seed=4)
    assert np.array_equal(a.signal, b.signal)
    assert not np.array_equal(a.signal, c.signal)
    d = ho.multisine(0.1, (0.5, 10.0), period_samples=200, lines=[3, 5, 7], periods=1)
    assert d.lines.tolist() == [3, 5, 7]
    assert d.period_samples == 200
    spec = np.abs(np.fft.rfft(d.signal))
    assert set(np.flatnonzero(spec > 1e-9 * spec.max())) == {3, 5, 7}


def test_multisine_shaped_amplitudes():
    exc = ho.multisine(0.01, (1.0, 100.0), lines=30, periods=1, rms=3.0,
                       amplitudes=lambda w: 1 + w, phases="schroeder")  # fmt: skip
    amp = np.abs(np.fft.rfft(exc.signal)[exc.lines])
    assert_allclose(amp / amp[0], (1 + exc.omega) / (1 + exc.omega[0]), rtol=1e-10)
    assert_allclose(np.sqrt(np.mean(exc.signal**2)), 3.0, rtol=TOL)
    given = ho.multisine(0.01, (1.0, 100.0), lines=[2, 5], period_samples=600, periods=1,
                         amplitudes=[1.0, 2.0])  # fmt: skip
    spec = np.abs(np.fft.rfft(given.signal))
    assert spec[5] == pytest.approx(2 * spec[2], rel=1e-12)
    with pytest.raises(ValueError, match="one value per line"):
        ho.multisine(0.01, (1.0, 100.0), lines=[2, 5], period_samples=600, amplitudes=[1.0])
    with pytest.raises(ValueError, match="positive"):
        ho.multisine(0.01, (1.0, 100.0), lines=[2, 5], period_samples=600, amplitudes=[1, -1])


def test_multisine_default_period_reaches_the_bottom_of_the_band():
    exc = ho.multisine(0.045, (0.1, 17.0), lines=60)
    assert 2 * np.pi / (exc.period_samples * 0.045) <= 0.1
    assert exc.lines.size <= 60
    assert exc.lines.size == np.unique(exc.lines).size


def test_crest_factor_reduction_keeps_the_amplitudes():
    kw = {"lines": np.arange(1, 201), "period_samples": 1024, "periods": 1}
    rand = ho.multisine(1.0, (0.01, 3.0), seed=0, **kw)
    schroeder = ho.multisine(1.0, (0.01, 3.0), phases="schroeder", **kw)
    clipped = ho.multisine(1.0, (0.01, 3.0), seed=0, crest_iterations=30, **kw)
    assert schroeder.crest_factor < 2.0 < rand.crest_factor
    assert clipped.crest_factor < rand.crest_factor - 0.3
    for exc in (schroeder, clipped):
        spec = np.fft.rfft(exc.signal)
        assert_allclose(np.abs(spec[exc.lines]), np.abs(np.fft.rfft(rand.signal))[exc.lines])
        assert np.max(np.abs(np.delete(spec, exc.lines))) < TOL * np.abs(spec).max()


def test_fold_lines_hold_every_alias():
    n, fold = 400, 8  # T = 8 Ts, 50 bins per T-band
    bins = fold_lines([2, 7, 24], n, fold)
    m = n // fold
    for b in (2, 7, 24):
        for k in range(fold):
            alias = (b + k * m) % n
            assert min(alias, n - alias) in bins
    assert all(min(b % m, m - b % m) in (2, 7, 24) for b in bins)
    assert bins.size == 3 * fold
    with pytest.raises(ValueError, match="multiple of `fold`"):
        fold_lines([1], 401, 8)
    with pytest.raises(ValueError, match="no bin"):
        fold_lines([50, 25], n, fold)  # DC and π/T


def test_mimo_orthogonal_multisines():
    exc = ho.multisine(1.0, (0.01, 1.0), lines=20, periods=2, inputs=3, seed=0)
    assert exc.signal.shape == (3, 2 * exc.period_samples, 3)
    assert exc.experiments == 3
    spec = np.fft.rfft(exc.signal[:, : exc.period_samples], axis=1)[:, exc.lines]  # (E, F, m)
    u = np.moveaxis(spec, 0, -1)  # (F, m, E)
    assert_allclose(np.linalg.cond(u), 1.0, rtol=1e-10)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"band": (1.0, 400.0)}, ValueError, "Nyquist"),
        ({"band": (5.0, 1.0)}, ValueError, "band"),
        ({"band": "wide"}, TypeError, "band"),
        ({"lines": 0}, ValueError, "lines"),
        ({"lines": [0, 3]}, ValueError, "lines"),
        ({"lines": [1.5]}, TypeError, "lines"),
        ({"periods": 0}, ValueError, "periods"),
        ({"rms": -1.0}, ValueError, "rms"),
        ({"phases": "zero"}, ValueError, "phases"),
        ({"inputs": True}, TypeError, "inputs"),
        ({"band": (0.001, 1.0), "period_samples": 100}, ValueError, "no DFT bin"),
        ({"seed": "x"}, TypeError, "seed"),
    ],
)
def test_multisine_bad_input(kwargs, error, match):
    args = {"band": (1.0, 100.0), **kwargs}
    with pytest.raises(error, match=match):
        ho.multisine(0.01, **args)


def test_chirp():
    c = ho.chirp(0.01, (1.0, 100.0), 5000, rms=0.5)
    assert c.kind == "chirp"
    assert c.signal.shape == (5000,)
    assert c.period_samples is None
    assert_allclose(np.sqrt(np.mean(c.signal**2)), 0.5, rtol=TOL)
    # a log sweep: instantaneous frequency 1·100^(t/t_end) rad/s
    inst = np.diff(np.unwrap(np.angle(sps.hilbert(c.signal)))) / 0.01
    for i in (1500, 2500, 4000):
        law = 100.0 ** (i * 0.01 / (4999 * 0.01))
        assert np.median(inst[i - 50 : i + 50]) == pytest.approx(law, rel=0.03)
    with pytest.raises(ValueError, match="Nyquist"):
        ho.chirp(0.01, (1.0, 400.0), 100)
    with pytest.raises(ValueError, match="samples"):
        ho.chirp(0.01, (1.0, 10.0), 3)
    with pytest.raises(ValueError, match="method"):
        ho.chirp(0.01, (1.0, 10.0), 100, method="cubic")
    with pytest.raises(ValueError, match="zero"):
        crest_factor(np.zeros(4))


# --------------------------------------------------------------------------- plan
def test_experiment_plan_defaults():
    plan = ho.experiment_plan(0.02)
    nyq = np.pi / 0.02
    assert DEFAULT_COVERAGE >= TRACKING_COVERAGE
    assert plan.coverage == DEFAULT_COVERAGE
    assert plan.band[1] == pytest.approx(5 * nyq)
    assert plan.oversampling == 20
    assert plan.experiment_sampling_time == pytest.approx(1e-3)
    assert plan.period_samples % plan.oversampling == 0
    assert plan.resolution <= plan.band[0]
    assert plan.periods == plan.transient_periods + plan.averaged_periods == 5
    assert plan.duration == pytest.approx(plan.periods * plan.period)
    text = str(plan)
    assert "Ts = T/20" in text
    assert "why:" in text
    assert "tracking objective" in text
    d = plan.to_dict()
    assert json.loads(json.dumps(d, allow_nan=False))["oversampling"] == 20
    exc = plan.multisine(seed=0)
    assert exc.period_samples == plan.period_samples
    assert exc.periods == plan.periods
    assert exc.omega[-1] <= plan.band[1] * 1.001
    assert exc.fold is None


def test_experiment_plan_alias_error_is_that_of_an_integrator_chain():
    # the hold correction of P = 1/s^d, computed from the exact discretisation of P
    plan = ho.experiment_plan(0.1, oversampling=8, coverage=2.0)
    ts, w = plan.experiment_sampling_time, plan.band[1]
    z = np.exp(1j * w * ts)
    s = ct.tf("s")
    for d, plant in ((1, 1 / s), (2, 1 / s**2)):
        pd = ho.discretize(plant, ts)(z)
        corrected = pd / ho.holder(1j * w, ts)
        exact = plant(1j * w)
        assert plan.alias_error[str(d)] == pytest.approx(
            abs(corrected - exact) / abs(exact), rel=1e-3
        )
    assert _alias_error(0.01, 2) < 1e-6 < _alias_error(0.01, 1) < 1e-3


def test_experiment_plan_options():
    plan = ho.experiment_plan(0.9, (0.01, 6.0), settling_time=1000.0, inputs=2, fold=True)
    assert plan.coverage == pytest.approx(6.0 * 0.9 / np.pi)
    assert "but not 3x" in str(plan)
    assert plan.transient_periods == int(np.ceil(1000.0 / plan.period))
    assert plan.experiments == 2
    assert plan.duration == pytest.approx(2 * plan.periods * plan.period)
    exc = plan.multisine(seed=1)
    assert exc.signal.shape[0] == 2
    assert exc.fold == plan.oversampling
    low = ho.experiment_plan(1.0, (0.01, 2.0))
    assert any("below π/T" in r for r in low.reasons)
    with pytest.raises(ValueError, match="oversampling"):
        ho.experiment_plan(0.1, (0.1, 100.0), oversampling=2)
    with pytest.raises(ValueError, match="averaged_periods"):
        ho.experiment_plan(0.1, averaged_periods=1)
    with pytest.raises(ValueError, match="settling_time"):
        ho.experiment_plan(0.1, settling_time=-1.0)
    with pytest.raises(TypeError, match="sampling_time"):
        ho.experiment_plan("fast")


# --------------------------------------------------------------------- simulation
def test_simulate_zoh_is_the_exact_discretisation(flex):
    u = np.random.default_rng(0).standard_normal(3000)
    y = ho.simulate_zoh(flex.plant, u, 1e-3)
    ref = ct.forced_response(ho.discretize(flex.plant, 1e-3), U=u).outputs
    assert_allclose(y, ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))
    # a step of a first-order lag, in closed form
    step = ho.simulate_zoh(ct.tf([2.0], [1.0, 3.0]), np.ones(50), 0.1)
    assert_allclose(step, 2 / 3 * (1 - np.exp(-0.3 * np.arange(50))), rtol=0, atol=1e-15)


@pytest.mark.parametrize("delay", [0.37, 0.4, 1.0])
def test_simulate_zoh_delays_against_a_finer_hold(delay, flex):
    """A delay inside the period (modified z-transform) against the same held signal at
    a hundredth of the period, where the delay is a whole number of samples."""
    ts = 0.1
    u = np.random.default_rng(1).standard_normal(200)
    for plant in (ct.tf([1.0], [1.0, 2.0, 1.0]), flex.plant):
        coarse = ho.simulate_zoh(plant, u, ts, delay=delay)
        fine = ho.simulate_zoh(plant, np.repeat(u, 100), ts / 100, delay=delay)[::100]
        assert_allclose(coarse, fine, rtol=0, atol=1e-11 * np.max(np.abs(fine)))


def test_simulate_zoh_shapes_and_discrete_models():
    tank = ho.examples.quadruple_tank().plant
    u = np.random.default_rng(2).standard_normal((2, 300, 2))
    y = ho.simulate_zoh(tank, u, 1.0, delay=[0.0, 2.0])
    assert y.shape == (2, 300, 2)
    y0 = ho.simulate_zoh(tank, u[0], 1.0, delay=[0.0, 2.0])
    assert_allclose(y0, y[0], rtol=1e-14)
    # input 2 delayed by two samples: the same as shifting it
    shifted = u[0].copy()
    shifted[:, 1] = np.r_[0.0, 0.0, u[0, :-2, 1]]
    assert_allclose(ho.simulate_zoh(tank, shifted, 1.0), y0, rtol=0, atol=1e-12)
    pd = ho.discretize(ct.tf([1.0], [1.0, 1.0]), 0.2)
    assert_allclose(
        ho.simulate_zoh(pd, np.ones(5), 0.2),
        ho.simulate_zoh(ct.tf([1.0], [1.0, 1.0]), np.ones(5), 0.2),
    )


@pytest.mark.parametrize(
    ("args", "kwargs", "error", "match"),
    [
        ((ct.tf([1], [1, 1]), np.ones((5, 2)), 0.1), {}, ValueError, "input"),
        ((ct.tf([1], [1, 1]), np.ones(5), 0.1), {"delay": -1.0}, ValueError, "delay"),
        ((ct.tf([1], [1, 1], 0.1), np.ones(5), 0.1), {"delay": 0.1}, ValueError, "delay"),
        ((ct.tf([1], [1, 1], 0.2), np.ones(5), 0.1), {}, ValueError, "dt"),
        ((ct.tf([1], [1, 1]), [np.nan], 0.1), {}, ValueError, "finite"),
        (("P", np.ones(5), 0.1), {}, TypeError, "plant"),
        ((ct.tf([1], [1, 1]), np.ones(5), 0.0), {}, ValueError, "sampling_time"),
    ],
)
def test_simulate_zoh_bad_input(args, kwargs, error, match):
    with pytest.raises(error, match=match):
        ho.simulate_zoh(*args, **kwargs)


# ------------------------------------------------------------------- the sample
def test_sample_experiment_is_what_the_package_writes():
    """The shipped record is the example's plant under the sample's multisine, with its
    seeded noise (hlddc_opt.excitation._write_sample_experiments)."""
    for name, e in hlddc_opt.samples.EXPERIMENTS.items():
        ts = read_time_series(hlddc_opt.samples.experiment_path(name))
        t, u, y, comments = _sample_record(name)
        assert ts.sampling_time == pytest.approx(e.experiment_sampling_time, rel=1e-12)
        assert_allclose(ts.column("t"), t, rtol=1e-12, atol=1e-12)
        assert_allclose(ts.column("u"), u, rtol=1e-11, atol=1e-12)
        assert_allclose(ts.column("y"), y, rtol=1e-11, atol=1e-12 * np.max(np.abs(y)))
        text = hlddc_opt.samples.experiment_path(name).read_text().splitlines()
        assert [x[2:] for x in text if x.startswith("#")] == comments
        assert ts.samples % e.periods == 0
    assert hlddc_opt.samples.resolve("sample:dc-motor-experiment").endswith(".csv")
    assert "hlddc estimate --time-series sample:dc-motor-experiment" in (
        hlddc_opt.samples.listing()
    )
    with pytest.raises(ValueError, match="sample experiment"):
        hlddc_opt.samples.experiment_path("teapot")
