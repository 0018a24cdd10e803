import control as ct
import numpy as np
import pytest
import scipy.linalg as spla
import scipy.signal as sig
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp, trapezoid

import hlddc_opt as ho


def test_samples_and_spectral_radius_match_python_control(dc):
    K = dc.tustin_note
    ev = ho.evaluate(dc.plant, dc.reference, K)
    loop = ct.feedback(ct.c2d(dc.plant, dc.sampling_time, "zoh") * K, 1)
    _, y = ct.step_response(loop, T=ev.t_samples)
    assert_allclose(ev.y_samples, y, atol=1e-12)
    rho = np.max(np.abs(ct.poles(loop)))
    assert_allclose(ev.spectral_radius, rho, rtol=1e-9)
    assert ev.stable


def test_intersample_output_is_the_continuous_response(dc):
    ev = ho.evaluate(dc.plant, dc.reference, dc.hlddc_note, n_sub=10)
    # independent: drive the continuous plant with the held control signal
    t = np.linspace(0, ev.t_final, 20001)
    u = np.interp(np.floor(t / ev.sampling_time) * ev.sampling_time, ev.t_samples, ev.u_samples)
    resp = ct.forced_response(dc.plant, T=t, U=u)
    y = np.interp(ev.t[:-1], t, resp.outputs)
    assert_allclose(ev.y[:-1], y, atol=2e-3)  # linear interpolation error of the reference sim


def test_ise_is_exact(dc):
    ev = ho.evaluate(dc.plant, dc.reference, dc.tustin_note, n_sub=2000)
    quad = trapezoid((ev.y - ev.y_reference) ** 2, ev.t)
    assert_allclose(ev.ise, quad, rtol=1e-5)
    # a horizon that is not a multiple of T uses the exact partial interval
    ev2 = ho.evaluate(dc.plant, dc.reference, dc.tustin_note, t_final=10.35, n_sub=2000)
    assert_allclose(ev2.ise, trapezoid((ev2.y - ev2.y_reference) ** 2, ev2.t), rtol=1e-5)
    assert ev2.t[-1] == 10.35


def test_note_controllers_step_metrics(dc):
    # the note: Tustin overshoots, the HLDDC controller does not
    ev_t = ho.evaluate(dc.plant, dc.reference, dc.tustin_note)
    ev_k = ho.evaluate(dc.plant, dc.reference, dc.hlddc_note)
    assert 4.0 <= ev_t.overshoot <= 6.0
    assert ev_k.overshoot < 1.0
    assert ev_t.stable
    assert ev_k.stable
    assert ev_k.settling_time < ev_t.settling_time


def test_biproper_plant_convention():
    # y_k is read just before the hold switches: y_k = C x_k + D u_{k-1}
    P = ct.tf([0.5, 1.0], [1.0, 2.0])  # D = 0.5
    T = 0.2
    Pd = ho.discretize(P, T)
    z = np.exp(1j * np.linspace(0.1, 15.0, 20) * T)
    exact = np.asarray(ct.c2d(P, T, "zoh")(z)) - 0.5 * (1 - 1 / z)
    assert_allclose(np.asarray(Pd(z)), exact, rtol=1e-12)
    K = ct.tf([0.5], [1.0, -1.0], T)
    ev = ho.evaluate(P, ct.tf([1.0], [1.0, 1.0]), K, t_final=4.0, n_sub=50)
    # the fine grid starts each interval after the switch; y_k equals the limit from the left
    k = 5
    i_end = np.flatnonzero(np.isclose(ev.t, k * T))[0]
    left = ev.y[i_end - 1] + (ev.y[i_end - 1] - ev.y[i_end - 2])  # linear extrapolation to kT⁻
    assert abs(ev.y_samples[k] - left) < 1e-3
    assert abs(ev.y_samples[k] - ev.y[i_end]) > 1e-3  # y(kT⁺) differs: the hold jumped


