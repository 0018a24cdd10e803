"""The design catalogue: one table of routes for the demo, the sweeps and the benchmarks."""

import subprocess
import sys

import numpy as np
import pytest

import hlddc_opt as ho
from hlddc_opt import synthesis
from hlddc_opt.studies import catalogue


def test_labels_are_unique_and_the_selections_exist():
    labels = [r.label for r in catalogue.ROUTES]
    assert len(labels) == len(set(labels))
    for selection in (catalogue.SWEEP, catalogue.DEMO):
        assert set(selection) <= set(labels)
    assert catalogue.SWEEP == (
        "tustin", "note-loewner", "note-convex", "note-nonlinear", "exact-loewner",
        "exact-convex-relative", "exact-nonlinear-relative", "default", "exact-convex-tracking",
    )  # fmt: skip
    # a label is never a method name (issue 18: one word, one meaning)
    assert not set(labels) & {"loewner", "convex", "nonlinear"}


def test_design_methods_are_those_of_design():
    assert catalogue.design_methods() == synthesis.METHODS


def test_route_kinds_and_targets():
    assert catalogue.route("tustin (note)").kind == "note"
    assert catalogue.route("tustin").kind == "baseline"
    assert catalogue.route("note-convex").kind == "design"
    # the exact target: the "exact-" routes and the default
    for r in catalogue.ROUTES:
        assert r.aliasing_aware == (r.label.startswith("exact-") or r.label == "default"), r.label
        assert r.refined == (r.method in ("convex", "nonlinear", "default")), r.label
    assert catalogue.route("exact-convex-mm").options == {
        "aliasing": "auto",
        "reference_sampling": "zoh",
        "weight": "model_matching",
    }


def test_unknown_route():
    with pytest.raises(ValueError, match="unknown route 'magic'"):
        catalogue.route("magic")


def test_build_tustin_thins_the_data(dc):
    data = dc.measured_data(500)
    T = dc.sampling_time
    k = catalogue.build(catalogue.route("tustin"), data, dc.reference, T, 2)
    ref = ho.tustin_baseline(data.thin(200), dc.reference, T, order=2)
    np.testing.assert_allclose(k.num[0][0], ref.num[0][0], rtol=1e-12, atol=0)
    np.testing.assert_allclose(k.den[0][0], ref.den[0][0], rtol=1e-12, atol=0)


def test_build_design_passes_the_route_options(dc):
    data = dc.measured_data(500)
    T = dc.sampling_time
    grid = ho.target_grid(data, T, 30)
    res = catalogue.build(catalogue.route("exact-loewner"), data, dc.reference, T, 2, grid=grid)
    ref = ho.design(
        data,
        dc.reference,
        T,
        order=2,
        method="loewner",
        grid=grid,
        aliasing="auto",
        reference_sampling="zoh",
    )
    assert res.options["reference_sampling"] == "zoh"
    np.testing.assert_allclose(res.controller.den[0][0], ref.controller.den[0][0], rtol=1e-12)


def test_build_refuses_a_printed_controller(dc):
    with pytest.raises(ValueError, match="printed in the note"):
        catalogue.build(catalogue.route("hlddc (note)"), dc.data, dc.reference, 0.9, 2)


def test_build_example(dc):
    measured = dc.measured_data(300)
    note = catalogue.build_example(catalogue.route("hlddc (note)"), dc, 2, measured)
    assert note is dc.hlddc_note
    res = catalogue.build_example(catalogue.route("note-loewner"), dc, 2, measured)
    ref = ho.design(
        dc.data, dc.reference, dc.sampling_time, order=2, target="note"
    )  # the note's data
    np.testing.assert_allclose(res.controller.num[0][0], ref.controller.num[0][0], rtol=1e-12)


def test_catalogue_import_is_light():
    code = (
        "import sys, hlddc_opt.studies.catalogue; "
        "print(sorted(m for m in ('control', 'cvxpy', 'casadi', 'matplotlib') "
        "if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "[]"
