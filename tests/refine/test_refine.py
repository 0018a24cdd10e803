"""Refinement: fixed-order fits under explicit stability constraints."""

import warnings

import control as ct
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hlddc_opt as ho
from hlddc_opt.refine import fits_structure
from hlddc_opt.refine import nonlinear as nonlinear_mod
from hlddc_opt.refine.conic import ConicProgram, ConicSolution
from hlddc_opt.refine.convex import PartialFractions
from hlddc_opt.route import loewner_route

EXACT = {"aliasing": "auto", "reference_sampling": "zoh"}


@pytest.fixture(scope="module")
def dc_measured(dc):
    return dc.measured_data(1000)


@pytest.fixture(scope="module")
def dc_refined(dc, dc_measured):
    T = dc.sampling_time
    out = {}
    for kind, opts in (("note", {}), ("exact", EXACT)):
        for method in ("loewner", "convex", "nonlinear"):
            out[kind, method] = ho.design(
                dc_measured, dc.reference, T, order=2, method=method, grid=dc.omega, **opts
            )
    out["tustin"] = ho.tustin_baseline(dc.data_lddc, dc.reference, T)
    return out


def test_dc_motor_refinements_beat_loewner_at_the_same_weight(dc, dc_refined):
    for method in ("convex", "nonlinear"):
        res = dc_refined["note", method]
        ref = res.refinement
        # the starting point is the Loewner design of the same target
        j_loewner = ref.initial_objective
        assert ref.final_objective <= 0.9 * j_loewner
        ev = ho.evaluate(dc.plant, dc.reference, res.controller)
        assert ev.stable
        assert ev.overshoot <= 1.0
        poles = res.poles
        assert np.min(np.abs(poles - 1.0)) < 1e-12  # integrator exactly at 1
        free = poles[np.abs(poles - 1.0) > 1e-9]
        assert np.all(np.abs(free) <= 0.98 * (1 + 1e-9))


def test_nonlinear_warm_started_from_convex_is_no_worse(dc_refined):
    for kind in ("note", "exact"):
        c = dc_refined[kind, "convex"].refinement.final_objective
        n = dc_refined[kind, "nonlinear"].refinement.final_objective
        assert n <= c * (1 + 1e-9)


def test_aliasing_aware_design_beats_tustin(dc, dc_refined):
    ise_t = ho.evaluate(dc.plant, dc.reference, dc_refined["tustin"]).ise
    for method in ("loewner", "convex", "nonlinear"):
        ev = ho.evaluate(dc.plant, dc.reference, dc_refined["exact", method].controller)
        assert ev.stable
        assert ev.ise <= 0.1 * ise_t
        assert ev.overshoot <= 0.5


def test_guarantees_are_reported(dc_refined):
    ref = dc_refined["exact", "convex"].refinement
    assert "verified" in ref.guarantees["controller_poles"]
    assert "verified a posteriori" in ref.guarantees["loop"]
    assert ref.loop_check.stable
    assert ref.loop_check.modulus_margin >= 0.5 * 0.95
    assert ref.status == "converged"
    assert ref.solver == "CLARABEL"
    assert dc_refined["exact", "nonlinear"].refinement.solver == "CLARABEL+IPOPT"


@pytest.mark.slow
def test_flexible_transmission_refinements_no_worse_than_loewner(flex):
    T = flex.sampling_time
    data = flex.measured_data(2000)
    designs = {
        m: ho.design(data, flex.reference, T, order=8, method=m, grid=flex.omega, **EXACT)
        for m in ("loewner", "convex", "nonlinear")
    }
    ev = {m: ho.evaluate(flex.plant, flex.reference, r.controller) for m, r in designs.items()}
    ise = {m: e.ise for m, e in ev.items()}
    for m in ("convex", "nonlinear"):
        assert ho.evaluate(flex.plant, flex.reference, designs[m].controller).stable
        assert ise[m] <= ise["loewner"]
        free = designs[m].poles[np.abs(designs[m].poles - 1) > 1e-9]
        assert np.all(np.abs(free) <= designs[m].refinement.stability_radius * (1 + 1e-9))


