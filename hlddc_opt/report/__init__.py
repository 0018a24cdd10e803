"""Renderers of what the analysis measured: tables, figures and report files.

* :mod:`.tables`: the comparison table as text (:func:`comparison_table`, what the
  command line prints) and as Markdown;
* :mod:`.figures`: matplotlib figures (each function returns a ``Figure``;
  :func:`save_figure` writes it);
* :mod:`.write`: ``report.json``, ``report.md`` and the PNG figures
  (:func:`write_report`; one :class:`PlantSection` per plant for one controller and
  several plants: the comparison and the design's margins on each), ``sweep.json`` and
  ``sweep.png`` (:func:`write_sweep`); the document of ``report.json`` is built in
  :mod:`.document`, ``report.md`` in :mod:`.markdown`;
* ``_style`` (private): colours, markers, limits, dB and phase, without matplotlib.

Square p × p (MIMO) designs get the same files: step responses channel by channel,
the controllers' entries, the ISE per reference channel and the interaction.

Nothing here measures anything: the numbers come from
:func:`hlddc_opt.analysis.assess` and the results' ``to_dict()``.
"""

from .figures import (
    design_colors,
    margins_figure,
    plot_frequency_responses,
    plot_interpolation_errors,
    plot_singular_values,
    plot_step_responses,
    plot_sweep,
    save_figure,
)
from .tables import comparison_table, markdown_table, sweep_loop_table
from .write import (
    PlantSection,
    ReportFiles,
    data_summary,
    model_summary,
    write_report,
    write_sweep,
)

__all__ = [
    "PlantSection",
    "ReportFiles",
    "comparison_table",
    "data_summary",
    "design_colors",
    "margins_figure",
    "markdown_table",
    "model_summary",
    "plot_frequency_responses",
    "plot_interpolation_errors",
    "plot_singular_values",
    "plot_step_responses",
    "plot_sweep",
    "save_figure",
    "sweep_loop_table",
    "write_report",
    "write_sweep",
]
