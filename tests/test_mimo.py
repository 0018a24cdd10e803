"""Square MIMO plants through the targets, the tangential Loewner fit, the note's route,
the baselines, ``design(method="loewner")`` and the data-based loop check.

The test plant is Johansson's quadruple tank at its minimum-phase operating point
(IEEE TCST 2000), ``G(s) = [[2.6/(1+62s), 1.5/((1+23s)(1+62s))],
[1.4/((1+30s)(1+90s)), 2.8/(1+90s)]]``, with the reference ``M = diag(1/(1+30s)²)``.
Independent references are computed here from a state space of the tanks written by
hand (the four levels), discretised by python-control's ``c2d``.
"""

import warnings

import control as ct
import numpy as np
import pytest
import scipy.linalg as spla
from numpy.testing import assert_allclose
from scipy.integrate import quad_vec
from tank_model import G_TF, M_TF, TAU, T, tank_state_space

import hlddc_opt as ho
from hlddc_opt.analysis.sampled import closed_loop
from hlddc_opt.ideal import model_matching_controller
from hlddc_opt.interpolation import DIRECTIONS
from hlddc_opt.route import loewner_route


def reference_state_space() -> ct.StateSpace:
    """diag(1/(1+τs)²) as two SISO state spaces side by side."""
    siso = ct.ss(ct.tf([1.0], [TAU**2, 2 * TAU, 1.0]))
    return ct.append(siso, siso)


def full_reference() -> tuple[ct.TransferFunction, ct.StateSpace]:
    """A full 2 × 2 reference with M(0) = I, as a TF and as a state space assembled from
    its four SISO entries (no MIMO conversion)."""
    entries = [
        [ct.tf([1.0], [TAU**2, 2 * TAU, 1.0]), ct.tf([0.2, 0.0], [600.0, 50.0, 1.0])],
        [ct.tf([-0.1, 0.0], [400.0, 40.0, 1.0]), ct.tf([1.0], [400.0, 40.0, 1.0])],
    ]
    tf = ct.tf(
        [[list(e.num[0][0]) for e in row] for row in entries],
        [[list(e.den[0][0]) for e in row] for row in entries],
    )
    blocks = ct.append(*(ct.ss(e) for row in entries for e in row))
    mix_out = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0]])
    mix_in = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    a, b, c, d = (np.asarray(x) for x in (blocks.A, blocks.B, blocks.C, blocks.D))
    return tf, ct.ss(a, b @ mix_in, mix_out @ c, mix_out @ d @ mix_in)


@pytest.fixture(scope="module")
def data():
    return ho.FrequencyData.from_model(G_TF, np.logspace(-4, np.log10(40 * np.pi / T), 800))


@pytest.fixture(scope="module")
def grid():
    return np.logspace(-4, np.log10(0.95 * np.pi / T), 200)


@pytest.fixture(scope="module")
def exact_target(data, grid):
    return ho.ideal_discrete(data, M_TF, T, grid=grid, aliasing="auto", reference_sampling="zoh")


def model_target(omega: np.ndarray) -> np.ndarray:
    """(P_d)⁻¹ M_d (I − M_d)⁻¹ from the hand-written tanks and python-control's c2d."""
    z = np.exp(1j * omega * T)
    pd = ct.c2d(tank_state_space(), T, "zoh")(z, squeeze=False)
    md_siso = ct.c2d(ct.tf([1.0], [TAU**2, 2 * TAU, 1.0]), T, "zoh")(z)
    md = np.zeros((2, 2, omega.size), dtype=complex)
    md[0, 0] = md[1, 1] = md_siso
    return model_matching_controller(np.asarray(pd), md, omega)


def square_error_match(call):
    with pytest.raises(ValueError, match="square plants are required"):
        call()


