"""The nonlinear route's program built once per structure and re-solved (issue 21).

The data of IPOPT's program are CasADi parameters: a design whose program has the
structure and data shapes of a recent one re-solves that program. Checked: a re-solve
on other data gives bitwise the design of a fresh build (the data do reach it), the
parameters change no rounding against the data as constants of the graph, and a
program in use is not shared.
"""

import casadi as ca
import numpy as np
import pytest
from tank_model import G_TF, M_TF, T

import hlddc_opt as ho
from hlddc_opt._memo import Kept
from hlddc_opt.refine import ipopt
from hlddc_opt.refine import mimo_nonlinear as mnl
from hlddc_opt.refine import nonlinear as nl


def _noisy(dc, seed: int, n: int = 400) -> ho.FrequencyData:
    data = dc.measured_data(n)
    rng = np.random.default_rng(seed)
    e = rng.standard_normal(data.nfreq) + 1j * rng.standard_normal(data.nfreq)
    return data.with_response(data.siso * (1 + 0.01 * e))


@pytest.fixture
def builds(monkeypatch):
    """Count the programs built; start from an empty cache."""
    monkeypatch.setattr(ipopt, "_PROGRAMS", Kept(ipopt.CACHE_SIZE))
    count = {"n": 0}
    real = nl._program

    def counting(*args, **kwargs):
        count["n"] += 1
        return real(*args, **kwargs)

    monkeypatch.setattr(nl, "_program", counting)
    return count


def _design(dc, data, **kw):
    return ho.design(data, dc.reference, dc.sampling_time, order=2, method="nonlinear", **kw)


def _coefficients(res) -> np.ndarray:
    tf = res.controller
    return np.concatenate([tf.num[0][0], tf.den[0][0]])


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["tracking", "interpolation"])
def test_a_program_is_re_solved_on_new_data_as_a_fresh_build(dc, builds, objective):
    first = _design(dc, _noisy(dc, 1), objective=objective)
    assert builds["n"] == 1
    second = _design(dc, _noisy(dc, 2), objective=objective)
    assert builds["n"] == 1  # the same structure and shapes: re-solved
    ipopt._PROGRAMS.clear()
    fresh = _design(dc, _noisy(dc, 2), objective=objective)
    assert builds["n"] == 2
    np.testing.assert_array_equal(_coefficients(second), _coefficients(fresh))
    assert not np.array_equal(_coefficients(first), _coefficients(second))
    assert second.refinement.status == fresh.refinement.status


@pytest.mark.slow
def test_another_structure_or_option_builds_another_program(dc, builds):
    data = _noisy(dc, 1)
    _design(dc, data)
    _design(dc, data, parametrization="polar")
    _design(dc, data, solver_options={"max_iter": 400})
    assert builds["n"] == 3
    assert len(ipopt._PROGRAMS) == 3


def _first_solve(monkeypatch, module, design) -> tuple:
    """The arguments of the first ``module.solve_nonlinear`` call of `design()`."""
    seen = []
    real = module.solve_nonlinear

    def spy(*args, **kwargs):
        seen.append((args, kwargs))
        return real(*args, **kwargs)

    monkeypatch.setattr(module, "solve_nonlinear", spy)
    design()
    monkeypatch.undo()
    return seen[0]


def _program_functions(dc, monkeypatch, constants: bool, **kw) -> dict:
    """IPOPT's functions (objective, gradient, constraints' Jacobian, Lagrangian's
    Hessian) at the start of a DC motor design; `constants`: every data array a
    constant of the graph instead of a parameter."""
    (problem, start), kwargs = _first_solve(
        monkeypatch, nl, lambda: _design(dc, dc.measured_data(300), **kw)
    )
    if constants:
        monkeypatch.setattr(ipopt.ProgramData, "_fixed", lambda self, v: v.size > 0)
    x0 = nl.structure_parameters(start, problem.structure)
    den = nl._Denominator(problem.structure.split(x0)[1], problem.stability_radius, "reflection")
    nlp = nl._NLP(problem, x0, den)
    stride = kwargs["loop_stride"]
    nlp.add_loop(
        start, problem.loop_points(stride), problem.loop_values(stride), kwargs["modulus_margin"]
    )
    program = nl._program(nlp, "exact", ipopt.ipopt_options(None))
    x = den.p0 if nlp.varpro else np.concatenate([nlp.y0, den.p0])
    out = _evaluate(program, x, nlp.data.vector(), nlp.lbg.size, constants)
    monkeypatch.undo()
    return out


