"""Reports: strict JSON, the fields a person needs, readable PNG figures (hlddc_opt.report)."""

import dataclasses
import json
import math
from types import SimpleNamespace

import control as ct
import numpy as np
import pytest
from matplotlib.image import imread

import hlddc_opt as ho
from hlddc_opt._json import jsonable, versions
from hlddc_opt.analysis import Candidate, Target, assess
from hlddc_opt.report import comparison_table, figures, write_report
from hlddc_opt.studies.sweep import SweepResult, SweepRow

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
FIGURES = ("step_response", "frequency_response", "singular_values", "interpolation_error")


def strict_json(text):
    """json.loads that refuses NaN and ±Infinity (Python's json accepts them)."""

    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


class _Refinement:
    """A refinement result as the report sees it: its plain data, some of it not JSON."""

    def to_dict(self):
        return {
            "status": "converged",
            "iterations": 7,
            "initial_objective": 0.5,
            "final_objective": math.nan,
            "guarantees": SimpleNamespace(loop="checked on 4000 points"),  # not JSON by itself
        }


@pytest.fixture(scope="module")
def report(tmp_path_factory, dc):
    out = tmp_path_factory.mktemp("report")
    T = dc.sampling_time
    measured = dc.measured_data(400)
    res = ho.design(dc.data, dc.reference, T, order=2, target="note")
    refined = dataclasses.replace(res, refinement=_Refinement())
    cands = [
        Candidate("tustin (note)", dc.tustin_note, kind="note"),
        Candidate.from_result("loewner", res),
        Candidate.from_result("pretend-refined", refined),
        Candidate("unavailable", failure="n/a (not available: ImportError: no solver)"),
    ]
    target = Target("note", "the note's target", "e", res.target, short="note")
    assessments = assess(
        cands,
        sampling_time=T,
        reference=dc.reference,
        plant=dc.plant,
        data=measured,
        targets=[target],
    )
    files = write_report(
        out,
        assessments,
        sampling_time=T,
        reference=dc.reference,
        inputs={"data_file": "dc.csv", "band": [0.01, 1e4], "points": 400, "T": T, "nan": np.nan},
        targets=[target],
        data=measured,
        title="test report",
    )
    return SimpleNamespace(files=files, assessments=assessments, target=target, res=res)


def test_json_is_strict_and_complete(report):
    doc = strict_json(report.files.json.read_text(encoding="utf-8"))
    assert doc["inputs"]["data_file"] == "dc.csv"
    assert doc["inputs"]["nan"] is None  # NaN written as null
    assert doc["sampling_time"] == pytest.approx(0.9, rel=0, abs=0)
    for name in ("python", "numpy", "scipy", "control", "cvxpy", "casadi", "hlddc_opt"):
        assert name in doc["versions"]
    assert doc["versions"]["numpy"] == np.__version__
    labels = [d["label"] for d in doc["designs"]]
    assert labels == ["tustin (note)", "loewner", "pretend-refined", "unavailable"]
    assert doc["targets"][0]["points"] == report.res.target.nfreq


def test_design_entries(report):
    doc = strict_json(report.files.json.read_text(encoding="utf-8"))
    by = {d["label"]: d for d in doc["designs"]}
    lw = by["loewner"]
    k = report.res.controller
    np.testing.assert_allclose(lw["controller"]["num"], k.num[0][0], rtol=1e-15, atol=0)
    np.testing.assert_allclose(lw["controller"]["den"], k.den[0][0], rtol=1e-15, atol=0)
    # complex numbers as [re, im]
    poles = np.array([complex(*p) for p in lw["controller"]["poles"]])
    np.testing.assert_allclose(
        np.sort_complex(poles), np.sort_complex(report.res.poles), rtol=1e-12
    )
    assert all(len(z) == 2 for z in lw["controller"]["zeros"])
    ev = report.assessments[1].evaluation
    assert lw["metrics"]["ise"] == pytest.approx(ev.ise, rel=1e-15)
    assert set(ev.to_dict()) <= set(lw["metrics"])
    err = lw["interpolation_error"]["note"]
    assert err["max"] == pytest.approx(report.res.max_error, rel=1e-12)
    assert err["median"] == pytest.approx(report.res.median_error, rel=1e-12)
    assert lw["loop_check"]["stable"] is True
    assert lw["loop_check"]["modulus_margin"] > 0
    assert lw["design"]["method"] == "loewner"
    assert lw["design"]["loewner"]["rank"] == report.res.loewner.fit.rank
    assert lw["design"]["refinement"] is None
    # the note's printed controller: no design diagnostics, but metrics and errors
    assert by["tustin (note)"]["design"] is None
    assert by["tustin (note)"]["metrics"]["stable"] is True
    assert by["unavailable"]["available"] is False
    assert "ImportError" in by["unavailable"]["failure"]