# ------------------------------------------------------------------------------ targets
def test_non_square_data_are_refused_everywhere():
    w = np.logspace(-3, 1, 40)
    wide = ho.FrequencyData(w, np.ones((2, 3, w.size)) / (1 + 1j * w))
    m2 = ct.tf([[[1.0], [0.0]], [[0.0], [1.0]]], [[[1.0, 1.0], [1.0]], [[1.0], [1.0, 1.0]]])
    k = ct.ss(np.eye(2), np.eye(2), np.ones((3, 2)), np.zeros((3, 2)), 0.5)
    square_error_match(lambda: ho.ideal_continuous(wide, m2))
    square_error_match(lambda: ho.ideal_discrete(wide, m2, 0.5))
    square_error_match(lambda: ho.integral_action(m2, wide))
    square_error_match(lambda: ho.plant_integrators(wide))
    square_error_match(lambda: ho.design(wide, m2, 0.5, method="loewner"))
    square_error_match(lambda: ho.design_lddc(wide, m2))
    square_error_match(lambda: ho.tustin_baseline(wide, m2, 0.5))
    square_error_match(lambda: ho.loop_check(wide, k))


def test_exact_target_equals_the_model_based_ideal_controller(exact_target, grid):
    # aliasing sum of the data and ZOH-sampled reference against c2d of the
    # hand-written tanks: the same K_d = (P_d⁻)⁻¹ M_d (I − M_d)⁻¹, to the sum's accuracy
    ref = model_target(grid)
    err = np.max(np.abs(exact_target.response - ref)) / np.max(np.abs(ref))
    assert err < 1e-8
    assert exact_target.shape == (2, 2)
    assert exact_target.sampling_time == T


def test_note_target_is_the_formula_with_matrix_products(data, grid):
    psi = ho.ideal_discrete(data, M_TF, T, grid=grid)
    pr = G_TF(1j * grid, squeeze=False) * ho.holder(1j * grid, T)
    m = M_TF(1j * grid, squeeze=False)
    for i in (0, 57, 199):
        want = np.linalg.inv(pr[..., i]) @ m[..., i] @ np.linalg.inv(np.eye(2) - m[..., i])
        assert_allclose(psi.response[..., i], want, rtol=1e-10)
    kc = ho.ideal_continuous(data, M_TF)
    i = 100
    pj, mj = G_TF(1j * data.omega[i]), M_TF(1j * data.omega[i])
    want = np.linalg.solve(pj, mj) @ np.linalg.inv(np.eye(2) - mj)
    assert_allclose(kc.response[..., i], want, rtol=1e-10)


@pytest.mark.parametrize("reference", ["diagonal", "full"])
def test_transfer_function_and_state_space_references_give_one_target(data, grid, reference):
    if reference == "diagonal":
        tf, ss = M_TF, reference_state_space()
    else:
        tf, ss = full_reference()
    kw = {"grid": grid, "aliasing": "auto", "reference_sampling": "zoh"}
    a = ho.ideal_discrete(data, tf, T, **kw)
    b = ho.ideal_discrete(data, ss, T, **kw)
    assert_allclose(a.response, b.response, rtol=1e-9, atol=1e-12 * np.max(np.abs(a.response)))
    note_a = ho.ideal_discrete(data, tf, T, grid=grid)
    note_b = ho.ideal_discrete(data, ss, T, grid=grid)
    assert_allclose(note_a.response, note_b.response, rtol=1e-10)


@pytest.mark.slow
def test_the_exact_design_matches_the_reference_at_the_sampling_instants(data):
    res = ho.design(data, M_TF, T, method="loewner")
    ev = ho.evaluate(G_TF, M_TF, res.controller, t_final=400.0)
    # the reference's step at the instants, from python-control (the ZOH of a step is exact)
    k = ev.t_samples.size
    step = ct.step_response(ct.c2d(ct.tf([1.0], [TAU**2, 2 * TAU, 1.0]), T, "zoh"), T * k)
    y_ref = np.asarray(step.outputs).ravel()[:k]
    assert_allclose(ev.y_samples[0, 0], y_ref, atol=1e-6)
    assert_allclose(ev.y_samples[1, 1], y_ref, atol=1e-6)
    assert np.max(np.abs(ev.y_samples[0, 1])) < 1e-6  # no interaction at the instants
    assert np.max(np.abs(ev.y_samples[1, 0])) < 1e-6


