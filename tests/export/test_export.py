"""Tests of hlddc_opt.export (SOS, difference equation, JSON, C code) and of
hlddc_opt.analysis.quantization, which rebuilds the exported forms."""

import json
import re
import shutil
import subprocess
from importlib import resources

import control as ct
import numpy as np
import pytest
import scipy.signal as sg
from numpy.testing import assert_allclose, assert_array_equal

import hlddc_opt as ho
from hlddc_opt.analysis import QuantizationReport, quantization_check
from hlddc_opt.export import (
    SOSForm,
    difference_equation,
    from_json,
    simulate_sos,
    to_c,
    to_json,
    to_sos,
    write_c,
    write_json,
)

RTOL = 1e-10  # frequency-response agreement of the forms with the controller
THETA = np.logspace(-3, np.log10(np.pi), 300)  # ωT on (0, π], away from the integrator
Z = np.exp(1j * THETA)
NOTE = ["dc_hlddc", "dc_tustin", "flex_hlddc"]


def note_controller(which: str) -> ct.TransferFunction:
    ex, attr = which.split("_")
    example = ho.examples.dc_motor() if ex == "dc" else ho.examples.flexible_transmission()
    return getattr(example, f"{attr}_note")


def random_controller(rng, order: int, rel_degree: int, *, integrator: bool = True):
    """Random real controller: poles inside |z| < 0.95 (and 1), zeros off the circle."""

    def roots(n, lo, hi):
        out = []
        while len(out) < n:
            r = rng.uniform(lo, hi)
            if n - len(out) >= 2 and rng.random() < 0.6:
                phi = rng.uniform(0.1, np.pi - 0.1)
                out += [r * np.exp(1j * phi), r * np.exp(-1j * phi)]
            else:
                out.append(r * rng.choice([-1.0, 1.0]))
        return np.array(out, dtype=complex)

    # Poles kept apart (and from 1): with clustered poles the float64 coefficients do
    # not fix the response near z = 1 to 1e-10 (a cluster at 0.85, 0.89, 1 put even
    # python-control's Horner evaluation 7e-10 away from a long-double one).
    while True:
        poles = roots(order - int(integrator), 0.05, 0.9)
        if integrator:
            poles = np.append(poles, 1.0)
        gaps = np.abs(poles[:, None] - poles[None, :]) + 10 * np.eye(poles.size)
        if poles.size < 2 or gaps.min() > 0.08:
            break
    zeros = roots(order - rel_degree, 0.1, 0.85)
    k = rng.uniform(0.5, 3.0) * rng.choice([-1.0, 1.0])
    num = k * np.real(np.poly(zeros)) if zeros.size else np.array([k])
    return ct.tf(num, np.real(np.poly(poles)), 0.01)


def random_cases(n=24, seed=20261214):
    rng = np.random.default_rng(seed)
    cases = []
    for i in range(n):
        order = 1 + i % 8
        rel = int(rng.integers(0, min(order, 2) + 1))
        cases.append(random_controller(rng, order, rel))
    return cases


def rel_err(h, ref):
    return np.max(np.abs(h - ref) / np.abs(ref))


def exact_integrator_response(K, z=Z):
    """``K(z)`` with its pole nearest 1 moved to exactly 1, as to_sos() does.

    The roots of a rounded denominator put the integrator at ``1 + δ``, ``δ`` ~ 1e-13
    for an 8th-order polynomial, which at ``ωT = 1e-3`` is a relative change of 1e-10.
    """
    p = np.roots(K.den[0][0])
    p1 = p[np.argmin(np.abs(p - 1.0))]
    return K(z) * (z - p1) / (z - 1.0)


@pytest.fixture(scope="module")
def flex_design():
    ex = ho.examples.flexible_transmission()
    return ho.design(ex.data, ex.reference, ex.sampling_time, order=8, target="note")


# --------------------------------------------------------------------------- forms


@pytest.mark.parametrize("which", NOTE)
def test_forms_reproduce_note_controllers(which):
    K = note_controller(which)
    href = K(Z)
    form = to_sos(K)
    assert rel_err(form(Z), href) < RTOL
    assert rel_err(form.transfer_function()(Z), href) < RTOL
    assert rel_err(form.state_space()(Z), href) < RTOL
    b, a = difference_equation(K)
    assert a[0] == 1.0
    with np.errstate(divide="ignore"):
        hde = np.polyval(b[::-1], 1 / Z) / np.polyval(a[::-1], 1 / Z)
    assert rel_err(hde, href) < RTOL
    # sections normalised, shape (n, 6)
    assert form.sections.ndim == 2
    assert form.sections.shape[1] == 6
    assert_array_equal(form.sections[:, 3], 1.0)


