"""CSV frequency data: reading (columns, units, separators, decimal commas, long form) and writing.

The format is described in :mod:`hlddc_opt.io`, which re-exports
:func:`write_frequency_data_csv`. A file is scanned into fields with its line numbers
(:func:`_scan`: one separator per file, sniffed from the header), the columns are
given their roles from the header, a units comment and the ``units`` argument
(:func:`_resolve_columns`), the values are read (:func:`_to_values`, decimal commas
recognised) and MIMO rows in long form gathered into ``(p, m, N)``
(:func:`_long_form`).
"""

from __future__ import annotations

import csv
import math
import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..data import FrequencyData
from ..exceptions import DataFileError
from ._common import Units, _build, _check_units, _continuous, _read_text, _unit_word, _words

__all__ = ["write_frequency_data_csv"]


# ================================================================ CSV reading
_FREQ_OMEGA = {"omega", "w", "omega_rad_s", "omega_rads", "w_rad_s"}


_FREQ_HZ = {"freq_hz", "f_hz", "frequency_hz", "hz"}


_FREQ_GENERIC = {"freq", "frequency", "f"}


_MAG = {"mag", "magnitude", "abs", "gain"}


_PHASE = {"phase", "arg"}


#: Column name -> role, for the columns whose name says all.
_ROLES = _words((
    ("re", "re real"),
    ("im", "im imag"),
    ("mag_db", "mag_db magnitude_db gain_db db"),
    ("phase_deg", "phase_deg phase_degrees arg_deg"),
    ("phase_rad", "phase_rad arg_rad"),
    ("output", "output"),
    ("input", "input"),
    ("std", "std std_rel"),
))  # fmt: skip


_ANNOT = re.compile(r"^(?P<name>[^\[\(]*?)\s*[\[\(](?P<unit>[^\]\)]*)[\]\)]\s*$")


_UNITS_COMMENT = re.compile(r"^#\s*(?:frequency\s+)?units?\s*[:=]\s*(?P<unit>\S+)\s*$", re.I)


def _classify(raw: str, path: str, lineno: int) -> tuple[str | None, str | None]:
    """Column role ('omega', 'hz', 'freq', 're', 'im', 'mag', 'mag_db', 'phase_deg',
    'phase_rad', 'output', 'input' or None for an ignored column) and the unit read in
    the header."""
    text = raw.strip().strip("\"'").strip()
    unit = None
    m = _ANNOT.match(text)
    if m:
        text = m.group("name").strip()
        unit = _unit_word(m.group("unit"))
        if unit is None:
            raise DataFileError(
                f"{path}: line {lineno}: unknown unit {m.group('unit')!r} in column "
                f"{raw.strip()!r} (use rad/s, Hz, deg, rad or dB)."
            )
    name = text.lower().replace(" ", "_").replace("-", "_")
    if name in _FREQ_OMEGA:
        if unit == "hz":
            raise DataFileError(
                f"{path}: line {lineno}: column {raw.strip()!r} says Hz but `omega` is in "
                "rad/s; name it `freq_hz` or `freq [Hz]`."
            )
        return "omega", "rad/s"
    if name in _FREQ_HZ:
        if unit == "rad/s":
            raise DataFileError(
                f"{path}: line {lineno}: column {raw.strip()!r} mixes Hz and rad/s."
            )
        return "hz", "hz"
    if name in _FREQ_GENERIC:
        if unit not in (None, "rad/s", "hz"):
            raise DataFileError(
                f"{path}: line {lineno}: column {raw.strip()!r}: a frequency is in rad/s or Hz."
            )
        return "freq", unit
    if name in _MAG:
        return ("mag_db" if unit == "db" else "mag"), None
    if name in _ROLES:
        return _ROLES[name], None
    if name in _PHASE:
        if unit == "deg":
            return "phase_deg", None
        if unit == "rad":
            return "phase_rad", None
        raise DataFileError(
            f"{path}: line {lineno}: column {raw.strip()!r} does not say its unit; "
            "name it `phase_deg` or `phase_rad` (or `phase [deg]`)."
        )
    return None, None


class _Table(NamedTuple):
    """A CSV file split into fields: the header, the data rows, the units comment."""

    header: list[str]
    header_line: int
    rows: list[tuple[int, list[str]]]  # (line number, fields)
    comment_units: str | None  # from a ``# units: ...`` line before the header
    delimiter: str = ","  # the file's one separator (a blank for blanks and tabs)


