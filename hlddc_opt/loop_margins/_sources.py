"""The discrete plant of a margin computation, with input delays: ``P_d,τ⁻``.

One source per kind of plant description, each giving ``P_d,τ⁻`` (delays ``τ`` on
the inputs) on its frequency grid and anywhere in the band, with the counts the
Nyquist criterion needs (unstable poles, integrators) and the reasons a result on
it is only approximate:

* continuous data (:class:`_DataSource`): ``P_d⁻`` by :func:`hlddc_opt.loop_plant`;
  delayed, by the delayed aliasing sum (:class:`_AliasChannel`: the terms of
  :func:`hlddc_opt.sampled_plant` with the delay in every term and the asymptote's
  exact, modified z-transform, discretisation);
* a continuous model (:class:`_ModelSource`): exact, :func:`hlddc_opt.discretize`'s
  formula (:class:`_DelayedModel`);
* discrete data or a discrete model (:class:`_DiscreteSource`): ``P_d⁻`` itself, a
  delay only as ``e^{−jωτ}``.

:func:`_source` picks one and checks the sampling periods. Private: used by
:mod:`hlddc_opt.loop_margins` and :mod:`hlddc_opt.loop_margins._delay`.
"""

from __future__ import annotations

import math
import warnings

import control as ct
import numpy as np
import scipy.linalg as spla
from numpy.typing import NDArray

from .._models import check_discrete_model, ss_matrices
from ..aliasing import _ChannelValues, check_feedthrough, sampled_plant
from ..data import FrequencyData, as_frequency_data
from ..exceptions import AliasingWarning
from ..ideal import plant_integrators
from ..loop import loop_grid, loop_plant
from ..realization import conditioned_realization, state_space_response
from ..sampling import split_delay, zoh_matrices

#: most stored alias terms (frequencies × terms × channels) of the delayed sum
#: (16 bytes each: 160 MB); beyond, the scan runs on a thinned grid
MAX_TERMS_STORED = 10_000_000


# ========================================================================== sources
class _Source:
    """The discrete plant ``P_d,τ⁻`` on the grid and anywhere in the band.

    Attributes: ``kind``, ``T``, ``omega`` (grid), ``shape`` (p, m), ``unstable``,
    ``integrators``, ``reasons``, ``exact_delay`` (the delayed plant is known),
    ``feedthrough`` (a biproper channel).
    """

    kind = ""
    exact_delay = True
    feedthrough = False

    def nominal(self) -> NDArray:
        return self.delayed(np.zeros(self.shape[1]))

    def delayed(self, tau: NDArray) -> NDArray:  # (p, m, n)
        raise NotImplementedError

    def at(self, w: NDArray, tau: NDArray | None = None) -> NDArray:  # (p, m, len(w))
        raise NotImplementedError


def _count_poles(eig: NDArray, discrete: bool) -> tuple[int, int]:
    """(unstable, at s = 0 / z = 1) of the eigenvalues `eig`."""
    if eig.size == 0:
        return 0, 0
    scale = max(1.0, float(np.max(np.abs(eig))))
    tol = 1e-9 * scale
    if discrete:
        at_one = np.abs(eig - 1.0) <= tol
        return int(np.sum((np.abs(eig) > 1 + tol) & ~at_one)), int(np.sum(at_one))
    at_zero = np.abs(eig) <= tol
    return int(np.sum((eig.real > tol) & ~at_zero)), int(np.sum(at_zero))