def test_integrator_section_dc_note():
    form = to_sos(ho.examples.dc_motor().hlddc_note)
    i = form.integrator_section
    assert i is not None
    assert_array_equal(form.sections[i, 3:], [1.0, -1.0, 0.0])
    assert form.sections[i, 2] == 0.0
    poles = form.poles()
    assert np.sum(poles == 1.0) == 1  # exactly 1, not 1 ± eps


def test_no_integrator_when_pole_is_off_one():
    # the note's printed flexible-transmission K_d has its "integrator" at 1.0002
    K = ho.examples.flexible_transmission().hlddc_note
    assert to_sos(K).integrator_section is None
    # a loose tolerance moves it to 1 exactly (documented)
    loose = to_sos(K, integrator_tol=1e-3)
    assert loose.integrator_section is not None
    assert np.sum(loose.poles() == 1.0) == 1


@pytest.mark.parametrize("K", random_cases(), ids=lambda K: f"n{len(K.den[0][0]) - 1}")
def test_random_controllers_with_integrator(K):
    form = to_sos(K)
    href = exact_integrator_response(K)
    assert rel_err(form(Z), href) < RTOL
    assert rel_err(form.transfer_function()(Z), href) < RTOL
    b, a = difference_equation(K)
    assert rel_err(ct.tf(b, a, K.dt)(Z), K(Z)) < RTOL
    i = form.integrator_section
    assert i == form.n_sections - 1
    assert_array_equal(form.sections[i, 3:], [1.0, -1.0, 0.0])
    poles = form.poles()
    assert np.sum(poles == 1.0) == 1
    assert np.max(np.abs(poles[poles != 1.0]), initial=0.0) < 1.0
    assert form.order == len(K.den[0][0]) - 1
    assert_allclose(
        np.sort_complex(poles), np.sort_complex(np.roots(K.den[0][0])), rtol=0, atol=1e-8
    )
    # first-order sections padded with zeros
    first = form.sections[:, 5] == 0.0
    assert np.all(form.sections[first & (form.sections[:, 4] == 0.0), 4:] == 0.0)


def test_pairing_matches_scipy_zpk2sos(rng):
    # equal numbers of finite zeros and poles, no integrator: scipy's convention and
    # ours coincide, and the pairing must be the same ("nearest")
    for order in (2, 3, 5, 6, 8):
        K = random_controller(rng, order, 0, integrator=False)
        num, den = K.num[0][0], K.den[0][0]
        z, p, k = sg.tf2zpk(num, den)
        ref = sg.zpk2sos(z, p, k, pairing="nearest")
        ref[0, :3] /= k
        form = to_sos(K)
        assert_allclose(form.sections, ref, rtol=1e-12, atol=1e-13)
        assert form.gain == pytest.approx(k, rel=1e-14)


def test_delays_are_kept(rng):
    # strictly proper: u_k must not react to e_k before the relative degree
    K = random_controller(rng, 5, 2)
    form = to_sos(K)
    u = simulate_sos(form, np.ones(6))
    assert_array_equal(u[:2], 0.0)
    assert u[2] != 0.0
    num = np.trim_zeros(form.transfer_function().num[0][0], "f")
    assert num.size == form.order - 1  # z-numerator of degree n − 2


def test_integrator_with_complex_zeros_only():
    poles = [1.0, 0.5, 0.3 + 0.2j, 0.3 - 0.2j]
    zeros = [0.2 + 0.5j, 0.2 - 0.5j, -0.4 + 0.3j, -0.4 - 0.3j]
    K = ct.tf(2.0 * np.real(np.poly(zeros)), np.real(np.poly(poles)), 0.1)
    form = to_sos(K)
    assert_array_equal(form.sections[form.integrator_section], [1, 0, 0, 1, -1, 0])
    assert rel_err(form(Z), K(Z)) < RTOL


