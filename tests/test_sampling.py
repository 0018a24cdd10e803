"""Well-conditioned realisations and the discrete plant ``P_d⁻`` (issue 9.4)."""

import functools
import operator

import control as ct
import numpy as np
import pytest
import scipy.linalg as spla
import scipy.signal as sig
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

import hlddc_opt as ho
from hlddc_opt.realization import conditioned_realization

#: frequency responses are compared to the TF's own (python-control, polynomials)
TF_RTOL = 1e-12


def _pade10():
    return ct.tf(*ct.pade(0.5, 10)) * ct.tf([1.0], [1.0, 1.0])


def _pade6_lag():
    return ct.tf(*ct.pade(0.5, 6)) * ct.tf([1.0], [1.0, 1.0])


def _models():
    flex = ho.examples.flexible_transmission()
    return {
        "pade10": _pade10(),
        "flexible plant": flex.plant,  # biproper, non-minimum phase, triple zero at 40
        "flexible reference": flex.reference,  # double pole at -10
        "dc motor": ho.examples.dc_motor().plant,
        "complex zeros, real poles": ct.tf([1.0, 1.0, 4.0], [1.0, 3.0, 2.0]),
        "integrator": ct.tf([2.0, 1.0], [1.0, 1.0, 0.0]),
        "static gain": ct.tf([3.0], [2.0]),
        "discrete controller": flex.hlddc_note,
    }


@pytest.mark.parametrize("name", list(_models()))
def test_realization_keeps_the_transfer_function(name):
    sys = _models()[name]
    a, b, c, d = conditioned_realization(sys)
    if ct.isctime(sys, strict=True):
        x = 1j * np.logspace(-2, 4, 300)
    else:
        x = np.exp(1j * np.linspace(1e-3, np.pi, 300))
    got = np.asarray(ct.ss(a, b, c, d, sys.dt)(x))
    # the controller's pole at z ≈ 1 moves by ~eps in np.roots: 3e-12 at |z − 1| = 1e-3
    rtol = 1e-11 if name == "discrete controller" else TF_RTOL
    assert_allclose(got, np.asarray(sys(x)), rtol=rtol, atol=0)
    # coordinates as small as the poles: ‖A‖ within a small factor of the spectral radius
    rho = np.max(np.abs(np.roots(sys.den[0][0]))) if a.size else 0.0
    assert np.linalg.norm(a, 2) <= 4 * max(rho, 1.0)


def test_companion_form_is_what_breaks():
    # the reason for conditioned_realization: python-control's companion form of a Padé(10)
    # delay plant has ‖A‖ ≈ 1e15, against 109 here for poles of modulus ≤ 35
    P = _pade10()
    assert np.linalg.norm(ct.ss(P).A, 2) > 1e14
    assert np.linalg.norm(conditioned_realization(P)[0], 2) < 150


def test_state_space_is_only_balanced_exactly():
    S = ct.ss(_pade10())  # given as a (badly scaled) state space: keep it, balance it
    a, b, c, d = conditioned_realization(S)
    assert np.linalg.norm(a, 2) < 1e3
    # a diagonal similarity by powers of two: every mantissa is unchanged
    for new, old in ((a, S.A), (b, S.B), (c, S.C), (d, S.D)):
        nz = old != 0
        assert np.array_equal(new != 0, nz)
        assert np.array_equal(np.frexp(new[nz])[0], np.frexp(old[nz])[0])
    x = 1j * np.logspace(-2, 3, 100)
    assert_allclose(np.asarray(ct.ss(a, b, c, d)(x)), np.asarray(S(x)), rtol=TF_RTOL)


def test_mimo_transfer_function_is_realised_minimally():
    # entries sharing a denominator (and integrators): stacked, each pole would appear
    # in every entry; the Kalman reduction keeps the McMillan degree
    G = ct.ss([[-1.0, 0.5], [0.3, -2.0]], np.eye(2), [[1.0, 0.0], [0.0, 2.0]], np.zeros((2, 2)))
    H = ct.tf([[[1.0], [2.0]], [[1.0, 0.0], [1.0]]], [[[1.0, 0.0], [1.0, 0.0]],
              [[1.0, 1.0, 0.0], [1.0, 0.0]]])  # fmt: skip
    x = 1j * np.logspace(-2, 3, 100)
    for sys, degree in ((ct.tf(G), 2), (H, 3)):
        a, b, c, d = conditioned_realization(sys)
        assert a.shape == (degree, degree)
        assert_allclose(np.asarray(ct.ss(a, b, c, d)(x)), np.asarray(sys(x)), rtol=1e-11)
    assert_allclose(np.sort(np.linalg.eigvals(conditioned_realization(ct.tf(G))[0])),
                    np.sort(np.linalg.eigvals(G.A)), rtol=1e-12)  # fmt: skip
    # Padé(6)·lag denominators in every entry: degree 2·6 + 1 (the residue at s = −1 has
    # rank one). The reduction mixes the entries' states, so the roll-off beyond the
    # relative degree is kept only down to ~eps of the entry's peak: compare to the peak
    n6, d6 = (np.asarray(x[0][0]) for x in (_pade6_lag().num, _pade6_lag().den))
    H = ct.tf([[n6, 2 * n6], [[1.0], [1.0, 3.0]]], [[d6, d6], [d6, d6]])
    a, b, c, d = conditioned_realization(H)
    assert a.shape == (13, 13)
    x = 1j * np.logspace(-2, 4, 300)
    want = np.asarray(H(x))
    err = np.abs(np.asarray(ct.ss(a, b, c, d)(x)) - want)
    assert np.max(err / np.max(np.abs(want), axis=-1, keepdims=True)) < 1e-12


