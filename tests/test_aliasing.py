import warnings

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho


def _exact(P, T, w):
    """Independent reference: python-control's ZOH model with its feedthrough delayed."""
    z = np.exp(1j * w * T)
    d = float(np.asarray(ct.ss(P).D)[0, 0])
    return np.asarray(ct.c2d(P, T, "zoh")(z)) - d * (1 - 1 / z)


@pytest.mark.parametrize("case", ["dc", "flex"])
def test_fifty_terms_match_the_exact_discrete_plant(case, dc, flex):
    ex = dc if case == "dc" else flex
    T = ex.sampling_time
    w = ex.hybrid_grid(T, 50)
    data = ho.FrequencyData.from_model(ex.plant, ho.alias_grid(w, T, 50))
    Pd, rep = ho.sampled_plant(data, T, aliasing=50, omega=w, full_output=True)
    err = np.abs(Pd.siso - _exact(ex.plant, T, w)) / np.abs(_exact(ex.plant, T, w))
    assert np.max(err) < 1e-4
    assert rep.interpolated == 0
    assert rep.extrapolated == 0
    assert Pd.sampling_time == T


def test_biproper_feedthrough_is_estimated(flex):
    data = flex.measured_data(2000)
    _, rep = ho.sampled_plant(data, flex.sampling_time, full_output=True)
    asym = rep.asymptote[0]
    assert asym.relative_degree == 0
    assert_allclose(asym.feedthrough, 0.03616, rtol=1e-4)


def test_strictly_proper_feedthrough_is_zero(dc):
    _, rep = ho.sampled_plant(dc.measured_data(500), dc.sampling_time, full_output=True)
    assert rep.asymptote[0].feedthrough == 0.0
    assert rep.asymptote[0].relative_degree == 2


def test_naive_sum_of_biproper_plant_misses(flex):
    # the same data and terms without the P∞ handling (sum of P·R) converge elsewhere
    T = flex.sampling_time
    w = flex.hybrid_grid(T, 20)
    K = 50
    g = ho.alias_grid(w, T, K)
    data = ho.FrequencyData.from_model(flex.plant, g)
    ks = np.arange(-K, K + 1)
    W = w[:, None] + ks * 2 * np.pi / T
    pw = np.asarray(flex.plant(1j * W.ravel())).reshape(W.shape)
    naive = (pw * ho.holder(1j * W, T)).sum(axis=1)
    exact = _exact(flex.plant, T, w)
    ours = ho.sampled_plant(data, T, aliasing=K, omega=w).siso
    assert np.max(np.abs(naive - exact) / np.abs(exact)) > 10 * np.max(
        np.abs(ours - exact) / np.abs(exact)
    )


def test_zero_terms_is_the_note_formula(dc):
    T = dc.sampling_time
    Pd = ho.sampled_plant(dc.data, T, aliasing=0)
    s = 1j * dc.omega
    assert_allclose(Pd.siso, np.asarray(dc.plant(s)) * ho.holder(s, T), rtol=1e-12)
    # and it is far from the exact plant at this large T (the note's assumption)
    err = np.abs(Pd.siso - _exact(dc.plant, T, dc.omega)) / np.abs(_exact(dc.plant, T, dc.omega))
    assert np.max(err) > 0.3


def test_interpolated_data_with_error_estimate(flex):
    T = flex.sampling_time
    w = flex.hybrid_grid(T, 30)
    Pd, rep = ho.sampled_plant(flex.measured_data(2000), T, omega=w, full_output=True)
    err = np.abs(Pd.siso - _exact(flex.plant, T, w)) / np.abs(_exact(flex.plant, T, w))
    assert rep.interpolated > 0
    assert np.max(err) < 1e-4
    # the estimate is of the right order (within a factor 30 either way)
    assert rep.max_relative_error > np.max(err) / 30
    assert rep.max_relative_error < 1e-3


def test_extrapolation_beyond_the_data_warns(dc):
    T = dc.sampling_time
    data = ho.FrequencyData.from_model(dc.plant, np.logspace(-1, 2, 300))
    with pytest.warns(ho.AliasingWarning, match="data stop"):
        _, rep = ho.sampled_plant(data, T, aliasing=40, omega=dc.omega, full_output=True)
    assert rep.extrapolated > 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ho.sampled_plant(data, T, aliasing="auto", omega=dc.omega)


def test_alias_grid():
    g = ho.alias_grid([1.0, 2.0], 1.0, 2)
    ws = 2 * np.pi
    expect = np.unique(np.abs(np.array([1.0, 2.0])[:, None] + np.arange(-2, 3) * ws))
    assert_allclose(g, expect)
    with pytest.raises(ValueError, match="Nyquist"):
        ho.alias_grid([4.0], 1.0, 1)
    with pytest.raises(ValueError, match="terms"):
        ho.alias_grid([1.0], 1.0, -1)


