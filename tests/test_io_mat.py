"""MAT-files (frequency data as MATLAB keeps them), the std column, and time series."""

import numpy as np
import pytest
import scipy.io
from numpy.testing import assert_allclose

import hlddc_opt as ho
from hlddc_opt.exceptions import DataFileError
from hlddc_opt.io import (
    read_frequency_data,
    read_time_series,
    write_frequency_data_csv,
    write_frequency_data_npz,
)

W = np.logspace(-1, 2, 40)


@pytest.fixture(scope="module")
def siso():
    return ho.FrequencyData.from_model(ho.examples.dc_motor().plant, W)


@pytest.fixture(scope="module")
def tank():
    return ho.FrequencyData.from_model(ho.examples.quadruple_tank().plant, W)


def _save(tmp_path, name, variables, **kw):
    path = tmp_path / name
    scipy.io.savemat(path, variables, **kw)
    return path


# ---------------------------------------------------------------- both layouts
@pytest.mark.parametrize("layout", ["row", "column", "1x1xN"])
def test_siso_mat(tmp_path, siso, layout):
    h = siso.siso
    shaped = {"row": h[None, :], "column": h[:, None], "1x1xN": h.reshape(1, 1, -1)}[layout]
    w = W[:, None] if layout == "column" else W
    data = read_frequency_data(_save(tmp_path, "p.mat", {"w": w, "H": shaped}))
    assert data.issiso
    assert data.std is None
    assert_allclose(data.omega, W, rtol=0)
    assert_allclose(data.siso, h, rtol=0)


def test_mimo_mat_is_matlabs_ny_nu_n_layout(tmp_path, tank):
    """ResponseData(i, j, k) is output i, input j, frequency k: (p, m, N) as it stands."""
    r = tank.response
    data = read_frequency_data(_save(tmp_path, "t.mat", {"omega": W, "ResponseData": r}))
    assert data.shape == (2, 2)
    assert_allclose(data.response, r, rtol=0)
    assert not np.allclose(r[0, 1], r[1, 0])  # the layout is not symmetric by luck
    # a 2 x 1 plant (one input): MATLAB keeps it 3-D
    one = read_frequency_data(_save(tmp_path, "c.mat", {"w": W, "H": r[:, :1]}))
    assert one.shape == (2, 1)


def test_frd_struct_and_units(tmp_path, tank):
    """An frd/idfrd exported as a struct of its fields (scipy cannot read the class)."""
    f_hz = W / (2 * np.pi)
    fields = {"Frequency": f_hz, "ResponseData": tank.response, "FrequencyUnit": "Hz"}
    data = read_frequency_data(_save(tmp_path, "s.mat", {"sys": fields}))
    assert_allclose(data.omega, W, rtol=1e-15)
    khz = {**fields, "Frequency": f_hz / 1e3, "FrequencyUnit": "kHz"}
    assert_allclose(read_frequency_data(_save(tmp_path, "k.mat", {"g": khz})).omega, W)
    rad = {
        "Frequency": W,
        "ResponseData": tank.response,
        "FrequencyUnit": "rad/TimeUnit",
        "TimeUnit": "seconds",
        "Ts": 0.0,
    }
    assert_allclose(read_frequency_data(_save(tmp_path, "r.mat", {"sys": rad})).omega, W)
    with pytest.raises(DataFileError, match="TimeUnit 'minutes'"):
        read_frequency_data(_save(tmp_path, "m.mat", {"sys": {**rad, "TimeUnit": "minutes"}}))
    with pytest.raises(DataFileError, match="discrete"):
        read_frequency_data(_save(tmp_path, "d.mat", {"sys": {**rad, "Ts": 0.1}}))


def test_hz_and_rad_s(tmp_path, siso):
    hz = _save(tmp_path, "hz.mat", {"f_hz": W / (2 * np.pi), "H": siso.siso})
    assert_allclose(read_frequency_data(hz).omega, W, rtol=1e-15)
    assert_allclose(read_frequency_data(hz, units="hz").omega, W, rtol=1e-15)
    with pytest.raises(DataFileError, match="units do not add up"):
        read_frequency_data(hz, units="rad/s")
    generic = _save(tmp_path, "g.mat", {"Frequency": W, "H": siso.siso})
    with pytest.raises(DataFileError, match="not stated"):
        read_frequency_data(generic)
    assert_allclose(read_frequency_data(generic, units="rad/s").omega, W)
    assert_allclose(read_frequency_data(generic, units="hz").omega, 2 * np.pi * W)
    both = _save(tmp_path, "b.mat", {"w": W, "H": siso.siso, "FrequencyUnit": "Hz"})
    with pytest.raises(DataFileError, match="units do not add up"):
        read_frequency_data(both)