@pytest.mark.slow
def test_results_are_reproducible(dc, dc_measured):
    T = dc.sampling_time
    a = ho.design(dc_measured, dc.reference, T, order=2, method="convex", grid=dc.omega, **EXACT)
    b = ho.design(dc_measured, dc.reference, T, order=2, method="convex", grid=dc.omega, **EXACT)
    np.testing.assert_array_equal(a.controller.num[0][0], b.controller.num[0][0])
    np.testing.assert_array_equal(a.controller.den[0][0], b.controller.den[0][0])


# ------------------------------------------------------------ property tests
def _target_from(poles, zeros, gain, T, n=60):
    K = ct.zpk(zeros, poles, gain, T)
    w = np.linspace(0.02, 0.97, n) * np.pi / T
    return ho.FrequencyData.from_model(K, w)


@settings(
    max_examples=12,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    r1=st.floats(0.3, 1.15),
    r2=st.floats(0.0, 1.1),
    angle=st.floats(0.1, 3.0),
    zero=st.floats(-0.9, 0.9),
    radius=st.sampled_from([0.9, 0.95, 0.98]),
)
def test_controller_pole_constraint_holds_on_random_targets(r1, r2, angle, zero, radius):
    """Targets whose best fit wants poles on or beyond the circle: the constraint holds."""
    T = 0.1
    poles = [r1 * np.exp(1j * angle), r1 * np.exp(-1j * angle), r2]
    target = _target_from(poles, [zero, 0.5], 1.0, T)
    init = loewner_route(target, 3, tol=1e-10).system
    proj = ho.stable_projection(init, keep_marginal=False).system
    if proj.nstates == 0:
        proj = ct.ss(ct.tf([1.0], [1.0, 0.0], T))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ho.RefinementWarning)
        res = ho.refine.refine(
            target, proj, order=3, method="convex", integrator=False, stability_radius=radius
        )
    assert np.all(np.abs(res.poles) <= radius * (1 + 1e-9))
    # never worse than an admissible start (right structure, poles inside the radius)
    if fits_structure(proj, res.structure) and np.all(np.abs(ct.poles(proj)) <= radius):
        scale = float(np.sum(res.weights**2 * np.abs(target.siso) ** 2))
        assert res.final_objective <= res.initial_objective * (1 + 1e-9) + 1e-14 * scale


def test_partial_fraction_basis_is_orthonormal():
    # input-normal form: A Aᵀ + b bᵀ = I, and the basis functions are orthonormal on the
    # circle (checked by quadrature)
    basis = PartialFractions(np.array([0.97, 0.5 + 0.3j, 0.5 - 0.3j, -0.2, 0.96]))
    np.testing.assert_allclose(
        basis.A @ basis.A.T + np.outer(basis.b, basis.b), np.eye(5), atol=1e-9
    )
    z = np.exp(2j * np.pi * (np.arange(20000) + 0.5) / 20000)
    phi = basis.values(z)
    gram = (phi.conj().T @ phi).real / z.size
    np.testing.assert_allclose(gram, np.eye(5), atol=1e-6)


# ------------------------------------------------------------- structure
@pytest.mark.slow
def test_structure_options(dc, dc_measured):
    T = dc.sampling_time
    sp = ho.design(
        dc_measured,
        dc.reference,
        T,
        order=2,
        method="convex",
        grid=dc.omega,
        strictly_proper=True,
        **EXACT,
    )
    assert abs(sp.controller.num[0][0][0]) < 1e-14 or len(sp.controller.num[0][0]) < 3
    assert abs(np.asarray(sp.system.D)[0, 0]) < 1e-12
    no_int = ho.design(
        dc_measured,
        dc.reference,
        T,
        order=2,
        method="convex",
        grid=dc.omega,
        integrator=False,
        **EXACT,
    )
    assert np.min(np.abs(no_int.poles - 1.0)) > 1e-6
    assert ho.needs_integrator(dc.reference, dc_measured)


