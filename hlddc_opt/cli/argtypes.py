"""The argparse types of ``hlddc``: each parses and checks one option's text.

A bad value is an :class:`argparse.ArgumentTypeError` saying what was expected, which
the parser prints as one line (exit code 2). Imported by :mod:`hlddc_opt.cli` when the
parser is built: numpy only where a value needs it, so ``hlddc --help`` stays fast.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from ..studies.catalogue import SWEEP
from .output import EXPORT_KINDS


def _float_type(
    expected: str, must: str, valid: Callable[[float], bool], *, auto: bool = False
) -> Callable[[str], float | str]:
    """argparse type: a finite number for which `valid` holds (or ``"auto"`` with `auto`);
    the errors say what was `expected` and what the value `must` be."""

    def parse(text: str) -> float | str:
        if auto and text.strip().lower() == "auto":
            return "auto"
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
        if not (math.isfinite(v) and valid(v)):
            raise argparse.ArgumentTypeError(f"must be {must}, got {text!r}")
        return v

    return parse


def _positive(v: float) -> bool:
    return v > 0


_positive_float = _float_type("a number of seconds", "a positive number of seconds", _positive)
_positive_number = _float_type("a positive number", "a positive number", _positive)
_std_level = _float_type(
    "a relative standard deviation (a number, e.g. 0.02)", "a positive number", _positive
)
_modulus_margin = _float_type(
    "'auto' or a margin min|1 + L| in [0, 1)", "'auto' or in [0, 1)",
    lambda v: 0 <= v < 1, auto=True,
)  # fmt: skip
_feedthrough = _float_type(
    "'auto' or the plant's feedthrough P(j∞) (a number)", "finite", lambda v: True, auto=True
)


def _int_at_least(minimum: int) -> Callable[[str], int]:
    """argparse type: an integer >= `minimum`."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected an integer >= {minimum}, got {text!r}"
            ) from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {v}")
        return v

    return parse


_order = _int_at_least(1)
_grid_points = _int_at_least(2)
_nonnegative_int = _int_at_least(0)


def _aliasing(text: str) -> int | str:
    if text.strip().lower() == "auto":
        return "auto"
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number of alias terms (integer >= 0) or 'auto', got {text!r}"
        ) from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0 or 'auto', got {v}")
    return v


def _periods(text: str) -> list[float]:
    parts = [p for p in (x.strip() for x in text.split(",")) if p]
    if not parts:
        raise argparse.ArgumentTypeError("expected periods T1,T2,... in seconds")
    return [_positive_float(p) for p in parts]


def _period_range(text: str) -> list[float]:
    parts = text.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(
            f"expected a:b:n (n log-spaced periods from a to b seconds), got {text!r}"
        )
    a, b = _positive_float(parts[0]), _positive_float(parts[1])
    try:
        n = int(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"the number of periods n in a:b:n must be an integer, got {parts[2]!r}"
        ) from None
    if n < 2 or n > 1000:
        raise argparse.ArgumentTypeError(f"n in a:b:n must be between 2 and 1000, got {n}")
    if not a < b:
        raise argparse.ArgumentTypeError(f"a < b is needed in a:b:n, got {text!r}")
    import numpy as np  # numpy's logspace (the periods of the sweep, to the last bit)

    return [float(t) for t in np.logspace(np.log10(a), np.log10(b), n)]


def _exports(text: str) -> list[str]:
    kinds = [p for p in (x.strip().lower() for x in text.split(",")) if p]
    bad = [k for k in kinds if k not in EXPORT_KINDS]
    if bad or not kinds:
        raise argparse.ArgumentTypeError(
            f"expected a comma-separated subset of {','.join(EXPORT_KINDS)}, got {text!r}"
            + (f" (unknown: {', '.join(bad)})" if bad else "")
        )
    return list(dict.fromkeys(kinds))


def _methods(text: str) -> list[str]:
    known = list(SWEEP)
    labels = [p for p in (x.strip() for x in text.split(",")) if p]
    if not labels:
        raise argparse.ArgumentTypeError(f"expected labels among {', '.join(known)}")
    bad = [x for x in labels if x not in known]
    if bad:
        raise argparse.ArgumentTypeError(
            f"unknown method label(s) {', '.join(bad)}; known: {', '.join(known)}"
        )
    return labels


def _columns(text: str) -> list[str]:
    names = [p for p in (x.strip() for x in text.split(",")) if p]
    if not names:
        raise argparse.ArgumentTypeError("expected column names, comma-separated")
    return names
