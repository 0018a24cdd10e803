"""Frequency data from time series: exactness, the hold, std calibration, closed loop, MIMO.

Every estimate is judged against an independent computation from the true model:
the exact ZOH discretisation (``hlddc_opt.discretize``) for the discrete estimates and
the N-fold route, ``P(jω)`` for the hold-corrected ones.
"""

import json
import warnings

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho
from hlddc_opt.exceptions import TransientWarning
from hlddc_opt.excitation._simulation import _delay_model
from hlddc_opt.realization import conditioned_realization

#: noise-free periodic data, transient decayed: the estimate is exact to rounding
EXACT = 1e-10
S = ct.tf("s")


def _relative(a, b):
    """Per frequency ‖a − b‖/‖b‖ (Frobenius over the channels)."""
    a3, b3 = np.atleast_3d(a), np.atleast_3d(b)
    if a3.ndim == 3 and np.ndim(a) == 1:
        a3, b3 = a.reshape(1, 1, -1), b.reshape(1, 1, -1)
    return np.sqrt(np.sum(np.abs(a3 - b3) ** 2, axis=(0, 1))) / np.sqrt(
        np.sum(np.abs(b3) ** 2, axis=(0, 1))
    )


@pytest.fixture(scope="module")
def lag():
    """A lightly damped second-order plant under a multisine, noise-free, at Ts = 0.05."""
    plant = 1 / (S**2 + 0.5 * S + 1)
    exc = ho.multisine(0.05, (0.2, 20.0), lines=40, periods=8, seed=0)
    return plant, exc, ho.simulate_zoh(plant, exc.signal, 0.05)


# ------------------------------------------------------------------- periodic
def test_periodic_estimate_is_exact_on_noise_free_data(lag):
    plant, exc, y = lag
    data, rep = ho.estimate_frequency_data(
        exc.signal, y, 0.05, periods=8, transient=4, kind="discrete", full_output=True
    )
    assert data.sampling_time == 0.05
    assert data.nfreq == exc.lines.size
    assert np.array_equal(rep.lines, exc.lines)  # found without being told
    exact = data.evaluate(ho.discretize(plant, 0.05))[0, 0]
    assert np.max(np.abs(data.siso - exact) / np.abs(exact)) < EXACT
    assert np.max(data.std) < 1e-12
    assert json.dumps(rep.to_dict(), allow_nan=False)


def test_hold_correction_error_is_the_alias_terms(lag):
    """Corrected to P(jω): what is left is the alias sum k ≠ 0, which the report estimates."""
    plant, exc, y = lag
    data, rep = ho.estimate_frequency_data(exc.signal, y, 0.05, periods=8, transient=4,
                                           full_output=True)  # fmt: skip
    assert data.sampling_time is None
    true = plant(1j * data.omega)
    err = np.abs(data.siso - true) / np.abs(true)
    # independent: P_Ts(e^{jωTs})/R(jω) − P(jω), from the exact discretisation
    pd = ho.discretize(plant, 0.05)(np.exp(1j * data.omega * 0.05))
    alias = np.abs(pd / ho.holder(1j * data.omega, 0.05) - true) / np.abs(true)
    assert_allclose(err, alias, rtol=1e-6, atol=1e-12)
    assert_allclose(rep.alias_error, alias, rtol=0.25, atol=5e-10)  # a power-law estimate
    assert rep.feedthrough_source[0].startswith("strictly proper")
    assert err[data.omega < 3.0].max() < 1e-4  # well below the experiment's Nyquist (63)


def test_biproper_feedthrough_estimated_and_given(flex):
    ts = 1e-3
    exc = ho.multisine(ts, (0.5, 800.0), lines=150, periods=6, seed=2)
    y = ho.simulate_zoh(flex.plant, exc.signal, ts)
    kw = {"periods": 6, "transient": 3, "lines": exc.lines, "full_output": True}
    auto, rep = ho.estimate_frequency_data(exc.signal, y, ts, **kw)
    p_inf = 0.03616
    assert rep.feedthrough_source == ["estimated"]
    assert rep.feedthrough[0, 0] == pytest.approx(p_inf, rel=0.01)
    given, _ = ho.estimate_frequency_data(exc.signal, y, ts, feedthrough=p_inf, **kw)
    naive, _ = ho.estimate_frequency_data(exc.signal, y, ts, feedthrough=0.0, **kw)
    true = flex.plant(1j * auto.omega)
    errs = [np.max(np.abs(d.siso - true) / np.abs(true)) for d in (auto, given, naive)]
    assert errs[1] < 0.05
    assert errs[0] < 1.5 * errs[1]
    assert errs[2] > 0.2  # half a sample of the hold on P∞: what "auto" avoids


