"""State-space responses: the modal sum and the solves it stands in for."""

import numpy as np
import pytest

from hlddc_opt import realization as rl


def _direct(a, b, c, d, pts):
    """``D + C (xI − A)⁻¹ B`` one point at a time (numpy's dense solve)."""
    n = a.shape[0]
    return np.stack([d + c @ np.linalg.solve(x * np.eye(n) - a, b) for x in pts], axis=-1)


@pytest.mark.parametrize(("n", "m", "p"), [(1, 1, 1), (2, 1, 1), (8, 1, 1), (6, 2, 2), (20, 1, 3)])
def test_response_matches_direct_solves(n, m, p):
    rng = np.random.default_rng(n * 100 + m * 10 + p)
    a = rng.standard_normal((n, n))
    a *= 0.95 / np.max(np.abs(np.linalg.eigvals(a)))
    b, c, d = rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))
    pts = np.exp(1j * np.linspace(1e-3, np.pi, 300))
    got = rl.state_space_response(a, b, c, d, pts)
    want = _direct(a, b, c, d, pts)
    assert got.shape == (p, m, pts.size)
    assert np.max(np.abs(got - want) / np.abs(want)) < 1e-9


def test_modal_sum_is_taken_for_a_well_conditioned_matrix():
    a = np.diag([0.5, -0.3, 0.9])
    b, c = np.ones((3, 1)), np.ones((1, 3))
    pts = np.exp(1j * np.linspace(0.1, 3.0, 50))
    modal = rl._modal_response(a, b, c, pts)
    assert modal is not None
    want = (1 / (pts - 0.5) + 1 / (pts + 0.3) + 1 / (pts - 0.9))[None, None, :]
    np.testing.assert_allclose(modal, want, rtol=1e-13)


def test_defective_matrix_falls_back_to_the_solves():
    # a Jordan block: the eigenvectors are parallel, the modal sum is refused
    a = np.array([[0.4, 1.0, 0.0], [0.0, 0.4, 1.0], [0.0, 0.0, 0.4]])
    b, c, d = np.array([[0.0], [0.0], [1.0]]), np.array([[1.0, 0.0, 0.0]]), np.zeros((1, 1))
    pts = np.exp(1j * np.linspace(0.1, 3.0, 50))
    assert rl._modal_response(a, b, c, pts) is None
    got = rl.state_space_response(a, b, c, d, pts)
    np.testing.assert_allclose(got[0, 0], 1 / (pts - 0.4) ** 3, rtol=1e-12)


def test_a_response_that_cancels_falls_back():
    # two nearly equal poles with opposite residues: the terms cancel, the bound refuses
    eps = 1e-9
    a = np.diag([0.5, 0.5 + eps])
    b, c = np.ones((2, 1)), np.array([[1.0, -1.0]])
    pts = np.exp(1j * np.linspace(0.1, 3.0, 20))
    assert rl._modal_response(a, b, c, pts) is None
    got = rl.state_space_response(a, b, c, np.zeros((1, 1)), pts)
    want = 1 / (pts - 0.5) - 1 / (pts - 0.5 - eps)
    np.testing.assert_allclose(got[0, 0], want, rtol=1e-6)


def test_point_at_a_pole_still_raises():
    a = np.diag([0.5, 1.0])
    with pytest.raises(np.linalg.LinAlgError):
        rl.state_space_response(a, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)), [1.0])
