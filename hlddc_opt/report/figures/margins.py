"""The design's loop on each plant: the Nyquist curves with their modulus-margin circles,
and ``|S|``, ``|K S|``, ``|T|`` against the bounds ``1/|W|``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import control as ct
import matplotlib as mpl
import matplotlib.figure
import numpy as np
from numpy.typing import NDArray

from ...loop_margins import Margins
from .._style import (
    _LINESTYLES,
    REFERENCE_COLOR,
    _db,
    _finite_limits,
    _legend,
    _nyquist_line,
    _style,
)
from ._base import _RC, _subplots

__all__ = ["margins_figure"]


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
