"""Reading frequency-data files and parsing model specifications (hlddc_opt.io)."""

import builtins

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

from hlddc_opt import FrequencyData
from hlddc_opt.io import (
    DataFileError,
    ReferenceSpecError,
    parse_plant,
    parse_reference,
    read_frequency_data,
    write_frequency_data_csv,
    write_frequency_data_npz,
)

# 17 significant digits in the files: re/im reads back to the last bit, magnitude
# and phase to a few ulps (exp/log/deg2rad round trips)
TOL_EXACT = 0.0
TOL_POLAR = 1e-13

PLANT = ct.tf([1.0, 3.0], [1.0, 0.4, 4.0])  # lightly damped, phase through -180°
OMEGA = np.logspace(-2, 2, 60)


@pytest.fixture(scope="module")
def data():
    return FrequencyData.from_model(PLANT, OMEGA)


def _lines(path, *lines):
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


# ------------------------------------------------------------------ round trips
@pytest.mark.parametrize("units", ["rad/s", "hz"])
@pytest.mark.parametrize(("form", "rtol"), [("re_im", TOL_EXACT), ("mag_phase", TOL_POLAR)])
def test_csv_round_trip(tmp_path, data, form, rtol, units):
    path = tmp_path / "plant.csv"
    write_frequency_data_csv(path, data, form=form, units=units)
    back = read_frequency_data(path)
    assert not back.isdiscrete
    assert_allclose(back.omega, data.omega, rtol=1e-15 if units == "hz" else 0, atol=0)
    assert_allclose(back.siso, data.siso, rtol=max(rtol, 1e-15 if units == "hz" else 0), atol=0)


def test_npz_round_trip(tmp_path, data):
    path = tmp_path / "plant.npz"
    write_frequency_data_npz(path, data)
    back = read_frequency_data(path)
    assert_allclose(back.omega, data.omega, rtol=0, atol=0)
    assert_allclose(back.siso, data.siso, rtol=0, atol=0)


def test_npz_freq_hz_and_mimo(tmp_path, data):
    path = tmp_path / "hz.npz"
    resp = np.stack([data.response[0], 2 * data.response[0]])  # (2, 1, N)
    np.savez(path, freq_hz=data.omega / (2 * np.pi), response=resp)
    back = read_frequency_data(path)
    assert back.shape == (2, 1)
    assert_allclose(back.omega, data.omega, rtol=1e-15, atol=0)
    assert_allclose(back.response, resp, rtol=0, atol=0)


def test_hz_and_rad_s_give_the_same_data(tmp_path, data):
    f = data.omega / (2 * np.pi)
    h = data.siso
    rows = [f"{a:.17g},{b.real:.17g},{b.imag:.17g}" for a, b in zip(f, h, strict=True)]
    hz = read_frequency_data(_lines(tmp_path / "a.csv", "freq_hz,re,im", *rows))
    bracket = read_frequency_data(_lines(tmp_path / "b.csv", "freq [Hz],re,im", *rows))
    comment = read_frequency_data(
        _lines(tmp_path / "c.csv", "# units: Hz", "# measured 2026", "freq,re,im", *rows)
    )
    flag = read_frequency_data(_lines(tmp_path / "d.csv", "frequency,re,im", *rows), units="hz")
    for d in (hz, bracket, comment, flag):
        assert_allclose(d.omega, data.omega, rtol=1e-15, atol=0)
        assert_allclose(d.siso, h, rtol=0, atol=0)
    rad = read_frequency_data(  # whitespace-separated columns too
        _lines(tmp_path / "e.csv", "freq re im", *[r.replace(",", "  ") for r in rows]),
        units="rad/s",
    )
    assert_allclose(rad.omega, f, rtol=0, atol=0)  # the same numbers read as rad/s


@pytest.mark.parametrize(
    ("header", "conv"),
    [
        ("omega,mag_db,phase_deg", lambda h: (20 * np.log10(np.abs(h)), np.rad2deg(np.angle(h)))),
        ("omega,mag,phase_rad", lambda h: (np.abs(h), np.angle(h))),
        ("omega [rad/s],mag [dB],phase [deg]", lambda h: (20 * np.log10(abs(h)), np.angle(h, 1))),
        ("w;magnitude;phase (rad)", lambda h: (np.abs(h), np.angle(h))),
    ],
)
def test_polar_variants(tmp_path, data, header, conv):
    a, b = conv(data.siso)
    sep = ";" if ";" in header else ","
    rows = [sep.join(f"{x:.17g}" for x in r) for r in zip(data.omega, a, b, strict=True)]
    back = read_frequency_data(_lines(tmp_path / "p.csv", header, *rows))
    assert_allclose(back.siso, data.siso, rtol=TOL_POLAR, atol=0)


def test_extra_columns_comments_and_blank_lines_are_ignored(tmp_path):
    path = _lines(
        tmp_path / "x.csv",
        "# exported by the analyser",
        "",
        "omega,re,im,coherence",
        "1.0,0.5,-0.5,0.99",
        "# a comment inside",
        "2.0,0.25,-0.4,0.98",
    )
    d = read_frequency_data(path)
    assert_allclose(d.omega, [1.0, 2.0], rtol=0, atol=0)
    assert_allclose(d.siso, [0.5 - 0.5j, 0.25 - 0.4j], rtol=0, atol=0)


