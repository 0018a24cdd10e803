"""State-space realisations: well-conditioned ones, and additive (modal) splits.

:func:`conditioned_realization` gives a model (transfer function or state
space) real coordinates in which matrix exponentials and eigenvalues are
accurate: a cascade of first- and second-order real sections built from the
poles and zeros (never the companion form of the coefficients), then a diagonal
power-of-two balancing, which changes no digit of the transfer function.

``H(x) = D + C (xI − A)⁻¹ B`` is split as ``H = D + H_1 + H_2`` where the poles of
``H_1`` are the eigenvalues of ``A`` selected by a predicate: an ordered real
Schur form puts them first, and a Sylvester equation removes the coupling,
``T11 X − X T22 = −T12``.
"""

from __future__ import annotations

from collections.abc import Callable

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import NDArray

__all__ = ["block_diagonal_split", "conditioned_realization", "state_space_response"]

Triple = tuple[NDArray, NDArray, NDArray]
Quadruple = tuple[NDArray, NDArray, NDArray, NDArray]


def conditioned_realization(sys: ct.LTI) -> Quadruple:
    """A real, well-conditioned realisation ``(A, B, C, D)`` of a TF or SS model.

    python-control turns a transfer function into its companion form, whose
    entries are the polynomial coefficients: for a Padé(10) delay times a lag
    ``‖A‖ ≈ 1e15`` and every matrix exponential on it fails. Here instead:

    * a SISO transfer function becomes a cascade of real sections of order one
      or two (a pole pair or a real pole, each with its nearest zeros), built from
      the roots of its numerator and denominator;
    * a MIMO transfer function stacks the cascades of its entries (column by
      column), then keeps the controllable and observable part (orthogonal
      staircase; directions below 1e-10 of the scale dropped), so that the
      copies of a pole shared by several entries do not become spurious
      eigenvalues (a reduction mixes the entries' states: each entry is then
      exact to ~1e-14 of its peak, its roll-off beyond that level is not kept);
    * a state space keeps its coordinates up to the balancing below.

    Each is then balanced by a diagonal similarity of powers of two
    (:func:`scipy.linalg.matrix_balance` of ``[[A, B], [C, 0]]``), which is exact
    in floating point. Works for continuous and discrete models alike (the
    variable, ``s`` or ``z``, does not enter). Padé(10)·1/(s+1): ``‖A‖ = 109``,
    frequency response equal to the TF's to 3e-14 relative.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        Proper model, any dt, shape (p, m).

    Returns
    -------
    A, B, C, D : ndarray
        Shapes (n, n), (n, m), (p, n), (p, m), float.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from hlddc_opt.realization import conditioned_realization
    >>> P = ct.tf(*ct.pade(0.5, 10)) * ct.tf([1], [1, 1])
    >>> a, b, c, d = conditioned_realization(P)
    >>> bool(np.linalg.norm(a, 2) < 200), bool(np.linalg.norm(ct.ss(P).A, 2) > 1e14)
    (True, True)
    """
    if isinstance(sys, ct.StateSpace):
        quad = tuple(
            np.array(x, dtype=float).reshape(r, k)
            for x, r, k in (
                (sys.A, sys.nstates, sys.nstates),
                (sys.B, sys.nstates, sys.ninputs),
                (sys.C, sys.noutputs, sys.nstates),
                (sys.D, sys.noutputs, sys.ninputs),
            )
        )
    elif isinstance(sys, ct.TransferFunction):
        quad = _tf_realization(sys)
    else:
        raise TypeError(
            "`sys` must be a control.TransferFunction or control.StateSpace, "
            f"got {type(sys).__name__}."
        )
    return _balance(*quad)


def _tf_realization(sys: ct.TransferFunction) -> Quadruple:
    """Entries' cascades stacked: columns side by side, rows of a column on top."""
    p, m = sys.noutputs, sys.ninputs
    if p * m == 1:
        return _siso_cascade(sys.num[0][0], sys.den[0][0], "sys")
    cols = []
    for j in range(m):
        entries = [_siso_cascade(sys.num[i][j], sys.den[i][j], f"sys[{i}, {j}]") for i in range(p)]
        cols.append((
            spla.block_diag(*(e[0] for e in entries)),
            np.vstack([e[1] for e in entries]),
            spla.block_diag(*(e[2] for e in entries)),
            np.vstack([e[3] for e in entries]),
        ))  # fmt: skip
    a = spla.block_diag(*(q[0] for q in cols))
    b = spla.block_diag(*(q[1] for q in cols))
    c = np.hstack([q[2] for q in cols])
    d = np.hstack([q[3] for q in cols])
    # stacking repeats the poles the entries share (a common denominator): those
    # copies are uncontrollable or unobservable, and as closed-loop eigenvalues they
    # would set the spectral radius (at 1 for shared integrators); remove them
    return _minimal(*_balance(a, b, c, d))