def test_std_is_calibrated_periodic(lag):
    plant, exc, y = lag
    rng = np.random.default_rng(3)
    exact = ho.discretize(plant, 0.05)(np.exp(1j * exc.omega * 0.05))
    errs, stds = [], []
    for _ in range(40):
        noisy = y + 0.05 * np.sqrt(np.mean(y**2)) * rng.standard_normal(y.size)
        data = ho.estimate_frequency_data(
            exc.signal, noisy, 0.05, periods=8, transient=4, lines=exc.lines, kind="discrete"
        )
        errs.append(np.abs(data.siso - exact) / np.abs(exact))
        stds.append(data.std)
    ratio = np.sqrt(np.mean(np.square(errs), 0)) / np.sqrt(np.mean(np.square(stds), 0))
    assert 0.8 <= np.median(ratio) <= 1.25


def test_input_noise_enters_the_std(lag):
    """Errors in variables: noise on the measured input too (the residual Y − ĜU)."""
    plant, exc, y = lag
    rng = np.random.default_rng(4)
    exact = ho.discretize(plant, 0.05)(np.exp(1j * exc.omega * 0.05))
    errs, stds = [], []
    for _ in range(40):
        u = exc.signal + 0.05 * rng.standard_normal(exc.signal.size)
        data = ho.estimate_frequency_data(
            u, y, 0.05, periods=8, transient=4, lines=exc.lines, kind="discrete"
        )
        errs.append(np.abs(data.siso - exact) / np.abs(exact))
        stds.append(data.std)
    ratio = np.sqrt(np.mean(np.square(errs), 0)) / np.sqrt(np.mean(np.square(stds), 0))
    assert 0.8 <= np.median(ratio) <= 1.25


