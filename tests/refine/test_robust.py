"""One controller for several plants, and hard bounds on the loop (issue 20).

Every verdict is judged against an independent exact loop: the plant discretised with
its zero-order hold (:func:`hlddc_opt.discretize`), the closed-loop poles from the
state space, the maps ``S``, ``K S``, ``T`` on a dense grid of the unit circle.
"""

import control as ct
import numpy as np
import pytest

import hlddc_opt as ho

LOADS = (1.0, 0.8)  # the DC motor's mechanical time constant scaled


@pytest.fixture(scope="module")
def family(dc):
    """The DC motor and a second load: the plants and their measured data."""
    plants = []
    for s in LOADS:
        num, den = dc.plant.num[0][0], dc.plant.den[0][0]
        plants.append(ct.tf(num, [den[0] * s, den[1] * np.sqrt(s), den[2]]))
    grid = dc.measured_data(600).omega
    return plants, [ho.FrequencyData.from_model(p, grid) for p in plants]


def _dense_maps(plant, controller, T, n=20000):
    """``S, K S, T`` of the exact sampled-data loop on a dense grid up to Nyquist."""
    w = np.linspace(1e-4, np.pi / T * (1 - 1e-9), n)
    z = np.exp(1j * w * T)
    pd = np.asarray(ho.discretize(plant, T)(z)).ravel()
    k = np.asarray(controller(z)).ravel()
    s = 1.0 / (1.0 + pd * k)
    return s, k * s, pd * k * s


def _closed_loop_radius(plant, controller, T, delay=0.0):
    """Spectral radius of the exact discrete closed loop (plant with an input delay)."""
    pd = ho.discretize(plant, T, input_delay=delay)
    return float(np.max(np.abs(ct.poles(ct.feedback(pd * ct.ss(controller), 1)))))


@pytest.fixture(scope="module")
def designs(dc, family):
    _plants, data = family
    T = dc.sampling_time
    out = {"nominal": [ho.design(d, dc.reference, T, order=2) for d in data]}
    for method in ("convex", "nonlinear"):
        for agg in ("worst", "mean"):
            out[method, agg] = ho.design(
                data, dc.reference, T, order=2, method=method, aggregate=agg
            )
    return out


@pytest.mark.slow
def test_a_list_of_one_data_set_is_the_single_design(dc, family):
    _, data = family
    T = dc.sampling_time
    one = ho.design(data[0], dc.reference, T, order=2)
    listed = ho.design([data[0]], dc.reference, T, order=2)
    np.testing.assert_allclose(
        listed.controller.num[0][0], one.controller.num[0][0], rtol=1e-10, atol=1e-12
    )
    assert len(listed.plants) == 1


@pytest.mark.slow
def test_one_controller_stabilises_every_plant_exactly(dc, family, designs):
    plants, _ = family
    T = dc.sampling_time
    for key in (("convex", "worst"), ("convex", "mean"), ("nonlinear", "worst")):
        r = designs[key]
        assert len(r.plants) == len(plants) == len(r.refinement.objectives)
        for plant, pr in zip(plants, r.plants, strict=True):
            assert pr.loop_check.stable is True
            assert _closed_loop_radius(plant, r.controller, T) < 1


@pytest.mark.slow
def test_worst_case_design_is_no_worse_than_the_nominal_designs_worst(dc, family, designs):
    plants, _ = family
    T = dc.sampling_time

    def worst_ise(k):
        return max(ho.evaluate(p, dc.reference, k).ise for p in plants)

    nominal = min(worst_ise(r.controller) for r in designs["nominal"])
    assert worst_ise(designs["convex", "worst"].controller) <= 1.01 * nominal
    assert worst_ise(designs["nonlinear", "worst"].controller) <= 1.01 * nominal
    assert T > 0


@pytest.mark.slow
def test_nonlinear_worst_case_improves_on_the_convex_one(designs):
    conv = designs["convex", "worst"].refinement
    nl = designs["nonlinear", "worst"].refinement
    assert max(nl.objectives) <= max(conv.objectives) * (1 + 1e-9)
    mean_c = designs["convex", "mean"].refinement
    mean_n = designs["nonlinear", "mean"].refinement
    assert np.mean(mean_n.objectives) <= np.mean(mean_c.objectives) * (1 + 1e-9)
    # the worst-case aggregate is the worst plant's
    assert nl.final_objective == pytest.approx(max(nl.objectives), rel=1e-9)


@pytest.mark.slow
def test_sensitivity_bound_holds_on_the_exact_loop(dc, family):
    plants, data = family
    T = dc.sampling_time
    peak = 1.2
    r = ho.design(data, dc.reference, T, order=2, sensitivity_weight=1 / peak)
    assert r.refinement.bound["bound"] == "sensitivity"
    assert r.refinement.bound["value"] <= 1.01
    for plant in plants:
        s, _, _ = _dense_maps(plant, r.controller, T)
        assert np.max(np.abs(s)) <= peak * 1.01
        assert _closed_loop_radius(plant, r.controller, T) < 1
    # the nominal design breaks the bound: it was active
    s0, _, _ = _dense_maps(plants[0], ho.design(data[0], dc.reference, T, order=2).controller, T)
    assert np.max(np.abs(s0)) > peak * 1.05


