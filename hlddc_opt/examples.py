"""The note's two examples: DC motor and flexible transmission.

Each example carries the plant and reference models, the sampling period, the
frequency grids used in the note, and the controllers printed in the note
(Tustin discretisation of L-DDC and the HLDDC controller) for comparison.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import NDArray

from .data import FrequencyData

__all__ = ["Example", "dc_motor", "flexible_transmission"]


@dataclass(frozen=True, eq=False)
class Example:
    """A design case of the note.

    Attributes
    ----------
    name : str
    plant : control.TransferFunction
        Continuous plant P(s).
    reference : control.TransferFunction
        Continuous reference model M(s).
    sampling_time : float
        Sampling period T (s).
    omega : ndarray
        The note's hybrid design grid (rad/s), below ``0.95 π/T``.
    omega_lddc : ndarray
        Grid of the continuous L-DDC design (rad/s), for the Tustin baseline.
    tustin_note : control.TransferFunction
        ``K_d^{tus}`` as printed in the note (dt = T). The printed rounding moves
        poles: the DC motor's integrator sits at ``z = 1.00039``; the flexible
        transmission's has lost its integrator (pole at 0.99725, step settling at
        0.955).
    hlddc_note : control.TransferFunction
        ``K_d`` of Algorithm 1 as printed in the note (dt = T). The flexible
        transmission's has a pole at ``|z| = 1.00021`` (4 decimals, direct form);
        its loop is still stable.
    ideal_note : control.TransferFunction or None
        ``K*`` as printed in the note, when it is.
    measured_band : tuple of float
        A band a user would measure, well beyond Nyquist (rad/s).
    """

    name: str
    plant: ct.TransferFunction = field(repr=False)
    reference: ct.TransferFunction = field(repr=False)
    sampling_time: float
    omega: NDArray = field(repr=False)
    omega_lddc: NDArray = field(repr=False)
    tustin_note: ct.TransferFunction = field(repr=False)
    hlddc_note: ct.TransferFunction = field(repr=False)
    ideal_note: ct.TransferFunction | None = field(repr=False, default=None)
    measured_band: tuple[float, float] = (1e-2, 1e4)
    description: str = ""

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
        top = 0.95 * np.pi / sampling_time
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
        omega=np.logspace(-1, np.log10(0.95 * wn), 50),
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
        omega=np.logspace(-1, np.log10(0.95 * wn), 200),
        omega_lddc=np.logspace(-1, 3, 200),
        tustin_note=ct.tf(num_tus, den_tus, T),
        hlddc_note=ct.tf(num_hl, den_hl, T),
        measured_band=(1e-2, 1e4),
        description="flexible transmission of the note (non-minimum phase, biproper)",
    )
