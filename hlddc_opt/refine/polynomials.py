"""Fixed-order controller structure ``K(z) = N(z)/(F(z) D(z))`` and polynomial tools.

Coefficients are in descending powers of ``z`` (NumPy's convention). ``F`` holds
the fixed factors (the integrator ``z − 1``), ``D`` is monic of degree
``n_D = order − deg F``, ``N`` has degree ``order`` (proper) or ``order − 1``
(strictly proper). The free parameters (the nonlinear method's monomial form) are
``x = [n; d_1 … d_{n_D}]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Structure", "project_roots"]


@dataclass(frozen=True)
class Structure:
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
    def n_params(self) -> int:
        """Number of free parameters (numerator and denominator)."""
        return self.n_num + self.n_d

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

    def join(self, num: NDArray, d: NDArray) -> NDArray:
        """(numerator, monic ``D``) -> parameters; pads or checks degrees."""
        num = np.atleast_1d(np.asarray(num, dtype=float))
        full = np.zeros(self.order + 1)
        full[self.order + 1 - num.size :] = num[-(self.order + 1) :]
        if self.strictly_proper:
            full = full[1:]
        d = np.atleast_1d(np.asarray(d, dtype=float))
        if d.size != self.n_d + 1:
            raise ValueError(f"denominator must have degree {self.n_d}, got {d.size - 1}.")
        return np.concatenate([full, d[1:] / d[0]])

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
    """Move roots with modulus above `radius` radially onto `radius`."""
    r = np.asarray(roots, dtype=complex)
    mod = np.abs(r)
    scale = np.where(mod > radius, radius / np.maximum(mod, 1e-300), 1.0)
    return r * scale
