"""``hlddc estimate`` (time series to frequency data with a std) and ``hlddc design`` on MAT."""

import re

import numpy as np
import pytest
import scipy.io
from numpy.testing import assert_allclose

import hlddc_opt as ho
from hlddc_opt import cli
from hlddc_opt.io import read_frequency_data

TS = 0.01


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """The DC motor under a multisine, 1 % output noise: t,u,y and a MAT twin."""
    root = tmp_path_factory.mktemp("exp")
    plant = ho.examples.dc_motor().plant
    exc = ho.multisine(TS, (0.5, 50.0), lines=30, periods=4, seed=0)
    y = ho.simulate_zoh(plant, exc.signal, TS)
    y = y + 0.01 * np.sqrt(np.mean(y**2)) * np.random.default_rng(1).standard_normal(y.size)
    csv = root / "exp.csv"
    np.savetxt(csv, np.c_[exc.time, exc.signal, y], delimiter=",", header="t,u,y", comments="")
    mat = root / "exp.mat"
    scipy.io.savemat(mat, {"u": exc.signal, "y": y})
    return {"csv": csv, "mat": mat, "u": exc.signal, "y": y, "plant": plant, "root": root}


def run(capsys, *args):
    code = cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_estimate_periodic_csv(capsys, record, tmp_path):
    out = tmp_path / "data.csv"
    code, text, err = run(capsys, "estimate", "--time-series", record["csv"], "--periods", 4,
                          "--out", out)  # fmt: skip
    assert code == 0, err
    assert "periodic (averaged over periods)" in text
    assert "written to" in text
    lines = out.read_text().splitlines()
    assert "omega,re,im,std" in lines
    data = read_frequency_data(out)
    # the same as the API on the same samples (Ts from the time column)
    ref = ho.estimate_frequency_data(record["u"], record["y"], TS, periods=4)
    assert_allclose(data.omega, ref.omega, rtol=1e-12)
    assert_allclose(data.siso, ref.siso, rtol=1e-12)
    assert_allclose(data.std, ref.std, rtol=1e-12)
    true = record["plant"](1j * data.omega)
    assert np.median(np.abs(data.siso - true) / np.abs(true) / data.std) < 2


def test_estimate_welch_mat_and_npz(capsys, record, tmp_path):
    out = tmp_path / "data.npz"
    code, text, err = run(capsys, "estimate", "--time-series", record["mat"],
                          "--sampling-time", TS, "--out", out)  # fmt: skip
    assert code == 0, err
    assert "Welch H1" in text
    data = read_frequency_data(out)
    assert data.std is not None
    assert data.nfreq > 10


@pytest.mark.slow
def test_estimate_closed_loop_column(capsys, tmp_path):
    """r injected as the reference of a PI loop around 1/((s − 1)(s + 2))."""
    import control as ct

    s = ct.tf("s")
    plant = 1 / ((s - 1) * (s + 2))
    pi = ct.ss(ct.c2d(ct.tf([5.0, 1.0], [1.0, 0.0]), TS, "tustin"))
    pd = ho.discretize(plant, TS)
    exc = ho.multisine(TS, (0.1, 50.0), lines=25, periods=5, seed=2)
    r = exc.signal
    u = ho.simulate_zoh(ct.feedback(pi, pd), r, TS)
    y = ho.simulate_zoh(ct.feedback(pi * pd, 1), r, TS)
    path = tmp_path / "loop.csv"
    np.savetxt(path, np.c_[u, y, r], delimiter=",", header="u,y,ref", comments="")
    out = tmp_path / "p.csv"
    code, text, err = run(capsys, "estimate", "--time-series", path, "--sampling-time", TS,
                          "--periods", 5, "--transient", 2, "--excitation-column", "ref",
                          "--feedthrough", 0, "--out", out)  # fmt: skip
    assert code == 0, err
    assert "closed loop" in text
    data = read_frequency_data(out)
    true = plant(1j * data.omega)
    assert np.max(np.abs(data.siso - true) / np.abs(true)) < 0.02  # the hold correction


