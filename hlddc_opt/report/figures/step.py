"""Step responses of the sampled-data loops: continuous output, error and held control.

A SISO loop per design in three rows (beyond :data:`~hlddc_opt.report.figures.PER_PANEL`
designs, one column per group); a square p × p loop channel by channel.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib as mpl
import matplotlib.figure
import numpy as np

from ...analysis.sampled import Evaluation
from .._style import REFERENCE_COLOR, _finite_limits, _marks, _style
from ._base import _RC, _columns, _finish, _grid_finish, _handle, _subplots

__all__ = ["plot_step_responses"]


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
