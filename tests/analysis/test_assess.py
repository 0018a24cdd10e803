"""One assessment path: exact loop, data-based loop check and interpolation errors."""

import json

import control as ct
import numpy as np
import pytest

import hlddc_opt as ho
from hlddc_opt._json import dumps
from hlddc_opt.analysis import Candidate, Target, assess


@pytest.fixture(scope="module")
def assessed(dc):
    measured = dc.measured_data(400)
    res = ho.design(dc.data, dc.reference, dc.sampling_time, order=2, target="note")
    target = Target("note", "the note's target", "e", res.target)
    cands = [
        Candidate.from_result("loewner", res),
        Candidate("tustin (note)", dc.tustin_note, kind="note"),
        Candidate("missing", failure="n/a (failed: RuntimeError: no)"),
    ]
    out = assess(
        cands,
        sampling_time=dc.sampling_time,
        reference=dc.reference,
        plant=dc.plant,
        data=measured,
        targets=[target],
    )
    return measured, res, out


def test_order_and_failures_kept(assessed):
    _, _, out = assessed
    assert [a.label for a in out] == ["loewner", "tustin (note)", "missing"]
    miss = out[2]
    assert miss.evaluation is None
    assert miss.loop is None
    assert miss.errors == {}
    assert miss.to_dict() == {
        "label": "missing",
        "kind": "design",
        "available": False,
        "failure": "n/a (failed: RuntimeError: no)",
    }


def test_same_numbers_as_the_single_tools(assessed, dc):
    measured, res, out = assessed
    a = out[0]
    ev = ho.evaluate(dc.plant, dc.reference, res.controller)
    assert a.evaluation.ise == pytest.approx(ev.ise, rel=1e-12)
    chk = ho.loop_check(measured, res.controller)  # the same grid as assessed
    assert a.loop.stable == chk.stable
    assert a.loop.winding == chk.winding
    assert a.loop.modulus_margin == pytest.approx(chk.modulus_margin, rel=1e-12)
    np.testing.assert_allclose(a.errors["note"], res.error, rtol=1e-10, atol=1e-15)


def test_to_dict_is_plain_data(assessed):
    _, res, out = assessed
    d = out[0].to_dict()
    assert d["controller"]["order"] == 2
    assert d["controller"]["pole_radius"] == pytest.approx(np.max(np.abs(res.poles)), rel=1e-12)
    assert d["interpolation_error"]["note"]["max"] == pytest.approx(res.max_error, rel=1e-12)
    assert d["loop_check"]["stable"] is True
    assert d["metrics"]["stable"] is True
    assert {"final_value", "t_final"} <= set(d["metrics"])
    doc = json.loads(dumps(out))  # through the one JSON policy, via to_dict()
    assert doc[1]["kind"] == "note"


def test_problems_are_notes_not_exceptions(dc):
    k = ct.tf([1.0], [1.0, -0.5], 0.5)  # dt differs from the targets' T
    target = Target("note", "t", "e", ho.ideal_discrete(dc.data, dc.reference, 0.9))
    [a] = assess([Candidate("wrong dt", k)], sampling_time=0.9, reference=dc.reference,
                 targets=[target])  # fmt: skip
    assert a.errors == {}
    assert any(n.startswith("error on note not computed") for n in a.notes)
