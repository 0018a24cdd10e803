"""The maximum-likelihood step of the fit of noisy data (issue 9).

:func:`hlddc_opt.vectfit.varpro_fit` minimises the weighted residual over the poles
(variable projection, analytic Golub–Pereyra Jacobian); :func:`adaptive_fit` uses it on
noisy data with weights from the fit's own magnitude and a BIC backward elimination.
The cases are the ones where the vector-fitting fit measurably missed: a magnitude bias
of σ² from weights of noisy magnitudes, and the flexible transmission's true order 4
lost at 5 and 10 % noise.
"""

import control as ct
import numpy as np
import pytest

import hlddc_opt as ho
from hlddc_opt.adaptive import adaptive_fit
from hlddc_opt.vectfit import _pole_params, _Projection, fit_residues, varpro_fit


def _noise(n, sigma, seed):
    rng = np.random.default_rng(seed)
    return 1 + sigma * (rng.standard_normal(n) + 1j * rng.standard_normal(n)) / np.sqrt(2)


def _two_modes(x):
    return 2 / ((x + 1) * (x + 0.2 - 3j) * (x + 0.2 + 3j)) + (x + 0.5) / ((x + 0.3) ** 2 + 4)


@pytest.mark.parametrize("discrete", [False, True])
def test_varpro_jacobian_matches_central_differences(discrete):
    t = np.linspace(0.01, 3.0, 300)
    x = np.exp(1j * t) if discrete else 1j * t * 3
    h = _two_modes(x) if not discrete else 1 / (x - 0.5) + 0.3 / (x**2 - 1.2 * x + 0.52)
    h = h * _noise(x.size, 0.05, 0)
    poles = (
        np.array([0.4, 0.1, 0.55 + 0.45j, 0.55 - 0.45j])
        if discrete
        else np.array([-1.3, -0.5, -0.25 + 2.8j, -0.25 - 2.8j, -0.4 + 2j, -0.4 - 2j])
    )
    theta, n_real = _pole_params(poles)
    proj = _Projection(x, h, 1 / np.abs(h), n_real, proper=True)
    jac = proj.jacobian(theta)
    step = 1e-7 * np.maximum(1.0, np.abs(theta))
    fd = np.stack(
        [
            (proj.residual(theta + e) - proj.residual(theta - e)) / (2 * e[k])
            for k, e in enumerate(np.diag(step))
        ],
        axis=1,
    )
    assert np.max(np.abs(jac - fd)) < 1e-6 * np.max(np.abs(fd))
    # the residual is the one of the linear least squares at these poles
    r = proj.residual(theta)
    chi = np.sqrt(np.mean(r[: x.size] ** 2 + r[x.size :] ** 2))
    assert chi == pytest.approx(fit_residues(x, h, 1 / np.abs(h), poles).chi, rel=1e-10)


def test_varpro_reaches_the_optimum_from_poor_poles():
    x = 1j * np.linspace(0.1, 10, 400)
    h = _two_modes(x) * _noise(x.size, 0.03, 1)
    w = 1 / np.abs(_two_modes(x))
    true = np.array([-1.0, -0.3 + 2j, -0.3 - 2j, -0.2 + 3j, -0.2 - 3j])
    at_true = fit_residues(x, h, w, true).chi
    start = np.array([-3.0, -1.0 + 1j, -1.0 - 1j, -0.6 + 4j, -0.6 - 4j])
    assert fit_residues(x, h, w, start).chi > 5 * at_true
    fit = varpro_fit(x, h, w, start)
    # the noisy optimum is at or below the residual at the true poles, and near them
    assert fit.chi <= at_true * (1 + 1e-9)
    assert np.max(np.abs(np.sort_complex(fit.poles) - np.sort_complex(true))) < 0.05


def test_varpro_without_poles_or_constant():
    x = 1j * np.linspace(0.1, 10, 50)
    h = 1 / (x + 2)
    assert varpro_fit(x, h, np.ones(50), np.zeros(0)).poles.size == 0
    fit = varpro_fit(x, h, np.ones(50), np.array([-1.0]), proper=False)
    assert fit.poles[0].real == pytest.approx(-2.0, abs=1e-8)
    assert fit.d[0, 0] == 0.0


@pytest.mark.slow
def test_adaptive_fit_magnitude_is_unbiased_at_10_percent_noise():
    # weights 1/|h| of the noisy data pull the fit's magnitude down by about σ² (1 %
    # at 10 %, measured before the fix); weights from the fit's own magnitude do not
    w = np.logspace(-2, 2, 5000)
    h0 = ct.tf([2.0], [1.0, 1.0])(1j * w)
    data = ho.FrequencyData(w, h0 * _noise(w.size, 0.10, 0))
    fit = adaptive_fit(data)
    hf = data.evaluate(fit.system)[0, 0]
    assert fit.order == 1
    assert abs(np.mean(np.abs(hf) / np.abs(h0)) - 1) < 3e-3


