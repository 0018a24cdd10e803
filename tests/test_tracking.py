"""The data-only tracking-ISE predictor against the exact hybrid-loop ISE of `evaluate`.

Reference values come from :func:`hlddc_opt.evaluate` (exact sampled-data simulation of
the plant model, Van Loan integration of the intersample error) with a horizon long
enough for the ISE to converge (DC motor 100 s, flexible transmission 40 s: the change
to twice the horizon is below 1e-9 relative for these controllers).
"""

from __future__ import annotations

import json
import warnings
from dataclasses import replace

import control as ct
import numpy as np
import pytest

import hlddc_opt as ho
from hlddc_opt._models import discrete_response, evaluate_model
from hlddc_opt.exceptions import MIMONotImplementedError
from hlddc_opt.tracking import (
    TrackingAccuracyWarning,
    TrackingObjective,
    tracking_grid,
    tracking_ise,
)

#: the issue's requirement with data to 5x Nyquist
TOL_5X = 1e-2
HORIZON = {"dc-motor": 100.0, "flexible-transmission": 40.0}


def _data(ex, coverage, *, low=1e-2, per_decade=250):
    """Plant data as a user measures them: log-spaced from `low` to `coverage` x Nyquist."""
    top = coverage * np.pi / ex.sampling_time
    n = int(per_decade * np.log10(top / low))
    return ho.FrequencyData.from_model(ex.plant, np.logspace(np.log10(low), np.log10(top), n))


def _exact(ex, controller):
    return ho.evaluate(ex.plant, ex.reference, controller, t_final=HORIZON[ex.name]).ise


@pytest.fixture(scope="module")
def dc_controllers(dc):
    T = dc.sampling_time
    return {
        "hlddc (note)": dc.hlddc_note,  # its integrator is exact: den(1) = 0
        "loewner": ho.design(dc.data, dc.reference, T, order=2, target="note").controller,
        "tustin": ho.tustin_baseline(dc.data_lddc, dc.reference, T, order=2),
    }


@pytest.fixture(scope="module")
def flex_controllers(flex):
    T = flex.sampling_time
    return {
        "loewner": ho.design(flex.data, flex.reference, T, order=8, target="note").controller,
        "tustin": ho.tustin_baseline(flex.data_lddc, flex.reference, T, order=8),
    }


@pytest.fixture(scope="module")
def dc_5x(dc):
    return _data(dc, 5.0)


@pytest.fixture(scope="module")
def flex_5x(flex):
    return _data(flex, 5.0)


# --------------------------------------------------------------- against evaluate
@pytest.mark.parametrize("label", ["hlddc (note)", "loewner", "tustin"])
def test_dc_motor_within_one_percent_with_data_to_5x_nyquist(dc, dc_controllers, dc_5x, label):
    K = dc_controllers[label]
    pred = tracking_ise(dc_5x, dc.reference, K)
    err = pred.ise / _exact(dc, K) - 1
    assert abs(err) < TOL_5X
    assert pred.stable
    assert pred.integrator
    assert pred.coverage == pytest.approx(5.0)
    # the accuracy estimate is of the size of the actual error, not far below it
    assert abs(err) <= 2 * pred.accuracy < 5 * TOL_5X


@pytest.mark.parametrize("label", ["loewner", "tustin"])
def test_flexible_transmission_biproper_within_one_percent(flex, flex_controllers, flex_5x, label):
    K = flex_controllers[label]
    pred = tracking_ise(flex_5x, flex.reference, K)
    err = pred.ise / _exact(flex, K) - 1
    assert abs(err) < TOL_5X
    assert abs(err) <= 2 * pred.accuracy
    assert pred.tail > 0  # the jumps of y at kT (P∞ ≠ 0) put energy beyond the data


def test_dense_data_reach_the_exact_ise(dc, flex, dc_controllers, flex_controllers):
    # data to 1e4 rad/s (2865 and 64 times Nyquist): only the quadrature is left
    pred = tracking_ise(dc.measured_data(), dc.reference, dc_controllers["loewner"])
    assert pred.ise == pytest.approx(_exact(dc, dc_controllers["loewner"]), rel=1e-7)
    pred = tracking_ise(flex.measured_data(), flex.reference, flex_controllers["loewner"])
    assert pred.ise == pytest.approx(_exact(flex, flex_controllers["loewner"]), rel=1e-4)
    assert pred.accuracy < 1e-3


