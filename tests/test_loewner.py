import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho


def _check_recovers(H, data, rtol):
    dense = ho.FrequencyData.from_model(H, np.linspace(data.omega[0], data.omega[-1], 307))
    assert np.max(dense.relative_error(ho.loewner(data))) < rtol


def test_continuous_strictly_proper_and_order():
    H = ct.tf([1.0, 3.0], [1.0, 2.0, 5.0, 1.0])
    d = ho.FrequencyData.from_model(H, np.logspace(-2, 2, 40))
    fit = ho.Loewner(d).fit()
    assert fit.order == 3
    assert fit.feedthrough_rank == 0
    _check_recovers(H, d, 1e-9)


def test_continuous_biproper_d_term_split(dc):
    # K* of the DC motor: McMillan degree 2 with D = 0.5, so rank[L sL] = 3
    K = ho.ideal_continuous(dc.data_lddc, dc.reference)
    fit = ho.Loewner(K).fit()
    assert (fit.order, fit.rank, fit.mcmillan_degree, fit.feedthrough_rank) == (2, 3, 2, 1)
    assert_allclose(np.asarray(fit.system.D), [[0.5]], rtol=1e-8)
    tf = ho.to_transfer_function(fit.system)
    assert_allclose(tf.num[0][0], [0.5, 6.0, 10.01], rtol=1e-7)
    assert_allclose(tf.den[0][0], [1.0, 2.0, 0.0], atol=1e-7)


def test_discrete_recovery_with_feedthrough():
    H = ct.tf([2.0, -0.3, 0.1], [1.0, -0.5, 0.3], 0.1)
    d = ho.FrequencyData.from_model(H, np.linspace(0.5, 30.0, 30))
    fit = ho.Loewner(d).fit()
    assert fit.order == 2
    assert fit.feedthrough_rank == 1
    assert fit.system.dt == 0.1
    _check_recovers(H, d, 1e-9)


def test_mimo_tangential_with_full_rank_d():
    rng = np.random.default_rng(3)
    A = np.diag([-1.0, -2.0, -5.0, -0.5]) + 0.1 * rng.standard_normal((4, 4))
    G = ct.ss(
        A, rng.standard_normal((4, 2)), rng.standard_normal((2, 4)), [[1.0, 0.5], [0.2, -0.7]]
    )
    d = ho.FrequencyData.from_model(G, np.logspace(-2, 2, 60))
    fit = ho.Loewner(d).fit()
    assert (fit.order, fit.feedthrough_rank) == (4, 2)
    _check_recovers(G, d, 1e-9)


def test_full_order_hybrid_interpolant_reproduces_the_50_points(dc):
    Psi = ho.ideal_discrete(dc.data, dc.reference, dc.sampling_time)
    lw = ho.Loewner(Psi)
    fit = lw.fit()
    assert np.max(Psi.relative_error(fit.system)) < 1e-6
    assert fit.system.dt == dc.sampling_time
    # singular values are kept for diagnostics, decreasing, normalised
    assert fit.singular_values[0] == 1.0
    assert np.all(np.diff(fit.singular_values) <= 0)


def test_order_errors(dc):
    Psi = ho.ideal_discrete(dc.data, dc.reference, dc.sampling_time)
    lw = ho.Loewner(Psi)
    with pytest.raises(ValueError, match="order"):
        lw.fit(0)
    with pytest.raises(ValueError, match="larger than the data allow"):
        lw.fit(60)
    with pytest.raises(TypeError, match="order"):
        lw.fit(2.5)
    with pytest.raises(ValueError, match="tol"):
        lw.fit(tol=0.0)


def test_explicit_order_truncates():
    H = ct.tf([1.0], [1.0, 3.0, 3.0, 1.0])
    d = ho.FrequencyData.from_model(H, np.logspace(-2, 2, 40))
    assert ho.loewner(d, order=2).nstates == 2
