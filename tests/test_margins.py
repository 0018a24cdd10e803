"""Margins of the sampled-data loop (issue 20, item 4), judged against independent tools.

References: python-control's ``stability_margins`` on the loop built from the true
models (``P_d⁻`` from ``ct.c2d`` with the feedthrough moved by a sample, times the
controller); the exact closed-loop spectral radius with a fractional input delay
(state space, :func:`hlddc_opt.loop_spectral_radius`, itself checked against
:func:`hlddc_opt.closed_loop`); the modified z-transform in closed form; a direct
search over the complex perturbation disc for the MIMO disk margin.
"""

import json
import warnings

import control as ct
import matplotlib as mpl
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho
from hlddc_opt._json import dumps
from hlddc_opt.loop import loop_grid
from hlddc_opt.loop_margins import mu_upper_bound

#: agreement with python-control on the same loop (the issue's 1e-3, with room)
PC_RTOL = 1e-3
#: a delay margin is confirmed this close below (stable) and above (unstable)
DELAY_RTOL = 1e-3

s = ct.tf("s")


# ----------------------------------------------------------------------- loops
def _loops() -> dict:
    """name -> (continuous plant, discrete controller); all stable loops."""
    dc, fx = ho.examples.dc_motor(), ho.examples.flexible_transmission()
    T = 0.1
    return {
        "dc motor, Tustin": (dc.plant, dc.tustin_note),
        "dc motor, HLDDC": (dc.plant, dc.hlddc_note),
        "flexible transmission, HLDDC": (fx.plant, fx.hlddc_note),  # biproper
        "integrating": (1 / (s * (s + 1)), ct.tf([2.0, -1.8], [1, -0.5], 0.2)),
        "lightly damped": (1 / (s**2 + 0.1 * s + 1), ct.tf([0.105, -0.1], [1, -1], T)),
        # three phase crossovers: a lower gain margin inside the band, an upper one
        "conditionally stable": (
            1 / (s * (s + 1)),
            16 * ct.tf(np.polymul([1, -0.8], [1, -0.8]), [1, -1, 0], T),
        ),
    }


LOOPS = _loops()


def _pd_minus_pc(plant: ct.TransferFunction, T: float) -> ct.TransferFunction:
    """``P_d⁻ = c2d(P) − P∞ (1 − z⁻¹)`` with python-control alone (module convention)."""
    pd = ct.c2d(plant, T, "zoh")
    num, den = (np.trim_zeros(np.atleast_1d(x[0][0]), "f") for x in (plant.num, plant.den))
    if num.size < den.size:
        return pd
    p_inf = float(num[0] / den[0])
    return pd - p_inf * ct.tf([1, -1], [1, 0], T)


def _stability_margins(loop: ct.TransferFunction, returnall: bool = False) -> tuple:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its fall-back to the FRD method warns
        return ct.stability_margins(loop, returnall=returnall)


@pytest.fixture(scope="module")
def model_margins():
    return {name: ho.margins(P, K) for name, (P, K) in LOOPS.items()}


