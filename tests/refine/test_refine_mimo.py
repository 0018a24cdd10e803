"""MIMO refinement (issue 12): common-denominator structure, its realisation, the
semidefinite loop condition, the convex and nonlinear routes, and an independent check
of ``evaluate`` on a 2 × 2 loop built with python-control.

The plant is the quadruple tank of ``tests/test_mimo.py`` (T = 5 s).
"""

import warnings

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp
from tank_model import G_TF, M_TF, TAU, T, tank_state_space

import hlddc_opt as ho
from hlddc_opt.refine.mimo_problem import (
    MimoStructure,
    MimoTerms,
    StateBasis,
    central_factor,
    parameters_of,
    realize,
    split,
)


@pytest.fixture(scope="module")
def data():
    return ho.FrequencyData.from_model(G_TF, np.logspace(-4, np.log10(40 * np.pi / T), 800))


@pytest.fixture(scope="module")
def convex4(data):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ho.UnstableLoopWarning)
        return ho.design(data, M_TF, T, order=4, method="convex")


# -------------------------------------------------------------------- structure
def test_structure_orders():
    st = MimoStructure.from_order(6, 2, integrator=True)
    assert (st.n_f, st.order, st.n_rows, st.size) == (4, 6, 8, 2 * (8 + 4))
    assert MimoStructure.from_order(5, 2, integrator=True).n_f == 3  # any degree >= p
    assert MimoStructure.from_order(3, 2, integrator=False, strictly_proper=True).n_rows == 3
    with pytest.raises(ValueError, match="no room for the 2 integrators"):
        MimoStructure.from_order(1, 2, integrator=True)


def _random_basis(st: MimoStructure, rng) -> StateBasis:
    a = np.diag(rng.uniform(-0.8, 0.8, st.n_f))
    a[0, 1] = 0.3
    return StateBasis(a, rng.standard_normal((st.n_f, st.p)), 0.95, st.integrator)


@pytest.mark.parametrize("integrator", [True, False])
@pytest.mark.parametrize("strictly_proper", [True, False])
def test_realization_is_n_times_sigma_inverse(integrator, strictly_proper):
    """The block-triangular realisation against N(z) Σ(z)⁻¹ evaluated from the basis."""
    rng = np.random.default_rng(3)
    st = MimoStructure(p=2, n_f=3, integrator=integrator, strictly_proper=strictly_proper)
    basis = _random_basis(st, rng)
    assert_allclose(basis.A @ basis.A.T + basis.B @ basis.B.T, np.eye(3), atol=1e-12)
    x = rng.standard_normal(st.size)
    k = realize(st, basis, x, 0.1)
    assert k.nstates == st.order
    z = np.exp(1j * np.linspace(0.3, 30.0, 17) * 0.1)
    d, cn, cs = split(st, x)
    full = np.hstack([d, cn]) if not strictly_proper else cn
    n = full @ basis.rows(z, not strictly_proper)
    sigma = np.eye(2) + cs @ basis.free(z)
    got = np.moveaxis(k(z, squeeze=False), -1, 0)
    assert_allclose(got, n @ np.linalg.inv(sigma), rtol=1e-10, atol=1e-12)
    poles = np.atleast_1d(ct.poles(k))
    assert np.sum(np.abs(poles - 1.0) < 1e-12) == (2 if integrator else 0)
    free = np.linalg.eigvals(basis.A - basis.B @ cs)
    w = np.linspace(0.05, 3.0, 20)
    zz = np.exp(1j * w * 0.1)
    cf = central_factor(k, w, 0.1, integrator)
    assert_allclose(cf**2, np.prod(1 - free[None, :] / zz[:, None], axis=1), rtol=1e-8)


def test_a_controller_is_exact_in_its_own_basis(data):
    """The Loewner controller (order 6, two integrators): split into its free part and
    integrators, it is N Σ⁻¹ with Σ = I in its basis, to rounding."""
    k = ho.design(data, M_TF, T, order=6, method="loewner").system
    st = MimoStructure.from_order(6, 2, integrator=True)
    basis = StateBasis.from_controller(k, st, 0.999)
    w = np.logspace(-3, np.log10(0.9 * np.pi / T), 60)
    x = parameters_of(st, basis, k, w)
    again = realize(st, basis, x, T)
    assert_allclose(again(np.exp(1j * w * T)), k(np.exp(1j * w * T)), rtol=1e-7, atol=1e-9)


