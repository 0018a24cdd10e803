"""The Loewner framework (Mayo and Antoulas, 2007) on frequency data.

The data ``{x_i, H_i}`` (``x_i = jω_i`` or ``e^{jω_iT}``, completed by their
conjugates) are split into right points ``λ_j`` with tangential directions ``r_j``
and left points ``μ_i`` with directions ``l_i`` (``r = l = 1`` for SISO data),
``w_j = H(λ_j) r_j``, ``v_i = l_iᵀ H(μ_i)``, and

    𝕃_ij  = (v_i r_j − l_iᵀ w_j) / (μ_i − λ_j),
    σ𝕃_ij = (μ_i v_i r_j − λ_j l_iᵀ w_j) / (μ_i − λ_j).

``E = −𝕃, A = −σ𝕃, B = V, C = W`` realise ``H(x) = C (xE − A)⁻¹ B``, an interpolant
of the data, with ``x = s`` for points on the imaginary axis and ``x = z`` on the
unit circle: the algebra is the same. Conjugate pairs are turned into real
matrices by the block transform ``J = [[1, −j], [1, j]]/√2``.

Tangential directions (MIMO). Each point carries one right (or left) direction,
so the pencil has one row/column per point, as for SISO data. The directions must
run through a basis of the input (output) space over consecutive points, otherwise
the weak directions of the data are never seen. Measured on the exact
quadruple-tank target (QT: Johansson's minimum-phase point, T = 2, 5, 10 s, N = 40,
100, 200 points, integrators factored out) and on Skogestad's LV distillation column
(LV: condition number 142, T = 5 s, the same N), order by ``order_rule="gap"`` at
``tol = 1e-10`` (the route's setting; "tol" at 1e-8 gives the same). Ranges over the
cases; "held out": 1000 other points of the band against the model-based target:

=========  ===============  ===================  ====================  =============
directions cond(E₁) QT, LV  data error QT, LV    held out QT, LV       order + D
=========  ===============  ===================  ====================  =============
svd        143–181, ≤1970   2.3–4.8e-8, ≤2.8e-8  0.96–2.7e-8, ≤7.2e-9  6 + 2, 4 + 2
unit       138–176, ≤1990   2.1–4.8e-8, ≤2.9e-8  0.98–2.7e-8, ≤1.0e-8  6 + 2, 4 + 2
random     155–255, ≤2080   2.1–5.2e-8, ≤3.5e-8  0.73–3.8e-8, ≤2.0e-8  6 + 2, 4 + 2
full       142–178, ≤1990   2.3–4.9e-8, ≤2.9e-8  0.93–2.8e-8, ≤8.6e-9  6 + 2, 4 + 2
dominant   7.5–9.4e4, 14    1.5e-6–1.2e-4, 7e-3  1.5e-6–1.2e-4, 7e-3   6 + 2, 2 + 1
=========  ===============  ===================  ====================  =============

Every direction set that cycles through a basis gives the true order and the same
accuracy within a factor of two; "dominant" alone makes the pencil 500× worse
conditioned and the fit 30–3000× less accurate on the tank, and on the column it
finds order 2 and misses the weak direction entirely. "svd" is the default: as
well conditioned as unit vectors (within 5 %), the most accurate on held-out points
for the ill-conditioned column (5.4–7.2e-9 against 7.6e-9–1.0e-8), and invariant
under unitary changes of the input and output coordinates (the pencil ``𝕃, σ𝕃`` is
unchanged, ``B, C`` rotate with the coordinates), which unit vectors are not.
"full" is as accurate at ``max(p, m)³`` times the cost (0.31 s against 0.05 s at
N = 200). With the plain "tol" rule at 1e-10 every choice reads the floor of the
target's accuracy (~1e-10): orders 7–10, cond(E₁) 2e9–6e10, poles at |z| ≈ 2e8.
The study is ``benchmarks/mimo_directions.py``.

Orders. With ``tol`` relative to the largest singular value, ``rank[𝕃 σ𝕃]`` is
the size ``k`` of a minimal descriptor realisation and ``rank 𝕃`` the McMillan
degree ``n``; for a proper interpolant ``k − n`` is the rank of the feedthrough.
The D-term is handled deliberately: the projected ``E`` is split by its SVD into
a regular part and ``k − n`` algebraic (index-1) states, which are eliminated in
closed form into ``D``, never by inverting a near-singular ``E``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import control as ct
import numpy as np
from numpy.typing import NDArray

from ._json import PlainData
from ._models import check_positive_int
from .data import FrequencyData, as_frequency_data

__all__ = ["Loewner", "LoewnerFit", "loewner_interpolant"]

DEFAULT_TOL = 1e-10
#: smallest ratio of consecutive singular values that ``order_rule="gap"`` takes as a gap
GAP_MIN = 1e3
#: tangential directions of MIMO data (see the module docs)
DEFAULT_DIRECTIONS = "svd"
#: largest dense pencil (frequencies × channels) formed: 6000² complex is ~0.5 GiB a matrix
MAX_DENSE = 6000


def _pair_transform(n_pairs: int) -> NDArray[np.complex128]:
    j = np.array([[1.0, -1.0j], [1.0, 1.0j]]) / np.sqrt(2.0)
    return np.kron(np.eye(n_pairs), j)


def _count(sv: NDArray, tol: float) -> int:
    if sv.size == 0 or sv[0] == 0:
        return 0
    return int(np.sum(sv > tol * sv[0]))


def _gap_count(sv: NDArray, tol: float) -> int:
    """The index after the largest ratio ``sv[k−1]/sv[k]`` among the singular values
    above `tol` (and the first below), if it is at least :data:`GAP_MIN`; else the
    count above `tol`."""
    n_tol = _count(sv, tol)
    stop = min(n_tol + 1, sv.size)
    if stop < 2:
        return n_tol
    ratios = sv[: stop - 1] / np.maximum(sv[1:stop], np.finfo(float).tiny)
    k = int(np.argmax(ratios))
    return k + 1 if ratios[k] >= GAP_MIN else n_tol


Directions = Literal["unit", "svd", "dominant", "random", "full"]
OrderRule = Literal["tol", "gap"]
DIRECTIONS = ("unit", "svd", "dominant", "random", "full")


def _check_directions(directions: object, p: int, m: int) -> str:
    if directions is None:
        return "unit" if p == m == 1 else DEFAULT_DIRECTIONS
    if directions not in DIRECTIONS:
        raise ValueError(f"`directions` must be one of {DIRECTIONS}, got {directions!r}.")
    return str(directions)


def _tangential(
    h: NDArray, right: NDArray, left: NDArray, kind: str, seed: int
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Directions ``(r (m, nR), l (p, nL))`` and the point index of each (repeated for
    ``"full"``); ``w_j = H(λ_j) r_j`` and ``v_i = l_iᵀ H(μ_i)``."""
    p, m, _ = h.shape
    if kind == "full":
        r_dir = np.tile(np.eye(m), right.size)
        l_dir = np.tile(np.eye(p), left.size)
        return r_dir, l_dir, np.repeat(right, m), np.repeat(left, p)
    if kind == "random":
        rng = np.random.default_rng(seed)

        def pick(dim: int, k: int) -> NDArray:
            q = np.linalg.qr(rng.standard_normal((k, dim, dim)))[0]
            return q[np.arange(k), :, np.arange(k) % dim].T

        return pick(m, right.size), pick(p, left.size), right, left
    # singular vectors of each H(x): H = U S Vᴴ, r = V[:, c], l = conj(U[:, c])
    u_r = np.linalg.svd(np.moveaxis(h[..., right], -1, 0))[2]  # (nR, m, m) = Vᴴ
    u_l = np.linalg.svd(np.moveaxis(h[..., left], -1, 0))[0]  # (nL, p, p) = U
    cr = np.zeros(right.size, dtype=int) if kind == "dominant" else np.arange(right.size) % m
    cl = np.zeros(left.size, dtype=int) if kind == "dominant" else np.arange(left.size) % p
    r_dir = np.conj(u_r[np.arange(right.size), cr, :]).T
    l_dir = np.conj(u_l[np.arange(left.size), :, cl]).T
    return r_dir, l_dir, right, left