# ------------------------------------------------------------- python-control
@pytest.mark.parametrize("name", list(LOOPS))
def test_margins_agree_with_python_control(name, model_margins):
    P, K = LOOPS[name]
    T = float(K.dt)
    mg = model_margins[name]
    loop = _pd_minus_pc(P, T) * K
    gms, pms, _, wpcs, wgcs, _ = _stability_margins(loop, returnall=True)
    assert mg.stable
    # every crossing python-control finds is one of ours; it reports spurious ones
    # where |L| > 1e6 near ω = 0 with integrators (phase −180° ± 1e-3°; the exact
    # loop does not cross there), and a gain of ~0 for the indentation at infinity
    ours = np.array(mg.phase_crossovers)
    for g, w in zip(gms, wpcs, strict=True):
        if g > 1e-6:
            k = np.argmin(np.abs(ours[:, 1] / g - 1))
            assert_allclose(ours[k], [w, g], rtol=PC_RTOL, atol=1e-9)
    # it misses the crossing at π/T (it stops below); ours against the model there
    if ours[-1, 0] == np.pi / T:
        assert_allclose(ours[-1, 1], -1 / np.real(loop(-1.0)), rtol=1e-9)
    gm, pm, sm, wpc, wgc, wms = _stability_margins(loop)
    if gm > 1e-6:  # its choice: the crossing closest to 1 in |log g|
        cands = [(mg.gain_margin, mg.gain_margin_frequency),
                 (mg.lower_gain_margin, mg.lower_gain_margin_frequency)]  # fmt: skip
        pick = [c for c in cands if c[0] == gm or abs(c[0] / gm - 1) < PC_RTOL]
        assert pick, (gm, cands)
        assert_allclose(pick[0][1], wpc, rtol=PC_RTOL, atol=1e-9)
    assert_allclose(sorted(x for _, x in mg.gain_crossovers), sorted(pms), rtol=PC_RTOL)
    assert_allclose(sorted(w for w, _ in mg.gain_crossovers), sorted(wgcs), rtol=PC_RTOL)
    assert_allclose(mg.phase_margin, pm, rtol=PC_RTOL)
    assert_allclose(mg.phase_margin_frequency, wgc, rtol=PC_RTOL)
    # (its discrete modulus margin is a local search, on an interpolated FRD when it
    # falls back to one: on the lightly damped loop 2e-5 below the true minimum)
    assert_allclose(mg.modulus_margin, sm, rtol=PC_RTOL)
    assert_allclose(mg.modulus_margin_frequency, wms, rtol=1e-2)  # a flat minimum


def test_lower_gain_margin_is_the_stable_gain_range(model_margins):
    # the exact closed loop decides: k L is stable strictly inside (lower, upper)
    P, K = LOOPS["conditionally stable"]
    mg = model_margins["conditionally stable"]
    assert 0 < mg.lower_gain_margin < 1 < mg.gain_margin < np.inf
    assert 0 < mg.lower_gain_margin_frequency < mg.gain_margin_frequency
    assert len(mg.phase_crossovers) == 3  # inside the band twice, and at Nyquist
    for g, stable in [
        (mg.lower_gain_margin * (1 - PC_RTOL), False),
        (mg.lower_gain_margin * (1 + PC_RTOL), True),
        (mg.gain_margin * (1 - PC_RTOL), True),
        (mg.gain_margin * (1 + PC_RTOL), False),
    ]:
        assert (ho.loop_spectral_radius(P, g * K) < 1) == stable, g


def test_gain_margin_at_nyquist_and_at_zero():
    # the ends of the band are real-axis crossings: the note's HLDDC loop crosses at
    # π/T (python-control finds no crossing there); an unstable plant at ω = 0
    dc = ho.examples.dc_motor()
    mg = ho.margins(dc.plant, dc.hlddc_note, delay=False)
    assert_allclose(mg.gain_margin_frequency, np.pi / dc.sampling_time, rtol=1e-12)
    k = mg.gain_margin
    assert ho.loop_spectral_radius(dc.plant, k * (1 - 1e-6) * dc.hlddc_note) < 1
    assert ho.loop_spectral_radius(dc.plant, k * (1 + 1e-6) * dc.hlddc_note) > 1
    P, K = 1 / (s - 1), ct.tf([3.0], [1], 0.1)
    mu = ho.margins(P, K)
    gm, *_ = _stability_margins(_pd_minus_pc(P, 0.1) * K)
    assert mu.stable
    assert mu.lower_gain_margin_frequency == 0.0
    assert_allclose(mu.lower_gain_margin, gm, rtol=1e-9)  # 1/3: K P(0) = 1 at the edge
    assert ho.loop_spectral_radius(P, K * mu.gain_margin * (1 + 1e-6)) > 1


# --------------------------------------------------------------- delay margin
@pytest.mark.parametrize("name", list(LOOPS))
def test_delay_margin_is_confirmed_by_the_exact_delayed_loop(name, model_margins):
    P, K = LOOPS[name]
    tau = model_margins[name].delay_margin
    assert 0 < tau < np.inf
    assert ho.loop_spectral_radius(P, K, input_delay=tau * (1 - DELAY_RTOL)) < 1
    assert ho.loop_spectral_radius(P, K, input_delay=tau * (1 + DELAY_RTOL)) > 1


