"""MIMO around the numerical core: specs, figures, tables, report files, command line.

The loops are the quadruple tank (hlddc_opt.examples.quadruple_tank) closed by two
discrete PI controllers built here (Johansson's tunings and a softer pair), so that
the renderers are checked against numbers computed independently of them.
"""

import builtins
import json
from pathlib import Path

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho
from hlddc_opt import cli
from hlddc_opt.analysis import Candidate, Target, assess
from hlddc_opt.exceptions import ModelSpecError
from hlddc_opt.export import from_json
from hlddc_opt.io import write_frequency_data_csv, write_frequency_data_npz
from hlddc_opt.report import (
    comparison_table,
    markdown_table,
    model_summary,
    plot_frequency_responses,
    plot_step_responses,
    write_report,
)
from hlddc_opt.report.write import write_controller_files
from hlddc_opt.sampling import holder
from hlddc_opt.specs import parse_plant, parse_reference

T = 1.0
TANK_REF = "diag(second-order wn=0.1 zeta=1)"
# the printed G−(s) of Johansson's paper, as a --plant-model specification
TANK_PLANT = "matrix([2.6]/[62, 1]; [1.5]/[1426, 85, 1] | [1.4]/[2700, 120, 1]; [2.8]/[90, 1])"


def discrete_pi(kp, ti):
    """``kp (1 + T/(ti (z − 1)))`` in the form of a difference (dt = T)."""
    return ct.ss(ct.tf([kp * (1 + T / ti), -kp], [1, -1], T))


@pytest.fixture(scope="module")
def tank():
    return ho.examples.quadruple_tank()


@pytest.fixture(scope="module")
def loops(tank):
    """Two 2 x 2 PI controllers and their exact loops (t_final 300 s)."""
    ks = {
        "PI Johansson": ct.append(discrete_pi(3.0, 30.0), discrete_pi(2.7, 40.0)),
        "PI soft": ct.append(discrete_pi(1.5, 30.0), discrete_pi(1.3, 40.0)),
    }
    evs = {k: ho.evaluate(tank.plant, tank.reference, K, t_final=300.0) for k, K in ks.items()}
    return ks, evs


@pytest.fixture(scope="module")
def assessed(tank, loops):
    ks, _ = loops
    data = tank.measured_data(600)
    target = Target(
        "design",
        "the exact target",
        "e",
        ho.ideal_discrete(data, tank.reference, T, grid=tank.omega),
    )
    cands = [Candidate(k, K) for k, K in ks.items()] + [Candidate("failed", failure="n/a: x")]
    out = assess(
        cands, sampling_time=T, reference=tank.reference, plant=tank.plant, data=data,
        targets=[target], t_final=300.0,
    )  # fmt: skip
    return out, target, data


# ----------------------------------------------------------------------- specs
def test_diag_and_matrix_specs(tank):
    s = 1j * np.logspace(-3, 1, 30)
    M = parse_reference(TANK_REF, size=2)
    assert_allclose(M(s, squeeze=False), tank.reference(s, squeeze=False), rtol=1e-14)
    two = parse_reference("diag(first-order tau=10; second-order wn=0.2 zeta=0.8)")
    h = two(s, squeeze=False)
    assert_allclose(h[0, 0], 1 / (10 * s + 1), rtol=1e-14)
    assert_allclose(h[1, 1], 0.04 / (s**2 + 0.32 * s + 0.04), rtol=1e-14)
    assert np.all(h[0, 1] == 0)
    P = parse_plant(TANK_PLANT, size=2)
    g = P(s, squeeze=False)
    assert_allclose(g[1, 0], 1.4 / (2700 * s**2 + 120 * s + 1), rtol=1e-14)
    assert_allclose(P.dcgain(), [[2.6, 1.5], [1.4, 2.8]], rtol=1e-14)
    z = parse_plant("matrix(0; [1]/[1, -1] | [2]/[1, 1]; 0)")  # unstable entries allowed
    assert_allclose(z(s, squeeze=False)[0, 0], 0)


@pytest.mark.parametrize(
    ("spec", "size", "match"),
    [
        ("second-order wn=1 zeta=1", 2, "one transfer function for 2x2 data; write diag"),
        ("diag(1/[1, 1]; 1/[1, 2])", 3, "2x2, but the data are 3x3"),
        ("diag(1/[1, 1]; 1/[1, -2])", None, r"entry \(2, 2\) '1/\[1, -2\]': not stable"),
        ("matrix(1/[1, 1]; 0 | 0)", None, "a square matrix is needed, got 2 rows of 2, 1"),
        ("matrix(0; 0 | 0; 0)", None, "every entry is zero"),
        ("diag(1/[1, 1]; )", None, "an empty entry"),
        ("diag(1/[1,1] | 1/[1,2])", None, "`|` is for matrix"),
        ("diag(__import__('os').getpid()/[1])", 1, "not a number"),
    ],
)
def test_mimo_spec_errors(spec, size, match):
    with pytest.raises(ModelSpecError, match=match) as info:
        parse_reference(spec, size=size)
    assert "\n" not in str(info.value)