def test_biproper_plant_needs_the_minus_convention(flex, flex_controllers, flex_5x):
    K = flex_controllers["loewner"]
    T = flex.sampling_time
    obj = TrackingObjective.from_data(flex_5x, flex.reference, T, loop=False)
    exact_minus = discrete_response(ho.discretize(flex.plant, T), obj.omega)[0, 0]
    assert np.max(np.abs(obj.plant / exact_minus - 1)) < 1e-2
    # the ZOH P_d (sampler after the hold switches, algebraic loop) is the wrong plant
    zoh = discrete_response(ct.c2d(flex.plant, T, "zoh"), obj.omega)[0, 0]
    wrong = replace(obj, plant=zoh).value(K)
    assert abs(obj.value(K) / _exact(flex, K) - 1) < TOL_5X
    assert abs(wrong / _exact(flex, K) - 1) > 3 * TOL_5X


def test_prototype_grid_data_on_the_folded_frequencies(dc, dc_controllers):
    # the prototype's setting: 20 points per Nyquist band up to 5x Nyquist
    T = dc.sampling_time
    grid = tracking_grid(T, 20, 5 * np.pi / T)
    data = ho.FrequencyData.from_model(dc.plant, grid)
    obj = TrackingObjective.from_data(data, dc.reference, T, n_base=20, loop=False)
    assert obj.aliasing.interpolated == 0  # every alias is a data point
    for K in dc_controllers.values():
        pred = tracking_ise(data, dc.reference, K, n_base=20)
        assert abs(pred.ise / _exact(dc, K) - 1) < TOL_5X
        assert pred.errors["interpolation"] == 0.0


# ------------------------------------------------------------------- data band
def test_warns_below_three_times_nyquist(dc, dc_controllers):
    K = dc_controllers["loewner"]
    with pytest.warns(TrackingAccuracyWarning, match="Nyquist"):
        pred = tracking_ise(_data(dc, 2.0), dc.reference, K)
    assert abs(pred.ise / _exact(dc, K) - 1) < 3e-2
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tracking_ise(_data(dc, 3.0), dc.reference, K)


def test_data_below_nyquist_raise(dc, dc_controllers):
    with pytest.raises(ValueError, match="below the Nyquist frequency"):
        tracking_ise(dc.data, dc.reference, dc_controllers["loewner"])  # note's grid, 0.95 ω_N


def test_nyquist_only_data_warn_and_estimate_honestly(flex, flex_controllers):
    K = flex_controllers["loewner"]
    with pytest.warns(TrackingAccuracyWarning):
        pred = tracking_ise(_data(flex, 1.0), flex.reference, K)
    err = abs(pred.ise / _exact(flex, K) - 1)
    assert err < 5e-2
    assert pred.accuracy > err
    assert "asymptote" in " ".join(pred.reasons)


def test_low_frequency_extension_below_the_data(dc, dc_controllers):
    # data from the note's 0.1 rad/s to 20x Nyquist: the first two base cells (15-20 % of
    # the ISE) use the plant extrapolated below the data; a constant extrapolation is
    # off by 1e-3, the degree-2 fit by < 1e-4
    data = _data(dc, 20.0, low=0.1)
    for K in dc_controllers.values():
        pred = tracking_ise(data, dc.reference, K)
        err = abs(pred.ise / _exact(dc, K) - 1)
        assert err < 2e-4
        assert pred.low_frequency > 0.1 * pred.ise
        assert err <= pred.errors["low_frequency"] / pred.ise < 1e-2
        assert any("extrapolation" in r for r in pred.reasons)


