"""Several plants through the analysis API (issue 20, item 1): ``tustin_baseline``,
``evaluate``, ``tracking_ise`` and ``sampling_sweep`` take a sequence the way ``design``
does, and a list of one gives what the single plant gives.

Every loop verdict is judged against an independent exact computation: the plant's ZOH
discretisation by python-control (``ct.c2d(P, T, "zoh")``), the closed loop by
``ct.feedback``, its poles.
"""

import math

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho

LOADS = (1.0, 0.8, 0.6)


@pytest.fixture(scope="module")
def family(dc):
    """The DC motor and heavier loads (its mechanical time constant scaled): models, data."""
    num, den = dc.plant.num[0][0], dc.plant.den[0][0]
    plants = [ct.tf(num, [den[0] / s, den[1] / np.sqrt(s), den[2]]) for s in LOADS]
    grid = dc.measured_data(400).omega
    return plants, [ho.FrequencyData.from_model(p, grid) for p in plants]


def _exact_radius(plant, controller, T):
    """Spectral radius of the discrete closed loop, python-control's ZOH and feedback."""
    loop = ct.feedback(ct.c2d(ct.ss(plant), T, "zoh") * ct.ss(controller), 1)
    return float(np.max(np.abs(ct.poles(loop))))


# ----------------------------------------------------------------- tustin_baseline
def test_tustin_baseline_of_a_family_is_that_of_the_nominal_data_set(dc, family):
    _, data = family
    T = dc.sampling_time
    thin = [d.thin(150) for d in data]
    single = ho.tustin_baseline(thin[0], dc.reference, T, order=2)
    listed = ho.tustin_baseline(thin[:1], dc.reference, T, order=2)
    fam = ho.tustin_baseline(thin, dc.reference, T, order=2)
    second = ho.tustin_baseline(thin, dc.reference, T, order=2, nominal=1)
    alone = ho.tustin_baseline(thin[1], dc.reference, T, order=2)
    for k in (listed, fam):
        assert_allclose(k.num[0][0], single.num[0][0], rtol=1e-12)
        assert_allclose(k.den[0][0], single.den[0][0], rtol=1e-12)
    assert_allclose(second.num[0][0], alone.num[0][0], rtol=1e-12)
    assert not np.allclose(second.num[0][0], single.num[0][0], rtol=1e-3)


def test_tustin_baseline_refuses_bad_sequences(dc, family):
    _, data = family
    T, M = dc.sampling_time, dc.reference
    with pytest.raises(ValueError, match="non-empty sequence"):
        ho.tustin_baseline([], M, T)
    with pytest.raises(ValueError, match="`nominal` must index one of the 3"):
        ho.tustin_baseline(data, M, T, nominal=3)
    with pytest.raises(TypeError, match="`nominal` must be an integer"):
        ho.tustin_baseline(data, M, T, nominal=1.0)
    with pytest.raises(ValueError, match="`nominal` applies to a sequence"):
        ho.tustin_baseline(data[0], M, T, nominal=1)
    with pytest.raises(TypeError, match=r"`data\[1\]` must be a FrequencyData"):
        ho.tustin_baseline([data[0], "b.csv"], M, T)
    tank = ho.examples.quadruple_tank().measured_data(40)
    with pytest.raises(ValueError, match="same shape"):
        ho.tustin_baseline([data[0], tank], M, T)


