"""Figures in the style of the note: step responses, frequency responses, diagnostics.

Every function draws one figure and returns it (a ``matplotlib.figure.Figure``);
:func:`save_figure` writes it as PNG (``dpi=120``). A function draws into the
`ax` (one panel) or the empty `fig` (several panels) it is given, so a notebook
can compose them; without one it makes a standalone ``Figure`` (no pyplot), so it
works without a display and never changes the caller's backend. Colours follow the
order of the designs; pass the same `colors` mapping (:func:`design_colors`) to
every figure of a report so that a design has the same colour everywhere.

Every curve stays visible with many designs: each design has its own colour, line
style and marker (staggered between the curves of a panel, so that curves drawn on
top of each other still show), and beyond :data:`PER_PANEL` designs the step and
frequency responses and the interpolation errors have one column per group of at
most :data:`PER_PANEL` designs, on shared axes.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import control as ct
import matplotlib as mpl
import matplotlib.axes
import matplotlib.figure
import matplotlib.lines as mlines
import matplotlib.ticker as mticker
import numpy as np
from numpy.typing import NDArray

from .._models import discrete_response
from ..analysis.sampled import Evaluation
from ..data import FrequencyData
from ..interpolation import LoewnerFit
from ..loop_margins import Margins
from ..sampling import holder
from ..studies.sweep import SweepResult
from ._style import (
    _LINESTYLES,
    _MARKERS,
    MARGIN_CLIP,
    PER_PANEL,
    REFERENCE_COLOR,
    RHO_CLIP,
    _db,
    _finite_limits,
    _frequency_band,
    _groups,
    _legend,
    _marks,
    _nyquist_line,
    _phase_deg,
    _same_fits,
    _style,
    _sweep_series,
    design_colors,
)

__all__ = [
    "DPI",
    "PER_PANEL",
    "design_colors",
    "margins_figure",
    "plot_frequency_responses",
    "plot_interpolation_errors",
    "plot_singular_values",
    "plot_step_responses",
    "plot_sweep",
    "save_figure",
]

DPI = 120
#: The figure class every function returns (standalone: no pyplot).
Figure = matplotlib.figure.Figure
_RC = {"font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10, "legend.fontsize": 8.5,
       "xtick.labelsize": 9, "ytick.labelsize": 9, "axes.grid": True, "grid.alpha": 0.3,
       "grid.linestyle": ":"}  # fmt: skip


def _handle(st: dict, marker: str, label: str) -> mlines.Line2D:
    """Legend entry of a design: its line style, colour and marker."""
    return mlines.Line2D([], [], marker=marker, markerfacecolor="none", label=label, **st)


def _columns(fig, nrows: int, n: int, size: tuple[float, float], height: float, **kwargs):
    """``(figure, axes (nrows, ncol), groups)``: one column per group of the `n` designs
    (:func:`_groups`), axes shared; `size` for one column, `height` for several."""
    groups = _groups(n) or [range(0)]
    ncol = len(groups)
    fig, axes = _subplots(
        fig, nrows, ncol, figsize=size if ncol == 1 else (6.0 * ncol, height),
        sharex=True, sharey="row", squeeze=False, **kwargs,
    )  # fmt: skip
    return fig, axes, groups


def _finish(fig, axes, text: str, handles: list[list], *, fontsize: float = 11, loc="best"):
    """Title (over the top panel, or over the columns), layout, one legend per column
    (beside or inside a single column; below each of several)."""
    one = axes.shape[1] == 1
    (axes[0, 0].set_title if one else fig.suptitle)(text, fontsize=fontsize)
    fig.tight_layout()
    for c, hs in enumerate(map(_with_markers, handles)):
        _legend(axes[0 if one else -1, c], len(hs), loc=loc, handles=hs, below=not one)


def _with_markers(handles: list) -> list:
    """Legend proxies that show a curve's marker (a marked line's `markevery` would
    hide it in the legend)."""

    def proxy(h: Any) -> Any:
        if not (isinstance(h, mlines.Line2D) and h.get_markevery() is not None):
            return h
        st = {"color": h.get_color(), "linestyle": h.get_linestyle()}
        return _handle(st, h.get_marker(), h.get_label())

    return [proxy(h) for h in handles]


def _subplots(fig: matplotlib.figure.Figure | None, *args, figsize: tuple[float, float], **kwargs):
    """``(figure, axes)`` on `fig`, or on a standalone Figure: no pyplot, no global backend
    change, nothing left open (importing the package never touches a notebook's backend)."""
    if fig is None:
        fig = matplotlib.figure.Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kwargs)