def test_mimo_specs_are_never_evaluated(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)

    def forbidden(*args, **kwargs):
        raise AssertionError("eval/exec must not be called")

    monkeypatch.setattr(builtins, "eval", forbidden)
    monkeypatch.setattr(builtins, "exec", forbidden)
    assert parse_reference(TANK_REF, size=2).noutputs == 2
    with pytest.raises(ModelSpecError):
        parse_reference("matrix(__import__('pathlib').Path('PWNED').touch()/[1]; 0 | 0; 1/[1,1])")
    assert not (tmp_path / "PWNED").exists()


# --------------------------------------------------------------------- figures
def test_step_figure_is_a_channel_grid(loops):
    _, evs = loops
    items = list(evs.items())
    fig = plot_step_responses(items)
    axes = np.array(fig.axes).reshape(4, 2)  # outputs y_ij (2 rows), controls u_ij (2 rows)
    assert axes[0, 1].get_title() == "$y_1$, step on $r_2$"
    assert axes[3, 0].get_title() == "$u_2$, step on $r_1$"
    ev = evs["PI soft"]
    # panel (i, j): each design's y_ij(t), then its samples; the reference last
    lines = axes[1, 0].get_lines()
    assert_allclose(lines[2].get_ydata(), ev.y[1, 0])
    assert_allclose(lines[3].get_ydata(), ev.y_samples[1, 0])
    assert_allclose(lines[-1].get_ydata(), ev.y_reference[1, 0])
    assert_allclose(axes[2, 1].get_lines()[1].get_ydata(), ev.u_samples[0, 1])  # one per design
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert f"PI soft (ISE {ev.ise:.3g}, interaction {ev.interaction:.2g})" in legend
    lo, hi = axes[0, 0].get_ylim()
    assert lo < 0 < 1 < hi  # the row's limits hold the reference's step


@pytest.mark.slow
def test_frequency_figure_is_an_entry_grid(tank, loops):
    ks, _ = loops
    data = tank.measured_data(300)
    ideal = ho.ideal_continuous(data, tank.reference)
    fig = plot_frequency_responses(T, controllers=list(ks.items()), ideal=ideal)
    axes = np.array(fig.axes).reshape(2, 2)
    assert axes[0, 1].get_title() == "entry (1, 2): $e_2$ to $u_1$"
    kd = ks["PI Johansson"]
    line = next(x for x in axes[1, 1].get_lines() if x.get_label() == "PI Johansson")
    w = line.get_xdata()
    expected = 20 * np.log10(
        np.abs(kd(np.exp(1j * w * T), squeeze=False)[1, 1] * holder(1j * w, T))
    )
    assert_allclose(line.get_ydata(), expected, rtol=1e-10)
    with pytest.raises(ValueError, match="differ in shape"):
        plot_frequency_responses(T, controllers=[("siso", ho.examples.dc_motor().hlddc_note)],
                                 ideal=ideal)  # fmt: skip


# ---------------------------------------------------------------------- tables
def test_comparison_table_has_channel_columns(assessed, loops):
    out, target, _ = assessed
    _, evs = loops
    text = comparison_table(out, [target])
    head = text.splitlines()[0]
    assert "u_max    ISE r1    ISE r2     inter    max e" in head
    for label, ev in evs.items():
        row = next(x for x in text.splitlines() if x.startswith(label))
        cols = row[len(label) :].split()
        per = ev.ise_channels.sum(axis=0)  # over the outputs, per reference step
        assert float(cols[2]) == pytest.approx(ev.ise, rel=1e-3)
        assert float(cols[6]) == pytest.approx(per[0], rel=1e-3)
        assert float(cols[7]) == pytest.approx(per[1], rel=1e-3)
        assert float(cols[8]) == pytest.approx(ev.interaction, rel=1e-2)
        assert cols[-1] == "yes"  # det(I + L) winding: stable
        assert f"{label:<18} state space, 2 states, 2x2, largest pole modulus 1" in text
    assert "loop: data-based discrete Nyquist check on det(I + L)" in text
    assert "failed" in text


def test_markdown_table_has_channel_columns(assessed, loops):
    out, target, _ = assessed
    lines = markdown_table(out, [target])
    cells = [c.strip() for c in lines[0].strip("|").split("|")]
    i = cells.index("ISE r1")
    assert cells[i : i + 3] == ["ISE r1", "ISE r2", "interaction"]
    row = [c.strip() for c in lines[2].strip("|").split("|")]
    ev = loops[1][row[0]]
    assert float(row[i + 1]) == pytest.approx(ev.ise_channels.sum(axis=0)[1], rel=1e-3)
    assert len(row) == len(cells)


def test_siso_table_has_no_channel_columns(dc):
    [a] = assess([Candidate("note", dc.hlddc_note)], sampling_time=dc.sampling_time,
                 reference=dc.reference, plant=dc.plant)  # fmt: skip
    text = comparison_table([a])
    assert "ISE r1" not in text
    assert "num [4.244, 3.945, 0.2366]" in text
    assert "det(I + L)" not in text


