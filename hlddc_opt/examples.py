"""The note's two examples, DC motor and flexible transmission, and a MIMO one.

Each example carries the plant and reference models, the sampling period, the
frequency grids used in the note, and the controllers printed in the note
(Tustin discretisation of L-DDC and the HLDDC controller) for comparison. The
multivariable example, Johansson's quadruple-tank process
(:func:`quadruple_tank`), is not in the note: it has no printed controllers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import NDArray

from . import defaults
from .data import FrequencyData

__all__ = [
    "QUADRUPLE_TANK_PARAMETERS",
    "Example",
    "dc_motor",
    "flexible_transmission",
    "quadruple_tank",
]


@dataclass(frozen=True, eq=False)
class Example:
    """A design case: the note's two, and the quadruple tank.

    Attributes
    ----------
    name : str
    plant : control.TransferFunction
        Continuous plant P(s), SISO or square p × p.
    reference : control.TransferFunction
        Continuous reference model M(s), of the plant's shape.
    sampling_time : float
        Sampling period T (s).
    omega : ndarray
        The note's hybrid design grid (rad/s), below ``0.95 π/T``.
    omega_lddc : ndarray
        Grid of the continuous L-DDC design (rad/s), for the Tustin baseline.
    tustin_note : control.TransferFunction or None
        ``K_d^{tus}`` as printed in the note (dt = T); None for an example that is
        not the note's (the quadruple tank). The printed rounding moves
        poles: the DC motor's integrator sits at ``z = 1.00039``; the flexible
        transmission's has lost its integrator (pole at 0.99725, step settling at
        0.955).
    hlddc_note : control.TransferFunction or None
        ``K_d`` of Algorithm 1 as printed in the note (dt = T), or None. The flexible
        transmission's has a pole at ``|z| = 1.00021`` (4 decimals, direct form);
        its loop is still stable.
    ideal_note : control.TransferFunction or None
        ``K*`` as printed in the note, when it is.
    measured_band : tuple of float
        A band a user would measure, well beyond Nyquist (rad/s).
    description : str
        One line on the case.
    periods : tuple of float
        Sampling periods (s) to compare the designs at (a sweep, a benchmark);
        empty for the note's examples, designed at `sampling_time` only.
    """

    name: str
    plant: ct.TransferFunction = field(repr=False)
    reference: ct.TransferFunction = field(repr=False)
    sampling_time: float
    omega: NDArray = field(repr=False)
    omega_lddc: NDArray = field(repr=False)
    tustin_note: ct.TransferFunction | None = field(repr=False, default=None)
    hlddc_note: ct.TransferFunction | None = field(repr=False, default=None)
    ideal_note: ct.TransferFunction | None = field(repr=False, default=None)
    measured_band: tuple[float, float] = (1e-2, 1e4)
    description: str = ""
    periods: tuple[float, ...] = field(repr=False, default=())

    @property
    def data(self) -> FrequencyData:
        """Plant data on the hybrid design grid ``omega``."""
        return FrequencyData.from_model(self.plant, self.omega)

    @property
    def data_lddc(self) -> FrequencyData:
        """Plant data on the continuous L-DDC grid ``omega_lddc``."""
        return FrequencyData.from_model(self.plant, self.omega_lddc)

    def measured_data(self, n: int = 2000) -> FrequencyData:
        """Plant data as a user measures them: `n` log-spaced points over ``measured_band``."""
        lo, hi = self.measured_band
        return FrequencyData.from_model(self.plant, np.logspace(np.log10(lo), np.log10(hi), n))

    def hybrid_grid(self, sampling_time: float, n: int | None = None) -> NDArray:
        """The note's target grid rule at another period: ``n`` log points in
        ``[omega[0], 0.95 π/T]``."""
        n = self.omega.size if n is None else int(n)
        top = defaults.TARGET_BAND * np.pi / sampling_time
        return np.logspace(np.log10(self.omega[0]), np.log10(top), n)


def dc_motor() -> Example:
    """The note's DC motor, T = 0.9 s.

    ``P(s) = 0.01/(0.005s² + 0.06s + 0.1001)``, ``M(s) = 1/(s² + 2s + 1)``;
    L-DDC on 100 log-spaced points in [0.1, 10³] rad/s, HLDDC on 50 log-spaced
    points in [0.1, 0.95 ω_N].
    """
    T = 0.9
    wn = np.pi / T
    return Example(
        name="dc-motor",
        plant=ct.tf([0.01], [0.005, 0.06, 0.1001]),
        reference=ct.tf([1.0], [1.0, 2.0, 1.0]),
        sampling_time=T,
        omega=np.logspace(-1, np.log10(defaults.TARGET_BAND * wn), 50),
        omega_lddc=np.logspace(-1, 3, 100),
        tustin_note=ct.tf([2.751, 1.607, -0.09104], [1.0, -1.053, 0.05263], T),
        hlddc_note=ct.tf([4.244, 3.945, 0.2366], [1.0, -0.1295, -0.8705], T),
        ideal_note=ct.tf([0.5, 6.0, 10.01], [1.0, 2.0, 0.0]),
        measured_band=(1e-2, 1e4),
        description="DC motor of the note, fully damped second-order reference",
    )


def flexible_transmission() -> Example:
    """The note's flexible transmission, T = 0.02 s.

    ``P(s) = 0.03616 (s − 140.5)(s − 40)³ / ((s² + 1.071s + 157.9)(s² + 3.172s + 1936))``,
    non-minimum phase and biproper, with the pre-treated reference of the note.
    The note does not print its grids; here L-DDC uses 200 log-spaced points in
    [0.1, 10³] rad/s and HLDDC 200 log-spaced points in [0.1, 0.95 ω_N].
    """
    T = 0.02
    wn = np.pi / T
    plant = ct.tf(
        0.03616 * np.poly([140.5, 40.0, 40.0, 40.0]),
        np.polymul([1.0, 1.071, 157.9], [1.0, 3.172, 1936.0]),
    )
    num_m = 100 * np.polymul(np.poly([140.6, 37.39]), [1.0, -82.6, 1710.0])
    den_m = np.polymul(np.poly([-10.0, -10.0, -37.39, -140.6]), [1.0, 82.6, 1710.0])
    num_tus = [0.0436, -0.0949, 0.0163, 0.1412, -0.1515, 0.0049, 0.0837, -0.0504, 0.0091]
    den_tus = [1.0, -3.6971, 5.6519, -4.5649, 2.0349, -0.4463, 0.0039, 0.0216, -0.0039]
    num_hl = [0.1035, -0.0949, -0.1132, 0.1837, -0.0076, -0.1134, 0.0292, 0.0339, 0.0033]
    den_hl = [1.0, -0.8853, -1.4072, 1.4678, 0.4101, -0.6735, 0.0455, 0.0637, -0.0212]
    return Example(
        name="flexible-transmission",
        plant=plant,
        reference=ct.tf(num_m, den_m),
        sampling_time=T,
        omega=np.logspace(-1, np.log10(defaults.TARGET_BAND * wn), 200),
        omega_lddc=np.logspace(-1, 3, 200),
        tustin_note=ct.tf(num_tus, den_tus, T),
        hlddc_note=ct.tf(num_hl, den_hl, T),
        measured_band=(1e-2, 1e4),
        description="flexible transmission of the note (non-minimum phase, biproper)",
    )


#: Johansson (2000), Table I and the minimum-phase operating point P− of Table II:
#: tank areas A_i (cm²), outlet areas a_i (cm²), levels h_i⁰ (cm); pump gains k_j
#: (cm³/(V s)), valve settings γ_j, level-sensor gain kc (V/cm), g (cm/s²).
QUADRUPLE_TANK_PARAMETERS = {
    "A": (28.0, 32.0, 28.0, 32.0),
    "a": (0.071, 0.057, 0.071, 0.057),
    "h0": (12.4, 12.7, 1.8, 1.4),
    "k": (3.33, 3.35),
    "gamma": (0.70, 0.60),
    "kc": 0.50,
    "g": 981.0,
}


def _tank_transfer_matrix(par: dict) -> ct.TransferFunction:
    """Johansson's linearised G(s) (eq. 3 of the paper) from the physical parameters."""
    A, a, h0 = (np.asarray(par[k], dtype=float) for k in ("A", "a", "h0"))
    (k1, k2), (g1, g2), kc = par["k"], par["gamma"], par["kc"]
    T = A / a * np.sqrt(2.0 * h0 / par["g"])  # T_i = (A_i/a_i) √(2 h_i⁰/g)
    c1, c2 = T[0] * k1 * kc / A[0], T[1] * k2 * kc / A[1]

    def lag(*taus: float) -> list[float]:
        """Coefficients of Π (1 + s τ), highest power first."""
        return list(np.poly(-1.0 / np.asarray(taus)) * np.prod(taus))

    num = [[[g1 * c1], [(1 - g2) * c1]], [[(1 - g1) * c2], [g2 * c2]]]
    den = [[lag(T[0]), lag(T[2], T[0])], [lag(T[3], T[1]), lag(T[1])]]
    return ct.tf(num, den)