class _DelayedModel:
    """``P_d,τ⁻`` of a continuous ``(A, B, C, D)`` on ``z = e^{jωT}`` from the plant's own
    states: column j is ``z^{−d_j} [C (zI − Φ)⁻¹ (Γ_b + Γ_a z⁻¹) + D z⁻¹]`` (the notes of
    :func:`hlddc_opt.discretize`), with ``C (zI − Φ)⁻¹`` computed once on the grid."""

    def __init__(self, q: tuple, t: float, grid: NDArray) -> None:
        self.a, self.b, self.c, self.d = q
        self.t = t
        self.phi = spla.expm(self.a * t)
        self.grid = grid
        self.cx = self._cx(grid)
        self._gammas: dict = {}

    def _cx(self, w: NDArray) -> NDArray:
        n = self.a.shape[0]
        z = np.exp(1j * np.asarray(w, dtype=float) * self.t)
        if n == 0:
            return np.zeros((self.c.shape[0], 0, z.size), dtype=complex)
        return state_space_response(self.phi, np.eye(n), self.c, np.zeros((self.c.shape[0], n)), z)

    def _gamma(self, j: int, tau: float) -> tuple[int, NDArray, NDArray]:
        key = (j, tau)
        if key not in self._gammas:
            if len(self._gammas) > 64:
                self._gammas.clear()
            dj, fj = split_delay(tau, self.t)
            bj = self.b[:, j : j + 1]
            if fj > 0:
                e1, gb = zoh_matrices(self.a, bj, (1 - fj) * self.t)
                ga = e1 @ zoh_matrices(self.a, bj, fj * self.t)[1]
            else:
                gb, ga = zoh_matrices(self.a, bj, self.t)[1], np.zeros_like(bj)
            self._gammas[key] = (dj, gb[:, 0], ga[:, 0])
        return self._gammas[key]

    def response(self, tau: NDArray, w: NDArray | None = None) -> NDArray:
        """``P_d,τ⁻`` (p, m, N) on the grid (or at `w`), delays `tau` (m,)."""
        cx = self.cx if w is None else self._cx(w)
        ww = self.grid if w is None else np.asarray(w, dtype=float)
        zi = np.exp(-1j * ww * self.t)
        p, m = self.d.shape
        out = np.empty((p, m, ww.size), dtype=complex)
        for j in range(m):
            dj, gb, ga = self._gamma(j, float(tau[j]))
            col = np.einsum("pnk,n->pk", cx, gb) + zi * (
                np.einsum("pnk,n->pk", cx, ga) + self.d[:, j : j + 1]
            )
            out[:, j] = col * zi**dj
        return out


class _ModelSource(_Source):
    """A continuous model: ``P_d,τ⁻`` exact (:func:`hlddc_opt.discretize`'s formula)."""

    kind = "continuous model"

    def __init__(self, plant: ct.LTI, t: float, n: int) -> None:
        self.T = t
        q = conditioned_realization(plant)
        self.shape = (plant.noutputs, plant.ninputs)
        self.omega = loop_grid(t, 1e-6 * np.pi / t, n)
        self.unstable, self.integrators = _count_poles(np.linalg.eigvals(q[0]), False)
        self.feedthrough = bool(np.any(q[3]))
        self.reasons: list[str] = []
        self._model = _DelayedModel(q, t, self.omega)

    def delayed(self, tau: NDArray) -> NDArray:
        return self._model.response(tau)

    def at(self, w: NDArray, tau: NDArray | None = None) -> NDArray:
        tau = np.zeros(self.shape[1]) if tau is None else tau
        return self._model.response(tau, np.atleast_1d(np.asarray(w, dtype=float)))


class _DiscreteSource(_Source):
    """Discrete data or a discrete model: ``P_d⁻`` itself; a delay only as ``e^{−jωτ}``."""

    exact_delay = False

    def __init__(self, plant, t: float, n: int) -> None:
        self.T = t
        self.reasons = []
        if isinstance(plant, FrequencyData):
            self.kind = "discrete data"
            self.shape = plant.shape
            self.omega = plant.omega
            self._values = plant.response
            self._splines = [
                [_ChannelValues(plant.omega, plant.response[i, j]) for j in range(self.shape[1])]
                for i in range(self.shape[0])
            ]
            self._model = None
            self.unstable = plant.unstable_poles or 0
            self.integrators = plant_integrators(plant)
        else:
            self.kind = "discrete model"
            self.shape = (plant.noutputs, plant.ninputs)
            self.omega = loop_grid(t, 1e-6 * np.pi / t, n)
            self._model = ss_matrices(plant)
            self._values = state_space_response(*self._model, np.exp(1j * self.omega * t))
            self.unstable, self.integrators = _count_poles(np.linalg.eigvals(self._model[0]), True)

    def delayed(self, tau: NDArray) -> NDArray:
        return self._values * np.exp(-1j * np.outer(tau, self.omega))[None, :, :]

    def at(self, w: NDArray, tau: NDArray | None = None) -> NDArray:
        w = np.asarray(w, dtype=float)
        if self._model is not None:
            out = state_space_response(*self._model, np.exp(1j * w * self.T))
        else:
            # the spline stays within the data band (clipped: the grid ends at it)
            wc = np.clip(w, self.omega[0], self.omega[-1])
            out = np.array([[s(wc)[0] for s in row] for row in self._splines])
        if tau is not None:
            out = out * np.exp(-1j * np.outer(tau, w))[None, :, :]
        return out