def test_the_two_by_two_hermitian_cone_is_a_lorentz_cone():
    """[[a, b], [b̄, d]] ⪰ 0 ⟺ ‖(2b, a − d)‖ <= a + d: what the convex program imposes."""
    rng = np.random.default_rng(0)
    for _ in range(2000):
        a, d = rng.normal(size=2)
        b = complex(*rng.normal(size=2)) * 0.7
        psd = np.linalg.eigvalsh(np.array([[a, b], [np.conj(b), d]])).min() >= 0
        soc = np.hypot(np.hypot(2 * b.real, 2 * b.imag), a - d) <= a + d
        assert psd == soc


# ---------------------------------------------------------------------- terms
def test_terms_are_the_loop_errors(data):
    """Model matching is T − M with T = (I + P K)⁻¹ P K; the model-matching weight
    gives (I − M) P (K − Ψ) (I − M)."""
    w = np.logspace(-3, np.log10(0.9 * np.pi / T), 30)
    psi, info = ho.ideal_discrete(data, M_TF, T, grid=w, aliasing="auto",
                                  reference_sampling="zoh", full_output=True)  # fmt: skip
    pd = np.moveaxis(info["plant"].response, -1, 0)
    md = np.moveaxis(info["reference"].response, -1, 0)
    rng = np.random.default_rng(1)
    k = rng.standard_normal((w.size, 2, 2)) + 1j * rng.standard_normal((w.size, 2, 2))
    mm = MimoTerms.build("model_matching", "uniform", psi, info["plant"], info["reference"])
    eye = np.eye(2)
    t = np.linalg.solve(eye + pd @ k, pd @ k)
    assert_allclose(mm.residual(k), t - md, rtol=1e-10, atol=1e-12)
    wt = MimoTerms.build("interpolation", "model_matching", psi, info["plant"], info["reference"])
    target = np.moveaxis(psi.response, -1, 0)
    assert_allclose(wt.residual(k), (eye - md) @ pd @ (k - target) @ (eye - md), rtol=1e-12)
    with pytest.raises(ValueError, match="SISO for now"):
        MimoTerms.build("tracking", "uniform", psi, info["plant"], info["reference"])


# ------------------------------------------------------------------ refinement
@pytest.mark.slow
def test_convex_refinement_at_order_four(data, convex4):
    res = convex4
    k = res.controller
    assert isinstance(k, ct.StateSpace)
    assert k is res.system
    assert (k.noutputs, k.ninputs, k.nstates, k.dt) == (2, 2, 4, T)
    ref = res.refinement
    assert ref.final_objective < 0.9 * ref.initial_objective
    poles = np.atleast_1d(ct.poles(k))
    assert np.sum(np.abs(poles - 1.0) < 1e-12) == 2  # one integrator per channel
    free = poles[np.abs(poles - 1.0) >= 1e-12]
    assert np.max(np.abs(free)) <= ref.stability_radius * (1 + 1e-9)
    assert res.loop_check.stable
    assert not res.loop_check.approximate
    assert "det(I + L)" in ref.guarantees["loop"]
    ev = ho.evaluate(G_TF, M_TF, k, t_final=600.0)
    assert ev.stable
    assert ev.ise < 0.5 * ho.evaluate(G_TF, M_TF, res.loewner.system, t_final=600.0).ise


@pytest.mark.slow
def test_odd_order_refinement(data):
    """Any McMillan degree: order 3 (one free pole and two integrators)."""
    res = ho.design(data, M_TF, T, order=3, method="convex")
    assert res.system.nstates == 3
    assert res.loop_check.stable
    assert res.refinement.final_objective < res.refinement.initial_objective


