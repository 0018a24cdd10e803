"""What a design does when a step cannot go on (issue 19, items 5 and 6, bad input)."""

import warnings

import control as ct
import numpy as np
import pytest

import hlddc_opt as ho
from hlddc_opt import defaults, synthesis
from hlddc_opt.data import target_grid
from hlddc_opt.refine.backend import refinement_memory


@pytest.fixture
def failing_refinement(monkeypatch):
    """Every refinement raises, as an infeasible one does."""

    def fail(*args, **kwargs):
        raise ho.RefinementError("infeasible from every stabilising central controller")

    monkeypatch.setattr(synthesis, "_refine", fail)


def test_the_default_returns_the_verified_start_when_the_refinement_fails(dc, failing_refinement):
    d = dc.measured_data(400)
    T = dc.sampling_time
    with pytest.warns(ho.RefinementWarning, match=r"refinement failed.*Loewner design"):
        res = ho.design(d, dc.reference, T, order=2)
    assert res.method == "loewner"
    assert res.refinement is None
    assert res.loop_check.stable is True
    assert ho.evaluate(dc.plant, dc.reference, res.controller).stable  # the exact loop


@pytest.mark.parametrize(
    "kw", [{"method": "convex"}, {"sensitivity_weight": 0.5}, {"modulus_margin": 0.5}]
)
def test_what_was_asked_is_not_replaced_by_the_start(dc, failing_refinement, kw):
    d = dc.measured_data(400)
    with pytest.raises(ho.RefinementError, match="infeasible"):
        ho.design(d, dc.reference, dc.sampling_time, order=2, **kw)


def test_memory_is_estimated_before_the_refinement_is_built(dc, monkeypatch):
    d = dc.measured_data(400)
    need = refinement_memory(2, 1, 400, defaults.LOOP_GRID, 1, "convex")
    assert need < defaults.MEMORY_LIMIT
    # larger orders, more channels, more plants and the nonlinear model all cost more
    assert refinement_memory(20, 1, 400, 2000, 1, "convex") > need
    assert refinement_memory(2, 2, 400, 2000, 1, "convex") > need
    assert refinement_memory(2, 1, 400, 2000, 3, "convex") > need
    assert refinement_memory(2, 1, 400, 2000, 1, "nonlinear") > need
    monkeypatch.setattr(defaults, "MEMORY_LIMIT", need / 2)
    with pytest.raises(ho.ResourceLimitError, match=r"order 2.*GiB.*lower `order`"):
        ho.design(d, dc.reference, dc.sampling_time, order=2, method="convex")


def test_a_lower_loewner_order_than_asked_says_so(dc):
    d = dc.measured_data(400)
    with pytest.warns(ho.RefinementWarning, match="order 4, below the order 9 asked"):
        res = ho.design(d, dc.reference, dc.sampling_time, order=9, method="loewner")
    assert res.order == 4
    with pytest.warns(ho.RefinementWarning, match="the data support no more"):
        ho.design(d, dc.reference, dc.sampling_time, order=9, method="loewner")


def test_a_loewner_order_lowered_by_the_projection_names_the_removed_poles():
    # the flexible transmission's aware target: an interpolant of order 10 whose
    # stable projection removes 4 unstable poles, 7 states left for the order 8 asked
    ex = ho.examples.flexible_transmission()
    T = ex.sampling_time
    data = ex.measured_data(400)
    grid = target_grid(data.band(ex.omega[0]), T, 50)
    with pytest.warns(ho.RefinementWarning, match="removed 4 unstable pole") as rec:
        res = ho.design(
            data,
            ex.reference,
            T,
            order=8,
            method="loewner",
            grid=grid,
            aliasing="auto",
            reference_sampling="zoh",
        )
    assert res.order == 7
    assert res.loewner.projection.unstable_poles.size == 4
    assert "support no more" not in str(rec[0].message)


def test_complex_frequencies_are_refused_without_a_numpy_warning():
    w = np.logspace(-1, 1, 20)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(TypeError, match="`omega` must be real"):
            ho.FrequencyData(w + 0j, np.ones(20))


def test_zero_plant_data_are_named(dc):
    w = np.logspace(-2, 1, 100)
    reference = ct.tf([1], [1, 2, 1])
    with pytest.raises(ValueError, match="`data` is zero at every frequency"):
        ho.design(ho.FrequencyData(w, np.zeros(100)), reference, 0.1)
    h = 1 / (1j * w + 1)
    h[10] = 0
    with pytest.raises(ValueError, match=r"`data\[1\]` is zero at .* rad/s"):
        ho.design([ho.FrequencyData(w, 1 / (1j * w + 1)), ho.FrequencyData(w, h)], reference, 0.1)


@pytest.mark.slow  # a MIMO design whose three refinements all fail: about 2 s
def test_the_ill_conditioned_plant_of_the_issue_gets_its_verified_start():
    # Skogestad's distillation column (condition number 142), order 2: Clarabel fails
    # from every central controller; the default returns the Loewner start, certified
    g = ct.ss(-np.eye(2) / 75, np.eye(2) / 75, [[87.8, -86.4], [108.2, -109.6]], np.zeros((2, 2)))
    m = ct.ss(-np.eye(2) / 10, np.eye(2) / 10, np.eye(2), np.zeros((2, 2)))
    data = ho.FrequencyData.from_model(g, np.logspace(-4, 2, 1000))
    with pytest.warns(ho.RefinementWarning, match="the refinement failed"):
        res = ho.design(data, m, 1.0, order=2)
    assert res.method == "loewner"
    assert res.loop_check.stable is True
    ev = ho.evaluate(g, m, res.controller)  # the exact loop agrees
    assert ev.stable
    assert ev.spectral_radius < 0.99