def test_state_space_input(rng, flex_design):
    K = random_controller(rng, 6, 1)
    S = ct.ss(K)
    T = rng.standard_normal((S.nstates, S.nstates)) + 3 * np.eye(S.nstates)
    S2 = ct.similarity_transform(S, T)
    form = to_sos(S2)
    assert rel_err(form(Z), K(Z)) < 1e-9
    assert form.integrator_section is not None
    b, a = difference_equation(S2)
    assert rel_err(ct.tf(b, a, K.dt)(Z), K(Z)) < 1e-9
    # the design's own state space
    form_ss = to_sos(flex_design.system)
    ref = flex_design.system(Z)
    assert rel_err(form_ss(Z), ref) < 1e-9
    assert form_ss.integrator_section is not None


def test_static_gain():
    form = to_sos(ct.tf([2.5], [1.0], 0.1))
    assert_array_equal(form.sections, [[1, 0, 0, 1, 0, 0]])
    assert form.gain == 2.5
    assert_allclose(simulate_sos(form, [1.0, -2.0]), [2.5, -5.0])


def test_simulate_sos_empty_signal():
    K = ho.examples.dc_motor().hlddc_note
    for dtype in (np.float64, np.float32):
        u = simulate_sos(K, [], dtype=dtype)
        assert u.shape == (0,)
        assert u.dtype == dtype


# --------------------------------------------------------------------------- simulation


@pytest.mark.parametrize("which", NOTE)
def test_simulate_sos_matches_scipy(which, rng):
    K = note_controller(which)
    form = to_sos(K)
    e = rng.choice([-1.0, 1.0], 500)
    u = simulate_sos(form, e)
    sos = form.sections.copy()
    sos[0, :3] *= form.gain
    ref_sos = sg.sosfilt(sos, e)
    b, a = difference_equation(K)
    ref_de = sg.lfilter(b, a, e)
    _, ref_ct = ct.forced_response(K, T=np.arange(e.size) * K.dt, U=e)
    scale = np.max(np.abs(ref_sos))
    assert_allclose(u, ref_sos, rtol=0, atol=1e-12 * scale)
    assert_allclose(u, ref_de, rtol=0, atol=1e-9 * scale)
    assert_allclose(u, ref_ct, rtol=0, atol=1e-9 * scale)


def test_simulate_sos_float32():
    K = ho.examples.dc_motor().hlddc_note
    e = np.linspace(-1, 1, 200)
    u32 = simulate_sos(K, e, dtype=np.float32)
    u64 = simulate_sos(K, e)
    assert u32.dtype == np.float32
    assert u64.dtype == np.float64
    scale = np.max(np.abs(u64))
    err = np.max(np.abs(u32 - u64)) / scale
    assert 0 < err < 1e-5  # float32 arithmetic, not float64


# --------------------------------------------------------------------------- JSON


def test_json_round_trip_tf(tmp_path):
    K = ho.examples.flexible_transmission().hlddc_note
    doc = to_json(K, name="flex", metadata={"source": "note"})
    text = json.dumps(doc, allow_nan=False)
    assert "NaN" not in text
    assert "Infinity" not in text
    back = from_json(json.loads(text))
    assert isinstance(back, ct.TransferFunction)
    assert back.dt == K.dt
    assert_array_equal(back.num[0][0], K.num[0][0])
    assert_array_equal(back.den[0][0], K.den[0][0])
    path = write_json(K, tmp_path / "k.json")
    back2 = from_json(path)
    assert_array_equal(back2.den[0][0], K.den[0][0])
    form = from_json(path, form="sos")
    assert isinstance(form, SOSForm)
    assert_array_equal(form.sections, to_sos(K).sections)
    assert form.gain == to_sos(K).gain
    zpk = from_json(doc, form="zpk")
    assert rel_err(zpk(Z), K(Z)) < RTOL
    b, a = difference_equation(K)
    assert doc["difference_equation"]["b"] == b.tolist()
    assert doc["difference_equation"]["a"] == a.tolist()
    assert all(len(p) == 2 for p in doc["zpk"]["poles"])


def test_json_round_trip_ss(flex_design, tmp_path):
    S = flex_design.system
    path = write_json(S, tmp_path / "ss.json")
    back = from_json(path)
    assert isinstance(back, ct.StateSpace)
    for m1, m2 in zip((back.A, back.B, back.C, back.D), (S.A, S.B, S.C, S.D), strict=True):
        assert_array_equal(m1, m2)
    tf = from_json(path, form="tf")
    assert rel_err(tf(Z), S(Z)) < 1e-9
    doc = json.loads(path.read_text())
    assert doc["sos"]["integrator_section"] is not None


