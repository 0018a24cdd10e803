"""NPZ frequency data: arrays ``omega`` (or ``freq_hz``), ``response`` and ``std``.

Read with ``allow_pickle=False`` so that a hostile file cannot run code; written by
:func:`write_frequency_data_npz` (re-exported by :mod:`hlddc_opt.io`, which
describes the format).
"""

from __future__ import annotations

import os
import zipfile

import numpy as np
from numpy.typing import NDArray

from ..data import FrequencyData
from ..exceptions import DataFileError
from ._common import _build, _continuous

__all__ = ["write_frequency_data_npz"]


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