class _AliasChannel:
    """One channel of the delayed aliasing sum (the terms of :func:`sampled_plant`)."""

    def __init__(self, data: FrequencyData, i: int, j: int, t: float, k: int, asym) -> None:
        self.values = _ChannelValues(data.omega, data.response[i, j])
        self.asym = asym
        self.top = data.omega[-1] * (1 + 1e-9)
        self.t = t
        self.ks = np.arange(-k, k + 1)
        self.p_inf = float(asym.feedthrough) if asym is not None else 0.0
        self._model: _DelayedModel | None = None

    def on_grid(self, grid: NDArray) -> None:
        """Set the grid on which :meth:`asymptote` is evaluated without a `w`."""
        if self.asym is not None:
            a, b, c, _ = ss_matrices(self.asym.strictly_proper_part())
            self._model = _DelayedModel((a, b, c, np.array([[self.p_inf]])), self.t, grid)

    def terms(self, w: NDArray) -> NDArray:
        """``(P − G_a)(jω_k) R(jω_k)`` inside the data band, 0 beyond; (len(w), 2K+1)."""
        ws = 2 * np.pi / self.t
        W = w[:, None] + self.ks[None, :] * ws
        absW = np.abs(W)
        inside = absW <= self.top
        vals = np.zeros(W.shape, dtype=complex)
        v = self.values(absW[inside])[0]
        vals[inside] = np.where(W[inside] >= 0, v, np.conj(v))
        z = np.exp(1j * w * self.t)
        R = (1 - 1 / z)[:, None] / (1j * W * self.t)
        if self.asym is None:  # the note's formula (aliasing=0): the k = 0 term alone
            return vals * R
        return np.where(inside, vals - self.asym(1j * W), 0.0) * R

    def asymptote(self, w: NDArray | None, tau: float) -> NDArray:
        """The exact delayed discretisation of the asymptote ``G_a e^{−sτ}``, feedthrough
        included, on the grid (`w` None) or at `w`."""
        if self._model is None:
            return np.zeros(1, dtype=complex)  # broadcast: no asymptote (aliasing=0)
        return self._model.response(np.array([tau]), w)[0, 0]

    def sum(self, w: NDArray, terms: NDArray, tau: float, grid: bool = False) -> NDArray:
        """``Σ_k terms_k e^{−jω_kτ}`` + the asymptote (``e^{−jω_kτ} = e^{−jωτ} e^{−jkω_sτ}``)."""
        ws = 2 * np.pi / self.t
        phase = np.exp(-1j * self.ks * ws * tau)
        asym = self.asymptote(None if grid else w, tau)
        return np.exp(-1j * w * tau) * (terms @ phase) + asym