def test_delay_margin_is_not_the_phase_margin_formula(model_margins):
    # DC motor at T = 0.9: the alias terms move the delay margin by 2 %
    mg = model_margins["dc motor, HLDDC"]
    assert mg.delay_margin > 1.01 * mg.delay_margin_estimate
    assert_allclose(mg.delay_margin_frequency, mg.phase_margin_frequency, rtol=0.02)


def test_delay_margin_at_a_feedthrough_jump():
    # a biproper plant: the sampler sees the feedthrough one sample later from τ = 2T
    # on, and the loop loses stability there without 1 + L passing through 0
    P, K = (0.5 * s + 10) / (s + 10), ct.tf([1.2], [1], 0.1)
    mg = ho.margins(P, K)
    assert_allclose(mg.delay_margin, 0.2, rtol=1e-12)
    assert np.isnan(mg.delay_margin_frequency)
    assert any("feedthrough" in r for r in mg.reasons)
    assert ho.loop_spectral_radius(P, K, input_delay=0.2 * (1 - 1e-9)) < 0.9
    assert ho.loop_spectral_radius(P, K, input_delay=0.2) > 1


# ------------------------------------------------------------- data vs model
@pytest.mark.slow
@pytest.mark.parametrize("name", ["dc motor, HLDDC", "flexible transmission, HLDDC"])
def test_data_and_model_agree(name, model_margins):
    P, K = LOOPS[name]
    data = ho.FrequencyData.from_model(P, np.logspace(-2, 4, 2000))
    md, mg = ho.margins(data, K), model_margins[name]
    assert md.source == "continuous data"
    for field in (
        "gain_margin", "gain_margin_frequency", "phase_margin", "phase_margin_frequency",
        "modulus_margin", "disk_margin", "delay_margin", "delay_margin_frequency",
    ):  # fmt: skip
        assert_allclose(getattr(md, field), getattr(mg, field), rtol=1e-6, err_msg=field)
    assert ho.loop_spectral_radius(P, K, input_delay=md.delay_margin * (1 - 1e-5)) < 1
    assert ho.loop_spectral_radius(P, K, input_delay=md.delay_margin * (1 + 1e-5)) > 1


@pytest.mark.slow
def test_irrational_delay_data():
    # e^{-s}/(s+1) at T = 0.5: the exact loop is z^-2 c2d(1/(s+1)) K; data on a
    # uniform grid to 320 times Nyquist (the alias tail of a delay decays as 1/k)
    T, G = 0.5, 1 / (s + 1)
    K = ct.tf([0.45, -0.3], [1, -1], T)
    w = np.r_[np.logspace(-3, -1, 100, endpoint=False), np.arange(0.1, 2000.0, 0.05)]
    data = ho.FrequencyData.from_model(lambda x: np.exp(-x) / (x + 1), w)
    mg = ho.margins(data, K)
    exact = ct.c2d(G, T, "zoh") * ct.tf([1], [1, 0, 0], T) * K
    gm, pm, sm, *_ = _stability_margins(exact)
    assert_allclose([mg.gain_margin, mg.phase_margin, mg.modulus_margin], [gm, pm, sm], rtol=1e-3)
    tau = mg.delay_margin  # on top of the plant's own 1 s
    assert ho.loop_spectral_radius(G, K, input_delay=1 + tau * (1 - DELAY_RTOL)) < 1
    assert ho.loop_spectral_radius(G, K, input_delay=1 + tau * (1 + DELAY_RTOL)) > 1


