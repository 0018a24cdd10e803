"""What the figures are drawn with, without importing matplotlib: colours, line
styles, markers, the grouping of many designs, axis limits, dB and phase, where
legends go and the Nyquist line (methods of the axes given) (private).

:mod:`hlddc_opt.report.figures`, the one module that imports matplotlib, draws
with these.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..interpolation import LoewnerFit

#: Most designs drawn in one panel; more are split into columns of at most this many.
PER_PANEL = 5

# blue, red, green, orange, purple, brown, pink, cyan, olive, grey
_PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd")
_PALETTE += ("#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
_LINESTYLES = ("-", "--", "-.", ":")
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "*", "h", "p")
#: Markers along a curve (staggered between the curves of a panel).
_MARKS_PER_CURVE = 10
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
    """Colour and line style of design `i` (line styles change every two designs)."""
    color = (colors or {}).get(label, _PALETTE[i % len(_PALETTE)])
    return {"color": color, "linestyle": _LINESTYLES[(i // 2) % len(_LINESTYLES)]}


def _marks(i: int, j: int, n_points: int, n_curves: int, size: float = 4.5) -> dict:
    """Hollow markers of design `i`, the `j`-th of `n_curves` curves of a panel: about
    :data:`_MARKS_PER_CURVE` per curve, shifted from curve to curve (overlaps show)."""
    step = max(1, n_points // _MARKS_PER_CURVE)
    every = ((j * step) // max(n_curves, 1), step)
    return {"marker": _MARKERS[i % len(_MARKERS)], "markevery": every, "markersize": size,
            "markerfacecolor": "none"}  # fmt: skip


def _groups(n: int, per_panel: int = PER_PANEL) -> list[range]:
    """`n` designs in consecutive groups of at most `per_panel`, balanced."""
    size = math.ceil(n / max(1, math.ceil(n / per_panel))) if n else 1
    return [range(k, min(k + size, n)) for k in range(0, n, size)]


def _finite_limits(arrays: Sequence[NDArray], pad: float = 0.08) -> tuple[float, float] | None:
    vals = [np.asarray(a, dtype=float) for a in arrays if np.size(a)]
    vals = [v[np.isfinite(v)] for v in vals if np.any(np.isfinite(v))]
    if not vals:
        return None
    lo, hi = min(float(v.min()) for v in vals), max(float(v.max()) for v in vals)
    span = hi - lo if hi > lo else max(abs(hi), 1.0)
    return lo - pad * span, hi + pad * span


def _db(h: NDArray) -> NDArray:
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(np.abs(h))


def _phase_deg(h: NDArray) -> NDArray:
    ph = np.rad2deg(np.unwrap(np.angle(h)))
    if ph.size:
        ph = ph - 360.0 * np.round(ph[0] / 360.0)
    return ph


def _frequency_band(T: float, ideal, targets, omega_max) -> tuple[float, float]:
    nyq = np.pi / T
    lows = [d.omega[0] for d in [ideal, *(t for _, t in targets)] if d is not None]
    w_lo = min(lows) if lows else 1e-2 * nyq
    w_hi = 3.0 * nyq if ideal is None else min(3.0 * nyq, float(ideal.omega[-1]))
    w_hi = w_hi if omega_max is None else float(omega_max)
    return w_lo, max(w_hi, 1.05 * nyq)


def _same_fits(fits: Sequence[tuple[str, LoewnerFit, int | None]]) -> list[tuple[list, Any]]:
    """Designs whose fits have the same singular values (rtol 1e-9), as one curve."""
    curves: list[tuple[list[str], LoewnerFit]] = []
    for label, fit, _ in fits:
        sv = np.asarray(fit.singular_values, dtype=float)
        for labels, other in curves:
            osv = np.asarray(other.singular_values, dtype=float)
            if osv.shape == sv.shape and np.allclose(osv, sv, rtol=1e-9, atol=0):
                labels.append(label)
                break
        else:
            curves.append(([label], fit))
    return curves


#: Largest spectral radius drawn to scale in a sweep; larger ones sit on the top edge.
RHO_CLIP = 2.0
#: Modulus margins above this many times their median sit on the top edge (log axis).
MARGIN_CLIP = 100.0


def _sweep_series(rows: Sequence, label: str, attr: str) -> tuple[NDArray, NDArray, NDArray]:
    """Periods, values and unstable flags of one method's successful rows."""
    rs = [r for r in rows if r.label == label and r.ok]
    t = np.array([r.sampling_time for r in rs], dtype=float)
    v = np.array([np.nan if getattr(r, attr) is None else getattr(r, attr) for r in rs], float)
    key = "stable" if attr in ("spectral_radius", "ise") else "loop_check_stable"
    bad = np.array([getattr(r, key) is False for r in rs], dtype=bool)
    return t, v, bad


def _nyquist_line(ax: Any, sampling_time: float, *, label: bool) -> None:
    text = f"Nyquist π/T = {np.pi / sampling_time:.4g} rad/s" if label else None
    ax.axvline(np.pi / sampling_time, color="0.35", linestyle="--", linewidth=1.0, label=text)


def _legend(ax, n_entries: int, *, loc="best", handles: list | None = None, below=False) -> None:
    """Legend inside the axes when short, outside on the right when long, or below
    the axes (`below`, for the columns of a split figure)."""
    kw = {} if handles is None else {"handles": handles}
    if below:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=2, frameon=False, **kw)
    elif n_entries > 6:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)
    else:
        ax.legend(loc=loc, framealpha=0.9, **kw)