def test_sampled_plant_input_errors(dc):
    with pytest.raises(ValueError, match="Nyquist"):
        ho.sampled_plant(dc.measured_data(100), dc.sampling_time, omega=[1.0, 4.0])
    with pytest.raises(ValueError, match="below the lowest data frequency"):
        ho.sampled_plant(dc.data, dc.sampling_time, omega=[0.01, 1.0])
    with pytest.raises(ValueError, match="aliasing"):
        ho.sampled_plant(dc.data, dc.sampling_time, aliasing="many")
    with pytest.raises(TypeError, match="aliasing"):
        ho.sampled_plant(dc.data, dc.sampling_time, aliasing=2.5)


@pytest.mark.parametrize("name", ["dc_motor", "quadruple_tank"])
@pytest.mark.parametrize("chunk", [None, 20_000])
def test_auto_sums_reuse_their_terms_to_the_last_bit(name, chunk, monkeypatch):
    """aliasing="auto" keeps the plant values of each sum for the next, larger one: the
    result is that of the same number of terms evaluated afresh, bitwise (also when the
    frequencies are cut in chunks, which the kept blocks must straddle)."""
    from hlddc_opt import aliasing

    if chunk is not None:
        monkeypatch.setattr(aliasing, "CHUNK", chunk)
    ex = getattr(ho.examples, name)()
    data = ex.measured_data(800)
    T = ex.sampling_time
    w = ho.target_grid(data, T, 300)
    auto, rep = ho.sampled_plant(data, T, omega=w, full_output=True)
    assert rep.aliasing >= 64  # two sums at least were made and reused
    fresh, ref = ho.sampled_plant(data, T, aliasing=rep.aliasing, omega=w, full_output=True)
    assert np.array_equal(auto.response, fresh.response)
    for key in ("truncation_error", "interpolation_error", "relative_error"):
        assert np.array_equal(getattr(rep, key), getattr(ref, key)), key
    assert (rep.from_data, rep.interpolated) == (ref.from_data, ref.interpolated)


def test_loop_plant_is_the_sampled_plant_on_its_grid(dc, flex):
    """loop_plant skips the spline's error estimate (it does not report it): the values
    are sampled_plant's, bitwise."""
    for ex in (dc, flex):
        data, T = ex.measured_data(1000), ex.sampling_time
        pd, _ = ho.loop_plant(data, T)
        ref = ho.sampled_plant(data, T, omega=pd.omega, rtol=1e-6)
        assert np.array_equal(pd.response, ref.response)
        assert pd.sampling_time == T


def test_noise_stops_the_auto_sum_at_a_fraction_of_it(dc):
    """With `noise`, "auto" stops once the truncation error is below NOISE_FRACTION of
    the noise at every frequency: fewer terms, and a result that differs from the full
    sum's by no more than that (the estimate is an upper bound here)."""
    from hlddc_opt.aliasing import NOISE_FRACTION

    data = dc.measured_data(1000)
    rng = np.random.default_rng(3)
    n = (rng.standard_normal(data.nfreq) + 1j * rng.standard_normal(data.nfreq)) / np.sqrt(2)
    noisy = data.with_response(data.siso * (1 + 0.02 * n))
    T, w = dc.sampling_time, ho.target_grid(noisy, dc.sampling_time, 200)
    full, rep_full = ho.sampled_plant(noisy, T, omega=w, full_output=True)
    quick, rep = ho.sampled_plant(noisy, T, omega=w, noise=0.02, full_output=True)
    assert rep.aliasing < rep_full.aliasing
    rel = np.abs(quick.siso - full.siso) / np.abs(full.siso)
    assert np.max(rel) < NOISE_FRACTION * 0.02
    assert np.max(rep.truncation_error / np.abs(quick.siso)) < NOISE_FRACTION * 0.02
    # exact data and noise=0 are the sum to rtol, as before
    same = ho.sampled_plant(noisy, T, omega=w, noise=0.0)
    assert np.array_equal(same.response, full.response)


@pytest.mark.parametrize(
    ("noise", "error"), [(-0.1, ValueError), (np.nan, ValueError), ("x", TypeError)]
)
def test_noise_must_be_a_level(dc, noise, error):
    with pytest.raises(error, match="`noise`"):
        ho.sampled_plant(dc.measured_data(100), dc.sampling_time, noise=noise)


