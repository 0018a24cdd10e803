"""Additive (modal) decompositions of state-space models.

``H(x) = D + C (xI − A)⁻¹ B`` is split as ``H = D + H_1 + H_2`` where the poles of
``H_1`` are the eigenvalues of ``A`` selected by a predicate: an ordered real
Schur form puts them first, and a Sylvester equation removes the coupling,
``T11 X − X T22 = −T12``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.linalg as spla
from numpy.typing import NDArray

__all__ = ["block_diagonal_split", "state_space_response"]

Triple = tuple[NDArray, NDArray, NDArray]


def block_diagonal_split(
    a: NDArray, b: NDArray, c: NDArray, select: Callable[[complex], bool]
) -> tuple[Triple, Triple]:
    """Split ``(A, B, C)`` into the modes selected by `select` and the others.

    Parameters
    ----------
    a, b, c : ndarray
        Real state-space matrices, shapes (n, n), (n, m), (p, n).
    select : callable
        ``select(eigenvalue) -> bool``; must give the same answer for both
        members of a conjugate pair.

    Returns
    -------
    (A1, B1, C1), (A2, B2, C2)
        The selected part and the rest; ``C1 (xI − A1)⁻¹ B1 + C2 (xI − A2)⁻¹ B2``
        equals ``C (xI − A)⁻¹ B``.
    """
    n = a.shape[0]
    if n == 0:
        empty = (np.zeros((0, 0)), np.zeros((0, b.shape[1])), np.zeros((c.shape[0], 0)))
        return empty, empty
    t, z, sdim = spla.schur(a, output="real", sort=lambda x, y: bool(select(complex(x, y))))
    bt = z.T @ b
    ct_ = c @ z
    k = int(sdim)
    t11, t12, t22 = t[:k, :k], t[:k, k:], t[k:, k:]
    if 0 < k < n:
        x = spla.solve_sylvester(t11, -t22, -t12)
    else:
        x = np.zeros((k, n - k))
    b1 = bt[:k] - x @ bt[k:]
    c2 = ct_[:, :k] @ x + ct_[:, k:]
    return (t11, b1, ct_[:, :k]), (t22, bt[k:], c2)


def state_space_response(
    a: NDArray, b: NDArray, c: NDArray, d: NDArray, points: NDArray
) -> NDArray[np.complex128]:
    """``D + C (xI − A)⁻¹ B`` at complex `points`, shape (p, m, N).

    Batched solves on the Hessenberg form of ``A``, in chunks of bounded memory.

    Parameters
    ----------
    a, b, c, d : ndarray
        State-space matrices, shapes (n, n), (n, m), (p, n), (p, m).
    points : ndarray
        Complex evaluation points.

    Returns
    -------
    ndarray, shape (p, m, N)
    """
    pts = np.asarray(points, dtype=complex).ravel()
    p, m = d.shape
    n = a.shape[0]
    out = np.empty((p, m, pts.size), dtype=complex)
    if n == 0:
        out[:] = d[..., None]
        return out
    h, q = spla.hessenberg(a, calc_q=True)
    bq = (q.T @ b).astype(complex)
    cq = c @ q
    eye = np.eye(n)
    chunk = max(1, 2**20 // (n * n))  # bounded memory for the batched solves
    for start in range(0, pts.size, chunk):
        x = pts[start : start + chunk]
        lhs = x[:, None, None] * eye - h  # (k, n, n)
        sol = np.linalg.solve(lhs, np.broadcast_to(bq, (x.size, n, m)))
        out[..., start : start + chunk] = np.moveaxis(cq @ sol, 0, -1) + d[..., None]
    return out