# ----------------------------------------------------------------------- integral action
def test_integral_action_mimo_structure(data):
    act = ho.integral_action(M_TF, data)
    assert (act.count, act.channels, act.states, act.reference_zeros) == (1, 2, 2, 1)
    assert act.plant_integrators == 0
    assert ho.integral_action(reference_state_space(), data).count == 1
    assert ho.integral_action(full_reference()[1], data).states == 2
    assert ho.integral_action(0.5 * M_TF, data).count == 0  # M(0) = I/2: none asked
    # a type-2 reference (1 − M = O(s²) on both channels): two integrators per channel
    m2 = ct.tf([[[60.0, 1.0], [0.0]], [[0.0], [60.0, 1.0]]], M_TF.den)
    assert ho.integral_action(m2, data).count == 2
    assert ho.plant_integrators(data) == 0


def test_integral_action_mimo_plant_integrators_and_mixed_structures(data):
    w = data.omega
    integ = ct.ss(np.zeros((2, 2)), np.eye(2), np.eye(2), np.zeros((2, 2)))
    both = ho.FrequencyData.from_model(tank_state_space() * integ, w)
    assert ho.plant_integrators(both) == 2  # one per channel, counted with multiplicity
    act = ho.integral_action(M_TF, both)
    assert (act.count, act.plant_integrators) == (0, 1)
    one = ct.tf([[[1.0], [0.0]], [[0.0], [1.0]]], [[[1.0, 0.0], [1.0]], [[1.0], [1.0, 1.0]]])
    assert ho.plant_integrators(ho.FrequencyData.from_model(one, w)) == 1
    with pytest.raises(ValueError, match="integrates in some directions only"):
        ho.integral_action(M_TF, ho.FrequencyData.from_model(one, w))
    half = ct.tf([[[1.0], [0.0]], [[0.0], [0.9]]], M_TF.den)
    with pytest.raises(ValueError, match="M\\(0\\) = I in some directions only"):
        ho.integral_action(half, data)
    mixed = ct.tf([[[60.0, 1.0], [0.0]], [[0.0], [1.0]]], M_TF.den)
    with pytest.raises(ValueError, match="N\\(0\\) singular"):
        ho.integral_action(mixed, data)


# ----------------------------------------------------------------- tangential Loewner
def _random_discrete(seed: int, order: int = 5) -> ct.StateSpace:
    rng = np.random.default_rng(seed)
    poles = rng.uniform(0.2, 0.9, order) * np.exp(1j * rng.uniform(-0.3, 0.3, order))
    a = (
        np.diag(poles.real)
        + np.diag(np.abs(poles.imag[:-1]), 1)
        - np.diag(np.abs(poles.imag[:-1]), -1)
    )
    return ct.ss(a, rng.standard_normal((order, 2)), rng.standard_normal((2, order)),
                 rng.standard_normal((2, 2)), 0.1)  # fmt: skip


@pytest.mark.parametrize("directions", [d for d in DIRECTIONS if d != "dominant"])
def test_every_basis_of_directions_recovers_a_mimo_model(directions):
    H = _random_discrete(1)
    data = ho.FrequencyData.from_model(H, np.linspace(0.05, 30.0, 60))
    fit = ho.Loewner(data, directions=directions).fit(tol=1e-9)
    assert (fit.order, fit.feedthrough_rank) == (5, 2)
    held = ho.FrequencyData.from_model(H, np.linspace(0.07, 31.0, 307))
    assert np.max(held.relative_error(fit.system)) < 1e-8


