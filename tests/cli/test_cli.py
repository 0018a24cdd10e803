"""The ``hlddc`` command line: demo, design, sweep, and one-line errors for bad input."""

import json
import os
import subprocess
import sys
from pathlib import Path

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho
from hlddc_opt import cli, synthesis
from hlddc_opt.cli import demo as demo_module
from hlddc_opt.export import from_json, read_sos_csv
from hlddc_opt.io import write_frequency_data_csv, write_frequency_data_npz
from hlddc_opt.studies.catalogue import EXAMPLE_ORDERS

REPO = Path(__file__).resolve().parents[2]
DEMO_LABELS = [
    "tustin (note)",
    "tustin",
    "hlddc (note)",
    "note-loewner",
    "exact-loewner",
    "note-convex",
    "exact-convex-relative",
    "note-nonlinear",
    "exact-nonlinear-relative",
    "exact-convex-mm",
    "default",
]
FIGURES = ("step_response", "frequency_response", "singular_values", "interpolation_error")


def strict_json(path):
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(Path(path).read_text(encoding="utf-8"), parse_constant=refuse)


def run_hlddc(*args, timeout=300):
    """`python -m hlddc_opt.cli ARGS` in a fresh process, as a user would run it."""
    env = {k: v for k, v in os.environ.items() if k != "HLDDC_TRACEBACK"}
    env["MPLBACKEND"] = "Agg"
    return subprocess.run(
        [sys.executable, "-m", "hlddc_opt.cli", *args],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=env,
        timeout=timeout,
        check=False,
    )


def _spec(values):
    return "[" + ", ".join(f"{float(v):.17g}" for v in values) + "]"


def _roots_spec(values):
    out = []
    for v in np.atleast_1d(values):
        v = complex(v)
        out.append(f"{v.real:.17g}" if v.imag == 0 else f"{v.real:.17g}{v.imag:+.17g}j")
    return "[" + ", ".join(out) + "]"


@pytest.fixture(scope="module")
def files(tmp_path_factory, dc, flex):
    """Data files and model specifications used by the tests."""
    d = tmp_path_factory.mktemp("cli")
    write_frequency_data_csv(d / "flex.csv", flex.measured_data(400), form="mag_phase")
    write_frequency_data_csv(d / "dc.csv", dc.measured_data(300))
    write_frequency_data_csv(d / "dc_hz.csv", dc.measured_data(300), units="hz")
    write_frequency_data_npz(d / "dc.npz", dc.measured_data(300))
    write_frequency_data_csv(d / "small.csv", ho.FrequencyData.from_model(dc.plant, dc.omega[:20]))
    (d / "nocol.csv").write_text("omega,re\n1,2\n2,3\n")
    (d / "text.csv").write_text("omega,re,im\n1,2,3\n2,two,3\n")
    (d / "both.csv").write_text("omega,freq_hz,re,im\n1,0.16,1,0\n")
    (d / "empty.csv").write_text("")
    (d / "negative.csv").write_text("omega,re,im\n-1,1,0\n2,1,0\n")
    np.savez(d / "evil.npz", omega=np.array([1.0]), response=np.array([object()], dtype=object))
    np.savez(d / "keys.npz", w=np.ones(3), h=np.ones(3))
    np.savez(d / "mimo.npz", omega=dc.omega, response=np.ones((2, 1, dc.omega.size)))
    (d / "a_file").write_text("not a directory")
    (d / "decimal.csv").write_text("omega;re;im\n0,5;1,2;-0,3\n1,5;0,8;-0,4\n")
    (d / "decimal2.csv").write_text("omega,re,im\n0,5,1,2,-0,3\n")
    write_frequency_data_csv(d / "tank.csv", ho.examples.quadruple_tank().measured_data(60))
    lines = (d / "tank.csv").read_text().splitlines()
    (d / "tank_gap.csv").write_text("\n".join(lines[:40] + lines[41:]) + "\n")
    p = flex.plant
    zpk_plant = (
        f"zpk zeros={_roots_spec(ct_zeros(p))} poles={_roots_spec(ct_poles(p))} "
        f"gain={p.num[0][0][0] / p.den[0][0][0]:.17g}"
    )
    return {
        "dir": d,
        "flex_ref": f"{_spec(flex.reference.num[0][0])}/{_spec(flex.reference.den[0][0])}",
        "flex_plant": zpk_plant,
        "dc_ref": "second-order wn=1 zeta=1",
        "tank_ref": "diag(second-order wn=0.1 zeta=1)",
        "dc_plant": "[0.01]/[0.005, 0.06, 0.1001]",
    }