@dataclass(frozen=True, eq=False)
class LoewnerFit(PlainData):
    """A Loewner interpolant and how it was obtained.

    Attributes
    ----------
    system : control.StateSpace
        The interpolant (continuous, or discrete with ``dt = T``).
    order : int
        McMillan degree of ``system`` (number of states).
    descriptor_order : int
        Size ``k`` of the projected pencil, ``order`` plus the feedthrough rank.
    feedthrough_rank : int
        Number of algebraic states eliminated into ``D``.
    rank : int
        Numerical rank of ``[𝕃 σ𝕃]`` at ``tol``.
    mcmillan_degree : int
        Numerical rank of ``𝕃`` at ``tol``.
    tol : float
        Relative singular-value tolerance used.
    singular_values : ndarray
        Singular values of ``[𝕃 σ𝕃]`` (normalised by the largest).
    singular_values_L : ndarray
        Singular values of ``𝕃`` (normalised by the largest).
    e_condition : float
        Condition number of the regular part of ``E`` that was inverted.
    """

    system: ct.StateSpace = field(repr=False)
    order: int
    descriptor_order: int
    feedthrough_rank: int
    rank: int
    mcmillan_degree: int
    tol: float
    singular_values: NDArray = field(repr=False)
    singular_values_L: NDArray = field(repr=False)
    e_condition: float


