import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import trapezoid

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
