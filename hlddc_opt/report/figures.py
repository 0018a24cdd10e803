"""Figures in the style of the note: step responses, frequency responses, diagnostics.

Every function draws one figure and returns it (a ``matplotlib.figure.Figure``);
:func:`save_figure` writes it as PNG (``dpi=120``). A function draws into the
`ax` (one panel) or the empty `fig` (several panels) it is given, so a notebook
can compose them; without one it makes a standalone ``Figure`` (no pyplot), so it
works without a display and never changes the caller's backend. Colours follow the
order of the designs; pass the same `colors` mapping (:func:`design_colors`) to
every figure of a report so that a design has the same colour everywhere.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import control as ct
import matplotlib as mpl
import matplotlib.axes
import matplotlib.figure
import matplotlib.ticker as mticker
import numpy as np
from numpy.typing import NDArray

from .._models import discrete_response
from ..analysis.sampled import Evaluation
from ..data import FrequencyData
from ..interpolation import LoewnerFit
from ..sampling import holder
from ..sweep import SweepResult

__all__ = [
    "DPI",
    "design_colors",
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
_RC = {
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 8.5,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linestyle": ":",
}
_PALETTE = (
    "#1f77b4",  # blue
    "#d62728",  # red
    "#2ca02c",  # green
    "#ff7f0e",  # orange
    "#9467bd",  # purple
    "#8c564b",  # brown
    "#e377c2",  # pink
    "#17becf",  # cyan
    "#bcbd22",  # olive
    "#7f7f7f",  # grey
)
_LINESTYLES = ("-", "--", "-.", ":")
REFERENCE_COLOR = "black"


def design_colors(labels: Sequence[str]) -> dict[str, str]:
    """One colour per design label, in order (cycling after ten).

    Parameters
    ----------
    labels : sequence of str
        Design labels, in the order of the report.

    Returns
    -------
    dict of str to str
        Matplotlib colour of each label.
    """
    return {lab: _PALETTE[i % len(_PALETTE)] for i, lab in enumerate(labels)}


def _style(i: int, label: str, colors: Mapping[str, str] | None) -> dict:
    color = (colors or {}).get(label, _PALETTE[i % len(_PALETTE)])
    return {"color": color, "linestyle": _LINESTYLES[(i // 2) % len(_LINESTYLES)]}


def _subplots(fig: matplotlib.figure.Figure | None, *args, figsize: tuple[float, float], **kwargs):
    """``(figure, axes)`` on `fig`, or on a standalone Figure: no pyplot, no global
    backend change, nothing left open (importing the package never touches a
    notebook's backend)."""
    if fig is None:
        fig = matplotlib.figure.Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kwargs)


def _one_axes(
    ax: matplotlib.axes.Axes | None, figsize: tuple[float, float]
) -> tuple[matplotlib.figure.Figure, matplotlib.axes.Axes, bool]:
    """``(figure, axes, own)``: the given axes and its figure, or a new standalone pair."""
    if ax is not None:
        return ax.figure, ax, False
    fig, ax = _subplots(None, figsize=figsize)
    return fig, ax, True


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


def _nyquist_line(ax: matplotlib.axes.Axes, sampling_time: float, *, label: bool) -> None:
    ax.axvline(
        np.pi / sampling_time,
        color="0.35",
        linestyle="--",
        linewidth=1.0,
        label=f"Nyquist π/T = {np.pi / sampling_time:.4g} rad/s" if label else None,
    )


def _legend(ax: matplotlib.axes.Axes, n_entries: int, *, loc: str = "best") -> None:
    """Legend inside the axes when short, outside on the right when long."""
    if n_entries > 6:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    else:
        ax.legend(loc=loc, framealpha=0.9)


def _finite_limits(arrays: Sequence[NDArray], pad: float = 0.08) -> tuple[float, float] | None:
    vals = [np.asarray(a, dtype=float) for a in arrays if np.size(a)]
    vals = [v[np.isfinite(v)] for v in vals]
    vals = [v for v in vals if v.size]
    if not vals:
        return None
    lo = min(float(v.min()) for v in vals)
    hi = max(float(v.max()) for v in vals)
    span = hi - lo if hi > lo else max(abs(hi), 1.0)
    return lo - pad * span, hi + pad * span


