"""Reading and writing frequency-data files (hlddc_opt.io), and the sample files."""

import tomllib
from pathlib import Path

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt.samples
from hlddc_opt import FrequencyData, examples
from hlddc_opt.exceptions import DataFileError
from hlddc_opt.io import (
    _csv_files,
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


# ------------------------------------------------- one separator per file (csv)
@pytest.mark.parametrize(
    "lines",
    [
        ['"omega [rad/s]","re","im"', '"1.0","0.5","-0.5"', '2.0,"0.25",-0.4'],  # quoted
        ["omega\tre\tim", "1.0\t 0.5 \t-0.5", "2.0  \t0.25\t\t-0.4"],  # tabs, aligned
        ["omega; re; im", "1.0; 0.5; -0.5", "2.0;0.25;-0.4"],
    ],
    ids=["quoted", "tabs", "semicolons"],
)
def test_separators_and_quotes(tmp_path, lines):
    d = read_frequency_data(_lines(tmp_path / "s.csv", *lines))
    assert_allclose(d.omega, [1.0, 2.0], rtol=0, atol=0)
    assert_allclose(d.siso, [0.5 - 0.5j, 0.25 - 0.4j], rtol=0, atol=0)


@pytest.mark.parametrize(
    ("lines", "match"),
    [
        # the header's separator holds for every line: no per-line guess
        (["omega,re,im", "1;0.5;-0.5"], "line 2 has 1 values but the header has 3 columns"),
        (
            ["omega;re;im", "1,5;0.5;-0.5"],
            r"line 2: non-numeric value '1,5' in column 'omega'; decimal commas are not",
        ),
        (["omega,re,im", '1,"0.5,-0.5'], "line 2: cannot split it into fields"),
    ],
)
def test_one_separator_per_file(tmp_path, lines, match):
    with pytest.raises(DataFileError, match=match):
        read_frequency_data(_lines(tmp_path / "s.csv", *lines))


def test_scan_keeps_line_numbers_and_units_comment():
    text = "# units: Hz\n\nfreq; re ;im\n# inside\n1;2;3\n# units: rad/s\n\n4;5;6\n"
    table = _csv_files._scan("f.csv", text)
    assert table.header == ["freq", "re", "im"]
    assert table.header_line == 3
    assert table.rows == [(5, ["1", "2", "3"]), (8, ["4", "5", "6"])]
    assert table.comment_units == "hz"  # a units comment after the header is a comment


def test_resolve_columns_and_to_values():
    text = "w;coherence;magnitude;phase (rad)\n1;0.9;2;0.5\n3;0.8;4;-0.5\n"
    table = _csv_files._scan("f.csv", text)
    cols = _csv_files._resolve_columns("f.csv", table, None)
    assert cols.roles == ("omega", "mag", "phase_rad")
    assert cols.index == (0, 2, 3)
    assert cols.names == ("w", "magnitude", "phase (rad)")
    assert cols.freq_units == "rad/s"
    lines, values = _csv_files._to_values("f.csv", table, cols)
    assert lines.tolist() == [2, 3]
    assert_allclose(values, [[1, 2, 0.5], [3, 4, -0.5]], rtol=0, atol=0)
    with pytest.raises(DataFileError, match="units do not add up"):
        _csv_files._resolve_columns("f.csv", table, "hz")


# ------------------------------------------------------------- decimal commas
DECIMAL_COMMAS = {
    "semicolons": ["omega;re;im", "0,5;1,2;-0,3", "1,0;0,5;0,1"],
    "tabs": ["omega\tre\tim", "0,5\t1,2\t-0,3"],
    "blanks": ["omega re im", "0,5 1,2e-3 -0,3"],
    "commas, all split": ["omega,re,im", "0,5,1,2,-0,3"],
    "commas, one split": ["omega,re,im", "1,1,2,0"],  # omega = 1, re = 1,2, im = 0
    "commas, after a good line": ["omega,re,im", "1,0.5,0", "2,0,5,0"],
}


@pytest.mark.parametrize("case", sorted(DECIMAL_COMMAS))
def test_decimal_commas_say_so(tmp_path, case):
    path = _lines(tmp_path / "dec.csv", *DECIMAL_COMMAS[case])
    with pytest.raises(DataFileError, match="decimal commas are not supported") as info:
        read_frequency_data(path)
    msg = str(info.value)
    assert "decimal point" in msg  # what to do
    assert "header has" not in msg  # not the field count
    assert str(path) in msg
    assert "\n" not in msg


def test_extra_fields_that_are_not_decimal_commas(tmp_path):
    # a real number among them: not a decimal comma split, the field count is the problem
    path = _lines(tmp_path / "x.csv", "omega,re,im", "1,2.5,3,4")
    with pytest.raises(DataFileError, match="line 2 has 4 values but the header has 3"):
        read_frequency_data(path)
    path = _lines(tmp_path / "y.csv", "omega;re;im", "1;abc;3")
    with pytest.raises(DataFileError, match=r"non-numeric value 'abc' in column 're'\.$"):
        read_frequency_data(path)


def test_comment_lines_are_written_and_ignored(tmp_path, data):
    path = tmp_path / "c.csv"
    write_frequency_data_csv(path, data, comment="what it is\nhow to use it")
    lines = path.read_text().splitlines()
    assert lines[:2] == ["# what it is", "# how to use it"]
    assert_allclose(read_frequency_data(path).siso, data.siso, rtol=0, atol=0)
    write_frequency_data_csv(path, data, comment=["one", "two"])
    assert path.read_text().splitlines()[:2] == ["# one", "# two"]
    with pytest.raises(TypeError, match="comment"):
        write_frequency_data_csv(path, data, comment=[1, 2])


# ---------------------------------------------------------------- sample files
EXAMPLES = {
    "dc-motor": examples.dc_motor,
    "flexible-transmission": examples.flexible_transmission,
    "quadruple-tank": examples.quadruple_tank,
}


def test_sample_files_are_the_examples_data(tmp_path):
    """The shipped files are what the examples give (17 digits) and the comment lines
    are those the package writes (hlddc_opt.samples._write_all)."""
    fresh = {p.name: p for p in hlddc_opt.samples._write_all(tmp_path)}
    for name, make in EXAMPLES.items():
        path = hlddc_opt.samples.path(name)
        data = read_frequency_data(path)
        sample = hlddc_opt.samples.SAMPLES[name]
        ref = make().measured_data(sample.points)
        assert data.nfreq == sample.points == (1000 if name == "quadruple-tank" else 2000)
        assert data.shape == ref.shape == ((2, 2) if name == "quadruple-tank" else (1, 1))
        assert_allclose(data.omega, ref.omega, rtol=1e-13, atol=0)
        assert_allclose(data.response, ref.response, rtol=1e-13, atol=0)
        comments = [x for x in path.read_text().splitlines() if x.startswith("#")]
        assert comments == [x for x in fresh[path.name].read_text().splitlines() if x[0] == "#"]
        assert f"--sampling-time {sample.sampling_time:g} --order {sample.order}" in comments[4]
        assert data.omega[-1] > 10 * np.pi / sample.sampling_time  # measured past Nyquist


def test_sample_references_are_the_examples_references():
    from hlddc_opt.specs import parse_reference

    for name, make in EXAMPLES.items():
        ex, sample = make(), hlddc_opt.samples.SAMPLES[name]
        ref = parse_reference(sample.reference, size=ex.reference.noutputs)
        z = 1j * np.logspace(-2, 3, 50)
        assert_allclose(ref(z, squeeze=False), ex.reference(z, squeeze=False), rtol=1e-12)
        assert sample.sampling_time == ex.sampling_time


def test_sample_paths_names_and_errors():
    assert hlddc_opt.samples.names() == ["dc-motor", "flexible-transmission", "quadruple-tank"]
    p = hlddc_opt.samples.path("dc-motor")
    assert p.is_file()
    assert p == hlddc_opt.samples.path("dc_motor.csv") == hlddc_opt.samples.path("DC_Motor")
    assert hlddc_opt.samples.resolve("sample:flexible-transmission").endswith(
        "flexible_transmission.csv"
    )
    assert hlddc_opt.samples.resolve("my.csv") == "my.csv"
    with pytest.raises(ValueError, match="must be one of"):
        hlddc_opt.samples.path("teapot")
    with pytest.raises(TypeError, match="name"):
        hlddc_opt.samples.path(3)
    with pytest.raises(ValueError, match="known: sample:dc-motor, sample:flexible-transmission"):
        hlddc_opt.samples.resolve("sample:teapot")
    listing = hlddc_opt.samples.listing()
    assert str(p) in listing
    assert listing.count("hlddc design --data sample:") == 3
    assert "--order 6 --method loewner" in listing


def test_sample_files_are_package_data():
    """pyproject.toml ships them (a wheel built from it holds them; see the report)."""
    root = Path(__file__).resolve().parents[1]
    conf = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))
    globs = conf["tool"]["setuptools"]["package-data"]["hlddc_opt.samples"]
    shipped = {p.name for g in globs for p in (root / "hlddc_opt" / "samples").glob(g)}
    assert shipped == {s.filename for s in hlddc_opt.samples.SAMPLES.values()}


