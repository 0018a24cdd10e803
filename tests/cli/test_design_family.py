"""``hlddc design`` with several data files, bounds and margins (issue 20, items 4-5), and
the command line of issue 19, item 7 (``--unstable-poles``, ``--std``, ``--out`` and
``--force``, readable numbers, ``--reference auto --bandwidth``, the undecided verdict).

Every loop verdict and bound is judged against an independent exact computation from the
plant models: python-control's ZOH discretisation, the closed-loop poles, ``S`` on a dense
grid of the unit circle.
"""

import contextlib
import io
import json
import re
from pathlib import Path

import control as ct
import numpy as np
import pytest

import hlddc_opt as ho
from hlddc_opt import cli
from hlddc_opt.export import from_json
from hlddc_opt.io import write_frequency_data_csv

T = 0.9
REF = "second-order wn=1 zeta=1"
LOADS = (1.0, 0.7)
W1 = 0.8  # |W1 S| <= 1: the peak sensitivity below 1/0.8 (the nominal design has 1.32)


def _spec(values):
    return "[" + ", ".join(f"{float(v):.17g}" for v in values) + "]"


@pytest.fixture(scope="module")
def family(tmp_path_factory, dc):
    """Two loads of the DC motor: models, their specs, data files."""
    d = tmp_path_factory.mktemp("family")
    num, den = dc.plant.num[0][0], dc.plant.den[0][0]
    out = []
    for s in LOADS:
        den_s = [den[0] / s, den[1] / np.sqrt(s), den[2]]
        plant = ct.tf(num, den_s)
        path = d / f"load{s:g}.csv"
        write_frequency_data_csv(
            path, ho.FrequencyData.from_model(plant, dc.measured_data(400).omega)
        )
        out.append((plant, f"{_spec(num)}/{_spec(den_s)}", str(path)))
    return out


def _main(capsys, *args):
    rc = cli.main([str(a) for a in args])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def _exact(plant, controller, t=T, n=20000):
    """Spectral radius of the exact discrete loop and S on a dense grid up to Nyquist."""
    pd = ct.c2d(ct.ss(plant), t, "zoh")
    rho = float(np.max(np.abs(ct.poles(ct.feedback(pd * ct.ss(controller), 1)))))
    w = np.linspace(1e-3, np.pi / t * (1 - 1e-9), n)
    z = np.exp(1j * w * t)
    loop = np.asarray(pd(z)).ravel() * np.asarray(controller(z)).ravel()
    return rho, 1.0 / (1.0 + loop)


@pytest.fixture(scope="module")
def designed(family, tmp_path_factory):
    out = tmp_path_factory.mktemp("rep")
    args = ["design", "--reference", REF, "-T", T, "--order", 2, "--modulus-margin", 0.5,
            "--sensitivity-weight", W1, "--out", out, "--export", "json"]  # fmt: skip
    for _, spec, path in family:
        args += ["--data", path, "--plant-model", spec]
    buf = io.StringIO()  # capsys is function-scoped: the module's run is captured here
    with contextlib.redirect_stdout(buf):
        rc = cli.main([str(a) for a in args])
    return rc, buf.getvalue(), out