class Loewner:
    """Loewner matrices of a :class:`FrequencyData`, computed once and cached.

    Parameters
    ----------
    target : FrequencyData
        Data to interpolate; continuous (points ``jω``) or discrete (points
        ``e^{jωT}``, the result then has ``dt = T``). SISO or MIMO.
    directions : {"svd", "unit", "random", "dominant", "full"}, optional
        Tangential directions of MIMO data (ignored for SISO data, whose directions
        are 1): ``"svd"`` (the MIMO default) cycles through the singular vectors of
        each ``H(x_i)`` (right ones at the right points, left ones at the left
        points); ``"unit"`` cycles through the unit vectors (the former default);
        ``"random"`` through a random orthonormal basis per point (`seed`);
        ``"dominant"`` takes the first singular vectors only (shown for comparison:
        it loses the weak directions); ``"full"`` uses every unit vector at every
        point (matrix interpolation, a pencil ``max(p, m)`` times larger). See the
        module notes for the measured comparison.
    seed : int, optional
        Seed of ``directions="random"``.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> H = ct.tf([1, 3], [1, 2, 5])
    >>> lw = ho.Loewner(ho.FrequencyData.from_model(H, np.logspace(-1, 1, 20)))
    >>> lw.fit().order
    2
    """

    def __init__(
        self,
        target: FrequencyData,
        *,
        directions: Directions | None = None,
        seed: int = 0,
    ) -> None:
        target = as_frequency_data(target, "target")
        if target.nfreq < 2:
            raise ValueError("`target` needs at least 2 frequencies for a Loewner interpolant.")
        p, m = target.shape
        kind = _check_directions(directions, p, m)
        if p == m == 1:
            kind = "unit"  # SISO: the directions are 1, whatever was asked
        per_point = max(p, m) if kind == "full" else 1
        size = target.nfreq * per_point
        if size > MAX_DENSE:
            gib = 8 * 16 * size**2 / 2**30  # about eight complex matrices of the pencil's size
            raise ValueError(
                f"`target` has {target.nfreq} frequencies: the dense Loewner pencil would need "
                f"about {gib:.3g} GiB (limit {MAX_DENSE} points); use "
                "hlddc_opt.adaptive.adaptive_fit (design(..., interpolation='adaptive')), "
                "whose cost follows the order, or fewer frequencies (FrequencyData.log_spread)."
            )
        self.target = target
        self.discrete = target.isdiscrete
        self.directions = kind
        w = target.omega
        if self.discrete:
            self.scale = 1.0
            pts = np.exp(1j * w * target.sampling_time)
        else:
            self.scale = float(w[-1])
            pts = 1j * w / self.scale
        right = np.arange(0, w.size, 2)
        left = np.arange(1, w.size, 2)
        h = target.response
        if kind == "unit" and per_point == 1:
            # cycling unit vectors (ones for SISO): one direction per point
            r_dir = np.eye(m)[:, np.arange(right.size) % m]  # (m, nR)
            l_dir = np.eye(p)[:, np.arange(left.size) % p]  # (p, nL)
        else:
            r_dir, l_dir, right, left = _tangential(h, right, left, kind, seed)
        lam = np.repeat(pts[right], 2)
        lam[1::2] = np.conj(lam[1::2])
        mu = np.repeat(pts[left], 2)
        mu[1::2] = np.conj(mu[1::2])
        w_r = np.einsum("pmn,mn->pn", h[..., right], r_dir)  # (p, nR)
        v_l = np.einsum("pn,pmn->nm", l_dir, h[..., left])  # (nL, m)
        W = np.repeat(w_r, 2, axis=1)
        W[:, 1::2] = np.conj(W[:, 1::2])
        V = np.repeat(v_l, 2, axis=0)
        V[1::2] = np.conj(V[1::2])
        R = np.repeat(r_dir, 2, axis=1).astype(complex)
        R[:, 1::2] = np.conj(R[:, 1::2])
        Lt = np.repeat(l_dir, 2, axis=1).astype(complex)
        Lt[:, 1::2] = np.conj(Lt[:, 1::2])
        denom = mu[:, None] - lam[None, :]
        vr = V @ R  # (2nL, 2nR): v_i r_j
        lw = Lt.T @ W  # l_i^T w_j
        L = (vr - lw) / denom
        sL = (mu[:, None] * vr - lam[None, :] * lw) / denom
        jl = _pair_transform(left.size)
        jr = _pair_transform(right.size)
        to_real = lambda x: x.real  # noqa: E731
        self.L = to_real(jl.conj().T @ L @ jr)
        self.sL = to_real(jl.conj().T @ sL @ jr)
        self.V = to_real(jl.conj().T @ V)
        self.W = to_real(W @ jr)

    # ------------------------------------------------------------ diagnostics
    @cached_property
    def _svd_row(self):
        return np.linalg.svd(np.hstack([self.L, self.sL]), full_matrices=False)

    @cached_property
    def _svd_col(self):
        return np.linalg.svd(np.vstack([self.L, self.sL]), full_matrices=False)

    @cached_property
    def singular_values(self) -> NDArray[np.float64]:
        """Singular values of ``[𝕃 σ𝕃]``, normalised by the largest."""
        sv = self._svd_row[1]
        return sv / sv[0]

    @cached_property
    def _sv_L(self) -> NDArray[np.float64]:
        return np.linalg.svd(self.L, compute_uv=False)

    @cached_property
    def singular_values_L(self) -> NDArray[np.float64]:
        """Singular values of ``𝕃``, normalised by the largest."""
        return self._sv_L / self._sv_L[0]

    @property
    def max_order(self) -> int:
        """Largest descriptor size the data allow."""
        return int(min(self.L.shape))

    def rank(self, tol: float = DEFAULT_TOL, rule: OrderRule = "tol") -> tuple[int, int]:
        """``(rank[𝕃 σ𝕃], rank 𝕃)`` at relative tolerance `tol`.

        Parameters
        ----------
        tol : float, optional
            Relative singular-value tolerance.
        rule : {"tol", "gap"}, optional
            ``"tol"``: the singular values above `tol`; ``"gap"``: the index of the
            largest ratio of consecutive singular values above `tol` (with the first
            one below it), when that ratio is at least :data:`GAP_MIN`, else as "tol".

        Returns
        -------
        tuple of int
        """
        count = _count if rule == "tol" else _gap_count
        sv_col = self._svd_col[1]
        k = min(count(self._svd_row[1], tol), count(sv_col, tol))
        return k, count(self._sv_L, tol)

    # ----------------------------------------------------------- realisation
    def fit(
        self,
        order: int | None = None,
        *,
        tol: float = DEFAULT_TOL,
        feedthrough: Literal["auto", "none"] = "auto",
        order_rule: OrderRule = "tol",
    ) -> LoewnerFit:
        """Real state-space interpolant of McMillan degree `order`.

        Parameters
        ----------
        order : int, optional
            McMillan degree of the result; default: the numerical rank of ``𝕃``
            at `tol` (the data's own order).
        tol : float, optional
            Relative singular-value tolerance for the orders.
        feedthrough : {"auto", "none"}, optional
            ``"auto"``: keep a D-term when the singular values show one
            (``rank[𝕃 σ𝕃] > rank 𝕃``); ``"none"``: strictly proper result.
        order_rule : {"tol", "gap"}, optional
            How the numerical ranks are read from the singular values
            (:meth:`rank`): above `tol` (default), or at their largest gap above
            `tol` (the MIMO route's choice: data computed to ~1e-10 put a floor of
            singular values just above the default `tol`, measured on the
            quadruple tank: order 8–10 with poles at |z| ≈ 2e8 by "tol", the true
            6 by "gap").

        Returns
        -------
        LoewnerFit
        """
        if not (np.isfinite(tol) and 0 < tol < 1):
            raise ValueError(f"`tol` must be in (0, 1), got {tol!r}.")
        if feedthrough not in ("auto", "none"):
            raise ValueError(f"`feedthrough` must be 'auto' or 'none', got {feedthrough!r}.")
        if order_rule not in ("tol", "gap"):
            raise ValueError(f"`order_rule` must be 'tol' or 'gap', got {order_rule!r}.")
        p, m = self.target.shape
        k_sys, n_l = self.rank(tol, order_rule)
        n_d = 0 if feedthrough == "none" else int(np.clip(k_sys - n_l, 0, min(p, m)))
        order = max(n_l, 1) if order is None else check_positive_int(order, "order")
        k = order + n_d
        if k > self.max_order:
            raise ValueError(
                f"`order` = {order} (+{n_d} for the D-term) is larger than the data allow: "
                f"{self.target.nfreq} frequencies give Loewner matrices of size "
                f"{self.L.shape[0]}x{self.L.shape[1]}, so at most {self.max_order - n_d}."
            )
        Y = self._svd_row[0][:, :k]
        X = self._svd_col[2][:k].T
        E = -(Y.T @ self.L @ X)
        A = -(Y.T @ self.sL @ X)
        B = Y.T @ self.V
        C = self.W @ X
        if n_d:
            Ue, se, Vte = np.linalg.svd(E)
            A = Ue.T @ A @ Vte.T
            B = Ue.T @ B
            C = C @ Vte.T
            r = order
            a11, a12, a21, a22 = A[:r, :r], A[:r, r:], A[r:, :r], A[r:, r:]
            b1, b2 = B[:r], B[r:]
            c1, c2 = C[:, :r], C[:, r:]
            if np.linalg.cond(a22) > 1e14:
                raise ValueError(
                    "the Loewner pencil is not of index 1 (improper or singular target); "
                    "try `feedthrough='none'` or another `order`."
                )
            x21 = np.linalg.solve(a22, a21)
            xb2 = np.linalg.solve(a22, b2)
            e1 = se[:r]
            A = (a11 - a12 @ x21) / e1[:, None]
            B = (b1 - a12 @ xb2) / e1[:, None]
            C = c1 - c2 @ x21
            D = -c2 @ xb2
            e_cond = float(e1[0] / e1[-1])
        else:
            e_cond = float(np.linalg.cond(E))
            A = np.linalg.solve(E, A)
            B = np.linalg.solve(E, B)
            D = np.zeros((p, m))
        if self.discrete:
            sys = ct.ss(A, B, C, D, self.target.sampling_time)
        else:
            sys = ct.ss(A * self.scale, B * self.scale, C, D)
        return LoewnerFit(
            system=sys,
            order=order,
            descriptor_order=k,
            feedthrough_rank=n_d,
            rank=k_sys,
            mcmillan_degree=n_l,
            tol=float(tol),
            singular_values=self.singular_values,
            singular_values_L=self.singular_values_L,
            e_condition=e_cond,
        )


