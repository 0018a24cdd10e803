"""Controller files that cannot lie: the JSON forms checked against each other on load,
clear errors for broken files, and the SOS table (hlddc_opt.export.serialize)."""

import copy
import json

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from test_export import random_cases  # the same random controllers (tests/ is on the path)

import hlddc_opt as ho
from hlddc_opt.export import (
    SOSForm,
    from_json,
    read_sos_csv,
    to_json,
    to_sos,
    write_json,
    write_sos_csv,
)
from hlddc_opt.export.serialize import CHECK_POINTS

FORMS = ("tf", "zpk", "sos", None)


@pytest.fixture(scope="module")
def dc_note():
    return ho.examples.dc_motor().hlddc_note


@pytest.fixture(scope="module")
def flex_ss():
    ex = ho.examples.flexible_transmission()
    return ho.design(ex.data, ex.reference, ex.sampling_time, order=8, target="note").system


def _write(tmp_path, doc, name="k.json"):
    path = tmp_path / name
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


# ------------------------------------------------------------- honest documents
@pytest.mark.parametrize("which", ["dc_hlddc", "dc_tustin", "flex_hlddc", "flex_tustin"])
def test_note_controllers_load_in_every_form(which, tmp_path):
    ex = ho.examples.dc_motor() if which.startswith("dc") else ho.examples.flexible_transmission()
    K = getattr(ex, which.split("_")[1] + "_note")
    path = write_json(K, tmp_path / "k.json")
    z = CHECK_POINTS
    for form in FORMS:
        back = from_json(path, form=form)
        assert_allclose(back(z), K(z), rtol=1e-7)  # 8th order, 4-digit coefficients


@pytest.mark.slow
def test_random_controllers_and_a_state_space_load(flex_ss, tmp_path):
    for i, K in enumerate([*random_cases(), flex_ss]):
        path = write_json(K, tmp_path / f"k{i}.json")
        assert isinstance(from_json(path), type(K))
        assert isinstance(from_json(path, form="sos"), SOSForm)


def test_integrator_snapped_within_its_tolerance_is_accepted():
    # a pole at 1 + 5e-7, set to 1 by to_sos(integrator_tol=1e-6): the SOS form differs
    # from the TF by exactly that move, which the check allows (and only that)
    K = ct.tf([1.0, -0.5], np.poly([1.0 + 5e-7, 0.3]), 0.1)
    doc = to_json(K, integrator_tol=1e-6)
    assert doc["sos"]["integrator_section"] is not None
    assert doc["sos"]["integrator_tol"] == 1e-6
    assert isinstance(from_json(doc, form="sos"), SOSForm)
    doc["sos"]["integrator_tol"] = 1e-9  # the same file claiming a tighter snap: refused
    with pytest.raises(ValueError, match="sos disagrees"):
        from_json(doc)


def test_documents_without_integrator_tol_still_load(dc_note):
    doc = to_json(dc_note)
    del doc["sos"]["integrator_tol"]  # written before the entry existed
    assert from_json(doc).dt == dc_note.dt


# ------------------------------------------------------------- tampered forms
def test_numerator_times_ten_is_refused_whatever_the_form(dc_note, tmp_path):
    doc = to_json(dc_note)
    doc["transfer_function"]["num"] = [10 * c for c in doc["transfer_function"]["num"]]
    path = _write(tmp_path, doc)
    for form in FORMS:
        with pytest.raises(ValueError, match="transfer_function disagrees with zpk, sos") as e:
            from_json(path, form=form)
        assert str(path) in str(e.value)
        assert "edited or corrupted" in str(e.value)


def test_zpk_pole_moved_to_5_is_refused(dc_note):
    doc = to_json(dc_note)
    doc["zpk"]["poles"][1] = [5.0, 0.0]
    with pytest.raises(ValueError, match=r"zpk disagrees with transfer_function, sos"):
        from_json(doc, form="tf")


