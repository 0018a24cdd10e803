"""The model helpers: a state space's response batched, the asymptote's kept ZOH."""

import warnings

import control as ct
import numpy as np
import pytest

import hlddc_opt as ho
from hlddc_opt._models import evaluate_model
from hlddc_opt.asymptote import HighFrequencyAsymptote


@pytest.mark.parametrize(("n", "p", "m", "dt"), [(2, 1, 1, 0), (6, 1, 1, 0.1), (4, 2, 2, 0.5)])
def test_a_state_space_response_is_python_controls_to_the_last_bit(n, p, m, dt):
    """The batched solves give python-control's values (its per-point fallback) exactly,
    as a contiguous (p, m, N) array, also beyond one batch of points."""
    rng = np.random.default_rng(n)
    sys = ct.ss(ct.rss(n, p, m, strictly_proper=False))
    if dt:
        sys = ct.c2d(sys, dt)
        pts = np.exp(1j * np.linspace(0.0, np.pi / dt, 5000) * dt)
    else:
        pts = 1j * np.logspace(-2, 2, 5000) + 1e-3 * rng.standard_normal(5000)
    got = evaluate_model(sys, pts)
    with np.errstate(divide="ignore", invalid="ignore"):
        want = np.asarray(sys(pts, squeeze=False))
    assert got.shape == (p, m, pts.size)
    assert got.flags.c_contiguous
    assert np.array_equal(got, want)


def test_a_point_at_a_pole_is_left_to_python_control():
    sys = ct.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = evaluate_model(sys, [0j, -1 + 0j, 1j])[0, 0]
    assert got[0] == pytest.approx(0.5)
    assert np.isinf(got[1].real)
    assert got[2] == pytest.approx(1 / (-1 + 3j + 2))
    assert any("singular" in str(w.message) for w in caught)


def test_the_asymptotes_sampled_values_follow_their_own_period_and_coefficients():
    """The kept ZOH matrices belong to one (asymptote, T): two periods and two
    asymptotes each give the exact ZOH model of their own strictly proper part."""
    base = {"feedthrough_source": "estimated", "fit_band": (1.0, 2.0), "fit_residual": 0.0,
            "slope": -2.0}  # fmt: skip
    a1 = HighFrequencyAsymptote(feedthrough=0.0, relative_degree=2, pole=3.0,
                                coefficients=np.array([2.0, -1.0]), **base)  # fmt: skip
    a2 = HighFrequencyAsymptote(feedthrough=0.5, relative_degree=1, pole=3.0,
                                coefficients=np.array([2.0, -1.0, 0.3]), **base)  # fmt: skip
    for asym in (a1, a2, a1):
        for t in (0.1, 0.7, 0.1):
            w = np.linspace(0.05, np.pi / t, 50)
            z = np.exp(1j * w * t)
            exact = ct.c2d(asym.strictly_proper_part(), t, "zoh")(z) + asym.feedthrough / z
            np.testing.assert_allclose(asym.sampled(w, t), exact, rtol=1e-10)


def test_the_discrete_reference_of_a_design_is_unchanged():
    """`ideal_discrete` with the ZOH reference: M_d from the batched response equals
    python-control's evaluation of the same discretised model."""
    dc = ho.examples.dc_motor()
    data = dc.measured_data(300)
    grid = data.omega[data.omega < np.pi / dc.sampling_time]
    _, info = ho.ideal_discrete(data, dc.reference, dc.sampling_time, grid=grid,
                                reference_sampling="zoh", full_output=True)  # fmt: skip
    md = ho.discretize(dc.reference, dc.sampling_time)
    z = np.exp(1j * info["reference"].omega * dc.sampling_time)
    assert np.array_equal(info["reference"].response, np.asarray(md(z, squeeze=False)))