def test_json_metadata_is_plain_data():
    # metadata goes through the toolbox's one JSON policy (hlddc_opt._json.jsonable)
    K = ho.examples.dc_motor().hlddc_note
    doc = to_json(K, metadata={"grid": np.arange(3), "bad": np.nan, "z": 1 + 2j})
    assert doc["metadata"] == {"grid": [0, 1, 2], "bad": None, "z": [1.0, 2.0]}
    json.dumps(doc, allow_nan=False)
    with pytest.raises(TypeError, match="metadata"):
        to_json(K, metadata=[1, 2])


def test_sos_dict_round_trip():
    form = to_sos(ho.examples.dc_motor().hlddc_note)
    again = SOSForm.from_dict(json.loads(json.dumps(form.to_dict())))
    assert_array_equal(again.sections, form.sections)
    assert again.integrator_section == form.integrator_section
    assert again.dt == form.dt


# --------------------------------------------------------------------------- bad input


def test_bad_arguments():
    K = ho.examples.dc_motor().hlddc_note
    with pytest.raises(ValueError, match="precision"):
        to_c(K, precision="half")
    for bad in ("1abc", "a-b", "int", "", "__x", "my name"):
        with pytest.raises(ValueError, match="name"):
            to_c(K, name=bad)
    with pytest.raises(TypeError, match="name"):
        to_c(K, name=3)
    with pytest.raises(ValueError, match="controller"):
        to_sos(ct.tf([1], [1, 1]))  # continuous
    with pytest.raises(TypeError, match="controller"):
        to_sos(np.ones(3))
    with pytest.raises(ValueError, match="controller"):
        to_sos(ct.tf([1, 0, 0], [1, 0.5], 0.1))  # improper
    with pytest.raises(ValueError, match="controller"):
        to_sos(ct.tf([[[1], [1]]], [[[1, 0.5], [1, 0.2]]], 0.1))  # not SISO
    with pytest.raises(ValueError, match="controller"):
        to_sos(ct.tf([1], np.poly([1.0, 1.0]), 0.1))  # double integrator
    with pytest.raises(ValueError, match="integrator_tol"):
        to_sos(K, integrator_tol=-1.0)
    with pytest.raises(ValueError, match="dtype"):
        simulate_sos(K, [1.0], dtype=np.int64)
    with pytest.raises(ValueError, match="signal"):
        simulate_sos(K, [1.0, np.nan])
    with pytest.raises(ValueError, match="signal"):
        simulate_sos(K, np.ones((2, 2)))
    with pytest.raises(ValueError, match="sections"):
        SOSForm(np.ones((2, 5)), 1.0, 0.1)
    with pytest.raises(ValueError, match="sections"):
        SOSForm(np.ones((1, 6)) * 2, 1.0, 0.1)
    with pytest.raises(ValueError, match="integrator_section"):
        SOSForm([[1, 0, 0, 1, 0.5, 0]], 1.0, 0.1, integrator_section=0)
    with pytest.raises(ValueError, match="dt"):
        SOSForm([[1, 0, 0, 1, 0.5, 0]], 1.0, -0.1)
    with pytest.raises(ValueError, match="form"):
        from_json(to_json(K), form="frd")
    with pytest.raises(ValueError, match="source"):
        from_json({"format": "other"})
    with pytest.raises(TypeError):
        to_sos(K, 1e-9)  # options are keyword-only


def test_bad_quantization_arguments():
    ex = ho.examples.dc_motor()
    K = ex.hlddc_note
    with pytest.raises(ValueError, match="forms"):
        quantization_check(K, ex.plant, forms=("df1",))
    with pytest.raises(ValueError, match="roundings"):
        quantization_check(K, ex.plant, roundings=("float16",))
    with pytest.raises(ValueError, match="roundings"):
        quantization_check(K, ex.plant, roundings=(0,))
    with pytest.raises(ValueError, match="sampling_time"):
        quantization_check(K, ex.plant, 0.5)
    with pytest.raises(ValueError, match="plant"):
        quantization_check(K, ho.discretize(ex.plant, 0.5))
    with pytest.raises(TypeError, match="plant"):
        quantization_check(K, "plant")


# --------------------------------------------------------------------------- C code


