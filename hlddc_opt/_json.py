"""The one plain-data/JSON policy of the toolbox (private).

Every result object offers ``to_dict()``; :func:`jsonable` turns anything the
toolbox produces into strict JSON data (no NaN or Infinity: ``null``; complex
numbers as ``[re, im]``; arrays as lists), and :func:`dumps` / :func:`write`
serialise it with ``allow_nan=False`` so that a policy breach fails loudly.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import control as ct
import numpy as np

from .data import FrequencyData

__all__ = ["VERSION_PACKAGES", "PlainData", "dumps", "jsonable", "versions", "write"]

#: Python distributions whose versions a report or a benchmark records.
VERSION_PACKAGES = (
    "hlddc_opt",
    "numpy",
    "scipy",
    "control",
    "cvxpy",
    "casadi",
    "clarabel",
    "matplotlib",
)


def _num_den(k: ct.LTI) -> tuple[np.ndarray, np.ndarray]:
    tf = k if isinstance(k, ct.TransferFunction) else ct.tf(k)
    return (
        np.atleast_1d(np.asarray(tf.num[0][0], dtype=float)),
        np.atleast_1d(np.asarray(tf.den[0][0], dtype=float)),
    )


def jsonable(x: Any, _depth: int = 0) -> Any:
    """Strict-JSON version of `x`: NaN/inf → None, complex → [re, im], arrays → lists.

    Objects with a ``to_dict()`` method are converted through it; other
    dataclasses and ``SimpleNamespace`` objects become dicts of their public
    fields (models and frequency data inside them are left out); SISO
    python-control models become ``{"num", "den", "dt"}``; anything else unknown
    becomes its ``str``.

    Parameters
    ----------
    x : object
        Anything the toolbox produces.

    Returns
    -------
    object
        Plain ``dict``/``list``/``str``/``int``/``float``/``bool``/``None`` data.

    Examples
    --------
    >>> import numpy as np
    >>> from hlddc_opt._json import jsonable
    >>> jsonable({"a": np.array([1.0, np.nan]), "z": 1 + 2j, "inf": float("inf")})
    {'a': [1.0, None], 'z': [1.0, 2.0], 'inf': None}
    """
    if _depth > 40:
        return str(x)
    d = _depth + 1
    if x is None or isinstance(x, bool | str):
        return x
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, complex | np.complexfloating):
        return [jsonable(float(x.real)), jsonable(float(x.imag))]
    if isinstance(x, np.ndarray):
        return [jsonable(v, d) for v in x.tolist()]
    if isinstance(x, Path):
        return str(x)
    if isinstance(x, Mapping):
        return {str(k): jsonable(v, d) for k, v in x.items()}
    if isinstance(x, list | tuple | set | frozenset):
        return [jsonable(v, d) for v in x]
    if isinstance(x, ct.TransferFunction | ct.StateSpace):
        if x.ninputs == 1 and x.noutputs == 1:
            num, den = _num_den(x)
            return {"num": jsonable(num), "den": jsonable(den), "dt": jsonable(x.dt)}
        return str(x)
    to_dict = getattr(x, "to_dict", None)
    if callable(to_dict) and not isinstance(x, type):
        return jsonable(to_dict(), d)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        items = {f.name: getattr(x, f.name) for f in dataclasses.fields(x)}
    elif isinstance(x, SimpleNamespace):
        items = vars(x)
    else:
        return str(x)
    return {
        k: jsonable(v, d)
        for k, v in items.items()
        if not k.startswith("_") and not isinstance(v, ct.LTI | FrequencyData)
    }


def dumps(x: Any, *, indent: int | None = 2) -> str:
    """:func:`jsonable` of `x` as strict JSON text (``allow_nan=False``).

    Parameters
    ----------
    x : object
        Anything :func:`jsonable` accepts.
    indent : int or None, optional
        Indentation (default 2).

    Returns
    -------
    str
    """
    return json.dumps(jsonable(x), indent=indent, allow_nan=False)


def write(path: str | os.PathLike, x: Any) -> Path:
    """Write :func:`dumps` of `x` to `path` (UTF-8, newline at the end); return the path.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; its directory must exist.
    x : object
        Anything :func:`jsonable` accepts.

    Returns
    -------
    pathlib.Path
    """
    out = Path(path)
    out.write_text(dumps(x) + "\n", encoding="utf-8")
    return out


def versions() -> dict[str, str | None]:
    """Versions of Python, the platform and the packages of :data:`VERSION_PACKAGES`.

    Returns
    -------
    dict of str to str or None
        ``None`` for a package that is not installed. Read from the installed
        distributions' metadata: nothing is imported.
    """
    out: dict[str, str | None] = {
        "python": platform.python_version(),
        "platform": platform.platform(),
    }
    for name in VERSION_PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


class PlainData:
    """Mixin of the result dataclasses: :meth:`to_dict` as plain data.

    Every public field through :func:`jsonable`: arrays as lists, complex numbers as
    ``[re, im]``, SISO models as ``{"num", "den", "dt"}``, nested results through their
    own ``to_dict()``; the fields named in ``_plain_skip`` (bulky per-frequency arrays a
    summary does without) are left out.
    """

    _plain_skip: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """The result as plain, JSON-serialisable data.

        Returns
        -------
        dict
        """
        return {
            f.name: jsonable(getattr(self, f.name))
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
            if not f.name.startswith("_") and f.name not in self._plain_skip
        }
