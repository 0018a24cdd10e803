"""Certificates that are never wrong (hlddc_opt.loop, evaluate): every verdict of the
toolbox judged by an independent exact loop, the closed-loop poles of the ZOH
discretisation of the true model, all four maps (``exact_radius``, python-control only).
"""

import json
import warnings

import control as ct
import numpy as np
import pytest

import hlddc_opt as ho
from hlddc_opt.loop import DATA_DECAY, marginal_distance
from hlddc_opt.refine.result import resolve_radius

W = np.logspace(-2, 4, 2000)
M2 = ct.tf([1.0], [1.0, 2.0, 1.0])


def exact_radius(plant, controller, delay_steps=0):
    """Largest closed-loop pole modulus of the four maps r→y, r→u, d→y, d→u (every state
    kept), on the exact ZOH discretisation of the true model."""
    t = float(controller.dt)
    pc = ct.ss(plant)
    # the toolbox's convention: y read just before the hold switches, P_d⁻ = P_d − P∞(1 − z⁻¹)
    p_inf = float(np.asarray(pc.D).reshape(-1)[0])
    pd = ct.ss(ct.c2d(pc, t, "zoh"))
    if p_inf:
        pd = pd - ct.ss([], [], [], [[p_inf]], t) + p_inf * ct.ss(ct.tf([1.0], [1.0, 0.0], t))
    k = ct.ss(controller)
    if delay_steps:
        pd = ct.ss(ct.tf([1.0], [1.0] + [0.0] * delay_steps, t)) * pd
    one = ct.ss([], [], [], [[1.0]], t)
    maps = [ct.feedback(pd * k, one), ct.feedback(k, pd), ct.feedback(pd, k)]
    maps.append(ct.feedback(k * pd, one))
    return max(float(np.max(np.abs(ct.poles(m)))) for m in maps)


def agrees(verdict, rho):
    """A verdict is right, or undecided: True only for a stable loop, False only for an
    unstable one."""
    return verdict is None or verdict == (rho < 1.0)


# ---------------------------------------------------------- internal stability
def test_integrator_against_the_plants_zero_at_origin_is_instability():
    # main: evaluate says stable with ρ = 1.000000000000, loop_check says stable
    p = ct.tf([1.0, 0.0], [1.0, 1.0])
    data = ho.FrequencyData.from_model(p, W)
    k = ct.tf([0.5, -0.45], [1.0, -1.0], 0.1)  # a PI: integrator at z = 1
    rho = exact_radius(p, k)
    assert abs(rho - 1.0) < 1e-6
    chk = ho.loop_check(data, k)
    assert chk.stable is False
    assert chk.plant_zeros_at_origin == 1
    assert "zero at s = 0" in chk.cancellations[0]
    assert not ho.evaluate(p, M2, k).stable


@pytest.mark.slow
def test_the_issue_design_on_a_zero_at_origin_is_not_certified():
    p = ct.tf([1.0, 0.0], [1.0, 1.0])
    with pytest.warns(ho.UnstableLoopWarning, match="zero at s = 0"):
        res = ho.design(ho.FrequencyData.from_model(p, W), M2, 0.1)
    assert res.loop_check.stable is False
    assert exact_radius(p, res.controller) >= 1.0 - 1e-9
    assert not ho.evaluate(p, M2, res.controller).stable


def test_controller_pole_at_minus_one_against_the_sampling_zero():
    # 1/s² sampled: P_d = T²(z + 1)/(2(z − 1)²), a zero at z = −1
    p = ct.tf([1.0], [1.0, 0.0, 0.0])
    k = ct.tf([3.0, -2.9], [1.0, 1.0], 0.1)  # pole at z = −1
    chk = ho.loop_check(ho.FrequencyData.from_model(p, W), k)
    assert chk.stable is False
    assert "z = -1" in chk.cancellations[0]
    assert abs(exact_radius(p, k) - 1.0) < 1e-6


def test_controller_zero_at_one_against_a_plant_integrator():
    p = ct.tf([1.0], [1.0, 1.0, 0.0])
    k = ct.tf([1.0, -1.0], [1.0, -0.5], 0.1)  # zero at z = 1
    chk = ho.loop_check(ho.FrequencyData.from_model(p, W), k)
    assert chk.stable is False
    assert "plant integrator" in chk.cancellations[0]
    assert abs(exact_radius(p, k) - 1.0) < 1e-9
    assert not ho.evaluate(p, ct.tf([1.0], [1.0, 1.0]), k).stable


# ------------------------------------------------ the band below the data
@pytest.mark.slow
def test_delay_plant_controller_below_the_data_is_not_certified():
    # main's design (radius "auto" 0.999): a pair at |z| = 0.99895, angle ±5e-5, whose
    # dynamics lie below the data's 0.01 rad/s; loop_check said stable, true ρ = 1.0010
    t = 0.5
    data = ho.FrequencyData(W, np.exp(-5j * W) / (1j * W + 1))
    k = ct.tf(
        [0.1072, -0.4033, 0.568, -0.3548, 0.08293],
        np.real(np.poly([1.0, 0.99895 * np.exp(5e-5j), 0.99895 * np.exp(-5e-5j), 0.95327])),
        t,
    )
    rho = exact_radius(ct.tf([1.0], [1.0, 1.0]), k, delay_steps=10)
    chk = ho.loop_check(data, k)
    assert chk.stable is not True
    assert agrees(chk.stable, rho)
    assert chk.extrapolated_below == pytest.approx(0.01)
    assert not chk.winding_stable  # the band below the data changes the count


