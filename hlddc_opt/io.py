"""Reading user data and parsing model specifications (never evaluating user text).

Frequency-response files
------------------------
CSV (any extension but ``.npz``): comment lines start with ``#``, the first other
line is a header naming the columns, then one row per frequency. The frequency
column is one of

* ``omega`` (rad/s), also written ``w``, ``omega_rad_s``, ``omega [rad/s]``;
* ``freq_hz`` (Hz, then ``ω = 2π f``), also ``f_hz``, ``frequency_hz``, ``freq [Hz]``;
* ``freq``, ``frequency`` or ``f`` whose units are stated in brackets
  (``freq [Hz]``), by a comment line ``# units: hz`` or by the ``units`` argument.

The response is either ``re, im`` (also ``real, imag``) or a magnitude
(``mag`` linear or ``mag_db``) and a phase (``phase_deg`` or ``phase_rad``; also
``phase [deg]``). Other columns are ignored. Units that do not add up (an
``omega`` and a ``freq_hz`` column, a ``units`` argument that contradicts the
header) are errors, not guesses.

NPZ: arrays ``omega`` (rad/s; or ``freq_hz``) and ``response`` (complex, shape
``(N,)`` or ``(p, m, N)``), loaded with ``allow_pickle=False`` so that a hostile
file cannot run code.

Every problem is a :class:`DataFileError` (a ``ValueError``) with a one-line
message naming the file and, for CSV, the line.

Model specifications
--------------------
:func:`parse_reference` (and :func:`parse_plant`) read a continuous transfer
function from a short text; literal lists are read with :func:`ast.literal_eval`
and checked to contain numbers only, nothing is ever evaluated as code:

* ``"[1]/[1, 2, 1]"`` or ``"1/1,2,1"``: numerator and denominator coefficients,
  highest power of s first;
* ``"zpk zeros=[] poles=[-1, -1] gain=1"``: zeros, poles (complex as
  ``-1+2j``, in conjugate pairs) and gain;
* ``"second-order wn=1 zeta=0.7"``: ``gain wn²/(s² + 2ζ wn s + wn²)``;
* ``"first-order tau=0.5"``: ``gain/(τ s + 1)``; ``gain=`` is optional (1).
"""

from __future__ import annotations

import ast
import math
import os
import re
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Literal

import control as ct
import numpy as np
from numpy.typing import NDArray

from .data import FrequencyData
from .exceptions import DataFileError, ReferenceSpecError

__all__ = [
    "DataFileError",
    "ReferenceSpecError",
    "parse_plant",
    "parse_reference",
    "parse_transfer_function",
    "read_frequency_data",
    "write_frequency_data_csv",
    "write_frequency_data_npz",
]

Units = Literal["rad/s", "hz"]

#: Longest specification accepted (literal_eval is safe, but not free).
MAX_SPEC_LENGTH = 4000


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


def _unit_word(text: str) -> str | None:
    """Normalise a unit annotation: 'rad/s', 'hz', 'deg', 'rad', 'db' or None."""
    t = text.strip().lower().replace(" ", "")
    table = {
        "rad/s": "rad/s",
        "rad/sec": "rad/s",
        "rad.s^-1": "rad/s",
        "rad_s": "rad/s",
        "rads": "rad/s",
        "rad/second": "rad/s",
        "hz": "hz",
        "hertz": "hz",
        "1/s": "hz",
        "deg": "deg",
        "degree": "deg",
        "degrees": "deg",
        "°": "deg",
        "rad": "rad",
        "radian": "rad",
        "radians": "rad",
        "db": "db",
    }
    return table.get(t)


# ================================================================ CSV reading
_FREQ_OMEGA = {"omega", "w", "omega_rad_s", "omega_rads", "w_rad_s"}
_FREQ_HZ = {"freq_hz", "f_hz", "frequency_hz", "hz"}
_FREQ_GENERIC = {"freq", "frequency", "f"}
_RE = {"re", "real"}
_IM = {"im", "imag"}
_MAG = {"mag", "magnitude", "abs", "gain"}
_MAG_DB = {"mag_db", "magnitude_db", "gain_db", "db"}
_PH_DEG = {"phase_deg", "phase_degrees", "arg_deg"}
_PH_RAD = {"phase_rad", "arg_rad"}
_PHASE = {"phase", "arg"}