# ----------------------------------------------------------------------- errors
BAD_CSV = {
    "missing column": (["omega,re", "1,2"], "missing column"),
    "missing frequency": (["re,im", "1,2"], "missing frequency column"),
    "non-numeric": (["omega,re,im", "1,2,3", "2,abc,3"], "line 3: non-numeric value 'abc'"),
    "both units": (["omega,freq_hz,re,im", "1,1,2,3"], "units do not add up"),
    "omega in hz": (["omega [Hz],re,im", "1,2,3"], "says Hz"),
    "empty": ([], "empty file"),
    "only comments": (["# nothing here"], "empty file"),
    "header only": (["omega,re,im"], "no data rows"),
    "field count": (["omega,re,im", "1,2"], "line 2 has 2 values"),
    "decreasing": (["omega,re,im", "1,1,0", "3,1,0", "2,1,0"], r"strictly increasing \(line 4"),
    "duplicate": (["omega,re,im", "1,1,0", "1,1,0"], "duplicates"),
    "negative": (["omega,re,im", "-1,1,0", "2,1,0"], "must be > 0"),
    "nan": (["omega,re,im", "1,nan,0"], "non-finite value 'nan'"),
    "no units": (["freq,re,im", "1,1,0"], "units of column 'freq' are not stated"),
    "bare phase": (["omega,mag,phase", "1,1,0"], "does not say its unit"),
    "negative magnitude": (["omega,mag,phase_deg", "1,-1,0"], "negative magnitude"),
    "both forms": (["omega,re,im,mag,phase_deg", "1,1,0,1,0"], "both re/im"),
    "comment contradicts header": (["# units: hz", "omega,re,im", "1,1,0"], "a comment says"),
    "unknown unit": (["omega [furlong],re,im", "1,1,0"], "unknown unit"),
}


@pytest.mark.parametrize("case", sorted(BAD_CSV))
def test_bad_csv_one_line_error(tmp_path, case):
    lines, match = BAD_CSV[case]
    path = _lines(tmp_path / "bad.csv", *lines)
    with pytest.raises(DataFileError, match=match) as info:
        read_frequency_data(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert str(path) in msg
    assert isinstance(info.value, ValueError)


def test_units_flag_contradicting_header(tmp_path):
    path = _lines(tmp_path / "hz.csv", "freq_hz,re,im", "1,1,0")
    with pytest.raises(DataFileError, match=r"units do not add up.*units='rad/s'"):
        read_frequency_data(path, units="rad/s")
    with pytest.raises(ValueError, match="`units` must be 'rad/s' or 'hz'"):
        read_frequency_data(path, units="kHz")


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(DataFileError, match="no such file"):
        read_frequency_data(tmp_path / "nope.csv")
    with pytest.raises(DataFileError, match="is a directory"):
        read_frequency_data(tmp_path)


def test_binary_file_is_not_csv(tmp_path):
    path = tmp_path / "blob.csv"
    path.write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(DataFileError, match="not a text"):
        read_frequency_data(path)


def test_npz_object_array_is_refused(tmp_path):
    path = tmp_path / "evil.npz"
    np.savez(path, omega=np.array([1.0]), response=np.array([object()], dtype=object))
    with pytest.raises(DataFileError, match=r"object .*refused") as info:
        read_frequency_data(path)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("arrays", "match"),
    [
        ({"w": np.ones(3), "response": np.ones(3)}, "wrong NPZ keys"),
        ({"omega": np.ones(3)}, "wrong NPZ keys"),
        (
            {"omega": [1.0, 2.0], "freq_hz": [1.0, 2.0], "response": [1.0, 1.0]},
            "both `omega`",
        ),
        ({"omega": [2.0, 1.0], "response": [1.0, 1.0]}, "strictly increasing"),
        ({"omega": [1.0, 2.0], "response": ["a", "b"]}, "numeric array"),
        ({"omega": [1.0, 2.0], "response": [1.0, 1.0, 1.0]}, "must have shape"),
        ({"omega": [[1.0, 2.0]], "response": [1.0, 1.0]}, "must be 1-D"),
    ],
)
def test_bad_npz(tmp_path, arrays, match):
    path = tmp_path / "bad.npz"
    np.savez(path, **{k: np.asarray(v) for k, v in arrays.items()})
    with pytest.raises(DataFileError, match=match):
        read_frequency_data(path)


def test_corrupt_npz(tmp_path):
    path = tmp_path / "broken.npz"
    path.write_bytes(b"PK\x03\x04 this is not a zip archive")
    with pytest.raises(DataFileError, match="not a readable NPZ"):
        read_frequency_data(path)


def test_npz_units_flag(tmp_path, data):
    path = tmp_path / "plant.npz"
    write_frequency_data_npz(path, data)
    assert read_frequency_data(path, units="rad/s").nfreq == data.nfreq
    with pytest.raises(DataFileError, match="units do not add up"):
        read_frequency_data(path, units="hz")


# ------------------------------------------------------------------- references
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
    with pytest.raises(ReferenceSpecError, match=match) as info:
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
        with pytest.raises(ReferenceSpecError):
            parse_reference(spec)
    assert not (tmp_path / "PWNED").exists()


def test_parse_reference_rejects_non_strings():
    with pytest.raises(TypeError, match="`spec` must be a string"):
        parse_reference(["1", "1,1"])


def test_parse_plant_allows_unstable_but_not_improper():
    _same_tf(parse_plant("[1]/[1, -1]"), ct.tf([1], [1, -1]))
    _same_tf(parse_plant("zpk zeros=[140.5] poles=[-1, 2] gain=0.5"),
             ct.zpk([140.5], [-1, 2], 0.5))  # fmt: skip
    with pytest.raises(ReferenceSpecError, match=r"plant model .*not proper"):
        parse_plant("[1, 0]/[1]")