def test_dominant_directions_alone_miss_the_weak_direction():
    # a 2 × 2 model whose two directions have their own dynamics, one 10× weaker
    # everywhere: the first singular vectors alone see the strong one only, cycling
    # through a basis sees both
    q1 = np.linalg.qr(np.random.default_rng(2).standard_normal((2, 2)))[0]
    q2 = np.linalg.qr(np.random.default_rng(3).standard_normal((2, 2)))[0]
    strong = ct.ss(ct.tf([1.0, 0.2], [1.0, -1.2, 0.5], 0.1))
    weak = ct.ss(ct.tf([0.1, 0.0], [1.0, 0.4], 0.1))
    H = (
        ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), q1, 0.1)
        * ct.append(strong, weak)
        * ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), q2, 0.1)
    )
    data = ho.FrequencyData.from_model(H, np.linspace(0.05, 30.0, 40))
    held = ho.FrequencyData.from_model(H, np.linspace(0.07, 31.0, 200))
    good = ho.Loewner(data, directions="svd").fit(tol=1e-9)
    bad = ho.Loewner(data, directions="dominant").fit(tol=1e-9)
    assert np.max(held.relative_error(good.system)) < 1e-8
    assert np.max(held.relative_error(bad.system)) > 1e3 * np.max(held.relative_error(good.system))


def test_svd_directions_are_invariant_under_unitary_coordinates():
    H = _random_discrete(3)
    w = np.linspace(0.05, 30.0, 50)
    data = ho.FrequencyData.from_model(H, w)
    qo = np.linalg.qr(np.random.default_rng(4).standard_normal((2, 2)))[0]
    qi = np.linalg.qr(np.random.default_rng(5).standard_normal((2, 2)))[0]
    rotated = data.with_response(np.einsum("ij,jkn,lk->iln", qo, data.response, qi))
    a, b = ho.Loewner(data), ho.Loewner(rotated)
    assert a.directions == "svd"
    assert_allclose(b.singular_values[:12], a.singular_values[:12], rtol=1e-9, atol=1e-14)
    ka, kb = a.fit(tol=1e-9).system, b.fit(tol=1e-9).system
    pts = np.exp(1j * np.linspace(0.1, 3.0, 40))
    want = np.einsum("ij,jkn,lk->iln", qo, ka(pts, squeeze=False), qi)
    assert_allclose(kb(pts, squeeze=False), want, rtol=1e-8, atol=1e-10)


def test_siso_ignores_directions():
    H = ct.tf([2.0, -0.3, 0.1], [1.0, -0.5, 0.3], 0.1)
    d = ho.FrequencyData.from_model(H, np.linspace(0.5, 30.0, 30))
    ref = ho.Loewner(d)
    for kind in DIRECTIONS:
        other = ho.Loewner(d, directions=kind)
        assert np.array_equal(other.L, ref.L)
        assert np.array_equal(other.sL, ref.sL)
    with pytest.raises(ValueError, match="directions"):
        ho.Loewner(d, directions="eigen")


def test_gap_rule_reads_the_true_order_of_the_exact_target(exact_target):
    z = exact_target.points
    factored = exact_target.with_response(exact_target.response * (1 - 1 / z))
    lw = ho.Loewner(factored)
    by_tol, by_gap = lw.fit(tol=1e-10), lw.fit(tol=1e-10, order_rule="gap")
    # the target is computed to ~1e-10: "tol" reads its floor, the gap reads 6 + rank-2 D
    assert (by_gap.order, by_gap.feedthrough_rank) == (6, 2)
    assert by_tol.order > 6
    assert by_gap.e_condition < 1e3 < by_tol.e_condition
    assert np.max(factored.relative_error(by_gap.system)) < 1e-6
    assert np.max(np.abs(np.linalg.eigvals(by_gap.system.A))) < 1
    with pytest.raises(ValueError, match="order_rule"):
        lw.fit(order_rule="largest")