def save_figure(fig: matplotlib.figure.Figure, path: str | os.PathLike) -> Path:
    """Write `fig` as PNG (``dpi=120``, tight bounding box); return the path.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A figure of this module (drawn with its style, which saving keeps).
    path : str or path-like
        File to write; its directory is created if needed.

    Returns
    -------
    pathlib.Path
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with mpl.rc_context(_RC):
        fig.savefig(out, dpi=DPI, bbox_inches="tight")
    return out


# ======================================================================= step
def _grid_finish(fig, axes, text: str, xlabel: str, handles: list) -> None:
    """Title, x labels, layout and one legend below a grid of panels."""
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    fig.suptitle(text, fontsize=10.5)
    fig.tight_layout()
    fig.legend(handles=_with_markers(handles), loc="upper center", bbox_to_anchor=(0.5, 0.0),
               ncol=2, frameon=False)  # fmt: skip


def _channel_steps(fig, evaluations, colors, title: str | None) -> matplotlib.figure.Figure:
    """A square p × p loop: outputs ``y_ij`` (top p rows) and held controls ``u_ij``
    (bottom p rows), column j the unit step on reference channel j."""
    ev0 = evaluations[0][1]
    p = ev0.y.shape[0]
    fig, axes = _subplots(fig, 2 * p, p, figsize=(3.6 * p + 1.6, 4.6 * p + 1.0), sharex=True,
                          sharey="row", squeeze=False)  # fmt: skip
    handles = []
    for k, (label, ev) in enumerate(evaluations):
        st, mk = _style(k, label, colors), _marks(k, k, ev.t_samples.size, len(evaluations), 3.5)
        for i, j in np.ndindex(p, p):
            axes[i, j].plot(ev.t, ev.y[i, j], lw=1.3, **st)
            axes[i, j].plot(ev.t_samples, ev.y_samples[i, j], ls="none", color=st["color"], **mk)
            axes[p + i, j].step(ev.t_samples, ev.u_samples[i, j], where="post", lw=1.1, **st, **mk)
        tag = f"{label} (ISE {ev.ise:.3g}, interaction {ev.interaction:.2g})"
        handles.append(_handle(st, mk["marker"], tag if ev.stable else f"{label} (UNSTABLE)"))
    ref = {"color": REFERENCE_COLOR, "lw": 1.6, "linestyle": (0, (5, 3)), "zorder": 5}
    stable = [ev for _, ev in evaluations if ev.stable] or [ev for _, ev in evaluations]
    for i, j in np.ndindex(p, p):
        (line,) = axes[i, j].plot(ev0.t, ev0.y_reference[i, j], label="reference M", **ref)
        axes[i, j].set_title(f"$y_{i + 1}$, step on $r_{j + 1}$", fontsize=9.5)
        axes[p + i, j].set_title(f"$u_{i + 1}$, step on $r_{j + 1}$", fontsize=9.5)
    for i in range(p):
        for r, arrays in ((i, [ev0.y_reference[i]] + [ev.y[i] for ev in stable]),
                          (p + i, [ev.u_samples[i] for ev in stable])):  # fmt: skip
            if lim := _finite_limits(arrays):
                axes[r, 0].set_ylim(*lim)
        axes[i, 0].set_ylabel(f"output $y_{i + 1}$ (–)")
        axes[p + i, 0].set_ylabel(f"control $u_{i + 1}$ (–)")
    axes[0, 0].set_xlim(0.0, ev0.t_final)
    handles += [line, _handle({"color": "k", "linestyle": "none"}, "o", "samples y(kT⁻)")]
    text = title or f"Step responses, channel by channel (T = {ev0.sampling_time:g} s)"
    _grid_finish(fig, axes, text, "time t (s)", handles)
    return fig


def _step_column(axes, evaluations: Sequence[tuple[str, Evaluation]], group: range, colors):
    """Draw the designs of `group` into one column (y, error, u); their legend entries."""
    ax_y, ax_e, ax_u = axes
    handles = []
    for j, i in enumerate(group):
        label, ev = evaluations[i]
        st = _style(i, label, colors)
        ns = len(group)
        ax_y.plot(ev.t, ev.y, lw=1.4, **st)
        mk = _marks(i, j, ev.t_samples.size, ns, size=4.0)
        ax_y.plot(ev.t_samples, ev.y_samples, linestyle="none", color=st["color"], **mk)
        ax_e.plot(ev.t, ev.y - ev.y_reference, lw=1.2, **st, **_marks(i, j, ev.t.size, ns))
        ax_u.step(ev.t_samples, ev.u_samples, where="post", lw=1.2, **st, **mk)
        tag = f"{label} (ISE {ev.ise:.3g})" if ev.stable else f"{label} (UNSTABLE)"
        handles.append(_handle(st, mk["marker"], tag))
    ev0 = evaluations[0][1]
    ref_style = {"color": REFERENCE_COLOR, "lw": 1.8, "linestyle": (0, (5, 3)), "zorder": 5}
    (ref,) = ax_y.plot(ev0.t, ev0.y_reference, label="reference M", **ref_style)
    ax_e.axhline(0.0, color=REFERENCE_COLOR, lw=0.8)
    return [*handles, ref]


def plot_step_responses(
    evaluations: Sequence[tuple[str, Evaluation]],
    *,
    title: str | None = None,
    colors: Mapping[str, str] | None = None,
    fig: matplotlib.figure.Figure | None = None,
) -> matplotlib.figure.Figure:
    """Step responses of the hybrid loops: continuous output and held control.

    Parameters
    ----------
    evaluations : sequence of (str, Evaluation)
        Label and :func:`hlddc_opt.evaluate` result of each design; the
        reference's step response is taken from the first one.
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
    Top: reference ``y_M(t)`` (black, dashed), each loop's continuous output
    ``y(t)`` (intersample included) with the sampled values ``y(kT⁻)``
    marked by the design's marker. Middle: the tracking error ``y(t) − y_M(t)``.
    Bottom: the held control ``u(t)`` (zero-order hold, step style). Unstable
    loops are drawn but do not set the axis limits, and say so in the legend.
    Beyond :data:`PER_PANEL` designs, one column per group of designs, the axes
    shared.

    A square p × p loop (:func:`hlddc_opt.evaluate` steps each reference channel
    in turn) is drawn channel by channel: a grid of p columns, column j the unit
    step on reference j, with the outputs ``y_ij(t)`` (and ``m_ij(t)``) in the top
    p rows and the held controls ``u_ij`` in the bottom p rows; the legend gives
    each loop's summed ISE and its interaction (the worst off-diagonal peak).
    """
    if not evaluations:
        raise ValueError("`evaluations` is empty: nothing to plot.")
    ev0 = evaluations[0][1]
    if np.ndim(ev0.y) == 3:
        if any(np.shape(ev.y)[:2] != ev0.y.shape[:2] for _, ev in evaluations):
            raise ValueError("`evaluations` mix loops of different sizes.")
        with mpl.rc_context(_RC):
            return _channel_steps(fig, evaluations, colors, title)
    with mpl.rc_context(_RC):
        rows = {"height_ratios": [2.2, 1.1, 1.1]}
        fig, axes, groups = _columns(fig, 3, len(evaluations), (8.0, 8.2), 9.0, gridspec_kw=rows)
        handles = [_step_column(axes[:, c], evaluations, g, colors) for c, g in enumerate(groups)]
        stable = [ev for _, ev in evaluations if ev.stable]  # unstable: not in the limits
        everyone = [ev for _, ev in evaluations]
        signals = (lambda ev: ev.y, lambda ev: ev.y - ev.y_reference, lambda ev: ev.u_samples)
        for r, get in enumerate(signals):
            keep = [get(ev) for ev in stable] + ([ev0.y_reference] if r == 0 else [])
            lim = _finite_limits(keep or [get(ev) for ev in everyone])
            if lim:
                axes[r, 0].set_ylim(*lim)
        axes[0, 0].set_xlim(0.0, ev0.t_final)
        axes[0, 0].set_ylabel("output y(t) (–)")
        axes[1, 0].set_ylabel(r"$y(t) - y_M(t)$ (–)")
        axes[2, 0].set_ylabel("control u(t) (–)")
        for c, g in enumerate(groups):
            axes[2, c].set_xlabel("time t (s)")
            axes[1, c].set_title("tracking error against the reference model", fontsize=9.5)
            axes[2, c].set_title("control signal held by the zero-order hold", fontsize=9.5)
            if len(groups) > 1:
                axes[0, c].set_title(f"designs {g[0] + 1}–{g[-1] + 1} of {len(evaluations)}")
            handles[c].append(_handle({"color": "k", "linestyle": "none"}, "o", "samples y(kT⁻)"))
        text = title or f"Step responses of the sampled-data loops (T = {ev0.sampling_time:g} s)"
        _finish(fig, axes, text, handles, loc="lower right")
    return fig


# ================================================================== frequency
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


# ============================================================ singular values
def plot_singular_values(
    fits: Sequence[tuple[str, LoewnerFit, int | None]],
    *,
    title: str | None = None,
    colors: Mapping[str, str] | None = None,
    ax: matplotlib.axes.Axes | None = None,
) -> matplotlib.figure.Figure:
    """Normalised singular values of the Loewner pencil, tolerance and chosen orders.

    Parameters
    ----------
    fits : sequence of (str, LoewnerFit, int or None)
        Label, :class:`hlddc_opt.LoewnerFit` (``DesignResult.loewner.fit``) and
        the controller order of each design (``DesignResult.order``). Designs
        whose fits have the same singular values (rtol 1e-9: a refinement and its
        Loewner start) are drawn as one curve labelled with all their names; each
        order is a vertical line labelled with the designs of that order.
    title : str, optional
        Axes title.
    colors : mapping, optional
        Colour per label (:func:`design_colors`); a shared curve takes the colour
        of its first design.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: those of a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        The figure of `ax` when given.
    """
    if not fits:
        raise ValueError("`fits` is empty: nothing to plot.")
    labels = [f[0] for f in fits]
    with mpl.rc_context(_RC):
        own = ax is None
        fig, ax = _subplots(None, figsize=(8.0, 4.6)) if own else (ax.figure, ax)
        tols = sorted({float(fit.tol) for _, fit, _ in fits})
        floor = np.inf
        curves = _same_fits(fits)
        for j, (labs, fit) in enumerate(curves):
            i = labels.index(labs[0])
            sv = np.asarray(fit.singular_values, dtype=float)
            sv = sv / sv[0] if sv.size and sv[0] > 0 else sv
            pos = sv > 0
            floor = min(floor, float(np.min(sv[pos]))) if np.any(pos) else floor
            size = 6.0 - 3.0 * j / len(curves)  # the later, the smaller: overlaps show
            ax.semilogy(
                np.arange(1, sv.size + 1)[pos], sv[pos], marker=_MARKERS[i % len(_MARKERS)],
                markersize=size, markerfacecolor="none", lw=1.0,
                color=_style(i, labs[0], colors)["color"],
                label=f"{' / '.join(labs)}: rank {fit.rank} at the tolerance",
            )  # fmt: skip
        orders: dict[int, list[str]] = {}
        for label, _, order in fits:
            if order is not None:
                orders.setdefault(int(order), []).append(label)
        for j, (order, labs) in enumerate(sorted(orders.items())):
            who = f" ({', '.join(labs)})" if len(orders) > 1 else ""
            ax.axvline(order + 0.5, color="0.2", linestyle=(0, (1, 1 + j)), lw=1.5,
                       label=f"controller order {order}{who}")  # fmt: skip
        for tol in tols:
            ax.axhline(tol, color="0.3", linestyle="--", lw=1.0, label=f"tolerance {tol:g}")
        ax.set_ylim(bottom=max(min(floor, min(tols)) / 10.0, 1e-18), top=3.0)
        ax.set_xlabel("index i")
        ax.set_ylabel(r"$\sigma_i/\sigma_1$ of $[\mathbb{L}\ \ \sigma\mathbb{L}]$ (–)")
        ax.set_title(title or "Loewner singular values (normalised)")
        if own:
            fig.tight_layout()
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), frameon=False)  # hides none
    return fig


# ======================================================== interpolation error
def plot_interpolation_errors(
    panels: Sequence[tuple[str, Sequence[tuple[str, NDArray, NDArray]]]],
    *,
    sampling_time: float | None = None,
    title: str | None = None,
    colors: Mapping[str, str] | None = None,
    fig: matplotlib.figure.Figure | None = None,
) -> matplotlib.figure.Figure:
    """Relative interpolation error ``|K(z_i) − Ψ_i|/|Ψ_i|`` against frequency.

    Parameters
    ----------
    panels : sequence of (str, sequence of (str, ndarray, ndarray))
        One row of panels per target: its title and, for each design, the label,
        the frequencies ω_i (rad/s) and the relative errors. Beyond
        :data:`PER_PANEL` designs, one column per group of designs, the axes shared.
    sampling_time : float, optional
        Marks the Nyquist frequency.
    title : str, optional
        Figure title.
    colors : mapping, optional
        Colour per label (:func:`design_colors`).
    fig : matplotlib.figure.Figure, optional
        Empty figure to draw the panels into (default: a new one).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not panels:
        raise ValueError("`panels` is empty: nothing to plot.")
    labels: list[str] = []
    for _, curves in panels:
        labels += [c[0] for c in curves if c[0] not in labels]
    with mpl.rc_context(_RC):
        fig, axes, groups = _columns(
            fig, len(panels), len(labels), (8.0, 3.3 * len(panels) + 0.6), 3.3 * len(panels) + 1.4
        )
        for r, (ptitle, curves) in enumerate(panels):
            for c, group in enumerate(groups):
                mine = [cv for cv in curves if labels.index(cv[0]) in group]
                for j, (label, w, err) in enumerate(mine):
                    i = labels.index(label)
                    st = {**_style(i, label, colors), **_marks(i, j, len(w), len(mine))}
                    e = np.maximum(np.asarray(err, dtype=float), 1e-17)
                    axes[r, c].loglog(w, e, lw=1.2, label=f"{label} (max {np.max(err):.2g})", **st)
                if sampling_time is not None:
                    _nyquist_line(axes[r, c], sampling_time, label=True)
                axes[r, c].set_title(ptitle, fontsize=10)
                axes[-1, c].set_xlabel(r"frequency $\omega_i$ (rad/s)")
            axes[r, 0].set_ylabel(r"$|K(z_i)-\Psi_i|\,/\,|\Psi_i|$ (–)")
        text = title or "Relative interpolation error on the target data"
        if len(groups) == 1:
            text += "\n" + panels[0][0]
        _finish(fig, axes, text, [], fontsize=10.5)
        for ax in axes.flat:  # one legend per panel: the largest errors differ by target
            hs = _with_markers(ax.get_legend_handles_labels()[0])
            _legend(ax, len(hs) if len(groups) == 1 else 0, handles=hs)
    return fig