def _minimal(a: NDArray, b: NDArray, c: NDArray, d: NDArray) -> Quadruple:
    """The controllable, then observable part of ``(A, B, C, D)`` (Kalman, orthogonal)."""
    a, b, c = _controllable(a, b, c)
    at, ct_, bt = _controllable(a.T, c.T, b.T)
    return at.T, bt.T, ct_.T, d


def _controllable(a: NDArray, b: NDArray, c: NDArray, rtol: float = 1e-10) -> Triple:
    """``(VᵀAV, VᵀB, CV)``, V an orthonormal basis of the controllable subspace: block
    Krylov steps, re-orthogonalised, each rank decided by an SVD (staircase form).
    Directions below `rtol` times ``‖B‖`` (first step) or ``‖A‖`` are dropped."""
    n = a.shape[0]
    v = np.zeros((n, 0))
    new, scale = b, np.linalg.norm(b, 2)
    while new.size and v.shape[1] < n:
        for _ in range(2):  # twice is enough (Kahan–Parlett)
            new = new - v @ (v.T @ new)
        u, sv, _ = np.linalg.svd(new, full_matrices=False)
        u = u[:, sv > rtol * scale]
        if u.shape[1] == 0:
            break
        v = np.hstack([v, u])
        new, scale = a @ u, np.linalg.norm(a, 2)
    if v.shape[1] == n:  # nothing to remove: keep the coordinates (and their structure)
        return a, b, c
    return v.T @ a @ v, v.T @ b, c @ v


def _siso_cascade(num: NDArray, den: NDArray, name: str) -> Quadruple:
    """``num/den`` as a cascade of real sections (each pole group with its nearest zeros)."""
    num = np.trim_zeros(np.atleast_1d(np.asarray(num, dtype=float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=float)), "f")
    if den.size == 0:
        raise ValueError(f"`{name}` has a zero denominator.")
    if num.size > den.size:
        raise ValueError(f"`{name}` must be proper (numerator degree <= denominator degree).")
    quad = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1)))
    if num.size == 0:
        return quad[0], quad[1], quad[2], np.zeros((1, 1))
    for poles, zeros in _pair_sections(np.roots(num), np.roots(den)):
        quad = _series(quad, _section(np.atleast_1d(np.real(np.poly(zeros))), poles))
    gain = num[0] / den[0]
    return quad[0], quad[1], gain * quad[2], gain * quad[3]


def _pair_sections(zeros: NDArray, poles: NDArray) -> list[tuple[list[complex], list[complex]]]:
    """Group the poles into real ones and conjugate pairs, and give each group its
    nearest zeros (as many as its order allows): ``[(poles, zeros), ...]``."""
    # np.roots of a real polynomial returns exact conjugate pairs and exact reals
    z_pairs = list(zeros[zeros.imag > 0])
    z_real = list(zeros[zeros.imag == 0].real)
    p_real = list(poles[poles.imag == 0].real)
    groups = [([p, np.conj(p)], []) for p in poles[poles.imag > 0]]
    free = list(range(len(groups)))
    for zp in z_pairs:
        if free:  # a complex pair of zeros goes to the nearest free pair of poles
            i = min(free, key=lambda i: abs(groups[i][0][0] - zp))
            free.remove(i)
        else:  # or with the two nearest real poles (a proper model has them)
            p_real.sort(key=lambda q: abs(q - zp))
            groups.append(([p_real.pop(0), p_real.pop(0)], []))
            i = len(groups) - 1
        groups[i][1].extend([zp, np.conj(zp)])
    groups += [([p], []) for p in p_real]
    for zr in z_real:
        i = min(
            (i for i, (ps, zs) in enumerate(groups) if len(zs) < len(ps)),
            key=lambda i: min(abs(q - zr) for q in groups[i][0]),
        )
        groups[i][1].append(zr)
    return groups


