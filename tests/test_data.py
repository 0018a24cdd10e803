import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho

W = np.logspace(-1, 2, 30)


def test_siso_layout_and_views():
    h = 1.0 / (1j * W + 1)
    d = ho.FrequencyData(W, h)
    assert d.response.shape == (1, 1, 30)
    assert d.shape == (1, 1)
    assert d.issiso
    assert not d.isdiscrete
    assert_allclose(d.siso, h)
    assert_allclose(d.points, 1j * W)
    with pytest.raises(ValueError, match="read-only"):
        d.response[0, 0, 0] = 0


def test_mimo_layout():
    h = np.ones((2, 3, W.size), dtype=complex)
    d = ho.FrequencyData(W, h)
    assert d.shape == (2, 3)
    assert not d.issiso
    with pytest.raises(ValueError, match="SISO"):
        _ = d.siso


@pytest.mark.parametrize(
    ("omega", "match"),
    [
        ([1.0, 3.0, 2.0], "strictly increasing"),
        ([1.0, 2.0, 2.0], "duplicates"),
        ([1.0, np.nan, 3.0], "finite"),
        ([1.0, np.inf], "finite"),
        ([0.0, 1.0, 2.0], "> 0"),
        ([-1.0, 1.0, 2.0], "> 0"),
        ([], "non-empty"),
        ([[1.0, 2.0]], "1-D"),
    ],
)
def test_bad_omega(omega, match):
    n = np.size(omega)
    with pytest.raises(ValueError, match=match):
        ho.FrequencyData(omega, np.ones(max(n, 1)))


def test_complex_omega_is_a_type_error():
    with pytest.raises(TypeError, match="omega"):
        ho.FrequencyData([1 + 1j, 2.0], [1.0, 2.0])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, complex(np.nan, 1)])
def test_nonfinite_response(bad):
    h = np.ones(W.size, dtype=complex)
    h[5] = bad
    with pytest.raises(ValueError, match="`response` must be finite"):
        ho.FrequencyData(W, h)


@pytest.mark.parametrize("shape", [(29,), (31,), (2, 30), (1, 1, 29), (2, 2, 2, 30)])
def test_response_wrong_shape(shape):
    with pytest.raises(ValueError, match="`response` must have shape"):
        ho.FrequencyData(W, np.ones(shape))


def test_discrete_data_must_stay_below_nyquist():
    with pytest.raises(ValueError, match="Nyquist"):
        ho.FrequencyData([1.0, 4.0], [1.0, 1.0], sampling_time=1.0)
    d = ho.FrequencyData([1.0, 3.0], [1.0, 1.0], sampling_time=1.0)
    assert_allclose(d.points, np.exp(1j * np.array([1.0, 3.0])))


@pytest.mark.parametrize("t", [0.0, -1.0, np.inf, np.nan])
def test_bad_sampling_time(t):
    with pytest.raises(ValueError, match="sampling_time"):
        ho.FrequencyData([1.0], [1.0], sampling_time=t)


def test_from_model_tf_ss_callable_frd_agree():
    P = ct.tf([1.0, 2.0], [1.0, 3.0, 5.0])
    ref = np.asarray(P(1j * W))
    for src in (P, ct.ss(P), lambda s: (s + 2) / (s**2 + 3 * s + 5), ct.frd(P, W)):
        d = ho.FrequencyData.from_model(src, W)
        assert_allclose(d.siso, ref, rtol=1e-12)
        assert d.sampling_time is None


def test_from_model_discrete_gives_discrete_data():
    Pd = ct.tf([1.0], [1.0, -0.5], 0.1)
    w = np.linspace(0.1, 30.0, 20)
    d = ho.FrequencyData.from_model(Pd, w)
    assert d.sampling_time == 0.1
    assert_allclose(d.siso, 1.0 / (np.exp(1j * w * 0.1) - 0.5))


def test_from_model_rejects_other_types():
    with pytest.raises(TypeError, match="plant"):
        ho.FrequencyData.from_model("P", W)


def test_frd_roundtrip_and_as_frequency_data():
    from hlddc_opt.data import as_frequency_data

    d = ho.FrequencyData.from_model(ct.tf([1.0], [1.0, 1.0]), W)
    back = as_frequency_data(d.to_frd())
    assert_allclose(back.response, d.response)
    assert_allclose(back.omega, d.omega)
    with pytest.raises(TypeError, match="FrequencyData"):
        as_frequency_data(np.ones(3))


def test_select_band_relative_error():
    P = ct.tf([1.0], [1.0, 1.0])
    d = ho.FrequencyData.from_model(P, W)
    b = d.band(1.0, 10.0)
    assert np.all((b.omega >= 1.0) & (b.omega < 10.0))
    assert_allclose(d.relative_error(P), 0.0, atol=1e-14)
    doubled = d.with_response(2 * d.response)
    assert_allclose(doubled.relative_error(P), 0.5, rtol=1e-12)
    assert doubled.sampling_time is None
    assert_allclose(d.relative_error(2 * P), 1.0, rtol=1e-12)
    with pytest.raises(ValueError, match="continuous"):
        d.relative_error(ct.c2d(P, 0.1))
