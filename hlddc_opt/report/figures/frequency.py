"""Frequency responses (Bode): the ideal controller, the targets and the discrete
controllers completed with the ideal holder; a p × p controller entry by entry.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import control as ct
import matplotlib as mpl
import matplotlib.figure
import numpy as np
from numpy.typing import NDArray

from ..._models import discrete_response
from ...data import FrequencyData
from ...sampling import holder
from .._style import (
    REFERENCE_COLOR,
    _db,
    _finite_limits,
    _frequency_band,
    _marks,
    _nyquist_line,
    _phase_deg,
    _style,
)
from ._base import _RC, _columns, _finish, _grid_finish, _subplots

__all__ = ["plot_frequency_responses"]


def _references(ax_m, ax_p, T: float, w_hi: float, ideal, targets) -> list[NDArray]:
    """K* and the targets (times the holder) in one column; their magnitudes (dB)."""
    mags = []
    if ideal is not None:
        sel = ideal.omega <= w_hi * (1 + 1e-12)
        h = ideal.siso[sel]
        kw = {"color": REFERENCE_COLOR, "lw": 2.0}
        ax_m.semilogx(ideal.omega[sel], _db(h), label=r"$K^\star(j\omega)$", **kw)
        ax_p.semilogx(ideal.omega[sel], _phase_deg(h), **kw)
        mags.append(_db(h))
    for i, (label, tgt) in enumerate(targets):
        h = tgt.siso * holder(1j * tgt.omega, T)
        kw = {"linestyle": "none", "marker": ("o", "s", "^", "D")[i % 4], "markersize": 4.0,
              "markerfacecolor": "none", "color": "0.25" if i == 0 else "0.55"}  # fmt: skip
        ax_m.semilogx(tgt.omega, _db(h), label=label, **kw)
        ax_p.semilogx(tgt.omega, _phase_deg(h), **kw)
        mags.append(_db(h))
    _nyquist_line(ax_m, T, label=True)
    _nyquist_line(ax_p, T, label=False)
    return mags


_BODE_SUBTITLE = (
    "\n" + r"$K^\star(j\omega)$ (continuous), $K_d(e^{j\omega T})\,R(j\omega)$ "
    r"(discrete, $R$: ideal holder), targets $\Psi_i\,R(j\omega_i)$"
)


def _entry_magnitudes(fig, T: float, band, controllers, ideal, targets, colors, title):
    """A p × m controller: the magnitude of each entry, in a p × m grid of panels."""
    shapes = {d.shape for d in [ideal, *(t for _, t in targets)] if d is not None}
    shapes |= {(k.noutputs, k.ninputs) for _, k in controllers}
    if len(shapes) != 1:
        raise ValueError(f"the controllers, `ideal` and `targets` differ in shape: {shapes}.")
    ((p, m),) = shapes
    w_lo, w_hi = band
    w_disc = np.logspace(np.log10(w_lo), np.log10(np.pi / T * (1 - 1e-3)), 1500)
    kz = [discrete_response(k, w_disc) * holder(1j * w_disc, T) for _, k in controllers]
    fig, axes = _subplots(fig, p, m, figsize=(4.2 * m + 1.4, 3.0 * p + 1.2), sharex=True,
                          squeeze=False)  # fmt: skip
    for i, j in np.ndindex(p, m):
        ax = axes[i, j]
        if ideal is not None:
            sel = ideal.omega <= w_hi * (1 + 1e-12)
            h, kw = ideal.response[i, j, sel], {"color": REFERENCE_COLOR, "lw": 2.0}
            ax.semilogx(ideal.omega[sel], _db(h), label=r"$K^\star(j\omega)$", **kw)
        for n, (label, tgt) in enumerate(targets):
            h = tgt.response[i, j] * holder(1j * tgt.omega, T)
            kw = {"marker": "os^D"[n % 4], "markersize": 3.5, "markerfacecolor": "none"}
            ax.semilogx(tgt.omega, _db(h), ls="none", color="0.55" if n else "0.25", label=label,
                        **kw)  # fmt: skip
        for c, (label, _) in enumerate(controllers):
            st = {**_style(c, label, colors), **_marks(c, c, w_disc.size, len(controllers))}
            ax.semilogx(w_disc, _db(kz[c][i, j]), lw=1.2, label=label, **st)
        _nyquist_line(ax, T, label=i == j == 0)
        ax.set_title(f"entry ({i + 1}, {j + 1}): $e_{j + 1}$ to $u_{i + 1}$", fontsize=9.5)
        axes[i, 0].set_ylabel("magnitude (dB)")
    axes[0, 0].set_xlim(w_lo, w_hi)
    text = (title or f"Controllers, holder included (T = {T:g} s)") + _BODE_SUBTITLE
    handles = axes[0, 0].get_legend_handles_labels()[0]
    _grid_finish(fig, axes, text, "frequency ω (rad/s)", handles)
    return fig


def plot_frequency_responses(
    sampling_time: float,
    *,
    controllers: Sequence[tuple[str, ct.LTI]] = (),
    ideal: FrequencyData | None = None,
    targets: Sequence[tuple[str, FrequencyData]] = (),
    omega_max: float | None = None,
    title: str | None = None,
    colors: Mapping[str, str] | None = None,
    fig: matplotlib.figure.Figure | None = None,
) -> matplotlib.figure.Figure:
    """Bode diagram of K* and of the discrete controllers completed by the holder.

    Parameters
    ----------
    sampling_time : float
        Sampling period T (s); the Nyquist frequency π/T is a dashed line.
    controllers : sequence of (str, control.LTI)
        Discrete controllers (dt = T); each is drawn as
        ``K_d(e^{jωT}) R(jω)``, ``R`` the ideal holder (:func:`hlddc_opt.holder`).
        Beyond :data:`PER_PANEL`, one column per group of controllers (K* and the
        targets in each), the axes shared.
    ideal : FrequencyData, optional
        ``K*(jω)``, the ideal continuous controller (:func:`hlddc_opt.ideal_continuous`).
    targets : sequence of (str, FrequencyData)
        Discrete target data ``K_d*(e^{jω_iT})`` (``DesignResult.target``),
        drawn as markers times ``R(jω_i)``.
    omega_max : float, optional
        Upper end of the frequency axis (rad/s); default: ``3 π/T`` or the
        top of `ideal`, whichever is smaller. The discrete curves stop at the
        Nyquist frequency: ``K_d(e^{jωT})`` only mirrors itself beyond it.
    title : str, optional
        Figure title.
    colors : mapping, optional
        Colour per label (:func:`design_colors`).
    fig : matplotlib.figure.Figure, optional
        Empty figure to draw the panels into (default: a new one).

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    A p × m controller (MIMO data, targets and controllers) is drawn entry by
    entry, the magnitude only, in a p × m grid of panels.
    """
    T = float(sampling_time)
    nyq = np.pi / T
    w_lo, w_hi = _frequency_band(T, ideal, targets, omega_max)
    models = [k for _, k in controllers]
    if any(d is not None and not d.issiso for d in [ideal, *(t for _, t in targets)]) or any(
        (k.noutputs, k.ninputs) != (1, 1) for k in models
    ):
        with mpl.rc_context(_RC):
            return _entry_magnitudes(
                fig, T, (w_lo, w_hi), controllers, ideal, targets, colors, title
            )
    # K_d(e^{jωT}) is periodic: past π/T the curves would only mirror it
    w_disc = np.logspace(np.log10(w_lo), np.log10(nyq * (1 - 1e-3)), 1500)
    r_disc = holder(1j * w_disc, T)
    with mpl.rc_context(_RC):
        fig, axes, groups = _columns(fig, 2, len(controllers), (8.0, 6.6), 7.4)
        disc_mags, handles = [], []
        for c, group in enumerate(groups):
            ax_m, ax_p = axes[:, c]
            mags = _references(ax_m, ax_p, T, w_hi, ideal, targets)
            for j, i in enumerate(group):
                label, k = controllers[i]
                st = {**_style(i, label, colors), **_marks(i, j, w_disc.size, len(group))}
                kz = discrete_response(k, w_disc)[0, 0] * r_disc
                ax_m.semilogx(w_disc, _db(kz), lw=1.3, label=label, **st)
                ax_p.semilogx(w_disc, _phase_deg(kz), lw=1.3, **st)
                disc_mags.append(_db(kz))
            handles.append(ax_m.get_legend_handles_labels()[0])
            axes[1, c].set_xlabel("frequency ω (rad/s)")
        # limits from K* and the targets, widened for the controllers but not down to
        # the notch of a zero at z = -1 (Tustin), which would flatten everything else
        ref_lim = _finite_limits(mags, pad=0.0)
        fin = [m[np.isfinite(m)] for m in disc_mags if np.any(np.isfinite(m))]
        lo_c, hi_c = [np.percentile(m, 2) for m in fin], [np.max(m) for m in fin]
        lim = _finite_limits([np.array(ref_lim or []), np.array(lo_c), np.array(hi_c)], pad=0.08)
        if lim:
            axes[0, 0].set_ylim(*lim)
        axes[0, 0].set_xlim(w_lo, w_hi)
        axes[0, 0].set_ylabel("magnitude (dB)")
        axes[1, 0].set_ylabel("phase (deg)")
        text = title or f"Controllers, holder included (T = {T:g} s)"
        _finish(fig, axes, text + _BODE_SUBTITLE, handles, fontsize=10.5)
    return fig