def _direct(monkeypatch):
    """Every alias term at every target frequency (the far interpolation off)."""
    from hlddc_opt import aliasing

    monkeypatch.setattr(aliasing, "far_applies", lambda n, k: False)


def test_node_sets_as_large_as_the_targets_are_not_tried():
    """`from_nodes` tries a node set only when it has fewer nodes than the targets: on
    64 targets, 33 nodes; a function they cannot interpolate gives None (the caller then
    sums at the targets), without the 65 nodes."""
    from hlddc_opt._alias_far import from_nodes

    w = np.linspace(1.0, 2.0, 64)
    asked = []

    def rough(x):
        asked.append(x.size)
        return {"f": np.sign(np.sin(40.0 * x))}

    assert from_nodes(rough, w, lambda key, fine: 1e-12) is None
    assert asked == [33]
    smooth = from_nodes(lambda x: {"f": np.exp(x)}, w, lambda key, fine: 1e-12 * np.abs(fine))
    assert smooth is not None
    assert smooth[2] == 32
    assert_allclose(smooth[0]["f"], np.exp(w), rtol=1e-13)


@pytest.mark.parametrize("name", ["dc_motor", "flexible_transmission", "quadruple_tank"])
def test_far_terms_interpolated_match_the_direct_sum(name, monkeypatch):
    """The terms |k| > NEAR from Chebyshev nodes: the same sum as every term at every
    frequency, to FAR_RTOL relative, and an error estimate that covers the difference."""
    from hlddc_opt._alias_far import FAR_RTOL

    ex = getattr(ho.examples, name)()
    data, T = ex.measured_data(2000), ex.sampling_time
    w = data.omega[data.omega < np.pi / T]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ho.AliasingWarning)  # flexible: terms beyond the data
        fast, rep = ho.sampled_plant(data, T, aliasing=128, omega=w, full_output=True)
        _direct(monkeypatch)
        slow, ref = ho.sampled_plant(data, T, aliasing=128, omega=w, full_output=True)
    mag = np.max(np.abs(slow.response), axis=(0, 1))
    diff = np.max(np.abs(fast.response - slow.response), axis=(0, 1))
    assert np.max(diff / mag) < 10 * FAR_RTOL
    # the spline's error estimate, interpolated too, and the interpolation's own added
    assert np.all(rep.interpolation_error >= ref.interpolation_error * (1 - 1e-3))
    assert np.max(rep.interpolation_error - ref.interpolation_error) <= 10 * FAR_RTOL * np.max(mag)
    assert (rep.from_data + rep.interpolated + rep.extrapolated) == (
        ref.from_data + ref.interpolated + ref.extrapolated
    )
    assert rep.extrapolated == ref.extrapolated
    assert np.allclose(rep.truncation_error, ref.truncation_error, rtol=1e-6, atol=1e-300)


def test_a_resonance_among_the_far_terms_falls_back_to_the_direct_sum(monkeypatch):
    """A lightly damped mode at 20.3 ω_s makes the far terms anything but smooth in ω:
    the interpolation's estimate refuses it and every term is summed at every target,
    the same values as the direct sum."""
    T = 0.1
    wn = 20.3 * 2 * np.pi / T
    P = ct.tf([1.0], [1.0, 1.0]) * ct.tf([wn**2], [1.0, 2e-4 * wn, wn**2])
    wd = np.unique(np.r_[np.logspace(-2, 4, 4000), np.linspace(0.99 * wn, 1.01 * wn, 2000)])
    data = ho.FrequencyData.from_model(P, wd)
    w = np.linspace(0.05, 0.98 * np.pi / T, 400)
    from hlddc_opt import aliasing

    seen = []
    real = aliasing.far_terms
    monkeypatch.setattr(aliasing, "far_terms", lambda *a: seen.append(real(*a)) or seen[-1])
    fast = ho.sampled_plant(data, T, aliasing=64, omega=w)
    assert seen == [None]  # tried, refused
    _direct(monkeypatch)
    slow = ho.sampled_plant(data, T, aliasing=64, omega=w)
    assert np.array_equal(fast.response, slow.response)


def test_data_on_the_alias_grid_are_read_at_every_term():
    """Data measured on alias_grid: the first aliases are data frequencies, so every
    term is read from the data (none interpolated), as the grid promises."""
    P, T = ct.tf([1.0], [1.0, 1.0, 1.0]), 0.5
    w = np.linspace(0.05, 0.95 * np.pi / T, 300)
    data = ho.FrequencyData.from_model(P, ho.alias_grid(w, T, 70))
    _, rep = ho.sampled_plant(data, T, aliasing=64, omega=w, full_output=True)
    assert rep.interpolated == 0
    assert rep.from_data == w.size * 129
