import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho
from hlddc_opt.reduction import hankel_singular_values


def _bilinear_to_continuous(A, B, C, D):
    """Inverse Cayley transform (T = 2): preserves the Hankel singular values."""
    n = A.shape[0]
    inv = np.linalg.inv(np.eye(n) + A)
    Ac = (A - np.eye(n)) @ inv
    Bc = np.sqrt(2) * inv @ B
    Cc = np.sqrt(2) * C @ inv
    return Ac, Bc, Cc


def test_discrete_hsv_match_continuous_counterpart(rng):
    q, _ = np.linalg.qr(rng.standard_normal((6, 6)))
    A = q @ np.diag([0.9, -0.7, 0.5, 0.3, -0.2, 0.1]) @ q.T
    B, C = rng.standard_normal((6, 1)), rng.standard_normal((1, 6))
    hd = hankel_singular_values(ct.ss(A, B, C, np.zeros((1, 1)), 1.0))
    Ac, Bc, Cc = _bilinear_to_continuous(A, B, C, np.zeros((1, 1)))
    hc = hankel_singular_values(ct.ss(Ac, Bc, Cc, np.zeros((1, 1))))
    assert_allclose(hd, hc, rtol=1e-8)


def test_discrete_truncation_keeps_dt_integrator_and_bound():
    T = 0.1
    Gs = ct.ss(ct.c2d(ct.tf([1.0, 2.0], [1.0, 3.0, 3.0, 1.0]) * ct.tf([1.0], [1.0, 10.0]), T))
    G = Gs * ct.ss(ct.tf([1.0], [1.0, -1.0], T))
    red = ho.balanced_truncation(G, 3)
    assert red.system.dt == T
    assert red.order == 3
    assert red.n_marginal == 1
    assert np.any(np.isclose(np.asarray(ct.poles(red.system)), 1.0, atol=1e-9))
    # H∞ error of the stable part against the bound 2 Σ tail, on a dense circle grid
    z = np.exp(1j * np.linspace(1e-3, np.pi, 2000) * 1.0)
    diff = np.abs(np.asarray(G(z)) - np.asarray(red.system(z))) * np.abs(z - 1)
    # (multiplying by |z - 1| removes the integrator; the stable-part error is bounded
    # by the bound times the |z-1|-weighted gain, <= 2 on the circle)
    assert np.max(diff) <= 2 * red.error_bound + 1e-9


def test_continuous_truncation_matches_python_control_hsv():
    G = ct.ss(ct.tf([1.0, 2.0], [1.0, 3.0, 3.0, 1.0]) * ct.tf([3.0], [1.0, 10.0]))
    red = ho.balanced_truncation(G, 2)
    A, B, C = (np.asarray(x) for x in (G.A, G.B, G.C))
    # independent: eigenvalues of P Q
    import scipy.linalg as spla

    P = spla.solve_continuous_lyapunov(A, -B @ B.T)
    Q = spla.solve_continuous_lyapunov(A.T, -C.T @ C)
    ref = np.sort(np.sqrt(np.abs(np.linalg.eigvals(P @ Q))))[::-1]
    assert_allclose(red.hankel_singular_values, ref, rtol=1e-8)
    w = np.logspace(-2, 2, 400)
    err = np.max(np.abs(np.asarray(G(1j * w)) - np.asarray(red.system(1j * w))))
    assert err <= red.error_bound + 1e-12


def test_reduction_input_errors():
    G = ct.ss(ct.tf([1.0], [1.0, -2.0], 1.0))
    with pytest.raises(ValueError, match="stable_projection"):
        ho.balanced_truncation(G, 1)
    H = ct.ss(ct.tf([1.0], [1.0, -1.0], 1.0) * ct.tf([1.0], [1.0, -0.5], 1.0))
    double_integrator = ct.ss(ct.tf([1.0], [1.0, -2.0, 1.0], 1.0))
    with pytest.raises(ValueError, match="smaller than the 2 marginal"):
        ho.balanced_truncation(double_integrator, 1)
    with pytest.raises(ValueError, match="order"):
        ho.balanced_truncation(H, 0)
