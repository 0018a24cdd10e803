"""The 2 × 2 test plant of the MIMO tests: Johansson's quadruple tank as printed (P−),
a diagonal reference 1/(1 + τs)² and a sampling period, shared by the test modules."""

import control as ct
import numpy as np

T = 5.0
TAU = 30.0  # reference time constant (s)
G_TF = ct.tf(
    [[[2.6], [1.5]], [[1.4], [2.8]]],
    [[[62, 1], np.polymul([23, 1], [62, 1])], [np.polymul([30, 1], [90, 1]), [90, 1]]],
)
M_TF = ct.tf(
    [[[1.0], [0.0]], [[0.0], [1.0]]],
    [[[TAU**2, 2 * TAU, 1.0], [1.0]], [[1.0], [TAU**2, 2 * TAU, 1.0]]],
)


def tank_state_space() -> ct.StateSpace:
    """The four levels: x1 (lower left), x2 (lower right), x3, x4 (upper); y = [x1, x2]."""
    a = np.array([
        [-1 / 62, 0.0, 1 / 62, 0.0],
        [0.0, -1 / 90, 0.0, 1 / 90],
        [0.0, 0.0, -1 / 23, 0.0],
        [0.0, 0.0, 0.0, -1 / 30],
    ])  # fmt: skip
    b = np.array([[2.6 / 62, 0.0], [0.0, 2.8 / 90], [0.0, 1.5 / 23], [1.4 / 30, 0.0]])
    c = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
    return ct.ss(a, b, c, np.zeros((2, 2)))
