"""Checks and conversions of python-control models at the public boundary (private)."""

from __future__ import annotations

from typing import Any

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import ArrayLike, NDArray

from .realization import state_space_response

__all__ = [
    "check_continuous_model",
    "check_discrete_model",
    "check_positive_int",
    "check_same_dt",
    "dc_gain",
    "discrete_response",
    "evaluate_model",
    "is_static",
    "model_zeros",
    "ss_matrices",
    "to_transfer_function",
]


def _is_lti(sys: Any) -> bool:
    return isinstance(sys, ct.TransferFunction | ct.StateSpace)


def is_static(sys: ct.LTI) -> bool:
    """True for a model without dynamics (a constant gain)."""
    if isinstance(sys, ct.StateSpace):
        return sys.nstates == 0
    tf = sys
    return all(
        np.trim_zeros(np.atleast_1d(tf.den[i][j]), "f").size <= 1
        and np.trim_zeros(np.atleast_1d(tf.num[i][j]), "f").size <= 1
        for i in range(tf.noutputs)
        for j in range(tf.ninputs)
    )


def check_continuous_model(sys: Any, name: str, *, proper: bool = True) -> ct.LTI:
    """Return `sys` if it is a continuous-time TF/SS model, else raise.

    With ``proper=True`` an improper transfer function is refused.
    """
    if not _is_lti(sys):
        raise TypeError(
            f"`{name}` must be a continuous-time control.TransferFunction or "
            f"control.StateSpace, got {type(sys).__name__}."
        )
    if sys.dt is None and is_static(sys):
        # python-control gives static gains dt=None ("any time base"): that is no
        # discrete model; the caller decides whether a static model makes sense
        return sys
    if not ct.isctime(sys, strict=True):
        raise ValueError(
            f"`{name}` must be continuous-time (dt=0), got a discrete-time model (dt={sys.dt})."
        )
    if proper and isinstance(sys, ct.TransferFunction):
        for i in range(sys.noutputs):
            for j in range(sys.ninputs):
                num = np.trim_zeros(np.atleast_1d(sys.num[i][j]), "f")
                den = np.trim_zeros(np.atleast_1d(sys.den[i][j]), "f")
                if num.size > den.size:
                    raise ValueError(
                        f"`{name}` must be proper (numerator degree <= denominator degree)."
                    )
    return sys


def check_discrete_model(sys: Any, name: str) -> ct.LTI:
    """Return `sys` if it is a discrete-time TF/SS model with a numeric dt, else raise."""
    if not _is_lti(sys):
        raise TypeError(
            f"`{name}` must be a discrete-time control.TransferFunction or "
            f"control.StateSpace, got {type(sys).__name__}."
        )
    if ct.isctime(sys, strict=True):
        raise ValueError(f"`{name}` must be discrete-time (dt = T > 0), got a continuous model.")
    if sys.dt is True or sys.dt is None:
        raise ValueError(f"`{name}` must have a numeric sampling time, got dt={sys.dt}.")
    return sys


def model_zeros(sys: ct.LTI) -> NDArray[np.complex128]:
    """The finite transmission zeros of a square model, as :func:`control.zeros` gives
    them without Slycot.

    For a state space, the finite generalised eigenvalues of ``[[A, B], [C, D]]`` and
    ``[[I, 0], [0, 0]]`` (python-control's own fallback, the same LAPACK call): without
    Slycot installed python-control tries to import it at every call, which cost ten
    times the eigenvalues (measured: 0.4 ms per call, 760 calls in a sampling sweep).
    A transfer function goes to :func:`control.zeros`.
    """
    if not isinstance(sys, ct.StateSpace) or sys.ninputs != sys.noutputs:
        return np.atleast_1d(ct.zeros(sys)).astype(complex)
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = a.shape[0]
    if n == 0:
        return np.zeros(0, dtype=complex)
    pencil = np.block([[a, b], [c, d]])
    m = np.zeros_like(pencil)
    m[:n, :n] = np.eye(n)
    z = spla.eigvals(pencil, m, overwrite_a=True)
    return z[np.isfinite(z)].astype(complex)


def ss_matrices(sys: ct.LTI) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """State-space matrices ``(A, B, C, D)`` of a TF or SS model, as float arrays."""
    s = sys if isinstance(sys, ct.StateSpace) else ct.ss(sys)
    return (
        np.array(s.A, dtype=float).reshape(s.nstates, s.nstates),
        np.array(s.B, dtype=float).reshape(s.nstates, s.ninputs),
        np.array(s.C, dtype=float).reshape(s.noutputs, s.nstates),
        np.array(s.D, dtype=float).reshape(s.noutputs, s.ninputs),
    )


#: points per batched solve of :func:`evaluate_model` (bounds its memory: 4096 n² values)
_BATCH = 4096