@pytest.mark.parametrize(
    ("entry", "edit", "name"),
    [
        ("sos", lambda d: d["sections"][0].__setitem__(1, d["sections"][0][1] + 1e-4), "sos"),
        ("difference_equation", lambda d: d["b"].__setitem__(0, d["b"][0] * 1.000001), "diff"),
        ("zpk", lambda d: d.__setitem__("gain", d["gain"] * (1 + 1e-6)), "zpk"),
    ],
)
def test_small_edits_of_one_form_are_refused(dc_note, entry, edit, name):
    doc = to_json(dc_note)
    edit(doc[entry])
    with pytest.raises(ValueError, match=f"{name}[a-z_]* disagrees"):
        from_json(doc)


def test_state_space_edit_is_refused(flex_ss):
    doc = to_json(flex_ss)
    doc["state_space"]["A"][0][0] += 1e-3
    with pytest.raises(ValueError, match="state_space disagrees"):
        from_json(doc, form="sos")


def test_forms_split_two_against_two_are_named(dc_note):
    doc = to_json(dc_note)
    doc["transfer_function"]["num"] = [2 * c for c in doc["transfer_function"]["num"]]
    doc["difference_equation"]["b"] = [2 * c for c in doc["difference_equation"]["b"]]
    with pytest.raises(ValueError, match=r"\{transfer_function, difference_equation\} vs"):
        from_json(doc)


# ------------------------------------------------------------- broken files
def test_truncated_file_names_the_file(dc_note, tmp_path):
    path = write_json(dc_note, tmp_path / "k.json")
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    with pytest.raises(ValueError, match="not valid JSON") as e:
        from_json(path)
    assert not isinstance(e.value, json.JSONDecodeError)
    assert str(path) in str(e.value)
    assert "truncated or corrupt" in str(e.value)
    path.write_text("")
    with pytest.raises(ValueError, match="not valid JSON"):
        from_json(path)
    path.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(ValueError, match="not a UTF-8 text file"):
        from_json(path)
    path.write_text("[1, 2]")
    with pytest.raises(ValueError, match="a JSON object is expected"):
        from_json(path)


@pytest.mark.parametrize(
    ("text", "entry"),
    [
        ('"num": [NaN, 3.945, 0.2366]', "transfer_function.num"),
        ('"num": [Infinity, 3.945, 0.2366]', "transfer_function.num"),
        ('"num": [null, 3.945, 0.2366]', "transfer_function.num"),
    ],
)
def test_non_finite_coefficients_are_refused(dc_note, tmp_path, text, entry):
    raw = json.dumps(to_json(dc_note))
    raw = raw.replace('"num": [4.244, 3.945, 0.2366]', text, 1)
    with pytest.raises(ValueError, match=f"`{entry}` has non-finite values") as e:
        from_json(_write_text(tmp_path, raw))
    assert "k.json" in str(e.value)


def _write_text(tmp_path, text):
    path = tmp_path / "k.json"
    path.write_text(text, encoding="utf-8")
    return path


def test_non_finite_values_in_other_forms(dc_note):
    for entry, key, value in (
        ("zpk", "poles", [[float("nan"), 0.0], [1.0, 0.0]]),
        ("zpk", "gain", None),
        ("difference_equation", "a", [1.0, None, 0.1]),
        ("sos", "gain", float("inf")),
    ):
        doc = to_json(dc_note)
        doc[entry][key] = value
        with pytest.raises(ValueError, match=entry):
            from_json(doc)


@pytest.mark.parametrize("dt", [-0.9, 0, "abc", None, True, [0.9], float("nan")])
def test_bad_dt(dc_note, dt):
    doc = to_json(dc_note)
    doc["dt"] = dt
    with pytest.raises(ValueError, match="`dt` must be a positive, finite number"):
        from_json(doc)