def test_model_matching_objective_and_weight(dc, dc_measured):
    T = dc.sampling_time
    for opts in ({"objective": "model_matching"}, {"weight": "model_matching"}):
        res = ho.design(
            dc_measured, dc.reference, T, order=2, method="convex", grid=dc.omega, **EXACT, **opts
        )
        assert res.refinement.final_objective <= res.refinement.initial_objective
        assert ho.evaluate(dc.plant, dc.reference, res.controller).stable


# ----------------------------------------------------------- errors, warnings
def test_refinement_option_errors(dc, dc_measured):
    T = dc.sampling_time
    common = {"grid": dc.omega}
    for bad, match in (
        ({"integrator": "yes"}, "integrator"),
        ({"stability_radius": 1.0}, "stability_radius"),
        ({"objective": "ise"}, "objective"),
        ({"weight": "log"}, "weight"),
        ({"weight": np.ones(3)}, "weight"),
        ({"modulus_margin": 1.5}, "modulus_margin"),
        ({"max_iter": 0}, "max_iter"),
    ):
        with pytest.raises(ValueError, match=match):
            ho.design(dc_measured, dc.reference, T, order=2, method="convex", **common, **bad)
    with pytest.raises(TypeError, match="unexpected keyword"):
        ho.design(
            dc_measured, dc.reference, T, order=2, method="convex", stability_radiuss=0.9, **common
        )


@pytest.mark.slow
def test_no_stabilising_controller_is_an_error(dc, dc_measured):
    # issue 9: a failing candidate is skipped (reason recorded) and the small-gain
    # integral controller is the fallback central; the error comes only when no
    # candidate at all stabilises the loop (here: a plant declared unstable, which
    # neither the given controller nor a small gain stabilises)
    T = dc.sampling_time
    target = ho.ideal_discrete(dc_measured, dc.reference, T, grid=dc.omega)
    bad = ct.tf([40.0], [1.0, -1.0], T)  # destabilises the loop (rho > 1)
    res = ho.refine.refine(target, bad, order=2, plant=dc_measured, centrals=[("bad", bad)])
    assert res.central == "low gain"
    assert res.central_failures[0][0] == "bad"
    assert "not stable" in res.central_failures[0][1]
    assert ho.evaluate(dc.plant, dc.reference, res.controller).stable

    def broken() -> ct.TransferFunction:
        raise ValueError("plant response is zero (singular) at omega = 56.5 rad/s")

    res = ho.refine.refine(
        target, bad, order=2, plant=dc_measured, centrals=[("tustin", broken), ("bad", bad)]
    )
    assert [f[0] for f in res.central_failures] == ["tustin", "bad"]
    assert "singular" in res.central_failures[0][1]
    declared = dc_measured.with_response(dc_measured.siso, unstable_poles=1)
    with pytest.raises(
        ho.RefinementError, match=r"no controller stabilises.*bad: loop not stable"
    ):
        ho.refine.refine(target, bad, order=2, plant=declared, centrals=[("bad", bad)])


def test_failed_convex_solve_raises(dc, dc_measured, monkeypatch):
    def fail(self, options=None):
        return ConicSolution(None, "infeasible", 0.0)

    monkeypatch.setattr(ConicProgram, "solve", fail)
    with pytest.raises(ho.RefinementError, match="infeasible"):
        ho.design(
            dc_measured, dc.reference, dc.sampling_time, order=2, method="convex", grid=dc.omega
        )