def test_unstable_plant_from_data():
    P, K = 1 / (s - 1), ct.tf([3.0], [1], 0.1)
    w = np.logspace(-3, np.log10(50 * np.pi / 0.1), 1500)
    data = ho.FrequencyData(w, ho.FrequencyData.from_model(P, w).response, unstable_poles=1)
    md, mg = ho.margins(data, K), ho.margins(P, K)
    assert md.stable
    assert_allclose(md.gain_margin, mg.gain_margin, rtol=1e-6)
    assert_allclose(md.delay_margin, mg.delay_margin, rtol=1e-6)
    with pytest.warns(ho.UnstableLoopWarning):  # undeclared, the count is wrong
        bad = ho.margins(ho.FrequencyData(w, data.response), K, delay=False)
    assert not bad.stable


def test_discrete_data_and_models():
    dc = ho.examples.dc_motor()
    T, K = dc.sampling_time, dc.hlddc_note
    pd_model = ho.discretize(dc.plant, T)
    mg = ho.margins(dc.plant, K)
    for plant in (pd_model, ho.FrequencyData.from_model(pd_model, loop_grid(T, 1e-4))):
        md = ho.margins(plant, K)
        assert md.source.startswith("discrete")
        assert_allclose(md.phase_margin, mg.phase_margin, rtol=1e-6)
        assert_allclose(md.gain_margin, mg.gain_margin, rtol=1e-6)
        # nothing known between the samples: the phase-margin formula, said so
        assert_allclose(md.delay_margin, mg.delay_margin_estimate, rtol=1e-6)
        assert md.approximate
        assert any("between the samples" in r for r in md.reasons)


def test_unstable_loop_warns():
    dc = ho.examples.dc_motor()
    K = 10 * dc.hlddc_note
    assert ho.loop_spectral_radius(dc.plant, K) > 1
    with pytest.warns(ho.UnstableLoopWarning, match="not stable"):
        mg = ho.margins(dc.plant, K)
    assert not mg.stable
    assert mg.disk_margin == 0
    assert mg.delay_margin == 0
    # the crossing at Nyquist, now left of −1: a tenth of the nominal gain margin
    nominal = ho.margins(dc.plant, dc.hlddc_note, delay=False)
    assert_allclose(mg.lower_gain_margin, nominal.gain_margin / 10, rtol=1e-9)


# ----------------------------------------------------------------------- MIMO
PI = ct.tf([1.05, -1.0], [1, -1], 1.0)


def _tank_controller(g=(1.0, 1.0)) -> ct.StateSpace:
    """Diagonal PI of the quadruple tank, channel j scaled by ``g[j]``."""
    return ct.append(ct.ss(g[0] * PI), ct.ss(g[1] * PI))


@pytest.fixture(scope="module")
def tank():
    return ho.examples.quadruple_tank().plant, _tank_controller()


@pytest.fixture(scope="module")
def tank_margins(tank):
    return ho.margins(*tank)


def _disc_search(m: np.ndarray) -> float:
    """``1/μ`` of a 2 × 2 ``M`` for diagonal complex ``Δ`` by direct search: the smallest
    ``max(|δ₁|, |δ₂|)`` with ``det(I + M Δ) = 0``, ``δ₂`` solved for each ``δ₁`` on a polar
    grid of the disc (independent of the D-scaling)."""
    r = np.linspace(0.0, 3.0, 1501)[:, None]
    th = np.linspace(0.0, 2 * np.pi, 1440, endpoint=False)[None, :]
    d1 = r * np.exp(1j * th)
    det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    d2 = -(1 + m[0, 0] * d1) / (m[1, 1] + det * d1)
    return float(np.min(np.maximum(np.abs(d1), np.abs(d2))))


@pytest.mark.slow
def test_mimo_disk_margin_against_a_direct_search(tank, tank_margins):
    P, K = tank
    mg = tank_margins
    Pd = ho.discretize(P, 1.0)
    w = mg.disk_margin_frequency * np.linspace(0.9, 1.1, 21)
    alphas = []
    for wk in w:
        z = np.exp(1j * wk)
        li = np.asarray(K(z)) @ np.asarray(Pd(z))
        m = np.linalg.inv(np.eye(2) + li) @ li - 0.5 * np.eye(2)  # (T − S)/2
        alphas.append(_disc_search(m))
    assert_allclose(mg.disk_margin, min(alphas), rtol=1e-3)
    assert mg.full_disk_margin <= mg.disk_margin * (1 + 1e-9)
    lo, hi = mg.disk_gain_range
    assert 0 < lo < 1 < hi
    # the guarantee, judged by the exact closed loop: gains inside the range at once
    for g in [(lo * 1.01, lo * 1.01), (hi * 0.99, hi * 0.99), (lo * 1.01, hi * 0.99)]:
        assert ho.loop_spectral_radius(P, _tank_controller(g)) < 1, g


