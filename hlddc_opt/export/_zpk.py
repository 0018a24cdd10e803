"""Zeros, poles and gain of a discrete SISO controller, and their pairing into sections.

Private helpers of :mod:`hlddc_opt.export.sos`. The pairing is that of
:func:`scipy.signal.zpk2sos` with ``pairing="nearest"``
(``tests/test_export.py::test_pairing_matches_scipy_zpk2sos`` checks that the
sections are scipy's when the numbers of zeros and poles agree), written here
because it must keep the controller's delays: scipy pads the missing zeros with
zeros at the origin, a time advance, and pairs those padded zeros with poles
as if they were zeros of the controller; here a delay is a zero at infinity,
the factor ``z⁻¹``, paired last.
"""

from __future__ import annotations

from collections.abc import Sequence

import control as ct
import numpy as np
from numpy.typing import NDArray

from .._models import ss_matrices

__all__ = ["nearest", "pair_nearest", "section", "split_conjugates", "tf_coefficients", "zpk"]

_REAL_TOL = 100 * np.finfo(float).eps  # relative imaginary part below which a root is real
_INF_ZERO = 1.0 / np.sqrt(np.finfo(float).eps)  # |zero| beyond which a pencil zero is at ∞


def tf_coefficients(tf: ct.TransferFunction, name: str) -> tuple[NDArray, NDArray]:
    """Numerator and denominator (descending powers of z), leading zeros trimmed."""
    num = np.atleast_1d(np.asarray(tf.num[0][0], dtype=float))
    den = np.atleast_1d(np.asarray(tf.den[0][0], dtype=float))
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise ValueError(f"`{name}` has non-finite coefficients.")
    den = np.trim_zeros(den, "f")
    if den.size == 0:
        raise ValueError(f"`{name}` has a zero denominator.")
    num = np.trim_zeros(num, "f")
    if num.size == 0:
        num = np.zeros(1)
    return num, den


def split_conjugates(x: NDArray[np.complex128]) -> tuple[NDArray, NDArray]:
    """Upper members of the conjugate pairs and the real values of `x`.

    Roots of real polynomials and eigenvalues of real matrices come in exact
    conjugate pairs from LAPACK; imaginary parts below ``100 eps |x|`` count as real.
    """
    x = np.asarray(x, dtype=complex)
    with np.errstate(invalid="ignore"):
        is_real = np.abs(x.imag) <= _REAL_TOL * np.abs(x)
    real = x[is_real].real.astype(complex)
    upper = x[~is_real & (x.imag > 0)]
    lower = x[~is_real & (x.imag < 0)]
    if upper.size != lower.size:
        raise ValueError("complex roots do not come in conjugate pairs (not a real model).")
    return upper, real