@pytest.mark.slow
def test_tail_matches_the_model_beyond_the_data(flex, flex_controllers):
    K = flex_controllers["tustin"]
    T = flex.sampling_time
    # the fitted P∞ is 11 %, 1.4 %, 0.01 % low with data to 3x, 5x, 10x Nyquist (the
    # tail's error: 15 %, 2 %, 0.1 %; at most 1e-5 of the ISE): a tight test at 10x
    data = _data(flex, 10.0)
    obj = TrackingObjective.from_data(data, flex.reference, T, loop=False)
    tu = obj.response(K)
    # the same integral from the model: aliases above the data top, 4000 periods
    ws, top = 2 * np.pi / T, data.omega[-1]
    ks = np.arange(4001)
    exact = 0.0
    for w, t in (
        (obj.omega[:, None] + ks * ws, tu),
        (ks[1:] * ws - obj.omega[:, None], tu.conj()),
    ):
        p = evaluate_model(flex.plant, 1j * w.ravel()).reshape(w.shape)
        m = evaluate_model(flex.reference, 1j * w.ravel()).reshape(w.shape)
        f = np.abs(p * t[:, None] - m) ** 2 / w**2
        exact += obj.delta_omega / np.pi * np.sum(np.where(w > top, f, 0.0))
    assert obj.parts(tu)["tail"] == pytest.approx(exact, rel=1e-2)


# -------------------------------------------------------- stability, integrator
def test_unstable_loop_gives_infinity(dc):
    K = ct.tf([40.0, 0.0], [1.0, -1.0], dc.sampling_time)  # integrator, far too much gain
    assert not ho.evaluate(dc.plant, dc.reference, K, t_final=20).stable
    pred = tracking_ise(_data(dc, 5.0), dc.reference, K)
    assert pred.ise == np.inf
    assert not pred.stable
    assert pred.integrator
    assert "unstable" in pred.reasons[-1]


def test_no_integrator_gives_infinity(dc):
    # the note's printed Tustin controller: its "integrator" sits at z = 1.00039
    pred = tracking_ise(_data(dc, 5.0), dc.reference, dc.tustin_note)
    assert pred.ise == np.inf
    assert pred.stable
    assert not pred.integrator
    assert "integral action" in pred.reasons[-1]
    assert np.isnan(pred.accuracy)


def test_declared_unstable_plant_poles_enter_the_loop_check():
    T = 0.1
    P, M = ct.tf([1.0], [1.0, -1.0]), ct.tf([1.0], [0.5, 1.0])
    K = ct.tf([3.0, -2.7], [1.0, -1.0], T)
    ev = ho.evaluate(P, M, K, t_final=30)
    w = np.logspace(-3, np.log10(20 * np.pi / T), 1500)
    raw = ho.FrequencyData.from_model(P, w)
    declared = ho.FrequencyData(raw.omega, raw.response, unstable_poles=1)
    pred = tracking_ise(declared, M, K)
    assert ev.stable
    assert pred.stable
    assert pred.ise == pytest.approx(ev.ise, rel=1e-4)
    assert tracking_ise(raw, M, K).ise == np.inf  # undeclared: the count says unstable


def test_integrating_plant_needs_no_controller_integrator():
    T = 0.1
    P, M = ct.tf([1.0], [1.0, 1.0, 0.0]), ct.tf([1.0], [0.5, 1.0])
    K = ct.tf([2.0, -1.6], [1.0, -0.3], T)
    ev = ho.evaluate(P, M, K, t_final=60)
    data = ho.FrequencyData.from_model(P, np.logspace(-3, np.log10(20 * np.pi / T), 1500))
    pred = tracking_ise(data, M, K)
    assert pred.integrator
    assert pred.ise == pytest.approx(ev.ise, rel=1e-4)


# -------------------------------------------------------------- the objective
def test_quadratic_form_identities(dc, dc_controllers, dc_5x):
    obj = TrackingObjective.from_data(dc_5x, dc.reference, dc.sampling_time, loop=False)
    assert np.all(obj.a > 0)
    assert np.all(obj.omega > 0)
    assert obj.omega[-1] < np.pi / 0.9
    assert obj.delta_omega == pytest.approx(np.pi / 0.9 / obj.n_base)
    for K in dc_controllers.values():
        tu = obj.response(K)
        completed = np.sum(obj.weight * np.abs(tu - obj.target) ** 2) + obj.lower_bound
        assert obj.ise(tu) == pytest.approx(completed, rel=1e-9)
        assert obj.lower_bound < obj.ise(tu)
    assert obj.ise(obj.target) == pytest.approx(obj.lower_bound, rel=1e-12)
    # the pointwise non-causal lower bound on the DC motor at T = 0.9
    assert obj.lower_bound == pytest.approx(1.05e-3, rel=5e-3)