@pytest.mark.slow
def test_estimate_mimo_from_several_files(capsys, tmp_path):
    tank = ho.examples.quadruple_tank().plant
    exc = ho.multisine(1.0, (0.003, 2.0), lines=20, periods=4, inputs=2, seed=3,
                       period_samples=3000)  # fmt: skip
    y = ho.simulate_zoh(tank, exc.signal, 1.0)
    files = []
    for e in range(2):
        path = tmp_path / f"exp{e}.csv"
        np.savetxt(path, np.c_[exc.signal[e], y[e]], delimiter=",", header="u1,u2,y1,y2",
                   comments="")  # fmt: skip
        files += ["--time-series", path]
    out = tmp_path / "tank.csv"
    code, text, err = run(capsys, "estimate", *files, "--sampling-time", 1.0, "--periods", 4,
                          "--transient", 2, "--input-column", "u1,u2", "--output-column",
                          "y1,y2", "--out", out)  # fmt: skip
    assert code == 0, err
    assert "2 experiment(s)" in text
    assert "2x2 plant" in text
    data = read_frequency_data(out)
    assert data.shape == (2, 2)
    exact = ho.FrequencyData.from_model(tank, data.omega).response
    rel = np.abs(data.response - exact) / np.abs(exact)
    # noise-free: what is left is the hold correction's alias error, ≈ 3.3 (ωTs/2π)² for
    # the tank's first-order entries at Ts = 1 s: below 1e-2 under 0.3 rad/s
    assert np.max(rel[:, :, data.omega < 0.3]) < 1e-2


def test_estimate_the_sample_experiment(capsys, tmp_path):
    out = tmp_path / "dc.csv"
    code, _, err = run(capsys, "estimate", "--time-series", "sample:dc-motor-experiment",
                          "--periods", 5, "--out", out)  # fmt: skip
    assert code == 0, err
    data = read_frequency_data(out)
    plant = ho.examples.dc_motor().plant
    true = plant(1j * data.omega)
    err_rel = np.abs(data.siso - true) / np.abs(true)
    assert 0.5 < np.median(err_rel / data.std) < 2
    assert data.omega[-1] > 3 * np.pi / 0.9  # enough for the tracking objective


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--input-column", "x"], "--input-column: .*no column 'x'; the columns are t, u, y"),
        (["--output-column", "q"], "--output-column: .*no column 'q'"),
        (["--excitation-column", "r", "--periods", "4"], "--excitation-column"),
        (["--sampling-time", "0.02"], "steps by"),
        (["--transient", "2"], "--transient applies to periodic data"),
        (["--periods", "4", "--nperseg", "64"], "--nperseg applies to Welch"),
        (["--periods", "7"], "`periods` = 7 does not divide"),
        (["--feedthrough", "x"], "feedthrough"),
        (["--periods", "1"], "must be >= 2"),
    ],
)
def test_estimate_errors_are_one_line(capsys, record, tmp_path, args, match):
    code, _, err = run(capsys, "estimate", "--time-series", record["csv"], "--out",
                       tmp_path / "o.csv", *args)  # fmt: skip
    assert code == 2
    assert err.startswith("hlddc: error:")
    assert len(err.strip().splitlines()) == 1
    assert re.search(match, err), err


def test_estimate_needs_a_sampling_time(capsys, record, tmp_path):
    code, _, err = run(capsys, "estimate", "--time-series", record["mat"], "--out",
                       tmp_path / "o.csv")  # fmt: skip
    assert code == 2
    assert "--sampling-time is needed" in err
    code, _, err = run(capsys, "estimate", "--time-series", record["csv"], "--out", tmp_path)
    assert code == 2
    assert "is a directory" in err


@pytest.mark.slow
def test_design_from_a_mat_file(capsys, tmp_path):
    ex = ho.examples.dc_motor()
    data = ex.measured_data(400)
    path = tmp_path / "exp.mat"
    scipy.io.savemat(path, {"w": data.omega, "H": data.siso})
    code, text, err = run(capsys, "design", "--data", path, "--reference",
                          "second-order wn=1 zeta=1", "--sampling-time", 0.9, "--order", 2,
                          "--plant-model", "[0.01]/[0.005, 0.06, 0.1001]")  # fmt: skip
    assert code == 0, err
    assert "400 points" in text
    k = ho.design(data, ex.reference, ex.sampling_time, order=2).controller
    ev = ho.evaluate(ex.plant, ex.reference, k)
    assert f"{ev.ise:.3e}" in text  # the same design, its ISE in the table
