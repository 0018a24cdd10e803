import control as ct
import numpy as np
from numpy.testing import assert_allclose

import hlddc_opt as ho


def _l2_causal_projection(H, n_fft=4096):
    """Independent reference: Fourier coefficients k >= 0 of H on the unit circle."""
    z = np.exp(2j * np.pi * np.arange(n_fft) / n_fft)
    h = np.asarray(H(z))
    c = np.fft.ifft(h)  # h(z) = Σ c_k z^{-k}: c_k = (1/N) Σ_n h(z_n) z_n^k
    return c


def test_discrete_projection_keeps_the_causal_constant():
    T = 1.0
    H = (
        ct.tf([1.0, 0.5], [1.0, 0.0], T)
        + ct.tf([2.0], [1.0, -0.4], T)
        + ct.tf([3.0], [1.0, -2.5], T)
    )
    res = ho.stable_projection(ct.ss(H))
    assert_allclose(res.unstable_poles, [2.5])
    # causal constant of 3/(z - 2.5) is -3/2.5
    assert_allclose(res.causal_constant, [[-3.0 / 2.5]])
    # the result equals the L2 projection onto causal functions: compare Fourier coefficients
    c_ref = _l2_causal_projection(H)
    c_out = _l2_causal_projection(res.system)
    n = c_ref.size
    causal = np.arange(n) < n // 2  # coefficients of z^{-k}, k >= 0
    assert_allclose(c_out[causal], c_ref[causal], atol=1e-10)
    assert np.all(np.abs(c_out[~causal]) < 1e-10)


def test_continuous_projection_drops_antistable_part():
    H = ct.tf([1.0], [1.0, 2.0]) + ct.tf([5.0], [1.0, -3.0]) + ct.tf([0.7], [1.0])
    res = ho.stable_projection(ct.ss(H))
    assert_allclose(res.unstable_poles, [3.0])
    assert_allclose(res.causal_constant, [[0.0]])
    expect = ct.tf([1.0], [1.0, 2.0]) + ct.tf([0.7], [1.0])
    w = np.logspace(-2, 2, 50)
    assert_allclose(res.system(1j * w), expect(1j * w), rtol=1e-10)


def test_marginal_integrator_kept_and_snapped():
    T = 0.5
    H = ct.tf([1.0], [1.0, -(1 - 3e-7)], T) * ct.tf([1.0, 0.2], [1.0, -0.3], T)
    res = ho.stable_projection(ct.ss(H))
    assert res.unstable_poles.size == 0
    assert res.snapped
    assert res.snapped[0][1] == 1.0
    assert np.any(np.asarray(ct.poles(res.system)) == 1.0)
    # without keep_marginal the pole is treated as outside the stable set
    res2 = ho.stable_projection(ct.ss(H), keep_marginal=False)
    assert res2.unstable_poles.size == 1


def test_projection_error_reported(dc):
    Psi = ho.ideal_discrete(dc.data, dc.reference, dc.sampling_time)
    fit = ho.Loewner(Psi).fit()
    res = ho.stable_projection(fit.system, data=Psi)
    assert res.error.shape == (Psi.nfreq,)
    assert np.max(res.error_before) < 1e-6
    # the note: the stable projection costs up to ~30 % of accuracy on these data
    assert 0.1 < res.max_error < 0.5
    assert ho.pole_radius(res.system) <= 1.0
