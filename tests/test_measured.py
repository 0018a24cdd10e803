"""Issue 9: designs that survive noise, integrating and unstable plants, and any period.

Every case is data a control engineer measures: complex relative noise, plants with
integrators, small periods, an unstable plant. Assertions are on behaviour: what
succeeds, what is stable on the exact loop (a plant model), what warns or raises.
"""

import warnings

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho
from hlddc_opt.adaptive import adaptive_fit
from hlddc_opt.route import loewner_route

EXACT = {"aliasing": "auto", "reference_sampling": "zoh"}
LAG3 = ct.tf([1.0], [1.0, 3.0, 3.0, 1.0])  # 1/(s+1)^3
M3 = ct.tf([1.0], [0.125, 0.75, 1.5, 1.0])  # 1/(0.5 s + 1)^3: K* proper
INTEG = ct.tf([1.0], [1.0, 2.0, 1.0, 0.0])  # 1/(s (s+1)^2)


def noisy(plant, omega, sigma, seed):
    """Plant data with complex Gaussian relative noise of standard deviation `sigma`."""
    rng = np.random.default_rng(seed)
    n = (rng.standard_normal(omega.size) + 1j * rng.standard_normal(omega.size)) / np.sqrt(2)
    return ho.FrequencyData(omega, plant(1j * omega) * (1 + sigma * n))


# ---------------------------------------------------------------- the fit
def test_adaptive_fit_finds_the_dense_order_on_rational_data():
    H = ct.tf([1.0, 0.3, 2.0], [1.0, 0.8, 3.0, 0.5], 0.1)  # order 3, D = 0
    w = np.linspace(0.05, 0.95 * np.pi / 0.1, 300)
    data = ho.FrequencyData.from_model(H, w)
    fit = adaptive_fit(data)
    dense = ho.Loewner(data).fit()
    assert fit.order == dense.order == 3
    assert fit.support.size < 30  # the 300x300 pencil is never formed
    held = np.setdiff1d(np.arange(w.size), fit.support)
    assert np.max(data.select(held).relative_error(fit.system)) < 1e-8


def test_adaptive_fit_order_follows_the_noise_and_uses_a_given_std():
    H = ct.tf([0.5, 1.0], [1.0, -1.2, 0.52], 0.1)  # poles 0.6 ± 0.4j
    w = np.linspace(0.05, 0.95 * np.pi / 0.1, 400)
    exact = ho.FrequencyData.from_model(H, w)
    rng = np.random.default_rng(3)
    n = (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)) / np.sqrt(2)
    data = exact.with_response(exact.siso * (1 + 0.02 * n))
    fit = adaptive_fit(data)
    assert fit.order <= 4  # not the 399 of an interpolant of the noise
    assert 0.01 < fit.noise_level < 0.04
    assert fit.noise_source == "estimated"
    # the fit is closer to the true function than the data are (noise averaged out)
    assert np.sqrt(np.mean(exact.relative_error(fit.system) ** 2)) < 0.01
    given = adaptive_fit(data.with_response(data.siso, std=0.02))
    assert given.noise_source == "given"
    assert given.noise_level >= 0.02


def test_no_pole_next_to_the_circle_from_noise(dc):
    data = noisy(dc.plant, np.logspace(-2, 3, 300), 0.01, seed=1)
    res = ho.design(data, dc.reference, 0.5, order=2, method="loewner", **EXACT)
    free = res.poles[np.abs(res.poles - 1) > 1e-12]
    assert np.min(np.abs(res.poles - 1)) == 0.0  # the integrator, exact
    assert np.all(np.abs(free) < 0.999)
    assert res.loewner.adaptive.order < 10


# ----------------------------------------------------------- integrators
def test_integral_action_is_structure():
    w = np.logspace(-4, 2, 300)
    M = ct.tf([1.0], [1.0, 2.0, 1.0])
    lag = ho.integral_action(M, ho.FrequencyData.from_model(LAG3, w))
    assert (lag.count, lag.reference_zeros, lag.plant_integrators) == (1, 1, 0)
    integ = ho.integral_action(M, ho.FrequencyData.from_model(INTEG, w))
    assert (integ.count, integ.plant_integrators) == (0, 1)
    # M(0) != 1: a steady-state error is designed in, no integrator
    assert ho.integral_action(0.9 * M, ho.FrequencyData.from_model(LAG3, w)).count == 0
    # noise does not change the slope's verdict
    assert ho.integral_action(M, noisy(INTEG, w, 0.05, seed=2)).count == 0


def test_order_too_small_for_the_integrator_names_the_cause(dc):
    data = ho.FrequencyData.from_model(dc.plant, np.logspace(-2, 3, 200))
    M = ct.tf([1.0], [1.0, 1.0])
    res = ho.design(data, M, 0.5, order=1, **EXACT)  # order 1 = the integrator alone
    assert res.order == 1
    assert abs(res.poles[0] - 1) < 1e-15
    with pytest.raises(ValueError, match=r"cannot hold the 1 integrator.*M\(0\) = 1"):
        loewner_route(res.target, 0, tol=1e-10, integrators=1, integrators_reason="M(0) = 1")


@pytest.mark.slow
@pytest.mark.parametrize("T", [0.1, 0.5])
def test_integrating_plant_designs_are_stable_or_warn(T):
    data = ho.FrequencyData.from_model(INTEG, np.logspace(-4, 3, 500))
    M = ct.tf([1.0], [1.0, 2.0, 1.0])
    res = ho.design(data, M, T, order=3, method="convex", **EXACT)
    assert res.integral_action.count == 0  # the plant integrates
    assert ho.evaluate(INTEG, M, res.controller).stable
    assert res.loop_check.stable
    assert res.loop_check.plant_integrators == 1
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        lw = ho.design(data, M, T, order=3, method="loewner", **EXACT)
    if not ho.evaluate(INTEG, M, lw.controller).stable:
        assert any(issubclass(w.category, ho.UnstableLoopWarning) for w in caught)