@pytest.mark.slow
def test_one_controller_for_every_data_file(family, designed):
    rc, text, out = designed
    assert rc == 0
    assert "one controller for the 2 plants" in text
    assert "plant 1: load1.csv" in text
    assert "plant 2: load0.7.csv" in text
    assert "hard bounds on every plant: modulus margin 0.5, |W1 S| <= 1" in text
    K = from_json(out / "controller.json")
    doc = json.loads((out / "report.json").read_text())
    assert len(doc["plants"]) == 2
    for (plant, _, _), entry in zip(family, doc["plants"], strict=True):
        rho, sens = _exact(plant, K)
        assert rho < 1  # the exact loop is stable: independent verdict
        design = entry["designs"][-1]
        assert design["metrics"]["stable"] is True
        assert design["loop_check"]["stable"] is True
        mm = entry["margins"]["modulus_margin"]
        assert mm >= 0.5 * 0.99  # the hard margin asked for
        # the report's margin against the dense exact grid: 1/max|S|
        assert abs(mm - 1.0 / np.max(np.abs(sens))) < 2e-3 * mm
        # the bound: met on the dense exact grid within 1 %, and its peak as reported
        assert np.max(W1 * np.abs(sens)) <= 1.01
        peak = entry["bounds"]["S"]["peak"]
        assert abs(peak - np.max(W1 * np.abs(sens))) < 2e-3
        assert entry["tracking_ise"] == pytest.approx(design["metrics"]["ise"], rel=5e-3)
    # the margins table printed: one row per plant with its modulus margin
    rows = [ln for ln in text.splitlines() if ln.startswith(("load1.csv", "load0.7.csv"))]
    assert len(rows) == 2
    for row, entry in zip(rows, doc["plants"], strict=True):
        assert f"{entry['margins']['modulus_margin']:.3g} @" in row
        assert f"{entry['bounds']['S']['peak']:.3f} @" in row


@pytest.mark.slow
def test_the_report_per_plant(designed):
    _, _, out = designed
    md = (out / "report.md").read_text()
    assert "### Plant 1: load1.csv" in md
    assert "### Plant 2: load0.7.csv" in md
    assert "## Margins of `exact-convex` on each plant" in md
    assert "max abs W1·S" in md
    for name in ("margins.png", "step_response_1.png", "step_response_2.png"):
        assert (out / name).stat().st_size > 0, name
        assert f"]({name})" in md
    doc = json.loads((out / "report.json").read_text())
    assert doc["inputs"]["data_file"] == [str(Path(p)) for p in doc["inputs"]["data_file"]]
    assert len(doc["inputs"]["data"]) == 2
    assert doc["inputs"]["sensitivity_weight"] == str(W1)
    assert doc["inputs"]["modulus_margin"] == 0.5


def test_a_bound_no_controller_meets_names_it(family, capsys):
    """|W2 K S| <= 1 with W2 = 0.12: K S -> 1/P(0) = 10 with the integrator; impossible."""
    args = ["design", "--reference", REF, "-T", T, "--order", 2, "--control-weight", 0.12]
    for _, _, path in family:
        args += ["--data", path]
    rc, _, err = _main(capsys, *args)
    assert rc == 2
    line = err.strip().splitlines()[-1]
    assert line.startswith("hlddc: error:")
    assert "|W2 K S| <= 1" in line
    assert "control_weight" in line


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        (["--plant-model", "[1]/[1, 1]"], "--plant-model is given 1 times for 2 --data"),
        (["--unstable-poles", 0, "--unstable-poles", 0, "--unstable-poles", 0],
         "--unstable-poles is given 3 times for 2 --data"),
        (["--grid-points", 30], "--grid-points applies to one --data"),
        (["--bandwidth", 2], "--bandwidth and --damping apply to --reference auto"),
        (["--method", "loewner", "--modulus-margin", 0.5], "--modulus-margin: refinement"),
    ],
)  # fmt: skip
def test_inconsistent_options_are_one_line_errors(family, capsys, extra, expected):
    args = ["design", "--reference", REF, "-T", T, "--order", 2, *extra]
    for _, _, path in family:
        args += ["--data", path]
    rc, _, err = _main(capsys, *args)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1
    assert expected in err


# ------------------------------------------------------------- issue 19, item 7
@pytest.mark.slow
def test_out_refuses_an_earlier_output_unless_force(family, tmp_path, capsys):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "controller.c").write_text("/* an earlier design, another T */\n")
    (out / "notes.txt").write_text("mine")
    args = ["design", "--data", family[0][2], "--reference", REF, "-T", T, "--order", 2,
            "--method", "loewner", "--out", out]  # fmt: skip
    rc, text, err = _main(capsys, *args)
    assert rc == 2
    assert "holds an earlier output (controller.c)" in err
    assert "--force" in err
    assert text == ""  # refused before any work
    rc, text, err = _main(capsys, *args, "--force")
    assert rc == 0, err
    assert "--force: removed the earlier output" in text
    assert not (out / "controller.c").exists()  # the stale file of the earlier design
    assert (out / "notes.txt").read_text() == "mine"  # not ours: kept
    assert (out / "report.json").exists()