# ====================================================================== sweep
def _period_ticks(ax: matplotlib.axes.Axes, periods: Sequence[float]) -> None:
    """Ticks at the swept periods (at most ~8 labelled), not only at the decades."""
    if not periods:
        return
    step = max(1, math.ceil(len(periods) / 8))
    ax.set_xticks(periods[::step])
    ax.xaxis.set_major_formatter(mticker.FuncFormatter(lambda x, _: f"{x:g}"))
    ax.xaxis.set_minor_locator(mticker.FixedLocator(periods))
    ax.xaxis.set_minor_formatter(mticker.NullFormatter())


def plot_sweep(
    result: SweepResult,
    *,
    title: str | None = None,
    fig: matplotlib.figure.Figure | None = None,
) -> matplotlib.figure.Figure:
    """ISE and closed-loop spectral radius against the sampling period, per method.

    Parameters
    ----------
    result : SweepResult
        :func:`hlddc_opt.studies.sweep.sampling_sweep` result.
    title : str, optional
        Figure title.
    fig : matplotlib.figure.Figure, optional
        Empty figure to draw the two panels into (default: a new one).

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    With a plant model, the top panel is the step-response ISE (log scale) and
    the bottom one the spectral radius of the discrete closed loop, with a
    line at 1. Without a plant model, the top panel shows the largest
    interpolation error on the aliasing-aware target and the bottom one the
    modulus margin of the data-based loop check, ``min |1 + L|``, on a log scale.
    An extreme value (a radius above :data:`RHO_CLIP`, a margin above
    :data:`MARGIN_CLIP` times the median margin) is drawn on the top edge with an
    upward triangle and its value written, so that it does not flatten the others.
    Unstable verdicts are crossed in red; each method has its own colour, line
    style and marker; failed designs are left out.
    """
    rows, labels = list(result.rows), list(result.labels)

    def any_finite(attr: str) -> bool:
        return any(r.ok and getattr(r, attr) is not None and math.isfinite(getattr(r, attr))
                   for r in rows)  # fmt: skip

    exact = any_finite("spectral_radius")
    top_attr = "ise" if any_finite("ise") else "max_error_exact"
    bottom_attr = "spectral_radius" if exact else "loop_modulus_margin"
    colors = design_colors(labels)
    bottom = np.concatenate(
        [[np.nan], *(_sweep_series(rows, la, bottom_attr)[1] for la in labels)]
    )
    pos = bottom[np.isfinite(bottom) & (bottom > 0)]
    cap = RHO_CLIP if exact else MARGIN_CLIP * float(np.median(pos)) if pos.size else np.inf
    with mpl.rc_context(_RC):
        fig, (ax_t, ax_b) = _subplots(fig, 2, 1, figsize=(8.0, 6.6), sharex=True)
        marked = clipped = False
        for i, label in enumerate(labels):
            st = {**_style(i, label, colors), "marker": _MARKERS[i % len(_MARKERS)]}
            for ax, attr in ((ax_t, top_attr), (ax_b, bottom_attr)):
                t, v, bad = _sweep_series(rows, label, attr)
                ok = np.isfinite(v) & ((v > 0) | (attr == "spectral_radius"))  # log axes: > 0
                if not np.any(ok):
                    continue
                over = ok & (v > cap) & (ax is ax_b)
                vv = np.where(over, cap, v)  # on the top edge, marked and written
                ax.plot(t[ok], vv[ok], markersize=4.5, markerfacecolor="none", lw=1.2,
                        label=label if ax is ax_t else None, **st)  # fmt: skip
                for tk, vk in zip(t[over], v[over], strict=True):
                    ax.plot(tk, cap, marker="^", markersize=9, color=st["color"])
                    ax.annotate(f"{vk:.3g}", (tk, cap), xytext=(4, -12),
                                textcoords="offset points", fontsize=8)  # fmt: skip
                    clipped = True
                sel = ok & bad
                if np.any(sel):
                    ax.plot(t[sel], vv[sel], linestyle="none", marker="x", markersize=9,
                            markeredgewidth=2.0, color="red",
                            label=None if marked else "unstable loop")  # fmt: skip
                    marked = True
        ax_t.set_xscale("log")
        ax_t.set_yscale("log")
        _period_ticks(ax_b, sorted({r.sampling_time for r in rows}))
        ise = top_attr == "ise"
        ax_t.set_ylabel("step-response ISE (–)" if ise else "max interpolation error e* (–)")
        if exact:
            ax_b.axhline(1.0, color="0.3", linestyle="--", lw=1.0, label="stability limit ρ = 1")
            ax_b.set_ylabel("closed-loop spectral radius ρ (–)")
        else:
            ax_b.set_yscale("log")
            ax_b.set_ylabel("loop modulus margin min|1+L| (–, log)")
        if clipped:
            ax_b.set_ylim(top=cap * (1.08 if exact else 1.5))
            ax_b.plot([], [], "k^", label=f"above {cap:.3g}: on the edge, value written")
        ax_b.set_xlabel("sampling period T (s)")
        handles = ax_t.get_legend_handles_labels()[0] + ax_b.get_legend_handles_labels()[0]
        if handles:  # beside the panels: it hides no curve
            ax_t.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        if not any_finite(top_attr):
            ax_t.text(0.5, 0.5, "no data", transform=ax_t.transAxes, ha="center")
        order = f", order {result.options['order']}" if result.options.get("order") else ""
        what = "exact loop from the plant model" if exact else "data-based loop check"
        ax_t.set_title(title or f"Sampling-period sweep{order} ({what})")
        fig.tight_layout()
    return fig


