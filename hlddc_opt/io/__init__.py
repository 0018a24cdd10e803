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

import os

from ..data import FrequencyData
from ._common import Units, _check_units, _magic
from ._csv_files import _read_csv, write_frequency_data_csv
from ._mat_files import _is_mat, _read_mat
from ._npz_files import _read_npz, write_frequency_data_npz
from ._series import TimeSeries, read_time_series

__all__ = [
    "TimeSeries",
    "read_frequency_data",
    "read_time_series",
    "write_frequency_data_csv",
    "write_frequency_data_npz",
]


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
    magic = _magic(p)
    if p.lower().endswith(".npz") or magic == b"PK\x03\x04":
        return _read_npz(p, u)
    if _is_mat(p, magic):
        return _read_mat(p, u)
    return _read_csv(p, u)