def test_radius_keeps_controller_poles_above_the_data():
    data = ho.FrequencyData(W, np.exp(-5j * W) / (1j * W + 1))
    m = ct.tf([1.0], [100.0, 20.0, 1.0])
    assert resolve_radius("auto", m, 0.5) == pytest.approx(np.exp(-0.02 * 0.1 * 0.5))
    bounded = resolve_radius("auto", m, 0.5, data)
    assert bounded == pytest.approx(1 - DATA_DECAY * 0.01 * 0.5)
    assert resolve_radius(0.9999, m, 0.5, data) == 0.9999  # a number is taken as given
    assert marginal_distance(0.01, 0.5) < 1 - bounded


# --------------------------------------------------- data that do not decide
@pytest.mark.parametrize("gain", [1.0, 8.0])
@pytest.mark.parametrize("where", ["0.1x Nyquist", "5 points below Nyquist"])
def test_data_below_nyquist_never_certify(dc, gain, where):
    t = dc.sampling_time
    nyq = np.pi / t
    if where == "0.1x Nyquist":
        w = np.logspace(-2, np.log10(0.1 * nyq), 300)
    else:
        w = W[nyq > W][:-5]
    k = dc.tustin_note * gain
    chk = ho.loop_check(ho.FrequencyData.from_model(dc.plant, w), k)
    assert chk.stable is None
    assert chk.verdict == "undecided"
    assert "below the Nyquist frequency" in " ".join(chk.verdict_reasons)
    assert chk.winding_stable == (exact_radius(dc.plant, k) < 1)  # the raw count


def test_dc_motor_design_on_data_to_a_tenth_of_nyquist_is_not_certified(dc):
    # main: stable=True with only an "approximate" warning; true ρ = 1.0567
    t = dc.sampling_time
    w = np.logspace(-2, np.log10(0.1 * np.pi / t), 500)
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        res = ho.design(ho.FrequencyData.from_model(dc.plant, w), dc.reference, t)
    assert res.loop_check.stable is None
    assert agrees(res.loop_check.stable, exact_radius(dc.plant, res.controller))


# ------------------------------------------------------- verdicts against truth
@pytest.mark.parametrize("which", ["tustin_note", "hlddc_note"])
@pytest.mark.parametrize("gain", [1.0, 4.0, 8.0, -1.0])
def test_verdicts_on_exact_data_are_right_and_decided(dc, which, gain):
    k = getattr(dc, which) * gain
    chk = ho.loop_check(dc.measured_data(1000), k, n=2000)
    rho = exact_radius(dc.plant, k)
    assert chk.stable == (rho < 1)  # decided, and right
    assert chk.robust_margin > 0


@pytest.mark.parametrize("gain", [0.5, 1.0, 4.0, 8.0])
def test_verdicts_on_noisy_data_are_never_wrong(dc, gain, rng):
    data = dc.measured_data(1000)
    noise = 0.02 / np.sqrt(2) * (rng.standard_normal(1000) + 1j * rng.standard_normal(1000))
    noisy = ho.FrequencyData(data.omega, data.siso * (1 + noise), std=0.02)
    k = dc.tustin_note * gain
    chk = ho.loop_check(noisy, k, n=2000)
    assert agrees(chk.stable, exact_radius(dc.plant, k))


@pytest.mark.slow
def test_marginal_loop_is_not_certified():
    # 1/s² with the continuous-only (3s + 1)/(s + 1)³ at T = 0.1: the design's controller
    # has a zero at 0.9995, the loop a pole decaying at 0.005 rad/s, below the data
    p = ct.tf([1.0], [1.0, 0.0, 0.0])
    data = ho.FrequencyData.from_model(p, W)
    m = ct.tf([3.0, 1.0], [1.0, 3.0, 3.0, 1.0])
    with pytest.warns(ho.LoopGuaranteeWarning, match="marginal"):
        res = ho.design(data, m, 0.1)
    rho = exact_radius(p, res.controller)
    assert rho > 1 - marginal_distance(0.01, 0.1)
    assert res.loop_check.stable is None
    assert res.loop_check.verdict == "marginal"


def test_cross_check_on_a_fit_catches_an_undeclared_unstable_pole():
    p = ct.tf([1.0], [1.0, -1.0])  # 1/(s − 1), not declared: the count assumes stable
    data = ho.FrequencyData.from_model(p, np.logspace(-2, 3, 800))
    k = ct.tf([0.5], [1.0], 0.05)  # too small a gain: unstable
    assert exact_radius(p, k) > 1
    assert ho.loop_check(data, k).stable is True  # the count's premise is wrong
    chk = ho.loop_check(data, k, cross_check=True)
    assert chk.stable is None
    assert chk.fit_spectral_radius == pytest.approx(exact_radius(p, k), rel=1e-6)
    declared = data.with_response(data.siso, unstable_poles=1)
    assert ho.loop_check(declared, k, cross_check=True).stable is False


def test_evaluate_reports_internal_stability():
    p = ct.tf([1.0, 0.0], [1.0, 1.0])
    k = ct.tf([0.5, -0.45], [1.0, -1.0], 0.1)
    ev = ho.evaluate(p, M2, k, t_final=2.0)
    assert not ev.stable
    assert ev.spectral_radius == pytest.approx(1.0, abs=1e-9)
    lag = ct.tf([1.0], [1.0, 1.0])
    assert ho.evaluate(lag, M2, k, t_final=2.0).stable == (exact_radius(lag, k) < 1)


def test_loop_check_to_dict_is_plain_data(dc):
    chk = ho.loop_check(dc.measured_data(500), dc.tustin_note)
    d = json.loads(json.dumps(chk.to_dict()))
    assert d["stable"] is True
    assert d["verdict"] == "stable"
    assert d["contour_points"] > 2000