@pytest.mark.slow
def test_a_modulus_margin_asked_for_is_met_not_lowered(dc, family):
    plants, data = family
    T = dc.sampling_time
    r = ho.design(data[0], dc.reference, T, order=2, modulus_margin=0.85)
    s, _, _ = _dense_maps(plants[0], r.controller, T)
    assert 1 / np.max(np.abs(s)) >= 0.85 / 1.01
    assert r.loop_check.modulus_margin >= 0.85 / 1.01
    # the default margin is the central's when lower: no error, a smaller margin
    r0 = ho.design(data[0], dc.reference, T, order=2)
    assert r0.loop_check.modulus_margin < 0.85


@pytest.mark.slow
def test_control_bound_with_a_high_pass_weight(dc, family):
    plants, data = family
    T = dc.sampling_time
    w2 = ct.tf([0.25, 0], [1, 0.5])  # |K S| <= 4 at high frequency
    r = ho.design(data, dc.reference, T, order=2, control_weight=w2)
    w = np.linspace(1e-4, np.pi / T * (1 - 1e-9), 20000)
    for plant in plants:
        _, ks, _ = _dense_maps(plant, r.controller, T)
        wv = np.abs(np.asarray(w2(1j * w)).ravel())
        assert np.max(wv * np.abs(ks)) <= 1.01


@pytest.mark.slow
def test_delay_margin_holds_with_the_delay_on_the_exact_loop(dc, family):
    plants, data = family
    T = dc.sampling_time
    tau = 1.5
    r = ho.design(data[0], dc.reference, T, order=2, delay_margin=tau)
    for theta in np.linspace(0, tau, 7):
        assert _closed_loop_radius(plants[0], r.controller, T, delay=theta) < 1


@pytest.mark.slow
def test_impossible_bounds_raise_naming_the_bound(dc, family):
    _, data = family
    T = dc.sampling_time
    # Bode's sensitivity integral: |S| < 1 at every frequency is out of reach
    with pytest.raises(ho.RefinementError, match=r"\|W1 S\| <= 1 is .* rad/s on plant 0"):
        ho.design(data[0], dc.reference, T, order=2, sensitivity_weight=1.05)
    # with the controller's integrator K S -> 1/P_d(1) = 10 at low frequency
    with pytest.raises(ho.RefinementError, match=r"control_weight.*1/P_d"):
        ho.design(data[0], dc.reference, T, order=2, control_weight=1 / 8)
    with pytest.raises(ho.RefinementError, match=r"\|W3 T\|.*T -> 1"):
        ho.design(data[0], dc.reference, T, order=2, complementary_weight=1.2)


@pytest.mark.parametrize(
    ("kw", "err", "match"),
    [
        ({"sensitivity_weight": "big"}, TypeError, "sensitivity_weight"),
        ({"control_weight": np.ones(3)}, ValueError, "control_weight"),
        ({"modulus_margin": 1.5}, ValueError, "modulus_margin"),
        ({"modulus_margin": "high"}, ValueError, "modulus_margin"),
        ({"aggregate": "max"}, ValueError, "aggregate"),
        ({"delay_margin": -1.0}, ValueError, "delay_margin"),
    ],
)
def test_bad_robust_options_are_named(dc, family, kw, err, match):
    _, data = family
    with pytest.raises(err, match=match):
        ho.design(data[0], dc.reference, dc.sampling_time, order=2, **kw)


def test_several_data_sets_must_share_the_shape(dc, family):
    _, data = family
    mimo = ho.FrequencyData(data[0].omega, np.ones((2, 2, data[0].nfreq)) + 0j)
    with pytest.raises((ValueError, ho.MIMONotImplementedError)):
        ho.design([data[0], mimo], dc.reference, dc.sampling_time, order=2)


@pytest.mark.slow
def test_the_data_uncertainty_disc_keeps_the_margin_on_the_true_plant(dc):
    T = dc.sampling_time
    base = dc.measured_data(600)
    rng = np.random.default_rng(3)
    n = (rng.standard_normal(base.nfreq) + 1j * rng.standard_normal(base.nfreq)) / np.sqrt(2)
    data = ho.FrequencyData(base.omega, base.siso * (1 + 0.05 * n), std=0.05)
    r = ho.design(data, dc.reference, T, order=2, modulus_margin=0.8, std_radius=2.0)
    assert "2·std" in r.refinement.guarantees["uncertainty"]
    s, _, _ = _dense_maps(dc.plant, r.controller, T)
    assert 1 / np.max(np.abs(s)) >= 0.8 / 1.01  # on the true plant, not only the data
    # the robust margin reported is below the nominal one: the discs were imposed
    robust = float(r.refinement.guarantees["uncertainty"].rsplit(" ", 1)[-1])
    assert 0 < robust < r.loop_check.modulus_margin
