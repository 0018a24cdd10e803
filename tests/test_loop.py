import control as ct
import numpy as np
import pytest

import hlddc_opt as ho


@pytest.mark.parametrize("case", ["dc", "flex"])
@pytest.mark.parametrize("which", ["tustin_note", "hlddc_note"])
@pytest.mark.parametrize("gain", [1.0, 4.0, 8.0, -1.0])
def test_data_based_check_agrees_with_the_exact_loop(case, which, gain, dc, flex):
    ex = dc if case == "dc" else flex
    K = getattr(ex, which) * gain
    chk = ho.loop_check(ex.measured_data(1000), K, n=2000)
    exact = ho.evaluate(ex.plant, ex.reference, K, t_final=5 * ex.sampling_time)
    assert chk.stable == exact.stable
    assert not chk.approximate


def test_integrator_is_indented(dc):
    chk = ho.loop_check(dc.measured_data(1000), dc.hlddc_note)
    assert chk.circle_poles == 1
    assert chk.unstable_controller_poles == 0
    assert chk.winding == 0
    # the modulus margin is 1/peak sensitivity, from the exact discrete plant
    Pd = ho.discretize(dc.plant, dc.sampling_time)
    z = np.exp(1j * chk.omega * dc.sampling_time)
    S = 1 / (1 + np.asarray(Pd(z)) * np.asarray(dc.hlddc_note(z)))
    assert abs(chk.modulus_margin - 1 / np.max(np.abs(S))) < 1e-3


def test_data_below_nyquist_only_is_approximate(dc):
    # the alias terms are extrapolated: reported in the result, not warned about
    chk = ho.loop_check(dc.data, dc.hlddc_note, aliasing=5)
    assert chk.approximate
    assert chk.reasons


def test_loop_check_input_errors(dc):
    with pytest.raises(ValueError, match="controller"):
        ho.loop_check(dc.measured_data(100), dc.ideal_note)
    with pytest.raises(TypeError, match="controller"):
        ho.loop_check(dc.measured_data(100), np.ones(3))
    with pytest.raises(ValueError, match="continuous-time"):
        ho.loop_check(ho.FrequencyData.from_model(ct.c2d(dc.plant, 0.9), dc.omega), dc.hlddc_note)