_ANNOT = re.compile(r"^(?P<name>[^\[\(]*?)\s*[\[\(](?P<unit>[^\]\)]*)[\]\)]\s*$")
_UNITS_COMMENT = re.compile(r"^#\s*(?:frequency\s+)?units?\s*[:=]\s*(?P<unit>\S+)\s*$", re.I)


def _classify(raw: str, path: str, lineno: int) -> tuple[str | None, str | None]:
    """Column role ('omega', 'hz', 'freq', 're', 'im', 'mag', 'mag_db', 'phase_deg',
    'phase_rad' or None for an ignored column) and the unit read in the header."""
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
    if name in _RE:
        return "re", None
    if name in _IM:
        return "im", None
    if name in _MAG:
        return ("mag_db" if unit == "db" else "mag"), None
    if name in _MAG_DB:
        return "mag_db", None
    if name in _PH_DEG:
        return "phase_deg", None
    if name in _PH_RAD:
        return "phase_rad", None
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


def _split(line: str) -> list[str]:
    if "," in line:
        return [x.strip() for x in line.split(",")]
    if ";" in line:
        return [x.strip() for x in line.split(";")]
    return line.split()


def _read_text(path: str) -> str:
    try:
        with open(path, encoding="utf-8-sig") as fh:
            return fh.read()
    except UnicodeDecodeError:
        raise DataFileError(f"{path}: not a text (UTF-8) CSV file nor an NPZ archive.") from None
    except OSError as exc:
        raise DataFileError(f"{path}: cannot read the file ({exc.strerror or exc}).") from None