def evaluate_model(sys: ct.LTI, points: ArrayLike) -> NDArray[np.complex128]:
    """Response of `sys` at complex `points`, shape ``(p, m, N)``.

    A state space of two or more states is evaluated as python-control's fallback does
    (``C (xI − A)⁻¹ B + D`` with one LAPACK solve per point, the same values to the last
    bit), but with the solves batched: python-control loops over the points in Python
    (measured: the DC motor's discretised reference on 500 points, 26 ms against
    0.5 ms). A point where ``xI − A`` is singular leaves it to python-control.
    """
    pts = np.atleast_1d(np.asarray(points, dtype=complex))
    if isinstance(sys, ct.StateSpace) and sys.nstates > 1 and pts.ndim == 1:
        a, b, c, d = ss_matrices(sys)
        n = a.shape[0]
        out = np.empty((pts.size, *d.shape), dtype=complex)
        try:
            for i in range(0, pts.size, _BATCH):
                x = pts[i : i + _BATCH]
                rhs = np.broadcast_to(b, (x.size, *b.shape))
                out[i : i + _BATCH] = (
                    c @ np.linalg.solve(x[:, None, None] * np.eye(n) - a, rhs) + d
                )
        except np.linalg.LinAlgError:
            pass
        else:
            return np.ascontiguousarray(np.moveaxis(out, 0, -1))  # (p, m, N), as python-control
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.asarray(sys(pts, squeeze=False), dtype=complex)
    return out.reshape(sys.noutputs, sys.ninputs, pts.size)


def dc_gain(sys: ct.LTI) -> NDArray:
    """Static gain ``H(0)`` (continuous) or ``H(1)`` (discrete), shape (p, m)."""
    pt = 0.0 if ct.isctime(sys, strict=True) else 1.0
    return evaluate_model(sys, [pt])[..., 0]


def discrete_response(model: ct.LTI, omega: ArrayLike) -> NDArray[np.complex128]:
    """Response of a discrete `model` on ``z = e^{jωT}`` (``T = model.dt``), shape (p, m, N).

    Evaluated from a state space (batched Hessenberg solves), never from
    polynomial coefficients, which lose their digits near clustered poles.
    """
    check_discrete_model(model, "model")
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    a, b, c, d = ss_matrices(model)
    return state_space_response(a, b, c, d, np.exp(1j * w * float(model.dt)))


def to_transfer_function(sys: ct.LTI) -> ct.TransferFunction:
    """SISO model as a ``TransferFunction`` with a monic denominator.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        SISO model, continuous or discrete.

    Returns
    -------
    control.TransferFunction
        Same dt; leading numerator zeros above the denominator degree trimmed.

    Raises
    ------
    ValueError
        For a MIMO model (a transfer matrix is not one transfer function).
    """
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ValueError(
            f"a SISO model is needed here, got {sys.noutputs}x{sys.ninputs}; a MIMO "
            "controller stays a state space."
        )
    tf = sys if isinstance(sys, ct.TransferFunction) else ct.tf(sys)
    num = np.atleast_1d(np.asarray(tf.num[0][0], dtype=float))
    den = np.atleast_1d(np.asarray(tf.den[0][0], dtype=float))
    den_t = np.trim_zeros(den, "f")
    lead = den_t[0]
    num = num / lead
    den_t = den_t / lead
    if num.size > den_t.size:
        num = num[num.size - den_t.size :]
    return ct.tf(num, den_t, tf.dt)


def transfer_form_drift(tf: ct.TransferFunction, ss: ct.StateSpace) -> str | None:
    """Why the coefficients of `tf` do not hold the poles of `ss`, or None when they do.

    The roots of a polynomial with clustered roots move by about ``ε^{1/k}`` for a
    cluster of ``k`` when its coefficients are rounded (``ε`` = 2.2e-16): five poles
    of a controller within 0.006 of ``z = 1`` (a noisy fit of the flexible
    transmission, order 8) came back from the transfer function up to 0.0027 outside
    the unit circle, the state space's all inside. Reported when a pole of the
    transfer function is outside the closed unit disk (beyond 1e-9) and no pole of the
    state space is.
    """
    p_tf = np.abs(np.roots(np.asarray(tf.den[0][0], dtype=float)))
    p_ss = np.abs(np.linalg.eigvals(ss.A)) if ss.nstates else np.zeros(0)
    r_tf = float(p_tf.max(initial=0.0))
    r_ss = float(p_ss.max(initial=0.0))
    if r_tf <= 1 + 1e-9 or r_ss > 1 + 1e-9:
        return None
    return (
        f"the transfer-function coefficients of this order-{ss.nstates} controller put "
        f"a pole at |z| = {r_tf:.6g} where its state space has all of them within "
        f"{r_ss:.6g} (poles clustered near the unit circle): implement the state space "
        "`res.system` or its second-order sections (`ho.export.to_sos(res.system)`), "
        "whose poles are exact."
    )


def check_positive_int(value: Any, name: str, *, minimum: int = 1, none: bool = False) -> Any:
    """`value` as an int ``>= minimum`` (or None when `none`), else TypeError/ValueError."""
    if value is None and none:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        what = "a positive integer" + (" or None" if none else "")
        raise TypeError(f"`{name}` must be {what}, got {value!r}.")
    if value < minimum:
        raise ValueError(f"`{name}` must be >= {minimum}, got {value}.")
    return int(value)


def check_same_dt(model: ct.LTI, sampling_time: float, name: str) -> ct.LTI:
    """`model` if it is discrete with ``dt == sampling_time`` (relative 1e-12), else raise."""
    check_discrete_model(model, name)
    if not np.isclose(float(model.dt), sampling_time, rtol=1e-12, atol=0):
        raise ValueError(
            f"`{name}` must have dt = sampling_time = {sampling_time:g}, got {model.dt}."
        )
    return model
