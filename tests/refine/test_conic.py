"""The conic programs given to Clarabel directly, against the same programs in cvxpy."""

import cvxpy as cp
import numpy as np
import pytest

from hlddc_opt.refine import conic
from hlddc_opt.refine.conic import ConicProgram, svec

# Clarabel through cvxpy with the same tolerances (an independent assembly of the cones)
TOL = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-10}


def _random_program(rng, n=6, m_lin=30, m_soc=25, lazy=False):
    c = rng.standard_normal(n)
    G = rng.standard_normal((m_lin, n))
    h = G @ np.zeros(n) - 1.0 - rng.random(m_lin)  # y = 0 strictly feasible
    S = rng.standard_normal((m_soc, 3, n)) * 0.3
    rest = rng.standard_normal((m_soc, 2))
    s0 = np.column_stack([0.1 + np.linalg.norm(rest, axis=1), rest])  # y = 0 inside
    prog = ConicProgram(n)
    prog.least_squares(c)
    prog.nonneg(G, h, lazy=lazy)
    # (S y + s0) in the cone: G y − h with h = −s0
    prog.soc(S.reshape(-1, n), -s0.ravel(), 3, lazy=lazy)
    y = cp.Variable(n)
    cons = [G @ y >= h]
    for i in range(m_soc):
        expr = S[i] @ y + s0[i]
        cons.append(cp.SOC(expr[0], expr[1:]))
    ref = cp.Problem(cp.Minimize(cp.sum_squares(y - c)), cons)
    ref.solve(solver=cp.CLARABEL, **TOL)
    return prog, y.value


@pytest.mark.parametrize("lazy", [False, True])
def test_linear_and_second_order_cones_against_cvxpy(rng, lazy):
    for _ in range(5):
        prog, ref = _random_program(rng, lazy=lazy)
        sol = prog.solve()
        assert sol.status == "optimal"
        np.testing.assert_allclose(sol.y, ref, atol=1e-6)


def test_lazy_cones_are_added_until_none_is_violated(rng, monkeypatch):
    # a relaxation with a strictly convex objective: the cutting-plane solution is the
    # full program's, whatever the first selection of cones
    monkeypatch.setattr(conic, "LAZY_STRIDE", 50)
    prog, ref = _random_program(rng, m_lin=200, m_soc=100, lazy=True)
    sol = prog.solve()
    np.testing.assert_allclose(sol.y, ref, atol=1e-6)
    for blk in prog._blocks:
        assert np.min(blk.slack(sol.y)) > -1e-7


def test_semidefinite_cones_against_cvxpy(rng):
    n, k, m = 4, 3, 6
    c = rng.standard_normal(n)
    mats = rng.standard_normal((m, n, k, k))
    mats = (mats + np.swapaxes(mats, -1, -2)) / 2
    base = np.stack([np.eye(k) * 3.0] * m)
    r, col, sq = svec(k)
    prog = ConicProgram(n)
    prog.least_squares(c)
    # X(y) = base + Σ y_j mats_j ⪰ 0, as G y − h
    G = np.moveaxis(mats[:, :, r, col], 1, -1) * sq[None, :, None]
    prog.psd(G.reshape(-1, n), -(base[:, r, col] * sq).ravel(), k)
    sol = prog.solve()
    y = cp.Variable(n)
    cons = [base[i] + sum(y[j] * mats[i, j] for j in range(n)) >> 0 for i in range(m)]
    cp.Problem(cp.Minimize(cp.sum_squares(y - c)), cons).solve(solver=cp.CLARABEL, **TOL)
    assert sol.status == "optimal"
    np.testing.assert_allclose(sol.y, y.value, atol=1e-6)


def test_infeasible_and_bad_input():
    prog = ConicProgram(1)
    prog.least_squares([0.0])
    prog.nonneg(np.array([[1.0], [-1.0]]), np.array([1.0, 0.0]))  # y >= 1 and y <= 0
    sol = prog.solve()
    assert sol.y is None
    assert sol.status.startswith("infeasible")
    with pytest.raises(ValueError, match="columns"):
        prog.nonneg(np.ones((2, 3)), np.zeros(2))
    with pytest.raises(ValueError, match="cones"):
        prog.soc(np.ones((4, 1)), np.zeros(4), 3)
    with pytest.raises(TypeError, match="setting"):
        prog.solve({"no_such_setting": 1})