@pytest.mark.slow
def test_nonlinear_is_no_worse_than_convex(data, convex4):
    res = ho.design(data, M_TF, T, order=4, method="nonlinear")
    assert isinstance(res.controller, ct.StateSpace)
    assert res.controller.nstates == 4
    ref = res.refinement
    assert ref.solver == "CLARABEL+IPOPT"
    assert ref.final_objective <= convex4.refinement.final_objective * (1 + 1e-9)
    assert res.loop_check.stable
    assert ho.evaluate(G_TF, M_TF, res.controller, t_final=600.0).stable


@pytest.mark.slow
def test_an_exact_start_is_kept(data):
    """At the ideal controller's own order the Loewner fit is exact: the refinement
    cannot improve on it and says so, returning it unchanged."""
    with pytest.warns(ho.RefinementWarning, match="did not improve"):
        res = ho.design(data, M_TF, T, order=6, method="convex")
    assert res.refinement.final_objective <= res.refinement.initial_objective
    assert res.loop_check.stable


@pytest.mark.slow
def test_model_matching_objective_and_default_choice(data):
    res = ho.design(data, M_TF, T, order=4)
    assert res.method == "convex"
    assert res.options["weight"] == "model_matching"
    mm = ho.design(data, M_TF, T, order=4, method="convex", objective="model_matching")
    assert mm.refinement.final_objective <= mm.refinement.initial_objective
    assert mm.loop_check.stable


@pytest.mark.slow
def test_mimo_refinement_errors(data):
    with pytest.raises(ValueError, match="cannot hold the 1 integrator"):
        ho.design(data, M_TF, T, order=1, method="convex")
    with pytest.raises(ValueError, match="SISO for now"):
        ho.design(data, M_TF, T, order=4, method="convex", objective="tracking")
    with pytest.raises(ValueError, match="MIMO controller"):
        ho.design(data, M_TF, T, order=4, method="convex", weight=np.ones(10))


# ---------------------------------------------------- evaluate, independently
def test_evaluate_mimo_against_python_control_and_a_fine_simulation():
    """A diagonal PI loop on the tanks: the sampled outputs against python-control's
    discrete feedback of c2d(P), and the ISE against scipy's solve_ivp."""
    kp, ki = 3.0, 0.1
    k = ct.ss(np.eye(2), np.eye(2), ki * T * np.eye(2), kp * np.eye(2), T)
    ev = ho.evaluate(G_TF, M_TF, k, t_final=400.0)
    assert ev.stable
    pd = ct.c2d(tank_state_space(), T, "zoh")
    loop = ct.feedback(pd * k, np.eye(2))
    steps = round(400.0 / T) + 1
    n = ev.y_samples.shape[-1]
    resp = ct.step_response(loop, T * np.arange(min(n, steps)))
    y = np.asarray(resp.outputs)  # (outputs, inputs, time)
    assert_allclose(ev.y_samples[:, :, : y.shape[-1]], y, atol=1e-9)
    # ISE of channel j stepped: the continuous plant under the held controls, interval
    # by interval, against the reference's own continuous step response
    plant = tank_state_space()
    mref = ct.ss(ct.tf([1.0], [TAU**2, 2 * TAU, 1.0]))
    am, bm, cmr = (np.asarray(v) for v in (mref.A, mref.B, mref.C))
    nm = am.shape[0]
    u = ev.u_samples
    total = 0.0
    for j in range(2):
        state = np.zeros(4 + nm + 1)
        for kk in range(u.shape[-1] - 1):

            def rhs(_, s, j=j, uk=u[:, j, kk]):
                x, xm = s[:4], s[4 : 4 + nm]
                e = plant.C @ x - np.eye(2)[:, j] * (cmr @ xm).item()
                return np.concatenate([plant.A @ x + plant.B @ uk, am @ xm + bm[:, 0], [e @ e]])

            state = solve_ivp(rhs, (kk * T, (kk + 1) * T), state, rtol=1e-11, atol=1e-14).y[:, -1]
        total += state[-1]
    horizon = T * (u.shape[-1] - 1)
    assert horizon >= 400.0 - T
    assert_allclose(ev.ise, total, rtol=1e-4)