def test_unstable_loop_is_reported(dc):
    K = ct.tf([40.0], [1.0, -1.0], dc.sampling_time)
    ev = ho.evaluate(dc.plant, dc.reference, K)
    assert not ev.stable
    assert ev.spectral_radius > 1


def test_evaluate_input_errors(dc):
    with pytest.raises(ValueError, match="`plant` must be continuous"):
        ho.evaluate(ct.c2d(dc.plant, 0.9), dc.reference, dc.tustin_note)
    with pytest.raises(ValueError, match="`controller` must be discrete"):
        ho.evaluate(dc.plant, dc.reference, dc.ideal_note)
    with pytest.raises(ValueError, match="t_final"):
        ho.evaluate(dc.plant, dc.reference, dc.tustin_note, t_final=-1.0)
    with pytest.raises(TypeError, match="reference"):
        ho.evaluate(dc.plant, "M", dc.tustin_note)


# ----------------------------------------------- exact on ill-conditioned models (issue 9.4)
def _balanced_tf2ss(sys):
    """An independent real realisation: scipy's controller form, balanced (A only)."""
    a, b, c, d = sig.tf2ss(sys.num[0][0], sys.den[0][0])
    _, (s, _) = spla.matrix_balance(a, permute=False, separate=True)
    return a * (s[None, :] / s[:, None]), b / s[:, None], c * s[None, :], d


def _hybrid_ivp(plant, reference, controller, t_final, t_eval):
    """The SISO hybrid loop by solve_ivp (DOP853, rtol 1e-12), interval by interval, the
    held input constant, the controller as its difference equation; the ISE integrated
    as one more state. Returns the samples y(kT⁻), y and y_M on `t_eval` (right-continuous:
    y(kT⁺) at an instant, the left limit at the horizon) and the ISE."""
    T = float(controller.dt)
    a, b, c, d = _balanced_tf2ss(plant)
    am, bm, cm, dm = _balanced_tf2ss(reference)
    n, nm = a.shape[0], am.shape[0]
    kd = np.asarray(controller.den[0][0], float)
    kn = np.asarray(controller.num[0][0], float)
    kn, kd = np.concatenate([np.zeros(kd.size - kn.size), kn]) / kd[0], kd / kd[0]
    e_past, u_past = np.zeros(kd.size), np.zeros(kd.size)
    x, u_prev = np.zeros(n + nm + 1), 0.0
    n_steps = int(np.ceil(t_final / T - 1e-9))
    ys, pieces = [], []
    for k in range(n_steps):
        ys.append(float(c[0] @ x[:n] + d[0, 0] * u_prev))  # y(kT⁻)
        e_past = np.roll(e_past, 1)
        e_past[0] = 1.0 - ys[-1]
        u_past = np.roll(u_past, 1)
        u_past[0] = u_k = float(kn @ e_past - kd[1:] @ u_past[1:])
        t0, t1 = k * T, ((k + 1) * T if k < n_steps - 1 else t_final)

        def rhs(_, w, u_k=u_k):
            y = c[0] @ w[:n] + d[0, 0] * u_k
            ym = cm[0] @ w[n : n + nm] + dm[0, 0]
            return np.concatenate([a @ w[:n] + b[:, 0] * u_k, am @ w[n : n + nm] + bm[:, 0],
                                   [(y - ym) ** 2]])  # fmt: skip

        sol = solve_ivp(rhs, (t0, t1), x, method="DOP853", rtol=1e-12, atol=1e-14,
                        dense_output=True)  # fmt: skip
        pieces.append((t0, t1, u_k, sol.sol))
        x, u_prev = sol.y[:, -1], u_k
    ys.append(float(c[0] @ x[:n] + d[0, 0] * u_prev))
    starts = np.array([p[0] for p in pieces])
    y, ym = np.empty(len(t_eval)), np.empty(len(t_eval))
    for i, te in enumerate(t_eval):
        t0, t1, u_k, dense = pieces[max(0, np.searchsorted(starts, te, side="right") - 1)]
        w = dense(min(te, t1))
        y[i] = c[0] @ w[:n] + d[0, 0] * u_k
        ym[i] = cm[0] @ w[n : n + nm] + dm[0, 0]
    return np.array(ys), y, ym, float(x[-1])


