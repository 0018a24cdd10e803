import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho


def test_ideal_continuous_matches_formula(dc):
    K = ho.ideal_continuous(dc.data_lddc, dc.reference)
    s = 1j * dc.omega_lddc
    P = np.asarray(dc.plant(s))
    M = np.asarray(dc.reference(s))
    assert_allclose(K.siso, M / (P * (1 - M)), rtol=1e-12)
    # the note's K* = (0.5s² + 6s + 10.01)/(s² + 2s)
    assert_allclose(K.siso, np.asarray(dc.ideal_note(s)), rtol=1e-10)


def test_ideal_discrete_is_note_formula(dc):
    Psi = ho.ideal_discrete(dc.data, dc.reference, dc.sampling_time)
    s = 1j * dc.omega
    R = (1 - np.exp(-s * dc.sampling_time)) / (s * dc.sampling_time)
    P = np.asarray(dc.plant(s))
    M = np.asarray(dc.reference(s))
    assert Psi.sampling_time == dc.sampling_time
    assert_allclose(Psi.siso, M / (P * R * (1 - M)), rtol=1e-12)


def test_holder():
    T = 0.3
    s = np.array([0.0, 1e-12j, 2j, 50j])
    r = ho.holder(s, T)
    assert r[0] == 1.0
    assert_allclose(r[1:], [1.0, *((1 - np.exp(-s[2:] * T)) / (s[2:] * T))], rtol=1e-12)


def test_zero_plant_response_is_refused():
    w = np.array([1.0, 2.0, 3.0])
    d = ho.FrequencyData(w, [1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match=r"zero .* omega = 2"):
        ho.ideal_continuous(d, ct.tf([1], [1, 1]))


def test_reference_equal_to_one_is_refused():
    # M(s) = 2s/(s² + 2s + 1) is stable and proper, and M(j·1) = 2j/(2j) = 1 exactly
    M = ct.tf([2.0, 0.0], [1.0, 2.0, 1.0])
    d = ho.FrequencyData([1.0, 2.0], [1.0, 1.0])
    with pytest.raises(ValueError, match=r"M\(jω\) = I at omega = 1"):
        ho.ideal_continuous(d, M)


def test_reference_checks(dc):
    with pytest.raises(ValueError, match="continuous"):
        ho.ideal_continuous(dc.data_lddc, ct.c2d(dc.reference, 0.1))
    with pytest.raises(ValueError, match="stable"):
        ho.ideal_continuous(dc.data_lddc, ct.tf([1], [1, -1]))
    with pytest.raises(ValueError, match="proper"):
        ho.ideal_continuous(dc.data_lddc, ct.tf([1, 0, 0], [1, 1]))
    with pytest.raises(TypeError, match="reference"):
        ho.ideal_continuous(dc.data_lddc, lambda s: 1 / (s + 1))


def test_discrete_plant_data_is_refused(dc):
    d = ho.FrequencyData.from_model(ct.c2d(dc.plant, 0.9), dc.omega)
    with pytest.raises(ValueError, match="continuous-time frequency data"):
        ho.ideal_discrete(d, dc.reference, 0.9)


@pytest.mark.parametrize("t", [0.0, -0.9])
def test_bad_sampling_time(dc, t):
    with pytest.raises(ValueError, match="sampling_time"):
        ho.ideal_discrete(dc.data, dc.reference, t)


def test_nyquist_is_an_error_not_a_silent_drop(dc):
    # 100 points up to 1e3 rad/s are far above the Nyquist frequency 3.49 rad/s
    with pytest.raises(ValueError, match="Nyquist"):
        ho.ideal_discrete(dc.data_lddc, dc.reference, dc.sampling_time)
    with pytest.raises(ValueError, match="Nyquist"):
        ho.ideal_discrete(dc.data_lddc, dc.reference, dc.sampling_time, grid=[1.0, 3.5])
    # with an explicit grid below Nyquist the data above it are accepted
    Psi = ho.ideal_discrete(dc.data_lddc, dc.reference, dc.sampling_time, grid=dc.omega)
    assert Psi.nfreq == dc.omega.size
