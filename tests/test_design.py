"""The foundation's must-shows on the note's two examples."""

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho


def test_lddc_finds_order_two_and_the_ideal_controller(dc):
    K = ho.design_lddc(dc.data_lddc, dc.reference)
    assert len(K.den[0][0]) - 1 == 2
    assert_allclose(K.num[0][0], [0.5, 6.0, 10.01], rtol=1e-6, atol=1e-6)
    assert_allclose(K.den[0][0], [1.0, 2.0, 0.0], rtol=1e-6, atol=1e-6)


def test_tustin_baseline_reproduces_the_note(dc):
    Kt = ho.tustin_baseline(dc.data_lddc, dc.reference, dc.sampling_time)
    assert Kt.dt == dc.sampling_time
    assert_allclose(Kt.num[0][0], [2.751, 1.607, -0.09104], rtol=1e-3)
    assert_allclose(Kt.den[0][0], [1.0, -1.053, 0.05263], rtol=1e-3)


@pytest.fixture(scope="module")
def dc_loewner(dc):
    return ho.design(dc.data, dc.reference, dc.sampling_time, order=2, target="note")


def test_hybrid_loewner_design_dc_motor(dc, dc_loewner):
    res = dc_loewner
    assert isinstance(res.controller, ct.TransferFunction)
    assert res.controller.dt == dc.sampling_time
    assert res.order == 2
    poles = res.poles
    assert np.all(np.abs(poles) <= 1.0 + 1e-12)
    assert np.min(np.abs(poles - 1.0)) < 1e-6  # the integrator
    ev = ho.evaluate(dc.plant, dc.reference, res.controller)
    assert ev.stable
    assert ev.overshoot <= 1.0
    assert res.max_error <= 0.35
    # the note's printed K_d on the same target: 0.32
    assert_allclose(np.max(res.target.relative_error(dc.hlddc_note)), 0.32, atol=0.01)


def test_design_result_diagnostics(dc_loewner):
    res = dc_loewner
    assert res.loewner.fit.order >= 12
    assert res.loewner.projection.unstable_poles.size > 0
    assert res.loewner.reduction is not None
    assert res.loewner.reduction.hankel_singular_values.size > 0
    assert res.error.shape == (res.target.nfreq,)
    with pytest.raises(AttributeError):
        res.order = 3  # frozen


@pytest.fixture(scope="module")
def flex_designs(flex):
    T = flex.sampling_time
    tus = ho.tustin_baseline(flex.data_lddc, flex.reference, T, order=8)
    res = ho.design(flex.data, flex.reference, T, order=8, target="note")
    return tus, res


def test_flexible_transmission_loewner_vs_tustin(flex, flex_designs):
    tus, res = flex_designs
    ev_t = ho.evaluate(flex.plant, flex.reference, tus)
    ev_l = ho.evaluate(flex.plant, flex.reference, res.controller)
    assert ev_t.stable
    assert ev_l.stable
    assert res.median_error < np.median(res.target.relative_error(tus))
    assert ev_l.ise <= 2.0 * ev_t.ise


def test_flexible_transmission_ideal_has_rhp_poles(flex):
    # K* from these data has right-half-plane poles near 40 and 140.5: the baseline
    # needs the continuous stable projection
    K = ho.ideal_continuous(flex.data_lddc, flex.reference)
    fit = ho.Loewner(K).fit()
    proj = ho.stable_projection(fit.system)
    assert np.any(proj.unstable_poles.real > 20)
    Kc = ho.design_lddc(flex.data_lddc, flex.reference, order=8)
    assert np.all(np.asarray(ct.poles(Kc)).real <= 1e-12)


def test_design_input_errors(dc):
    T = dc.sampling_time
    with pytest.raises(ValueError, match="order"):
        ho.design(dc.data, dc.reference, T, order=0)
    # issue 10: data past Nyquist, the usual case, are used by the default (the exact
    # target); the note's formula, asked for, takes its target below Nyquist
    res = ho.design(dc.data_lddc, dc.reference, T, order=2, method="loewner")
    assert res.options["aliasing"] != 0
    note = ho.design(dc.data_lddc, dc.reference, T, order=2, target="note")
    assert note.grid[-1] < np.pi / T
    with pytest.raises(ValueError, match="`target` must be 'exact' or 'note'"):
        ho.design(dc.data_lddc, dc.reference, T, order=2, target="ideal")
    with pytest.raises(ValueError, match="sampling_time"):
        ho.design(dc.data, dc.reference, -T, order=2)
    with pytest.raises(ValueError, match="method"):
        ho.design(dc.data, dc.reference, T, order=2, method="magic")
    with pytest.raises(ValueError, match="larger than the data allow"):
        ho.design_lddc(ho.FrequencyData.from_model(dc.plant, [1.0, 2.0]), dc.reference, order=5)
    with pytest.raises(TypeError, match="refinement options"):
        ho.design(dc.data, dc.reference, T, order=2, stability_radiu=0.9)
    with pytest.raises(ValueError, match="continuous-time frequency data"):
        ho.design(ho.FrequencyData.from_model(ct.c2d(dc.plant, T), dc.omega), dc.reference, T)
