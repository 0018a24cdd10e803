"""Reading and writing frequency-response data files.

CSV (any extension but ``.npz``): comment lines start with ``#``, the first other
line is a header naming the columns, then one row per frequency. The columns are
separated by commas, semicolons, tabs or blanks: :class:`csv.Sniffer` chooses one
separator from the header, for the whole file, and fields may be quoted
(``"omega [rad/s]"``). The frequency column is one of

* ``omega`` (rad/s), also written ``w``, ``omega_rad_s``, ``omega [rad/s]``;
* ``freq_hz`` (Hz, then ``ω = 2π f``), also ``f_hz``, ``frequency_hz``, ``freq [Hz]``;
* ``freq``, ``frequency`` or ``f`` whose units are stated in brackets
  (``freq [Hz]``), by a comment line ``# units: hz`` or by the ``units`` argument.

The response is either ``re, im`` (also ``real, imag``) or a magnitude
(``mag`` linear or ``mag_db``) and a phase (``phase_deg`` or ``phase_rad``; also
``phase [deg]``). A column ``std`` (or ``std_rel``) is the relative standard
deviation of the response per frequency (:attr:`FrequencyData.std
<hlddc_opt.data.FrequencyData>`), as ``hlddc estimate`` writes it; for MIMO data in
long form it repeats on every row of its frequency. Other columns are ignored.
Units that do not add up (an
``omega`` and a ``freq_hz`` column, a ``units`` argument that contradicts the
header) are errors, not guesses.

MIMO data, shape ``(p, m, N)``, are in long form: one row per frequency, output
and input, in integer columns ``output`` and ``input`` (``omega,output,input,re,im``,
with any frequency and response columns above), numbered from 1 (or from 0: the
smallest number in the two columns is the first). Rows may come in any order, but
each frequency (the same number, to the last digit) needs every (output, input)
pair once: a missing or repeated pair is an error that names it.

NPZ: arrays ``omega`` (rad/s; or ``freq_hz``) and ``response`` (complex, shape
``(N,)`` or ``(p, m, N)``), and optionally ``std`` (N,), loaded with
``allow_pickle=False`` so that a hostile file cannot run code.

MAT (``.mat``, or a file with MATLAB's header; v4 to v7 through
:func:`scipy.io.loadmat`): the variables as MATLAB saves them, ``save('exp.mat',
'w', 'H')``, at the top level or as the fields of one struct (``s = struct('Frequency',
sys.Frequency, 'ResponseData', sys.ResponseData, 'FrequencyUnit', sys.FrequencyUnit)``
for an ``frd``/``idfrd`` object, whose class scipy cannot read). The frequencies
are ``w`` or ``omega`` (rad/s), ``f_hz`` (Hz), or ``Frequency``/``freq``/``f``
whose units a ``FrequencyUnit`` variable states (``'rad/s'``, ``'rad/TimeUnit'``
with a ``TimeUnit`` of seconds, ``'Hz'``, ``'kHz'``, ...) or the ``units``
argument; the response is ``H``, ``response``, ``ResponseData`` or ``frf``, a
vector for SISO data or MATLAB's ny × nu × N array; a ``std`` vector, or
MATLAB's ``CovarianceData`` (ny × nu × N × 2 × 2, the covariance of the real and
imaginary parts) gives the std. Names are matched without case. A nonzero ``Ts``
(discrete data) is refused. MATLAB v7.3 files are HDF5, which scipy does not read:
they are refused with the fix (save with ``'-v7'``).

Time series for :func:`hlddc_opt.estimate_frequency_data` (``hlddc estimate``):
:func:`read_time_series` reads CSV columns or the variables of a MAT-file.

Every problem is a :class:`~hlddc_opt.exceptions.DataFileError` (a ``ValueError``)
with a one-line message naming the file and, for CSV, the line.

Model specifications given as text (``parse_reference``, ``parse_plant``) are
read by :mod:`hlddc_opt.specs`.
"""

from __future__ import annotations

import csv
import math
import os
import re
import struct
import zipfile
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .data import FrequencyData
from .exceptions import DataFileError

__all__ = [
    "TimeSeries",
    "read_frequency_data",
    "read_time_series",
    "write_frequency_data_csv",
    "write_frequency_data_npz",
]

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