def test_c_source_content():
    K = ho.examples.flexible_transmission().hlddc_note
    form = to_sos(K)
    src = to_c(K, name="flex")
    for text in (
        "T = 0.02 s",
        "u_k = K(z) e_k",
        "direct form II transposed",
        "Precision      double",
        "typedef struct",
        "} flex_state;",
        "void flex_reset(flex_state *s);",
        "double flex_step(flex_state *s, double e);",
        "#ifndef FLEX_H",
    ):
        assert text in src
    assert "#include" not in src  # self-contained
    # every coefficient reads back exactly: 17 significant digits
    lits = re.findall(r"-?\d\.\d{16}e[+-]\d+", src)
    values = [float(s) for s in lits]
    coeffs = [form.gain, *form.sections[:, :3].ravel(), *form.sections[:, 4:].ravel()]
    assert values == coeffs
    src32 = to_c(K, precision="float", name="flex32")
    lits32 = re.findall(r"(-?\d\.\d{8}e[+-]\d+)f", src32)
    assert [np.float32(float(s)) for s in lits32] == [np.float32(c) for c in coeffs]
    assert "float flex32_step(flex32_state *s, float e);" in src32
    assert "double" not in src32.split("/* ---- interface")[1]


def test_c_template_is_package_data():
    # read through importlib.resources; installed by pyproject's package-data
    template = resources.files("hlddc_opt.export") / "templates" / "controller.c"
    assert template.is_file()
    assert "${name}_step" in template.read_text(encoding="utf-8")
    src = to_c(ho.examples.dc_motor().hlddc_note, name="motor")
    assert "$" not in src  # every placeholder filled in
    assert src.endswith("}\n")


def _compiler():
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler: neither `cc` nor `gcc` is on PATH")
    return cc


MAIN_C = """\
#include <stdio.h>
#include "{name}.c"

int main(void)
{{
    {name}_state s;
    double e;
    {name}_reset(&s);
    while (scanf("%lf", &e) == 1) {{
        printf("%.17g\\n", (double){name}_step(&s, ({real})e));
    }}
    return 0;
}}
"""
CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2"]


def _build(tmp_path, K, precision):
    cc = _compiler()
    name = f"ctrl_{precision}"
    write_c(K, tmp_path / f"{name}.c", precision=precision, name=name)
    (tmp_path / f"main_{name}.c").write_text(MAIN_C.format(name=name, real=precision))
    # the source compiles on its own, pedantic
    subprocess.run(
        [cc, *CFLAGS, "-pedantic", "-c", f"{name}.c", "-o", f"{name}.o"],
        cwd=tmp_path,
        check=True,
        capture_output=True,
        timeout=60,
    )
    exe = tmp_path / f"run_{name}"
    subprocess.run(
        [cc, *CFLAGS, "-o", str(exe), f"main_{name}.c"],
        cwd=tmp_path,
        check=True,
        capture_output=True,
        timeout=60,
    )
    return exe