@pytest.mark.slow
def test_mimo_loop_at_a_time_margins(tank, tank_margins):
    P, K = tank
    mg = tank_margins
    assert np.isnan(mg.gain_margin)
    assert len(mg.loop_at_a_time) == 2
    for j, sub in enumerate(mg.loop_at_a_time):
        assert sub.channel == j
        assert sub.stable
        for f, stable in [(1 - 1e-4, True), (1 + 1e-4, False)]:
            g = np.ones(2)
            g[j] = sub.gain_margin * f
            assert (ho.loop_spectral_radius(P, _tank_controller(g)) < 1) == stable
        tau = np.zeros(2)
        tau[j] = sub.delay_margin
        assert ho.loop_spectral_radius(P, K, input_delay=tau * (1 - DELAY_RTOL)) < 1
        assert ho.loop_spectral_radius(P, K, input_delay=tau * (1 + DELAY_RTOL)) > 1
    # one delay on both inputs
    tau = mg.delay_margin
    assert tau < min(sub.delay_margin for sub in mg.loop_at_a_time)
    assert ho.loop_spectral_radius(P, K, input_delay=tau * (1 - DELAY_RTOL)) < 1
    assert ho.loop_spectral_radius(P, K, input_delay=tau * (1 + DELAY_RTOL)) > 1


@pytest.mark.slow
def test_mimo_from_data(tank, tank_margins):
    _P, K = tank
    md = ho.margins(ho.examples.quadruple_tank().measured_data(600), K, delay=False)
    for f in ("modulus_margin", "disk_margin", "full_disk_margin"):
        assert_allclose(getattr(md, f), getattr(tank_margins, f), rtol=1e-4, err_msg=f)
    for a, b in zip(md.loop_at_a_time, tank_margins.loop_at_a_time, strict=True):
        assert_allclose(a.gain_margin, b.gain_margin, rtol=1e-4)
        assert_allclose(a.phase_margin, b.phase_margin, rtol=1e-4)


def test_mu_upper_bound():
    rng = np.random.default_rng(20261221)
    # rank one M = u v^T: μ over diagonal complex Δ is Σ |u_i v_i| (p = 2 and 3)
    for p in (2, 3):
        u = rng.normal(size=p) + 1j * rng.normal(size=p)
        v = rng.normal(size=p) + 1j * rng.normal(size=p)
        got = mu_upper_bound(np.outer(u, v)[None])[0]
        assert_allclose(got, np.sum(np.abs(u * v)), rtol=1e-6)
    m = rng.normal(size=(5, 2, 2)) + 1j * rng.normal(size=(5, 2, 2))
    mu = mu_upper_bound(m)
    assert np.all(mu <= np.linalg.svd(m, compute_uv=False)[:, 0] * (1 + 1e-12))
    assert_allclose(1 / mu[0], _disc_search(m[0]), rtol=2e-3)


# ------------------------------------------------- discretize with input delay
@pytest.mark.parametrize("tau", [0.0, 0.03, 0.1, 0.25, 0.3])
def test_discretize_input_delay_is_the_modified_z_transform(tau):
    # 1/(s + a), τ = (d + f)T: (Γ_b z + Γ_a) / (z (z − e^{−aT})) z^{−d}, closed form
    a, T = 2.0, 0.1
    d, f = divmod(round(tau / T * 1e9), 10**9)
    f /= 1e9
    gb = (1 - np.exp(-a * (1 - f) * T)) / a
    ga = (np.exp(-a * (1 - f) * T) - np.exp(-a * T)) / a
    z = np.exp(1j * np.linspace(0.1, 3.1, 9))
    exact = (gb * z + ga) / (z * (z - np.exp(-a * T))) * z ** (-d)
    got = np.asarray(ho.discretize(ct.tf([1], [1, a]), T, input_delay=tau)(z))
    assert_allclose(got, exact, rtol=1e-12)