def _pade_case():
    # ct.ss of this plant is a companion form with ‖A‖ ≈ 1e15: evaluate gave ise = inf
    P = ct.tf(*ct.pade(0.5, 10)) * ct.tf([1.0], [1.0, 1.0])
    K = ct.tf([0.4, -0.3], [1.0, -1.0], 0.1)  # PI; closed-loop spectral radius 0.960
    return P, ct.tf([1.0], [0.25, 1.0, 1.0]), K, 10.0


def _flexible_case():
    ex = ho.examples.flexible_transmission()
    return ex.plant, ex.reference, ex.hlddc_note, 2.0


@pytest.mark.parametrize("case", [_pade_case, _flexible_case], ids=["pade10", "flexible"])
def test_exact_against_an_independent_simulation(case):
    P, M, K, t_final = case()
    ev = ho.evaluate(P, M, K, t_final=t_final)
    assert ev.stable
    ys, y, ym, ise = _hybrid_ivp(P, M, K, t_final, ev.t)
    tol = 1e-6
    assert_allclose(ev.ise, ise, rtol=tol)
    assert_allclose(ev.y_samples, ys, rtol=0, atol=tol * np.max(np.abs(ys)))
    assert_allclose(ev.y, y, rtol=0, atol=tol * np.max(np.abs(y)))
    assert_allclose(ev.y_reference, ym, rtol=0, atol=tol * np.max(np.abs(ym)))
    # overshoot against the final value of the loop, K(1)P(0)/(1 + K(1)P(0)), from the TFs
    kn, kd = np.polyval(K.num[0][0], 1.0), np.polyval(K.den[0][0], 1.0)
    pn, pd = np.polyval(P.num[0][0], 0.0), np.polyval(P.den[0][0], 0.0)
    final = kn * pn / (kd * pd + kn * pn)
    assert_allclose(ev.final_value, final, rtol=1e-9)
    overshoot = max(0.0, (np.max(y) - final) / final * 100)
    assert_allclose(ev.overshoot, overshoot, rtol=tol, atol=tol)


# ------------------------------------------------------------------ square MIMO (issue 12)
T_MIMO = 0.1


@pytest.fixture(scope="module")
def mimo():
    """Two coupled first-order plants, a diagonal discrete PI, a diagonal reference
    given as a MIMO TF (python-control cannot turn it into a state space without slycot)."""
    G = ct.ss([[-1.0, 0.5], [0.3, -2.0]], np.eye(2), [[1.0, 0.0], [0.0, 2.0]], np.zeros((2, 2)))
    K1, K2 = ct.tf([1.2, -1.0], [1.0, -1.0], T_MIMO), ct.tf([0.8, -0.6], [1.0, -1.0], T_MIMO)
    K = ct.append(ct.ss(K1), ct.ss(K2))
    M = ct.tf([[[1.0], [0.0]], [[0.0], [1.0]]], [[[0.5, 1.0], [1.0]], [[1.0], [0.4, 1.0]]])
    ev = ho.evaluate(G, M, K, t_final=6.0, n_sub=50)
    return G, K, M, ev


def test_mimo_samples_and_poles_match_python_control(mimo):
    G, K, _, ev = mimo
    loop = ct.feedback(ct.c2d(G, T_MIMO, "zoh") * K, np.eye(2))
    resp = ct.step_response(loop, T=ev.t_samples)  # outputs[i, j]: output i, step on input j
    assert ev.y_samples.shape == resp.outputs.shape == (2, 2, ev.t_samples.size)
    assert_allclose(ev.y_samples, resp.outputs, rtol=0, atol=1e-10)
    assert_allclose(ev.spectral_radius, np.max(np.abs(ct.poles(loop))), rtol=1e-10)
    assert ev.stable
    assert_allclose(ev.final_value, np.eye(2), atol=1e-10)  # integral action on both channels
    assert ev.closed_loop.ninputs == ev.closed_loop.noutputs == 2