# ------------------------------------------------------------------------ evaluate
def test_evaluate_a_family_each_loop_and_the_worst_case(dc, family):
    plants, _ = family
    T, M = dc.sampling_time, dc.reference
    K = dc.hlddc_note
    fam = ho.evaluate(plants, M, K)
    assert isinstance(fam, ho.FamilyEvaluation)
    assert len(fam) == len(plants)
    singles = [ho.evaluate(p, M, K, fam.t_final) for p in plants]
    for ev, one, p in zip(fam, singles, plants, strict=True):
        assert ev.ise == one.ise
        assert ev.spectral_radius == one.spectral_radius
        # independent: python-control's ZOH discretisation and feedback
        assert_allclose(ev.spectral_radius, _exact_radius(p, K, T), rtol=1e-9)
    assert fam.stable is all(e.stable for e in singles)
    assert fam.ise == max(e.ise for e in singles)
    assert fam.mean_ise == pytest.approx(np.mean([e.ise for e in singles]), rel=1e-12)
    assert fam.spectral_radius == max(e.spectral_radius for e in singles)
    assert fam.u_max == max(e.u_max for e in singles)
    assert fam.ise == fam[fam.worst].ise
    d = fam.to_dict()
    assert len(d["plants"]) == 3
    assert d["worst"] == fam.worst
    assert d["plants"][1] == singles[1].to_dict()


def test_evaluate_a_list_of_one_is_the_single_loop(dc):
    one = ho.evaluate(dc.plant, dc.reference, dc.hlddc_note)
    fam = ho.evaluate([dc.plant], dc.reference, dc.hlddc_note)
    assert fam.t_final == one.t_final
    for key in ("stable", "spectral_radius", "ise", "overshoot", "settling_time", "u_max"):
        assert getattr(fam, key) == getattr(one, key), key
    assert fam.worst == 0


def test_evaluate_a_family_names_the_unstable_plant(dc):
    """A gain the controller cannot take: that plant's loop unstable, the family's too."""
    T, M, K = dc.sampling_time, dc.reference, dc.hlddc_note
    hot = 25.0 * dc.plant
    assert _exact_radius(hot, K, T) > 1  # independent verdict
    fam = ho.evaluate([dc.plant, hot, 2.0 * dc.plant], M, K)
    assert fam.stable is False
    assert fam.worst == 1
    assert fam[1].stable is False
    assert fam[0].stable is True
    assert fam.spectral_radius == pytest.approx(_exact_radius(hot, K, T), rel=1e-9)


def test_evaluate_refuses_bad_sequences(dc):
    M, K = dc.reference, dc.hlddc_note
    with pytest.raises(ValueError, match="non-empty sequence"):
        ho.evaluate([], M, K)
    with pytest.raises(TypeError, match=r"`plant\[1\]` must be a continuous-time"):
        ho.evaluate([dc.plant, "P"], M, K)
    with pytest.raises(ValueError, match=r"`plant\[1\]` must be continuous-time"):
        ho.evaluate([dc.plant, ct.c2d(dc.plant, 0.9)], M, K)
    tank = ho.examples.quadruple_tank()
    with pytest.raises(ValueError, match=r"`plant\[1\]`: .*square|`plant\[1\]`:"):
        ho.evaluate([dc.plant, tank.plant], M, K)


# -------------------------------------------------------------------- tracking_ise
@pytest.mark.slow
def test_tracking_ise_of_a_family_against_the_exact_loops(dc, family):
    plants, data = family
    M, K = dc.reference, dc.hlddc_note
    fam = ho.tracking_ise(data, M, K)
    assert isinstance(fam, ho.FamilyTracking)
    assert len(fam) == 3
    exact = ho.evaluate(plants, M, K, t_final=200.0)
    for pred, ev in zip(fam, exact, strict=True):
        assert pred.stable is True
        assert ev.stable
        assert_allclose(pred.ise, ev.ise, rtol=2e-3)  # predicted from data vs exact
    assert fam.worst == int(np.argmax([e.ise for e in exact]))
    assert fam.ise == max(p.ise for p in fam)
    assert fam.stable is True
    assert fam.accuracy == fam[fam.worst].accuracy
    one = ho.tracking_ise(data[0], M, K)
    listed = ho.tracking_ise(data[:1], M, K)
    assert listed.ise == one.ise
    assert listed.accuracy == one.accuracy
    assert len(fam.to_dict()["plants"]) == 3