# --------------------------------------------------------- MIMO: long-form CSV, NPZ
# a 2 x 2 plant with distinct entries (the quadruple tank's structure, made up numbers)
MIMO_PLANT = ct.tf(
    [[[2.0], [1.5]], [[-1.0, 1.4], [3.0]]],
    [[[10.0, 1.0], [20.0, 12.0, 1.0]], [[30.0, 1.0], [5.0, 1.0]]],
)


@pytest.fixture(scope="module")
def mimo():
    return FrequencyData.from_model(MIMO_PLANT, np.logspace(-3, 1, 40))


@pytest.mark.parametrize("units", ["rad/s", "hz"])
@pytest.mark.parametrize(("form", "rtol"), [("re_im", TOL_EXACT), ("mag_phase", TOL_POLAR)])
def test_mimo_csv_round_trip(tmp_path, mimo, form, rtol, units):
    path = tmp_path / "tank.csv"
    write_frequency_data_csv(path, mimo, form=form, units=units)
    lines = path.read_text().splitlines()
    fname = "freq_hz" if units == "hz" else "omega"
    cols = "re,im" if form == "re_im" else "mag,phase_deg"
    assert lines[1] == f"{fname},output,input,{cols}"
    assert len(lines) == 2 + 4 * mimo.nfreq  # one row per frequency, output and input
    assert [x.split(",")[1:3] for x in lines[2:6]] == [
        ["1", "1"],
        ["1", "2"],
        ["2", "1"],
        ["2", "2"],
    ]
    back = read_frequency_data(path)
    assert back.shape == (2, 2)
    assert_allclose(back.omega, mimo.omega, rtol=1e-15 if units == "hz" else 0)
    assert_allclose(back.response, mimo.response, rtol=rtol, atol=0)


