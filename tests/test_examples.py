"""The examples (hlddc_opt.examples): the quadruple tank against Johansson's paper."""

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho
from hlddc_opt.examples import QUADRUPLE_TANK_PARAMETERS

# Johansson (2000): G−(s) as printed, two digits (62.70 is printed 62, 23.89 23, 29.99 30)
PRINTED_GAIN = np.array([[2.6, 1.5], [1.4, 2.8]])
PRINTED_LAGS = [[(62.0,), (23.0, 62.0)], [(30.0, 90.0), (90.0,)]]


def printed_entry(i, j, s):
    lag = np.prod([1.0 + s * t for t in PRINTED_LAGS[i][j]], axis=0)
    return PRINTED_GAIN[i, j] / lag


@pytest.fixture(scope="module")
def tank():
    return ho.examples.quadruple_tank()


def test_time_constants_and_gains_match_the_paper(tank):
    # each entry's poles are −1/T_i: the printed T_i are within 1 s of the computed ones
    for i in range(2):
        for j in range(2):
            g = tank.plant[i, j]
            taus = np.sort(-1.0 / np.real(ct.poles(g)))
            printed = np.sort(PRINTED_LAGS[i][j])
            assert np.all(np.abs(taus - printed) < 1.0), (i, j, taus)
    gains = tank.plant.dcgain()
    assert np.max(np.abs(gains - PRINTED_GAIN)) < 0.05  # 2.61, 1.49, 1.42, 2.84
    # the time constants from T_i = (A_i/a_i) sqrt(2 h_i/g), by hand: 62.70, 90.34, 23.89, 29.99
    par = QUADRUPLE_TANK_PARAMETERS
    T = np.array(par["A"]) / np.array(par["a"]) * np.sqrt(2 * np.array(par["h0"]) / par["g"])
    assert_allclose(T, [62.703, 90.335, 23.890, 29.993], atol=1e-3)


def test_frequency_response_matches_the_printed_matrix(tank):
    w = np.logspace(-4, 1, 200)
    s = 1j * w
    mine = tank.plant(s, squeeze=False)
    for i in range(2):
        for j in range(2):
            printed = printed_entry(i, j, s)
            # the printed digits: gains within 1.3 %, time constants within 3.9 % (23.89
            # printed 23): the high-frequency magnitude of G12 is 5.3 % apart
            assert_allclose(np.abs(mine[i, j]), np.abs(printed), rtol=0.06)
            dphi = np.angle(mine[i, j] / printed, deg=True)
            assert np.max(np.abs(dphi)) < 2.0


def test_minimum_phase_operating_point(tank):
    # det G = (g11 g22 (1 + sT3)(1 + sT4) − g12 g21) / Π(...): its zeros are those of G
    g = tank.plant.dcgain()
    t3 = -1.0 / np.real(ct.poles(tank.plant[0, 1]))
    t3 = t3[np.argmin(np.abs(t3 - 23.9))]
    t4 = -1.0 / np.real(ct.poles(tank.plant[1, 0]))
    t4 = t4[np.argmin(np.abs(t4 - 30.0))]
    num = g[0, 0] * g[1, 1] * np.polymul([t3, 1.0], [t4, 1.0])
    num[-1] -= g[0, 1] * g[1, 0]
    zeros = np.roots(num)
    assert np.all(zeros.real < 0)  # P−: γ1 + γ2 = 1.3 > 1
    assert_allclose(np.sort(zeros.real), [-0.0580, -0.0172], atol=2e-4)
    par = QUADRUPLE_TANK_PARAMETERS
    assert sum(par["gamma"]) > 1


def test_reference_is_diagonal_with_unit_static_gain(tank):
    M = tank.reference
    assert (M.noutputs, M.ninputs) == (2, 2)
    assert_allclose(M.dcgain(), np.eye(2), atol=1e-12)
    w = np.logspace(-3, 1, 50)
    h = M(1j * w, squeeze=False)
    assert np.all(h[0, 1] == 0)
    assert np.all(h[1, 0] == 0)
    assert_allclose(ct.poles(M[0, 0]), [-0.1, -0.1], atol=1e-6)
    assert_allclose(h[0, 0], h[1, 1], rtol=1e-15)


def test_sampling_period_and_grids(tank):
    T = tank.sampling_time
    assert T == 1.0
    assert T in tank.periods
    assert len(tank.periods) == 3
    # a tenth of the reference's time constant (its double pole at -0.1 rad/s)
    tau = 1.0 / np.max(np.abs(ct.poles(tank.reference[0, 0])))
    assert pytest.approx(tau / 10) == T
    assert tank.omega[-1] == pytest.approx(0.95 * np.pi / T)
    d = tank.data
    assert d.shape == (2, 2)
    assert d.nfreq == tank.omega.size
    assert not d.isdiscrete
    assert tank.data_lddc.nfreq == 200
    assert tank.hybrid_grid(0.5)[-1] == pytest.approx(0.95 * np.pi / 0.5)
    assert tank.tustin_note is None
    assert tank.hlddc_note is None


def test_measured_data(tank):
    d = tank.measured_data(300)
    assert d.response.shape == (2, 2, 300)
    assert d.omega[0] == pytest.approx(1e-4)
    assert d.omega[-1] == pytest.approx(1e3)
    assert d.omega[-1] > 100 * np.pi / max(tank.periods)  # far beyond every Nyquist
    assert_allclose(d.response, tank.plant(1j * d.omega, squeeze=False), rtol=1e-14)


@pytest.mark.parametrize("make", [ho.examples.dc_motor, ho.examples.flexible_transmission])
def test_siso_examples_keep_their_printed_controllers(make):
    ex = make()
    assert isinstance(ex.tustin_note, ct.TransferFunction)
    assert isinstance(ex.hlddc_note, ct.TransferFunction)
    assert ex.periods == ()
    assert ex.data.shape == (1, 1)
