"""A conic program assembled in NumPy and given to Clarabel directly.

Every convex program of the refinements has the same form: a least-squares objective in
whitened coordinates ``y`` (:class:`~.iterations.Whitening`), possibly a linear term
(an epigraph variable, slacks), and constraints that are rows of matrices evaluated on
the unit circle: linear inequalities, second-order cones (the loop condition with its
modulus margin; a 2 × 2 Hermitian block) and, for p × p controllers with p > 2,
semidefinite cones. :class:`ConicProgram` collects them block by block and hands
Clarabel its standard form

    min ½ yᵀ P y + qᵀ y   s.t.   A y + s = b,  s ∈ K,

with ``A = −G`` and ``b = −h`` for a block ``G y − h ∈ K``. Measured (issue 21): the
same programs through cvxpy spent two thirds of the refinement in canonicalisation
(sparse products, parameter updates) and Clarabel itself a third; given directly, the
program is built in about a millisecond.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import clarabel
import numpy as np
import scipy.sparse as sps
from numpy.typing import NDArray

__all__ = ["CLARABEL_RETRIES", "ConicProgram", "ConicSolution", "svec"]

#: settings tried, in order, when Clarabel fails numerically with its defaults
#: (measured: on the flexible transmission with 2 % noise, denoised, a first QP ended
#: in InsufficientProgress with the defaults and solved with either of these)
CLARABEL_RETRIES = ({"equilibrate_enable": False}, {"static_regularization_constant": 1e-6})

#: Clarabel's statuses in the words the refinement reports (those of cvxpy)
_STATUS = {
    "Solved": "optimal",
    "AlmostSolved": "optimal_inaccurate",
    "PrimalInfeasible": "infeasible",
    "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "DualInfeasible": "unbounded",
    "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "user_limit",
    "MaxTime": "user_limit",
}
#: statuses that are a failure of the solver, not an answer about the program
_FAILED = ("NumericalError", "InsufficientProgress", "Unsolved", "CallbackTerminated")
#: the statuses whose point is used
ACCEPTED = ("optimal", "optimal_inaccurate")
#: Clarabel's gap tolerances, tighter than its defaults (1e-8): the fits reach objective
#: values of 1e-9 and below, where an absolute gap of 1e-8 left the solution undecided
#: at the 1e-6 level (measured on the flexible transmission: two correct solves of one QP
#: 4e-7 apart, their objectives 1 % apart)
TOLERANCES = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-10}
#: lazy blocks: every LAZY_STRIDE-th cone (and as many of the tightest) in the first
#: solve, a violation beyond LAZY_TOL adds the cone, at most LAZY_ROUNDS solves before
#: every cone is imposed. Measured (Clarabel's time in one design, the same number of
#: solves): the flexible transmission's default design 131 ms with 8, 63 ms with 16; the
#: robust design of benchmarks/robust.py 552 and 502 ms; 24 saves no more
LAZY_STRIDE = 16
LAZY_TOL = 1e-9
LAZY_ROUNDS = 8


@dataclass
class _Block:
    """Rows ``G y − h`` of `count` cones of one kind (rows per cone: `size`)."""

    kind: str
    G: NDArray
    h: NDArray
    dim: int
    size: int
    lazy: bool

    @property
    def count(self) -> int:
        return self.G.shape[0] // self.size

    def rows(self, on: NDArray) -> NDArray:
        """Indices of the rows of the cones `on`."""
        return (np.flatnonzero(on)[:, None] * self.size + np.arange(self.size)).ravel()

    def cones(self, m: int) -> list:
        """Clarabel's cones for `m` of them."""
        if not m:
            return []
        if self.kind == "nonneg":
            return [clarabel.NonnegativeConeT(m)]
        if self.kind == "soc":
            return [clarabel.SecondOrderConeT(self.dim)] * m
        return [clarabel.PSDTriangleConeT(self.dim)] * m

    def slack(self, y: NDArray) -> NDArray:
        """How far inside each cone ``G y − h`` is (negative: violated), in the units of
        the rows (SOC: ``s₀ − ‖s₁:‖``)."""
        s = (self.G @ y - self.h).reshape(self.count, self.size)
        if self.kind == "nonneg":
            return s[:, 0]
        return s[:, 0] - np.linalg.norm(s[:, 1:], axis=1)