@pytest.mark.slow
@pytest.mark.parametrize(("sigma", "seed", "bound"), [(0.05, 500, 4.5e-3), (0.10, 2000, 9e-3)])
def test_adaptive_fit_keeps_the_flexible_transmissions_order_in_noise(sigma, seed, bound):
    # before: order 6 at 5 % (error 6.6e-3) and order 2 at 10 % (error 0.6), vector
    # fitting stalled at the true order; the oracle maximum-likelihood fit of the true
    # structure (benchmarks/measured_data.py floor_fit) has 3.3e-3 and 6.5e-3 here
    ex = ho.examples.flexible_transmission()
    exact = ex.measured_data(1000)
    data = exact.with_response(exact.siso * _noise(exact.nfreq, sigma, seed))
    fit = adaptive_fit(data)
    assert fit.order == 4
    err = np.sqrt(np.mean(exact.relative_error(fit.system) ** 2))
    assert err < bound


def test_white_tells_noise_from_a_missed_mode():
    # the order scan's whiteness test (issue 21): the fit of the true structure leaves
    # white noise; a fit that misses the second mode leaves a residual with structure
    from hlddc_opt.adaptive import _white

    x = 1j * np.linspace(0.1, 10, 800)
    h = _two_modes(x) * _noise(x.size, 0.02, 3)
    w = 1 / np.abs(h)
    true_poles = np.array([-1.0, -0.2 + 3j, -0.2 - 3j, -0.3 + 2j, -0.3 - 2j])
    assert _white(fit_residues(x, h, w, true_poles), x, h, w)
    assert not _white(fit_residues(x, h, w, true_poles[:3]), x, h, w)
    # on few points the test cannot see a resonance that spans two or three of them:
    # it is not trusted there
    few = slice(None, None, 8)
    fit = fit_residues(x[few], h[few], w[few], true_poles)
    assert not _white(fit, x[few], h[few], w[few])


@pytest.mark.parametrize(
    ("name", "sigma", "seed"), [("flexible_transmission", 0.02, 1), ("dc_motor", 0.05, 7)]
)
def test_the_scan_after_a_white_fit_gives_the_same_fit(monkeypatch, name, sigma, seed):
    # after a fit whose residual is white the scan skips the polish of higher orders
    # (cost); the fit chosen is the one of the scan that polishes every order
    import hlddc_opt.adaptive as adaptive

    exact = getattr(ho.examples, name)().measured_data(600)
    data = exact.with_response(exact.siso * _noise(exact.nfreq, sigma, seed))
    calls = []
    real_varpro = adaptive.varpro_fit

    def counted(*args, **kwargs):
        calls.append(1)
        return real_varpro(*args, **kwargs)

    monkeypatch.setattr(adaptive, "varpro_fit", counted)
    fast = adaptive_fit(data)
    n_fast = len(calls)
    monkeypatch.setattr(adaptive, "_white", lambda *args: False)  # every order polished
    calls.clear()
    full = adaptive_fit(data)
    assert len(calls) > n_fast  # the fast scan did skip some polish
    assert fast.order == full.order
    np.testing.assert_allclose(
        np.sort_complex(ct.poles(fast.system)), np.sort_complex(ct.poles(full.system)), rtol=1e-9
    )
    assert np.min(full.residuals) <= np.min(fast.residuals) <= 1.01 * np.min(full.residuals)


def test_the_scan_with_a_stated_std_or_a_given_order_gives_the_same_fit(monkeypatch):
    # with a std the scan settles only at the stated level (then exact); with an order
    # given it never settles: both as the scan that polishes every order
    import hlddc_opt.adaptive as adaptive

    exact = ho.examples.flexible_transmission().measured_data(400)
    std = np.full(exact.nfreq, 0.02)
    noisy = exact.siso * _noise(exact.nfreq, 0.02, 11)
    data = exact.with_response(noisy, std=std)
    fast_std = adaptive_fit(data)
    fast_order = adaptive_fit(exact.with_response(noisy), order=6)
    monkeypatch.setattr(adaptive, "_settled", lambda *args: False)
    full_std = adaptive_fit(data)
    full_order = adaptive_fit(exact.with_response(noisy), order=6)
    for fast, full in ((fast_std, full_std), (fast_order, full_order)):
        assert fast.order == full.order
        np.testing.assert_array_equal(
            np.sort_complex(ct.poles(fast.system)), np.sort_complex(ct.poles(full.system))
        )
    assert fast_std.noise_level == full_std.noise_level  # the stated level