def test_refinement_entry_from_to_dict(report):
    doc = strict_json(report.files.json.read_text(encoding="utf-8"))
    ref = {d["label"]: d for d in doc["designs"]}["pretend-refined"]["design"]["refinement"]
    assert ref["type"] == "_Refinement"
    assert ref["status"] == "converged"
    assert ref["iterations"] == 7
    assert ref["initial_objective"] == 0.5
    assert ref["final_objective"] is None  # NaN -> null
    assert ref["guarantees"] == {"loop": "checked on 4000 points"}


def test_figures_are_pngs_of_a_readable_size(report):
    assert set(report.files.figures) == set(FIGURES)
    for path in report.files.figures.values():
        data = path.read_bytes()
        assert data.startswith(PNG_SIGNATURE)
        assert len(data) > 10_000
    img = imread(report.files.figures["step_response"])
    h, w = img.shape[:2]
    assert h >= 600  # 120 dpi, several panels
    assert w >= 800
    assert img.shape[2] in (3, 4)
    assert np.std(img[..., :3]) > 0.05  # not a blank canvas


def test_markdown_embeds_the_figures(report):
    md = report.files.markdown.read_text(encoding="utf-8")
    assert md.startswith("# test report")
    for name in FIGURES:
        assert f"]({name}.png)" in md
        assert (report.files.directory / f"{name}.png").exists()
    assert "| design | stable |" in md
    assert "n/a (not available" in md
    assert "refinement (_Refinement): status converged" in md


def test_comparison_table(report):
    table = comparison_table(report.assessments, [report.target])
    lines = table.splitlines()
    assert lines[0].split()[:3] == ["design", "stable", "rho"]
    row = next(x for x in lines if x.startswith("loewner "))
    ise = report.assessments[1].evaluation.ise
    assert f"{ise:.3e}" in row
    assert any(x.startswith("unavailable") and "n/a" in x for x in lines)


def test_table_without_plant_model(dc):
    res = ho.design(dc.data, dc.reference, dc.sampling_time, order=2, target="note")
    a = assess([Candidate.from_result("loewner", res)], sampling_time=0.9, reference=dc.reference)
    table = comparison_table(a, [Target("note", "the note's target", "e", res.target)])
    row = next(x for x in table.splitlines() if x.startswith("loewner"))
    assert row.split()[1:7] == ["-"] * 6
    assert "need a plant model" in table


def test_jsonable():
    @dataclasses.dataclass
    class Inner:
        x: float
        model: object

    out = jsonable(
        {
            "nan": math.nan,
            "inf": np.float64(np.inf),
            "c": 1 - 2j,
            "arr": np.array([1.0, np.nan]),
            "carr": np.array([1j]),
            "int": np.int64(3),
            "bool": np.bool_(True),
            "tuple": (1, 2),
            "tf": ct.tf([1], [1, 1], 0.1),
            "dc": Inner(np.float32(0.5), ct.tf([1], [1, 1])),
            "other": object,
        }
    )
    assert out["nan"] is None
    assert out["inf"] is None
    assert out["c"] == [1.0, -2.0]
    assert out["arr"] == [1.0, None]
    assert out["carr"] == [[0.0, 1.0]]
    assert out["int"] == 3
    assert out["bool"] is True
    assert out["tuple"] == [1, 2]
    assert out["tf"] == {"num": [1.0], "den": [1.0, 1.0], "dt": 0.1}
    assert out["dc"] == {"x": 0.5}  # models inside dataclasses are left out
    assert isinstance(out["other"], str)
    json.dumps(out, allow_nan=False)


def test_versions():
    v = versions()
    assert v["numpy"] == np.__version__
    assert v["control"] == ct.__version__