def test_mimo_intersample_ise_and_metrics(mimo):
    G, K, M, ev = mimo
    n_sub = 50
    # independent intersample output: the plant ZOH-discretised at T/n_sub, the held u
    fine = ct.c2d(G, T_MIMO / n_sub, "zoh")
    y = np.empty_like(ev.y)
    for j in range(2):
        u = np.repeat(ev.u_samples[:, j, :-1], n_sub, axis=1)
        u = np.hstack([u, u[:, -1:]])
        y[:, j] = ct.forced_response(fine, T=ev.t, U=u).outputs
        assert_allclose(ev.u[:, j], u, rtol=0, atol=1e-14)
    assert_allclose(ev.y, y, rtol=0, atol=1e-10)
    for i in range(2):  # the reference's step responses, entry by entry (SISO)
        for j in range(2):
            m_ij = ct.step_response(M[i, j], T=ev.t).outputs
            assert_allclose(ev.y_reference[i, j], m_ij, rtol=0, atol=1e-12)
    quad = trapezoid((ev.y - ev.y_reference) ** 2, ev.t, axis=-1)
    assert_allclose(ev.ise_channels, quad, rtol=2e-3)  # trapezoid error at T/50
    evq = ho.evaluate(G, M, K, t_final=6.0, n_sub=2000)
    quad = trapezoid((evq.y - evq.y_reference) ** 2, evq.t, axis=-1)
    assert_allclose(evq.ise_channels, quad, rtol=1e-5)
    assert_allclose(evq.ise_channels, ev.ise_channels, rtol=1e-13)  # ISE: exact, not n_sub
    assert ev.ise == pytest.approx(np.sum(ev.ise_channels), rel=1e-15)
    assert ev.interaction == pytest.approx(max(np.max(np.abs(y[0, 1])), np.max(np.abs(y[1, 0]))))
    assert ev.interaction > 0.05  # the coupling is felt
    over = [(np.max(y[j, j]) - 1.0) * 100 for j in range(2)]
    assert_allclose(ev.overshoot, max(over), rtol=1e-8)
    assert ev.u_max == pytest.approx(np.max(np.abs(ev.u_samples)))
    d = ev.to_dict()
    assert_allclose(d["ise_channels"], ev.ise_channels, rtol=0)
    assert d["interaction"] == ev.interaction


def _diagonal_tf(entries, dt=0):
    """``diag(entries)`` as one MIMO transfer function."""
    p = len(entries)
    num = [[entries[i].num[0][0] if i == j else [0.0] for j in range(p)] for i in range(p)]
    den = [[entries[i].den[0][0] if i == j else [1.0] for j in range(p)] for i in range(p)]
    return ct.tf(num, den, dt)


def test_mimo_models_as_tf_or_ss_agree(mimo):
    G, _, _, ev = mimo
    # the plant and the controller as MIMO TFs (the plant's four entries share their
    # denominator: stacked, its poles would appear twice), the reference as a state space
    Gtf = ct.tf(G)
    Ktf = _diagonal_tf([ct.tf([1.2, -1.0], [1.0, -1.0]), ct.tf([0.8, -0.6], [1.0, -1.0])], T_MIMO)
    Mss = ct.ss(np.diag([-2.0, -2.5]), np.diag([2.0, 2.5]), np.eye(2), np.zeros((2, 2)))
    ev2 = ho.evaluate(Gtf, Mss, Ktf, t_final=6.0, n_sub=50)
    assert_allclose(ev2.y, ev.y, rtol=0, atol=1e-12)
    assert_allclose(ev2.y_reference, ev.y_reference, rtol=0, atol=1e-12)
    assert_allclose(ev2.ise_channels, ev.ise_channels, rtol=1e-10)
    assert_allclose(ev2.spectral_radius, ev.spectral_radius, rtol=1e-12)
    assert ev2.closed_loop.nstates == ev.closed_loop.nstates == 4