def quadruple_tank() -> Example:
    """Johansson's quadruple-tank process at its minimum-phase operating point P−, T = 1 s.

    K. H. Johansson, "The quadruple-tank process: a multivariable laboratory
    process with an adjustable zero", IEEE Trans. Control Systems Technology
    8(3), 2000. Two pumps (voltages u₁, u₂) feed four tanks through two valves
    (γ₁ = 0.70, γ₂ = 0.60); the outputs are the levels of the two lower tanks
    (sensor voltages y₁, y₂). The 2 × 2 transfer matrix is built from the paper's
    parameters (:data:`QUADRUPLE_TANK_PARAMETERS`), linearised at
    h⁰ = (12.4, 12.7, 1.8, 1.4) cm: ``T_i = (A_i/a_i) √(2 h_i⁰/g)``,
    ``c₁ = T₁ k₁ kc/A₁``, ``c₂ = T₂ k₂ kc/A₂`` and

    ``G(s) = [[γ₁c₁/(1 + sT₁), (1 − γ₂)c₁/((1 + sT₃)(1 + sT₁))],
    [(1 − γ₁)c₂/((1 + sT₄)(1 + sT₂)), γ₂c₂/(1 + sT₂)]]``,

    T = (62.7, 90.3, 23.9, 30.0) s, gains (2.61, 1.49; 1.42, 2.84): the paper's
    printed ``G₋(s) = [[2.6/(1 + 62s), 1.5/((1 + 23s)(1 + 62s))], [1.4/((1 + 30s)
    (1 + 90s)), 2.8/(1 + 90s)]]`` to its two digits (62.7 is printed 62, 23.9 23).
    The paper's formula is used as printed: its ``G₁₂`` carries ``k₁`` and its
    ``G₂₁`` ``k₂`` where the mass balance (pump 2 fills tank 3, pump 1 tank 4) has
    ``k₂`` and ``k₁`` (0.6 % apart). ``γ₁ + γ₂ = 1.3 > 1``: the zeros (−0.058 and
    −0.017 rad/s) are in the left half-plane.

    Reference ``M(s) = diag(m, m)``, ``m = 0.01/(s² + 0.2 s + 0.01)``: no
    interaction, unit static gain, a double pole at −0.1 rad/s (time constant
    10 s, 2 % settling in 58 s): 6 to 9 times faster than the open-loop tanks
    (62.7 and 90.3 s). The sampling period ``T = 1 s`` is a tenth of that time
    constant (Nyquist π rad/s, 31 times the reference's ωn); `periods`
    (0.5, 1, 2) s bracket it by a factor of two each way. The hybrid grid has
    100 log-spaced points in ``[10⁻³, 0.95 π/T]`` (from 10 times below the
    slowest plant pole); the L-DDC grid 200 in ``[10⁻³, 10²]``; the measured
    band is ``[10⁻⁴, 10³]`` rad/s (318 times Nyquist at T = 1 s).
    No controller is printed in the paper for this design: ``tustin_note`` and
    ``hlddc_note`` are None.

    Returns
    -------
    Example
        ``plant`` and ``reference`` are 2 × 2 ``TransferFunction`` objects;
        ``measured_data(n)`` has shape (2, 2, n).

    Examples
    --------
    >>> import numpy as np, hlddc_opt as ho
    >>> ex = ho.examples.quadruple_tank()
    >>> ex.measured_data(500).response.shape, ex.sampling_time, ex.periods
    ((2, 2, 500), 1.0, (0.5, 1.0, 2.0))
    >>> np.round(ex.plant.dcgain(), 2)
    array([[2.61, 1.49],
           [1.42, 2.84]])
    """
    T = 1.0
    m_num, m_den = [0.01], [1.0, 0.2, 0.01]  # wn = 0.1 rad/s, ζ = 1
    return Example(
        name="quadruple-tank",
        plant=_tank_transfer_matrix(QUADRUPLE_TANK_PARAMETERS),
        reference=ct.tf([[m_num, [0.0]], [[0.0], m_num]], [[m_den, [1.0]], [[1.0], m_den]]),
        sampling_time=T,
        omega=np.logspace(-3, np.log10(defaults.TARGET_BAND * np.pi / T), 100),
        omega_lddc=np.logspace(-3, 2, 200),
        measured_band=(1e-4, 1e3),
        description="Johansson's quadruple tank, minimum-phase point P-, diagonal reference",
        periods=(0.5, 1.0, 2.0),
    )