def loewner_interpolant(
    target: FrequencyData,
    order: int | None = None,
    *,
    tol: float = DEFAULT_TOL,
    feedthrough: Literal["auto", "none"] = "auto",
) -> ct.StateSpace:
    """The dense Loewner interpolant of every data point (the note's), as a model.

    Its cost grows as ``N³`` (about 90 s at N = 4000): :func:`hlddc_opt.loewner`, the
    fit the design uses, chooses its interpolation points greedily instead.

    Parameters
    ----------
    target : FrequencyData
        Data to interpolate. Continuous data give a continuous model; discrete
        data (``sampling_time = T``, points on the unit circle) a discrete one.
    order : int, optional
        McMillan degree; default from the singular values at `tol`.
    tol : float, optional
        Relative singular-value tolerance (default 1e-10).
    feedthrough : {"auto", "none"}, optional
        See :meth:`Loewner.fit`.

    Returns
    -------
    control.StateSpace

    See Also
    --------
    Loewner : the cached matrices and singular values, for diagnostics.
    hlddc_opt.loewner : the fit the design uses (greedy points, order against the noise).

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> H = ct.tf([0.5, 6, 10.01], [1, 2, 0])
    >>> data = ho.FrequencyData.from_model(H, np.logspace(-1, 3, 100))
    >>> ho.loewner_interpolant(data).nstates
    2
    """
    return Loewner(target).fit(order, tol=tol, feedthrough=feedthrough).system