@pytest.mark.slow
def test_mimo_full_reference(mimo):
    G, K, _, ev = mimo
    # a full reference (coupled targets): y does not depend on it, y_reference and the ISE do
    M = ct.tf([[[1.0], [0.2]], [[0.1, 0.0], [1.0]]],
              [[[0.5, 1.0], [1.0, 1.0]], [[1.0, 2.0, 1.0], [0.4, 1.0]]])  # fmt: skip
    evf = ho.evaluate(G, M, K, t_final=6.0, n_sub=400)
    assert_allclose(evf.y[..., ::8], ev.y, rtol=0, atol=1e-12)
    for i in range(2):
        for j in range(2):
            m_ij = ct.step_response(M[i, j], T=evf.t).outputs
            assert_allclose(evf.y_reference[i, j], m_ij, rtol=0, atol=1e-12)
    quad = trapezoid((evf.y - evf.y_reference) ** 2, evf.t, axis=-1)
    assert_allclose(evf.ise_channels, quad, rtol=1e-4)  # trapezoid error at T/400
    assert not np.allclose(evf.ise_channels, ev.ise_channels, rtol=0.1)


def test_mimo_decoupled_loop_is_two_siso_loops(dc):
    # a diagonal plant, controller and reference: each diagonal channel is the SISO loop
    P, M, K = dc.plant, dc.reference, dc.tustin_note
    P2, M2, K2 = _diagonal_tf([P, P]), _diagonal_tf([M, M]), _diagonal_tf([K, K], K.dt)
    ev = ho.evaluate(P, M, K, t_final=15.0)
    ev2 = ho.evaluate(P2, M2, K2, t_final=15.0)
    for j in range(2):
        assert_allclose(ev2.y[j, j], ev.y, rtol=0, atol=1e-12)
        assert_allclose(ev2.y_samples[j, j], ev.y_samples, rtol=0, atol=1e-12)
        assert_allclose(ev2.ise_channels[j, j], ev.ise, rtol=1e-10)
        assert_allclose(ev2.y[j, 1 - j], 0.0, atol=1e-15)
    assert ev2.interaction == 0.0
    assert_allclose(ev2.ise, 2 * ev.ise, rtol=1e-10)
    assert_allclose(ev2.overshoot, ev.overshoot, rtol=1e-10)
    assert_allclose(ev2.spectral_radius, ev.spectral_radius, rtol=1e-10)
    assert ev2.final_value.shape == (2, 2)


def test_siso_fields_keep_their_types(dc):
    ev = ho.evaluate(dc.plant, dc.reference, dc.tustin_note)
    assert ev.y.ndim == ev.u.ndim == ev.y_reference.ndim == ev.y_samples.ndim == 1
    assert isinstance(ev.ise, float)
    assert isinstance(ev.final_value, float)
    assert ev.ise_channels.shape == (1, 1)
    assert ev.ise_channels[0, 0] == ev.ise
    assert ev.interaction == 0.0
    assert set(ev.to_dict()) >= {"ise", "ise_channels", "interaction", "stable"}


def test_non_square_and_mismatched_shapes_are_refused(mimo):
    G, K, M, _ = mimo
    with pytest.raises(ValueError, match="square plant"):
        ho.evaluate(G[:, 0], M, K)
    with pytest.raises(ValueError, match="`controller` must be 2x2"):
        ho.evaluate(G, M, K[0, 0])
    with pytest.raises(ValueError, match="`reference` must be 2x2"):
        ho.evaluate(G, M[0, 0], K)