def zpk(controller: ct.LTI) -> tuple[NDArray, NDArray, float]:
    """Finite zeros, poles and gain ``k`` of ``K(z) = k Π(z − z_i)/Π(z − p_j)``."""
    if isinstance(controller, ct.TransferFunction):
        # the roots of the coefficients as given (TransferFunction.poles() goes through
        # a common denominator it rebuilds from its own roots)
        num, den = tf_coefficients(controller, "controller")
        if not np.any(num):
            return np.zeros(0, complex), np.roots(den).astype(complex), 0.0
        return (
            np.roots(num).astype(complex),
            np.roots(den).astype(complex),
            float(num[0] / den[0]),
        )
    if controller.nstates == 0:
        return np.zeros(0, complex), np.zeros(0, complex), float(ss_matrices(controller)[3][0, 0])
    poles = controller.poles()
    # invariant zeros: the finite generalised eigenvalues of the Rosenbrock pencil
    # (python-control: the QZ pencil, or Slycot's AB08ND when installed); the pencil's
    # infinite eigenvalues come out as huge finite values, hence the cut at _INF_ZERO
    zeros = controller.zeros()
    with np.errstate(invalid="ignore"):
        zeros = zeros[np.abs(zeros) < _INF_ZERO]
    zu, zr = split_conjugates(zeros)
    zeros = np.concatenate([zu, zu.conj(), zr])
    # gain: least squares on points of the unit circle away from the poles
    theta = np.linspace(0.05, 0.95, 41) * np.pi
    pts = np.exp(1j * theta)
    h = np.asarray(controller(pts), dtype=complex).reshape(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.prod(pts[:, None] - zeros[None, :], axis=1) / np.prod(
            pts[:, None] - poles[None, :], axis=1
        )
    ok = np.isfinite(g) & np.isfinite(h)
    den_ls = float(np.sum(np.abs(g[ok]) ** 2))
    k = float(np.real(np.sum(np.conj(g[ok]) * h[ok]) / den_ls)) if den_ls > 0 else 0.0
    if k == 0.0:
        zeros = np.zeros(0, complex)
    return zeros, poles, k


def _factor(root: complex, pair: bool) -> NDArray[np.float64]:
    """Coefficients in ascending powers of ``q = z⁻¹`` of the factor of one root.

    A root ``r`` (``z = r``) is ``1 − r q``; its conjugate pair ``1 − 2Re(r) q + |r|² q²``;
    a zero at infinity is ``q``.
    """
    if np.isinf(root):
        return np.array([0.0, 1.0])
    if pair:
        return np.array([1.0, -2.0 * root.real, abs(root) ** 2])
    return np.array([1.0, -root.real])


def section(zeros: Sequence[tuple[complex, bool]], poles: Sequence[tuple[complex, bool]]):
    """One row ``[b0 b1 b2 1 a1 a2]`` from up to two zeros and two poles (with pair flags)."""
    b = np.array([1.0])
    for r, pair in zeros:
        b = np.convolve(b, _factor(r, pair))
    a = np.array([1.0])
    for r, pair in poles:
        a = np.convolve(a, _factor(r, pair))
    row = np.zeros(6)
    row[: b.size] = b
    row[3 : 3 + a.size] = a
    return row


def nearest(values: NDArray, to: complex, which: str) -> int:
    """Index of the element of `values` nearest to `to` (scipy's rule, ∞ last)."""
    with np.errstate(invalid="ignore"):
        dist = np.abs(values - to)
    dist = np.where(np.isnan(dist), np.inf, dist)
    order = np.argsort(dist, kind="stable")
    if which == "any":
        return int(order[0])
    mask = np.isreal(values[order])
    if which == "complex":
        mask = ~mask
    return int(order[np.flatnonzero(mask)[0]])


def pair_nearest(z: NDArray, p: NDArray) -> list[NDArray]:
    """Sections from zeros `z` (∞ for the delays) and poles `p`, ``len(z) == len(p)``.

    The algorithm of :func:`scipy.signal.zpk2sos` with ``pairing="nearest"``: the
    pole nearest the unit circle first, with the zeros nearest to it; sections are
    returned in scipy's order (the poles nearest the circle last).
    """
    if len(p) % 2 == 1:
        p = np.append(p, 0.0)
        z = np.append(z, 0.0)
    n_sections = len(p) // 2
    zu, zr = split_conjugates(z[np.isfinite(z)])
    z = np.concatenate([zu, zr, z[~np.isfinite(z)].real.astype(complex)])
    pu, pr = split_conjugates(p)
    p = np.concatenate([pu, pr])

    def worst(x: NDArray) -> int:
        return int(np.argmin(np.abs(1 - np.abs(x))))

    sos: list[NDArray] = [np.zeros(6)] * n_sections
    for si in range(n_sections - 1, -1, -1):
        i1 = worst(p)
        p1 = p[i1]
        p = np.delete(p, i1)
        if np.isreal(p1) and np.isreal(p).sum() == 0:
            # last remaining real pole: one real zero, padded
            j = nearest(z, p1, "real")
            z1 = z[j]
            z = np.delete(z, j)
            sos[si] = section([(z1, False), (0.0, False)], [(p1, False), (0.0, False)])
        elif (
            len(p) + 1 == len(z)
            and not np.isreal(p1)
            and np.isreal(p).sum() == 1
            and np.isreal(z).sum() == 1
        ):
            # one real pole and one real zero left: this pair takes a complex zero
            j = nearest(z, p1, "complex")
            z1 = z[j]
            z = np.delete(z, j)
            sos[si] = section([(z1, True)], [(p1, True)])
        else:
            if np.isreal(p1):
                real_idx = np.flatnonzero(np.isreal(p))
                i2 = int(real_idx[worst(p[real_idx])])
                poles = [(p1, False), (p[i2], False)]
                p = np.delete(p, i2)
            else:
                poles = [(p1, True)]
            if len(z) > 0:
                j = nearest(z, p1, "any")
                z1 = z[j]
                z = np.delete(z, j)
                if not np.isreal(z1):
                    sos[si] = section([(z1, True)], poles)
                elif len(z) > 0:
                    j2 = nearest(z, p1, "real")
                    z2 = z[j2]
                    z = np.delete(z, j2)
                    sos[si] = section([(z1, False), (z2, False)], poles)
                else:
                    sos[si] = section([(z1, False)], poles)
            else:
                sos[si] = section([], poles)
    if len(p) or len(z):  # pragma: no cover - the counts always match
        raise RuntimeError("pole-zero pairing left unpaired roots.")
    return sos