def test_realization_errors():
    with pytest.raises(TypeError, match="`sys` must be"):
        conditioned_realization([1.0, 2.0])
    with pytest.raises(ValueError, match="proper"):
        conditioned_realization(ct.tf([1.0, 0.0, 0.0], [1.0, 1.0]))


def _step_by_ivp(plant, times):
    """Continuous step response by solve_ivp on an independent realisation (scipy's
    controller form, balanced), at `times`."""
    a, b, c, d = sig.tf2ss(plant.num[0][0], plant.den[0][0])
    _, (s, _) = spla.matrix_balance(a, permute=False, separate=True)
    a, b, c = a * (s[None, :] / s[:, None]), b / s[:, None], c * s[None, :]
    sol = solve_ivp(lambda _, x: a @ x + b[:, 0], (0.0, times[-1]), np.zeros(a.shape[0]),
                    method="DOP853", rtol=1e-13, atol=1e-15, t_eval=times)  # fmt: skip
    return c[0] @ sol.y + d[0, 0]


def test_discretize_is_the_sampled_step_response():
    # ZOH: under a held unit step, P_d⁻'s output is y(kT⁻) = y(kT) for k ≥ 1, and 0 at
    # k = 0 (the sampler reads just before the hold switches): the biproper flexible plant
    P = _models()["flexible plant"]
    T = 0.02
    tk = np.arange(101) * T
    yd = ct.step_response(ho.discretize(P, T), T=tk).outputs
    yc = _step_by_ivp(P, tk)
    assert yd[0] == 0.0
    assert_allclose(yd[1:], yc[1:], rtol=0, atol=1e-9 * np.max(np.abs(yc)))


def _pade_lag_by_python_control(tau, n):
    """Padé(n)·1/(s+1) as python-control's series of its all-pass sections (each
    ``ct.ss`` of a second-order TF): an independent, well-scaled realisation."""
    p = np.roots(ct.pade(tau, n)[1])
    secs = [ct.ss(ct.tf(np.poly([-q, -np.conj(q)]).real, np.poly([q, np.conj(q)]).real))
            for q in p[p.imag > 0]]  # fmt: skip
    secs += [ct.ss(ct.tf([-1.0, q.real], [1.0, -q.real])) for q in p[p.imag == 0]]
    return functools.reduce(operator.mul, secs) * ct.ss(ct.tf([1.0], [1.0, 1.0]))


@pytest.mark.parametrize("n", [10, 14])
def test_discretize_pade_plant(n):
    # from the companion form the step samples were 1e-8 off at n = 10, 7e-6 at n = 14
    P = ct.tf(*ct.pade(0.5, n)) * ct.tf([1.0], [1.0, 1.0])
    T = 0.1
    tk = np.arange(101) * T
    ref = ct.step_response(ct.c2d(_pade_lag_by_python_control(0.5, n), T), T=tk).outputs
    yd = ct.step_response(ho.discretize(P, T), T=tk).outputs
    assert_allclose(yd, ref, rtol=0, atol=1e-12)


def test_discretize_state_space_and_mimo():
    # a well-conditioned SS plant: P_d⁻ = ct.c2d(., 'zoh') - D(1 - 1/z)
    G = ct.ss([[-1.0, 0.5], [0.3, -2.0]], np.eye(2), [[1.0, 0.0], [0.0, 2.0]], [[0.5, 0], [0, 0]])
    T = 0.2
    z = np.exp(1j * np.linspace(0.05, np.pi, 60))
    exact = np.asarray(ct.c2d(G, T, "zoh")(z)) - np.asarray(G.D)[..., None] * (1 - 1 / z)
    for plant in (G, ct.tf(G)):  # as given, and as a MIMO transfer function
        Pd = ho.discretize(plant, T)
        assert Pd.dt == T
        assert not np.any(Pd.D)  # the sampler reads y(kT⁻): strictly proper
        assert_allclose(np.asarray(Pd(z)), exact, rtol=1e-11)