def _section(num: NDArray, poles: list[complex]) -> Quadruple:
    """One real section ``num / Π(x − p)`` over one real pole, two real poles or a
    conjugate pair: ``A`` in real modal (or triangular) form, ``‖A‖ ~ |p|``."""
    den = np.real(np.poly(poles))
    order = den.size - 1
    num = np.concatenate([np.zeros(order + 1 - num.size), num])
    d = num[0]
    rem = num[1:] - d * den[1:]  # strictly proper remainder, degree order - 1
    if order == 1:
        return np.array([[-den[1]]]), np.ones((1, 1)), rem.reshape(1, 1), np.array([[d]])
    r1, r0 = rem
    p1, p2 = poles
    if np.imag(p1) != 0:  # (r1 x + r0) / ((x − σ)² + ω²)
        sig, om = np.real(p1), abs(np.imag(p1))
        a = np.array([[sig, om], [-om, sig]])
        b = np.array([[0.0], [1.0]])
        c = np.array([[(r0 + r1 * sig) / om, r1]])
    else:  # 1/(x − p1), then 1/(x − p2)
        p1, p2 = float(np.real(p1)), float(np.real(p2))
        a = np.array([[p1, 0.0], [1.0, p2]])
        b = np.array([[1.0], [0.0]])
        c = np.array([[r1, r0 + r1 * p2]])
    return a, b, c, np.array([[d]])


def _series(first: Quadruple, second: Quadruple) -> Quadruple:
    """``second ∘ first`` (the output of `first` drives `second`)."""
    a1, b1, c1, d1 = first
    a2, b2, c2, d2 = second
    a = np.block([[a1, np.zeros((a1.shape[0], a2.shape[0]))], [b2 @ c1, a2]])
    return a, np.vstack([b1, b2 @ d1]), np.hstack([d2 @ c1, c2]), d2 @ d1


def _balance(a: NDArray, b: NDArray, c: NDArray, d: NDArray) -> Quadruple:
    """Diagonal power-of-two similarity balancing ``[[A, B], [C, 0]]`` (exact)."""
    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    if n == 0:
        return a, b, c, d
    q = max(m, p)
    big = np.zeros((n + q, n + q))
    big[:n, :n] = a
    big[:n, n : n + m] = b
    big[n : n + p, :n] = c
    _, (scale, _) = spla.matrix_balance(big, permute=False, separate=True)
    # the inputs' and outputs' scales are not ours to change: divide out their
    # geometric mean (a power of two), so that B and C come out balanced
    s = scale[:n] / 2.0 ** np.round(np.mean(np.log2(scale[n:])))
    return a * (s[None, :] / s[:, None]), b / s[:, None], c * s[None, :], d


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
    modal = _modal_response(a, b, c, pts)
    if modal is not None:
        return modal + d[..., None]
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


#: largest relative error bound accepted from the modal sum of :func:`_modal_response`
MODAL_RTOL = 1e-9


def _modal_response(a: NDArray, b: NDArray, c: NDArray, pts: NDArray) -> NDArray | None:
    """``C (xI − A)⁻¹ B`` as the modal sum ``Σ_i (C v_i)(w_i B)/(x − λ_i)``, shape (p, m, N),
    when its first-order error bound ``ε κ(V) n Σ_i |C v_i||w_i B|/|x − λ_i|`` is below
    :data:`MODAL_RTOL` relative at every point; None otherwise (a defective or badly
    conditioned ``A``, or a response that cancels: the caller solves instead).

    ``O(n)`` per point instead of an ``n × n`` solve. The bound is the perturbation of
    the eigenvectors, the residues and the poles; the solves it replaces have an error of
    ``ε κ(xI − A)``, which near a pole on the unit circle (an integrator at ``z`` close
    to 1) is of the same order.
    """
    n = a.shape[0]
    if not np.all(np.isfinite(a)):
        return None
    lam, v = np.linalg.eig(a)
    kappa = np.linalg.cond(v)
    if not np.isfinite(kappa) or kappa * np.finfo(float).eps * n > MODAL_RTOL:
        return None
    wb = np.linalg.solve(v, b.astype(complex))  # (n, m)
    cv = c @ v  # (p, n)
    gap = pts[:, None] - lam[None, :]  # (N, n)
    if not np.all(gap != 0):
        return None
    g = 1.0 / gap
    out = np.einsum("pi,im,ki->pmk", cv, wb, g)
    scale = np.einsum("pi,im,ki->pmk", np.abs(cv), np.abs(wb), np.abs(g))
    bound = np.finfo(float).eps * kappa * n * scale
    if np.any(bound > MODAL_RTOL * np.abs(out)):
        return None
    return out