def test_missing_dt_and_sos_dt_mismatch(dc_note):
    doc = to_json(dc_note)
    del doc["dt"]
    with pytest.raises(ValueError, match=r"lacks the key\(s\) \['dt'\]"):
        from_json(doc)
    doc = to_json(dc_note)
    doc["sos"]["dt"] = 0.5
    with pytest.raises(ValueError, match=r"`sos\.dt` = 0\.5 differs from `dt` = 0\.9"):
        from_json(doc)


@pytest.mark.parametrize("version", [2, 0, "1", 1.0, None, True])
def test_unknown_version(dc_note, version):
    doc = to_json(dc_note)
    doc["version"] = version
    with pytest.raises(ValueError, match="unknown version"):
        from_json(doc)


def test_unknown_format_and_malformed_entries(dc_note, flex_ss):
    for edit, match in (
        (lambda d: d.__setitem__("format", "something.else"), "not an hlddc_opt.controller"),
        (lambda d: d.__setitem__("source", "frd"), "`source` must be 'tf' or 'ss'"),
        (lambda d: d.__setitem__("zpk", [1, 2]), "`zpk` must be a JSON object"),
        (lambda d: d["zpk"].__setitem__("poles", [1.0, 2.0, 3.0]), "2 dimension"),
        (lambda d: d["zpk"].__setitem__("poles", [[1.0, 2.0, 3.0]]), r"\[re, im\] pairs"),
        (lambda d: d["transfer_function"].__setitem__("den", [0.0]), "den` is zero"),
        (lambda d: d["transfer_function"].__setitem__("num", "4.244"), "1 dimension"),
        (lambda d: d["transfer_function"].__setitem__("num", [1, 2, 3, 4]), "improper"),
        (lambda d: d["sos"].__setitem__("sections", [[1, 2, 3]]), r"`sos`: `sections`"),
        (lambda d: d.__setitem__("source", "ss"), "no `state_space` entry"),
    ):
        doc = to_json(dc_note)
        edit(doc)
        with pytest.raises(ValueError, match=match):
            from_json(doc)
    doc = to_json(flex_ss)
    doc["state_space"]["B"] = doc["state_space"]["B"][:-1]
    with pytest.raises(ValueError, match="shapes do not fit a SISO model"):
        from_json(doc)


def test_source_is_not_modified(dc_note):
    doc = to_json(dc_note)
    before = copy.deepcopy(doc)
    from_json(doc, form="zpk")
    assert doc == before


# ------------------------------------------------------------- the SOS table
@pytest.mark.parametrize("which", ["dc", "flex"])
def test_sos_csv_round_trip(which, flex_ss, dc_note, tmp_path):
    K = dc_note if which == "dc" else flex_ss
    path = write_sos_csv(K, tmp_path / "k_sos.csv")
    form = to_sos(K)
    back = read_sos_csv(path)
    assert_array_equal(back.sections, form.sections)  # 17 digits: exact
    assert back.gain == form.gain
    assert back.dt == form.dt
    assert back.integrator_section == form.integrator_section
    assert_array_equal(np.loadtxt(path, delimiter=",", ndmin=2), form.sections)
    text = path.read_text()
    assert f"# gain = {form.gain:.17g}" in text
    assert "difference equation" in text


def test_sos_csv_of_an_sos_form_and_bad_files(tmp_path):
    form = SOSForm([[0.5, 0.1, 0.0, 1.0, -0.3, 0.0]], 2.0, 0.01)
    path = write_sos_csv(form, tmp_path / "one.csv")
    back = read_sos_csv(path)
    assert back.integrator_section is None
    assert_array_equal(back.sections, form.sections)
    (tmp_path / "bad.csv").write_text("# gain = 1\n# dt = 0.1\n1,2,3\n")
    with pytest.raises(ValueError, match="integrator_section"):
        read_sos_csv(tmp_path / "bad.csv")
    (tmp_path / "bad.csv").write_text("# gain = 1\n# dt = 0.1\n# integrator_section = none\n1,2\n")
    with pytest.raises(ValueError, match="not an SOS table"):
        read_sos_csv(tmp_path / "bad.csv")
