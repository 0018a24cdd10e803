"""Interpolation conditions and the admissible reference (hlddc_opt.conditions).

Every design verdict is judged on the exact loop: the closed-loop poles of the ZOH
discretisation of the true model, all four maps (``exact_radius`` below, python-control
only)."""

import json
import warnings

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho

W = np.logspace(-2, 4, 2000)
T = 0.1
M2 = ct.tf([1.0], [1.0, 2.0, 1.0])
PLANTS = {
    "1/((s-1)(s+2))": (ct.tf([1.0], [1.0, 1.0, -2.0]), 1, 4.0),
    "1/((s-1)(s+1)^2)": (ct.tf([1.0], [1.0, 1.0, -1.0, -1.0]), 1, 4.0),
    "1/s^2": (ct.tf([1.0], [1.0, 0.0, 0.0]), None, 1.0),
    "1/(s^2(s+1))": (ct.tf([1.0], [1.0, 1.0, 0.0, 0.0]), None, 1.0),
}


def exact_radius(plant, controller):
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
    one = ct.ss([], [], [], [[1.0]], t)
    maps = [ct.feedback(pd * k, one), ct.feedback(k, pd), ct.feedback(pd, k)]
    maps.append(ct.feedback(k * pd, one))
    return max(float(np.max(np.abs(ct.poles(m)))) for m in maps)


def data_of(p, unstable=None, omega=W):
    resp = ho.FrequencyData.from_model(p, omega).response
    return ho.FrequencyData(omega, resp, unstable_poles=unstable)


def m_at(m, s):
    return complex(np.asarray(m(s)))


def test_continuous_reference_for_a_double_integrator():
    M = ho.admissible_reference(data_of(PLANTS["1/s^2"][0]), 1.0)
    assert_allclose(M.num[0][0], [3.0, 1.0], atol=1e-9)  # (3s + 1)/(s + 1)³
    assert_allclose(M.den[0][0], [1.0, 3.0, 3.0, 1.0], atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PLANTS))
def test_sampled_reference_meets_the_conditions_exactly(name):
    p, unstable, bw = PLANTS[name]
    data = data_of(p, unstable)
    M = ho.admissible_reference(data, bw, sampling_time=T)
    assert np.all(np.real(ct.poles(M)) < 0)
    assert len(M.num[0][0]) < len(M.den[0][0])  # strictly proper
    assert abs(m_at(M, 0.0) - 1.0) < 1e-9
    md = ct.c2d(M, T, "zoh")
    if unstable:  # 1 − M_d(e^{pT}) = 0 at the plant's unstable pole p = 1
        assert abs(1.0 - m_at(md, np.exp(T))) < 1e-9
        assert abs(1.0 - m_at(M, 1.0)) > 1e-3  # the continuous condition is not the one
    for zeta in ct.zeros(ct.c2d(p, T, "zoh")):  # M_d vanishes where P_d does, |ζ| >= 1
        if abs(zeta) >= 1 - 1e-9:
            assert abs(m_at(md, zeta)) < 1e-8
    if ho.plant_integrators(data) == 2:  # 1 − M_d = O((z − 1)²): (1 − M_d)/(z − 1) → 0
        slope = [(1.0 - m_at(md, 1 + eps)) / eps for eps in (1e-4, 1e-5)]
        assert abs(slope[1]) < 0.01  # about 3 for the continuous-only (3s + 1)/(s + 1)³
        assert abs(slope[0] / slope[1] - 10) < 0.5
    rep = ho.interpolation_conditions(data, M, T)
    assert rep.satisfied, rep.message()


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PLANTS))
def test_default_design_with_the_admissible_reference_is_stable(name):
    # main: RefinementError on the unstable plants and 1/(s²(s + 1)); ValueError inside
    # denoise on 1/s²
    p, unstable, bw = PLANTS[name]
    data = data_of(p, unstable)
    M = ho.admissible_reference(data, bw, sampling_time=T)
    res = ho.design(data, M, T)
    rho = exact_radius(p, res.controller)
    assert rho < 0.999
    assert res.loop_check.stable is True  # certified, and right
    assert ho.evaluate(p, M, res.controller).stable


def test_loewner_route_designs_the_double_integrator():
    # with the continuous-only reference (3s + 1)/(s + 1)³ the ideal controller has a pole
    # at z = −1 against the plant's sampling zero there: a closed-loop pole on the circle
    p = PLANTS["1/s^2"][0]
    data = data_of(p)
    M = ho.admissible_reference(data, 1.0, sampling_time=T)
    res = ho.design(data, M, T, method="loewner")
    assert exact_radius(p, res.controller) < 0.95
    assert res.loop_check.stable is True