def _read_text(path: str) -> str:
    try:
        with open(path, encoding="utf-8-sig") as fh:
            return fh.read()
    except UnicodeDecodeError:
        raise DataFileError(f"{path}: not a text (UTF-8) CSV file nor an NPZ archive.") from None
    except OSError as exc:
        raise DataFileError(f"{path}: cannot read the file ({exc.strerror or exc}).") from None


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


# ================================================================ NPZ reading
def _read_npz(path: str, units: str | None) -> FrequencyData:
    # the file is opened here, not by np.load, so that it is closed even when the
    # archive is corrupt
    try:
        with open(path, "rb") as fh:
            _, fkeys, arrays = _npz_arrays(path, fh)
    except OSError as exc:
        raise DataFileError(f"{path}: cannot read the file ({exc.strerror or exc}).") from None
    fkey = fkeys[0]
    file_units = "hz" if fkey == "freq_hz" else "rad/s"
    if units is not None and units != file_units:
        raise DataFileError(
            f"{path}: units do not add up: array `{fkey}` is in {file_units} but "
            f"units={units!r} was given."
        )
    f, h = arrays[fkey], arrays["response"]
    std = arrays.get("std")
    for k, arr in ((fkey, f), ("response", h), *((("std", std),) if std is not None else ())):
        if arr.dtype.kind not in "iufc":
            raise DataFileError(
                f"{path}: array `{k}` has dtype {arr.dtype}; a numeric array is needed."
            )
    if f.dtype.kind == "c":
        raise DataFileError(f"{path}: array `{fkey}` must be real, got complex values.")
    if f.ndim != 1:
        raise DataFileError(f"{path}: array `{fkey}` must be 1-D, got shape {f.shape}.")
    f = f.astype(float)
    omega = 2 * np.pi * f if file_units == "hz" else f
    if std is not None and std.dtype.kind == "c":
        raise DataFileError(f"{path}: array `std` must be real (a relative std), got complex.")
    return _build(path, omega, h, None, f, fkey, std=None if std is None else std.astype(float))