def svec(k: int) -> tuple[NDArray, NDArray, NDArray]:
    """The upper triangle of a symmetric ``k × k`` matrix, column by column, as Clarabel's
    semidefinite cone reads it: row and column indices and the ``√2`` of the off-diagonal
    entries.

    Parameters
    ----------
    k : int
        Size of the matrix.

    Returns
    -------
    rows, cols, scale : ndarray
    """
    rows, cols = [], []
    for j in range(k):
        for i in range(j + 1):
            rows.append(i)
            cols.append(j)
    r, c = np.array(rows), np.array(cols)
    return r, c, np.where(r == c, 1.0, np.sqrt(2.0))


@dataclass
class ConicSolution:
    """What Clarabel returned.

    Attributes
    ----------
    y : ndarray or None
        The point (None unless the status is optimal or nearly so).
    status : str
        ``"optimal"``, ``"optimal_inaccurate"``, ``"infeasible"``, ... or
        ``"solver error: ..."``.
    solve_time : float
        Time in Clarabel (s), every retry included.
    """

    y: NDArray | None
    status: str
    solve_time: float


class ConicProgram:
    """A conic program in ``n`` variables, built block by block (module docs).

    Parameters
    ----------
    n : int
        Number of variables.
    """

    def __init__(self, n: int) -> None:
        self.n = int(n)
        self.p_diag = np.zeros(self.n)
        self.q = np.zeros(self.n)
        self._blocks: list[_Block] = []

    def least_squares(self, c: NDArray, start: int = 0, weight: float = 1.0) -> None:
        """Add ``weight ‖y[start : start + len(c)] − c‖²`` to the objective.

        Parameters
        ----------
        c : ndarray
            The target of those variables.
        start : int, optional
            Index of the first variable.
        weight : float, optional
            Its weight.
        """
        c = np.asarray(c, dtype=float)
        idx = slice(start, start + c.size)
        self.p_diag[idx] += 2.0 * weight
        self.q[idx] += -2.0 * weight * c

    def linear(self, q: NDArray) -> None:
        """Add ``qᵀ y`` to the objective."""
        self.q += np.asarray(q, dtype=float)

    def _add(self, kind: str, G: NDArray, h: NDArray, dim: int, lazy: bool) -> None:
        G = np.asarray(G, dtype=float)
        if G.ndim != 2 or G.shape[1] != self.n:
            raise ValueError(f"a block must have {self.n} columns, got shape {G.shape}.")
        size = {"nonneg": 1, "soc": dim, "psd": dim * (dim + 1) // 2}[kind]
        if G.shape[0] % size:
            raise ValueError(f"{G.shape[0]} rows do not make cones of {kind} {dim}.")
        if G.shape[0]:
            h = np.asarray(h, dtype=float).reshape(G.shape[0])
            self._blocks.append(_Block(kind, G, h, dim, size, lazy and kind != "psd"))

    def nonneg(self, G: NDArray, h: NDArray, *, lazy: bool = False) -> None:
        """Add ``G y >= h`` (row by row); `lazy`: see :meth:`solve`."""
        self._add("nonneg", G, h, 1, lazy)

    def soc(self, G: NDArray, h: NDArray, dim: int, *, lazy: bool = False) -> None:
        """Add second-order cones of dimension `dim`, one per `dim` consecutive rows:
        ``(G y − h)[0] >= ‖(G y − h)[1:]‖``; `lazy`: see :meth:`solve`.

        Parameters
        ----------
        G : ndarray, shape (m dim, n)
        h : ndarray, shape (m dim,)
        dim : int
        lazy : bool, optional
            Imposed as cutting planes.
        """
        self._add("soc", G, h, int(dim), lazy)

    def psd(self, G: NDArray, h: NDArray, k: int) -> None:
        """Add ``G y − h ⪰ 0`` for symmetric ``k × k`` matrices given by their upper
        triangles in the order of :func:`svec` (the ``√2`` applied by the caller), one
        per ``k (k + 1)/2`` consecutive rows."""
        self._add("psd", G, h, int(k), False)

    def _data(self, active: list[NDArray]):
        """Clarabel's ``P``, ``A``, ``b`` and cones for the `active` cones.

        ``A = −G`` of their rows, stacked dense (the blocks are dense; a lazy solve takes
        a sixteenth of the rows) and made sparse once, zeros dropped: the same matrix as
        stacking each block's sparse rows, in half the time (measured: 0.8 against 1.7 ms
        a solve on the DC motor's default design)."""
        P = sps.diags(self.p_diag, format="csc")
        gs, hs, cones = [], [], []
        for blk, on in zip(self._blocks, active, strict=True):
            rows = blk.rows(on)
            gs.append(blk.G if rows.size == blk.G.shape[0] else blk.G[rows])
            hs.append(blk.h[rows])
            cones += blk.cones(int(np.sum(on)))
        A = sps.csc_matrix(-np.vstack(gs)) if gs else sps.csc_matrix((0, self.n))
        h = np.concatenate(hs) if hs else np.zeros(0)
        return P, A, -h, cones

    def _first_active(self) -> list[NDArray]:
        """The cones imposed in the first solve: every one of a block that is not lazy;
        of a lazy block, those violated or nearly active at the unconstrained optimum
        (the least-squares target) and every :data:`LAZY_STRIDE`-th one."""
        y0 = np.where(self.p_diag > 0, -self.q / np.where(self.p_diag > 0, self.p_diag, 1.0), 0)
        out = []
        for blk in self._blocks:
            if not blk.lazy:
                out.append(np.ones(blk.count, bool))
                continue
            slack = blk.slack(y0)
            on = np.zeros(blk.count, bool)
            on[::LAZY_STRIDE] = True
            on[np.argsort(slack)[: max(1, blk.count // LAZY_STRIDE)]] = True
            out.append(on)
        return out

    def solve(self, options: dict[str, Any] | None = None) -> ConicSolution:
        """Solve with Clarabel; on a solver failure, again with :data:`CLARABEL_RETRIES`
        (unless options were given).

        The cones of a `lazy` block are cutting planes: the first solve imposes those
        violated or nearly active at the unconstrained optimum and every
        :data:`LAZY_STRIDE`-th one; the cones the solution violates (by more than
        :data:`LAZY_TOL`) are added and the program solved again, until none is. The
        program with fewer cones is a relaxation with a strictly convex objective, so a
        solution that satisfies every cone is the full program's own.

        Parameters
        ----------
        options : dict, optional
            Clarabel settings (``DefaultSettings`` attributes).

        Returns
        -------
        ConicSolution

        Raises
        ------
        TypeError
            An unknown or ill-typed Clarabel setting.
        """
        active = self._first_active()
        elapsed = 0.0
        for _ in range(LAZY_ROUNDS):
            sol = self._solve_active(active, options)
            elapsed += sol.solve_time
            if sol.y is None:
                return ConicSolution(None, sol.status, elapsed)
            grown = False
            for blk, on in zip(self._blocks, active, strict=True):
                if blk.lazy and not np.all(on):
                    bad = ~on & (blk.slack(sol.y) < -LAZY_TOL)
                    if np.any(bad):
                        on |= bad
                        grown = True
            if not grown:
                return ConicSolution(sol.y, sol.status, elapsed)
        sol = self._solve_active([np.ones(b.count, bool) for b in self._blocks], options)
        return ConicSolution(sol.y, sol.status, elapsed + sol.solve_time)

    def _solve_active(self, active: list[NDArray], options: dict | None) -> ConicSolution:
        """One Clarabel solve with the `active` cones, and its retries."""
        P, A, b, cones = self._data(active)
        tries = [dict(options)] if options else [{}, *CLARABEL_RETRIES]
        elapsed, status = 0.0, ""
        for extra in tries:
            settings = clarabel.DefaultSettings()
            settings.verbose = False
            for key, value in {**TOLERANCES, **extra}.items():
                try:
                    setattr(settings, key, value)
                except (AttributeError, TypeError) as exc:
                    raise TypeError(f"Clarabel: bad setting {key!r} = {value!r}.") from exc
            t0 = time.perf_counter()
            sol = clarabel.DefaultSolver(P, self.q, A, b, cones, settings).solve()
            elapsed += time.perf_counter() - t0
            name = str(sol.status)
            if name in _FAILED:
                status = f"solver error: Clarabel {name}"
                continue
            status = _STATUS.get(name, name)
            y = np.asarray(sol.x, dtype=float) if status in ACCEPTED else None
            return ConicSolution(y, status, elapsed)
        return ConicSolution(None, status, elapsed)