def test_mimo_npz_round_trip(tmp_path, mimo):
    path = tmp_path / "tank.npz"
    write_frequency_data_npz(path, mimo)
    with np.load(path) as z:
        assert z["response"].shape == (2, 2, mimo.nfreq)
    back = read_frequency_data(path)
    assert_allclose(back.response, mimo.response, rtol=0, atol=0)
    # a (p, m, N) array written by hand, in Hz
    np.savez(tmp_path / "hz.npz", freq_hz=mimo.omega / (2 * np.pi), response=mimo.response)
    assert_allclose(read_frequency_data(tmp_path / "hz.npz").omega, mimo.omega, rtol=1e-15)


def _long_rows(data, base=1, order=None):
    """`omega,output,input,re,im` rows of `data` (indices from `base`), in `order`."""
    rows = [
        f"{float(w)!r},{i + base},{j + base},{h.real!r},{h.imag!r}"
        for n, w in enumerate(data.omega)
        for i in range(data.shape[0])
        for j in range(data.shape[1])
        for h in [complex(data.response[i, j, n])]
    ]
    return rows if order is None else [rows[k] for k in order]


def test_long_form_any_row_order_and_base(tmp_path, mimo):
    rng = np.random.default_rng(3)
    order = rng.permutation(4 * mimo.nfreq)
    path = _lines(
        tmp_path / "shuffled.csv", "omega,output,input,re,im", *_long_rows(mimo, 1, order)
    )
    assert_allclose(read_frequency_data(path).response, mimo.response, rtol=0)
    # numbered from 0, blank-separated, extra column ignored
    rows = [r.replace(",", " ") + " x" for r in _long_rows(mimo, 0)]
    path = _lines(tmp_path / "zero.csv", "omega output input re im note", *rows)
    assert_allclose(read_frequency_data(path).response, mimo.response, rtol=0)