@pytest.mark.slow
def test_plot_sweep_marks_unstable_points(tmp_path):
    rows = []
    for T, rho_a, rho_b in ((0.1, 0.5, 0.7), (0.3, 0.6, 1.02), (1.0, 0.7, 1.2)):
        ok_b = rho_b < 1
        ise_b = 2e-3 * T if ok_b else math.inf
        rows.append(
            SweepRow(T, "tustin", "tustin", True, stable=True, spectral_radius=rho_a, ise=1e-3 * T)
        )
        rows.append(
            SweepRow(T, "loewner", "loewner", True, stable=ok_b, spectral_radius=rho_b, ise=ise_b)
        )
    rows.append(SweepRow(2.0, "loewner", "loewner", False, error="ValueError: no data"))
    result = SweepResult(rows, [0.1, 0.3, 1.0, 2.0], ["tustin", "loewner"], {"order": 2})
    path = figures.save_figure(figures.plot_sweep(result), tmp_path / "sweep.png")
    img = imread(path)
    assert img.shape[0] > 400
    assert img.shape[1] > 600
    # without a plant model the data-based columns are drawn instead
    rows = [
        SweepRow(
            T,
            "x",
            "loewner",
            True,
            max_error_exact=0.1 * T,
            loop_check_stable=T < 0.5,
            loop_modulus_margin=0.5 / T,
        )
        for T in (0.1, 0.3, 1.0)
    ]
    fig = figures.plot_sweep(SweepResult(rows, [0.1, 0.3, 1.0], ["x"], {}))
    path = figures.save_figure(fig, tmp_path / "s2.png")
    assert path.read_bytes().startswith(PNG_SIGNATURE)


def test_plot_functions_refuse_empty_input():
    with pytest.raises(ValueError, match="`evaluations` is empty"):
        figures.plot_step_responses([])
    with pytest.raises(ValueError, match="`fits` is empty"):
        figures.plot_singular_values([])
    with pytest.raises(ValueError, match="`panels` is empty"):
        figures.plot_interpolation_errors([])


def test_figures_compose(report):
    """A plot draws into the axes or the empty figure it is given and returns the figure."""
    from matplotlib.figure import Figure

    res = report.res
    fig = Figure(figsize=(10, 4))
    left, right = fig.subplots(1, 2)
    out = figures.plot_singular_values([("loewner", res.loewner.fit, res.order)], ax=right)
    assert out is fig
    assert right.get_title() == "Loewner singular values (normalised)"
    assert not left.has_data()
    empty = Figure()
    out = figures.plot_frequency_responses(
        res.sampling_time, controllers=[("loewner", res.controller)], fig=empty
    )
    assert out is empty
    assert len(empty.axes) == 2
    assert isinstance(
        figures.plot_step_responses([("x", report.assessments[1].evaluation)]), Figure
    )


# ------------------------------------------------------ many designs, extreme values
def _legend_texts(fig):
    return [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]


def _design_lines(ax):
    """The lines of the designs in a panel (markers staggered along them)."""
    return [ln for ln in ax.get_lines() if ln.get_markevery() is not None]


def test_singular_values_label_each_design_with_its_own_order(report):
    """Designs sharing one Loewner fit are one curve, but each keeps its own order
    (an order-8 refinement of an order-7 Loewner start is not "order 7")."""
    res = report.res
    fits = [
        ("exact-loewner", res.loewner.fit, 7),
        ("exact-convex-relative", res.loewner.fit, 8),
        ("exact-nonlinear-relative", res.loewner.fit, 8),
    ]
    fig = figures.plot_singular_values(fits)
    texts = _legend_texts(fig)
    assert "controller order 7 (exact-loewner)" in texts
    assert "controller order 8 (exact-convex-relative, exact-nonlinear-relative)" in texts
    curves = [t for t in texts if "rank" in t]
    assert curves == [f"exact-loewner / exact-convex-relative / exact-nonlinear-relative: rank "
                      f"{res.loewner.fit.rank} at the tolerance"]  # fmt: skip
    fig = figures.plot_singular_values([("a", res.loewner.fit, 2), ("b", res.loewner.fit, 2)])
    assert "controller order 2" in _legend_texts(fig)  # one order: no names needed


