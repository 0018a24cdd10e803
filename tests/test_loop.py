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


def test_the_contour_is_made_once_per_plant_and_error(dc):
    # issue 21: a refinement checks every iterate on the same plant; the contour (the
    # low-frequency asymptote fit, the splines) is kept for it, and the verdict is the
    # one of a fresh contour
    from hlddc_opt.loop import _contour

    t = dc.sampling_time
    pd, _ = ho.loop_plant(dc.measured_data(500), t)
    err = np.full(pd.nfreq, 1e-4)
    first = _contour.contour_for(pd, t, err)
    assert _contour.contour_for(pd, t, err.copy()) is first
    assert _contour.contour_for(pd, t, 2 * err) is not first
    assert _contour.contour_for(pd, t, None) is not first
    k = ct.c2d(ct.tf([2.0, 1.0], [1.0, 4.0]), t, "tustin")
    cached = ho.nyquist_check(pd, k, error=err)
    _contour._CONTOURS.clear()
    fresh = ho.nyquist_check(pd, k, error=err)
    assert (cached.stable, cached.winding) == (fresh.stable, fresh.winding)
    assert cached.robust_margin == fresh.robust_margin
    np.testing.assert_array_equal(cached.loop, fresh.loop)


@pytest.mark.parametrize("d", [0.0, 0.7])
def test_model_zeros_are_python_controls(d):
    from hlddc_opt._models import model_zeros

    rng = np.random.default_rng(4)
    a = np.diag([0.5, -0.3, 0.8]) + 0.1 * rng.standard_normal((3, 3))
    sys = ct.ss(a, rng.standard_normal((3, 1)), rng.standard_normal((1, 3)), d, 0.1)
    ours = np.sort_complex(model_zeros(sys))
    theirs = np.atleast_1d(ct.zeros(sys))
    theirs = np.sort_complex(theirs[np.isfinite(theirs)])
    assert ours.size == (3 if d else 2)
    np.testing.assert_allclose(ours, theirs, rtol=1e-10)
    tf = ct.tf([1.0, -0.5], [1.0, 0.2, 0.1], 0.1)
    np.testing.assert_allclose(model_zeros(tf), [0.5])
