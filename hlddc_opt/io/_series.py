"""Time series of experiments: :class:`TimeSeries`, :func:`read_time_series`.

CSV columns (the separators of the frequency-data reader) or the numeric variables
of a MAT-file, with the sampling period from a uniform time column or ``Ts``; the
input of :func:`hlddc_opt.estimate_frequency_data` (``hlddc estimate``).
:mod:`hlddc_opt.io` re-exports both names.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..exceptions import DataFileError
from ._common import _magic, _read_text
from ._csv_files import _ANNOT, _DECIMAL_COMMA, _DECIMAL_COMMA_FIX, _scan
from ._mat_files import _is_mat, _loadmat

__all__ = ["TimeSeries", "read_time_series"]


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
    magic = _magic(p)
    if _is_mat(p, magic):
        return _series_mat(p)
    return _series_csv(p)
