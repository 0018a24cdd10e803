"""Second-order sections, difference equation and their simulation.

A discrete SISO controller ``K(z)`` (dt = T) acts on the control error,
``u_k = K(z) e_k`` with ``e_k = r_k − y_k``: called once per sampling instant with
``e_k``, it returns ``u_k``, which the zero-order hold applies until the next
instant (the toolbox's sampled-data convention, :mod:`hlddc_opt.sampling`).

Forms
-----
Direct form (:func:`difference_equation`)
    ``u_k = Σ_{i=0}^{n} b_i e_{k−i} − Σ_{i=1}^{n} a_i u_{k−i}``, ``a_0 = 1``. Compact,
    but the roots of a high-order polynomial are very sensitive to its
    coefficients: printed to 4 decimals, the note's 8th-order flexible-transmission
    controller has a pole at ``|z| ≈ 1.0002``, and once the coefficients are rounded
    the integrator moves off ``z = 1`` (outside the unit circle, ``|z| − 1 ≈ 2e−5``,
    for our 8th-order design at 6 significant digits; see
    :func:`hlddc_opt.analysis.quantization_check`).
Second-order sections (:func:`to_sos`, :class:`SOSForm`)
    ``K(z) = g Π_i (b0_i + b1_i z⁻¹ + b2_i z⁻²)/(1 + a1_i z⁻¹ + a2_i z⁻²)``, poles and
    zeros paired as :func:`scipy.signal.zpk2sos` does (``pairing="nearest"``), with
    the integrator (the pole at ``z = 1``) in a first-order section of its own,
    ``a = [1, −1, 0]``, so that it stays exactly at 1 in any arithmetic. Each section
    runs in direct form II transposed (:func:`simulate_sos`,
    :func:`hlddc_opt.export.to_c`).

Unlike :func:`scipy.signal.zpk2sos`, which pads missing zeros with zeros at the
origin (a time advance), the sections here keep the controller's delays: a zero at
infinity is the factor ``z⁻¹`` in a section's numerator. The product of the
sections is ``K(z)`` itself. This is why the pairing (:mod:`._zpk`) and the product
of the sections (``SOSForm._polynomials``) are written here: ``zpk2sos`` would
advance the output, and :func:`scipy.signal.sos2tf` trims each section's leading
zero ``b0 = 0``, i.e. drops the delay.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np
import scipy.signal as sg
from numpy.typing import ArrayLike, DTypeLike, NDArray

from .._models import check_discrete_model, ss_matrices
from ._zpk import nearest, pair_nearest, section, tf_coefficients, zpk

__all__ = ["SOSForm", "difference_equation", "simulate_sos", "to_sos"]

# --------------------------------------------------------------------------- checks


def _check_controller(controller: Any, name: str = "controller") -> ct.LTI:
    """A discrete SISO TF/SS with finite coefficients, proper."""
    check_discrete_model(controller, name)
    if controller.ninputs != 1 or controller.noutputs != 1:
        raise ValueError(
            f"`{name}` must be SISO, got {controller.noutputs} outputs and "
            f"{controller.ninputs} inputs: second-order sections and difference equations are "
            "SISO forms; a MIMO controller is exported as its state space (to_json, to_c)."
        )
    if isinstance(controller, ct.TransferFunction):
        num, den = tf_coefficients(controller, name)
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


def _check_tol(value: Any, name: str) -> float:
    try:
        tol = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"`{name}` must be a non-negative number, got {value!r}.") from None
    if not (np.isfinite(tol) and tol >= 0):
        raise ValueError(f"`{name}` must be a non-negative finite number, got {value!r}.")
    return tol


@dataclass(frozen=True, eq=False)
class SOSForm:
    """A discrete controller as a cascade of second-order sections in ``z⁻¹``.

    ``K(z) = gain · Π_i (b0_i + b1_i z⁻¹ + b2_i z⁻²)/(1 + a1_i z⁻¹ + a2_i z⁻²)``;
    each section runs in direct form II transposed (:func:`simulate_sos`,
    :func:`hlddc_opt.export.to_c`).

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
        """Numerator (gain included) and denominator in ascending powers of ``z⁻¹``.

        Not :func:`scipy.signal.sos2tf`: it trims each section's leading zero, so a
        delay ``[0, b1, b2]`` (``b0 = 0``) is lost (``sos2tf([[0, 1, 0, 1, -0.5, 0]])``
        gives the numerator ``[1, 0]``, not ``[0, 1, 0]``).
        """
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
        """Rebuild from :meth:`to_dict` output (or the ``"sos"`` entry of a JSON export).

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
    _check_controller(controller)
    dt = float(controller.dt)
    zeros, poles, k = zpk(controller)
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
            j = nearest(z, 1.0, "real")
            integ_row = section([(z[j], False)], [])
            z = np.delete(z, j)
        else:
            integ_row = section([], [])
        integ_row[3:] = [1.0, -1.0, 0.0]
        if z.size > p.size:  # all zeros complex: a padding pole at the origin
            p = np.append(p, 0.0)
    if p.size:
        sections = pair_nearest(z, p)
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
    _check_controller(controller)
    if isinstance(controller, ct.TransferFunction):
        num, den = tf_coefficients(controller, "controller")
    else:
        zeros, poles, k = zpk(controller)
        den = np.real(np.poly(poles)) if poles.size else np.ones(1)
        num = k * np.real(np.poly(zeros)) if zeros.size else np.array([k])
    lead = den[0]
    a = den / lead
    b = np.zeros_like(a)
    b[a.size - num.size :] = num / lead
    return b, a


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

    The operations of the code of :func:`hlddc_opt.export.to_c`, in its order:
    ``x = g e_k``; then per section ``y = b0 x + w0``, ``w0 = b1 x − a1 y + w1``,
    ``w1 = b2 x − a2 y``, ``x = y``; ``u_k = x``. Zero initial state. In float64,
    :func:`scipy.signal.sosfilt` runs the sections on ``g e`` (the same operations;
    measured equal to the double C code to the last bit on x86-64). In float32,
    coefficients, gain, input and every intermediate are numpy float32, one
    operation at a time, as a C ``float`` implementation without fused
    multiply-add computes them.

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
    if dt == np.float32:
        return _df2t_float32(sos, x_in)
    if x_in.size == 0:  # sosfilt cannot reshape an empty signal
        return np.zeros(0)
    return sg.sosfilt(np.array(sos.sections), sos.gain * x_in)  # sosfilt needs a writable copy


def _df2t_float32(sos: SOSForm, signal: NDArray) -> NDArray[np.float32]:
    """The cascade in numpy float32, operation for operation the C code of ``to_c``.

    Hand-written on purpose: each operation is one numpy float32 operation, never
    fused into a multiply-add, so this loop is the float32 C code bit for bit
    (compiled without contraction, ``-ffp-contract=off``), whatever the build of
    :func:`scipy.signal.sosfilt`.
    """
    f32 = np.float32
    coef = sos.sections.astype(f32)
    b0, b1, b2 = ([f32(c) for c in coef[:, j]] for j in range(3))
    a1, a2 = ([f32(c) for c in coef[:, j]] for j in (4, 5))
    g = f32(sos.gain)
    n = sos.n_sections
    w0 = [f32(0)] * n
    w1 = [f32(0)] * n
    x_cast = signal.astype(f32)
    out = np.empty(signal.size, dtype=f32)
    for k in range(signal.size):
        x = g * x_cast[k]
        for i in range(n):
            y = b0[i] * x + w0[i]
            w0[i] = b1[i] * x - a1[i] * y + w1[i]
            w1[i] = b2[i] * x - a2[i] * y
            x = y
        out[k] = x
    return out