def _read_csv(path: str, units: str | None) -> FrequencyData:
    text = _read_text(path)
    header: list[str] | None = None
    header_line = 0
    comment_units: str | None = None
    rows: list[tuple[int, list[str]]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = _UNITS_COMMENT.match(s)
            if m and header is None:
                u = _unit_word(m.group("unit"))
                if u not in ("rad/s", "hz"):
                    raise DataFileError(
                        f"{path}: line {lineno}: units {m.group('unit')!r} are not rad/s or Hz."
                    )
                if comment_units is not None and u != comment_units:
                    raise DataFileError(f"{path}: line {lineno}: units stated twice, differently.")
                comment_units = u
            continue
        if header is None:
            header, header_line = _split(s), lineno
        else:
            rows.append((lineno, _split(s)))
    if header is None:
        raise DataFileError(f"{path}: empty file (no header row, no data).")

    roles: dict[str, int] = {}
    header_units: str | None = None
    for j, col in enumerate(header):
        role, unit = _classify(col, path, header_line)
        if role is None:
            continue
        if role in roles:
            raise DataFileError(
                f"{path}: line {header_line}: column {role!r} appears twice in the header."
            )
        roles[role] = j
        if role in ("omega", "hz", "freq") and unit is not None:
            header_units = unit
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
            f"{path}: the units of column {header[roles['freq']].strip()!r} are not stated; "
            "name it `omega` or `freq_hz`, write `freq [Hz]`, or give units ('hz' or 'rad/s')."
        )

    cart = "re" in roles or "im" in roles
    polar = any(r in roles for r in ("mag", "mag_db", "phase_deg", "phase_rad"))
    if cart and polar:
        raise DataFileError(
            f"{path}: both re/im and magnitude/phase columns; keep one form of the response."
        )
    if cart:
        need = ["re", "im"]
    elif polar:
        mags = [r for r in ("mag", "mag_db") if r in roles]
        phs = [r for r in ("phase_deg", "phase_rad") if r in roles]
        if len(mags) > 1 or len(phs) > 1:
            raise DataFileError(
                f"{path}: several magnitude or phase columns ({', '.join(mags + phs)}); keep one."
            )
        need = [mags[0] if mags else "mag", phs[0] if phs else "phase_deg"]
    else:
        need = ["re", "im"]
    missing = [r for r in need if r not in roles]
    if missing:
        raise DataFileError(
            f"{path}: missing column(s) {', '.join(missing)}; the response needs `re,im` or "
            "`mag,phase_deg` (or `mag_db`, `phase_rad`)."
        )
    if not rows:
        raise DataFileError(f"{path}: no data rows after the header (line {header_line}).")

    fcol = freq_cols[0]
    cols = [fcol, *need]
    values = np.empty((len(rows), len(cols)))
    lines = np.array([ln for ln, _ in rows])
    for i, (lineno, fields) in enumerate(rows):
        if len(fields) != len(header):
            raise DataFileError(
                f"{path}: line {lineno} has {len(fields)} values but the header has "
                f"{len(header)} columns."
            )
        for k, role in enumerate(cols):
            raw = fields[roles[role]]
            try:
                v = float(raw)
            except ValueError:
                raise DataFileError(
                    f"{path}: line {lineno}: non-numeric value {raw!r} in column "
                    f"{header[roles[role]].strip()!r}."
                ) from None
            if not math.isfinite(v):
                raise DataFileError(
                    f"{path}: line {lineno}: non-finite value {raw!r} in column "
                    f"{header[roles[role]].strip()!r}."
                )
            values[i, k] = v

    f = values[:, 0]
    omega = 2 * np.pi * f if freq_units == "hz" else f
    a, b = values[:, 1], values[:, 2]
    if need[0] == "re":
        resp = a + 1j * b
    else:
        mag = 10.0 ** (a / 20.0) if need[0] == "mag_db" else a
        if need[0] == "mag" and np.any(mag < 0):
            i = int(np.flatnonzero(mag < 0)[0])
            raise DataFileError(f"{path}: line {lines[i]}: negative magnitude {a[i]!r}.")
        ph = np.deg2rad(b) if need[1] == "phase_deg" else b
        resp = mag * np.exp(1j * ph)
    return _build(path, omega, resp, lines, f, header[roles[fcol]].strip())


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
    raw_freq: NDArray,
    column: str,
) -> FrequencyData:
    try:
        return FrequencyData(omega, response)
    except (TypeError, ValueError) as exc:
        msg = " ".join(str(exc).split())
        where = _where(raw_freq, lines, column)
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
    for k, arr in ((fkey, f), ("response", h)):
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
    return _build(path, omega, h, None, f, fkey)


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
        for k in (fkeys[0], "response"):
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