def test_discretize_input_delay_against_the_aliasing_sum():
    # the flexible transmission (biproper): Σ_k (P − P∞)(jω_k) e^{−jω_kτ} R(jω_k) +
    # P∞ z^{−(⌊τ/T⌋+1)}, summed from the model over |k| <= 20000 (fractional delays)
    fx = ho.examples.flexible_transmission()
    T, p_inf = 0.02, 0.03616
    w = np.array([1.0, 30.0, 120.0])
    k = np.arange(-20000, 20001)
    W = w[:, None] + k[None, :] * 2 * np.pi / T
    vals = np.asarray(fx.plant(1j * W.ravel())).reshape(W.shape) - p_inf
    z = np.exp(1j * w * T)
    for tau in (0.013, 0.047):
        total = (vals * np.exp(-1j * W * tau) * ho.holder(1j * W, T)).sum(axis=1)
        total += p_inf * z ** (-(int(tau / T) + 1))
        got = np.asarray(ho.discretize(fx.plant, T, input_delay=tau)(z))
        assert_allclose(got, total, rtol=1e-8)


def test_discretize_per_input_delays_and_the_independent_closed_loop(tank):
    P, K = tank
    pd = ho.discretize(P, 1.0, input_delay=[2.5, 0.0])
    z = np.exp(1j * np.array([0.01, 0.3]))
    one = ho.discretize(P[:, 0], 1.0, input_delay=2.5)
    two = ho.discretize(P[:, 1], 1.0)
    assert_allclose(np.asarray(pd(z))[:, 0], np.asarray(one(z))[:, 0], rtol=1e-12)
    assert_allclose(np.asarray(pd(z))[:, 1], np.asarray(two(z))[:, 0], rtol=1e-12)
    rho = np.max(np.abs(ho.closed_loop(pd, K).poles))
    assert_allclose(ho.loop_spectral_radius(P, K, input_delay=[2.5, 0.0]), rho, rtol=1e-10)
    # no delay: the plain P_d⁻, bit for bit
    fx = ho.examples.flexible_transmission()
    a, b = ho.discretize(fx.plant, 0.02), ho.discretize(fx.plant, 0.02, input_delay=0.0)
    assert np.array_equal(a.A, b.A)
    assert np.array_equal(a.C, b.C)


def test_discrete_plant_with_whole_sample_delays():
    dc = ho.examples.dc_motor()
    T, K = dc.sampling_time, dc.hlddc_note
    cont = ho.loop_spectral_radius(dc.plant, K, input_delay=2 * T)
    disc = ho.loop_spectral_radius(ho.discretize(dc.plant, T), K, input_delay=2 * T)
    assert_allclose(disc, cont, rtol=1e-10)
    with pytest.raises(ValueError, match="whole number of periods"):
        ho.loop_spectral_radius(ho.discretize(dc.plant, T), K, input_delay=0.5 * T)


# ------------------------------------------------------------ result and input
@pytest.mark.slow
def test_result_is_plain_data(model_margins, tank_margins):
    for mg in (model_margins["dc motor, HLDDC"], tank_margins):
        d = json.loads(dumps(mg.to_dict()))
        assert d["stable"] is True
        assert d["sampling_time"] == mg.sampling_time
        assert d["delay_margin"] == pytest.approx(mg.delay_margin)
        text = str(mg)
        assert "delay margin" in text
        assert "disk margin" in text
    d = tank_margins.to_dict()
    assert d["gain_margin"] is None
    assert len(d["loop_at_a_time"]) == 2
    assert "gain margin" in str(tank_margins)  # the channels have theirs