def _npz_arrays(path: str, fh) -> tuple[list[str], list[str], dict[str, NDArray]]:
    try:
        npz = np.load(fh, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        msg = " ".join(str(exc).split())
        raise DataFileError(f"{path}: not a readable NPZ archive ({msg}).") from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise DataFileError(f"{path}: a single .npy array, not an NPZ archive of named arrays.")
    with npz:
        keys = sorted(npz.files)
        fkeys = [k for k in ("omega", "freq_hz") if k in keys]
        if len(fkeys) > 1:
            raise DataFileError(
                f"{path}: units do not add up: both `omega` (rad/s) and `freq_hz` (Hz) arrays."
            )
        if not fkeys or "response" not in keys:
            raise DataFileError(
                f"{path}: wrong NPZ keys {keys}; expected `omega` (rad/s, or `freq_hz`) "
                "and `response` (complex)."
            )
        arrays = {}
        for k in (fkeys[0], "response", *(["std"] if "std" in keys else [])):
            try:
                arrays[k] = npz[k]
            except ValueError:
                raise DataFileError(
                    f"{path}: array `{k}` is an object (pickled) array; refused "
                    "(allow_pickle=False). Save plain numeric arrays."
                ) from None
            except (OSError, EOFError, zipfile.BadZipFile) as exc:
                raise DataFileError(f"{path}: array `{k}` cannot be read ({exc}).") from None
    return keys, fkeys, arrays


# ================================================================ MAT reading
#: MAT variable names (lower case) -> role
_MAT_FREQ = {
    "w": "rad/s", "omega": "rad/s", "omega_rad_s": "rad/s",
    "f_hz": "hz", "freq_hz": "hz", "frequency_hz": "hz",
    "frequency": None, "freq": None, "f": None,
}  # fmt: skip
_MAT_RESPONSE = ("h", "response", "responsedata", "frf")
#: MATLAB's FrequencyUnit values (lower case) -> units (x factor)
_MAT_UNITS = {
    "rad/s": ("rad/s", 1.0), "rad/sec": ("rad/s", 1.0), "rad/second": ("rad/s", 1.0),
    "rad/timeunit": ("rad/s", 1.0), "hz": ("hz", 1.0), "cycles/timeunit": ("hz", 1.0),
    "cycles/s": ("hz", 1.0), "khz": ("hz", 1e3), "mhz": ("hz", 1e6),
}  # fmt: skip
_V73_FIX = (
    "a MATLAB v7.3 (HDF5) MAT-file, which scipy.io.loadmat cannot read; save it in the "
    "v7 format instead, in MATLAB: save('{name}', 'w', 'H', '-v7') (or any variables, "
    "with '-v7')"
)


def _is_mat(path: str, magic: bytes) -> bool:
    return path.lower().endswith(".mat") or magic == b"MATL"


def _loadmat(path: str) -> dict[str, NDArray]:
    """The variables of a MAT-file (v4 to v7), or a :class:`DataFileError` that says why not."""
    import scipy.io  # only for MAT-files

    try:
        with open(path, "rb") as fh:
            head = fh.read(128)
    except OSError as exc:
        raise DataFileError(f"{path}: cannot read the file ({exc.strerror or exc}).") from None
    # a v5/v7 header is 116 bytes of text, then the version: 0x0100 (v7.3: 0x0200, HDF5)
    v73 = head.startswith(b"MATLAB") and head[124:126] in (b"\x00\x02", b"\x02\x00")
    if v73:
        raise DataFileError(f"{path}: {_V73_FIX.format(name=os.path.basename(path))}.")
    try:
        mat = scipy.io.loadmat(path, squeeze_me=False, chars_as_strings=True)
    except NotImplementedError:  # scipy's own v7.3 test
        raise DataFileError(f"{path}: {_V73_FIX.format(name=os.path.basename(path))}.") from None
    except (
        scipy.io.matlab.MatReadError, ValueError, TypeError, OSError, EOFError, KeyError,
        IndexError, struct.error, zlib.error,
    ) as exc:  # fmt: skip
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise DataFileError(f"{path}: not a readable MAT-file ({msg}).") from None
    return {k: v for k, v in mat.items() if not k.startswith("__")}


class _Names(dict):
    """``{lower-case name: value}``, with the names as the file spells them (`spelled`)."""

    spelled: dict[str, str]


def _mat_namespace(path: str, variables: dict[str, NDArray]) -> tuple[_Names, str]:
    """The variables of the top level or of the one struct holding the data, by lower name."""

    def lower(items: dict[str, NDArray], where: str) -> _Names:
        out = _Names()
        out.spelled = {}
        for k, v in items.items():
            if k.lower() in out:
                raise DataFileError(
                    f"{path}: variables {k!r} and another differ only by case{where}; keep one."
                )
            out[k.lower()] = v
            out.spelled[k.lower()] = k
        return out

    top = lower(variables, "")
    if any(k in top for k in _MAT_FREQ):
        return top, ""
    structs = [
        (k, v) for k, v in variables.items()
        if isinstance(v, np.ndarray) and v.dtype.names and v.size == 1
    ]  # fmt: skip
    found = []
    for k, v in structs:
        fields = lower({n: v.flat[0][n] for n in v.dtype.names}, f" in struct {k!r}")
        if any(n in fields for n in _MAT_FREQ):
            found.append((k, fields))
    if len(found) == 1:
        return found[0][1], f" (struct {found[0][0]!r})"
    names = sorted(variables)
    if len(found) > 1:
        raise DataFileError(
            f"{path}: several structs hold frequency data ({', '.join(k for k, _ in found)}); "
            "save one."
        )
    raise DataFileError(
        f"{path}: no frequency variable among {names}; expected `w` or `omega` (rad/s), "
        "`f_hz` (Hz) or `Frequency` (with `FrequencyUnit`), and `H`, `response` or "
        "`ResponseData`."
    )


def _mat_text(value: NDArray) -> str | None:
    if isinstance(value, str):
        return value
    a = np.asarray(value)
    if a.dtype.kind == "U" and a.size == 1:
        return str(a.flat[0])
    if a.dtype.kind == "O" and a.size == 1:
        return _mat_text(a.flat[0])
    return None


def _mat_number(path: str, value: NDArray, name: str, where: str) -> float:
    a = np.asarray(value)
    if a.dtype.kind not in "iuf" or a.size != 1:
        raise DataFileError(f"{path}: variable `{name}`{where} must be a real scalar.")
    return float(a.flat[0])


def _mat_units(
    path: str, ns: _Names, fkey: str, units: str | None, where: str
) -> tuple[str, float]:
    """The frequency units (and a factor) from the variable name, FrequencyUnit, `units`."""
    named = _MAT_FREQ[fkey]
    name = ns.spelled[fkey]
    stated = None
    if "frequencyunit" in ns:
        text = _mat_text(ns["frequencyunit"])
        key = None if text is None else text.strip().lower().replace(" ", "")
        if key not in _MAT_UNITS:
            raise DataFileError(
                f"{path}: FrequencyUnit {text!r}{where} is not one this reader knows "
                f"({', '.join(sorted(_MAT_UNITS))})."
            )
        stated = _MAT_UNITS[key]
        if key.endswith("/timeunit") and "timeunit" in ns:
            tu = (_mat_text(ns["timeunit"]) or "").strip().lower()
            if tu not in ("seconds", "second", "s", "sec"):
                raise DataFileError(
                    f"{path}: TimeUnit {tu!r}{where}: the frequencies are per {tu}; convert "
                    "them to seconds (rad/s or Hz)."
                )
    if named is not None and stated is not None and named != stated[0]:
        raise DataFileError(
            f"{path}: units do not add up: variable `{name}` is in {named} but FrequencyUnit "
            f"says {stated[0]}{where}."
        )
    found = stated if stated is not None else None if named is None else (named, 1.0)
    if units is not None and found is not None and units != found[0]:
        raise DataFileError(
            f"{path}: units do not add up: the file's frequencies are in {found[0]} but "
            f"units={units!r} was given."
        )
    if found is None:
        if units is None:
            raise DataFileError(
                f"{path}: the units of `{name}`{where} are not stated; add a FrequencyUnit "
                "variable ('rad/s' or 'Hz'), name it `w` (rad/s) or `f_hz`, or give units."
            )
        found = (units, 1.0)
    return found


def _mat_response(path: str, h: NDArray, n: int, where: str) -> NDArray:
    """A MATLAB response array as (N,) or (p, m, N) (MATLAB's ny × nu × N layout)."""
    a = np.asarray(h)
    if a.dtype.kind not in "iufc":
        raise DataFileError(
            f"{path}: the response{where} has type {a.dtype}; a numeric array is needed."
        )
    if a.ndim <= 2 and a.size == n and (a.ndim < 2 or 1 in a.shape):
        return a.reshape(n)
    if a.ndim == 3 and a.shape[2] == n:
        return a
    hint = ""
    if a.ndim == 3 and a.shape[0] == n:
        hint = " (frequencies first: permute it to ny x nu x N, MATLAB's layout)"
    raise DataFileError(
        f"{path}: the response{where} has shape {a.shape} for {n} frequencies; expected a "
        f"vector of {n} (SISO) or an ny x nu x {n} array (MIMO){hint}."
    )


def _mat_std(path: str, ns: _Names, h: NDArray, n: int, where: str) -> NDArray | None:
    """A relative std from `std` (N,) or from MATLAB's CovarianceData (ny × nu × N × 2 × 2)."""
    if "std" in ns and "covariancedata" in ns:
        raise DataFileError(f"{path}: both `std` and `CovarianceData`{where}; keep one.")
    if "std" in ns:
        s = np.asarray(ns["std"])
        if s.dtype.kind not in "iuf" or s.size not in (1, n):
            raise DataFileError(
                f"{path}: `std`{where} must be a real scalar or a vector of {n} (relative "
                "standard deviations)."
            )
        return s.astype(float).reshape(-1) if s.size == n else np.full(n, float(s.flat[0]))
    if "covariancedata" in ns:
        c = np.asarray(ns["covariancedata"], dtype=float)
        h3 = h.reshape(1, 1, n) if h.ndim == 1 else h
        if c.shape[-2:] != (2, 2) or c.size != h3.size * 4:
            raise DataFileError(
                f"{path}: CovarianceData{where} has shape {c.shape}; expected ny x nu x {n} "
                "x 2 x 2 (the covariance of the real and imaginary parts)."
            )
        c = c.reshape(*h3.shape, 2, 2)
        var = np.sum(c[..., 0, 0] + c[..., 1, 1], axis=(0, 1))
        norm = np.sqrt(np.sum(np.abs(h3) ** 2, axis=(0, 1)))
        return np.sqrt(np.maximum(var, 0.0)) / np.maximum(norm, np.finfo(float).tiny)
    return None


def _read_mat(path: str, units: str | None) -> FrequencyData:
    ns, where = _mat_namespace(path, _loadmat(path))
    fkeys = [k for k in _MAT_FREQ if k in ns]
    if len(fkeys) > 1:
        raise DataFileError(
            f"{path}: several frequency variables{where} "
            f"({', '.join(ns.spelled[k] for k in fkeys)}); keep one."
        )
    fkey = fkeys[0]
    fname = ns.spelled[fkey]
    rkeys = [k for k in _MAT_RESPONSE if k in ns]
    if len(rkeys) != 1:
        what = (
            "no response variable"
            if not rkeys
            else f"several response variables ({', '.join(ns.spelled[k] for k in rkeys)})"
        )
        raise DataFileError(
            f"{path}: {what}{where}; expected one of `H`, `response`, `ResponseData` (or `frf`)."
        )
    if "ts" in ns and _mat_number(path, ns["ts"], "Ts", where) != 0:
        ts = _mat_number(path, ns["ts"], "Ts", where)
        raise DataFileError(
            f"{path}: the data{where} are discrete (Ts = {ts:g}); read_frequency_data reads "
            "continuous frequency responses (a discrete frd at the experiment's rate: "
            "hlddc_opt.discrete_plant_from_fast)."
        )
    f = np.asarray(ns[fkey])
    if f.dtype.kind not in "iuf" or (f.ndim > 1 and sorted(f.shape)[:-1] != [1] * (f.ndim - 1)):
        raise DataFileError(
            f"{path}: `{fname}`{where} must be a real vector of frequencies, got "
            f"{f.dtype} of shape {f.shape}."
        )
    f = f.astype(float).reshape(-1)
    freq_units, factor = _mat_units(path, ns, fkey, units, where)
    h = _mat_response(path, ns[rkeys[0]], f.size, where)
    std = _mat_std(path, ns, h, f.size, where)
    f = f * factor
    omega = 2 * np.pi * f if freq_units == "hz" else f
    return _build(path, omega, h, None, f, fname, std=std)


# ========================================================== time series
_TIME_NAMES = {"t", "time", "time_s", "t_s"}


@dataclass(frozen=True, eq=False)
class TimeSeries:
    """The columns of an experiment's record (a CSV file or the variables of a MAT-file).

    Attributes
    ----------
    path : str
        The file.
    columns : dict of str to ndarray
        Each column by name (CSV header, or MAT variable), shape (n,); a MAT variable of
        shape (n, c) is kept as (n, c).
    sampling_time : float or None
        From a time column (``t``, ``time``; uniform) or a MAT variable ``Ts``; None
        when the file has neither.
    """

    path: str
    columns: dict
    sampling_time: float | None

    @property
    def samples(self) -> int:
        """Number of samples n."""
        return int(next(iter(self.columns.values())).shape[0])

    def column(self, name: str) -> NDArray[np.float64]:
        """One column by name (as in the file, case-insensitive when unique).

        Parameters
        ----------
        name : str

        Returns
        -------
        ndarray, shape (n,) or (n, c)

        Raises
        ------
        KeyError
            An unknown name; the message lists the file's columns.
        """
        if name in self.columns:
            return self.columns[name]
        hits = [k for k in self.columns if k.lower() == name.lower()]
        if len(hits) == 1:
            return self.columns[hits[0]]
        raise KeyError(
            f"{self.path}: no column {name!r}; the columns are {', '.join(self.columns)}"
        )

    def to_dict(self) -> dict:
        """What the file holds, as plain data (not the samples)."""
        return {
            "path": self.path,
            "columns": {k: list(v.shape) for k, v in self.columns.items()},
            "sampling_time": self.sampling_time,
        }


def _uniform_step(path: str, t: NDArray, name: str) -> float:
    d = np.diff(t)
    if d.size == 0:
        raise DataFileError(f"{path}: one sample only in `{name}`.")
    step = float(np.median(d))
    if step <= 0 or np.max(np.abs(d - step)) > 1e-6 * step + 1e-12 * np.max(np.abs(t)):
        i = int(np.argmax(np.abs(d - step)))
        raise DataFileError(
            f"{path}: the time column `{name}` is not uniformly sampled (step {d[i]!r} at "
            f"sample {i + 1}, median {step!r}); the estimator needs a fixed period."
        )
    return float((t[-1] - t[0]) / (t.size - 1))  # the mean step: the digits of the ends


def _series_csv(path: str) -> TimeSeries:
    table = _scan(path, _read_text(path))
    names = [h.strip().strip("\"'").strip() for h in table.header]
    if any(not x for x in names):
        raise DataFileError(f"{path}: line {table.header_line}: an empty column name.")
    low = [x.lower() for x in names]
    dup = sorted({x for x in low if low.count(x) > 1})
    if dup:
        raise DataFileError(f"{path}: line {table.header_line}: column {dup[0]!r} repeats.")
    if not table.rows:
        raise DataFileError(f"{path}: no data rows after the header (line {table.header_line}).")
    values = np.empty((len(table.rows), len(names)))
    for i, (lineno, fields) in enumerate(table.rows):
        if len(fields) != len(names):
            raise DataFileError(
                f"{path}: line {lineno} has {len(fields)} values but the header has "
                f"{len(names)} columns."
            )
        for j, raw in enumerate(fields):
            try:
                v = float(raw)
            except ValueError:
                hint = f"; {_DECIMAL_COMMA_FIX}" if _DECIMAL_COMMA.match(raw) else ""
                raise DataFileError(
                    f"{path}: line {lineno}: non-numeric value {raw!r} in column "
                    f"{names[j]!r}{hint}."
                ) from None
            if not math.isfinite(v):
                raise DataFileError(
                    f"{path}: line {lineno}: non-finite value {raw!r} in column {names[j]!r}."
                )
            values[i, j] = v
    columns = {x: values[:, j].copy() for j, x in enumerate(names)}
    tcol = [x for x in names if _ANNOT.sub(r"\g<name>", x).strip().lower() in _TIME_NAMES]
    step = _uniform_step(path, columns[tcol[0]], tcol[0]) if tcol else None
    return TimeSeries(path, columns, step)


def _series_mat(path: str) -> TimeSeries:
    variables = _loadmat(path)
    columns: dict[str, NDArray] = {}
    step = None
    for k, v in variables.items():
        a = np.asarray(v)
        if k.lower() == "ts" and a.dtype.kind in "iuf" and a.size == 1:
            step = float(a.flat[0])
            continue
        if a.dtype.kind not in "iuf" or a.size == 0:
            continue  # text, structs, cells: not signals
        if a.ndim > 2 or (a.ndim == 2 and 1 not in a.shape and a.shape[0] < a.shape[1]):
            raise DataFileError(
                f"{path}: variable `{k}` has shape {a.shape}; a signal is a vector or an "
                "n x channels matrix (time along the rows)."
            )
        columns[k] = a.astype(float).reshape(-1) if a.ndim < 2 or 1 in a.shape else a.astype(float)
    if not columns:
        raise DataFileError(f"{path}: no numeric variable (signal) in the MAT-file.")
    lengths = {k: v.shape[0] for k, v in columns.items()}
    if len(set(lengths.values())) > 1:
        raise DataFileError(
            f"{path}: the signals have different lengths: "
            + ", ".join(f"{k} ({n})" for k, n in lengths.items())
            + "."
        )
    tcol = [k for k in columns if k.lower() in _TIME_NAMES and columns[k].ndim == 1]
    if tcol:
        t_step = _uniform_step(path, columns[tcol[0]], tcol[0])
        if step is not None and abs(t_step - step) > 1e-6 * step:
            raise DataFileError(
                f"{path}: `Ts` = {step!r} but the time variable `{tcol[0]}` steps by {t_step!r}."
            )
        step = t_step
    if step is not None and (not math.isfinite(step) or step <= 0):
        raise DataFileError(f"{path}: `Ts` must be a positive sampling period, got {step!r}.")
    return TimeSeries(path, columns, step)


def read_time_series(path: str | os.PathLike) -> TimeSeries:
    """Read the record of an experiment: CSV columns or the variables of a MAT-file.

    CSV: ``#`` comments, a header naming the columns (any names, e.g. ``t,u,y,r``),
    one row per sample, the separators of :func:`read_frequency_data`. MAT
    (``.mat``, v4 to v7; v7.3 files are refused with the fix): every numeric
    variable is a column, a vector or an n × c matrix (one channel per column); a
    scalar ``Ts`` is the sampling period. A time column ``t`` or ``time`` (seconds,
    uniform) gives the sampling period too.

    Parameters
    ----------
    path : str or path-like
        The file.

    Returns
    -------
    TimeSeries
        The columns by name and the sampling period found (or None); pick the
        signals with ``ts.column("u")`` for :func:`hlddc_opt.estimate_frequency_data`.

    Raises
    ------
    DataFileError
        One line naming the file and the problem (and the line, for CSV).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from hlddc_opt.io import read_time_series
    >>> path = Path(tempfile.mkdtemp()) / "exp.csv"
    >>> _ = path.write_text("t,u,y\\n0,1,0\\n0.5,1,0.39\\n1.0,1,0.63\\n")
    >>> ts = read_time_series(path)
    >>> ts.sampling_time, ts.column("y").tolist()
    (0.5, [0.0, 0.39, 0.63])
    """
    p = os.fspath(path)
    if os.path.isdir(p):
        raise DataFileError(f"{p}: is a directory, not a data file.")
    if not os.path.exists(p):
        raise DataFileError(f"{p}: no such file.")
    try:
        with open(p, "rb") as fh:
            magic = fh.read(4)
    except OSError as exc:
        raise DataFileError(f"{p}: cannot read the file ({exc.strerror or exc}).") from None
    if _is_mat(p, magic):
        return _series_mat(p)
    return _series_csv(p)


# ===================================================================== public
def read_frequency_data(path: str | os.PathLike, *, units: Units | None = None) -> FrequencyData:
    """Read continuous frequency-response data from a CSV, NPZ or MAT file.

    Parameters
    ----------
    path : str or path-like
        A ``.npz`` archive (or any file starting with the zip signature) with
        arrays ``omega``/``freq_hz`` and ``response``; a ``.mat`` file (or one with
        MATLAB's header) with ``w``/``Frequency`` and ``H``/``ResponseData``;
        anything else is read as CSV text (see the module documentation for the
        columns and variables).
    units : {"rad/s", "hz"}, optional
        Units of the frequency column when the file does not state them; if
        the file does, they must agree.

    Returns
    -------
    FrequencyData
        Continuous data, ``omega`` in rad/s, with the file's ``std`` when it has one.

    Raises
    ------
    DataFileError
        One-line message naming the file and the problem.

    Examples
    --------
    >>> import numpy as np, control as ct, tempfile, os
    >>> import hlddc_opt as ho
    >>> from hlddc_opt.io import read_frequency_data, write_frequency_data_csv
    >>> data = ho.FrequencyData.from_model(ct.tf([1], [1, 1]), np.logspace(-1, 1, 5))
    >>> path = os.path.join(tempfile.mkdtemp(), "plant.csv")
    >>> write_frequency_data_csv(path, data)
    >>> bool(np.allclose(read_frequency_data(path).siso, data.siso, rtol=1e-15))
    True
    """
    u = _check_units(units)
    p = os.fspath(path)
    if os.path.isdir(p):
        raise DataFileError(f"{p}: is a directory, not a data file.")
    if not os.path.exists(p):
        raise DataFileError(f"{p}: no such file.")
    try:
        with open(p, "rb") as fh:
            magic = fh.read(4)
    except OSError as exc:
        raise DataFileError(f"{p}: cannot read the file ({exc.strerror or exc}).") from None
    if p.lower().endswith(".npz") or magic == b"PK\x03\x04":
        return _read_npz(p, u)
    if _is_mat(p, magic):
        return _read_mat(p, u)
    return _read_csv(p, u)


def _continuous(data: FrequencyData, name: str = "data") -> NDArray[np.complex128]:
    if not isinstance(data, FrequencyData):
        raise TypeError(f"`{name}` must be a FrequencyData, got {type(data).__name__}.")
    if data.isdiscrete:
        raise ValueError(f"`{name}` must be continuous frequency data.")
    return data.response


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


def write_frequency_data_npz(path: str | os.PathLike, data: FrequencyData) -> None:
    """Write continuous frequency data as NPZ (arrays ``omega`` and ``response``).

    Parameters
    ----------
    path : str or path-like
        Output file (``.npz`` is appended by NumPy when missing).
    data : FrequencyData
        Continuous data; SISO responses are stored with shape (N,), MIMO
        ones as (p, m, N), a ``std`` as an array ``std`` (N,). No object arrays:
        the file reads back with ``allow_pickle=False``.
    """
    h = _continuous(data)
    resp = h[0, 0] if data.issiso else h
    extra = {} if data.std is None else {"std": np.asarray(data.std)}
    np.savez(path, omega=np.asarray(data.omega), response=np.asarray(resp), **extra)