# ------------------------------------------------------------------------------ route
def test_route_keeps_one_exact_integrator_per_channel(exact_target):
    route = loewner_route(exact_target, None, tol=1e-10, integrators=1)
    k = route.system
    eig = np.linalg.eigvals(np.asarray(k.A))
    assert np.sum(eig == 1.0) == 2  # exactly at 1, one per channel
    assert np.max(np.abs(eig[eig != 1.0])) < 1
    assert np.max(exact_target.relative_error(k)) < 1e-6
    red = loewner_route(exact_target, 6, tol=1e-10, integrators=1)
    assert red.system.nstates == 6
    assert red.reduction.n_marginal == 2
    assert np.max(exact_target.relative_error(red.system)) < 1e-6
    # (1 − z⁻¹) K near z = 1 is finite and invertible: the integrators are real
    near = np.exp(1j * 1e-7)
    assert np.linalg.cond((1 - 1 / near) * k(near)) < 1e3
    with pytest.raises(ValueError, match="order >= 2"):
        loewner_route(exact_target, 1, tol=1e-10, integrators=1)


def _modal_projection(sys: ct.StateSpace, pts: np.ndarray) -> np.ndarray:
    """Independent stable projection from an eigendecomposition:
    D + Σ_{|p|<1} R_k/(z − p_k) + Σ_{|p|>1} (−R_k/p_k), R_k = C v_k w_kᵀ B."""
    a, b, c, d = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    lam, v = np.linalg.eig(a)
    w = np.linalg.inv(v)
    out = np.broadcast_to(d[..., None], (*d.shape, pts.size)).astype(complex)
    for k, p in enumerate(lam):
        r = np.outer(c @ v[:, k], w[k] @ b)
        out = out + (r[..., None] / (pts - p) if abs(p) < 1 else -r[..., None] / p)
    return out


def test_stable_projection_mimo_against_a_modal_computation():
    rng = np.random.default_rng(7)
    poles = np.array([0.5, -0.3, 0.8, 1.6, -2.5, 3.0])
    v = rng.standard_normal((6, 6))
    a = v @ np.diag(poles) @ np.linalg.inv(v)
    sys = ct.ss(a, rng.standard_normal((6, 3)), rng.standard_normal((2, 6)),
                rng.standard_normal((2, 3)), 1.0)  # fmt: skip
    res = ho.stable_projection(sys)
    assert_allclose(np.sort(res.unstable_poles.real), [-2.5, 1.6, 3.0], rtol=1e-9)
    pts = np.exp(1j * np.linspace(0.01, 3.1, 50))
    assert_allclose(res.system(pts, squeeze=False), _modal_projection(sys, pts), rtol=1e-9)
    # the additive decomposition: kept part + removed part (less its constant) = model
    a_, b_, c_ = (np.asarray(x) for x in (sys.A, sys.B, sys.C))
    lam, vv = np.linalg.eig(a_)
    ww = np.linalg.inv(vv)
    removed = sum(
        np.outer(c_ @ vv[:, k], ww[k] @ b_)[..., None] * (1 / (pts - p) + 1 / p)
        for k, p in enumerate(lam)
        if abs(p) > 1
    )
    assert_allclose(res.system(pts, squeeze=False) + removed, sys(pts, squeeze=False), rtol=1e-9)
    const = -sum(np.outer(c_ @ vv[:, k], ww[k] @ b_) / p for k, p in enumerate(lam) if abs(p) > 1)
    assert_allclose(res.causal_constant, const.real, atol=1e-10)


def test_stable_projection_accepts_a_mimo_transfer_function():
    k = ct.tf([[[1.0, 0.2], [0.5]], [[0.1], [1.0, -0.4]]],
              [[[1.0, -1.5], [1.0, 0.3]], [[1.0, 0.3], [1.0, -0.2]]], 1.0)  # fmt: skip
    res = ho.stable_projection(k)
    assert_allclose(res.unstable_poles, [1.5], rtol=1e-9)
    assert res.system.noutputs == res.system.ninputs == 2


