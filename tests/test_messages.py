"""Issue 10, item 3: messages a user understands, for input the numerical core refuses."""

import control as ct
import numpy as np
import pytest

import hlddc_opt as ho

EXACT = {"aliasing": "auto", "reference_sampling": "zoh"}


@pytest.fixture(scope="module")
def measured(dc):
    return dc.measured_data(300)


@pytest.mark.parametrize("gain", [1.0, 0.0])
def test_static_reference_is_refused_for_what_it_is(dc, measured, gain):
    with pytest.raises(ValueError, match=r"static gain \(M = \[\[" + str(gain)):
        ho.design(measured, ct.tf(gain, 1), dc.sampling_time, order=2, **EXACT)
    with pytest.raises(ValueError, match="dynamic reference"):
        ho.ideal_continuous(measured, ct.ss([], [], [], [[gain]]))


def test_mimo_data_with_a_siso_reference_name_the_shape(dc, measured):
    """MIMO designs exist now (issue 12): the message is the reference's shape."""
    h = measured.siso
    mimo = ho.FrequencyData(measured.omega, np.stack([[h, h], [h, h]]))
    with pytest.raises(ValueError, match=r"`reference` must be 2x2 .* got 1x1"):
        ho.design(mimo, dc.reference, dc.sampling_time, order=2, **EXACT)


@pytest.mark.parametrize(
    ("value", "kind", "match"),
    [
        ("abc", TypeError, "`feedthrough` must be a real number"),
        (np.nan, ValueError, "`feedthrough` must be finite"),
        ([1.0, 2.0], ValueError, r"`feedthrough` must be a scalar or have shape \(1, 1\)"),
    ],
)
def test_bad_feedthrough_names_the_argument(dc, measured, value, kind, match):
    with pytest.raises(kind, match=match):
        ho.design(measured, dc.reference, dc.sampling_time, order=2, feedthrough=value, **EXACT)
    with pytest.raises(kind, match=match):
        ho.sampled_plant(measured, dc.sampling_time, feedthrough=value)


def test_too_many_alias_terms_is_a_clear_error_not_a_memory_error(dc, measured):
    with pytest.raises(ValueError, match=r"`aliasing` = 1000000000 .* above the limit"):
        ho.sampled_plant(measured, dc.sampling_time, aliasing=10**9)
    grid = np.linspace(0.01, 3.0, 5000)
    with pytest.raises(ValueError, match=r"plant evaluations, above the limit"):
        ho.sampled_plant(measured, dc.sampling_time, aliasing=50_000, omega=grid)


def test_order_beyond_three_points_is_an_error_and_order_one_holds_the_integrator(dc):
    three = ho.FrequencyData.from_model(dc.plant, [0.1, 0.5, 1.0])
    res = ho.design(three, dc.reference, dc.sampling_time, order=1, target="note")
    assert res.order == 1
    assert abs(res.poles[0] - 1.0) < 1e-15  # the integrator, exactly
    with pytest.raises(ValueError, match="larger than the data allow: 3 frequencies"):
        ho.design(three, dc.reference, dc.sampling_time, order=2, target="note")


def test_a_dense_pencil_too_large_is_refused_before_it_is_formed():
    w = np.linspace(0.01, 3.0, 20_000)
    big = ho.FrequencyData(w, 1.0 / (1.0 + 1j * w), 0.9)
    with pytest.raises(ValueError, match=r"dense Loewner pencil would need about .* GiB"):
        ho.Loewner(big)