def test_transient_warning(lag):
    _, exc, y = lag
    with pytest.warns(TransientWarning, match="transient"):
        ho.estimate_frequency_data(exc.signal, y, 0.05, periods=8, transient=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _, rep = ho.estimate_frequency_data(
            exc.signal, y, 0.05, periods=8, transient=4, full_output=True
        )
    assert rep.transient_periods == 4
    assert rep.averages == 4


# ---------------------------------------------------- the exact route: N folds
@pytest.mark.parametrize("case", ["lag", "flex", "delay", "unstable"])
def test_discrete_plant_from_fast_model_data(case, flex):
    """From the exact fast discrete plant on the folds: the slow one, to rounding."""
    t, n, length = 0.1, 10, 400
    ts = t / n
    if case == "flex":
        plant, t, ts = flex.plant, 0.02, 0.002
    elif case == "unstable":
        plant = 1 / ((S - 1) * (S + 2))
    else:
        plant = 1 / (S + 1) ** 2
    fast_model = ho.discretize(plant, ts)
    slow_model = ho.discretize(plant, t)
    if case == "delay":
        # e^{-0.03 s}: 3 fast samples, 0.3 of a slow period, whose exact slow plant is the
        # modified z-transform (simulate_zoh's model of a delay inside the period)
        fast_model = fast_model * ct.tf([1], [1, 0, 0, 0], ts)
        slow_model = ct.ss(*_delay_model(*conditioned_realization(plant), t, 0.3), t)
    w = (
        2
        * np.pi
        * ho.excitation.fold_lines(np.arange(1, length // (2 * n)), length, n)
        / (length * ts)
    )
    fast = ho.FrequencyData.from_model(fast_model, w)
    slow = ho.discrete_plant_from_fast(fast, t)
    assert slow.sampling_time == t
    assert slow.omega[-1] < np.pi / t
    exact = slow.evaluate(slow_model)[0, 0]
    assert np.max(np.abs(slow.siso - exact) / np.abs(exact)) < 1e-12


def test_discrete_plant_from_fast_delay_multiple_of_the_slow_period():
    """A delay of 2 T is z⁻² on the slow plant: the fold route gives it exactly."""
    t, n, length = 0.1, 5, 200
    ts = t / n
    plant = 1 / (S + 1) ** 2
    fast_model = ho.discretize(plant, ts) * ct.tf([1], [1] + [0] * (2 * n), ts)
    w = 2 * np.pi * ho.excitation.fold_lines(np.arange(1, 20), length, n) / (length * ts)
    slow = ho.discrete_plant_from_fast(ho.FrequencyData.from_model(fast_model, w), t)
    exact = slow.evaluate(ho.discretize(plant, t) * ct.tf([1], [1, 0, 0], t))[0, 0]
    assert np.max(np.abs(slow.siso - exact) / np.abs(exact)) < 1e-12


def test_fast_experiment_to_the_exact_slow_plant(flex):
    """A folded multisine at Ts = T/20, estimated at Ts, then folded to T = 0.02: the
    exact P_d⁻ of the biproper flexible transmission, against discretize and against
    sampled_plant of the true model."""
    t, n = 0.02, 20
    ts = t / n
    # periods of 6.28 s; the slowest mode (1.87 s) decays to 1e-12 in the 8 dropped
    exc = ho.multisine(ts, (2.0, 150.0), lines=15, periods=10, fold=n, period_samples=6280,
                       seed=5)  # fmt: skip
    y = ho.simulate_zoh(flex.plant, exc.signal, ts)
    fast = ho.estimate_frequency_data(
        exc.signal, y, ts, periods=10, transient=8, lines=exc.lines, kind="discrete"
    )
    slow = ho.discrete_plant_from_fast(fast, t)
    assert slow.nfreq == np.sum(exc.lines < 6280 // (2 * n))  # every base line below π/T
    exact = slow.evaluate(ho.discretize(flex.plant, t))[0, 0]
    assert np.max(np.abs(slow.siso - exact) / np.abs(exact)) < 1e-9
    wide = ho.FrequencyData.from_model(flex.plant, ho.alias_grid(slow.omega, t, 200))
    aa = ho.sampled_plant(wide, t, aliasing=200, omega=slow.omega, feedthrough=0.03616)
    assert np.max(np.abs(slow.siso - aa.siso) / np.abs(aa.siso)) < 1e-4


def test_discrete_plant_from_fast_std_and_errors():
    t, n, length = 0.5, 4, 80
    ts = t / n
    plant = ho.discretize(1 / (S + 1), ts)
    bins = ho.excitation.fold_lines([1, 3], length, n)
    w = 2 * np.pi * bins / (length * ts)
    fast = ho.FrequencyData.from_model(plant, w).with_response(
        plant(np.exp(1j * w * ts)), std=0.01, unstable_poles=0
    )
    slow = ho.discrete_plant_from_fast(fast, t)
    # σ_T² = Σ_k |H_N|² σ_k² / N², σ_k = 0.01 |P_k|, by hand for the first frequency
    wk = slow.omega[0] + 2 * np.pi / t * np.arange(n)
    pk = plant(np.exp(1j * wk * ts))
    hn = np.array([np.sum(np.exp(-1j * np.arange(n) * x * ts)) for x in wk])
    expected = np.sqrt(np.sum(np.abs(hn * 0.01 * pk) ** 2)) / n / abs(slow.siso[0])
    assert slow.std[0] == pytest.approx(expected, rel=1e-12)
    assert slow.unstable_poles == 0
    with pytest.raises(ValueError, match="integer multiple"):
        ho.discrete_plant_from_fast(fast, 0.3)
    with pytest.raises(ValueError, match="continuous"):
        ho.discrete_plant_from_fast(ho.FrequencyData([1.0, 2.0], [1.0, 1.0]), t)
    with pytest.raises(ValueError, match="lack the fold"):
        ho.discrete_plant_from_fast(fast.select(np.arange(1, fast.nfreq)), t, omega=[w[0]])
    with pytest.raises(ValueError, match="fold=4"):
        ho.discrete_plant_from_fast(fast.select([0]), t)
    with pytest.raises(TypeError, match="FrequencyData"):
        ho.discrete_plant_from_fast(w, t)


# ---------------------------------------------------------------------- Welch
@pytest.mark.slow
def test_welch_estimate_and_its_std():
    ts = 0.05
    plant = 1 / (S**2 + 0.5 * S + 1)
    rng = np.random.default_rng(6)
    u = rng.standard_normal(32768)
    y = ho.simulate_zoh(plant, u, ts)
    clean, rep = ho.estimate_frequency_data(u, y, ts, kind="discrete", nperseg=1024,
                                            full_output=True)  # fmt: skip
    exact = clean.evaluate(ho.discretize(plant, ts))[0, 0]
    assert rep.method == "welch"
    assert rep.nperseg == 1024
    assert np.median(np.abs(clean.siso - exact) / np.abs(exact)) < 5e-3  # leakage only
    assert rep.averages == pytest.approx(63 / (1 + 2 * (62 / 63) / 36), rel=1e-6)
    band = (0.2, 8.0)
    errs, stds = [], []
    for _ in range(30):
        noisy = y + 0.1 * np.std(y) * rng.standard_normal(y.size)
        d = ho.estimate_frequency_data(u, noisy, ts, kind="discrete", nperseg=1024, band=band)
        ex = d.evaluate(ho.discretize(plant, ts))[0, 0]
        errs.append(np.abs(d.siso - ex) / np.abs(ex))
        stds.append(d.std)
    ratio = np.sqrt(np.mean(np.square(errs), 0)) / np.sqrt(np.mean(np.square(stds), 0))
    assert 0.8 <= np.median(ratio) <= 1.25
    assert d.omega[0] >= 0.2
    assert d.omega[-1] <= 8.0


# ------------------------------------------------------------------ closed loop
@pytest.fixture(scope="module")
def loop():
    """1/((s − 1)(s + 2)) under a PI at Ts = 0.01: r → u and r → y, noise-free."""
    ts = 0.01
    plant = 1 / ((S - 1) * (S + 2))
    pi = ct.ss(ct.c2d(ct.tf([5.0, 1.0], [1.0, 0.0]), ts, "tustin"))
    pd = ho.discretize(plant, ts)  # state space throughout: no polynomial of the loop
    to_u, to_y = ct.feedback(pi, pd), ct.feedback(pi * pd, 1)
    assert np.max(np.abs(to_y.poles())) < 1
    return plant, ts, to_u, to_y


@pytest.mark.slow
def test_closed_loop_periodic_indirect_estimate(loop):
    plant, ts, to_u, to_y = loop
    exc = ho.multisine(ts, (0.1, 60.0), lines=30, periods=6, seed=7)
    r = exc.signal
    u, y = ho.simulate_zoh(to_u, r, ts), ho.simulate_zoh(to_y, r, ts)
    data, rep = ho.estimate_frequency_data(
        u, y, ts, periods=6, transient=3, excitation=r, kind="discrete", unstable_poles=1,
        full_output=True,
    )  # fmt: skip
    assert rep.closed_loop
    assert data.unstable_poles == 1
    assert np.array_equal(rep.lines, exc.lines)  # r's lines, not u's
    exact = data.evaluate(ho.discretize(plant, ts))[0, 0]
    assert np.max(np.abs(data.siso - exact) / np.abs(exact)) < EXACT
    rng = np.random.default_rng(8)
    errs, stds = [], []
    for _ in range(30):
        v = 0.02 * np.sqrt(np.mean(y**2)) * rng.standard_normal(r.size)  # enters the loop
        un = u + ho.simulate_zoh(to_u, -v, ts)
        yn = y + ho.simulate_zoh(to_y, -v, ts) + v
        d = ho.estimate_frequency_data(un, yn, ts, periods=6, transient=3, excitation=r,
                                       kind="discrete")  # fmt: skip
        errs.append(np.abs(d.siso - exact) / np.abs(exact))
        stds.append(d.std)
    ratio = np.sqrt(np.mean(np.square(errs), 0)) / np.sqrt(np.mean(np.square(stds), 0))
    assert 0.8 <= np.median(ratio) <= 1.25
    # the direct ratio of cross-spectra with u would be biased by the feedback noise;
    # the indirect one is not: the mean error over the draws is within its spread
    bias = np.abs(np.mean(np.array(errs), 0))
    assert np.median(bias) < 3 * np.median(np.sqrt(np.mean(np.square(stds), 0)))


def test_closed_loop_welch(loop):
    plant, ts, to_u, to_y = loop
    rng = np.random.default_rng(9)
    r = rng.standard_normal(2**15)
    u, y = ho.simulate_zoh(to_u, r, ts), ho.simulate_zoh(to_y, r, ts)
    data = ho.estimate_frequency_data(u, y, ts, excitation=r, kind="discrete", band=(0.5, 60.0))
    exact = data.evaluate(ho.discretize(plant, ts))[0, 0]
    assert np.median(np.abs(data.siso - exact) / np.abs(exact)) < 0.02


# ------------------------------------------------------------------------ MIMO
def test_mimo_periodic_exact_and_calibrated():
    tank = ho.examples.quadruple_tank().plant
    exc = ho.multisine(1.0, (0.003, 2.0), lines=30, periods=5, inputs=2, seed=1,
                       period_samples=3000)  # fmt: skip
    y = ho.simulate_zoh(tank, exc.signal, 1.0)
    data = ho.estimate_frequency_data(exc.signal, y, 1.0, periods=5, transient=2, kind="discrete")
    assert data.shape == (2, 2)
    exact = data.evaluate(ho.discretize(tank, 1.0))
    assert np.max(_relative(data.response, exact)) < EXACT
    rng = np.random.default_rng(10)
    errs, stds = [], []
    for _ in range(25):
        noisy = y + 0.02 * np.std(y) * rng.standard_normal(y.shape)
        d = ho.estimate_frequency_data(exc.signal, noisy, 1.0, periods=5, transient=2,
                                       lines=exc.lines, kind="discrete")  # fmt: skip
        errs.append(_relative(d.response, exact))
        stds.append(d.std)
    ratio = np.sqrt(np.mean(np.square(errs), 0)) / np.sqrt(np.mean(np.square(stds), 0))
    assert 0.8 <= np.median(ratio) <= 1.25
    with pytest.raises(ValueError, match="at least 2 experiments"):
        ho.estimate_frequency_data(exc.signal[0], y[0], 1.0, periods=5)
    same, y_same = np.stack([exc.signal[0], exc.signal[0]]), np.stack([y[0], y[0]])
    with pytest.raises(ValueError, match="not independent"):
        ho.estimate_frequency_data(same, y_same, 1.0, periods=5, lines=exc.lines)


def test_mimo_welch_one_experiment():
    tank = ho.examples.quadruple_tank().plant
    rng = np.random.default_rng(11)
    u = rng.standard_normal((2**15, 2))
    y = ho.simulate_zoh(tank, u, 1.0)
    data = ho.estimate_frequency_data(u, y, 1.0, kind="discrete", nperseg=2048, band=(0.01, 1.0))
    exact = data.evaluate(ho.discretize(tank, 1.0))
    assert np.median(_relative(data.response, exact)) < 0.02


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"periods": 7}, ValueError, "`periods` = 7 does not divide"),
        ({"periods": 8, "transient": 7}, ValueError, "at least 2"),
        ({"periods": 8, "transient": -1}, ValueError, "`transient`"),
        ({"periods": 2.0}, TypeError, "`periods`"),
        ({"periods": 8, "lines": [0, 4]}, ValueError, "`lines`"),
        ({"periods": 8, "lines": [1.5]}, TypeError, "`lines`"),
        ({"lines": [3]}, ValueError, "`lines` applies to periodic"),
        ({"periods": 8, "nperseg": 64}, ValueError, "`nperseg`"),
        ({"nperseg": 4}, ValueError, "`nperseg`"),
        ({"band": (5.0, 1.0)}, ValueError, "`band`"),
        ({"kind": "analog"}, ValueError, "`kind`"),
        ({"feedthrough": "guess"}, ValueError, "`feedthrough`"),
        ({"feedthrough": [1.0, 2.0]}, TypeError, "`feedthrough`"),
        ({"periods": 8, "excitation": np.ones(3)}, ValueError, "`excitation`"),
    ],
)
def test_bad_input(lag, kwargs, error, match):
    _, exc, y = lag
    with pytest.raises(error, match=match):
        ho.estimate_frequency_data(exc.signal, y, 0.05, **kwargs)