def test_hankel_singular_values_mimo_against_gramian_series():
    sys = _random_discrete(8, order=6)
    a, b, c = (np.asarray(x) for x in (sys.A, sys.B, sys.C))
    # Gramians as truncated sums Σ A^k B Bᵀ (Aᵀ)^k (spectral radius 0.9: 600 terms)
    p = np.zeros((6, 6))
    q = np.zeros((6, 6))
    ak = np.eye(6)
    for _ in range(600):
        p += ak @ b @ b.T @ ak.T
        q += ak.T @ c.T @ c @ ak
        ak = ak @ a
    want = np.sort(np.sqrt(np.abs(np.linalg.eigvals(p @ q))))[::-1]
    assert_allclose(ho.hankel_singular_values(sys), want, rtol=1e-8)
    # continuous MIMO: Gramians by quadrature of e^{At} B Bᵀ e^{Aᵀt}, not Lyapunov
    ac = np.diag([-1.0, -2.0, -5.0, -0.5]) + 0.1 * np.random.default_rng(9).standard_normal((4, 4))
    bc, cc = np.ones((4, 2)) * [1.0, -0.5], np.arange(8.0).reshape(2, 4) / 8

    def gram(a, bb):
        return quad_vec(lambda t: spla.expm(a * t) @ bb @ spla.expm(a.T * t), 0, np.inf,
                        epsrel=1e-11)[0]  # fmt: skip

    pc, qc = gram(ac, bc @ bc.T), gram(ac.T, cc.T @ cc)
    want = np.sort(np.sqrt(np.abs(np.linalg.eigvals(pc @ qc))))[::-1]
    hsv = ho.hankel_singular_values(ct.ss(ac, bc, cc, np.zeros((2, 2))))
    assert_allclose(hsv, want, rtol=1e-6)


def test_balanced_truncation_mimo_keeps_the_integrators_and_the_bound():
    stable = _random_discrete(10, order=6)
    integ = ct.ss(np.eye(2), np.eye(2), np.eye(2), np.eye(2), 0.1)  # z/(z − 1) I
    sys = stable * integ
    red = ho.balanced_truncation(sys, 5, marginal_tol=1e-12)
    assert (red.order, red.n_marginal) == (5, 2)
    assert np.sum(np.abs(np.linalg.eigvals(np.asarray(red.system.A)) - 1) < 1e-12) == 2
    # H∞ bound on the stable part: compare the two with the integrators divided out
    pts = np.exp(1j * np.linspace(1e-3, np.pi, 2000))
    f = (1 - 1 / pts)[None, None, :]
    diff = (red.system(pts, squeeze=False) - sys(pts, squeeze=False)) * f
    peak = np.max(np.linalg.norm(np.moveaxis(diff, -1, 0), 2, axis=(1, 2)))
    assert peak <= red.error_bound * (1 + 1e-6)
    assert red.error_bound > 0


# ------------------------------------------------------------------ baselines, design
def test_lddc_and_tustin_return_two_by_two_controllers(data):
    thin = data.thin(300)
    kc = ho.design_lddc(thin, M_TF)
    assert isinstance(kc, ct.StateSpace)
    assert (kc.noutputs, kc.ninputs) == (2, 2)
    kstar = ho.ideal_continuous(thin, M_TF)
    assert np.max(kstar.relative_error(kc)) < 1e-5  # every entry, not the (1, 1) one
    assert np.sum(np.abs(np.linalg.eigvals(np.asarray(kc.A))) < 1e-12) == 2  # integrators
    kt = ho.tustin_baseline(thin, M_TF, T)
    assert isinstance(kt, ct.StateSpace)
    assert kt.dt == T
    assert kt.ninputs == 2
    z = np.exp(1j * np.linspace(0.001, 0.6, 20) * T)
    assert_allclose(kt(z, squeeze=False), kc(2 / T * (z - 1) / (z + 1), squeeze=False),
                    rtol=1e-8)  # fmt: skip


