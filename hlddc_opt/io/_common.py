"""What every reader of :mod:`hlddc_opt.io` shares: units, the file's first bytes, the result.

The unit words of headers and comments (:func:`_unit_word`), the ``units`` argument
checked (:func:`_check_units`), the text of a file and its first bytes (the format
is told by them), and :func:`_build`, the :class:`~hlddc_opt.FrequencyData` of a file
with an error that names the file and the line. Private.
"""

from __future__ import annotations

import os
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..data import FrequencyData
from ..exceptions import DataFileError

Units = Literal["rad/s", "hz"]


# ===================================================================== units
def _check_units(units: str | None, name: str = "units") -> str | None:
    if units is None:
        return None
    if not isinstance(units, str):
        raise TypeError(f"`{name}` must be 'rad/s' or 'hz', got {units!r}.")
    u = _unit_word(units)
    if u is None or u not in ("rad/s", "hz"):
        raise ValueError(f"`{name}` must be 'rad/s' or 'hz', got {units!r}.")
    return u


def _words(groups: tuple[tuple[str, str], ...]) -> dict[str, str]:
    """``{word: key}`` from ``(key, "word word ...")`` pairs."""
    return {word: key for key, words in groups for word in words.split()}


_UNIT_WORDS = _words((
    ("rad/s", "rad/s rad/sec rad.s^-1 rad_s rads rad/second"),
    ("hz", "hz hertz 1/s"),
    ("deg", "deg degree degrees °"),
    ("rad", "rad radian radians"),
    ("db", "db"),
))  # fmt: skip


def _unit_word(text: str) -> str | None:
    """Normalise a unit annotation: 'rad/s', 'hz', 'deg', 'rad', 'db' or None."""
    return _UNIT_WORDS.get(text.strip().lower().replace(" ", ""))


def _read_text(path: str) -> str:
    try:
        with open(path, encoding="utf-8-sig") as fh:
            return fh.read()
    except UnicodeDecodeError:
        raise DataFileError(f"{path}: not a text (UTF-8) CSV file nor an NPZ archive.") from None
    except OSError as exc:
        raise DataFileError(f"{path}: cannot read the file ({exc.strerror or exc}).") from None


def _where(values: NDArray, lines: NDArray | None, column: str) -> str:
    """Locate the first bad frequency (non-positive, duplicate, decreasing)."""
    if lines is None:
        return ""
    bad = np.flatnonzero(values <= 0)
    if bad.size:
        return f" (line {lines[bad[0]]}, column {column!r})"
    d = np.diff(values)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        i = bad[0] + 1
        return f" (line {lines[i]}: {float(values[i]):.8g} after {float(values[i - 1]):.8g})"
    return ""


def _build(
    path: str,
    omega: NDArray,
    response: NDArray,
    lines: NDArray | None,
    raw: NDArray,
    column: str,
    *,
    std: NDArray | None = None,
) -> FrequencyData:
    try:
        return FrequencyData(omega, response, std=std)
    except (TypeError, ValueError) as exc:
        msg = " ".join(str(exc).split())
        where = _where(raw, lines, column)
        raise DataFileError(f"{path}: {msg.rstrip('.') if where else msg}{where}") from None


def _continuous(data: FrequencyData, name: str = "data") -> NDArray[np.complex128]:
    if not isinstance(data, FrequencyData):
        raise TypeError(f"`{name}` must be a FrequencyData, got {type(data).__name__}.")
    if data.isdiscrete:
        raise ValueError(f"`{name}` must be continuous frequency data.")
    return data.response


def _magic(path: str) -> bytes:
    """The first four bytes of the file (they tell its format), or a
    :class:`DataFileError` for a directory, a missing or an unreadable file."""
    if os.path.isdir(path):
        raise DataFileError(f"{path}: is a directory, not a data file.")
    if not os.path.exists(path):
        raise DataFileError(f"{path}: no such file.")
    try:
        with open(path, "rb") as fh:
            return fh.read(4)
    except OSError as exc:
        raise DataFileError(f"{path}: cannot read the file ({exc.strerror or exc}).") from None