@pytest.mark.slow
def test_ten_designs_are_split_into_columns_with_every_curve_marked(report):
    ev = report.assessments[1].evaluation
    evals = [(f"design {i}", ev) for i in range(10)]  # ten identical curves: the worst case
    fig = figures.plot_step_responses(evals)
    assert len(fig.axes) == 6  # 3 rows x 2 columns of 5 designs
    assert [ax.get_title() for ax in fig.axes[:2]] == ["designs 1–5 of 10", "designs 6–10 of 10"]
    for ax in fig.axes:
        assert len(_design_lines(ax)) <= figures.PER_PANEL
    texts = _legend_texts(fig)
    for i in range(10):
        assert sum(t.startswith(f"design {i} (ISE") for t in texts) == 1
    # identical curves of a panel: distinct markers, at distinct instants
    err_panel = fig.axes[2]  # row 2, column 1: the tracking errors of designs 0-4
    lines = _design_lines(err_panel)
    assert len({ln.get_marker() for ln in lines}) == len(lines) == 5
    assert len({ln.get_markevery()[0] for ln in lines}) == 5
    # the frequency responses and the interpolation errors split the same way
    k = report.res.controller
    fig = figures.plot_frequency_responses(0.9, controllers=[(f"d{i}", k) for i in range(10)])
    assert len(fig.axes) == 4
    assert all(len(_design_lines(ax)) <= figures.PER_PANEL for ax in fig.axes)
    w, e = report.res.target.omega, report.res.error
    fig = figures.plot_interpolation_errors([("t", [(f"d{i}", w, e) for i in range(10)])])
    assert len(fig.axes) == 2
    assert [len(_design_lines(ax)) for ax in fig.axes] == [5, 5]
    # up to PER_PANEL designs: one column, as before
    assert len(figures.plot_step_responses(evals[:5]).axes) == 3


def _margin_sweep(extreme):
    rows = []
    for T in (0.1, 0.2, 0.4, 0.9):
        for k, label in enumerate(("tustin", "loewner", "exact-loewner")):
            margin = extreme if (label == "loewner" and T == 0.2) else 0.3 + 0.05 * k + 0.1 * T
            rows.append(SweepRow(T, label, label, True, max_error_exact=0.01 * (k + 1),
                                 loop_check_stable=True, loop_modulus_margin=margin))  # fmt: skip
    return SweepResult(rows, [0.1, 0.2, 0.4, 0.9], ["tustin", "loewner", "exact-loewner"], {})


def test_sweep_margin_axis_is_readable_with_an_extreme_value():
    fig = figures.plot_sweep(_margin_sweep(1.6e11))
    ax_b = fig.axes[1]
    assert ax_b.get_yscale() == "log"
    lo, hi = ax_b.get_ylim()
    assert hi < 1e3  # 1.6e11 is on the top edge, not the top of the axis
    assert hi / lo < 1e3  # the margins 0.3-0.9 keep a readable share of the height
    assert "1.6e+11" in [t.get_text() for t in ax_b.texts]
    assert any("on the edge" in t for t in _legend_texts(fig))
    fig = figures.plot_sweep(_margin_sweep(0.6))  # nothing extreme: nothing clipped
    assert not fig.axes[1].texts
    assert fig.axes[1].get_yscale() == "log"


def test_sweep_spectral_radius_is_clipped_and_written():
    rows = [
        SweepRow(
            T,
            "loewner",
            "loewner",
            True,
            stable=T != 0.4,
            spectral_radius=37.0 if T == 0.4 else 0.6,
            ise=1e-3,
        )
        for T in (0.1, 0.4, 0.9)
    ]
    fig = figures.plot_sweep(SweepResult(rows, [0.1, 0.4, 0.9], ["loewner"], {}))
    ax_b = fig.axes[1]
    assert ax_b.get_ylim()[1] <= 1.1 * figures.RHO_CLIP
    assert [t.get_text() for t in ax_b.texts] == ["37"]


def test_report_figure_keeps_each_designs_order(report, dc):
    """Through write_report's figure list: a refinement of another order than its start."""
    from hlddc_opt.report import write

    res = report.res
    higher = dataclasses.replace(res, order=res.order + 1)  # same fit, another order
    cands = [Candidate.from_result("start", res), Candidate.from_result("refined", higher)]
    a = assess(cands, sampling_time=dc.sampling_time, reference=dc.reference)
    makers = write._figure_makers(a, sampling_time=0.9, targets=[], ideal=None, name="x")
    texts = _legend_texts(makers["singular_values"]())
    assert f"controller order {res.order} (start)" in texts
    assert f"controller order {res.order + 1} (refined)" in texts