# ==================================================================== margins
def _weight_values(weight: Any, omega: NDArray, sampling_time: float, name: str) -> NDArray:
    """``|W(ω)|`` on `omega` from an LTI (continuous on ``jω``, discrete on ``e^{jωT}``),
    a callable of ω (rad/s) or an array on the grid."""
    if isinstance(weight, ct.TransferFunction | ct.StateSpace):
        if weight.ninputs != 1 or weight.noutputs != 1:
            raise ValueError(f"`weights[{name!r}]` must be a SISO weight.")
        if ct.isctime(weight, strict=True) or weight.dt is None:
            pts = 1j * omega
        else:
            pts = np.exp(1j * omega * float(weight.dt))
        return np.abs(np.asarray(weight(pts), dtype=complex)).ravel()
    if callable(weight):
        return np.abs(np.asarray(weight(omega), dtype=complex)).ravel() * np.ones(omega.size)
    vals = np.abs(np.asarray(weight, dtype=complex)).ravel()
    if vals.size == 1:
        return np.full(omega.size, float(vals[0]))
    if vals.size != omega.size:
        raise ValueError(
            f"`weights[{name!r}]` must be an LTI weight, a callable of ω or an array on the "
            f"loop grid ({omega.size} points), got {vals.size} values."
        )
    return vals