@pytest.mark.slow
def test_failed_ipopt_solve_keeps_the_convex_result(dc, dc_measured, monkeypatch):
    real = nonlinear_mod.solve_nonlinear

    def failing(*args, **kwargs):
        out = real(*args, **kwargs)
        out.status = "Infeasible_Problem_Detected"
        return out

    monkeypatch.setattr(nonlinear_mod, "solve_nonlinear", failing)
    # issue 9: one failed solver does not abort the design; the verified convex
    # result is returned, with a warning and the failure in the status
    with pytest.warns(ho.RefinementWarning, match="IPOPT failed"):
        res = ho.design(
            dc_measured, dc.reference, dc.sampling_time, order=2, method="nonlinear", grid=dc.omega
        )
    convex = ho.design(
        dc_measured, dc.reference, dc.sampling_time, order=2, method="convex", grid=dc.omega
    )
    assert "Infeasible_Problem_Detected (convex result kept)" in res.refinement.status
    np.testing.assert_allclose(res.controller.num[0][0], convex.controller.num[0][0], rtol=1e-12)


@pytest.mark.slow
def test_early_stops_warn(dc, dc_measured):
    T = dc.sampling_time
    with pytest.warns(ho.RefinementWarning, match="max_iter"):
        ho.design(
            dc_measured, dc.reference, T, order=2, method="convex", grid=dc.omega, max_iter=1
        )
    with pytest.warns(ho.RefinementWarning, match="IPOPT stopped early"):
        ho.design(
            dc_measured,
            dc.reference,
            T,
            order=2,
            method="nonlinear",
            grid=dc.omega,
            solver_options={"max_iter": 1, "acceptable_iter": 0, "tol": 1e-14},
        )


def test_data_below_nyquist_warn_that_the_loop_guarantee_is_approximate(dc):
    with pytest.warns(ho.LoopGuaranteeWarning, match="approximate"):
        res = ho.design(
            dc.data, dc.reference, dc.sampling_time, order=2, method="convex", target="note"
        )
    assert res.refinement.guarantees["loop"].startswith("approximate")


def test_ipopt_iteration_limit_on_a_stationary_objective_is_convergence():
    # the last 100 objective values within 1e-7 relative: converged in value
    flat = {"return_status": "Maximum_Iterations_Exceeded",
            "iterations": {"obj": list(1.0 + 1e-9 * np.sin(np.arange(300)))}}  # fmt: skip
    assert nonlinear_mod.ipopt_status(flat) == "Stationary_Objective"
    assert "Stationary_Objective" in nonlinear_mod.ACCEPTED
    moving = {"return_status": "Maximum_Iterations_Exceeded",
              "iterations": {"obj": list(np.linspace(2.0, 1.0, 300))}}  # fmt: skip
    assert nonlinear_mod.ipopt_status(moving) == "Maximum_Iterations_Exceeded"
    assert nonlinear_mod.ipopt_status({"return_status": "Solve_Succeeded"}) == "Solve_Succeeded"


def test_an_exact_start_is_not_iterated(dc, dc_measured):
    """An admissible start that meets the target to the rounding level (objective below
    EXACT_START of the zero controller's) is returned without a program solved; a start
    1 % off is iterated as before."""
    from hlddc_opt.refine.driver import EXACT_START

    T = dc.sampling_time
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        k0 = ho.design(dc_measured, dc.reference, T, order=2, method="loewner").controller
    w = dc.omega[dc.omega < np.pi / T]
    target = ho.FrequencyData(w, np.asarray(k0(np.exp(1j * w * T))).ravel(), T)
    with pytest.warns(ho.RefinementWarning, match="did not improve.*exact to the rounding level"):
        res = ho.refine.refine(target, k0, order=2, plant=dc_measured)
    assert res.iterations == 0
    assert res.history == []
    assert res.initial_objective <= EXACT_START * np.sum(np.abs(target.siso) ** 2)
    np.testing.assert_allclose(
        np.asarray(res.system(np.exp(1j * w * T))).ravel(), target.siso, rtol=1e-9
    )
    assert res.loop_check.stable
    # judged independently: the exact sampled-data loop of the true model
    assert ho.evaluate(dc.plant, dc.reference, res.system).stable
    off = target.with_response(target.siso * 1.01)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        moved = ho.refine.refine(off, k0, order=2, plant=dc_measured)
    assert moved.iterations > 0
    assert moved.final_objective < moved.initial_objective
