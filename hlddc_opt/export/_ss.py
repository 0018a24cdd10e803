"""MIMO controllers for export: the state space that the JSON document and the C code hold.

Second-order sections and difference equations are SISO forms; a p × m controller
is exported as one discrete state space ``x_{k+1} = A x_k + B e_k``,
``u_k = C x_k + D e_k``, in the coordinates it was computed in (a
``StateSpace``: ``DesignResult.system``) or, for a transfer matrix, in the
well-conditioned real coordinates of
:func:`hlddc_opt.realization.conditioned_realization` (python-control cannot
realise a MIMO transfer function without slycot).
"""

from __future__ import annotations

from typing import Any

import control as ct
import numpy as np
from numpy.typing import NDArray

from .._models import check_discrete_model, ss_matrices
from ..realization import conditioned_realization, state_space_response

__all__ = ["check_response", "is_mimo", "matrix", "mimo_matrices"]

Quadruple = tuple[NDArray, NDArray, NDArray, NDArray]


def is_mimo(controller: Any) -> bool:
    """True for a python-control model with more than one input or output."""
    return isinstance(controller, ct.LTI) and (controller.ninputs, controller.noutputs) != (1, 1)


def mimo_matrices(controller: Any, name: str = "controller") -> Quadruple:
    """``(A, B, C, D)`` of a discrete MIMO controller, checked finite, with its dt.

    Parameters
    ----------
    controller : control.StateSpace or control.TransferFunction
        Discrete controller, dt = T > 0, shape (p, m).
    name : str, optional
        Argument name for the messages.

    Returns
    -------
    A, B, C, D : ndarray
        Shapes (n, n), (n, m), (p, n), (p, m).

    Raises
    ------
    TypeError, ValueError
        Not a discrete python-control model, non-finite matrices or dt.
    """
    check_discrete_model(controller, name)
    dt = float(controller.dt)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"`{name}` must have a positive, finite dt, got {controller.dt!r}.")
    if isinstance(controller, ct.StateSpace):
        quad = ss_matrices(controller)
    else:
        quad = conditioned_realization(controller)
    if not all(np.all(np.isfinite(m)) for m in quad):
        raise ValueError(f"`{name}` has non-finite state-space matrices.")
    return quad


def matrix(value: Any, entry: str, where: str, shape: tuple[int, int]) -> NDArray[np.float64]:
    """A finite float matrix of the given shape (an empty one for a zero dimension)."""
    try:
        arr = np.asarray(value, dtype=float)  # a null becomes NaN, refused below
    except (TypeError, ValueError):
        raise ValueError(f"{where}: `{entry}` must be a matrix of numbers.") from None
    if arr.size == 0 and 0 in shape:
        return np.zeros(shape)
    if arr.shape != shape:
        raise ValueError(
            f"{where}: `{entry}` must have shape {shape} for the document's `shape` and "
            f"`state_space.A`, got {arr.shape}."
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{where}: `{entry}` has non-finite values (NaN, infinity or null).")
    return arr


def check_response(
    quad: Quadruple, theta: NDArray, stored: NDArray, where: str, rtol: float
) -> None:
    """Refuse a state space that no longer gives the `stored` response (p, m, K) at
    ``z = e^{jθ}``. The tolerance of each entry at each point is the first-order change
    of ``K(z) = C R B + D`` (``R = (zI − A)⁻¹``) under relative changes of `rtol` in
    every matrix entry: ``rtol (|C| |RB| + |CR| |B| + |CR| |A| |RB| + |D|)``, entrywise
    absolute values."""
    A, B, C, D = quad
    z = np.exp(1j * theta)
    with np.errstate(all="ignore"):
        h = state_space_response(A, B, C, D, z)
        bound = np.empty(h.shape)
        for k, zk in enumerate(z):
            b = np.abs(D)
            if A.size:
                m = zk * np.eye(A.shape[0]) - A
                x, y = np.linalg.solve(m, B), np.linalg.solve(m.T, C.T).T  # R B, C R
                ax, ay = np.abs(x), np.abs(y)
                b = b + np.abs(C) @ ax + ay @ np.abs(B) + ay @ np.abs(A) @ ax
            bound[..., k] = b
        diff = np.abs(h - stored)
        ratio = np.where(diff == 0, 0.0, diff / (rtol * bound))
    ratio = np.where(np.isnan(ratio), np.inf, ratio)
    i, j, k = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    if ratio[i, j, k] > 1.0:
        raise ValueError(
            f"{where}: the state space disagrees with the stored response: entry "
            f"({i + 1}, {j + 1}) at z = e^(j{theta[k]:.3g}) differs by {ratio[i, j, k]:.3g} "
            f"times the tolerance (CONSISTENCY_RTOL = {rtol:g}). The document was edited or "
            "corrupted: export the controller again (write_json)."
        )