def test_tracking_ise_of_a_family_with_an_unstable_loop_is_infinite(dc, family):
    _, data = family
    hot = data[0].with_response(25.0 * data[0].siso)
    assert _exact_radius(25.0 * dc.plant, dc.hlddc_note, dc.sampling_time) > 1
    fam = ho.tracking_ise([data[0], hot], dc.reference, dc.hlddc_note)
    assert fam.stable is False
    assert math.isinf(fam.ise)
    assert fam.worst == 1


def test_tracking_ise_refuses_an_empty_sequence(dc):
    with pytest.raises(ValueError, match="non-empty sequence"):
        ho.tracking_ise([], dc.reference, dc.hlddc_note)
    with pytest.raises(TypeError, match=r"`data\[0\]`"):
        ho.tracking_ise([dc.plant], dc.reference, dc.hlddc_note)


# ------------------------------------------------------------------ sampling_sweep
@pytest.fixture(scope="module")
def sweeps(dc, family):
    plants, data = family
    kw = {"order": 2, "methods": ["tustin", "exact-loewner", "default"]}
    two = ho.sampling_sweep(data[:2], dc.reference, [0.9], plant=plants[:2], **kw)
    one = ho.sampling_sweep(data[0], dc.reference, [0.9], plant=plants[0], **kw)
    listed = ho.sampling_sweep(data[:1], dc.reference, [0.9], plant=plants[:1], **kw)
    return two, one, listed


@pytest.mark.slow
def test_sweep_over_a_family_reports_every_plant_and_the_worst(dc, family, sweeps):
    plants, data = family
    two, _, _ = sweeps
    T, M = dc.sampling_time, dc.reference
    assert two.options["plants"] == 2
    assert "worst case over the 2 plants" in two.table()
    # the same controllers, by the same calls: the baseline of the first data set
    # (tustin_baseline of a family) and one design for both plants
    built = {
        "tustin": ho.tustin_baseline(data[0].thin(200), M, T, order=2),
        "exact-loewner": ho.design(data[:2], M, T, order=2, method="loewner",
                                   aliasing="auto", reference_sampling="zoh").controller,
        "default": ho.design(data[:2], M, T, order=2).controller,
    }  # fmt: skip
    assert [r.label for r in two.rows] == list(built)
    for row in two.rows:
        assert row.ok, row.error
        K = built[row.label]
        poles = np.sort_complex(np.array([complex(*p) for p in row.poles]))
        assert_allclose(poles, np.sort_complex(np.atleast_1d(ct.poles(K))), atol=1e-8)
        assert len(row.plants) == 2
        for i, m in enumerate(row.plants):
            rho = _exact_radius(plants[i], K, T)  # independent verdict
            assert m["stable"] is bool(rho < 1)
            assert_allclose(m["spectral_radius"], rho, rtol=1e-6)
            assert_allclose(m["ise"], ho.evaluate(plants[i], M, K).ise, rtol=1e-6)
            assert m["loop_check_stable"] is True
        assert row.ise == max(m["ise"] for m in row.plants)
        assert row.spectral_radius == max(m["spectral_radius"] for m in row.plants)
        assert row.loop_modulus_margin == min(m["loop_modulus_margin"] for m in row.plants)
        assert row.stable is all(m["stable"] for m in row.plants)
        assert row.plants[row.worst_plant]["ise"] == row.ise


@pytest.mark.slow
def test_sweep_a_list_of_one_is_the_single_sweep(sweeps):
    _, one, listed = sweeps
    for a, b in zip(one.rows, listed.rows, strict=True):
        da, db = a.to_dict(), b.to_dict()
        da.pop("design_time"), db.pop("design_time")
        assert da == db
        assert len(a.plants) == 1
        assert a.worst_plant == 0
        assert a.ise == a.plants[0]["ise"]


def test_sweep_refuses_mismatched_models(dc, family):
    plants, data = family
    with pytest.raises(ValueError, match=r"one model per data set \(2\), got 1"):
        ho.sampling_sweep(data[:2], dc.reference, [0.9], order=2, plant=plants[0])
    with pytest.raises(ValueError, match="non-empty sequence"):
        ho.sampling_sweep([], dc.reference, [0.9], order=2)
