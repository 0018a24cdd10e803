"""Plant facts from data (hlddc_opt.plant): slopes, validated unstable poles and RHP zeros."""

import json
import warnings

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho
from hlddc_opt import ideal, plant

W = np.logspace(-2, 4, 2000)
LAG3 = ct.tf([1.0], [1.0, 3.0, 3.0, 1.0])
UNSTABLE = {
    "(s-1)(s+2)": (ct.tf([1.0], [1.0, 1.0, -2.0]), [1.0]),
    "(s-1)(s+1)^2": (ct.tf([1.0], [1.0, 1.0, -1.0, -1.0]), [1.0]),
    "pair": (ct.tf([1.0], np.polymul([1.0, -0.4, 4.04], [1.0, 1.0])), [0.2 + 2j, 0.2 - 2j]),
}


def noisy(p, rng, level=0.02, omega=W, **kw):
    h = ho.FrequencyData.from_model(p, omega).siso
    e = rng.standard_normal(h.size) + 1j * rng.standard_normal(h.size)
    return ho.FrequencyData(omega, h * (1 + level / np.sqrt(2) * e), std=level, **kw)


def test_moved_functions_are_the_same_objects():
    assert ho.plant_integrators is plant.plant_integrators is ideal.plant_integrators
    assert ho.unstable_plant_poles is plant.unstable_plant_poles is ideal.unstable_plant_poles


def test_slopes_give_integrators_and_zeros_at_origin():
    w = np.logspace(-3, 2, 300)
    for p, ell, m in [
        (ct.tf([1.0], [1.0, 1.0, 0.0, 0.0]), 2, 0),
        (ct.tf([1.0, 0.0], [1.0, 1.0]), 0, 1),
        (ct.tf([1.0, 0.0, 0.0], [1.0, 2.0, 1.0]), 0, 2),
        (LAG3, 0, 0),
    ]:
        data = ho.FrequencyData.from_model(p, w)
        assert ho.plant_integrators(data) == ell
        assert ho.plant_zeros_at_origin(data) == m
        facts = ho.plant_facts(data)
        assert (facts.integrators, facts.zeros_at_origin) == (ell, m)


@pytest.mark.parametrize("n", [200, 500, 1000, 2000, 5000])
def test_no_false_alarm_on_a_stable_third_order_lag(n):
    # main: a spurious pair at 2.74 ± 1e-4j at N = 2000 (a pole at 1.077 at N = 1000
    # on this machine: the fit of a triple pole has a 380 % error there)
    data = ho.FrequencyData.from_model(LAG3, np.logspace(-2, 4, n))
    facts = ho.plant_facts(data)
    assert facts.unstable_poles.size == 0
    assert facts.rhp_zeros.size == 0
    assert ho.compare_declared(data, facts) is None


@pytest.mark.parametrize("name", list(UNSTABLE))
def test_true_unstable_poles_are_found(name, rng):
    p, poles = UNSTABLE[name]
    exact = ho.unstable_plant_poles(ho.FrequencyData.from_model(p, W))
    assert_allclose(np.sort_complex(exact), np.sort_complex(poles), rtol=1e-6)
    facts = ho.plant_facts(noisy(p, rng))  # 2 % noise, its std given
    assert facts.determined
    assert_allclose(np.sort_complex(facts.unstable_poles), np.sort_complex(poles), rtol=0.02)
    assert np.all(facts.pole_spread < 0.05)


def test_spurious_candidates_are_rejected_with_a_reason():
    # a stable plant whose fit is poor: a candidate needs a second fit and a stable fit
    # that cannot explain the data
    facts = ho.plant_facts(ho.FrequencyData.from_model(LAG3, np.logspace(-2, 4, 1000)))
    assert facts.unstable_poles.size == 0
    for value, why in facts.rejected:
        assert isinstance(why, str)
        assert np.real(value) > 0