# ======================================================================= step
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
        Empty figure to draw the three panels into (default: a new one).

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Top: reference ``y_M(t)`` (black, dashed), each loop's continuous output
    ``y(t)`` (intersample included) with the sampled values ``y(kT⁻)``
    marked. Middle: the tracking error ``y(t) − y_M(t)``. Bottom: the held
    control ``u(t)`` (zero-order hold, step style). Unstable loops are drawn
    but do not set the axis limits, and say so in the legend.
    """
    if not evaluations:
        raise ValueError("`evaluations` is empty: nothing to plot.")
    with mpl.rc_context(_RC):
        fig, (ax_y, ax_e, ax_u) = _subplots(
            fig,
            3,
            1,
            figsize=(8.0, 8.2),
            sharex=True,
            gridspec_kw={"height_ratios": [2.2, 1.1, 1.1]},
        )
        ev0 = evaluations[0][1]
        y_keep, e_keep, u_keep = [ev0.y_reference], [], []
        for i, (label, ev) in enumerate(evaluations):
            st = _style(i, label, colors)
            tag = f"{label} (ISE {ev.ise:.3g})" if ev.stable else f"{label} (UNSTABLE)"
            ax_y.plot(ev.t, ev.y, lw=1.4, label=tag, **st)
            ax_y.plot(
                ev.t_samples,
                ev.y_samples,
                linestyle="none",
                marker="o",
                markersize=3.2,
                markerfacecolor="none",
                color=st["color"],
            )
            err = ev.y - ev.y_reference
            ax_e.plot(ev.t, err, lw=1.2, **st)
            ax_u.step(ev.t_samples, ev.u_samples, where="post", lw=1.2, **st)
            if ev.stable:
                y_keep.append(ev.y)
                e_keep.append(err)
                u_keep.append(ev.u_samples)
        ax_y.plot(
            ev0.t,
            ev0.y_reference,
            color=REFERENCE_COLOR,
            lw=1.8,
            linestyle=(0, (5, 3)),
            zorder=5,
            label="reference M",
        )
        ax_y.plot([], [], "ko", markerfacecolor="none", markersize=3.2, label="samples y(kT⁻)")
        ax_e.axhline(0.0, color=REFERENCE_COLOR, lw=0.8)
        for ax, keep, fallback in (
            (ax_y, y_keep, None),
            (ax_e, e_keep, [ev.y - ev.y_reference for _, ev in evaluations]),
            (ax_u, u_keep, [ev.u_samples for _, ev in evaluations]),
        ):
            lim = _finite_limits(keep or fallback or [])
            if lim:
                ax.set_ylim(*lim)
        ax_y.set_xlim(0.0, ev0.t_final)
        ax_y.set_ylabel("output y(t) (–)")
        ax_e.set_ylabel(r"$y(t) - y_M(t)$ (–)")
        ax_u.set_ylabel("control u(t) (–)")
        ax_u.set_xlabel("time t (s)")
        ax_y.set_title(
            title or f"Step responses of the sampled-data loops (T = {ev0.sampling_time:g} s)"
        )
        ax_e.set_title("tracking error against the reference model", fontsize=9.5)
        ax_u.set_title("control signal held by the zero-order hold", fontsize=9.5)
        fig.tight_layout()
        _legend(ax_y, len(evaluations) + 2, loc="lower right")
    return fig


# ================================================================== frequency
def _db(h: NDArray) -> NDArray:
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(np.abs(h))


def _phase_deg(h: NDArray) -> NDArray:
    ph = np.rad2deg(np.unwrap(np.angle(h)))
    if ph.size:
        ph = ph - 360.0 * np.round(ph[0] / 360.0)
    return ph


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
        Empty figure to draw the two panels into (default: a new one).

    Returns
    -------
    matplotlib.figure.Figure
    """
    T = float(sampling_time)
    nyq = np.pi / T
    lows = [d.omega[0] for d in [ideal, *(t for _, t in targets)] if d is not None]
    w_lo = min(lows) if lows else 1e-2 * nyq
    w_hi = 3.0 * nyq
    if ideal is not None:
        w_hi = min(w_hi, float(ideal.omega[-1]))
    if omega_max is not None:
        w_hi = float(omega_max)
    w_hi = max(w_hi, 1.05 * nyq)
    # K_d(e^{jωT}) is periodic: past π/T the curves would only mirror it
    w_disc = np.logspace(np.log10(w_lo), np.log10(nyq * (1 - 1e-3)), 1500)
    r_disc = holder(1j * w_disc, T)

    with mpl.rc_context(_RC):
        fig, (ax_m, ax_p) = _subplots(fig, 2, 1, figsize=(8.0, 6.6), sharex=True)
        mags, disc_mags = [], []
        if ideal is not None:
            sel = ideal.omega <= w_hi * (1 + 1e-12)
            h = ideal.siso[sel]
            ax_m.semilogx(
                ideal.omega[sel],
                _db(h),
                color=REFERENCE_COLOR,
                lw=2.0,
                label=r"$K^\star(j\omega)$",
            )
            ax_p.semilogx(ideal.omega[sel], _phase_deg(h), color=REFERENCE_COLOR, lw=2.0)
            mags.append(_db(h))
        markers = ("o", "s", "^", "D")
        for i, (label, tgt) in enumerate(targets):
            h = tgt.siso * holder(1j * tgt.omega, T)
            kw = {
                "linestyle": "none",
                "marker": markers[i % len(markers)],
                "markersize": 4.0,
                "markerfacecolor": "none",
                "color": "0.25" if i == 0 else "0.55",
            }
            ax_m.semilogx(tgt.omega, _db(h), label=label, **kw)
            ax_p.semilogx(tgt.omega, _phase_deg(h), **kw)
            mags.append(_db(h))
        for i, (label, k) in enumerate(controllers):
            st = _style(i, label, colors)
            kz = discrete_response(k, w_disc)[0, 0] * r_disc
            ax_m.semilogx(w_disc, _db(kz), lw=1.3, label=label, **st)
            ax_p.semilogx(w_disc, _phase_deg(kz), lw=1.3, **st)
            disc_mags.append(_db(kz))
        _nyquist_line(ax_m, T, label=True)
        _nyquist_line(ax_p, T, label=False)
        # limits from K* and the targets, widened for the controllers but not down to
        # the notch of a zero at z = -1 (Tustin), which would flatten everything else
        ref_lim = _finite_limits(mags, pad=0.0)
        lo_c = [np.percentile(m[np.isfinite(m)], 2) for m in disc_mags if np.any(np.isfinite(m))]
        hi_c = [np.max(m[np.isfinite(m)]) for m in disc_mags if np.any(np.isfinite(m))]
        lim = _finite_limits([np.array(ref_lim or []), np.array(lo_c), np.array(hi_c)], pad=0.08)
        if lim:
            ax_m.set_ylim(*lim)
        ax_m.set_xlim(w_lo, w_hi)
        ax_m.set_ylabel("magnitude (dB)")
        ax_p.set_ylabel("phase (deg)")
        ax_p.set_xlabel("frequency ω (rad/s)")
        ax_m.set_title(
            (title or f"Controllers, holder included (T = {T:g} s)")
            + "\n"
            + r"$K^\star(j\omega)$ (continuous), $K_d(e^{j\omega T})\,R(j\omega)$ "
            + r"(discrete, $R$: ideal holder), targets $\Psi_i\,R(j\omega_i)$",
            fontsize=10.5,
        )
        fig.tight_layout()
        _legend(ax_m, len(controllers) + len(targets) + 2)
    return fig


