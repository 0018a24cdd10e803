"""The Loewner fits' diagnostics: normalised singular values of the pencil and the
relative interpolation errors on the targets.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib as mpl
import matplotlib.axes
import matplotlib.figure
import numpy as np
from numpy.typing import NDArray

from ...interpolation import LoewnerFit
from .._style import _MARKERS, _legend, _marks, _nyquist_line, _same_fits, _style
from ._base import _RC, _columns, _finish, _subplots, _with_markers

__all__ = ["plot_interpolation_errors", "plot_singular_values"]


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