def _run(exe, signal):
    text = "\n".join(repr(float(x)) for x in signal) + "\n"
    out = subprocess.run([str(exe)], input=text, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return np.array([float(v) for v in out.stdout.split()])


@pytest.mark.parametrize("which", ["flex_hlddc", "dc_hlddc"])
def test_c_code_matches_python(which, tmp_path):
    K = note_controller(which)
    form = to_sos(K)
    rng = np.random.default_rng(7)
    signals = [rng.choice([-1.0, 1.0], 1000), np.ones(1000)]
    exe64 = _build(tmp_path, K, "double")
    exe32 = _build(tmp_path, K, "float")
    for e in signals:
        u64 = simulate_sos(form, e)
        scale = np.max(np.abs(u64))
        c64 = _run(exe64, e)
        assert c64.shape == (1000,)
        assert np.max(np.abs(c64 - u64)) <= 1e-9
        c32 = _run(exe32, e)
        # float C code against the exact (double) answer, relative to the output scale
        assert np.max(np.abs(c32 - u64)) <= 1e-4 * scale
        # and against its float32 emulation (same operations, same order)
        u32 = simulate_sos(form, e, dtype=np.float32).astype(float)
        assert np.max(np.abs(c32 - u32)) <= 1e-6 * scale


# --------------------------------------------------------------------------- quantisation


def test_quantization_note_flex_printed():
    ex = ho.examples.flexible_transmission()
    rep = quantization_check(ex.hlddc_note, ex.plant, roundings=("float64", "4dec", 4))
    assert isinstance(rep, QuantizationReport)
    assert len(rep) == 6
    assert not rep.integrator  # its pole at 1.0002 is no integrator at tol 1e-9
    # as printed (4 decimals; rounding to 4 decimals changes nothing): |z| = 1.0002.
    # Reference: numpy.roots of the printed denominator gives 1.000210956501
    for rounding in ("float64", "4dec"):
        row = rep.row("tf", rounding)
        assert_allclose(row.max_pole_modulus, 1.000210956501, rtol=1e-9)
        assert not row.controller_stable
        assert row.stable  # the loop is stable nonetheless
    # 4 *significant* digits also round -1.4072 and 1.4678: the pole moves inside
    assert 0.999 < rep.row("tf", 4).max_pole_modulus < 1.0
    # the exact loop agrees with the sampled-data evaluation
    ev = ho.evaluate(ex.plant, ex.reference, ex.hlddc_note)
    assert_allclose(rep.nominal_spectral_radius, ev.spectral_radius, rtol=1e-9)
    assert_allclose(rep.row("tf", "float64").spectral_radius, ev.spectral_radius, rtol=1e-9)
    assert_allclose(rep.row("sos", "float64").spectral_radius, ev.spectral_radius, rtol=1e-9)
    json.dumps(rep.to_dict(), allow_nan=False)
    assert "UNSTABLE" not in rep.table()


def test_quantization_sos_keeps_integrator(flex_design):
    ex = ho.examples.flexible_transmission()
    K = flex_design.controller
    rep = quantization_check(K, ex.plant, roundings=("float64", "float32", 6, 4))
    assert rep.integrator
    for rounding in rep.roundings:
        row = rep.row("sos", rounding)
        assert row.integrator_pole == 1.0
        assert row.integrator_drift == 0.0
    sos32 = rep.row("sos", "float32")
    assert sos32.controller_stable
    assert sos32.max_pole_modulus < 1.0
    assert sos32.stable
    # in direct form the integrator leaves z = 1 once the coefficients are rounded
    assert abs(rep.row("tf", "float32").integrator_drift) > 1e-9
    assert abs(rep.row("tf", 4).integrator_drift) > 1e-5
    ev = ho.evaluate(ex.plant, ex.reference, K)
    assert_allclose(rep.nominal_spectral_radius, ev.spectral_radius, rtol=1e-9)


def test_quantization_random_stable_float32(rng):
    plant = ct.tf([1.0], [1.0, 1.0])
    for _ in range(5):
        K = random_controller(rng, 6, 1)
        rep = quantization_check(K, plant, forms=("sos",), roundings=("float32",))
        row = rep.rows[0]
        assert row.integrator_pole == 1.0
        assert row.max_pole_modulus < 1.0


def test_quantization_discrete_plant_with_feedthrough():
    # the sampler reads y(kT⁻): a discrete plant with D != 0 is not P_d⁻
    ex = ho.examples.dc_motor()
    biproper = ct.c2d(ct.ss(ct.tf([1.0, 2.0], [1.0, 1.0])), ex.sampling_time)
    with pytest.raises(ValueError, match="feedthrough"):
        quantization_check(ex.hlddc_note, biproper)


def test_quantization_discrete_plant_and_sampling_time():
    ex = ho.examples.dc_motor()
    K = ex.hlddc_note
    a = quantization_check(K, ex.plant)
    b = quantization_check(K, ho.discretize(ex.plant, ex.sampling_time), ex.sampling_time)
    for ra, rb in zip(a.rows, b.rows, strict=True):
        assert ra == rb
    ev = ho.evaluate(ex.plant, ex.reference, K)
    assert_allclose(a.nominal_spectral_radius, ev.spectral_radius, rtol=1e-9)
    assert a.roundings == ("float64", "float32", "6 sig", "4 sig")


# --------------------------------------------------------------------------- MIMO
def mimo_controller(rng, n=5, p=2, dt=0.5):
    """A 2 x 2 discrete controller: two integrators (PI channels) and a coupled stable
    part in random coordinates, a direct term."""
    pis = ct.append(*(ct.ss(ct.tf([1.2 + 0.3 * k, -1.0], [1, -1], dt)) for k in range(p)))
    poles = rng.uniform(-0.8, 0.9, n - p)
    t = rng.normal(size=(n - p, n - p))
    a = t @ np.diag(poles) @ np.linalg.inv(t)
    rest = ct.ss(a, rng.normal(size=(n - p, p)), rng.normal(size=(p, n - p)), np.zeros((p, p)), dt)
    return ct.parallel(pis, rest)


def _ss_close(a, b, rtol):
    z = np.exp(1j * THETA)
    ha, hb = a(z, squeeze=False), b(z, squeeze=False)
    return np.max(np.abs(ha - hb)) <= rtol * np.max(np.abs(hb))


def test_mimo_json_round_trip(rng, tmp_path):
    K = mimo_controller(rng)
    doc = to_json(K, name="tank", metadata={"T": 0.5})
    text = json.dumps(doc, allow_nan=False)
    assert doc["shape"] == [2, 2]
    assert doc["source"] == "ss"
    # state space only: the SISO forms are absent
    assert not {"transfer_function", "zpk", "sos", "difference_equation"} & set(doc)
    assert np.shape(doc["response"]["re"]) == (8, 2, 2)
    back = from_json(json.loads(text))
    assert isinstance(back, ct.StateSpace)
    assert back.dt == K.dt
    for m1, m2 in zip((back.A, back.B, back.C, back.D), (K.A, K.B, K.C, K.D), strict=True):
        assert_array_equal(m1, m2)  # 17 digits: exact
    path = write_json(K, tmp_path / "k.json")
    assert_array_equal(from_json(path, form="ss").A, K.A)
    for form in ("tf", "zpk", "sos"):
        with pytest.raises(ValueError, match="2x2 controller, exported as its state space only"):
            from_json(path, form=form)


def test_mimo_json_from_transfer_matrix_and_static_gain():
    dt = 0.1
    K = ct.tf(
        [[[1.0, -0.5], [0.2]], [[0.0], [2.0, -1.0]]], [[[1, -1], [1, -0.5]], [[1], [1, -1]]], dt
    )
    back = from_json(json.loads(json.dumps(to_json(K))))
    assert _ss_close(back, K, 1e-12)  # realised without slycot (conditioned_realization)
    G = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), [[1.0, 2.0], [3.0, 4.0]], dt)
    back = from_json(json.loads(json.dumps(to_json(G))))
    assert back.nstates == 0
    assert_array_equal(back.D, G.D)