def _comment_units(match: re.Match, seen: str | None, path: str, lineno: int) -> str:
    u = _unit_word(match.group("unit"))
    if u not in ("rad/s", "hz"):
        raise DataFileError(
            f"{path}: line {lineno}: units {match.group('unit')!r} are not rad/s or Hz."
        )
    if seen is not None and u != seen:
        raise DataFileError(f"{path}: line {lineno}: units stated twice, differently.")
    return u


def _dialect(header: str) -> tuple[type[csv.Dialect], bool]:
    """The file's one dialect, sniffed from its header, and whether blanks separate.

    With blanks or tabs as separator, any run of them separates (as ``str.split``),
    so that aligned columns read.
    """
    try:
        dialect = csv.Sniffer().sniff(header, delimiters=",;\t ")
    except csv.Error:  # one column: no separator to see
        return csv.excel, False
    return dialect, dialect.delimiter in " \t"


def _fields(
    line: str, dialect: type[csv.Dialect], blanks: bool, path: str, lineno: int
) -> list[str]:
    """One line's fields, stripped; a line is one row (a quote must close on its line)."""
    if blanks:
        line = line.replace("\t", " ")
    params = {"delimiter": " "} if blanks else {}
    try:
        (fields,) = csv.reader([line], dialect, skipinitialspace=True, strict=True, **params)
    except csv.Error as exc:
        raise DataFileError(
            f"{path}: line {lineno}: cannot split it into fields ({exc})."
        ) from None
    return [x.strip() for x in fields]