def test_std_and_covariance(tmp_path, tank):
    std = np.linspace(0.01, 0.03, W.size)
    data = read_frequency_data(_save(tmp_path, "s.mat", {"w": W, "H": tank.response, "std": std}))
    assert_allclose(data.std, std, rtol=0)
    # MATLAB's CovarianceData: ny x nu x N x 2 x 2, the covariance of (re, im)
    sigma = 0.02 * np.abs(tank.response)  # per entry, split evenly over re and im
    cov = np.zeros((*tank.response.shape, 2, 2))
    cov[..., 0, 0] = cov[..., 1, 1] = sigma**2 / 2
    got = read_frequency_data(
        _save(tmp_path, "c.mat", {"w": W, "ResponseData": tank.response, "CovarianceData": cov})
    )
    assert_allclose(got.std, 0.02, rtol=1e-12)  # ‖σ‖_F / ‖H‖_F
    with pytest.raises(DataFileError, match="both `std` and `CovarianceData`"):
        read_frequency_data(
            _save(
                tmp_path, "x.mat", {"w": W, "H": tank.response, "std": std, "CovarianceData": cov}
            )
        )


def test_v73_is_refused_with_the_fix(tmp_path):
    """MATLAB's v7.3 header (116 bytes of text, subsystem offset, version 0x0200, 'IM'),
    then HDF5 from byte 512: what `save('exp.mat', ..., '-v7.3')` writes."""
    head = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Dec 14 10:00:00 2026 HDF5"
    raw = head.ljust(116, b" ") + bytes(8) + b"\x00\x02IM"
    path = tmp_path / "exp.mat"
    path.write_bytes(raw.ljust(512, b"\x00") + b"\x89HDF\r\n\x1a\n" + bytes(64))
    with pytest.raises(DataFileError, match=r"v7\.3 \(HDF5\).*'-v7'"):
        read_frequency_data(path)
    with pytest.raises(DataFileError, match=r"v7\.3"):
        read_time_series(path)


@pytest.mark.parametrize(
    ("variables", "match"),
    [
        ({"H": np.ones(3)}, r"no frequency variable among \['H'\]"),
        ({"w": W}, "no response variable"),
        ({"w": W, "H": np.ones(40), "response": np.ones(40)}, "several response variables"),
        ({"w": W, "omega": W, "H": np.ones(40)}, "several frequency variables"),
        ({"w": W, "H": np.ones(39)}, "shape"),
        ({"w": W, "H": np.ones((40, 2, 2))}, "permute it to ny x nu x N"),
        ({"w": W, "H": np.ones((2, 40))}, "ny x nu x 40"),
        ({"w": np.ones((2, 20)), "H": np.ones(40)}, "real vector"),
        ({"w": W, "W": W, "H": np.ones(40)}, "differ only by case"),
        ({"w": W[::-1], "H": np.ones(40)}, "increasing"),
        ({"w": W, "H": np.ones(40), "std": -np.ones(40)}, "std"),
        ({"Frequency": W, "H": np.ones(40), "FrequencyUnit": "rpm"}, "FrequencyUnit 'rpm'"),
    ],
)
def test_bad_mat(tmp_path, variables, match):
    with pytest.raises(DataFileError, match=match):
        read_frequency_data(_save(tmp_path, "bad.mat", variables))


def test_corrupt_mat(tmp_path):
    path = tmp_path / "broken.mat"
    path.write_bytes(b"MATLAB 5.0 MAT-file".ljust(116, b" ") + bytes(8) + b"\x01\x00IM" + b"xx")
    with pytest.raises(DataFileError, match="not a readable MAT-file"):
        read_frequency_data(path)


# -------------------------------------------------------------- the std column
def test_std_column_round_trip(tmp_path, siso, tank):
    std = np.linspace(0.01, 0.02, W.size)
    for name, data in (("s", siso), ("t", tank)):
        noisy = data.with_response(data.response, std=std)
        path = tmp_path / f"{name}.csv"
        write_frequency_data_csv(path, noisy)
        assert path.read_text().splitlines()[1].endswith(",std")
        back = read_frequency_data(path)
        assert_allclose(back.std, std, rtol=0)
        assert_allclose(back.response, data.response, rtol=0)
        npz = tmp_path / f"{name}.npz"
        write_frequency_data_npz(npz, noisy)
        assert_allclose(read_frequency_data(npz).std, std, rtol=0)


