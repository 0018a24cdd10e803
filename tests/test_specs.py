"""Parsing model specifications given as text (hlddc_opt.specs)."""

import builtins

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

from hlddc_opt.exceptions import ModelSpecError, ReferenceSpecError
from hlddc_opt.specs import parse_plant, parse_reference, parse_transfer_function


def _same_tf(a, b, rtol=1e-12):
    """Same transfer function: compared on a few points (independent of scaling)."""
    assert ct.isctime(a, strict=True)
    s = 1j * np.array([0.0, 0.3, 1.0, 7.0]) + 0.1
    assert_allclose(a(s), b(s), rtol=rtol, atol=0)


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("[1]/[1, 2, 1]", ct.tf([1], [1, 2, 1])),
        ("1/1,2,1", ct.tf([1], [1, 2, 1])),
        ("[0.5, 1] / [1, 3, 2]", ct.tf([0.5, 1], [1, 3, 2])),
        ("(2, 1e-1)/(1, 5e-1, 2)", ct.tf([2, 0.1], [1, 0.5, 2])),
        ("zpk zeros=[] poles=[-1,-1] gain=1", ct.tf([1], [1, 2, 1])),
        ("zpk zeros=[-3] poles=[-1+2j, -1-2j] gain=2", ct.zpk([-3], [-1 + 2j, -1 - 2j], 2)),
        ("ZPK poles=[-2]", ct.tf([1], [1, 2])),
        ("second-order wn=1 zeta=1", ct.tf([1], [1, 2, 1])),
        ("second-order wn=2 zeta=0.7 gain=3", ct.tf([12], [1, 2.8, 4])),
        ("first-order tau=0.5", ct.tf([1], [0.5, 1])),
        ("first_order tau=0.5, gain=2", ct.tf([2], [0.5, 1])),
    ],
)
def test_parse_reference_forms(spec, expected):
    m = parse_reference(spec)
    assert isinstance(m, ct.TransferFunction)
    _same_tf(m, expected)


BAD_SPECS = {
    "improper": ("[1, 0, 0]/[1, 1]", "not proper"),
    "unstable": ("[1]/[1, -1]", "not stable"),
    "marginal": ("[1]/[1, 0]", "not stable"),
    "undamped": ("second-order wn=1 zeta=0", "not stable"),
    "zero denominator": ("1/0", "denominator is zero"),
    "zero numerator": ("0/[1, 1]", "numerator is zero"),
    "infinite": ("1e999/[1, 1]", "finite"),
    "nan name": ("[1, nan]/[1, 1]", "not a number"),
    "complex coefficient": ("[1j]/[1, 1]", "must be real"),
    "boolean": ("[True]/[1, 1]", "numbers only"),
    "unpaired pole": ("zpk poles=[-1+1j]", "conjugate pairs"),
    "no poles": ("zpk zeros=[] gain=1", "`poles=` is missing"),
    "unknown key": ("zpk poles=[-1] foo=2", "unknown key"),
    "negative wn": ("second-order wn=-1 zeta=1", "`wn` must be > 0"),
    "missing zeta": ("second-order wn=1", "`zeta=` is missing"),
    "zero tau": ("first-order tau=0", "`tau` must be > 0"),
    "list as scalar": ("first-order tau=[1, 2]", "one number"),
    "unknown form": ("third-order x=1", "cannot read"),
    "no form name": ("wn=1 zeta=1", "missing the form name"),
    "empty": ("   ", "empty specification"),
    "unclosed": ("[1]/[1, 2", "not a number|not closed"),
    "two slashes": ("1/2/3", "cannot read"),
    "garbage keyword value": ("first-order tau=1 )", "cannot read"),
    "code": ("__import__('os').system('echo hi')/[1]", "not a number"),
    "code in list": ("[1]/[__import__('os').getpid(), 1]", "not a number"),
    "lambda": ("zpk poles=[(lambda: -1)()]", "not a number"),
    "arithmetic": ("[2*3]/[1, 1]", "not a number"),
}


@pytest.mark.parametrize("case", sorted(BAD_SPECS))
def test_bad_reference_specs(case):
    spec, match = BAD_SPECS[case]
    with pytest.raises(ModelSpecError, match=match) as info:
        parse_reference(spec)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ValueError)


def test_specs_are_never_evaluated(tmp_path, monkeypatch):
    """No eval/exec: a spec that would create a file if run as code is refused, and
    parsing works with eval and exec removed."""
    monkeypatch.chdir(tmp_path)

    def forbidden(*args, **kwargs):
        raise AssertionError("eval/exec must not be called")

    monkeypatch.setattr(builtins, "eval", forbidden)
    monkeypatch.setattr(builtins, "exec", forbidden)
    _same_tf(parse_reference("zpk zeros=[-3] poles=[-1+2j, -1-2j] gain=2"),
             ct.zpk([-3], [-1 + 2j, -1 - 2j], 2))  # fmt: skip
    for spec in (
        "__import__('pathlib').Path('PWNED').touch()/[1]",
        "zpk poles=[__import__('pathlib').Path('PWNED').touch()]",
        "first-order tau=__import__('pathlib').Path('PWNED').touch()",
    ):
        with pytest.raises(ModelSpecError):
            parse_reference(spec)
    assert not (tmp_path / "PWNED").exists()


def test_parse_reference_rejects_non_strings():
    with pytest.raises(TypeError, match="`spec` must be a string"):
        parse_reference(["1", "1,1"])


def test_parse_plant_allows_unstable_but_not_improper():
    _same_tf(parse_plant("[1]/[1, -1]"), ct.tf([1], [1, -1]))
    _same_tf(parse_plant("zpk zeros=[140.5] poles=[-1, 2] gain=0.5"),
             ct.zpk([140.5], [-1, 2], 0.5))  # fmt: skip
    with pytest.raises(ModelSpecError, match=r"plant model .*not proper"):
        parse_plant("[1, 0]/[1]")


def test_plant_errors_are_model_spec_errors_under_both_names():
    assert ReferenceSpecError is ModelSpecError
    with pytest.raises(ReferenceSpecError, match=r"^plant model '\[1, 0\]/\[1\]'"):
        parse_plant("[1, 0]/[1]")


def test_parse_transfer_function_names_the_model():
    with pytest.raises(ModelSpecError, match=r"^controller '\[1\]/\[1, -1\]': not stable"):
        parse_transfer_function("[1]/[1, -1]", name="controller")
    _same_tf(parse_transfer_function("[1]/[1, -1]", require_stable=False), ct.tf([1], [1, -1]))
    with pytest.raises(ModelSpecError, match="longer than 4000 characters"):
        parse_transfer_function("1/" + ",".join(["1"] * 2001))


@pytest.mark.parametrize(
    ("parse", "name", "stable"),
    [(parse_reference, "reference", True), (parse_plant, "plant model", False)],
)
def test_reference_and_plant_parsers_are_documented(parse, name, stable):
    assert parse.__name__ == parse.__qualname__
    assert parse.__module__ == "hlddc_opt.specs"
    assert f"require_stable={stable}" in parse.__doc__
    assert f"name={name!r}" in parse.__doc__
    assert ">>> " in parse.__doc__