def _tamper(doc, edit):
    d = json.loads(json.dumps(doc))
    edit(d)
    return d


def _scale_b(d):
    d["state_space"]["B"][0][0] *= 1 + 1e-6


def _scale_d(d):
    d["state_space"]["D"] = [[10 * x for x in r] for r in d["state_space"]["D"]]


MIMO_TAMPERED = {
    # name: (edit, message)
    "B entry moved by 1e-6": (_scale_b, r"the state space disagrees with the stored response"),
    "D scaled": (_scale_d, "disagrees with the stored response"),
    "stored response edited": (
        lambda d: d["response"]["im"][3][1].__setitem__(0, 0.5),
        "disagrees with the stored response",
    ),
    "row of A dropped": (
        lambda d: d["state_space"]["A"].pop(),
        r"`state_space.A` must have shape \(4, 4\) .* got \(4, 5\)",
    ),
    "C of the wrong width": (
        lambda d: [row.pop() for row in d["state_space"]["C"]],
        r"`state_space.C` must have shape \(2, 5\) .* got \(2, 4\)",
    ),
    "ragged C": (
        lambda d: d["state_space"]["C"][0].pop(),
        r"`state_space.C` must be a matrix of numbers",
    ),
    "null entry": (
        lambda d: d["state_space"]["A"][1].__setitem__(1, None),
        "`state_space.A` has non-finite values",
    ),
    "shape not a pair": (lambda d: d.__setitem__("shape", [2]), r"`shape` must be \[p, m\]"),
    "shape of booleans": (
        lambda d: d.__setitem__("shape", [True, 2]),
        r"`shape` must be \[p, m\]",
    ),
    "shape disagrees": (
        lambda d: d.__setitem__("shape", [3, 2]),
        r"`state_space.C` must have shape \(3, 5\)",
    ),
    "no response": (lambda d: d.pop("response"), r"lacks the key\(s\) \['response'\]"),
    "response of the wrong shape": (
        lambda d: d["response"].__setitem__("re", d["response"]["re"][:4]),
        r"`response.re` and `response.im` must have shape \(8, 2, 2\)",
    ),
    "dt zero": (lambda d: d.__setitem__("dt", 0), "`dt` must be a positive, finite number"),
    "version": (lambda d: d.__setitem__("version", 7), "unknown version 7"),
    "format": (lambda d: d.__setitem__("format", "other"), "not an hlddc_opt.controller document"),
}


