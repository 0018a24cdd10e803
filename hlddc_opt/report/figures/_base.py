"""What every figure shares: the style, the panels, the legends and :func:`save_figure`.

Private to :mod:`hlddc_opt.report.figures`; the one place with ``_RC``, the style a
figure is drawn and saved with.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import matplotlib as mpl
import matplotlib.figure
import matplotlib.lines as mlines

from .._style import _groups, _legend

__all__ = ["DPI", "Figure", "save_figure"]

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


def _grid_finish(fig, axes, text: str, xlabel: str, handles: list) -> None:
    """Title, x labels, layout and one legend below a grid of panels."""
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    fig.suptitle(text, fontsize=10.5)
    fig.tight_layout()
    fig.legend(handles=_with_markers(handles), loc="upper center", bbox_to_anchor=(0.5, 0.0),
               ncol=2, frameon=False)  # fmt: skip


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