class _DataSource(_Source):
    """Continuous data: ``P_d⁻`` by :func:`hlddc_opt.loop_plant`; delayed, by the
    delayed aliasing sum (same terms and asymptotes as :func:`sampled_plant`)."""

    kind = "continuous data"

    def __init__(self, data, t, n, aliasing, rtol, feedthrough) -> None:
        self.T = t
        self.data = data
        self.shape = data.shape
        pd, self.reasons = loop_plant(
            data, t, n=n, aliasing=aliasing, rtol=rtol, feedthrough=feedthrough
        )
        self.omega = pd.omega
        self._nominal = pd.response
        self.unstable = data.unstable_poles or 0
        self.integrators = plant_integrators(data)
        self._opts = (aliasing, rtol, feedthrough)
        self._channels = None
        self._terms = None
        self._scan = None

    def _build(self) -> None:
        if self._channels is not None:
            return
        aliasing, rtol, feedthrough = self._opts
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AliasingWarning)  # loop_plant has reported it
            _, rep = sampled_plant(
                self.data,
                self.T,
                aliasing,
                omega=self.omega,
                feedthrough=feedthrough,
                rtol=rtol,
                full_output=True,
            )
        p, m = self.shape
        asym = rep.asymptote or [None] * (p * m)
        self._channels = [
            [
                _AliasChannel(self.data, i, j, self.T, rep.aliasing, asym[i * m + j])
                for j in range(m)
            ]
            for i in range(p)
        ]
        self.feedthrough = any(ch.p_inf != 0 for row in self._channels for ch in row)
        k = 2 * rep.aliasing + 1
        # the scan grid: the loop grid, thinned if its terms would not fit in memory
        step = max(1, math.ceil(self.omega.size * k * p * m / MAX_TERMS_STORED))
        idx = np.unique(np.r_[np.arange(0, self.omega.size, step), self.omega.size - 1])
        self._scan = idx
        if step > 1:
            self.reasons.append(
                f"the delay scan ran on every {step}th grid point ({rep.aliasing} alias terms)"
            )
        for row in self._channels:
            for ch in row:
                ch.on_grid(self.omega[idx])
        self._terms = [[ch.terms(self.omega[idx]) for ch in row] for row in self._channels]

    @property
    def scan_omega(self) -> NDArray:
        self._build()
        return self.omega[self._scan]

    def nominal(self) -> NDArray:
        return self._nominal

    def delayed(self, tau: NDArray) -> NDArray:
        """On :attr:`scan_omega` (the grid unless thinned)."""
        self._build()
        w = self.omega[self._scan]
        p, m = self.shape
        out = np.empty((p, m, w.size), dtype=complex)
        for i in range(p):
            for j in range(m):
                ch = self._channels[i][j]
                out[i, j] = ch.sum(w, self._terms[i][j], float(tau[j]), grid=True)
        return out

    def at(self, w: NDArray, tau: NDArray | None = None) -> NDArray:
        self._build()
        w = np.atleast_1d(np.asarray(w, dtype=float))
        p, m = self.shape
        tau = np.zeros(m) if tau is None else tau
        out = np.empty((p, m, w.size), dtype=complex)
        for i in range(p):
            for j in range(m):
                ch = self._channels[i][j]
                out[i, j] = ch.sum(w, ch.terms(w), float(tau[j]))
        return out


def _source(data, t: float, n: int, aliasing, rtol: float, feedthrough) -> _Source:
    if isinstance(data, ct.TransferFunction | ct.StateSpace):
        if ct.isctime(data, strict=True) or (data.dt is None):
            if feedthrough is not None:
                raise ValueError("`feedthrough` is for plant data; a model knows its own.")
            return _ModelSource(data, t, n)
        check_discrete_model(data, "data")
        if not np.isclose(float(data.dt), t, rtol=1e-9, atol=0):
            raise ValueError(
                f"`data` is a discrete model with dt = {data.dt}, but the controller has "
                f"dt = {t:g}: they must have the same sampling period."
            )
        return _DiscreteSource(data, t, n)
    if isinstance(data, ct.FrequencyResponseData | FrequencyData):
        fd = as_frequency_data(data, "data")
        if fd.isdiscrete:
            if not np.isclose(fd.sampling_time, t, rtol=1e-9, atol=0):
                raise ValueError(
                    f"`data` are discrete with sampling_time = {fd.sampling_time:g}, but the "
                    f"controller has dt = {t:g}: they must have the same sampling period."
                )
            return _DiscreteSource(fd, t, n)
        check_feedthrough(feedthrough, fd.shape)
        return _DataSource(fd, t, n, aliasing, rtol, feedthrough)
    raise TypeError(
        "`data` must be plant data (FrequencyData or control.FrequencyResponseData, "
        "continuous or discrete) or a python-control TransferFunction/StateSpace plant "
        f"(continuous or discrete), got {type(data).__name__}."
    )