# ===================================================================== public
def read_frequency_data(path: str | os.PathLike, *, units: Units | None = None) -> FrequencyData:
    """Read continuous frequency-response data from a CSV or NPZ file.

    Parameters
    ----------
    path : str or path-like
        A ``.npz`` archive (or any file starting with the zip signature) with
        arrays ``omega``/``freq_hz`` and ``response``; anything else is read as
        CSV text (see the module documentation for the columns).
    units : {"rad/s", "hz"}, optional
        Units of the frequency column when the file does not state them; if
        the file does, they must agree.

    Returns
    -------
    FrequencyData
        Continuous data, ``omega`` in rad/s.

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
    return _read_csv(p, u)


def _siso(data: FrequencyData, name: str = "data") -> NDArray[np.complex128]:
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
) -> None:
    """Write SISO continuous frequency data as CSV, readable by :func:`read_frequency_data`.

    Parameters
    ----------
    path : str or path-like
        Output file.
    data : FrequencyData
        Continuous SISO data.
    form : {"re_im", "mag_phase"}, optional
        Columns ``re,im`` (default) or ``mag,phase_deg`` (phase unwrapped).
    units : {"rad/s", "hz"}, optional
        Frequency column ``omega`` (default) or ``freq_hz``.

    Notes
    -----
    Values are written with 17 significant digits, so the file reads back
    exactly (``re_im``) or to rounding (``mag_phase``).
    """
    h = _siso(data)
    if not data.issiso:
        raise ValueError("`data` must be SISO for CSV; use write_frequency_data_npz for MIMO.")
    if form not in ("re_im", "mag_phase"):
        raise ValueError(f"`form` must be 're_im' or 'mag_phase', got {form!r}.")
    u = _check_units(units)
    h = h[0, 0]
    f = data.omega / (2 * np.pi) if u == "hz" else data.omega
    fname = "freq_hz" if u == "hz" else "omega"
    if form == "re_im":
        cols = ("re", "im")
        a, b = h.real, h.imag
    else:
        cols = ("mag", "phase_deg")
        a, b = np.abs(h), np.rad2deg(np.unwrap(np.angle(h)))
    lines = [
        f"# frequency response, {data.nfreq} points, {fname} in {'Hz' if u == 'hz' else 'rad/s'}",
        ",".join((fname, *cols)),
    ]
    lines += [f"{x:.17g},{y:.17g},{z:.17g}" for x, y, z in zip(f, a, b, strict=True)]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def write_frequency_data_npz(path: str | os.PathLike, data: FrequencyData) -> None:
    """Write continuous frequency data as NPZ (arrays ``omega`` and ``response``).

    Parameters
    ----------
    path : str or path-like
        Output file (``.npz`` is appended by NumPy when missing).
    data : FrequencyData
        Continuous data; SISO responses are stored with shape (N,), MIMO
        ones as (p, m, N). No object arrays: the file reads back with
        ``allow_pickle=False``.
    """
    h = _siso(data)
    resp = h[0, 0] if data.issiso else h
    np.savez(path, omega=np.asarray(data.omega), response=np.asarray(resp))


# ============================================================ model specs
def _short(spec: str) -> str:
    s = " ".join(spec.split())
    return repr(s if len(s) <= 60 else s[:57] + "...")


def _literal(text: str, what: str, spec: str, name: str) -> object:
    try:
        return ast.literal_eval(text.strip())
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        raise ReferenceSpecError(
            f"{name} {_short(spec)}: {what} {text.strip()!r} is not a number or a list of numbers."
        ) from None


def _is_number(x: object) -> bool:
    return isinstance(x, int | float | complex) and not isinstance(x, bool)


def _numbers(value: object, what: str, spec: str, name: str, *, real: bool) -> list:
    seq = list(value) if isinstance(value, list | tuple) else [value]
    if not all(_is_number(x) for x in seq):
        raise ReferenceSpecError(f"{name} {_short(spec)}: {what} must contain numbers only.")
    if real and any(isinstance(x, complex) for x in seq):
        raise ReferenceSpecError(f"{name} {_short(spec)}: {what} must be real.")
    if not all(np.isfinite(complex(x)) for x in seq):
        raise ReferenceSpecError(f"{name} {_short(spec)}: {what} must be finite.")
    return seq


def _coefficients(text: str, what: str, spec: str, name: str) -> NDArray[np.float64]:
    t = text.strip()
    if not t:
        raise ReferenceSpecError(f"{name} {_short(spec)}: the {what} is empty.")
    if not t.startswith(("[", "(")):
        t = "[" + t + "]"
    if not t.endswith(("]", ")")):
        raise ReferenceSpecError(f"{name} {_short(spec)}: the {what} list is not closed.")
    value = _literal(t, f"the {what}", spec, name)
    coeffs = _numbers(value, f"the {what}", spec, name, real=True)
    if not coeffs:
        raise ReferenceSpecError(f"{name} {_short(spec)}: the {what} has no coefficient.")
    return np.array(coeffs, dtype=float)


_KV = re.compile(r"\s*(?P<key>[A-Za-z_]\w*)\s*=\s*(?P<val>\[[^\[\]]*\]|\([^()]*\)|[^\s,\[\]()=]+)")


def _keywords(text: str, spec: str, name: str) -> dict[str, str]:
    out: dict[str, str] = {}
    pos = 0
    text = text.rstrip()
    while pos < len(text):
        m = _KV.match(text, pos)
        if not m:
            rest = text[pos:].strip()
            raise ReferenceSpecError(
                f"{name} {_short(spec)}: cannot read {rest[:30]!r}; expected key=value."
            )
        key = m.group("key").lower()
        if key in out:
            raise ReferenceSpecError(f"{name} {_short(spec)}: `{key}` given twice.")
        out[key] = m.group("val")
        pos = m.end()
        if pos < len(text) and text[pos] == ",":
            pos += 1
    return out


def _scalar(kw: dict[str, str], key: str, spec: str, name: str, default: float | None = None):
    if key not in kw:
        if default is None:
            raise ReferenceSpecError(f"{name} {_short(spec)}: `{key}=` is missing.")
        return default
    value = _literal(kw[key], f"`{key}`", spec, name)
    if isinstance(value, list | tuple):
        raise ReferenceSpecError(f"{name} {_short(spec)}: `{key}` must be one number.")
    (x,) = _numbers(value, f"`{key}`", spec, name, real=True)
    return float(x)


def _roots(kw: dict[str, str], key: str, spec: str, name: str) -> NDArray[np.complex128]:
    if key not in kw:
        return np.zeros(0, dtype=complex)
    value = _literal(kw[key], f"`{key}`", spec, name)
    vals = np.array(_numbers(value, f"`{key}`", spec, name, real=False), dtype=complex)
    cplx = vals[vals.imag != 0]
    if cplx.size and not np.allclose(
        np.sort_complex(cplx), np.sort_complex(cplx.conj()), rtol=1e-12, atol=0
    ):
        raise ReferenceSpecError(
            f"{name} {_short(spec)}: complex `{key}` must come in conjugate pairs "
            "(real coefficients)."
        )
    return vals


def _check_keys(kw: dict[str, str], allowed: Sequence[str], form: str, spec: str, name: str):
    extra = sorted(set(kw) - set(allowed))
    if extra:
        raise ReferenceSpecError(
            f"{name} {_short(spec)}: unknown key(s) {', '.join(extra)} for {form!r} "
            f"(known: {', '.join(allowed)})."
        )


_FORMS = {
    "zpk": "zpk",
    "second-order": "second-order",
    "second_order": "second-order",
    "secondorder": "second-order",
    "2nd-order": "second-order",
    "first-order": "first-order",
    "first_order": "first-order",
    "firstorder": "first-order",
    "1st-order": "first-order",
}

_USAGE = (
    "expected 'NUM/DEN' (e.g. '[1]/[1, 2, 1]'), 'zpk zeros=[...] poles=[...] gain=K', "
    "'second-order wn=W zeta=Z' or 'first-order tau=TAU'"
)


def parse_transfer_function(
    spec: str, *, require_stable: bool = True, name: str = "reference"
) -> ct.TransferFunction:
    """Continuous transfer function from a text specification (no code is evaluated).

    Parameters
    ----------
    spec : str
        ``"NUM/DEN"`` coefficient lists, ``"zpk zeros=[..] poles=[..] gain=K"``,
        ``"second-order wn=W zeta=Z [gain=G]"`` or ``"first-order tau=TAU [gain=G]"``.
    require_stable : bool, optional
        Refuse poles with ``Re p >= 0`` (default True).
    name : str, optional
        What the model is, for the error messages.

    Returns
    -------
    control.TransferFunction
        Continuous (dt = 0), proper, with finite coefficients.

    Raises
    ------
    ReferenceSpecError
        The text cannot be read, or the model is improper, not finite, zero or
        (with `require_stable`) not stable.
    """
    if not isinstance(spec, str):
        raise TypeError(f"`spec` must be a string, got {type(spec).__name__}.")
    text = spec.strip()
    if not text:
        raise ReferenceSpecError(f"{name}: empty specification; {_USAGE}.")
    if len(text) > MAX_SPEC_LENGTH:
        raise ReferenceSpecError(
            f"{name}: specification longer than {MAX_SPEC_LENGTH} characters."
        )
    head, rest = [*re.split(r"\s+", text, maxsplit=1), ""][:2]
    form = _FORMS.get(head.lower())
    if form is None and "=" in head:
        raise ReferenceSpecError(f"{name} {_short(spec)}: missing the form name; {_USAGE}.")
    if form == "zpk":
        kw = _keywords(rest, spec, name)
        _check_keys(kw, ("zeros", "poles", "gain"), form, spec, name)
        if "poles" not in kw:
            raise ReferenceSpecError(f"{name} {_short(spec)}: `poles=` is missing.")
        z = _roots(kw, "zeros", spec, name)
        p = _roots(kw, "poles", spec, name)
        k = _scalar(kw, "gain", spec, name, default=1.0)
        num = k * np.real(np.poly(z)) if z.size else np.array([k])
        den = np.real(np.poly(p)) if p.size else np.array([1.0])
    elif form == "second-order":
        kw = _keywords(rest, spec, name)
        _check_keys(kw, ("wn", "zeta", "gain"), form, spec, name)
        wn = _scalar(kw, "wn", spec, name)
        zeta = _scalar(kw, "zeta", spec, name)
        k = _scalar(kw, "gain", spec, name, default=1.0)
        if wn <= 0:
            raise ReferenceSpecError(f"{name} {_short(spec)}: `wn` must be > 0 (rad/s).")
        num = np.array([k * wn**2])
        den = np.array([1.0, 2 * zeta * wn, wn**2])
    elif form == "first-order":
        kw = _keywords(rest, spec, name)
        _check_keys(kw, ("tau", "gain"), form, spec, name)
        tau = _scalar(kw, "tau", spec, name)
        k = _scalar(kw, "gain", spec, name, default=1.0)
        if tau <= 0:
            raise ReferenceSpecError(f"{name} {_short(spec)}: `tau` must be > 0 (s).")
        num = np.array([k])
        den = np.array([tau, 1.0])
    else:
        if text.count("/") != 1:
            raise ReferenceSpecError(f"{name} {_short(spec)}: cannot read it; {_USAGE}.")
        left, right = text.split("/")
        num = _coefficients(left, "numerator", spec, name)
        den = _coefficients(right, "denominator", spec, name)
    return _validated(num, den, spec, name, require_stable)


def _validated(
    num: NDArray, den: NDArray, spec: str, name: str, require_stable: bool
) -> ct.TransferFunction:
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise ReferenceSpecError(f"{name} {_short(spec)}: coefficients must be finite.")
    num = np.trim_zeros(num, "f")
    den = np.trim_zeros(den, "f")
    if den.size == 0:
        raise ReferenceSpecError(f"{name} {_short(spec)}: the denominator is zero.")
    if num.size == 0:
        raise ReferenceSpecError(f"{name} {_short(spec)}: the numerator is zero.")
    if num.size > den.size:
        raise ReferenceSpecError(
            f"{name} {_short(spec)}: not proper (numerator degree {num.size - 1} > "
            f"denominator degree {den.size - 1})."
        )
    poles = np.roots(den)
    if require_stable and poles.size and np.max(poles.real) >= 0:
        worst = poles[np.argmax(poles.real)]
        raise ReferenceSpecError(
            f"{name} {_short(spec)}: not stable (pole at {worst:.6g}; all poles need Re p < 0)."
        )
    return ct.tf(num, den)


def parse_reference(spec: str) -> ct.TransferFunction:
    """Reference model M(s) from a text specification: proper, stable, finite.

    Parameters
    ----------
    spec : str
        See :func:`parse_transfer_function`.

    Returns
    -------
    control.TransferFunction

    Raises
    ------
    ReferenceSpecError

    Examples
    --------
    >>> from hlddc_opt.io import parse_reference
    >>> M = parse_reference("second-order wn=1 zeta=1")
    >>> [float(c) for c in M.den[0][0]]
    [1.0, 2.0, 1.0]
    >>> parse_reference("1/1,2,1").den[0][0].tolist()
    [1.0, 2.0, 1.0]
    """
    return parse_transfer_function(spec, require_stable=True, name="reference")


def parse_plant(spec: str) -> ct.TransferFunction:
    """Plant model P(s) from a text specification: proper and finite, maybe unstable.

    Parameters
    ----------
    spec : str
        See :func:`parse_transfer_function`.

    Returns
    -------
    control.TransferFunction
    """
    return parse_transfer_function(spec, require_stable=False, name="plant model")