@pytest.mark.slow
def test_design_loewner_mimo(data):
    res = ho.design(data, M_TF, T, method="loewner")
    k = res.controller
    assert isinstance(k, ct.StateSpace)
    assert k is res.system
    assert (k.noutputs, k.ninputs, k.dt) == (2, 2, T)
    assert res.max_error < 1e-6
    assert res.integral_action.states == 2
    assert res.loop_check is not None
    assert res.loop_check.stable
    assert not res.loop_check.approximate
    ev = ho.evaluate(G_TF, M_TF, k, t_final=400.0)
    assert ev.stable
    note = ho.design(data, M_TF, T, order=6, target="note")
    assert note.method == "loewner"
    assert note.order == 6
    assert note.loop_check.stable
    assert res.tracking is None  # tracking_ise is SISO


# ---------------------------------------------------------------------- loop check
def _pi(gain: float, dt: float) -> ct.StateSpace:
    """Diagonal discrete PI ``kp + ki T/(z − 1)`` on both channels."""
    kp, ki = 3.0 * gain, 0.1 * gain
    return ct.ss(np.eye(2), np.eye(2), ki * dt * np.eye(2), kp * np.eye(2), dt)


@pytest.mark.parametrize("gain", [1.0, 3.0, 5.0, -0.3])
def test_loop_check_mimo_equals_the_model_based_verdict(data, gain):
    k = _pi(gain, T)
    chk = ho.loop_check(data, k)
    cl = closed_loop(ho.discretize(tank_state_space(), T), k).poles
    outside = int(np.sum(np.abs(cl) > 1))
    assert chk.stable == (outside == 0)
    # the generalised Nyquist count Z = P − W is the number of unstable closed-loop poles
    assert chk.unstable_controller_poles + chk.plant_unstable_poles - chk.winding == outside
    assert chk.circle_poles == 2
    assert not chk.approximate
    assert ho.evaluate(G_TF, M_TF, k, t_final=200.0).stable == chk.stable
    # modulus margin: min over the grid of σ_min(I + P_d K), from the model
    z = np.exp(1j * chk.omega * T)
    lm = np.einsum("ijn,jkn->nik", ct.c2d(tank_state_space(), T)(z, squeeze=False),
                   k(z, squeeze=False))  # fmt: skip
    sig = np.linalg.svd(np.eye(2) + lm, compute_uv=False)[:, -1]
    assert_allclose(chk.modulus_margin, np.min(sig), rtol=1e-6)


def test_loop_check_mimo_counts_plant_integrators():
    # tanks followed by an integrator on each input: 2 plant poles at z = 1
    integ = ct.ss(np.zeros((2, 2)), np.eye(2), np.eye(2), np.zeros((2, 2)))
    plant = tank_state_space() * integ
    w = np.logspace(-4, np.log10(40 * np.pi / T), 800)
    data = ho.FrequencyData.from_model(plant, w)
    for gain, stable in ((0.01, True), (0.5, False)):
        k = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), gain * np.eye(2), T)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ho.AliasingWarning)
            chk = ho.loop_check(data, k)
        rho = np.max(np.abs(closed_loop(ho.discretize(plant, T), k).poles))
        assert chk.plant_integrators == 2
        assert chk.stable == stable == (rho < 1)


def test_nyquist_check_mimo_shapes():
    pd = ho.FrequencyData(np.linspace(0.1, 3.0, 20), np.ones((2, 2, 20)), 1.0)
    k = ct.ss(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((3, 0)), np.ones((3, 3)), 1.0)
    with pytest.raises(ValueError, match="`controller` must be 2x2"):
        ho.nyquist_check(pd, k)


def test_to_transfer_function_refuses_a_transfer_matrix():
    G = ct.tf([[[1.0], [0.0]], [[0.0], [1.0]]], [[[1.0, 1.0], [1.0]], [[1.0], [1.0, 2.0]]])
    with pytest.raises(ValueError, match="SISO model is needed here, got 2x2"):
        ho.to_transfer_function(G)
