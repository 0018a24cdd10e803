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

One module per family of figures, all re-exported here: :mod:`.step`
(:func:`plot_step_responses`), :mod:`.frequency` (:func:`plot_frequency_responses`),
:mod:`.fits` (:func:`plot_singular_values`, :func:`plot_interpolation_errors`),
:mod:`.sweep` (:func:`plot_sweep`), :mod:`.margins` (:func:`margins_figure`); ``_base``
holds what they share (the style, the panels, the legends, :func:`save_figure`).
"""

from .._style import MARGIN_CLIP as MARGIN_CLIP
from .._style import PER_PANEL, design_colors
from .._style import REFERENCE_COLOR as REFERENCE_COLOR
from .._style import RHO_CLIP as RHO_CLIP
from ._base import DPI, save_figure
from ._base import Figure as Figure
from .fits import plot_interpolation_errors, plot_singular_values
from .frequency import plot_frequency_responses
from .margins import margins_figure
from .step import plot_step_responses
from .sweep import plot_sweep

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