def test_doubling_the_base_grid_changes_little_on_dense_data(dc, flex, dc_controllers):
    dc_data, flex_data = dc.measured_data(), flex.measured_data()
    obj = TrackingObjective.from_data(dc_data, dc.reference, 0.9, loop=False)
    assert obj.n_base == 64  # slowest rate: the reference's double pole at -1
    fine = TrackingObjective.from_data(dc_data, dc.reference, 0.9, n_base=128, loop=False)
    for K in dc_controllers.values():
        assert fine.value(K) == pytest.approx(obj.value(K), rel=1e-6)
    # the plant's resonance (half-power half-width 0.54 rad/s) sets the flexible grid
    objf = TrackingObjective.from_data(flex_data, flex.reference, 0.02, loop=False)
    assert 512 <= objf.n_base <= 1024
    K = ho.tustin_baseline(flex.data_lddc, flex.reference, 0.02, order=8)
    finer = TrackingObjective.from_data(
        flex_data, flex.reference, 0.02, n_base=2 * objf.n_base, loop=False
    )
    assert finer.value(K) == pytest.approx(objf.value(K), rel=1e-4)


def test_tracking_grid_has_n_base_points_per_band():
    T, n = 0.5, 7
    g = tracking_grid(T, n, 4 * np.pi / T)
    assert g.size == 4 * n
    assert np.all(np.diff(g) > 0)
    assert np.allclose(np.diff(g), np.pi / T / n)  # the mid-point grid continues across bands
    assert g[0] == pytest.approx(np.pi / T / (2 * n))


# ------------------------------------------------------------------ the boundary
def test_bad_inputs_raise(dc, dc_controllers, dc_5x):
    K = dc_controllers["loewner"]
    with pytest.raises(ValueError, match="static gain"):
        tracking_ise(dc_5x, 0.5 * dc.reference, K)
    with pytest.raises(ValueError, match="discrete-time"):
        tracking_ise(dc_5x, dc.reference, dc.reference)
    with pytest.raises(TypeError, match="`data`"):
        tracking_ise(np.ones(10), dc.reference, K)
    mimo = ho.FrequencyData(dc_5x.omega, np.ones((2, 1, dc_5x.nfreq)))
    with pytest.raises(MIMONotImplementedError):
        tracking_ise(mimo, dc.reference, K)
    with pytest.raises(ValueError, match="n_base"):
        tracking_ise(dc_5x, dc.reference, K, n_base=0)
    with pytest.raises(ValueError, match="rtol"):
        tracking_ise(dc_5x, dc.reference, K, rtol=-1.0)
    with pytest.raises(ValueError, match="Nyquist"):
        tracking_grid(0.9, 10, 1.0)
    obj = TrackingObjective.from_data(dc_5x, dc.reference, 0.9, loop=False)
    with pytest.raises(ValueError, match="loop=False"):
        obj.loop_check(K)
    with pytest.raises(ValueError, match="dt"):
        obj.value(ct.tf([1.0], [1.0, -1.0], 0.5))


def test_results_are_plain_data(dc, dc_controllers, dc_5x):
    finite = tracking_ise(dc_5x, dc.reference, dc_controllers["tustin"]).to_dict()
    infinite = tracking_ise(dc_5x, dc.reference, dc.tustin_note).to_dict()
    for d in (finite, infinite):
        json.dumps(d, allow_nan=False)
    assert infinite["ise"] is None
    assert finite["ise"] > 0
    assert finite["stable"] is True
    obj = TrackingObjective.from_data(dc_5x, dc.reference, 0.9, loop=False).to_dict()
    assert len(obj["a"]) == obj["n_base"]
    assert len(obj["b"][0]) == 2
    json.dumps(obj, allow_nan=False)