def test_loop_check_counts_plant_integrators():
    T = 0.5
    data = ho.FrequencyData.from_model(INTEG, np.logspace(-4, 3, 800))
    for g in (0.2, 0.5, 3.0, 6.0):
        K = ct.tf([g], [1.0], T)
        exact = ho.evaluate(INTEG, ct.tf([1.0], [1.0, 1.0]), K).stable
        assert ho.loop_check(data, K).stable == exact, g


@pytest.mark.parametrize("T", [pytest.param(1e-3, marks=pytest.mark.slow), 1e-2, 0.4])
def test_small_and_large_periods(dc, T):
    data = dc.measured_data(600)
    for method in ("loewner", "convex"):
        res = ho.design(data, dc.reference, T, order=2, method=method, **EXACT)
        assert ho.evaluate(dc.plant, dc.reference, res.controller).stable, method


# ------------------------------------------------------------------ noise
@pytest.mark.slow
@pytest.mark.parametrize("sigma", [0.01, 0.05])
@pytest.mark.filterwarnings("ignore::hlddc_opt.exceptions.RefinementWarning")
def test_noisy_lag_designs_succeed_and_are_stable(sigma):
    # (with 5 % noise the refinement may keep its Loewner start, and says so)
    data = noisy(LAG3, np.logspace(-2, 3, 400), sigma, seed=4)
    for method in ("loewner", "convex"):
        res = ho.design(data, M3, 0.2, order=3, method=method, **EXACT)
        ev = ho.evaluate(LAG3, M3, res.controller)
        assert ev.stable, method
        assert abs(np.min(np.abs(res.poles - 1))) < 1e-12  # integrator exact


@pytest.mark.slow
def test_noisy_flexible_transmission(flex):
    data = noisy(flex.plant, np.logspace(-2, 4, 1200), 0.02, seed=5)
    grid = ho.target_grid(data.band(0.1), flex.sampling_time, 120)
    res = ho.design(
        data, flex.reference, flex.sampling_time, order=8, method="convex", grid=grid, **EXACT
    )
    assert ho.evaluate(flex.plant, flex.reference, res.controller).stable
    assert res.refinement.loop_check.stable


# --------------------------------------------------------- unstable plant
UNSTABLE = ct.tf([1.0], [1.0, 1.0, -1.0, -1.0])  # 1/((s - 1)(s + 1)^2)


def test_undeclared_unstable_plant_warns():
    data = ho.FrequencyData.from_model(UNSTABLE, np.logspace(-2, 3, 400))
    poles = ho.unstable_plant_poles(data)
    assert_allclose(poles, [1.0], rtol=1e-6)
    with (
        pytest.warns(ho.UnstablePlantWarning, match="unstable_poles=1"),
        pytest.warns(ho.LoopGuaranteeWarning, match="nothing certifies"),  # count assumed 0
    ):
        ho.design(data, ct.tf([1.0], [0.25, 1.0, 1.0]), 0.1, order=3, method="loewner", **EXACT)


def test_declared_unstable_plant_is_counted():
    T = 0.05
    P = ct.tf([1.0], [1.0, -1.0])  # 1/(s - 1): a gain g > 1 stabilises it
    data = ho.FrequencyData.from_model(P, np.logspace(-2, 3, 800))
    declared = data.with_response(data.siso, unstable_poles=1)
    for g in (0.5, 2.0, 10.0):
        K = ct.tf([g], [1.0], T)
        exact = ho.evaluate(P, ct.tf([1.0], [1.0, 1.0]), K).stable
        assert ho.loop_check(declared, K).stable == exact, g
        assert ho.loop_check(data, K).stable != exact  # assumed stable: wrong, hence the warning


def test_unstable_plant_that_cannot_be_stabilised_raises():
    data = ho.FrequencyData.from_model(UNSTABLE, np.logspace(-2, 3, 400))
    declared = data.with_response(data.siso, unstable_poles=1)
    M = ct.tf([1.0], [0.25, 1.0, 1.0])
    with pytest.raises(ho.DesignError, match="not stable on the data"):
        ho.design(declared, M, 0.1, order=3, method="loewner", **EXACT)
    # the message says why: the reference does not meet the unstable pole's condition
    with pytest.raises(ho.RefinementError, match=r"no controller stabilises.*1 unstable pole"):
        ho.design(declared, M, 0.1, order=3, method="convex", **EXACT)


def test_a_transfer_function_that_loses_the_poles_is_reported():
    from hlddc_opt._models import transfer_form_drift

    # seven poles within 6e-5 of z = 1: the polynomial's roots move by ~1e-2
    p = np.array([1.0, 0.99999, 0.99998, 0.99997, 0.99996, 0.99995, 0.99994])
    ss = ct.ss(np.diag(p), np.ones((7, 1)), np.ones((1, 7)), 0, 0.1)
    tf = ho.to_transfer_function(ss)
    assert np.abs(np.roots(tf.den[0][0])).max() > 1.001
    msg = transfer_form_drift(tf, ss)
    assert msg is not None
    assert "order-7" in msg
    assert "to_sos(res.system)" in msg
    spread = ct.ss(np.diag([1.0, 0.5, 0.2]), np.ones((3, 1)), np.ones((1, 3)), 0, 0.1)
    assert transfer_form_drift(ho.to_transfer_function(spread), spread) is None