def test_bad_signals(lag):
    _, exc, y = lag
    with pytest.raises(ValueError, match="same experiments and samples"):
        ho.estimate_frequency_data(exc.signal, y[:-8], 0.05, periods=8)
    with pytest.raises(ValueError, match="`u` must be finite"):
        ho.estimate_frequency_data(np.r_[np.nan, exc.signal[1:]], y, 0.05, periods=8)
    with pytest.raises(TypeError, match="`y`"):
        ho.estimate_frequency_data(exc.signal, ["a"] * y.size, 0.05, periods=8)
    with pytest.raises(ValueError, match="`u` must have shape"):
        ho.estimate_frequency_data(np.ones((1, 1, 8, 1)), y, 0.05)
    with pytest.raises(ValueError, match="sampling_time"):
        ho.estimate_frequency_data(exc.signal, y, -1.0, periods=8)
    with pytest.raises(ValueError, match="excites no DFT bin"):
        ho.estimate_frequency_data(np.zeros(y.size), y, 0.05, periods=8)
    shifted = exc.signal.copy()
    shifted[-10:] += 1.0  # the last period differs: not periodic
    with pytest.raises(ValueError, match="`excitation` is not periodic"):
        ho.estimate_frequency_data(exc.signal, y, 0.05, periods=8, excitation=shifted)