@pytest.mark.slow
def test_the_tracking_objective_is_refined_when_its_quadrature_misses_slow_poles():
    # a delay plant as irrational data: the first refinement puts a lightly damped pole
    # pair near the circle (decay ~0.004/s) that the default 64 base points miss
    T = 0.5
    s = ct.tf("s")
    w = np.logspace(-3, np.log10(10 * np.pi / T), 1500)
    plant = 0.5 / (5 * s + 1)
    data = ho.FrequencyData(w, np.asarray(plant(1j * w)).ravel() * np.exp(-1j * w))
    reference = ct.tf(*ct.pade(1.0, 1)) / (5 * s + 1) ** 2
    res = ho.design(data, reference, T, order=3)
    assert "base points" in res.refinement.status
    # the objective the design reports is the loop's ISE, as the adaptive prediction says
    pred = ho.tracking_ise(data, reference, res.controller)
    assert res.refinement.final_objective == pytest.approx(pred.ise, rel=1e-2)
    exact = ct.feedback(ho.discretize(plant, T, input_delay=1.0) * ct.ss(res.controller), 1)
    assert np.max(np.abs(ct.poles(exact))) < 1


def test_the_objective_on_noisy_data_sums_to_a_fraction_of_the_noise(dc):
    """`noise` stops the quadrature's alias sum early; the objective's values move by far
    less than the noise (NOISE_FRACTION of it)."""
    from hlddc_opt.tracking import TrackingObjective

    data = dc.measured_data(1000)
    rng = np.random.default_rng(11)
    e = (rng.standard_normal(data.nfreq) + 1j * rng.standard_normal(data.nfreq)) / np.sqrt(2)
    noisy = data.with_response(data.siso * (1 + 0.02 * e))
    T = dc.sampling_time
    full = TrackingObjective.from_data(noisy, dc.reference, T, loop=False)
    quick = TrackingObjective.from_data(noisy, dc.reference, T, loop=False, noise=0.02)
    assert quick.aliasing.aliasing < full.aliasing.aliasing
    assert np.max(np.abs(quick.plant - full.plant) / np.abs(full.plant)) < 1e-3 * 0.02
    k = dc.hlddc_note
    assert quick.value(k) == pytest.approx(full.value(k), rel=1e-6)


@pytest.mark.parametrize(
    ("name", "n_base"), [("dc_motor", 600), ("flexible_transmission", 600), ("dc_motor", 64)]
)
def test_the_folded_sums_from_chebyshev_nodes_match_every_term(name, n_base, monkeypatch):
    """On a base of 600 points, and of 64 (the DC motor's default, whose fold runs over
    about 1450 alias terms), the smooth alias terms of the fold come from 33 Chebyshev
    nodes: A, B, C and their tails equal the sums of every term at every base point."""
    from hlddc_opt import tracking_objective as to

    ex = getattr(ho.examples, name)()
    data, T = ex.measured_data(2000), ex.sampling_time
    sizes = []
    real = to._fold_terms

    def spy(values, asym, reference, ws, top, nu, ks, sign):
        sizes.append(nu.size)
        return real(values, asym, reference, ws, top, nu, ks, sign)

    monkeypatch.setattr(to, "_fold_terms", spy)
    fast = to._objective(data, ex.reference, T, n_base)
    assert fast.n_base == n_base
    assert 33 in sizes  # the first node set sufficed
    monkeypatch.setattr(
        to, "_far_fold", lambda args, nu, ks, sign, near: to._fold_terms(*args, nu, ks, sign)[0]
    )
    slow = to._objective(data, ex.reference, T, n_base)
    for x, y in [(fast.a, slow.a), (fast.b, slow.b), (fast.c, slow.c)]:
        assert np.max(np.abs(x - y) / np.abs(y)) < 1e-12
    for x, y in zip(fast.tail, slow.tail, strict=True):
        assert np.max(np.abs(x - y)) <= 1e-12 * np.max(np.abs(slow.a))