def _evaluate(program, x, p, ng: int, constants: bool) -> dict:
    """IPOPT's functions of `program` at `x`."""
    assert (p.size == 0) == constants
    lam_g = np.linspace(0.1, 1.0, ng)
    out = {}
    for name in ("nlp_f", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l"):
        f = program.solver.get_function(name)
        args = {"x": x, "p": p, "lam_f": 1.0, "lam_g": lam_g}
        res = f.call({k: v for k, v in args.items() if k in f.name_in()})
        out.update({f"{name}:{k}": np.asarray(ca.densify(v)) for k, v in res.items()})
    return out


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["tracking", "interpolation"])
def test_parameters_change_no_rounding(dc, monkeypatch, objective):
    # the tracking objective's a = 1: as a parameter, the sums of the derivatives
    # would be taken in another order (CasADi simplifies a constant 1 away)
    param = _program_functions(dc, monkeypatch, False, objective=objective)
    const = _program_functions(dc, monkeypatch, True, objective=objective)
    assert param.keys() == const.keys()
    for key in param:
        np.testing.assert_array_equal(param[key], const[key], err_msg=key)


@pytest.fixture(scope="module")
def tank_data():
    return ho.FrequencyData.from_model(G_TF, np.logspace(-4, np.log10(40 * np.pi / T), 400))


def _tank_design(data):
    return ho.design(data, M_TF, T, order=4, method="nonlinear")


def _state_space(res) -> list:
    k = res.controller
    return [np.asarray(m) for m in (k.A, k.B, k.C, k.D)]


@pytest.mark.slow
def test_a_mimo_program_is_re_solved_on_new_data_as_a_fresh_build(tank_data, monkeypatch):
    monkeypatch.setattr(ipopt, "_PROGRAMS", Kept(ipopt.CACHE_SIZE))
    builds = []
    real = ipopt.Program.__init__

    def counting(self, *args, **kwargs):
        builds.append(args[0])
        real(self, *args, **kwargs)

    monkeypatch.setattr(ipopt.Program, "__init__", counting)
    first = _tank_design(tank_data)
    other = tank_data.with_response(tank_data.response * 1.02)  # the gains 2 % up
    second = _tank_design(other)
    assert builds == ["hlddc_mimo"]  # the same structure and shapes: re-solved
    ipopt._PROGRAMS.clear()
    fresh = _tank_design(other)
    assert builds == ["hlddc_mimo"] * 2
    for a, b in zip(_state_space(second), _state_space(fresh), strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(_state_space(first)[2], _state_space(second)[2])


@pytest.mark.slow
def test_mimo_parameters_change_no_rounding(tank_data, monkeypatch):
    (problem, start), kwargs = _first_solve(monkeypatch, mnl, lambda: _tank_design(tank_data))
    out = {}
    for constants in (False, True):
        if constants:
            monkeypatch.setattr(ipopt.ProgramData, "_fixed", lambda self, v: v.size > 0)
        nlp = mnl._NLP(problem, start)
        stride = kwargs["loop_stride"]
        nlp.add_loop(
            problem.loop_points(stride), problem.loop_values(stride), kwargs["modulus_margin"]
        )
        params = nlp.build()
        p = ca.vertcat(*[ca.vec(s) for s in params]) if params else ca.MX(0, 1)
        program = ipopt.Program("t", nlp.x, nlp.objective, nlp.g, p, ipopt.ipopt_options(None))
        out[constants] = _evaluate(program, nlp.x0, nlp.data.vector(), nlp.lbg.size, constants)
        monkeypatch.undo()
    for key in out[False]:
        np.testing.assert_array_equal(out[False][key], out[True][key], err_msg=key)


def test_a_program_in_use_is_not_shared(monkeypatch):
    monkeypatch.setattr(ipopt, "_PROGRAMS", Kept(ipopt.CACHE_SIZE))
    made = []

    def build():
        x = ca.MX.sym("x")
        made.append(ipopt.Program("t", x, (x - 1) ** 2, ca.MX(0, 1), ca.MX(0, 1), {}))
        return made[-1]

    first, held = ipopt.cached("k", build)
    assert held
    assert len(made) == 1
    other, held2 = ipopt.cached("k", build)  # in use: a fresh one, not kept
    assert other is not first
    assert not held2
    assert len(made) == 2
    first.lock.release()
    again, held3 = ipopt.cached("k", build)
    assert again is first
    assert held3
    again.lock.release()
    x, stats, _ = again.solve(
        np.zeros(1), np.zeros(0), -np.inf * np.ones(1), np.inf * np.ones(1), np.zeros(0)
    )
    np.testing.assert_allclose(x, [1.0], atol=1e-8)
    assert stats["return_status"] == "Solve_Succeeded"