def test_rhp_zero_kept_by_an_all_pass_factor():
    p = ct.tf([-1.0, 2.0], [1.0, 3.0, 2.0])  # zero at s = 2
    M = ho.admissible_reference(data_of(p), 1.0)
    assert abs(m_at(M, 2.0)) < 1e-9
    assert abs(m_at(M, 0.0) - 1.0) < 1e-9
    plain = ho.admissible_reference(data_of(ct.tf([1.0, 2.0], [1.0, 3.0, 2.0])), 1.0)
    w = np.logspace(-2, 2, 50)
    assert_allclose(np.abs(M(1j * w)), np.abs(plain(1j * w)), rtol=1e-9)  # |A(jω)| = 1


@pytest.mark.slow
def test_violations_are_named_and_a_reference_proposed():
    rep = ho.interpolation_conditions(data_of(PLANTS["1/s^2"][0]), M2, T)
    assert [c.kind for c in rep.violations] == ["integrators"]
    assert "2 integrator(s)" in rep.message()
    assert "A reference that meets them" in rep.message()
    assert ho.interpolation_conditions(data_of(PLANTS["1/s^2"][0]), rep.proposal, T).satisfied
    with pytest.raises(ho.InterpolationConditionError, match="unstable pole at 1 rad/s"):
        ho.check_interpolation_conditions(data_of(PLANTS["1/((s-1)(s+2))"][0], 1), M2, T)
    zero = data_of(ct.tf([1.0, 0.0], [1.0, 1.0]))
    rep0 = ho.interpolation_conditions(zero, M2, T)
    assert [c.kind for c in rep0.violations] == ["zero_at_origin"]
    assert "track a step" in rep0.message()
    assert rep0.proposal is None
    assert "no reference with M(0) = 1" in rep0.proposal_error
    with pytest.raises(ValueError, match="zero\\(s\\) at s = 0"):
        ho.admissible_reference(zero, 1.0)


def test_the_continuous_condition_is_not_enough_for_the_sampled_loop():
    data = data_of(PLANTS["1/((s-1)(s+2))"][0], 1)
    cont = ho.admissible_reference(data, 4.0)  # M(1) = 1 exactly
    assert abs(1.0 - m_at(cont, 1.0)) < 1e-9
    assert ho.interpolation_conditions(data, cont).satisfied
    sampled = ho.interpolation_conditions(data, cont, T)
    assert [c.kind for c in sampled.violations] == ["unstable_pole"]
    assert sampled.violations[0].value > 1e-3


def test_declared_disagreement_warns_and_positions_can_be_given():
    data = data_of(PLANTS["1/((s-1)(s+2))"][0], 2)
    M = ho.admissible_reference(data, 4.0, sampling_time=T)  # the validated pole at 1
    with pytest.warns(ho.UnstablePlantWarning, match="declare unstable_poles=2"):
        rep = ho.check_interpolation_conditions(data, M, T)
    assert rep.satisfied
    given = ho.admissible_reference(data, 4.0, sampling_time=T, unstable_poles=[1.0])
    assert abs(1.0 - m_at(ct.c2d(given, T, "zoh"), np.exp(T))) < 1e-9
    with pytest.raises(ValueError, match="right half-plane"):
        ho.admissible_reference(data, 4.0, unstable_poles=[-1.0])


def test_bad_arguments():
    data = data_of(ct.tf([1.0], [1.0, 1.0]))
    with pytest.raises(ValueError, match="bandwidth"):
        ho.admissible_reference(data, -1.0)
    with pytest.raises(TypeError, match="bandwidth"):
        ho.admissible_reference(data, "fast")
    with pytest.raises(ValueError, match="damping"):
        ho.admissible_reference(data, 1.0, damping=2.0)
    with pytest.raises(ValueError, match="relative_degree"):
        ho.admissible_reference(data, 1.0, relative_degree=0)
    with pytest.raises(ValueError, match="stable"):
        ho.interpolation_conditions(data, ct.tf([1.0], [1.0, -1.0]))
    M = ho.admissible_reference(data, 2.0, damping=0.7)
    assert_allclose(M.den[0][0], [1.0, 2.8, 4.0], rtol=1e-12)  # ζ = 0.7, ω = 2


def test_report_to_dict_is_plain_data():
    rep = ho.interpolation_conditions(data_of(PLANTS["1/s^2"][0]), M2, T)
    d = json.loads(json.dumps(rep.to_dict()))
    assert d["satisfied"] is False
    assert d["proposal"]["den"]
    assert d["conditions"][0]["kind"] == "integrators"


@pytest.mark.slow
def test_design_of_the_issue_cases_with_a_wrong_reference_is_never_certified():
    # 1/s² with M = 1/(s + 1)²: K* = s/(s + 2) cancels a plant integrator
    p = PLANTS["1/s^2"][0]
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        try:
            res = ho.design(data_of(p), M2, T)
        except ho.RefinementError:
            return
    assert res.loop_check.stable is not True or exact_radius(p, res.controller) < 1