def test_estimate_out_refuses_an_existing_file(tmp_path, capsys):
    out = tmp_path / "data.csv"
    out.write_text("omega,re,im\n1,1,0\n")
    args = ["estimate", "--time-series", "sample:dc-motor-experiment", "--periods", 4,
            "--out", out]  # fmt: skip
    rc, _, err = _main(capsys, *args)
    assert rc == 2
    assert "exists: give another file, or --force" in err
    assert out.read_text() == "omega,re,im\n1,1,0\n"
    rc, _, err = _main(capsys, *args, "--force")
    assert rc == 0, err
    assert ho.io.read_frequency_data(out).std is not None  # the estimate, written over it


@pytest.mark.slow
def test_std_read_or_given_is_said_and_recorded(dc, tmp_path, capsys):
    d = dc.measured_data(300)
    with_std = tmp_path / "std.csv"
    write_frequency_data_csv(with_std, ho.FrequencyData(d.omega, d.response, std=0.01))
    plain = tmp_path / "plain.csv"
    write_frequency_data_csv(plain, d)
    common = ["--reference", REF, "-T", T, "--order", 2, "--method", "loewner"]
    rc, text, err = _main(capsys, "design", "--data", with_std, *common, "--out", tmp_path / "a")
    assert rc == 0, err
    assert "std column read (relative std median 0.01, max 0.01)" in text
    doc = json.loads((tmp_path / "a" / "report.json").read_text())
    assert doc["inputs"]["std"] == "file"
    assert doc["inputs"]["data"]["std"] == {"median": 0.01, "max": 0.01}
    rc, text, err = _main(capsys, "design", "--data", plain, *common, "--std", 0.03,
                          "--out", tmp_path / "b")  # fmt: skip
    assert rc == 0, err
    assert "std from --std 0.03" in text
    doc = json.loads((tmp_path / "b" / "report.json").read_text())
    assert doc["inputs"]["data"]["std"]["median"] == pytest.approx(0.03)


@pytest.mark.slow
def test_unstable_plant_with_the_admissible_reference(tmp_path, capsys):
    """1/((s − 1)(s + 2)) at T = 0.1, declared, with ``--reference auto``: designed and
    stable on the exact loop, with M_d(e^{T}) = 1 (the sampled condition)."""
    P = ct.tf([1.0], [1.0, 1.0, -2.0])
    path = tmp_path / "unstable.csv"
    write_frequency_data_csv(path, ho.FrequencyData.from_model(P, np.logspace(-2, 4, 1500)))
    common = ["design", "--data", path, "-T", 0.1, "--order", 3, "--plant-model",
              "[1]/[1, 1, -2]", "--out", tmp_path / "r", "--export", "json"]  # fmt: skip
    rc, _, err = _main(capsys, *common, "--reference", "auto")
    assert rc == 2
    assert "--reference auto needs --bandwidth" in err
    rc, text, err = _main(capsys, *common, "--reference", "auto", "--bandwidth", 4,
                          "--unstable-poles", 1)  # fmt: skip
    assert rc == 0, err
    assert "1 unstable pole(s) declared" in text
    assert "reference: auto, admissible for" in text
    doc = json.loads((tmp_path / "r" / "report.json").read_text())
    assert doc["inputs"]["unstable_poles"] == [1]
    assert doc["inputs"]["data"]["unstable_poles"] == 1
    ref = doc["inputs"]["reference"]
    M = ct.tf(ref["num"], ref["den"])
    md = ct.c2d(M, 0.1, "zoh")  # independent: python-control's ZOH of the reference
    assert abs(complex(md(np.exp(0.1))) - 1.0) < 1e-8
    K = from_json(tmp_path / "r" / "controller.json")
    rho, _ = _exact(P, K, t=0.1)
    assert rho < 1  # independent: python-control's ZOH and feedback
    design = doc["designs"][-1]
    assert design["loop_check"]["stable"] is True  # the declared pole counted
    assert design["metrics"]["stable"] is True