# ============================================================ singular values
def plot_singular_values(
    fits: Sequence[tuple[str, LoewnerFit, int | None]],
    *,
    title: str | None = None,
    colors: Mapping[str, str] | None = None,
    ax: matplotlib.axes.Axes | None = None,
) -> matplotlib.figure.Figure:
    """Normalised singular values of the Loewner pencil, tolerance and chosen order.

    Parameters
    ----------
    fits : sequence of (str, LoewnerFit, int or None)
        Label, :class:`hlddc_opt.LoewnerFit` (``DesignResult.loewner.fit``) and
        the controller order chosen (``DesignResult.order``).
    title : str, optional
        Axes title.
    colors : mapping, optional
        Colour per label (:func:`design_colors`).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: those of a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        The figure of `ax` when given.
    """
    if not fits:
        raise ValueError("`fits` is empty: nothing to plot.")
    with mpl.rc_context(_RC):
        fig, ax, own = _one_axes(ax, (8.0, 4.6))
        tols = set()
        floor = np.inf
        orders: dict[int, list[str]] = {}
        for i, (label, fit, order) in enumerate(fits):
            st = _style(i, label, colors)
            sv = np.asarray(fit.singular_values, dtype=float)
            sv = sv / sv[0] if sv.size and sv[0] > 0 else sv
            idx = np.arange(1, sv.size + 1)
            pos = sv > 0
            if np.any(pos):
                floor = min(floor, float(np.min(sv[pos])))
            ax.semilogy(
                idx[pos],
                sv[pos],
                marker="o",
                markersize=3.0,
                lw=1.0,
                color=st["color"],
                label=f"{label}: rank {fit.rank} at the tolerance",
            )
            if order is not None:
                orders.setdefault(int(order), []).append(label)
            tols.add(float(fit.tol))
        for j, (order, labs) in enumerate(sorted(orders.items())):
            ax.axvline(
                order + 0.5,
                color="0.2",
                linestyle=(0, (1, 1 + j)),
                lw=1.5,
                label=f"controller order {order}"
                + (f" ({', '.join(labs)})" if len(orders) > 1 else ""),
            )
        for tol in sorted(tols):
            ax.axhline(tol, color="0.3", linestyle="--", lw=1.0, label=f"tolerance {tol:g}")
        ax.set_ylim(bottom=max(min(floor, min(tols)) / 10.0, 1e-18), top=3.0)
        ax.set_xlabel("index i")
        ax.set_ylabel(r"$\sigma_i/\sigma_1$ of $[\mathbb{L}\ \ \sigma\mathbb{L}]$ (–)")
        ax.set_title(title or "Loewner singular values (normalised)")
        if own:
            fig.tight_layout()
        _legend(ax, len(fits) + len(orders) + len(tols), loc="upper right")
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
        One panel per target: its title and, for each design, the label, the
        frequencies ω_i (rad/s) and the relative errors.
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
    with mpl.rc_context(_RC):
        fig, axes = _subplots(
            fig, len(panels), 1, figsize=(8.0, 3.3 * len(panels) + 0.6), sharex=True, squeeze=False
        )
        labels = []
        for _, curves in panels:
            labels += [c[0] for c in curves if c[0] not in labels]
        for ax, (ptitle, curves) in zip(axes[:, 0], panels, strict=True):
            for label, w, err in curves:
                i = labels.index(label)
                st = _style(i, label, colors)
                e = np.maximum(np.asarray(err, dtype=float), 1e-17)
                ax.loglog(w, e, lw=1.2, label=f"{label} (max {np.max(err):.2g})", **st)
            if sampling_time is not None:
                _nyquist_line(ax, sampling_time, label=True)
            ax.set_ylabel(r"$|K(z_i)-\Psi_i|\,/\,|\Psi_i|$ (–)")
            ax.set_title(ptitle, fontsize=10)
        axes[-1, 0].set_xlabel(r"frequency $\omega_i$ (rad/s)")
        axes[0, 0].set_title(
            (title or "Relative interpolation error on the target data") + "\n" + panels[0][0],
            fontsize=10.5,
        )
        fig.tight_layout()
        for ax, (_, curves) in zip(axes[:, 0], panels, strict=True):
            _legend(ax, len(curves) + 1)
    return fig