# ---------------------------------------------------------------- report files
@pytest.mark.slow
def test_write_report_mimo(assessed, loops, tank, tmp_path):
    out, target, data = assessed
    files = write_report(tmp_path, out, sampling_time=T, reference=tank.reference,
                         inputs={"case": "tank"}, targets=[target], data=data,
                         title="tank")  # fmt: skip
    assert sorted(files.figures) == ["frequency_response", "interpolation_error", "step_response"]
    doc = json.loads(files.json.read_text(), parse_constant=lambda c: pytest.fail(c))
    assert doc["problems"] == []
    assert doc["reference_model"]["shape"] == [2, 2]
    assert doc["reference_model"]["entries"][0][1]["num"] == [0.0]
    assert "Frobenius" in doc["conventions"]["interpolation_error"]
    entry = doc["designs"][1]
    ev = loops[1]["PI soft"]
    assert_allclose(entry["metrics"]["ise_channels"], ev.ise_channels, rtol=1e-12)
    assert entry["metrics"]["interaction"] == pytest.approx(ev.interaction)
    assert entry["controller"]["shape"] == [2, 2]
    assert entry["loop_check"]["stable"] is True
    md = files.markdown.read_text()
    assert "| ISE r1 | ISE r2 | interaction |" in md
    assert "K(z): state space x_(k+1) = A x_k + B e_k, u_k = C x_k + D e_k, 2 states, 2×2" in md
    assert "winding of det(I + P_d⁻(e^{jωT}) K(e^{jωT}))" in md
    assert "‖K(z_i) − Ψ_i‖_F/‖Ψ_i‖_F" in md


def test_model_summary_and_controller_files(tank, loops, tmp_path):
    s = model_summary(tank.plant)
    assert s["shape"] == [2, 2]
    assert_allclose(s["entries"][1][0]["num"], tank.plant.num[1][0])
    K = loops[0]["PI soft"]
    assert model_summary(K)["state_space"]["A"].shape == (2, 2)
    files = write_controller_files(tmp_path, K, ["c", "json"], name="pi")
    assert_allclose(from_json(files["json"]).C, K.C)
    assert "#define HLDDC_CONTROLLER_N_INPUTS 2" in files["c"].read_text()
    with pytest.raises(ValueError, match="'sos' is a SISO form; the 2x2 controller"):
        write_controller_files(tmp_path, K, ["sos"])


# ---------------------------------------------------------------- command line
@pytest.fixture(scope="module")
def tank_files(tmp_path_factory, tank):
    d = tmp_path_factory.mktemp("tank")
    data = tank.measured_data(400)
    write_frequency_data_csv(d / "tank.csv", data, form="mag_phase")
    write_frequency_data_npz(d / "tank.npz", data)
    return d


@pytest.mark.slow
def test_cli_design_mimo_with_plant_model(tank_files, tmp_path, capsys):
    out = tmp_path / "rep"
    rc = cli.main(["design", "--data", str(tank_files / "tank.csv"), "--reference", TANK_REF,
                   "-T", "1", "--order", "6", "--method", "loewner", "--plant-model", TANK_PLANT,
                   "--out", str(out), "--export", "c,json"])  # fmt: skip
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "ISE r1    ISE r2     inter" in cap.out
    row = next(x for x in cap.out.splitlines() if x.startswith("exact-loewner"))
    assert row.split()[1] == "True"  # the exact loop (printed G−) is stable
    assert row.split()[-1] == "yes"  # and so is the data-based det(I + L) check
    doc = json.loads((out / "report.json").read_text())
    assert doc["inputs"]["reference"]["shape"] == [2, 2]
    assert doc["inputs"]["plant_model"]["shape"] == [2, 2]
    K = from_json(out / "controller.json")
    assert (K.noutputs, K.ninputs, K.nstates) == (2, 2, 6)
    design = doc["designs"][1]
    assert design["controller"]["order"] == 6
    assert (
        "void hlddc_controller_step(hlddc_controller_state *s"
        in (out / "controller.c").read_text()
    )
    assert (out / "step_response.png").is_file()


@pytest.mark.slow
def test_cli_design_mimo_npz_without_plant_model(tank_files, capsys):
    rc = cli.main(["design", "--data", str(tank_files / "tank.npz"), "--reference",
                   "diag(second-order wn=0.1 zeta=1; second-order wn=0.1 zeta=1)", "-T", "1",
                   "--order", "4", "--method", "loewner"])  # fmt: skip
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "stable..u_max: need a plant model (--plant-model)" in cap.out
    row = next(x for x in cap.out.splitlines() if x.startswith("exact-loewner"))
    assert row.split()[-1] == "yes"  # det(I + L) from the data alone
    assert "loop: data-based discrete Nyquist check on det(I + L)" in cap.out
    assert "state space, 4 states, 2x2" in cap.out


def test_cli_samples_lists_the_tank(capsys):
    assert cli.main(["samples", "quadruple-tank"]) == 0
    path = Path(capsys.readouterr().out.strip())
    data = ho.io.read_frequency_data(path)
    assert data.shape == (2, 2)
    assert data.nfreq == 1000