def ct_zeros(sys):
    return np.roots(sys.num[0][0])


def ct_poles(sys):
    return np.roots(sys.den[0][0])


# ------------------------------------------------------------------------- demo
@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    proc = run_hlddc("demo", "dc-motor", "--out", str(out), "--export", "c,sos,json")
    return proc, out


@pytest.mark.slow
def test_demo_subprocess_prints_the_table(demo):
    proc, _ = demo
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("DC motor of the note")
    assert lines[1].split()[:4] == ["design", "stable", "rho", "ISE"]
    for label in DEMO_LABELS:
        assert any(x.startswith(label + " ") for x in lines), label


@pytest.mark.slow
def test_demo_report_files(demo):
    proc, out = demo
    assert proc.returncode == 0, proc.stderr
    for name in ("report.json", "report.md", *(f"{f}.png" for f in FIGURES)):
        path = out / name
        assert path.stat().st_size > 0, name
    assert (out / "step_response.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_demo_report_json_matches_the_table(demo, dc):
    proc, out = demo
    doc = strict_json(out / "report.json")
    by = {d["label"]: d for d in doc["designs"]}
    assert list(by) == DEMO_LABELS
    table = proc.stdout.splitlines()[3 : 3 + len(DEMO_LABELS)]
    width = proc.stdout.splitlines()[1].index("stable") - 1  # the design column
    rows = {x[:width].strip(): x[width:].split() for x in table}
    for label, entry in by.items():
        if not entry["available"]:  # a refinement not available in this installation
            assert entry["failure"].startswith("n/a")
            assert rows[label][0].startswith("n/a")
            continue
        m = entry["metrics"]
        stable, rho, ise = rows[label][:3]
        assert stable == str(m["stable"])
        assert rho == f"{m['spectral_radius']:.4f}"
        assert ise == f"{m['ise']:.3e}"
        assert len(entry["controller"]["num"]) == len(entry["controller"]["den"])
        assert entry["loop_check"]["stable"] is True
    # the note's printed controllers are recorded as printed
    np.testing.assert_allclose(by["tustin (note)"]["controller"]["num"], [2.751, 1.607, -0.09104])
    np.testing.assert_allclose(by["hlddc (note)"]["controller"]["den"], [1.0, -0.1295, -0.8705])
    # the aliasing-aware Loewner design is the best of the non-refined ones (DESIGN.md §4)
    assert by["exact-loewner"]["metrics"]["ise"] < 0.1 * by["tustin"]["metrics"]["ise"]
    assert doc["inputs"]["order"] == 2
    assert doc["inputs"]["sampling_time"] == dc.sampling_time


@pytest.mark.slow
def test_demo_exports_its_best_design(demo, dc):
    """``--export``: the stable design of lowest ISE, as C, SOS table and checked JSON."""
    proc, out = demo
    assert proc.returncode == 0, proc.stderr
    doc = strict_json(out / "report.json")
    stable = [d for d in doc["designs"] if d["available"] and d["kind"] == "design"
              and d["metrics"]["stable"]]  # fmt: skip
    best = min(stable, key=lambda d: d["metrics"]["ise"])
    assert f"controller {best['label']!r} (the lowest ISE" in proc.stdout
    K = from_json(out / "controller.json", form="tf")
    assert strict_json(out / "controller.json")["name"] == best["label"]
    assert_allclose(K.den[0][0], best["controller"]["den"], rtol=1e-9)
    assert_allclose(K.num[0][0], best["controller"]["num"], rtol=1e-9)
    z = np.exp(1j * np.linspace(0.05, np.pi, 50))
    assert_allclose(read_sos_csv(out / "controller_sos.csv")(z), K(z), rtol=1e-9)
    assert "hlddc_controller_step" in (out / "controller.c").read_text()
    assert ev_ise(dc, K) == pytest.approx(best["metrics"]["ise"], rel=1e-6)


def ev_ise(ex, K):
    return ho.evaluate(ex.plant, ex.reference, K).ise


def test_demo_designs_in_one_place(dc):
    measured = dc.measured_data(200)
    designs = demo_module.demo_designs(dc, 2, measured)
    assert [d.label for d in designs] == DEMO_LABELS
    assert all(callable(d.build) for d in designs)


@pytest.mark.parametrize("exc", [RuntimeError("solver died"), ValueError("infeasible")])
def test_demo_refinement_rows_are_guarded(monkeypatch, dc, exc):
    def fake_design(*args, method="loewner", **kwargs):
        raise exc

    monkeypatch.setattr(synthesis, "design", fake_design)  # what catalogue.build calls
    designs = {d.label: d for d in demo_module.demo_designs(dc, 2, dc.measured_data(200))}
    cand = demo_module._candidate(*designs["exact-convex-relative"])
    assert not cand.available
    assert cand.failure.startswith("n/a (failed")
    with pytest.raises(type(exc)):  # the Loewner rows are not guarded: a bug must show
        demo_module._candidate(*designs["note-loewner"])


# ----------------------------------------------------------------------- design
@pytest.mark.slow
def test_design_without_plant_model(files, tmp_path, capsys):
    d = files["dir"]
    out = tmp_path / "rep"
    rc = cli.main(
        ["design", "--data", str(d / "flex.csv"), "--reference", files["flex_ref"],
         "--sampling-time", "0.02", "--order", "8", "--out", str(out)]
    )  # fmt: skip
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    # issue 10: the command line follows the API's defaults (exact target, refined,
    # the tracking objective: these data reach 64x Nyquist)
    assert "design: method convex" in cap.out
    assert "objective tracking" in cap.out
    assert "need a plant model" in cap.out
    for name in ("report.json", "report.md", "frequency_response.png", "singular_values.png",
                 "interpolation_error.png"):  # fmt: skip
        assert (out / name).stat().st_size > 0, name
    assert not (out / "step_response.png").exists()  # no model, no simulation
    doc = strict_json(out / "report.json")
    assert doc["inputs"]["data_file"] == str(d / "flex.csv")
    assert doc["inputs"]["plant_model"] is None
    design = doc["designs"][-1]
    assert design["label"] == "exact-convex"
    assert design["metrics"] is None
    assert design["loop_check"]["stable"] is True
    # the target on the data below 0.95 π/T (at most 500 of them)
    data = ho.io.read_frequency_data(d / "flex.csv")
    below = int(np.sum(data.omega < 0.95 * np.pi / 0.02))
    assert design["design"]["grid"]["points"] == min(below, 500)


@pytest.mark.slow
def test_design_with_plant_model(files, tmp_path, capsys):
    d = files["dir"]
    out = tmp_path / "rep"
    rc = cli.main(
        ["design", "--data", str(d / "flex.csv"), "--reference", files["flex_ref"],
         "-T", "0.02", "--order", "8", "--method", "loewner", "--aliasing", "auto",
         "--reference-sampling", "zoh", "--plant-model", files["flex_plant"], "--out", str(out)]
    )  # fmt: skip
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    for name in ("report.json", "report.md", *(f"{f}.png" for f in FIGURES)):
        assert (out / name).stat().st_size > 0, name
    doc = strict_json(out / "report.json")
    design = doc["designs"][-1]
    assert design["label"] == "exact-loewner"
    assert design["metrics"]["stable"] is True
    assert design["metrics"]["ise"] < 1e-3
    assert design["loop_check"]["stable"] is True
    assert doc["inputs"]["plant_model_spec"] == files["flex_plant"]
    table_row = next(x for x in cap.out.splitlines() if x.startswith("exact-loewner "))
    assert f"{design['metrics']['ise']:.3e}" in table_row


@pytest.mark.slow
@pytest.mark.parametrize("name", ["dc.csv", "dc_hz.csv", "dc.npz"])
def test_design_reads_every_file_form(files, capsys, name):
    rc = cli.main(
        ["design", "--data", str(files["dir"] / name), "--reference", files["dc_ref"],
         "-T", "0.9", "--order", "2", "--grid-points", "30"]
    )  # fmt: skip
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "target on 30 points" in cap.out


@pytest.mark.slow
def test_design_exports_beside_the_report(tmp_path, capsys):
    """``--data sample:NAME`` and ``--export c,sos,json``: the files are the design's."""
    out = tmp_path / "rep"
    rc = cli.main(
        ["design", "--data", "sample:dc-motor", "--reference", "second-order wn=1 zeta=1",
         "-T", "0.9", "--order", "2", "--grid-points", "30", "--out", str(out),
         "--export", "json,c, sos"]
    )  # fmt: skip
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "controller.json, controller.c, controller_sos.csv" in cap.out
    doc = strict_json(out / "report.json")
    entry = doc["designs"][-1]
    K = from_json(out / "controller.json")  # the design's state space, checked forms
    assert isinstance(K, ct.StateSpace)
    z = np.exp(1j * np.linspace(0.05, np.pi, 50))
    ref = np.polyval(entry["controller"]["num"], z) / np.polyval(entry["controller"]["den"], z)
    assert_allclose(K(z), ref, rtol=1e-8)
    assert_allclose(read_sos_csv(out / "controller_sos.csv")(z), ref, rtol=1e-8)
    meta = strict_json(out / "controller.json")["metadata"]
    assert meta["data_file"] == "sample:dc-motor"
    assert meta["sampling_time"] == 0.9
    assert (
        "double hlddc_controller_step(hlddc_controller_state *s, double e)"
        in (out / "controller.c").read_text()
    )


def test_samples_command(capsys):
    assert cli.main(["samples"]) == 0
    out = capsys.readouterr().out
    for name in ("dc-motor", "flexible-transmission", "quadruple-tank"):
        assert f"hlddc design --data sample:{name} " in out
    assert cli.main(["samples", "flexible-transmission"]) == 0
    path = Path(capsys.readouterr().out.strip())
    assert path.name == "flexible_transmission.csv"
    assert path.is_file()


# ------------------------------------------------------------ any exception
@pytest.mark.parametrize(
    ("exc", "expected", "code"),
    [
        (AttributeError("'NoneType' object has no attribute 'x'"), "unexpected error", 2),
        (ZeroDivisionError("float division by zero"), "computation failed: ZeroDivision", 2),
        (RuntimeError("solver died\nwith\nnewlines"), "solver died with newlines", 2),
        (KeyError("sections"), "missing or unknown key 'sections'", 2),
        (MemoryError(), "out of memory: lower --order", 2),
        (PermissionError(13, "Permission denied", "/root/x"), "cannot write the output", 2),
        (KeyboardInterrupt(), "interrupted", 130),
    ],
)
def test_no_traceback_whatever_the_exception(monkeypatch, capsys, exc, expected, code):
    def boom(args):
        raise exc

    monkeypatch.delenv("HLDDC_TRACEBACK", raising=False)
    monkeypatch.setattr(cli, "cmd_samples", boom)  # the parser binds it when built
    assert cli.main(["samples"]) == code
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("hlddc: error: ")
    assert expected in lines[0]


def test_no_traceback_from_an_argument_type(monkeypatch, capsys):
    def broken(text):
        raise LookupError(f"cannot read {text!r}")  # not an error argparse expects

    monkeypatch.setattr(cli, "_order", broken)  # bound when the parser is built
    assert cli.main(["design", "--data", "x.csv", "--reference", "[1]/[1, 1]", "-T", "1",
                     "--order", "2"]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert err == "hlddc: error: unexpected error (a bug?): LookupError: cannot read '2'\n"


def test_warnings_are_printed_after_an_error_too(monkeypatch, capsys):
    import warnings

    def warn_then_fail(args):
        warnings.warn("the solve stopped early", RuntimeWarning, stacklevel=1)
        raise ValueError("then the design failed")

    monkeypatch.setattr(cli, "cmd_samples", warn_then_fail)
    assert cli.main(["samples"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [
        "hlddc: error: then the design failed",
        "hlddc: warning: RuntimeWarning: the solve stopped early",
    ]


# ------------------------------------------------------------------------ sweep
@pytest.mark.slow
def test_sweep_writes_json_and_png(files, tmp_path, capsys):
    out = tmp_path / "sweep"
    rc = cli.main(
        ["sweep", "--data", str(files["dir"] / "dc.csv"), "--reference", files["dc_ref"],
         "--order", "2", "--periods", "0.9", "--methods", "tustin,exact-loewner",
         "--out", str(out)]
    )  # fmt: skip
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "exact-loewner" in cap.out
    assert "data-based loop check" in cap.out
    doc = strict_json(out / "sweep.json")
    assert [r["label"] for r in doc["rows"]] == ["tustin", "exact-loewner"]
    assert doc["inputs"]["periods"] == [0.9]
    assert (out / "sweep.png").read_bytes()[:4] == b"\x89PNG"


# ------------------------------------------------------------------------- help
@pytest.mark.parametrize("args", [["--help"], ["demo", "-h"], ["design", "--help"],
                                  ["sweep", "--help"]])  # fmt: skip
def test_help(capsys, args):
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: hlddc")


def test_help_loads_no_heavy_module():
    """`hlddc --help` loads none of python-control, cvxpy, CasADi and matplotlib."""
    code = (
        "import sys; from hlddc_opt import cli; cli.main(['--help']); "
        "print(sorted(m for m in ('control', 'cvxpy', 'casadi', 'matplotlib') "
        "if m in sys.modules))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, check=True
    )
    assert proc.stdout.splitlines()[-1] == "[]"


def test_demo_tables_agree_with_the_catalogue():
    assert list(demo_module.EXAMPLES) == list(demo_module.DEMO_ORDERS) == list(EXAMPLE_ORDERS)
    for name, make in demo_module.EXAMPLES.items():
        assert make().name == name


# ---------------------------------------------------------------- bad input
def _design(data, *extra, ref="dc_ref", T="0.9", order="2"):
    return ["design", "--data", data, "--reference", ref, "-T", T, "--order", order, *extra]


def _sweep(*extra):
    return ["sweep", "--data", "dc.csv", "--reference", "dc_ref", "--order", "2", *extra]


# (arguments, substring of the error line, run as a subprocess)
MALFORMED = {
    "missing data file": (_design("nope.csv"), "no such file", False),
    "missing column": (_design("nocol.csv"), "missing column(s) im", False),
    "non-numeric value": (_design("text.csv"), "line 3: non-numeric value 'two'", False),
    "units contradict the file": (_design("dc_hz.csv", "--units", "rad/s"), "units do", False),
    "omega and freq_hz": (_design("both.csv"), "several frequency columns", False),
    "empty file": (_design("empty.csv"), "empty file", False),
    "negative frequency": (_design("negative.csv"), "must be > 0", False),
    "pickled npz": (_design("evil.npz"), "object (pickled) array", True),
    "npz keys": (_design("keys.npz"), "wrong NPZ keys", False),
    "non-square data": (_design("mimo.npz"), "2x1 (2 outputs, 1 inputs)", False),
    "siso reference for mimo data": (_design("tank.csv"), "one transfer function for 2x2", False),
    "reference of another size": (
        _design("tank.csv", ref="diag(1/[1, 1]; 1/[1, 2]; 1/[1, 3])"),
        "3x3, but the data are 2x2",
        False,
    ),
    "mimo sos export": (
        _design("tank.csv", "--out", "tank_out", "--export", "c,sos", ref="tank_ref", T="1"),
        "second-order sections are a SISO form",
        False,
    ),
    "mimo sweep": (
        [
            "sweep",
            "--data",
            "tank.csv",
            "--reference",
            "tank_ref",
            "--order",
            "2",
            "--periods",
            "1",
        ],
        "hlddc sweep handles SISO data",
        False,
    ),
    "incomplete long form": (_design("tank_gap.csv", ref="tank_ref"), "is missing at", True),
    "output is a file": (
        _design("small.csv", "--target", "note", "--out", "a_file"),
        "cannot write",
        False,
    ),
    "improper reference": (_design("dc.csv", ref="[1, 0, 0]/[1, 1]"), "not proper", False),
    "unstable reference": (_design("dc.csv", ref="[1]/[1, -2, 1]"), "not stable", False),
    "code as reference": (_design("dc.csv", ref="__import__('os').getpid()/[1]"), "not a", False),
    "improper plant model": (
        _design("dc.csv", "--plant-model", "[1, 2]/[1]"),
        "plant model",
        False,
    ),
    "zero period": (_design("dc.csv", T="0"), "--sampling-time", True),
    "negative period": (_design("dc.csv", T="-0.5"), "positive number", False),
    "period not a number": (_design("dc.csv", T="fast"), "expected a number", False),
    "order zero": (_design("dc.csv", order="0"), "must be >= 1", False),
    "order not an integer": (_design("dc.csv", order="2.5"), "integer", False),
    "unknown method": (_design("dc.csv", "--method", "magic"), "invalid choice", False),
    "negative aliasing": (_design("dc.csv", "--aliasing", "-1"), "--aliasing", False),
    "integrator with loewner": (
        _design("dc.csv", "--method", "loewner", "--integrator", "on"),
        "--integrator",
        False,
    ),
    "order beyond the data": (
        _design("small.csv", "--target", "note", order="30"),
        "design failed",
        True,
    ),
    "one grid point": (_design("dc.csv", "--grid-points", "1"), "must be >= 2", False),
    "period range reversed": (_sweep("--period-range", "1:0.1:5"), "a < b", False),
    "period range malformed": (_sweep("--period-range", "0.1:1"), "a:b:n", False),
    "period range count": (_sweep("--period-range", "0.1:1:x"), "must be an integer", False),
    "bad period list": (_sweep("--periods", "0.5,-1"), "positive number", False),
    "unknown sweep method": (
        _sweep("--periods", "0.5", "--methods", "tustin,magic"),
        "magic",
        False,
    ),
    "periods and range": (
        _sweep("--periods", "0.5", "--period-range", "0.1:1:3"),
        "not allowed with",
        False,
    ),
    "unknown example": (["demo", "teapot"], "invalid choice", False),
    "decimal commas": (_design("decimal.csv"), "decimal commas are not supported", True),
    "decimal commas, commas": (_design("decimal2.csv"), "decimal commas are not", False),
    "unknown sample": (_design("sample:teapot"), "known: sample:dc-motor", False),
    "unknown sample name": (["samples", "teapot"], "must be one of", False),
    "export without out": (_design("dc.csv", "--export", "c"), "--export needs --out", False),
    "demo export without out": (["demo", "--export", "json"], "--export needs --out", False),
    "unknown export": (_design("dc.csv", "--export", "c,pdf"), "(unknown: pdf)", False),
    "empty export": (_design("dc.csv", "--export", ","), "comma-separated subset", False),
    "no command": ([], "required", False),
    "missing reference": (
        ["design", "--data", "dc.csv", "-T", "1", "--order", "2"],
        "--reference",
        False,
    ),
}


def _resolve(args, files):
    out = []
    for a in args:
        if a.endswith((".csv", ".npz")) or a in ("a_file", "tank_out"):
            a = str(files["dir"] / a)
        elif a in ("dc_ref", "flex_ref", "tank_ref"):
            a = files[a]
        out.append(a)
    return out


@pytest.mark.parametrize(
    "case",  # those run through a real process are slow (a start and an import each)
    [pytest.param(c, marks=pytest.mark.slow) if MALFORMED[c][2] else c for c in sorted(MALFORMED)],
)
def test_malformed_input_one_line_exit_2(files, capsys, case):
    args, expected, as_subprocess = MALFORMED[case]
    args = _resolve(args, files)
    if as_subprocess:
        proc = run_hlddc(*args)
        rc, out, err = proc.returncode, proc.stdout, proc.stderr
    else:
        rc = cli.main(args)
        cap = capsys.readouterr()
        out, err = cap.out, cap.err
    assert rc == 2, (out, err)
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("hlddc: error: ")
    assert len(lines[0]) > len("hlddc: error: ") + 10
    assert expected in lines[0], lines[0]


def test_at_least_twelve_malformed_inputs():
    assert len(MALFORMED) >= 12
    assert sum(v[2] for v in MALFORMED.values()) >= 3  # some through a real process


def test_traceback_on_request(files, monkeypatch):
    monkeypatch.setenv("HLDDC_TRACEBACK", "1")
    with pytest.raises(ValueError, match="no such file"):
        cli.main(_design(str(files["dir"] / "nope.csv"), ref=files["dc_ref"]))


@pytest.mark.slow
def test_design_denoises_noisy_data_and_can_be_told_not_to(tmp_path, capsys):
    w = np.logspace(-2, 2, 400)
    rng = np.random.default_rng(3)
    lag = ct.tf([1], [1, 3, 3, 1])
    h = np.asarray(lag(1j * w)).ravel()
    h = h * (1 + 0.03 * (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)))
    path = tmp_path / "noisy.csv"
    write_frequency_data_csv(path, ho.FrequencyData(w, h))
    common = ["design", "--data", str(path), "--reference", "[1]/[1, 3, 3, 1]",
              "--sampling-time", "0.5", "--order", "3"]  # fmt: skip
    assert cli.main([*common, "--out", str(tmp_path / "r")]) == 0
    out = capsys.readouterr().out
    assert "data: noisy" in out
    assert "order-3 fit" in out
    assert strict_json(tmp_path / "r" / "report.json")["inputs"]["denoise"] is None
    assert cli.main([*common, "--denoise", "off", "--out", str(tmp_path / "r2")]) == 0
    out = capsys.readouterr().out
    assert "data: noisy" not in out
    assert strict_json(tmp_path / "r2" / "report.json")["inputs"]["denoise"] == "off"
