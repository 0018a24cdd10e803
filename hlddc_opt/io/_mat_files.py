"""MAT-file frequency data (v4 to v7 through :func:`scipy.io.loadmat`; v7.3 refused with the fix).

The variables as MATLAB saves them, at the top level or as the fields of one struct,
matched without case (the names and units are described in :mod:`hlddc_opt.io`);
:func:`_loadmat` is also the reader of MAT time series (:mod:`hlddc_opt.io._series`).
"""

from __future__ import annotations

import os
import struct
import zlib

import numpy as np
from numpy.typing import NDArray

from ..data import FrequencyData
from ..exceptions import DataFileError
from ._common import _build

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