def test_bad_input_names_the_argument():
    dc = ho.examples.dc_motor()
    K = dc.hlddc_note
    with pytest.raises(TypeError, match="`data`"):
        ho.margins(np.ones(5), K)
    with pytest.raises(ValueError, match="`controller`"):
        ho.margins(dc.plant, dc.ideal_note)
    with pytest.raises(ValueError, match="`controller` must be 2x2"):
        ho.margins(ho.examples.quadruple_tank().plant, ct.ss(K))
    with pytest.raises(ValueError, match=r"`data`.*sampling"):
        ho.margins(ho.discretize(dc.plant, 0.5), K)
    with pytest.raises(ValueError, match="square"):
        ho.margins(
            ct.tf([[[1], [1]]], [[[1, 1], [1, 2]]]),
            ct.tf([[[1.0]], [[1.0]]], [[[1.0]], [[1.0]]], 0.9),
        )
    with pytest.raises(ValueError, match="`n`"):
        ho.margins(dc.plant, K, n=4)
    with pytest.raises(ValueError, match="`rtol`"):
        ho.margins(dc.plant, K, rtol=2.0)
    with pytest.raises(ValueError, match="`max_delay`"):
        ho.margins(dc.plant, K, max_delay=-1.0)
    with pytest.raises(ValueError, match="`feedthrough`"):
        ho.margins(dc.plant, K, feedthrough=0.1)
    with pytest.raises(ValueError, match="`input_delay`"):
        ho.discretize(dc.plant, 0.9, input_delay=-0.1)
    with pytest.raises(ValueError, match=r"`input_delay`.*one delay per input"):
        ho.loop_spectral_radius(dc.plant, K, input_delay=[0.1, 0.2])
    with pytest.raises(TypeError, match="`plant`"):
        ho.loop_spectral_radius(dc.measured_data(50), K)


@pytest.mark.slow
def test_margins_figure_draws(model_margins, tank_margins):
    mpl.use("Agg")
    from hlddc_opt.report.figures import margins_figure

    loops = [(n, model_margins[n]) for n in ("dc motor, Tustin", "dc motor, HLDDC")]
    w = np.logspace(-6, np.log10(np.pi / 0.9), 2000)
    fig = margins_figure(
        loops, weights={"S": ct.tf([1, 0.2], [1.5, 0.1]), "KS": lambda x: 0.05 + 0 * x}
    )
    ax_n, ax_s, _ax_ks, ax_t = fig.axes
    # the circle of each loop: radius modulus_margin around −1, touched by the curve
    circle = ax_n.get_lines()[2].get_xydata()
    assert_allclose(np.hypot(circle[:, 0] + 1, circle[:, 1]), loops[0][1].modulus_margin)
    assert len(ax_s.get_lines()) >= 3
    assert "bound" in ax_s.get_title()
    assert "bound" not in ax_t.get_title()
    fig = margins_figure(tank_margins, weights={"T": 0.5 * np.ones(tank_margins.omega.size)})
    assert len(fig.axes) == 4
    with pytest.raises(ValueError, match="weights"):
        margins_figure(tank_margins, weights={"T": np.ones(3)})
    with pytest.raises(TypeError, match="Margins"):
        margins_figure([w])


@pytest.mark.slow
def test_the_delay_margin_does_not_depend_on_where_the_data_start():
    # data from 0.1 rad/s leave the band below them undecided: the count of the delayed
    # loop, not the verdict, says where the delay margin is (was 0.38 s, i.e. 19T)
    ex = ho.examples.flexible_transmission()
    w = np.logspace(-1, np.log10(10 * np.pi / ex.sampling_time), 2000)
    data = ho.FrequencyData.from_model(ex.plant, w)
    exact = ho.margins(ex.plant, ex.hlddc_note).delay_margin
    assert ho.margins(data, ex.hlddc_note).delay_margin == pytest.approx(exact, rel=1e-6)
    assert ho.loop_spectral_radius(ex.plant, ex.hlddc_note, input_delay=0.999 * exact) < 1
    assert ho.loop_spectral_radius(ex.plant, ex.hlddc_note, input_delay=1.001 * exact) > 1
