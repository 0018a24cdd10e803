"""The options of ``hlddc estimate``: the records, their columns and the estimator.

:func:`hlddc_opt.cli.build_parser` adds them after the subcommand's description;
what they do is :func:`hlddc_opt.cli.commands.cmd_estimate`'s.
"""

from __future__ import annotations

import argparse

from .argtypes import _columns, _feedthrough, _int_at_least, _positive_float

__all__ = ["add_estimate_options"]


def add_estimate_options(p: argparse.ArgumentParser) -> None:
    """Add to `p` (``hlddc estimate``) the time-series files and their columns, the
    sampling period, the estimator (periodic or Welch, transient periods, segment
    length, feedthrough) and ``--out``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        Where they go.
    """
    p.add_argument(
        "--time-series",
        required=True,
        action="append",
        metavar="FILE",
        help="the record: CSV with a header (e.g. t,u,y) or MAT-file (one variable per "
        "signal); repeat for several experiments (MIMO: one per input)",
    )
    p.add_argument(
        "--sampling-time",
        type=_positive_float,
        default=None,
        metavar="Ts",
        help="the experiment's sampling period (s); default: from a time column t/time or "
        "a MAT variable Ts (must agree if both)",
    )
    p.add_argument(
        "--input-column",
        type=_columns,
        default=["u"],
        metavar="NAMES",
        help="the plant input column(s), comma-separated for several inputs (default u)",
    )
    p.add_argument(
        "--output-column",
        type=_columns,
        default=["y"],
        metavar="NAMES",
        help="the plant output column(s) (default y)",
    )
    p.add_argument(
        "--excitation-column",
        type=_columns,
        default=None,
        metavar="NAMES",
        help="closed loop: the signal(s) injected in the loop (reference or added input)",
    )
    p.add_argument(
        "--periods",
        type=_int_at_least(2),
        default=None,
        metavar="P",
        help="periodic excitation: the number of periods in each record (whole periods)",
    )
    p.add_argument(
        "--transient",
        type=_int_at_least(0),
        default=1,
        metavar="N",
        help="periods dropped at the start of each record (default 1)",
    )
    p.add_argument(
        "--nperseg",
        type=_int_at_least(16),
        default=None,
        metavar="N",
        help="Welch (no --periods): segment length (default: about an eighth of the record)",
    )
    p.add_argument(
        "--feedthrough",
        type=_feedthrough,
        default="auto",
        metavar="auto|P_INF",
        help="the plant's feedthrough P(j∞) for the hold correction: auto (default: "
        "estimated when the data do not decay at the top of the band) or a number",
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        help="the frequency data: CSV (omega,re,im,std) or NPZ (by the extension); an "
        "existing file is refused unless --force",
    )