def test_long_form_polar_and_non_square(tmp_path, mimo):
    col = mimo.select(np.arange(mimo.nfreq)).response[:, :1]  # 2 x 1
    d = FrequencyData(mimo.omega, col)
    path = tmp_path / "col.csv"
    write_frequency_data_csv(path, d, form="mag_phase", units="hz")
    back = read_frequency_data(path)
    assert back.shape == (2, 1)
    assert_allclose(back.response, col, rtol=TOL_POLAR)
    # a SISO file in long form is SISO data
    siso = FrequencyData(mimo.omega, mimo.response[1, 1])
    path = _lines(tmp_path / "one.csv", "omega,output,input,re,im", *_long_rows(siso))
    assert read_frequency_data(path).issiso


LONG_HEAD = "omega,output,input,re,im"
LONG_BAD = {
    # name: (rows, expected message)
    "missing pair": (
        ["1,1,1,1,0", "1,1,2,1,0", "1,2,1,1,0", "1,2,2,1,0", "2,1,1,1,0", "2,2,2,1,0"],
        r"incomplete \(output, input\) grid: output 1, input 2 is missing at omega = 2.0 "
        r"\(line 6\); 2 row\(s\) missing in all: each frequency needs all 2x2 pairs",
    ),
    "repeated pair": (
        ["1,1,1,1,0", "1,1,2,1,0", "1,1,1,1,0"],
        r"line 4: output 1, input 1 at omega = 1.0 repeats line 2",
    ),
    "frequency written differently": (
        ["1,1,1,1,0", "1,2,1,1,0", "1.0000000001,1,2,1,0", "1,2,2,1,0"],
        r"output 1, input 2 is missing at omega = 1.0 \(line 2\); 4 row\(s\) missing",
    ),
    "non-integer index": (["1,1,1.5,1,0"], r"line 2: `output`, `input` must number .* 1, 1.5"),
    "negative index": (["1,-1,1,1,0"], r"line 2: .* from 1 \(or 0\), got -1, 1"),
    "numbered from 2": (["1,2,2,1,0", "1,3,3,1,0"], r"line 2: .* from 1 \(or 0\), got 2, 2"),
    "index not a number": (["1,one,1,1,0"], r"line 2: non-numeric value 'one' in column 'output'"),
    "non-positive frequency": (
        ["0,1,1,1,0", "1,1,1,1,0"],
        r"must be > 0 .*\(line 2, column 'omega'\)",
    ),
}


@pytest.mark.parametrize("case", sorted(LONG_BAD))
def test_long_form_errors_name_what_is_wrong(tmp_path, case):
    rows, match = LONG_BAD[case]
    path = _lines(tmp_path / "bad.csv", LONG_HEAD, *rows)
    with pytest.raises(DataFileError, match=match) as info:
        read_frequency_data(path)
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_long_form_needs_both_index_columns(tmp_path):
    path = _lines(tmp_path / "half.csv", "omega,output,re,im", "1,1,1,0")
    with pytest.raises(
        DataFileError, match=r"column `output` alone; .* both `output` and `input`"
    ):
        read_frequency_data(path)