def _scan(path: str, text: str) -> _Table:
    """Split the text into header and rows, keeping line numbers; read the units comment."""
    comment_units: str | None = None
    content: list[tuple[int, str]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = _UNITS_COMMENT.match(s)
            if m and not content:
                comment_units = _comment_units(m, comment_units, path, lineno)
            continue
        content.append((lineno, s))
    if not content:
        raise DataFileError(f"{path}: empty file (no header row, no data).")
    dialect, blanks = _dialect(content[0][1])
    rows = [(n, _fields(s, dialect, blanks, path, n)) for n, s in content]
    (header_line, header), *data = rows
    delimiter = " " if blanks else dialect.delimiter
    return _Table(header, header_line, data, comment_units, delimiter)


class _Columns(NamedTuple):
    """Where the frequency and the two response values are, and what they mean."""

    roles: tuple[str, str, str]  # ('omega'|'hz'|'freq', 're'|'mag'|'mag_db', 'im'|'phase_*')
    index: tuple[int, ...]  # their positions in a row, then output, input (MIMO), then std
    names: tuple[str, ...]  # their header text, for messages
    freq_units: str  # 'rad/s' or 'hz'
    mimo: bool = False  # output and input columns (long form)
    std: bool = False  # a std column (the last of `index`)


def _header_roles(path: str, table: _Table) -> tuple[dict[str, int], str | None]:
    """Column role -> position, and the frequency units the header states."""
    roles: dict[str, int] = {}
    header_units: str | None = None
    for j, col in enumerate(table.header):
        role, unit = _classify(col, path, table.header_line)
        if role is None:
            continue
        if role in roles:
            raise DataFileError(
                f"{path}: line {table.header_line}: column {role!r} appears twice in the header."
            )
        roles[role] = j
        if role in ("omega", "hz", "freq") and unit is not None:
            header_units = unit
    return roles, header_units


def _frequency_units(
    path: str, header_units: str | None, table: _Table, units: str | None, column: str
) -> str:
    comment_units = table.comment_units
    if comment_units is not None and header_units is not None and comment_units != header_units:
        raise DataFileError(
            f"{path}: units do not add up: the header says {header_units} but a comment "
            f"says {comment_units}."
        )
    file_units = header_units or comment_units
    if units is not None and file_units is not None and units != file_units:
        raise DataFileError(
            f"{path}: units do not add up: the file's frequencies are in {file_units} but "
            f"units={units!r} was given."
        )
    freq_units = file_units or units
    if freq_units is None:
        raise DataFileError(
            f"{path}: the units of column {column!r} are not stated; name it `omega` or "
            "`freq_hz`, write `freq [Hz]`, or give units ('hz' or 'rad/s')."
        )
    return freq_units


def _response_roles(path: str, roles: dict[str, int]) -> list[str]:
    """The two columns of the response: ``re, im`` or a magnitude and a phase."""
    cart = "re" in roles or "im" in roles
    polar = any(r in roles for r in ("mag", "mag_db", "phase_deg", "phase_rad"))
    if cart and polar:
        raise DataFileError(
            f"{path}: both re/im and magnitude/phase columns; keep one form of the response."
        )
    need = ["re", "im"]
    if polar:
        mags = [r for r in ("mag", "mag_db") if r in roles]
        phs = [r for r in ("phase_deg", "phase_rad") if r in roles]
        if len(mags) > 1 or len(phs) > 1:
            raise DataFileError(
                f"{path}: several magnitude or phase columns ({', '.join(mags + phs)}); keep one."
            )
        need = [mags[0] if mags else "mag", phs[0] if phs else "phase_deg"]
    missing = [r for r in need if r not in roles]
    if missing:
        raise DataFileError(
            f"{path}: missing column(s) {', '.join(missing)}; the response needs `re,im` or "
            "`mag,phase_deg` (or `mag_db`, `phase_rad`)."
        )
    return need


def _resolve_columns(path: str, table: _Table, units: str | None) -> _Columns:
    """Find the frequency and response columns and the frequency units, or say why not."""
    header = table.header
    roles, header_units = _header_roles(path, table)
    freq_cols = [r for r in ("omega", "hz", "freq") if r in roles]
    if not freq_cols:
        raise DataFileError(
            f"{path}: missing frequency column; the header {','.join(header)!r} needs "
            "`omega` (rad/s) or `freq_hz` (Hz)."
        )
    if len(freq_cols) > 1:
        names = ", ".join(header[roles[r]].strip() for r in freq_cols)
        raise DataFileError(
            f"{path}: units do not add up: several frequency columns ({names}); keep one."
        )
    fcol = freq_cols[0]
    freq_units = _frequency_units(path, header_units, table, units, header[roles[fcol]].strip())
    cols = (fcol, *_response_roles(path, roles))
    pair = [r for r in ("output", "input") if r in roles]
    if len(pair) == 1:
        raise DataFileError(
            f"{path}: column `{pair[0]}` alone; MIMO data in long form need both `output` "
            "and `input` (omega,output,input,re,im)."
        )
    extra = ["std"] if "std" in roles else []
    index = tuple(roles[r] for r in (*cols, *pair, *extra))
    names = tuple(header[j].strip() for j in index)
    return _Columns(cols, index, names, freq_units, bool(pair), bool(extra))


_DECIMAL_COMMA = re.compile(r"^[+-]?\d*,\d+(?:[eE][+-]?\d+)?$")  # 0,5 or -1,25e-3


_INTEGER_PART = re.compile(r"^[+-]?\d+(?:[eE][+-]?\d+)?$")  # what a comma splits 0,5 into


_DECIMAL_COMMA_FIX = (
    "decimal commas are not supported: write the numbers with a decimal point (0.5, not "
    "0,5), e.g. by exporting with '.' as the decimal separator"
)


def _split_decimal_commas(table: _Table, fields: list[str], ncol: int) -> bool:
    """Whether a comma-separated row with too many fields is decimal numbers split at
    their commas (``0,5,1,2,-0,3`` for three columns)."""
    return (
        table.delimiter == ","
        and ncol < len(fields) <= 2 * ncol
        and all(_INTEGER_PART.match(x) for x in fields)
    )


def _to_values(path: str, table: _Table, cols: _Columns) -> tuple[NDArray, NDArray]:
    """The line numbers (N,) and the numbers (N, 3) of the frequency and response columns."""
    if not table.rows:
        raise DataFileError(f"{path}: no data rows after the header (line {table.header_line}).")
    ncol = len(table.header)
    values = np.empty((len(table.rows), len(cols.index)))
    for i, (lineno, fields) in enumerate(table.rows):
        if len(fields) != ncol and _split_decimal_commas(table, fields, ncol):
            raise DataFileError(
                f"{path}: line {lineno}: the numbers seem written with decimal commas "
                f"({len(fields)} integers for {ncol} columns); {_DECIMAL_COMMA_FIX}."
            )
        if len(fields) != ncol:
            raise DataFileError(
                f"{path}: line {lineno} has {len(fields)} values but the header has "
                f"{ncol} columns."
            )
        for k, (j, column) in enumerate(zip(cols.index, cols.names, strict=True)):
            raw = fields[j]
            try:
                v = float(raw)
            except ValueError:
                hint = f"; {_DECIMAL_COMMA_FIX}" if _DECIMAL_COMMA.match(raw) else ""
                raise DataFileError(
                    f"{path}: line {lineno}: non-numeric value {raw!r} in column {column!r}{hint}."
                ) from None
            if not math.isfinite(v):
                raise DataFileError(
                    f"{path}: line {lineno}: non-finite value {raw!r} in column {column!r}."
                )
            values[i, k] = v
    return np.array([ln for ln, _ in table.rows]), values


def _response(path: str, cols: _Columns, values: NDArray, lines: NDArray) -> NDArray:
    """The complex response from its two columns (re/im, or magnitude/phase)."""
    _, first, second = cols.roles
    a, b = values[:, 1], values[:, 2]
    if first == "re":
        return a + 1j * b
    if first == "mag" and np.any(a < 0):
        i = int(np.flatnonzero(a < 0)[0])
        raise DataFileError(f"{path}: line {lines[i]}: negative magnitude {a[i]!r}.")
    mag = 10.0 ** (a / 20.0) if first == "mag_db" else a
    ph = np.deg2rad(b) if second == "phase_deg" else b
    return mag * np.exp(1j * ph)


def _read_csv(path: str, units: str | None) -> FrequencyData:
    table = _scan(path, _read_text(path))
    cols = _resolve_columns(path, table, units)
    lines, values = _to_values(path, table, cols)
    f, h = values[:, 0], _response(path, cols, values, lines)
    std = values[:, -1] if cols.std else None
    if cols.mimo:
        f_rows = f
        f, h, first = _long_form(path, f, h, values[:, 3:5], lines, cols.names)
        if std is not None:
            std = _long_form_std(path, f_rows, f, std, lines, cols.names[-1])
        lines = first
    omega = 2 * np.pi * f if cols.freq_units == "hz" else f
    return _build(path, omega, h, lines, f, cols.names[0], std=std)


def _long_form_std(
    path: str, f_rows: NDArray, freqs: NDArray, std: NDArray, lines: NDArray, column: str
) -> NDArray:
    """The std of each frequency of long-form rows: one value per frequency, on every row."""
    k = np.searchsorted(freqs, f_rows)
    out = np.full(freqs.size, np.nan)
    for r, (i, v) in enumerate(zip(k, std, strict=True)):
        if np.isnan(out[i]):
            out[i] = v
        elif out[i] != v:
            raise DataFileError(
                f"{path}: line {lines[r]}: column {column!r} is {v!r} but another row of the "
                f"same frequency says {out[i]!r}: the std is one value per frequency (relative "
                "to the Frobenius norm of the response matrix)."
            )
    return out


def _long_form(
    path: str, f: NDArray, h: NDArray, pairs: NDArray, lines: NDArray, names: tuple[str, ...]
) -> tuple[NDArray, NDArray, NDArray]:
    """Long-form rows gathered into (p, m, N): the frequencies (N,), the response and the
    first line of each frequency, or an error naming the pair missing or repeated."""
    bad = np.flatnonzero(np.any(pairs != np.round(pairs), axis=1) | (np.min(pairs, 1) < 0))
    base = int(pairs.min()) if not bad.size else -1
    if bad.size or base > 1:
        i = int(bad[0]) if bad.size else int(np.argmin(np.min(pairs, axis=1)))
        raise DataFileError(
            f"{path}: line {lines[i]}: `{names[3]}`, `{names[4]}` must number the outputs and "
            f"inputs from 1 (or 0), got {pairs[i, 0]:g}, {pairs[i, 1]:g}."
        )
    ij = pairs.astype(int) - base
    p, m = (int(x) + 1 for x in ij.max(axis=0))
    freqs, k = np.unique(f, return_inverse=True)
    row = np.full((p, m, freqs.size), -1)
    for r, (i, j) in enumerate(ij):
        if row[i, j, k[r]] >= 0:
            raise DataFileError(
                f"{path}: line {lines[r]}: output {i + base}, input {j + base} at {names[0]} = "
                f"{float(freqs[k[r]])!r} repeats line {lines[row[i, j, k[r]]]}."
            )
        row[i, j, k[r]] = r
    first = np.full(freqs.size, lines.max())
    np.minimum.at(first, k, lines)
    missing = np.argwhere(np.moveaxis(row, -1, 0) < 0)  # frequency by frequency
    if missing.size:
        n, i, j = missing[0]
        raise DataFileError(
            f"{path}: incomplete (output, input) grid: output {i + base}, input {j + base} is "
            f"missing at {names[0]} = {float(freqs[n])!r} (line {first[n]}); {missing.shape[0]} "
            f"row(s) missing in all: each frequency needs all {p}x{m} pairs."
        )
    return freqs, h[row], first


def write_frequency_data_csv(
    path: str | os.PathLike,
    data: FrequencyData,
    *,
    form: Literal["re_im", "mag_phase"] = "re_im",
    units: Units = "rad/s",
    comment: str | Sequence[str] | None = None,
) -> None:
    """Write continuous frequency data as CSV, readable by :func:`read_frequency_data`.

    Parameters
    ----------
    path : str or path-like
        Output file.
    data : FrequencyData
        Continuous data. SISO: one row per frequency (``omega,re,im``); MIMO, in
        long form: one row per frequency, output and input, numbered from 1
        (``omega,output,input,re,im``), frequency by frequency. A ``std`` of the
        data is written as a last column ``std`` (for MIMO, on every row of its
        frequency).
    form : {"re_im", "mag_phase"}, optional
        Columns ``re,im`` (default) or ``mag,phase_deg`` (phase unwrapped).
    units : {"rad/s", "hz"}, optional
        Frequency column ``omega`` (default) or ``freq_hz``.
    comment : str or sequence of str, optional
        Lines written first, each as a ``#`` comment (what the data are, how to
        use them); a str may hold several lines.

    Notes
    -----
    Values are written with 17 significant digits, so the file reads back
    exactly (``re_im``) or to rounding (``mag_phase``).
    """
    h = _continuous(data)
    if form not in ("re_im", "mag_phase"):
        raise ValueError(f"`form` must be 're_im' or 'mag_phase', got {form!r}.")
    u = _check_units(units)
    notes = [] if comment is None else [comment] if isinstance(comment, str) else list(comment)
    if not all(isinstance(c, str) for c in notes):
        raise TypeError(f"`comment` must be a str or a sequence of str, got {comment!r}.")
    notes = [x for c in notes for x in c.splitlines()]
    f = data.omega / (2 * np.pi) if u == "hz" else data.omega
    fname = "freq_hz" if u == "hz" else "omega"
    if form == "re_im":
        cols, a, b = ("re", "im"), h.real, h.imag
    else:
        cols, a, b = ("mag", "phase_deg"), np.abs(h), np.rad2deg(np.unwrap(np.angle(h)))
    what = f"{data.nfreq} points, {fname} in {'Hz' if u == 'hz' else 'rad/s'}"
    std = [""] * data.nfreq if data.std is None else [f",{x:.17g}" for x in data.std]
    if data.std is not None:
        cols = (*cols, "std")
        what += "; std: relative standard deviation of the response"
    if data.issiso:
        head = [f"# frequency response, {what}", ",".join((fname, *cols))]
        rows = [
            f"{x:.17g},{y:.17g},{z:.17g}{e}"
            for x, y, z, e in zip(f, a[0, 0], b[0, 0], std, strict=True)
        ]
    else:
        p, m = data.shape
        head = [
            f"# frequency response, {p}x{m}, {what}; long form: one row per frequency, "
            "output and input, numbered from 1",
            ",".join((fname, "output", "input", *cols)),
        ]
        rows = [
            f"{f[n]:.17g},{i + 1},{j + 1},{a[i, j, n]:.17g},{b[i, j, n]:.17g}{std[n]}"
            for n in range(data.nfreq)
            for i in range(p)
            for j in range(m)
        ]
    lines = [*(f"# {x}".rstrip() for x in notes), *head, *rows]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")