# ====================================================================== sweep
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
        :func:`hlddc_opt.sweep.sampling_sweep` result.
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
    line at 1; unstable points are marked with a red cross. Without a plant
    model, the top panel shows the largest interpolation error on the
    aliasing-aware target and the bottom one the modulus margin of the
    data-based loop check, ``min |1 + L|``, unstable verdicts crossed. Failed
    designs are left out.
    """
    rows = list(result.rows)
    labels = list(result.labels)

    def series(label: str, attr: str) -> tuple[NDArray, NDArray, NDArray]:
        rs = [r for r in rows if r.label == label and r.ok]
        t = np.array([r.sampling_time for r in rs], dtype=float)
        v = np.array(
            [np.nan if getattr(r, attr) is None else getattr(r, attr) for r in rs], dtype=float
        )
        if attr in ("spectral_radius", "ise"):
            bad = np.array([r.stable is False for r in rs], dtype=bool)
        else:
            bad = np.array([r.loop_check_stable is False for r in rs], dtype=bool)
        return t, v, bad

    def any_finite(attr: str) -> bool:
        return any(
            r.ok and getattr(r, attr) is not None and math.isfinite(getattr(r, attr)) for r in rows
        )

    exact = any_finite("spectral_radius")
    top_attr = "ise" if any_finite("ise") else "max_error_exact"
    bottom_attr = "spectral_radius" if exact else "loop_modulus_margin"
    colors = design_colors(labels)
    with mpl.rc_context(_RC):
        fig, (ax_t, ax_b) = _subplots(fig, 2, 1, figsize=(8.0, 6.6), sharex=True)
        marked = False
        for i, label in enumerate(labels):
            st = _style(i, label, colors)
            for ax, attr in ((ax_t, top_attr), (ax_b, bottom_attr)):
                t, v, bad = series(label, attr)
                ok = np.isfinite(v) & (v > 0 if ax is ax_t else np.isfinite(v))
                if not np.any(ok):
                    continue
                ax.plot(
                    t[ok], v[ok], marker="o", markersize=3.5, lw=1.2,
                    label=label if ax is ax_t else None, **st,
                )  # fmt: skip
                sel = ok & bad
                if np.any(sel):
                    ax.plot(
                        t[sel], v[sel], linestyle="none", marker="x", markersize=9,
                        markeredgewidth=2.0, color="red",
                        label=None if marked else "unstable loop",
                    )  # fmt: skip
                    marked = True
        ax_t.set_xscale("log")
        ax_t.set_yscale("log")
        # ticks at the swept periods (at most ~8 labelled), not only at the decades
        periods = sorted({r.sampling_time for r in rows})
        if periods:
            step = max(1, math.ceil(len(periods) / 8))
            ax_b.set_xticks(periods[::step])
            ax_b.xaxis.set_major_formatter(mticker.FuncFormatter(lambda x, _: f"{x:g}"))
            ax_b.xaxis.set_minor_locator(mticker.FixedLocator(periods))
            ax_b.xaxis.set_minor_formatter(mticker.NullFormatter())
        if top_attr == "ise":
            ax_t.set_ylabel("step-response ISE (–)")
        else:
            ax_t.set_ylabel("max interpolation error e* (–)")
        if exact:
            ax_b.axhline(1.0, color="0.3", linestyle="--", lw=1.0, label="stability limit ρ = 1")
            ax_b.set_ylabel("closed-loop spectral radius ρ (–)")
        else:
            ax_b.set_ylabel("loop modulus margin min|1+L| (–)")
        ax_b.set_xlabel("sampling period T (s)")
        handles, labs = [], []
        for ax in (ax_t, ax_b):
            h, lab = ax.get_legend_handles_labels()
            handles += h
            labs += lab
        if handles:
            if len(labs) > 6:
                ax_t.legend(
                    handles, labs, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0
                )
            else:
                ax_t.legend(handles, labs, loc="best", framealpha=0.9)
        if not any_finite(top_attr):
            ax_t.text(0.5, 0.5, "no data", transform=ax_t.transAxes, ha="center")
        order = result.options.get("order")
        what = "exact loop from the plant model" if exact else "data-based loop check"
        ax_t.set_title(
            title or f"Sampling-period sweep{f', order {order}' if order else ''} ({what})"
        )
        fig.tight_layout()
    return fig