def test_long_form_std_must_be_one_per_frequency(tmp_path):
    path = tmp_path / "t.csv"
    rows = ["omega,output,input,re,im,std"]
    for i, w in enumerate((1.0, 2.0)):
        for o in (1, 2):
            for j in (1, 2):
                rows.append(f"{w},{o},{j},1,0,{0.01 if (i, o, j) != (1, 2, 2) else 0.02}")
    path.write_text("\n".join(rows) + "\n")
    with pytest.raises(DataFileError, match=r"line 9: column 'std'.*one value per frequency"):
        read_frequency_data(path)


# --------------------------------------------------------------- time series
def test_time_series_csv(tmp_path):
    path = tmp_path / "exp.csv"
    t = 0.001 * np.arange(50)
    np.savetxt(path, np.c_[t, np.sin(t), np.cos(t)], delimiter=",", header="t,u,y", comments="")
    ts = read_time_series(path)
    assert ts.sampling_time == pytest.approx(0.001, rel=1e-12)
    assert ts.samples == 50
    assert_allclose(ts.column("Y"), np.cos(t))  # names without case when unique
    with pytest.raises(KeyError, match="no column 'r'; the columns are t, u, y"):
        ts.column("r")
    bad = tmp_path / "jitter.csv"
    np.savetxt(bad, np.c_[t + 1e-5 * (np.arange(50) == 7), t], delimiter=",",
               header="time,u", comments="")  # fmt: skip
    with pytest.raises(DataFileError, match="not uniformly sampled"):
        read_time_series(bad)
    text = tmp_path / "text.csv"
    text.write_text("u,y\n1,2\n3,x\n")
    with pytest.raises(DataFileError, match="line 3: non-numeric value 'x' in column 'y'"):
        read_time_series(text)
    ragged = tmp_path / "ragged.csv"
    ragged.write_text("u,y\n1,2\n3\n")
    with pytest.raises(DataFileError, match="line 3 has 1 values"):
        read_time_series(ragged)
    dup = tmp_path / "dup.csv"
    dup.write_text("u,U\n1,2\n")
    with pytest.raises(DataFileError, match="repeats"):
        read_time_series(dup)


def test_time_series_mat(tmp_path):
    n = 200
    u2 = np.random.default_rng(0).standard_normal((n, 2))
    path = _save(tmp_path, "e.mat", {"u": u2, "y": np.arange(n), "Ts": 0.01, "note": "x"})
    ts = read_time_series(path)
    assert ts.sampling_time == 0.01
    assert ts.column("u").shape == (n, 2)
    assert ts.column("y").shape == (n,)
    assert "note" not in ts.columns
    row = _save(tmp_path, "r.mat", {"u": np.ones((1, n)), "t": 0.5 * np.arange(n)})
    assert read_time_series(row).column("u").shape == (n,)
    assert read_time_series(row).sampling_time == 0.5
    with pytest.raises(DataFileError, match="time along the rows"):
        read_time_series(_save(tmp_path, "w.mat", {"u": np.ones((2, n))}))
    with pytest.raises(DataFileError, match="different lengths"):
        read_time_series(_save(tmp_path, "l.mat", {"u": np.ones(n), "y": np.ones(n - 1)}))
    with pytest.raises(DataFileError, match="Ts"):
        read_time_series(_save(tmp_path, "t.mat", {"u": np.ones(n), "t": np.arange(n), "Ts": 2.0}))
    with pytest.raises(DataFileError, match="no such file"):
        read_time_series(tmp_path / "none.csv")


# -------------------------------------------------- a design from a MAT-file
def test_mat_round_trip_gives_the_same_design(tmp_path):
    ex = ho.examples.dc_motor()
    data = ex.measured_data(300)
    path = _save(tmp_path, "dc.mat", {"w": data.omega, "H": data.siso})
    back = read_frequency_data(path)
    a = ho.design(data, ex.reference, ex.sampling_time, order=2).controller
    b = ho.design(back, ex.reference, ex.sampling_time, order=2).controller
    assert_allclose(b.num[0][0], a.num[0][0], rtol=1e-10)
    assert_allclose(b.den[0][0], a.den[0][0], rtol=1e-10)