@pytest.mark.parametrize("case", sorted(MIMO_TAMPERED))
def test_mimo_json_integrity(rng, case):
    doc = to_json(mimo_controller(rng))
    edit, match = MIMO_TAMPERED[case]
    with pytest.raises(ValueError, match=match) as info:
        from_json(_tamper(doc, edit))
    assert "\n" not in str(info.value)


def test_mimo_json_truncated_file(rng, tmp_path):
    path = write_json(mimo_controller(rng), tmp_path / "k.json")
    path.write_text(path.read_text()[:-200])
    with pytest.raises(ValueError, match="not valid JSON"):
        from_json(path)


def test_mimo_has_no_sos_forms(rng, tmp_path):
    K = mimo_controller(rng)
    for f in (to_sos, difference_equation):
        with pytest.raises(ValueError, match="exported as its state space"):
            f(K)
    with pytest.raises(ValueError, match="exported as its state space"):
        ho.export.write_sos_csv(K, tmp_path / "k.csv")


MAIN_SS_C = """\
#include <stdio.h>
#include "{name}.c"

int main(void)
{{
    {name}_state s;
    {real} e[{M}], u[{P}];
    double v;
    int i;
    {name}_reset(&s);
    for (;;) {{
        for (i = 0; i < {M}; ++i) {{
            if (scanf("%lf", &v) != 1) return 0;
            e[i] = ({real})v;
        }}
        {name}_step(&s, e, u);
        for (i = 0; i < {P}; ++i) printf("%.17g\\n", (double)u[i]);
    }}
}}
"""


def _build_ss(tmp_path, K, precision):
    cc = _compiler()
    name = f"mimo_{precision}"
    write_c(K, tmp_path / f"{name}.c", precision=precision, name=name)
    main = MAIN_SS_C.format(name=name, real=precision, M=K.ninputs, P=K.noutputs)
    (tmp_path / f"main_{name}.c").write_text(main)
    kw = {"cwd": tmp_path, "check": True, "capture_output": True, "timeout": 60}
    subprocess.run([cc, *CFLAGS, "-pedantic", "-c", f"{name}.c", "-o", f"{name}.o"], **kw)
    exe = tmp_path / f"run_{name}"
    subprocess.run([cc, *CFLAGS, "-o", str(exe), f"main_{name}.c"], **kw)
    return exe


def test_mimo_c_code_matches_python(rng, tmp_path):
    K = mimo_controller(rng)
    e = np.column_stack([rng.choice([-1.0, 1.0], 600), np.sin(np.arange(600) / 7.0)])
    # the same state space simulated by scipy (an independent implementation)
    _, u_ref, _ = sg.dlsim((K.A, K.B, K.C, K.D, K.dt), e)
    scale = np.max(np.abs(u_ref))
    for precision, tol in (("double", 1e-12), ("float", 1e-4)):
        exe = _build_ss(tmp_path, K, precision)
        u = _run(exe, e.ravel()).reshape(-1, 2)  # inputs row by row, outputs row by row
        assert u.shape == (600, 2)
        assert np.max(np.abs(u - u_ref)) <= tol * scale, precision
    src = to_c(K, name="mimo")
    assert "#define MIMO_N_STATES 5" in src
    assert "#define MIMO_N_INPUTS 2" in src
    assert "void mimo_step(mimo_state *s, const double e[MIMO_N_INPUTS]," in src
    assert "$" not in src


def test_mimo_c_static_gain(tmp_path):
    G = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), [[1.0, 2.0], [3.0, 4.0]], 0.1)
    exe = _build_ss(tmp_path, G, "double")
    e = np.array([[1.0, 0.0], [0.0, 1.0], [2.0, -1.0]])
    assert_allclose(_run(exe, e.ravel()).reshape(-1, 2), e @ G.D.T, rtol=0, atol=0)
    assert "a zero state: the controller is a static gain" in to_c(G)
