"""A sampling-period sweep: ISE and spectral radius (exact with a plant model), or the
loop's verdict and margins from the data, against the period.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import matplotlib as mpl
import matplotlib.axes
import matplotlib.figure
import matplotlib.ticker as mticker
import numpy as np

from ...studies.sweep import SweepResult
from .._style import _MARKERS, MARGIN_CLIP, RHO_CLIP, _style, _sweep_series, design_colors
from ._base import _RC, _subplots

__all__ = ["plot_sweep"]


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
