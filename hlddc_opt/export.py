"""Controllers ready to implement: second-order sections, difference equation, JSON, C.

A discrete SISO controller ``K(z)`` (dt = T) acts on the control error,
``u_k = K(z) e_k`` with ``e_k = r_k − y_k``: called once per sampling instant with
``e_k``, it returns ``u_k``, which the zero-order hold applies until the next
instant (the toolbox's sampled-data convention, :mod:`hlddc_opt.sampled`).

Forms
-----
Direct form (:func:`difference_equation`)
    ``u_k = Σ_{i=0}^{n} b_i e_{k−i} − Σ_{i=1}^{n} a_i u_{k−i}``, ``a_0 = 1``. Compact,
    but the roots of a high-order polynomial are very sensitive to its
    coefficients: printed to 4 decimals, the note's 8th-order flexible-transmission
    controller has a pole at ``|z| ≈ 1.0002``, and once the coefficients are rounded
    the integrator moves off ``z = 1`` (outside the unit circle, ``|z| − 1 ≈ 2e−5``,
    for our 8th-order design at 6 significant digits; see :func:`quantization_check`).
Second-order sections (:func:`to_sos`, :class:`SOSForm`)
    ``K(z) = g Π_i (b0_i + b1_i z⁻¹ + b2_i z⁻²)/(1 + a1_i z⁻¹ + a2_i z⁻²)``, poles and
    zeros paired as :func:`scipy.signal.zpk2sos` does (``pairing="nearest"``), with
    the integrator (the pole at ``z = 1``) in a first-order section of its own,
    ``a = [1, −1, 0]``, so that it stays exactly at 1 in any arithmetic. Each section
    runs in direct form II transposed (:func:`simulate_sos`, :func:`to_c`).

Unlike :func:`scipy.signal.zpk2sos`, which pads missing zeros with zeros at the
origin (a time advance), the sections here keep the controller's delays: a zero at
infinity is the factor ``z⁻¹`` in a section's numerator. The product of the
sections is ``K(z)`` itself.

Files
-----
:func:`to_json` / :func:`write_json` / :func:`from_json`: a plain JSON document
with all forms; :func:`to_c` / :func:`write_c`: a self-contained C99 source.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import ArrayLike, DTypeLike, NDArray

from ._models import check_discrete_model, ss_matrices

__all__ = [
    "QuantizationReport",
    "QuantizationRow",
    "SOSForm",
    "difference_equation",
    "from_json",
    "quantization_check",
    "simulate_sos",
    "to_c",
    "to_json",
    "to_sos",
    "write_c",
    "write_json",
]

JSON_FORMAT = "hlddc_opt.controller"
JSON_VERSION = 1
_REAL_TOL = 100 * np.finfo(float).eps  # relative imaginary part below which a root is real
_INF_ZERO = 1.0 / np.sqrt(np.finfo(float).eps)  # |zero| beyond which a pencil zero is at ∞


# --------------------------------------------------------------------------- checks


def _check_controller(controller: Any, name: str = "controller") -> ct.LTI:
    """A discrete SISO TF/SS with finite coefficients, proper."""
    check_discrete_model(controller, name)
    if controller.ninputs != 1 or controller.noutputs != 1:
        raise ValueError(
            f"`{name}` must be SISO, got {controller.noutputs} outputs and "
            f"{controller.ninputs} inputs."
        )
    if isinstance(controller, ct.TransferFunction):
        num, den = _tf_coefficients(controller, name)
        if num.size > den.size:
            raise ValueError(
                f"`{name}` must be proper (causal): numerator degree {num.size - 1} > "
                f"denominator degree {den.size - 1}."
            )
    else:
        if not all(np.all(np.isfinite(m)) for m in ss_matrices(controller)):
            raise ValueError(f"`{name}` has non-finite state-space matrices.")
    dt = float(controller.dt)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"`{name}` must have a positive, finite dt, got {controller.dt!r}.")
    return controller


def _tf_coefficients(tf: ct.TransferFunction, name: str) -> tuple[NDArray, NDArray]:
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


def _check_tol(value: Any, name: str) -> float:
    try:
        tol = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"`{name}` must be a non-negative number, got {value!r}.") from None
    if not (np.isfinite(tol) and tol >= 0):
        raise ValueError(f"`{name}` must be a non-negative finite number, got {value!r}.")
    return tol


# --------------------------------------------------------------------------- zeros, poles


def _split_conjugates(x: NDArray[np.complex128]) -> tuple[NDArray, NDArray]:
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


def _zpk(controller: ct.LTI) -> tuple[NDArray, NDArray, float]:
    """Finite zeros, poles and gain ``k`` of ``K(z) = k Π(z − z_i)/Π(z − p_j)``."""
    if isinstance(controller, ct.TransferFunction):
        num, den = _tf_coefficients(controller, "controller")
        if not np.any(num):
            return np.zeros(0, complex), np.roots(den).astype(complex), 0.0
        return (
            np.roots(num).astype(complex),
            np.roots(den).astype(complex),
            float(num[0] / den[0]),
        )
    a, b, c, d = ss_matrices(controller)
    n = a.shape[0]
    if n == 0:
        return np.zeros(0, complex), np.zeros(0, complex), float(d[0, 0])
    poles = np.linalg.eigvals(a).astype(complex)
    # invariant zeros: finite generalised eigenvalues of the Rosenbrock pencil
    pencil_a = np.block([[a, b], [c, d]])
    pencil_e = np.zeros((n + 1, n + 1))
    pencil_e[:n, :n] = np.eye(n)
    alpha, beta = spla.eigvals(pencil_a, pencil_e, homogeneous_eigvals=True)
    finite = np.abs(beta) * _INF_ZERO > np.abs(alpha)
    zeros = alpha[finite] / beta[finite]
    zu, zr = _split_conjugates(zeros)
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


# --------------------------------------------------------------------------- sections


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


def _section(zeros: Sequence[tuple[complex, bool]], poles: Sequence[tuple[complex, bool]]):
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


def _nearest(values: NDArray, to: complex, which: str) -> int:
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


def _pair_nearest(z: NDArray, p: NDArray) -> list[NDArray]:
    """Sections from zeros `z` (∞ for the delays) and poles `p`, ``len(z) == len(p)``.

    The algorithm of :func:`scipy.signal.zpk2sos` with ``pairing="nearest"``: the
    pole nearest the unit circle first, with the zeros nearest to it; sections are
    returned in scipy's order (the poles nearest the circle last).
    """
    if len(p) % 2 == 1:
        p = np.append(p, 0.0)
        z = np.append(z, 0.0)
    n_sections = len(p) // 2
    zu, zr = _split_conjugates(z[np.isfinite(z)])
    z = np.concatenate([zu, zr, z[~np.isfinite(z)].real.astype(complex)])
    pu, pr = _split_conjugates(p)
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
            j = _nearest(z, p1, "real")
            z1 = z[j]
            z = np.delete(z, j)
            sos[si] = _section([(z1, False), (0.0, False)], [(p1, False), (0.0, False)])
        elif (
            len(p) + 1 == len(z)
            and not np.isreal(p1)
            and np.isreal(p).sum() == 1
            and np.isreal(z).sum() == 1
        ):
            # one real pole and one real zero left: this pair takes a complex zero
            j = _nearest(z, p1, "complex")
            z1 = z[j]
            z = np.delete(z, j)
            sos[si] = _section([(z1, True)], [(p1, True)])
        else:
            if np.isreal(p1):
                real_idx = np.flatnonzero(np.isreal(p))
                i2 = int(real_idx[worst(p[real_idx])])
                poles = [(p1, False), (p[i2], False)]
                p = np.delete(p, i2)
            else:
                poles = [(p1, True)]
            if len(z) > 0:
                j = _nearest(z, p1, "any")
                z1 = z[j]
                z = np.delete(z, j)
                if not np.isreal(z1):
                    sos[si] = _section([(z1, True)], poles)
                elif len(z) > 0:
                    j2 = _nearest(z, p1, "real")
                    z2 = z[j2]
                    z = np.delete(z, j2)
                    sos[si] = _section([(z1, False), (z2, False)], poles)
                else:
                    sos[si] = _section([(z1, False)], poles)
            else:
                sos[si] = _section([], poles)
    if len(p) or len(z):  # pragma: no cover - the counts always match
        raise RuntimeError("pole-zero pairing left unpaired roots.")
    return sos


@dataclass(frozen=True, eq=False)
class SOSForm:
    """A discrete controller as a cascade of second-order sections in ``z⁻¹``.

    ``K(z) = gain · Π_i (b0_i + b1_i z⁻¹ + b2_i z⁻²)/(1 + a1_i z⁻¹ + a2_i z⁻²)``;
    each section runs in direct form II transposed (:func:`simulate_sos`, :func:`to_c`).

    Attributes
    ----------
    sections : ndarray, shape (n, 6)
        Rows ``[b0, b1, b2, 1, a1, a2]`` (``a0 = 1``); first-order sections have
        ``a2 = 0`` (and ``b2 = 0`` unless they carry a second zero). Read-only.
    gain : float
        Overall gain ``g``, applied to the input of the cascade.
    dt : float
        Sampling period T (s).
    integrator_section : int or None
        Index of the integrator's section ``[b0, b1, 0, 1, −1, 0]`` (pole exactly at
        ``z = 1``), or None.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> from hlddc_opt.export import to_sos
    >>> form = to_sos(ho.examples.dc_motor().hlddc_note)
    >>> form.sections.shape, form.integrator_section, float(form.poles().real.max())
    ((2, 6), 1, 1.0)
    """

    sections: NDArray[np.float64]
    gain: float
    dt: float
    integrator_section: int | None = None

    def __post_init__(self) -> None:
        sec = np.array(self.sections, dtype=float, copy=True)
        if sec.ndim != 2 or sec.shape[1] != 6 or sec.shape[0] < 1:
            raise ValueError(f"`sections` must have shape (n, 6) with n >= 1, got {sec.shape}.")
        if not np.all(np.isfinite(sec)):
            raise ValueError("`sections` must be finite.")
        if not np.all(sec[:, 3] == 1.0):
            raise ValueError("`sections` must be normalised: a0 = sections[:, 3] = 1.")
        sec.setflags(write=False)
        object.__setattr__(self, "sections", sec)
        gain = float(self.gain)
        if not np.isfinite(gain):
            raise ValueError(f"`gain` must be finite, got {self.gain!r}.")
        object.__setattr__(self, "gain", gain)
        dt = float(self.dt)
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"`dt` must be a positive sampling period, got {self.dt!r}.")
        object.__setattr__(self, "dt", dt)
        i = self.integrator_section
        if i is not None:
            if isinstance(i, bool) or not isinstance(i, int | np.integer):
                raise TypeError(f"`integrator_section` must be an int or None, got {i!r}.")
            i = int(i)
            if not 0 <= i < sec.shape[0]:
                raise ValueError(
                    f"`integrator_section` = {i} is not a section index (0 … {sec.shape[0] - 1})."
                )
            if not (sec[i, 4] == -1.0 and sec[i, 5] == 0.0 and sec[i, 2] == 0.0):
                raise ValueError(
                    f"`integrator_section` = {i}: section {i} is not [b0, b1, 0, 1, -1, 0]."
                )
            object.__setattr__(self, "integrator_section", i)

    # ---- basic properties
    @property
    def n_sections(self) -> int:
        """Number of sections."""
        return int(self.sections.shape[0])

    def _polynomials(self) -> tuple[NDArray, NDArray]:
        """Numerator (gain included) and denominator in ascending powers of ``z⁻¹``."""
        num = np.array([self.gain])
        den = np.array([1.0])
        for row in self.sections:
            num = np.convolve(num, row[:3])
            den = np.convolve(den, row[3:])
        return num, den

    @staticmethod
    def _degree(c: NDArray) -> int:
        nz = np.flatnonzero(c)
        return int(nz[-1]) if nz.size else -1

    def _order(self) -> tuple[int, int, int, NDArray, NDArray]:
        num, den = self._polynomials()
        dn, dd = self._degree(num), self._degree(den)
        return max(dn, dd, 0), dn, dd, num, den

    @property
    def order(self) -> int:
        """Degree of the controller ``K(z)`` (poles at the origin included)."""
        return self._order()[0]

    # ---- conversions
    def transfer_function(self) -> ct.TransferFunction:
        """The product of the sections as a transfer function in z (monic denominator).

        Returns
        -------
        control.TransferFunction
            ``num(z)/den(z)``, both of degree :attr:`order`, dt = :attr:`dt`.
        """
        m, dn, _, num, den = self._order()
        num_z = num[: m + 1] if dn >= 0 else np.zeros(1)
        return ct.tf(num_z, den[: m + 1], self.dt)

    def difference_equation(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Direct-form coefficients ``(b, a)``, each shape (order + 1,), ``a[0] = 1``."""
        m, _, _, num, den = self._order()
        return num[: m + 1].copy(), den[: m + 1].copy()

    def state_space(self) -> ct.StateSpace:
        """The cascade as it runs: two DF2T registers per section, gain at the input.

        Returns
        -------
        control.StateSpace
            ``2 n`` states (``w[i][0], w[i][1]`` of section i, the registers of
            :func:`simulate_sos` and of the C code), dt = :attr:`dt`.
        """
        n = self.n_sections
        A = np.zeros((2 * n, 2 * n))
        B = np.zeros((2 * n, 1))
        # input of section i: x_i = c_i w + d_i e
        c_in = np.zeros(2 * n)
        d_in = self.gain
        for i, (b0, b1, b2, _, a1, a2) in enumerate(self.sections):
            r = slice(2 * i, 2 * i + 2)
            bs = np.array([b1 - a1 * b0, b2 - a2 * b0])
            A[r, 2 * i : 2 * i + 2] = [[-a1, 1.0], [-a2, 0.0]]
            A[r] += np.outer(bs, c_in)
            B[r, 0] = bs * d_in
            # output of section i: y_i = w_i0 + b0 x_i
            c_out = b0 * c_in
            c_out[2 * i] += 1.0
            c_in, d_in = c_out, b0 * d_in
        return ct.ss(A, B, c_in.reshape(1, -1), [[d_in]], self.dt)

    # ---- roots and response
    def poles(self) -> NDArray[np.complex128]:
        """Poles of ``K(z)``, shape (order,): per section, plus the origin's.

        The integrator's pole is exactly ``1.0``.
        """
        m, _, dd, _, _ = self._order()
        out = [self._section_roots(row[3:]) for row in self.sections]
        return np.concatenate([*out, np.zeros(m - max(dd, 0), complex)])

    def zeros(self) -> NDArray[np.complex128]:
        """Finite zeros of ``K(z)``, per section, plus those at the origin."""
        m, dn, _, _, _ = self._order()
        if dn < 0:
            return np.zeros(0, complex)
        out = [self._section_roots(row[:3]) for row in self.sections]
        return np.concatenate([*out, np.zeros(m - dn, complex)])

    @staticmethod
    def _section_roots(c: NDArray) -> NDArray[np.complex128]:
        """Non-zero roots in z of ``c0 + c1 z⁻¹ + c2 z⁻²`` (the origin's are counted apart)."""
        c = np.asarray(c, dtype=float)
        nz = np.flatnonzero(c)
        if nz.size == 0:
            return np.zeros(0, complex)
        core = c[nz[0] : nz[-1] + 1]  # q^v (core) : drop the origin/∞ factors
        if core.size == 2:
            return np.array([-core[1] / core[0]], dtype=complex)
        if core.size == 3:
            return np.roots(core).astype(complex)
        return np.zeros(0, complex)

    def __call__(self, z: ArrayLike) -> NDArray[np.complex128]:
        """Frequency response ``K(z)`` at complex points, section by section (accurate).

        Parameters
        ----------
        z : array_like of complex, any shape
            Points of the z-plane (``e^{jωT}`` for a frequency response).

        Returns
        -------
        ndarray of complex, shape of `z`
        """
        z = np.asarray(z, dtype=complex)
        with np.errstate(divide="ignore", invalid="ignore"):
            q = 1.0 / z
            out = np.full(z.shape, self.gain, dtype=complex)
            for b0, b1, b2, a0, a1, a2 in self.sections:
                out *= (b0 + q * (b1 + q * b2)) / (a0 + q * (a1 + q * a2))
        return out

    # ---- plain data
    def to_dict(self) -> dict[str, Any]:
        """Plain-data description (JSON-ready)."""
        return {
            "variable": "z^-1",
            "structure": "gain * prod_i (b0 + b1 q + b2 q^2)/(1 + a1 q + a2 q^2), q = z^-1",
            "realization": "direct form II transposed per section, gain at the input",
            "sections": self.sections.tolist(),
            "gain": self.gain,
            "dt": self.dt,
            "integrator_section": self.integrator_section,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SOSForm:
        """Rebuild from :meth:`to_dict` output (or the ``"sos"`` entry of :func:`to_json`).

        Parameters
        ----------
        data : dict
            With ``sections`` (n rows of 6), ``gain``, ``dt`` and optionally
            ``integrator_section``.

        Returns
        -------
        SOSForm
        """
        if not isinstance(data, dict):
            raise TypeError(f"`data` must be a dict, got {type(data).__name__}.")
        missing = [k for k in ("sections", "gain", "dt") if k not in data]
        if missing:
            raise ValueError(f"`data` lacks the SOS key(s) {missing}.")
        return cls(
            sections=np.asarray(data["sections"], dtype=float),
            gain=data["gain"],
            dt=data["dt"],
            integrator_section=data.get("integrator_section"),
        )

    def __repr__(self) -> str:
        rad = np.abs(self.poles())
        return (
            f"SOSForm(n_sections={self.n_sections}, order={self.order}, gain={self.gain:.6g}, "
            f"dt={self.dt:g}, integrator_section={self.integrator_section}, "
            f"pole_radius={rad.max() if rad.size else 0.0:.6g})"
        )


def _as_sos(controller: Any, integrator_tol: float = 1e-9, name: str = "controller") -> SOSForm:
    if isinstance(controller, SOSForm):
        return controller
    if not isinstance(controller, ct.TransferFunction | ct.StateSpace):
        raise TypeError(
            f"`{name}` must be a discrete control.TransferFunction, control.StateSpace "
            f"or SOSForm, got {type(controller).__name__}."
        )
    return to_sos(controller, integrator_tol=integrator_tol)


def to_sos(controller: ct.LTI, *, integrator_tol: float = 1e-9) -> SOSForm:
    """Second-order sections of a discrete SISO controller, integrator apart.

    Poles and zeros are paired as :func:`scipy.signal.zpk2sos` does
    (``pairing="nearest"``: the pole nearest the unit circle first, with the zeros
    nearest to it). The pole within `integrator_tol` of ``z = 1``, if any, is set to
    exactly 1 and put in a first-order section of its own, ``[b0, b1, 0, 1, −1, 0]``,
    with the real zero nearest to 1 (a PI-like section ``(1 − c z⁻¹)/(1 − z⁻¹)``; a
    delay ``z⁻¹`` when the nearest real zero is at infinity; none when all zeros are
    complex). A strictly proper controller keeps its delays (zeros at infinity, the
    factor ``z⁻¹``), unlike scipy's padding with zeros at the origin.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace
        Discrete-time, SISO, proper controller, dt = T. A state-space model is
        converted through its eigenvalues and invariant zeros (better conditioned
        than the transfer function of a high-order controller).
    integrator_tol : float, optional
        A pole with ``|p − 1| <= integrator_tol`` is the integrator. The SOS form
        then differs from `controller` by that pole's move to 1. Only one
        integrator is handled: two poles within the tolerance raise.

    Returns
    -------
    SOSForm
        Sections, shape ``(ceil(n/2) or more, 6)``, normalised (``a0 = 1``), in
        scipy's order (poles nearest the unit circle last, the integrator last of
        all), and the overall gain.

    Raises
    ------
    ValueError
        If `controller` is not discrete, SISO and proper, or has several poles
        within `integrator_tol` of 1.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> from hlddc_opt.export import to_sos
    >>> form = to_sos(ho.examples.flexible_transmission().hlddc_note)
    >>> form.n_sections, form.integrator_section  # its pole at 1.0002 is no integrator
    (4, None)
    """
    tol = _check_tol(integrator_tol, "integrator_tol")
    if not isinstance(controller, ct.TransferFunction | ct.StateSpace):
        raise TypeError(
            "`controller` must be a discrete control.TransferFunction or control.StateSpace, "
            f"got {type(controller).__name__}."
        )
    _check_controller(controller)
    dt = float(controller.dt)
    zeros, poles, k = _zpk(controller)
    if poles.size == 0:
        # static gain; one trivial section (a C array cannot be empty)
        return SOSForm(np.array([[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]]), k, dt, None)
    # delays: zeros at infinity, so that len(z) == len(p)
    z = np.concatenate([zeros, np.full(poles.size - zeros.size, np.inf + 0j)])
    p = poles.copy()
    near = np.flatnonzero(np.abs(p - 1.0) <= tol)
    if near.size > 1:
        raise ValueError(
            f"`controller` has {near.size} poles within `integrator_tol` = {tol:g} of z = 1 "
            "(a multiple integrator); to_sos() keeps a single integrator apart: lower "
            "`integrator_tol`."
        )
    sections: list[NDArray] = []
    integ_row = None
    if near.size == 1:
        p = np.delete(p, near[0])
        real_z = np.flatnonzero(np.isreal(z))
        if real_z.size:
            j = _nearest(z, 1.0, "real")
            integ_row = _section([(z[j], False)], [])
            z = np.delete(z, j)
        else:
            integ_row = _section([], [])
        integ_row[3:] = [1.0, -1.0, 0.0]
        if z.size > p.size:  # all zeros complex: a padding pole at the origin
            p = np.append(p, 0.0)
    if p.size:
        sections = _pair_nearest(z, p)
    elif z.size:  # pragma: no cover - a lone integrator takes the lone zero
        raise RuntimeError("unpaired zero.")
    if integ_row is not None:
        sections.append(integ_row)
    form = SOSForm(
        np.vstack(sections),
        k,
        dt,
        None if integ_row is None else len(sections) - 1,
    )
    return form


# --------------------------------------------------------------------------- direct form


def difference_equation(controller: ct.LTI) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Direct-form coefficients of ``u_k = Σ_{i≥0} b_i e_{k−i} − Σ_{i≥1} a_i u_{k−i}``.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace
        Discrete-time, SISO, proper controller. A transfer function's own
        coefficients are used (divided by the leading denominator coefficient);
        a state-space model goes through its poles and zeros.

    Returns
    -------
    b : ndarray, shape (n + 1,)
        Numerator in ascending powers of ``z⁻¹`` (leading zeros for the delays).
    a : ndarray, shape (n + 1,)
        Denominator in ascending powers of ``z⁻¹``, ``a[0] = 1``.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> from hlddc_opt.export import difference_equation
    >>> b, a = difference_equation(ho.examples.dc_motor().hlddc_note)
    >>> b.tolist(), a.tolist()
    ([4.244, 3.945, 0.2366], [1.0, -0.1295, -0.8705])
    """
    if not isinstance(controller, ct.TransferFunction | ct.StateSpace):
        raise TypeError(
            "`controller` must be a discrete control.TransferFunction or control.StateSpace, "
            f"got {type(controller).__name__}."
        )
    _check_controller(controller)
    if isinstance(controller, ct.TransferFunction):
        num, den = _tf_coefficients(controller, "controller")
    else:
        zeros, poles, k = _zpk(controller)
        den = np.real(np.poly(poles)) if poles.size else np.ones(1)
        num = k * np.real(np.poly(zeros)) if zeros.size else np.array([k])
    lead = den[0]
    a = den / lead
    b = np.zeros_like(a)
    b[a.size - num.size :] = num / lead
    return b, a


def _direct_form_ss(b: NDArray, a: NDArray, dt: float) -> ct.StateSpace:
    """Direct form II transposed of ``b(z⁻¹)/a(z⁻¹)`` (``a[0] = 1``) as a state space."""
    n = a.size - 1
    if n == 0:
        return ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[b[0]]], dt)
    A = np.zeros((n, n))
    A[:, 0] = -a[1:]
    A[:-1, 1:] = np.eye(n - 1)
    B = (b[1:] - a[1:] * b[0]).reshape(n, 1)
    C = np.zeros((1, n))
    C[0, 0] = 1.0
    return ct.ss(A, B, C, [[b[0]]], dt)


# --------------------------------------------------------------------------- simulation


def _check_dtype(dtype: Any) -> np.dtype:
    try:
        dt = np.dtype(dtype)
    except TypeError:
        raise TypeError(
            f"`dtype` must be numpy.float32 or numpy.float64, got {dtype!r}."
        ) from None
    if dt not in (np.dtype(np.float32), np.dtype(np.float64)):
        raise ValueError(f"`dtype` must be numpy.float32 or numpy.float64, got {dt}.")
    return dt


def simulate_sos(
    form: SOSForm | ct.LTI, signal: ArrayLike, *, dtype: DTypeLike = np.float64
) -> NDArray:
    """Run the SOS cascade in direct form II transposed, in the given arithmetic.

    The same operations in the same order as the code of :func:`to_c`: ``x = g e_k``;
    then per section ``y = b0 x + w0``, ``w0 = b1 x − a1 y + w1``, ``w1 = b2 x − a2 y``,
    ``x = y``; ``u_k = x``. Coefficients, gain, input and every intermediate are of
    `dtype` (float32 arithmetic is numpy float32 end to end, as a C ``float``
    implementation without fused multiply-add computes it). Zero initial state.

    Parameters
    ----------
    form : SOSForm or control.TransferFunction or control.StateSpace
        The controller; a model is converted by :func:`to_sos`.
    signal : array_like, shape (N,)
        Input samples ``e_k``, finite.
    dtype : {numpy.float64, numpy.float32}, optional
        Arithmetic.

    Returns
    -------
    ndarray, shape (N,), of `dtype`
        Output samples ``u_k``.

    Examples
    --------
    >>> import numpy as np, hlddc_opt as ho
    >>> from hlddc_opt.export import simulate_sos
    >>> u = simulate_sos(ho.examples.dc_motor().hlddc_note, np.ones(3))
    >>> np.round(u, 4).tolist()
    [4.244, 8.7386, 13.2517]
    """
    sos = _as_sos(form, name="form")
    dt = _check_dtype(dtype)
    x_in = np.asarray(signal, dtype=float)
    if x_in.ndim != 1:
        raise ValueError(f"`signal` must be one-dimensional, got shape {x_in.shape}.")
    if not np.all(np.isfinite(x_in)):
        raise ValueError("`signal` must be finite.")
    cast = dt.type
    coef = sos.sections.astype(dt)
    b0, b1, b2 = ([cast(c) for c in coef[:, j]] for j in range(3))
    a1, a2 = ([cast(c) for c in coef[:, j]] for j in (4, 5))
    g = cast(sos.gain)
    n = sos.n_sections
    w0 = [cast(0)] * n
    w1 = [cast(0)] * n
    x_cast = x_in.astype(dt)
    out = np.empty(x_in.size, dtype=dt)
    for k in range(x_in.size):
        x = g * x_cast[k]
        for i in range(n):
            y = b0[i] * x + w0[i]
            w0[i] = b1[i] * x - a1[i] * y + w1[i]
            w1[i] = b2[i] * x - a2[i] * y
            x = y
        out[k] = x
    return out


# --------------------------------------------------------------------------- JSON


def _complex_list(x: NDArray) -> list[list[float]]:
    x = np.asarray(x, dtype=complex)
    return [[float(v.real), float(v.imag)] for v in x]


def to_json(
    controller: ct.LTI,
    *,
    integrator_tol: float = 1e-9,
    name: str | None = None,
    metadata: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """All forms of a discrete controller as a plain, JSON-ready dict.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace
        Discrete-time, SISO, proper controller, dt = T.
    integrator_tol : float, optional
        Passed to :func:`to_sos`.
    name : str, optional
        A label stored in the document.
    metadata : dict, optional
        Extra JSON-serialisable entries stored under ``"metadata"``.

    Returns
    -------
    dict
        ``format``, ``version``, ``name``, ``dt``, ``convention``, ``source``
        (``"tf"`` or ``"ss"``), ``transfer_function`` (``num``, ``den`` in
        descending powers of z, as given), ``state_space`` (``A``, ``B``, ``C``,
        ``D``; for a state-space input only), ``zpk`` (``zeros``, ``poles`` as
        ``[re, im]`` pairs, ``gain``), ``sos`` (:meth:`SOSForm.to_dict`),
        ``difference_equation`` (``b``, ``a``). Plain lists and floats only; all
        finite.

    Examples
    --------
    >>> import json, hlddc_opt as ho
    >>> from hlddc_opt.export import from_json, to_json
    >>> K = ho.examples.dc_motor().hlddc_note
    >>> doc = json.loads(json.dumps(to_json(K)))
    >>> from_json(doc).num[0][0].tolist() == K.num[0][0].tolist()
    True
    """
    if not isinstance(controller, ct.TransferFunction | ct.StateSpace):
        raise TypeError(
            "`controller` must be a discrete control.TransferFunction or control.StateSpace, "
            f"got {type(controller).__name__}."
        )
    _check_controller(controller)
    if name is not None and not isinstance(name, str):
        raise TypeError(f"`name` must be a str or None, got {type(name).__name__}.")
    if metadata is not None and not isinstance(metadata, dict):
        raise TypeError(f"`metadata` must be a dict or None, got {type(metadata).__name__}.")
    from . import __version__

    form = to_sos(controller, integrator_tol=integrator_tol)
    zeros, poles, k = _zpk(controller)
    b, a = difference_equation(controller)
    if isinstance(controller, ct.TransferFunction):
        num, den = _tf_coefficients(controller, "controller")
        source = "tf"
        ss_entry = None
    else:
        tf = ct.tf(*difference_equation(controller), controller.dt)
        num, den = _tf_coefficients(tf, "controller")
        source = "ss"
        A, B, C, D = ss_matrices(controller)
        ss_entry = {"A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "D": D.tolist()}
    doc: dict[str, Any] = {
        "format": JSON_FORMAT,
        "version": JSON_VERSION,
        "generator": f"hlddc_opt {__version__}",
        "name": name,
        "dt": float(controller.dt),
        "convention": (
            "u_k = K(z) e_k, e_k = r_k - y_k the control error read at instant k T; "
            "u_k is held (zero-order hold) until (k+1) T"
        ),
        "source": source,
        "transfer_function": {
            "variable": "z",
            "num": num.tolist(),
            "den": den.tolist(),
        },
        "zpk": {
            "variable": "z",
            "zeros": _complex_list(zeros),
            "poles": _complex_list(poles),
            "gain": k,
        },
        "sos": form.to_dict(),
        "difference_equation": {
            "variable": "z^-1",
            "equation": "u_k = sum_i b_i e_(k-i) - sum_(i>=1) a_i u_(k-i)",
            "b": b.tolist(),
            "a": a.tolist(),
        },
    }
    if ss_entry is not None:
        doc["state_space"] = ss_entry
    if metadata is not None:
        doc["metadata"] = metadata
    try:
        json.dumps(doc, allow_nan=False)
    except (TypeError, ValueError) as err:
        raise ValueError(f"`metadata` is not plain JSON data: {err}") from None
    return doc


def write_json(controller: ct.LTI, path: str | os.PathLike, **options: Any) -> Path:
    """Write :func:`to_json` of `controller` to `path` (UTF-8, indented); return the path.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace
        Discrete SISO controller.
    path : str or os.PathLike
        Output file.
    **options
        Keyword options of :func:`to_json`.
    """
    doc = to_json(controller, **options)
    out = Path(path)
    out.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return out


def _complex_array(pairs: Any, what: str) -> NDArray[np.complex128]:
    arr = np.asarray(pairs, dtype=float).reshape(-1, 2) if len(pairs) else np.zeros((0, 2))
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`source`: {what} must be finite.")
    return arr[:, 0] + 1j * arr[:, 1]


def from_json(
    source: dict[str, Any] | str | os.PathLike,
    *,
    form: Literal["tf", "ss", "zpk", "sos"] | None = None,
) -> ct.TransferFunction | ct.StateSpace | SOSForm:
    """Controller from a :func:`to_json` document.

    Parameters
    ----------
    source : dict or str or os.PathLike
        The document, or the path of a file written by :func:`write_json`.
    form : {"tf", "ss", "zpk", "sos"}, optional
        What to rebuild: the transfer function (``"tf"``, coefficients as stored),
        the state space (``"ss"``, only for a state-space export), the transfer
        function from zeros, poles and gain (``"zpk"``) or the :class:`SOSForm`
        (``"sos"``). Default: the exported model's own type (``"tf"`` or ``"ss"``),
        identical to it.

    Returns
    -------
    control.TransferFunction or control.StateSpace or SOSForm
    """
    forms = ("tf", "ss", "zpk", "sos")
    if form is not None and form not in forms:
        raise ValueError(f"`form` must be one of {forms} or None, got {form!r}.")
    if isinstance(source, str | os.PathLike):
        doc = json.loads(Path(source).read_text(encoding="utf-8"))
    elif isinstance(source, dict):
        doc = source
    else:
        raise TypeError(f"`source` must be a dict or a path, got {type(source).__name__}.")
    if doc.get("format") != JSON_FORMAT:
        raise ValueError(
            f"`source` is not an {JSON_FORMAT} document (format={doc.get('format')!r})."
        )
    if int(doc.get("version", -1)) > JSON_VERSION:
        raise ValueError(f"`source` has version {doc.get('version')}, newer than {JSON_VERSION}.")
    missing = [k for k in ("dt", "transfer_function", "zpk", "sos") if k not in doc]
    if missing:
        raise ValueError(f"`source` lacks the key(s) {missing}.")
    dt = float(doc["dt"])
    form = form or doc.get("source", "tf")
    if form == "sos":
        return SOSForm.from_dict(doc["sos"])
    if form == "ss":
        if "state_space" not in doc:
            raise ValueError("`form` = 'ss': `source` holds no state space (a TF export).")
        m = doc["state_space"]
        n = len(m["A"])
        A = np.asarray(m["A"], dtype=float).reshape(n, n)
        B = np.asarray(m["B"], dtype=float).reshape(n, 1)
        C = np.asarray(m["C"], dtype=float).reshape(1, n)
        return ct.ss(A, B, C, np.asarray(m["D"], dtype=float).reshape(1, 1), dt)
    if form == "zpk":
        z = _complex_array(doc["zpk"]["zeros"], "zeros")
        p = _complex_array(doc["zpk"]["poles"], "poles")
        k = float(doc["zpk"]["gain"])
        num = k * np.real(np.poly(z)) if z.size else np.array([k])
        den = np.real(np.poly(p)) if p.size else np.ones(1)
        return ct.tf(num, den, dt)
    tf = doc["transfer_function"]
    return ct.tf(np.asarray(tf["num"], dtype=float), np.asarray(tf["den"], dtype=float), dt)


# --------------------------------------------------------------------------- C code

# fmt: off
_C_KEYWORDS = frozenset((
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double",
    "else", "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long",
    "register", "restrict", "return", "short", "signed", "sizeof", "static", "struct",
    "switch", "typedef", "union", "unsigned", "void", "volatile", "while", "_Bool",
    "_Complex", "_Imaginary",
))
# fmt: on
_C_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _check_c_name(name: Any) -> str:
    if not isinstance(name, str):
        raise TypeError(f"`name` must be a str, got {type(name).__name__}.")
    if not _C_IDENT.match(name):
        raise ValueError(
            f"`name` must be a valid C identifier ([A-Za-z_][A-Za-z0-9_]*), got {name!r}."
        )
    if name in _C_KEYWORDS:
        raise ValueError(f"`name` must not be a C keyword, got {name!r}.")
    if name.startswith("__") or re.match(r"_[A-Z]", name):
        raise ValueError(f"`name` must not be a reserved C identifier (__x, _X), got {name!r}.")
    return name


def _c_literal(x: float, precision: str) -> str:
    if precision == "float":
        return f"{float(np.float32(x)):.8e}f"
    return f"{float(x):.16e}"


def to_c(
    controller: ct.LTI | SOSForm,
    *,
    precision: Literal["double", "float"] = "double",
    name: str = "hlddc_controller",
    integrator_tol: float = 1e-9,
) -> str:
    """A self-contained C99 source implementing the controller as an SOS cascade.

    The source needs no header and no library. Its first part (between
    ``#ifndef NAME_H`` and ``#endif``) declares the state type and the two
    functions; copy it into ``name.h`` to call the controller from other files::

        typedef struct { <real> w[N][2]; } name_state;
        void   name_reset(name_state *s);               /* zero state  */
        <real> name_step(name_state *s, <real> e);      /* u_k from e_k */

    Call ``name_step`` once per sampling period with ``e_k = r_k − y_k``; it returns
    ``u_k`` (``u_k = K(z) e_k``). The arithmetic is that of :func:`simulate_sos`
    (the gain on the input, then direct form II transposed per section), so the
    two agree to the last bit when the compiler does not fuse multiply-adds
    (``-ffp-contract=off``; the default of GCC under ``-std=c99``).

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace or SOSForm
        Discrete SISO controller (converted by :func:`to_sos`) or its sections.
    precision : {"double", "float"}, optional
        C type of coefficients, state and arithmetic. Coefficients are written
        with 17 significant digits (double) or, rounded to float32, with 9 and the
        ``f`` suffix (float): both read back exactly.
    name : str, optional
        Prefix of every C name (a valid C identifier, not a keyword).
    integrator_tol : float, optional
        Passed to :func:`to_sos`.

    Returns
    -------
    str
        The C source.

    Raises
    ------
    ValueError
        If `precision` or `name` is invalid.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> from hlddc_opt.export import to_c
    >>> src = to_c(ho.examples.dc_motor().hlddc_note, precision="float", name="motor")
    >>> "float motor_step(motor_state *s, float e)" in src
    True
    """
    if precision not in ("double", "float"):
        raise ValueError(f"`precision` must be 'double' or 'float', got {precision!r}.")
    name = _check_c_name(name)
    form = _as_sos(controller, _check_tol(integrator_tol, "integrator_tol"))
    from . import __version__

    real = precision
    up = name.upper()
    n = form.n_sections
    poles = form.poles()
    rad = float(np.max(np.abs(poles))) if poles.size else 0.0
    if form.integrator_section is None:
        integ = " *                No integrator (no pole at z = 1).\n"
    else:
        integ = (
            f" *                Section {form.integrator_section} is the integrator: "
            "denominator 1 - z^-1,\n"
            " *                its pole exactly at z = 1 in any precision.\n"
        )
    digits = "17 significant digits" if real == "double" else "9 significant digits (float32)"
    b_rows = ",\n".join(
        "    {" + ", ".join(_c_literal(c, real) for c in row[:3]) + "}" for row in form.sections
    )
    a_rows = ",\n".join(
        "    {" + ", ".join(_c_literal(c, real) for c in row[4:]) + "}" for row in form.sections
    )
    return f"""\
/*
 * {name}: discrete controller generated by hlddc_opt {__version__} (hlddc_opt.export.to_c).
 *
 * Sampling time  T = {form.dt!r} s: call {name}_step() once per sampling instant.
 * Convention     u_k = K(z) e_k. e_k = r_k - y_k is the control error read at
 *                instant k T; the returned u_k is applied through the zero-order
 *                hold until instant (k+1) T.
 * Form           cascade of {n} second-order section(s), direct form II transposed,
 *                overall gain applied to e_k first:
 *                K(z) = g * prod_i (b0_i + b1_i z^-1 + b2_i z^-2) / (1 + a1_i z^-1 + a2_i z^-2)
{integ} *                Order {form.order}, largest pole modulus {rad:.6f}.
 * Precision      {real}: coefficients, state and arithmetic; coefficients written
 *                with {digits}.
 *                Agrees with hlddc_opt.export.simulate_sos to the last bit when
 *                multiply-adds are not fused (-ffp-contract=off).
 * Usage          {name}_state s; {name}_reset(&s);
 *                every period: u = {name}_step(&s, r - y);
 */

/* ---- interface (copy into {name}.h to call from other files) ---- */
#ifndef {up}_H
#define {up}_H

#define {up}_N_SECTIONS {n}
#define {up}_SAMPLING_TIME {form.dt!r}

typedef struct {{
    {real} w[{up}_N_SECTIONS][2]; /* DF2T registers of each section */
}} {name}_state;

void {name}_reset({name}_state *s);
{real} {name}_step({name}_state *s, {real} e);

#endif /* {up}_H */

/* ---- implementation ---- */
static const {real} {name}_gain = {_c_literal(form.gain, real)};

/* numerators b0, b1, b2 of each section */
static const {real} {name}_b[{up}_N_SECTIONS][3] = {{
{b_rows}
}};

/* denominators a1, a2 of each section (a0 = 1) */
static const {real} {name}_a[{up}_N_SECTIONS][2] = {{
{a_rows}
}};

void {name}_reset({name}_state *s)
{{
    int i;
    for (i = 0; i < {up}_N_SECTIONS; ++i) {{
        s->w[i][0] = 0;
        s->w[i][1] = 0;
    }}
}}

{real} {name}_step({name}_state *s, {real} e)
{{
    {real} x = {name}_gain * e;
    int i;
    for (i = 0; i < {up}_N_SECTIONS; ++i) {{
        const {real} *b = {name}_b[i];
        const {real} *a = {name}_a[i];
        {real} *w = s->w[i];
        const {real} y = b[0] * x + w[0];
        w[0] = b[1] * x - a[0] * y + w[1];
        w[1] = b[2] * x - a[1] * y;
        x = y;
    }}
    return x;
}}
"""


def write_c(controller: ct.LTI | SOSForm, path: str | os.PathLike, **options: Any) -> Path:
    """Write :func:`to_c` of `controller` to `path`; return the path.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace or SOSForm
        Discrete SISO controller.
    path : str or os.PathLike
        Output file (``.c``).
    **options
        Keyword options of :func:`to_c` (``precision``, ``name``, ``integrator_tol``).
    """
    out = Path(path)
    out.write_text(to_c(controller, **options), encoding="utf-8")
    return out


# --------------------------------------------------------------------------- quantisation

Rounding = str | int
_FORMS = ("tf", "sos")


def _parse_rounding(r: Any) -> tuple[str, int | None, str]:
    """``(kind, digits, label)``; kind in float64, float32, sig, dec."""
    if isinstance(r, bool):
        raise TypeError(f"`roundings` entries must be str or int, got {r!r}.")
    if isinstance(r, int | np.integer):
        if r < 1:
            raise ValueError(f"`roundings`: significant digits must be >= 1, got {r}.")
        return "sig", int(r), f"{int(r)} sig"
    if isinstance(r, str):
        if r in ("float64", "float32"):
            return r, None, r
        m = re.fullmatch(r"\s*(\d+)\s*(sig|dec)\s*", r)
        if m and int(m.group(1)) >= (1 if m.group(2) == "sig" else 0):
            d = int(m.group(1))
            return m.group(2), d, f"{d} {m.group(2)}"
    raise ValueError(
        "`roundings` entries must be 'float64', 'float32', an int n (n significant "
        f"digits), 'Nsig' or 'Ndec' (N decimals), got {r!r}."
    )


def _round(x: NDArray, kind: str, digits: int | None) -> NDArray[np.float64]:
    x = np.asarray(x, dtype=float)
    if kind == "float64":
        return x.copy()
    if kind == "float32":
        return x.astype(np.float32).astype(float)
    if kind == "sig":
        return np.array([float(f"{v:.{digits - 1}e}") for v in x.ravel()]).reshape(x.shape)
    return np.array([float(f"{v:.{digits}f}") for v in x.ravel()]).reshape(x.shape)


def _closed_loop_eigenvalues(plant_d: ct.StateSpace, ctrl: ct.StateSpace) -> NDArray:
    """Eigenvalues of the discrete loop: controller in negative feedback with the plant."""
    ap, bp, cp, dp = ss_matrices(plant_d)
    ak, bk, ck, dk = ss_matrices(ctrl)
    n, m = ap.shape[0], ak.shape[0]
    s = 1.0 + float(dk[0, 0] * dp[0, 0])
    if abs(s) < 1e-12:
        raise ValueError("the loop has an ill-posed algebraic loop (1 + D_K D_P = 0).")
    # u = (Ck xk − Dk Cp xp)/s ; e = −(Cp xp + Dp u)
    u_x = np.hstack([-dk[0, 0] * cp, ck]) / s  # (1, n + m)
    e_x = -(np.hstack([cp, np.zeros((1, m))]) + dp[0, 0] * u_x)
    acl = np.zeros((n + m, n + m))
    acl[:n, :n] = ap
    acl[n:, n:] = ak
    acl[:n] += bp @ u_x
    acl[n:] += bk @ e_x
    return np.linalg.eigvals(acl) if acl.size else np.zeros(0, complex)


@dataclass(frozen=True)
class QuantizationRow:
    """One form under one rounding of its coefficients.

    Attributes
    ----------
    form : str
        ``"tf"`` (direct form, difference-equation coefficients) or ``"sos"``.
    rounding : str
        ``"float64"``, ``"float32"``, ``"n sig"`` (n significant digits) or
        ``"n dec"`` (n decimals).
    max_pole_modulus : float
        Largest modulus of the rebuilt controller's poles, the integrator excepted.
    integrator_pole : complex or None
        The rebuilt controller's pole nearest 1 when the controller has an
        integrator (exactly 1 in SOS form), else None.
    integrator_drift : float or None
        ``|integrator_pole| − 1`` (> 0: the integrator diverges).
    controller_stable : bool
        All poles but the integrator strictly inside the unit circle.
    spectral_radius : float
        Closed-loop spectral radius with the discrete plant (exact, from the model).
    stable : bool
        ``spectral_radius < 1``.
    response_error : float
        Largest relative error of the rebuilt controller's frequency response on
        ``z = e^{jθ}``, ``θ`` in ``[1e-3, π]`` (log-spaced, 400 points).
    """

    form: str
    rounding: str
    max_pole_modulus: float
    integrator_pole: complex | None
    integrator_drift: float | None
    controller_stable: bool
    spectral_radius: float
    stable: bool
    response_error: float

    def as_dict(self) -> dict[str, Any]:
        """Plain data (complex as ``[re, im]``, non-finite as None)."""

        def num(x: float | None) -> float | None:
            return float(x) if x is not None and math.isfinite(x) else None

        ip = self.integrator_pole
        return {
            "form": self.form,
            "rounding": self.rounding,
            "max_pole_modulus": num(self.max_pole_modulus),
            "integrator_pole": None if ip is None else [float(ip.real), float(ip.imag)],
            "integrator_drift": num(self.integrator_drift),
            "controller_stable": bool(self.controller_stable),
            "spectral_radius": num(self.spectral_radius),
            "stable": bool(self.stable),
            "response_error": num(self.response_error),
        }


@dataclass(frozen=True, eq=False)
class QuantizationReport:
    """The rows of :func:`quantization_check` and what they were computed from.

    Attributes
    ----------
    rows : tuple of QuantizationRow
        One per (form, rounding), forms outer.
    dt : float
        Sampling period T (s).
    integrator : bool
        Whether the controller has an integrator (within ``integrator_tol``).
    nominal_spectral_radius : float
        Closed-loop spectral radius with the controller as given.
    forms, roundings : tuple of str
        What was checked (rounding labels).
    controller : control.LTI
        The controller as given.
    plant : control.StateSpace
        The discrete plant of the loop.
    """

    rows: tuple[QuantizationRow, ...]
    dt: float
    integrator: bool
    nominal_spectral_radius: float
    forms: tuple[str, ...]
    roundings: tuple[str, ...]
    controller: ct.LTI = field(repr=False)
    plant: ct.StateSpace = field(repr=False)

    def __iter__(self) -> Iterator[QuantizationRow]:
        return iter(self.rows)

    def __len__(self) -> int:
        return len(self.rows)

    def row(self, form: str, rounding: Rounding) -> QuantizationRow:
        """The row of `form` under `rounding`.

        Parameters
        ----------
        form : {"tf", "sos"}
            The form.
        rounding : str or int
            As given to :func:`quantization_check` (``"float32"``, ``4``, ``"4dec"``)
            or as labelled in the rows (``"4 sig"``, ``"4 dec"``).

        Returns
        -------
        QuantizationRow

        Raises
        ------
        KeyError
            If the report has no such row.
        """
        label = _parse_rounding(rounding)[2]
        for r in self.rows:
            if r.form == form and r.rounding == label:
                return r
        raise KeyError(f"no row for form={form!r}, rounding={label!r}.")

    def as_dict(self) -> dict[str, Any]:
        """Plain data: the summary and the rows."""
        return {
            "dt": self.dt,
            "integrator": self.integrator,
            "nominal_spectral_radius": float(self.nominal_spectral_radius),
            "rows": [r.as_dict() for r in self.rows],
        }

    def table(self) -> str:
        """A plain-text table of the rows."""
        head = (
            f"{'form':<4} {'rounding':<8} {'max|p| (int. exc.)':>18} {'|p_int|-1':>10} "
            f"{'loop rho':>10} {'loop':>8} {'resp. err':>9}"
        )
        lines = [head, "-" * len(head)]
        for r in self.rows:
            drift = "-" if r.integrator_drift is None else f"{r.integrator_drift:+.1e}"
            mark = "" if r.controller_stable else " !"
            lines.append(
                f"{r.form:<4} {r.rounding:<8} {r.max_pole_modulus:>16.6f}{mark:<2} {drift:>10} "
                f"{r.spectral_radius:>10.6f} {'stable' if r.stable else 'UNSTABLE':>8} "
                f"{r.response_error:>9.1e}"
            )
        if not all(r.controller_stable for r in self.rows):
            lines.append("! controller pole on or outside the unit circle (integrator apart)")
        return "\n".join(lines)


def _discrete_plant(plant: Any, t: float) -> ct.StateSpace:
    from .sampling import discretize

    if not isinstance(plant, ct.TransferFunction | ct.StateSpace):
        raise TypeError(
            "`plant` must be a control.TransferFunction or control.StateSpace, "
            f"got {type(plant).__name__}."
        )
    if plant.ninputs != 1 or plant.noutputs != 1:
        raise ValueError("`plant` must be SISO.")
    if ct.isctime(plant, strict=True):
        return discretize(plant, t)
    check_discrete_model(plant, "plant")
    if not np.isclose(float(plant.dt), t, rtol=1e-12, atol=0):
        raise ValueError(
            f"`plant` is discrete with dt = {plant.dt}, but the controller's is T = {t}."
        )
    return plant if isinstance(plant, ct.StateSpace) else ct.ss(plant)


def quantization_check(
    controller: ct.LTI,
    plant: ct.LTI,
    sampling_time: float | None = None,
    *,
    forms: Sequence[str] = ("tf", "sos"),
    roundings: Sequence[Rounding] = ("float64", "float32", 6, 4),
    integrator_tol: float = 1e-9,
) -> QuantizationReport:
    """What rounding the implemented coefficients does to the controller and the loop.

    For each form (``"tf"``: the difference equation's ``b``, ``a``; ``"sos"``: the
    sections of :func:`to_sos` and the gain) and each rounding, the coefficients are
    rounded, the controller is rebuilt from them (as it runs: direct form, or the
    cascade) and its poles, the closed-loop spectral radius with the discrete plant
    and its frequency-response error are reported.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace
        Discrete SISO controller, dt = T.
    plant : control.TransferFunction or control.StateSpace
        Continuous plant model, discretised by :func:`hlddc_opt.discretize` (ZOH,
        the toolbox's sampling convention), or a discrete plant with dt = T.
    sampling_time : float, optional
        T (s); default ``controller.dt``, with which it must agree.
    forms : sequence of {"tf", "sos"}, optional
        Forms to check.
    roundings : sequence, optional
        ``"float64"`` (the form as computed), ``"float32"``, an int n or ``"nsig"``
        (n significant digits), ``"ndec"`` (n decimals, as the note prints).
    integrator_tol : float, optional
        A pole within this distance of 1 is the integrator (:func:`to_sos`); it is
        reported apart, not in ``max_pole_modulus``.

    Returns
    -------
    QuantizationReport
        One :class:`QuantizationRow` per form and rounding.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> from hlddc_opt.export import quantization_check
    >>> ex = ho.examples.flexible_transmission()
    >>> rep = quantization_check(ex.hlddc_note, ex.plant, roundings=["float64"])
    >>> round(rep.row("tf", "float64").max_pole_modulus, 4)  # as printed in the note
    1.0002
    """
    if not isinstance(controller, ct.TransferFunction | ct.StateSpace):
        raise TypeError(
            "`controller` must be a discrete control.TransferFunction or control.StateSpace, "
            f"got {type(controller).__name__}."
        )
    _check_controller(controller)
    t = float(controller.dt)
    if sampling_time is not None:
        from .data import check_sampling_time

        ts = check_sampling_time(sampling_time)
        if not np.isclose(ts, t, rtol=1e-12, atol=0):
            raise ValueError(f"`sampling_time` = {ts} differs from the controller's dt = {t}.")
    if isinstance(forms, str) or not all(f in _FORMS for f in forms) or not len(forms):
        raise ValueError(f"`forms` must be a non-empty sequence of {_FORMS}, got {forms!r}.")
    if isinstance(roundings, str | int) or not len(roundings):
        raise ValueError(f"`roundings` must be a non-empty sequence, got {roundings!r}.")
    parsed = [_parse_rounding(r) for r in roundings]
    tol = _check_tol(integrator_tol, "integrator_tol")
    plant_d = _discrete_plant(plant, t)

    sos = to_sos(controller, integrator_tol=tol)
    has_int = sos.integrator_section is not None
    b0, a0 = difference_equation(controller)
    ctrl_ss = controller if isinstance(controller, ct.StateSpace) else _direct_form_ss(b0, a0, t)
    eig0 = _closed_loop_eigenvalues(plant_d, ctrl_ss)
    rho0 = float(np.max(np.abs(eig0))) if eig0.size else 0.0

    theta = np.logspace(-3, np.log10(np.pi), 400)
    zg = np.exp(1j * theta)
    with np.errstate(divide="ignore", invalid="ignore"):
        h0 = np.asarray(controller(zg), dtype=complex).reshape(-1)
    scale = np.abs(h0)

    rows = []
    for f in forms:
        for kind, digits, label in parsed:
            if f == "tf":
                b = _round(b0, kind, digits)
                a = _round(a0, kind, digits)
                a[0] = 1.0
                poles = np.roots(a).astype(complex) if a.size > 1 else np.zeros(0, complex)
                ctrl = _direct_form_ss(b, a, t)
                with np.errstate(divide="ignore", invalid="ignore"):
                    h = np.polyval(b[::-1], 1 / zg) / np.polyval(a[::-1], 1 / zg)
            else:
                sec = _round(sos.sections, kind, digits)
                sec[:, 3] = 1.0
                form = SOSForm(
                    sec,
                    float(_round(np.array([sos.gain]), kind, digits)[0]),
                    t,
                    sos.integrator_section,
                )
                poles = form.poles()
                ctrl = form.state_space()
                h = form(zg)
            ip = None
            others = poles
            if has_int and poles.size:
                i = int(np.argmin(np.abs(poles - 1.0)))
                ip = complex(poles[i])
                others = np.delete(poles, i)
            pmax = float(np.max(np.abs(others))) if others.size else 0.0
            eig = _closed_loop_eigenvalues(plant_d, ctrl)
            rho = float(np.max(np.abs(eig))) if eig.size else 0.0
            with np.errstate(divide="ignore", invalid="ignore"):
                err = np.abs(h - h0) / scale
            err = float(np.max(np.where(np.isnan(err), np.inf, err)))
            rows.append(
                QuantizationRow(
                    form=f,
                    rounding=label,
                    max_pole_modulus=pmax,
                    integrator_pole=ip,
                    integrator_drift=None if ip is None else abs(ip) - 1.0,
                    controller_stable=bool(pmax < 1.0),
                    spectral_radius=rho,
                    stable=bool(rho < 1.0),
                    response_error=err,
                )
            )
    return QuantizationReport(
        rows=tuple(rows),
        dt=t,
        integrator=has_int,
        nominal_spectral_radius=rho0,
        forms=tuple(forms),
        roundings=tuple(p[2] for p in parsed),
        controller=controller,
        plant=plant_d,
    )