@pytest.mark.slow
def test_numbers_are_readable(family, capsys):
    """A diverging loop (the model's gain 50 times the data's): no 20-digit integers."""
    plant, _, path = family[0]
    hot = f"{_spec(50 * plant.num[0][0])}/{_spec(plant.den[0][0])}"
    rc, text, err = _main(capsys, "design", "--data", path, "--reference", REF, "-T", T,
                          "--order", 2, "--method", "loewner", "--plant-model", hot)  # fmt: skip
    assert rc == 0, err
    row = next(ln for ln in text.splitlines() if ln.startswith("exact-loewner "))
    assert "False" in row
    assert re.search(r"\d{12,}", text) is None, row
    assert re.search(r"\de\+\d\d", row)  # the huge values in scientific notation


def test_an_undecided_loop_is_not_called_stable_or_unstable(dc):
    """Data stopping far below Nyquist: the check cannot decide; the tables say so."""
    from hlddc_opt.analysis import Candidate, assess
    from hlddc_opt.report import comparison_table, markdown_table

    d = dc.measured_data(300).band(high=0.35)
    [a] = assess([Candidate("note", dc.hlddc_note)], sampling_time=T,
                  reference=dc.reference, data=d)  # fmt: skip
    assert a.loop.stable is None
    text = comparison_table([a])
    row = next(ln for ln in text.splitlines() if ln.startswith("note "))
    assert row.split()[-1] == "undecided~"
    assert "undecided (approximate)" in markdown_table([a])[-1]


def test_readable_helper():
    from hlddc_opt._format import readable

    assert readable(1.25, ".3f") == "1.250"
    assert readable(-2.5e30, "9.3f") == "-2.50e+30"
    assert readable(999999.0, ".1f") == "999999.0"
    assert readable(float("nan"), ".3f") == "nan"


@pytest.mark.slow
def test_sweep_over_several_data_files(family, tmp_path, capsys):
    args = ["sweep", "--reference", REF, "--order", 2, "--periods", "0.5,0.9", "--methods",
            "tustin,exact-loewner", "--out", tmp_path]  # fmt: skip
    for _plant, spec, path in family:
        args += ["--data", path, "--plant-model", spec]
    rc, text, err = _main(capsys, *args)
    assert rc == 0, err
    assert "the worst case over the 2 plants" in text
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert doc["options"]["plants"] == 2
    for row in doc["rows"]:
        assert len(row["plants"]) == 2
        assert row["ise"] == max(p["ise"] for p in row["plants"])
        assert row["stable"] is all(p["stable"] for p in row["plants"])


def test_the_admissible_reference_must_suit_every_plant(tmp_path, capsys):
    """Made for a stable first plant, it cannot serve an unstable second one: named."""
    w = np.logspace(-2, 4, 800)
    paths = []
    for name, den in (("stable", [1.0, 3.0, 2.0]), ("unstable", [1.0, 1.0, -2.0])):
        paths.append(tmp_path / f"{name}.csv")
        write_frequency_data_csv(paths[-1], ho.FrequencyData.from_model(ct.tf([1.0], den), w))
    rc, text, err = _main(capsys, "design", "--data", paths[0], "--data", paths[1],
                          "--unstable-poles", 0, "--unstable-poles", 1, "--reference", "auto",
                          "--bandwidth", 4, "-T", 0.1, "--order", 3)  # fmt: skip
    assert rc == 2
    assert text == ""
    assert "made for" in err
    assert "does not suit" in err
    assert "unstable.csv" in err
