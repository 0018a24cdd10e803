"""Fixed-order controller structure ``K(z) = N(z)/(F(z) D(z))``: degrees, fixed factor, fit.

Coefficients are in descending powers of ``z`` (NumPy's convention). ``F`` holds
the fixed factors (the integrator ``z − 1``), ``D`` is monic of degree
``n_D = order − deg F``, ``N`` has degree ``order`` (proper) or ``order − 1``
(strictly proper). The free parameters (the nonlinear method's monomial form) are
``x = [n; d_1 … d_{n_D}]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np
from numpy.typing import NDArray

from .._json import PlainData
from .._models import discrete_response

__all__ = [
    "Structure",
    "StructureBase",
    "fits_structure",
    "free_poles",
    "project_roots",
    "structure_parameters",
]


class StructureBase:
    """What the SISO :class:`Structure` and the MIMO structure share: the integrators the
    structure fixes, its construction from an order, and the view of it a result keeps.

    Uses the attributes ``p`` (1 for SISO), ``order``, ``integrator`` and
    ``strictly_proper`` of the class it is mixed into.
    """

    @property
    def integrators(self) -> int:
        """Poles fixed at ``z = 1``: one per channel with integral action."""
        return self.p * int(self.integrator)

    @classmethod
    def from_order(
        cls, order: int, p: int = 1, integrator: bool = False, strictly_proper: bool = False
    ) -> StructureBase:
        """The structure of McMillan degree `order`.

        Parameters
        ----------
        order : int
            Total McMillan degree, integrators included.
        p : int, optional
            Inputs and outputs (1: ``K = N/(F D)``; more: a right matrix fraction).
        integrator : bool, optional
            One integrator per channel.
        strictly_proper : bool, optional
            No feedthrough.

        Returns
        -------
        StructureBase

        Raises
        ------
        ValueError
            `order` is smaller than the integrators.
        """
        f = int(bool(integrator))
        if order < p * f or order < 1:
            if p == 1:
                raise ValueError(f"`order` = {order} leaves no room for the integrator.")
            raise ValueError(
                f"`order` = {order} leaves no room for the {p} integrators (one per channel) "
                f"of a {p}x{p} controller; use order >= {max(p * f, 1)}."
            )
        if "fixed" in cls.__dataclass_fields__:  # K = N/(F D)
            fixed = np.array([1.0, -1.0]) if f else np.array([1.0])
            return cls(order=int(order), fixed=fixed, strictly_proper=bool(strictly_proper))
        return cls(p, int(order) - p * f, bool(integrator), bool(strictly_proper))

    def as_structure(self) -> Structure:
        """The structure as a :class:`Structure` (order, fixed factor, properness), the
        form a :class:`~hlddc_opt.refine.RefinementResult` reports."""
        if isinstance(self, Structure):
            return self
        fixed = np.array([1.0, -1.0]) if self.integrator else np.array([1.0])
        return Structure(order=self.order, fixed=fixed, strictly_proper=self.strictly_proper)


@dataclass(frozen=True)
class Structure(StructureBase, PlainData):
    """Degrees and fixed factor of ``K = N/(F D)``.

    Attributes
    ----------
    order : int
        Total McMillan degree ``deg F + deg D``.
    fixed : ndarray
        ``F`` (descending coefficients), ``[1.0]`` when there is none.
    strictly_proper : bool
        ``deg N <= order − 1``.
    """

    #: a SISO structure: one channel
    p = 1

    order: int
    fixed: NDArray
    strictly_proper: bool = False

    @property
    def n_d(self) -> int:
        """Degree of the free monic denominator ``D``."""
        return self.order - (self.fixed.size - 1)

    @property
    def n_num(self) -> int:
        """Number of free numerator coefficients."""
        return self.order + (0 if self.strictly_proper else 1)

    @property
    def integrator(self) -> bool:
        """Whether ``F`` contains ``z − 1``."""
        return self.fixed.size > 1 and abs(np.polyval(self.fixed, 1.0)) < 1e-12

    def split(self, x: NDArray) -> tuple[NDArray, NDArray]:
        """Parameters -> (numerator of degree ``order``, monic ``D``)."""
        num = x[: self.n_num]
        if self.strictly_proper:
            num = np.concatenate([[0.0], num])
        return num, np.concatenate([[1.0], x[self.n_num :]])

    def denominator(self, d: NDArray) -> NDArray:
        """Full denominator ``F D``."""
        return np.polymul(self.fixed, d)

    def vandermonde(self, z: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """Evaluation matrices at points `z`.

        Returns ``(VN, VD, zD, Fz)``: ``N(z) = VN @ n``, ``D(z) = zD + VD @ d``
        (``d`` the non-leading coefficients), and ``F(z)``.
        """
        z = np.asarray(z, dtype=complex)
        deg_n = self.n_num - 1
        VN = z[:, None] ** np.arange(deg_n, -1, -1)[None, :]
        VD = z[:, None] ** np.arange(self.n_d - 1, -1, -1)[None, :]
        return VN, VD, z**self.n_d, np.polyval(self.fixed, z)


def project_roots(roots: NDArray, radius: float) -> NDArray:
    """Move roots with modulus above `radius` radially onto `radius`.

    Parameters
    ----------
    roots : ndarray
        Complex roots.
    radius : float
        Largest modulus allowed.

    Returns
    -------
    ndarray
        The roots, those outside the circle moved onto it along their ray.
    """
    r = np.asarray(roots, dtype=complex)
    mod = np.abs(r)
    scale = np.where(mod > radius, radius / np.maximum(mod, 1e-300), 1.0)
    return r * scale


def free_poles(controller: ct.LTI, integrator: bool | int, tol: float = 1e-9) -> NDArray:
    """Controller poles, without the ones at ``z = 1`` that the structure fixes.

    Parameters
    ----------
    controller : control.LTI
        Discrete controller.
    integrator : bool or int
        How many poles at ``z = 1`` the structure fixes (True: one; a p × p
        controller with integral action: p).
    tol : float, optional
        Distance from ``z = 1`` within which a pole is the integrator.

    Returns
    -------
    ndarray
        The free poles.
    """
    poles = np.atleast_1d(ct.poles(controller))
    for _ in range(int(integrator)):
        if not poles.size:
            break
        i = int(np.argmin(np.abs(poles - 1.0)))
        if abs(poles[i] - 1.0) > tol:
            break
        poles = np.delete(poles, i)
    return poles


def structure_parameters(controller: ct.LTI, structure: Structure) -> NDArray:
    """Monomial parameters ``x = [n; d]`` of a controller that fits `structure`.

    ``D`` from the free poles (eigenvalues); ``N = K F D`` by least squares on 4·order
    points evenly spread on the unit circle, where the Vandermonde matrix is unitary.

    Parameters
    ----------
    controller : control.LTI
        Discrete controller with the structure's order and fixed factor.
    structure : Structure
        The structure.

    Returns
    -------
    ndarray
        ``[n; d_1 … d_{n_D}]``.
    """
    p = free_poles(controller, structure.integrator)
    d = np.real(np.poly(p)) if p.size else np.array([1.0])
    m = 4 * (structure.order + 1)
    z = np.exp(2j * np.pi * (np.arange(m) + 0.5) / m)
    T = float(controller.dt)
    k = discrete_response(controller, np.angle(z[: m // 2]) / T)[0, 0]
    k = np.concatenate([k, np.conj(k[::-1])])
    rhs = k * np.polyval(structure.fixed, z) * np.polyval(d, z)
    deg = structure.n_num - 1
    V = z[:, None] ** np.arange(deg, -1, -1)[None, :]
    num = np.linalg.lstsq(V, rhs, rcond=None)[0].real
    return np.concatenate([num, d[1:]])


def fits_structure(controller: ct.LTI, structure: StructureBase) -> bool:
    """Whether a controller has the structure's order, fixed integrators and properness.

    Parameters
    ----------
    controller : control.LTI
        Discrete controller (SISO or p × p).
    structure : Structure or MimoStructure
        The structure.

    Returns
    -------
    bool
    """
    sys = controller if isinstance(controller, ct.StateSpace) else ct.ss(controller)
    if sys.nstates != structure.order:
        return False
    at_one = int(np.sum(np.abs(np.atleast_1d(ct.poles(sys)) - 1.0) <= 1e-9))
    if at_one != structure.integrators:
        return False
    return not (structure.strictly_proper and np.max(np.abs(np.asarray(sys.D))) > 1e-12)
