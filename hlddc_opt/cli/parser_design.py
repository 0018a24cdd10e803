"""The options of ``hlddc design`` beyond the data: the period, the route, the bounds.

:func:`hlddc_opt.cli.build_parser` adds them in this order after the data arguments
(the grid between the route and the ``--reference auto`` group), so ``hlddc design
--help`` lists them as they are read. What each option does to the design is
:func:`hlddc_opt.cli.design_command.cmd_design`'s.
"""

from __future__ import annotations

import argparse

from .. import defaults
from ..studies.catalogue import design_methods
from .argtypes import _aliasing, _modulus_margin, _positive_float, _positive_number

__all__ = ["GRID_HELP", "add_bound_options", "add_reference_auto_options", "add_route_options"]

#: ``--grid-points`` of ``design``: the target grid.
GRID_HELP = (
    f"target grid: N data frequencies log-spread below {defaults.TARGET_BAND:g} π/T "
    f"(default: the data below it, at most {defaults.MAX_GRID} of them; one --data only)"
)


def add_route_options(p: argparse.ArgumentParser) -> None:
    """``--sampling-time`` and the design's route: method, target, integrator, denoising,
    aliasing terms and the reference's sampling.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The ``design`` subcommand's parser.
    """
    p.add_argument(
        "--sampling-time",
        "-T",
        required=True,
        type=_positive_float,
        metavar="T",
        help="sampling period (s, > 0)",
    )
    p.add_argument(
        "--method",
        choices=design_methods(),
        default=None,
        help="loewner: the note's Algorithm 1; convex (default) or nonlinear: refined at "
        "fixed order under stability constraints (the API's defaults: see --target)",
    )
    p.add_argument(
        "--target",
        choices=("exact", "note"),
        default="exact",
        help="exact (default): the discrete plant from the data beyond Nyquist and the "
        "ZOH-sampled reference, refined on the loop's tracking error when the data reach "
        "3x Nyquist; note: the note's Algorithm 1 (P(jω)R(jω), M(jω), method loewner)",
    )
    p.add_argument(
        "--integrator",
        choices=("auto", "on", "off"),
        default=None,
        help="integral action of the refined controller (convex/nonlinear only)",
    )
    p.add_argument(
        "--denoise",
        choices=("auto", "on", "off"),
        default=None,
        help="replace the plant data by a rational fit when they are noisy: auto "
        "(default) when the fit's residual is white noise, on: always, off: never",
    )
    p.add_argument(
        "--aliasing",
        type=_aliasing,
        default=None,
        metavar="K|auto",
        help="alias terms of the discrete plant: 0 is the note's formula P(jω)R(jω); "
        "'auto' uses the data beyond Nyquist (default: from --target)",
    )
    p.add_argument(
        "--reference-sampling",
        choices=("note", "zoh"),
        default=None,
        help="M(jω) as in the note or the ZOH-sampled reference (default: from --target)",
    )


def add_reference_auto_options(p: argparse.ArgumentParser) -> None:
    """The ``--reference auto`` group: the admissible reference's bandwidth and damping.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The ``design`` subcommand's parser.
    """
    auto = p.add_argument_group("--reference auto")
    auto.add_argument(
        "--bandwidth",
        type=_positive_number,
        default=None,
        metavar="W",
        help="the admissible reference's bandwidth (rad/s): the natural frequency of its "
        "poles (above the plant's unstable poles)",
    )
    auto.add_argument(
        "--damping",
        type=_positive_number,
        default=None,
        metavar="Z",
        help="the damping of its dominant pole pair, in (0, 1] (default 1)",
    )


def add_bound_options(p: argparse.ArgumentParser) -> None:
    """The hard bounds and margins of the refined designs: the weights, the modulus and
    delay margins, and how several plants are aggregated.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The ``design`` subcommand's parser.
    """
    bounds = p.add_argument_group(
        "hard bounds and margins (refined designs: --method convex or nonlinear), on every "
        "plant's loop up to Nyquist; met, or the design fails naming the bound"
    )
    for flag, what in (
        ("--sensitivity-weight", "W1: |W1 S| <= 1, S = 1/(1 + P_d K) (sensitivity)"),
        ("--control-weight", "W2: |W2 K S| <= 1 (control effort)"),
        ("--complementary-weight", "W3: |W3 T| <= 1, T = 1 - S (multiplicative uncertainty)"),
    ):
        bounds.add_argument(
            flag,
            default=None,
            metavar="W",
            help=f"{what}; a number (a constant weight) or a continuous model as for "
            "--reference, e.g. '[0.5, 0.05]/[1, 0.0005]' (need not be stable)",
        )
    bounds.add_argument(
        "--modulus-margin",
        type=_modulus_margin,
        default=None,
        metavar="auto|M",
        help="min |1 + L| >= M on every plant (a number is a hard bound; 0.5: the classical "
        "6 dB); auto (default): 0.5 where the stabilising start allows it",
    )
    bounds.add_argument(
        "--delay-margin",
        type=_positive_number,
        default=None,
        metavar="SECONDS",
        help="the loops stay stable with an extra input delay up to this many seconds",
    )
    bounds.add_argument(
        "--aggregate",
        choices=("worst", "mean"),
        default=None,
        help="several --data: minimise the worst plant's objective (default) or their mean",
    )