@pytest.mark.slow
def test_rhp_zero_is_found_and_zero_beyond_the_band_is_not(rng):
    p = ct.tf([-1.0, 2.0], [1.0, 3.0, 2.0])  # zero at s = 2
    assert_allclose(ho.rhp_plant_zeros(ho.FrequencyData.from_model(p, W)), [2.0], rtol=1e-6)
    assert_allclose(ho.rhp_plant_zeros(noisy(p, rng)), [2.0], rtol=0.02)
    far = ct.tf([-1.0, 1e5], [1.0, 3.0, 2.0])  # zero at 1e5 rad/s, data to 1e4
    facts = ho.plant_facts(ho.FrequencyData.from_model(far, W))
    assert facts.rhp_zeros.size == 0
    assert any("beyond the data band" in why for _, why in facts.rejected)


def test_compare_declared_names_the_disagreement():
    p = UNSTABLE["(s-1)(s+2)"][0]
    resp = ho.FrequencyData.from_model(p, W).response
    msg = ho.compare_declared(ho.FrequencyData(W, resp, unstable_poles=2))
    assert "unstable_poles=2" in msg
    assert "shows 1 at 1 rad/s" in msg
    assert ho.compare_declared(ho.FrequencyData(W, resp, unstable_poles=1)) is None
    undeclared = ho.compare_declared(ho.FrequencyData(W, resp))
    assert "none declared" in undeclared
    assert "unstable_poles=1" in undeclared


def test_no_fit_no_conclusion():
    # white noise: no rational fit reproduces it, nothing is concluded
    rng = np.random.default_rng(3)
    h = rng.standard_normal(400) + 1j * rng.standard_normal(400)
    facts = ho.plant_facts(ho.FrequencyData(np.logspace(-1, 2, 400), h))
    assert not facts.determined
    assert facts.estimated_unstable is None
    assert "no rational fit" in facts.reason
    two = ho.FrequencyData(W[:50], np.ones((2, 2, 50)))
    assert not ho.plant_facts(two).determined


def test_facts_to_dict_is_plain_data():
    facts = ho.plant_facts(ho.FrequencyData.from_model(UNSTABLE["pair"][0], W))
    d = json.loads(json.dumps(facts.to_dict()))
    assert d["determined"]
    assert len(d["unstable_poles"]) == 2
    assert d["fit_order"] == 3


def test_design_on_the_stable_lag_does_not_warn_of_unstable_poles():
    # main, N = 2000: "UnstablePlantWarning: ... 2 unstable pole(s) at 2.7421 ± 0.0001j"
    data = ho.FrequencyData.from_model(LAG3, W)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = ho.design(data, ct.tf([1.0], [1.0, 2.0, 1.0]), 0.1)
    assert not [c for c in caught if issubclass(c.category, ho.UnstablePlantWarning)]
    assert res.loop_check.plant_unstable_poles == 0


def test_facts_without_the_zeros_make_no_confirming_fit_for_a_zero():
    """The loop checks need the poles alone: plant_facts(zeros=False) of a plant with an
    RHP zero and no unstable pole stops at the first acceptable fit (nothing to
    confirm), and says the zeros were not examined; the full facts confirm the zero."""
    P = ct.tf([-1.0, 2.0], [1.0, 3.0, 2.0])  # zero at s = 2, stable poles
    w = np.logspace(-2, 3, 500)
    rng = np.random.default_rng(5)
    e = (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)) / np.sqrt(2)
    data = ho.FrequencyData(w, np.asarray(P(1j * w)).ravel() * (1 + 0.01 * e))
    full = ho.plant_facts(data)
    poles_only = ho.plant_facts(data, zeros=False)
    assert full.rhp_zeros.size == 1
    assert abs(full.rhp_zeros[0] - 2.0) < 0.1
    assert "checked against 1 other" in full.reason
    assert poles_only.rhp_zeros.size == 0
    assert "checked against 0 other" in poles_only.reason
    assert "RHP zeros not examined" in poles_only.reason
    assert poles_only.unstable_poles.size == full.unstable_poles.size == 0