def _closed_loop_gains(m: Margins) -> dict[str, NDArray]:
    """``|S|``, ``|K S|``, ``|T|`` on the grid (MIMO: largest singular values, output
    loop ``S = (I + P K)⁻¹``)."""
    pd, kr = m.plant_response, m.controller_response
    lo = np.einsum("ijn,jkn->nik", pd, kr)  # (N, p, p)
    eye = np.eye(lo.shape[1])
    s = np.linalg.inv(eye + lo)
    ks = np.einsum("ijn,njk->nik", kr, s)
    t = eye - s

    def sv(x: NDArray) -> NDArray:
        return np.linalg.svd(x, compute_uv=False)[:, 0]

    return {"S": sv(s), "KS": sv(ks), "T": sv(t)}


def margins_figure(
    loops: Margins | Sequence[Margins | tuple[str, Margins]],
    *,
    weights: Mapping[str, Any] | Sequence[Mapping[str, Any] | None] | None = None,
    title: str | None = None,
    colors: Mapping[str, str] | None = None,
    fig: matplotlib.figure.Figure | None = None,
) -> matplotlib.figure.Figure:
    """Nyquist plot of each loop with its modulus-margin circle; ``|S|``, ``|K S|``, ``|T|``.

    Four panels: the Nyquist curves ``L(e^{jωT})`` (``ω`` over ``(0, π/T)`` solid, its
    mirror image dotted) with, for each loop, the circle of radius
    ``modulus_margin`` around −1 that the curve touches; then ``|S|``, ``|K S|``
    and ``|T|`` against frequency (dB), each with the bound ``1/|W|`` of its weight
    when given (``|W S| <= 1`` means ``|S|`` below ``1/|W|``). A MIMO loop draws
    its loop-at-a-time curves ``l_j`` in the Nyquist panel and the largest singular
    values of ``S = (I + P K)⁻¹``, ``K S`` and ``T = I − S``.

    Parameters
    ----------
    loops : Margins or sequence of Margins or of (str, Margins)
        One loop per plant (:func:`hlddc_opt.margins`), optionally labelled.
    weights : mapping or sequence of mappings, optional
        ``{"S": W1, "KS": W2, "T": W3}`` (any subset): each a python-control SISO
        LTI (continuous, on ``jω``; discrete, on ``e^{jωT}``), a callable of ω
        (rad/s) or an array on the loop's grid. One mapping for every loop, or one
        per loop (None for none).
    title : str, optional
        Figure title.
    colors : mapping, optional
        Colour per label (:func:`design_colors`).
    fig : matplotlib.figure.Figure, optional
        Empty figure to draw the four panels into (default: a new one).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        No loop, or a weight of the wrong size.
    TypeError
        A loop that is not a :class:`hlddc_opt.Margins`.

    Examples
    --------
    >>> import control as ct, hlddc_opt as ho
    >>> from hlddc_opt.report.figures import margins_figure
    >>> ex = ho.examples.dc_motor()
    >>> mg = ho.margins(ex.plant, ex.hlddc_note, delay=False)
    >>> fig = margins_figure([("HLDDC", mg)], weights={"S": ct.tf([1, 0.2], [1.5, 0.1])})
    >>> len(fig.axes)
    4
    """
    items = [loops] if isinstance(loops, Margins) else list(loops)
    if not items:
        raise ValueError("`loops` is empty: nothing to plot.")
    pairs: list[tuple[str, Margins]] = []
    for i, it in enumerate(items):
        label, m = it if isinstance(it, tuple) else (f"loop {i + 1}", it)
        if not isinstance(m, Margins):
            raise TypeError(
                f"`loops` must hold hlddc_opt.Margins results, got {type(m).__name__}."
            )
        pairs.append((str(label), m))
    if weights is None or isinstance(weights, Mapping):
        per_loop = [weights] * len(pairs)
    else:
        per_loop = list(weights)
        if len(per_loop) != len(pairs):
            raise ValueError(
                f"`weights` must be one mapping or one per loop ({len(pairs)}), "
                f"got {len(per_loop)}."
            )
    labels = [la for la, _ in pairs]
    with mpl.rc_context(_RC):
        fig, axes = _subplots(fig, 2, 2, figsize=(11.0, 8.6))
        ax_n, ax_s, ax_ks, ax_t = axes.flat
        theta = np.linspace(0.0, 2 * np.pi, 241)
        bounded: set[str] = set()
        mimo = any(m.loop.ndim > 1 for _, m in pairs)
        for i, (label, m) in enumerate(pairs):
            st = _style(i, label, colors)
            curves = [(label, m.loop, m)] if m.loop.ndim == 1 else [
                (f"{label}, channel {s.channel}", s.loop, s) for s in m.loop_at_a_time
            ]  # fmt: skip
            for j, (lab, loop, mm) in enumerate(curves):
                ls = st["linestyle"] if len(curves) == 1 else _LINESTYLES[j % len(_LINESTYLES)]
                ax_n.plot(loop.real, loop.imag, color=st["color"], linestyle=ls, lw=1.3,
                          label=f"{lab}: modulus margin {mm.modulus_margin:.3g}")  # fmt: skip
                ax_n.plot(loop.real, -loop.imag, color=st["color"], linestyle=":", lw=0.8)
                r = mm.modulus_margin
                ax_n.plot(-1 + r * np.cos(theta), r * np.sin(theta), color=st["color"],
                          linestyle="--", lw=0.9)  # fmt: skip
            gains = _closed_loop_gains(m)
            shared = i > 0 and per_loop[i] is per_loop[0]  # one set of weights: drawn once
            for ax, key in ((ax_s, "S"), (ax_ks, "KS"), (ax_t, "T")):
                ax.semilogx(m.omega, _db(gains[key]), lw=1.3, label=label, **st)
                w_map = per_loop[i] or {}
                if key in w_map and w_map[key] is not None and not shared:
                    bounded.add(key)
                    wv = _weight_values(w_map[key], m.omega, m.sampling_time, key)
                    one = per_loop.count(per_loop[0]) == len(per_loop)
                    with np.errstate(divide="ignore"):
                        ax.semilogx(m.omega, -_db(wv), lw=1.2, linestyle=(0, (4, 2, 1, 2)),
                                    color=REFERENCE_COLOR if one else st["color"],
                                    label="1/|W|" if one else f"1/|W| ({label})")  # fmt: skip
        ax_n.plot([-1.0], [0.0], marker="+", color="black", markersize=12, mew=2)
        ax_n.axhline(0.0, color="0.6", lw=0.6)
        ax_n.axvline(0.0, color="0.6", lw=0.6)
        ax_n.set_xlim(-3.0, 2.0)
        ax_n.set_ylim(-2.5, 2.5)
        ax_n.set_aspect("equal", adjustable="box")
        ax_n.set_xlabel(r"Re $L(e^{j\omega T})$")
        ax_n.set_ylabel(r"Im $L(e^{j\omega T})$")
        ax_n.set_title("Nyquist plot, modulus-margin circles (dashed)")
        for ax, text, key in ((ax_s, "|S|", "S"), (ax_ks, "|K S|", "KS"), (ax_t, "|T|", "T")):
            ax.set_ylabel(f"{text} (dB)" + (", σ̄ for MIMO" if mimo else ""))
            ax.set_xlabel(r"frequency $\omega$ (rad/s)")
            ax.set_title(text + (" and its bound 1/|W|" if key in bounded else ""))
            _nyquist_line(ax, pairs[0][1].sampling_time, label=False)
            vals = [ln.get_ydata() for ln in ax.get_lines()]
            lim = _finite_limits([np.asarray(v, dtype=float) for v in vals], pad=0.08)
            if lim:
                ax.set_ylim(max(lim[0], -80.0), min(lim[1], 60.0))
        _legend(ax_n, len(labels), loc="lower right")
        _legend(ax_s, len(ax_s.get_lines()), loc="lower right")
        if title:
            fig.suptitle(title, fontsize=11)
        fig.tight_layout()
    return fig
