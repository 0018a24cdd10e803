"""A discrete controller as a plain JSON document: all its forms, and back.

:func:`to_json` gives the document (a plain dict), :func:`write_json` writes it and
:func:`from_json` rebuilds the controller from it in any of its forms. The
document is strict JSON data under the toolbox's one policy (:mod:`hlddc_opt._json`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Literal

import control as ct
import numpy as np
from numpy.typing import NDArray

from .._json import jsonable, versions, write
from .._models import ss_matrices
from ._zpk import tf_coefficients, zpk
from .sos import SOSForm, _check_controller, difference_equation, to_sos

__all__ = ["JSON_FORMAT", "JSON_VERSION", "from_json", "to_json", "write_json"]

JSON_FORMAT = "hlddc_opt.controller"
JSON_VERSION = 1


def to_json(
    controller: ct.LTI,
    *,
    integrator_tol: float = 1e-9,
    name: str | None = None,
    metadata: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """All forms of a discrete controller as a plain, JSON-ready dict.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace
        Discrete-time, SISO, proper controller, dt = T.
    integrator_tol : float, optional
        Passed to :func:`hlddc_opt.export.to_sos`.
    name : str, optional
        A label stored in the document.
    metadata : dict, optional
        Extra entries stored under ``"metadata"``, as plain JSON data by
        :func:`hlddc_opt._json.jsonable` (arrays as lists, complex numbers as
        ``[re, im]``, NaN and infinities as None).

    Returns
    -------
    dict
        ``format``, ``version``, ``name``, ``dt``, ``convention``, ``source``
        (``"tf"`` or ``"ss"``), ``transfer_function`` (``num``, ``den`` in
        descending powers of z, as given), ``state_space`` (``A``, ``B``, ``C``,
        ``D``; for a state-space input only), ``zpk`` (``zeros``, ``poles`` as
        ``[re, im]`` pairs, ``gain``), ``sos`` (:meth:`SOSForm.to_dict`),
        ``difference_equation`` (``b``, ``a``). Plain lists and floats only; all
        finite.

    Examples
    --------
    >>> import json, hlddc_opt as ho
    >>> from hlddc_opt.export import from_json, to_json
    >>> K = ho.examples.dc_motor().hlddc_note
    >>> doc = json.loads(json.dumps(to_json(K)))
    >>> from_json(doc).num[0][0].tolist() == K.num[0][0].tolist()
    True
    """
    _check_controller(controller)
    if name is not None and not isinstance(name, str):
        raise TypeError(f"`name` must be a str or None, got {type(name).__name__}.")
    if metadata is not None and not isinstance(metadata, dict):
        raise TypeError(f"`metadata` must be a dict or None, got {type(metadata).__name__}.")
    form = to_sos(controller, integrator_tol=integrator_tol)
    zeros, poles, k = zpk(controller)
    b, a = difference_equation(controller)
    doc: dict[str, Any] = {
        "format": JSON_FORMAT,
        "version": JSON_VERSION,
        "generator": f"hlddc_opt {versions()['hlddc_opt']}",
        "name": name,
        "dt": float(controller.dt),
        "convention": (
            "u_k = K(z) e_k, e_k = r_k - y_k the control error read at instant k T; "
            "u_k is held (zero-order hold) until (k+1) T"
        ),
        "source": "tf" if isinstance(controller, ct.TransferFunction) else "ss",
        "transfer_function": _transfer_function(controller, b, a),
        "zpk": {"variable": "z", "zeros": zeros, "poles": poles, "gain": k},
        "sos": form.to_dict(),
        "difference_equation": {
            "variable": "z^-1",
            "equation": "u_k = sum_i b_i e_(k-i) - sum_(i>=1) a_i u_(k-i)",
            "b": b,
            "a": a,
        },
    }
    if isinstance(controller, ct.StateSpace):
        doc["state_space"] = dict(zip("ABCD", ss_matrices(controller), strict=True))
    if metadata is not None:
        doc["metadata"] = metadata
    return jsonable(doc)


def _transfer_function(controller: ct.LTI, b: NDArray, a: NDArray) -> dict[str, Any]:
    """The ``transfer_function`` entry: a TF's own coefficients, or those of ``(b, a)``."""
    tf = controller if isinstance(controller, ct.TransferFunction) else ct.tf(b, a, controller.dt)
    num, den = tf_coefficients(tf, "controller")
    return {"variable": "z", "num": num, "den": den}


def write_json(controller: ct.LTI, path: str | os.PathLike, **options: Any) -> Path:
    """Write :func:`to_json` of `controller` to `path` (UTF-8, indented); return the path.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace
        Discrete SISO controller.
    path : str or os.PathLike
        Output file.
    **options
        Keyword options of :func:`to_json`.

    Returns
    -------
    pathlib.Path
    """
    return write(path, to_json(controller, **options))


def _complex_array(pairs: Any, what: str) -> NDArray[np.complex128]:
    arr = np.asarray(pairs, dtype=float).reshape(-1, 2) if len(pairs) else np.zeros((0, 2))
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`source`: {what} must be finite.")
    return arr[:, 0] + 1j * arr[:, 1]


def _read(source: Any) -> dict[str, Any]:
    """The document of `source` (a dict or a path), checked for format, version and keys."""
    if isinstance(source, str | os.PathLike):
        doc = json.loads(Path(source).read_text(encoding="utf-8"))
    elif isinstance(source, dict):
        doc = source
    else:
        raise TypeError(f"`source` must be a dict or a path, got {type(source).__name__}.")
    if doc.get("format") != JSON_FORMAT:
        raise ValueError(
            f"`source` is not an {JSON_FORMAT} document (format={doc.get('format')!r})."
        )
    if int(doc.get("version", -1)) > JSON_VERSION:
        raise ValueError(f"`source` has version {doc.get('version')}, newer than {JSON_VERSION}.")
    missing = [k for k in ("dt", "transfer_function", "zpk", "sos") if k not in doc]
    if missing:
        raise ValueError(f"`source` lacks the key(s) {missing}.")
    return doc


def from_json(
    source: dict[str, Any] | str | os.PathLike,
    *,
    form: Literal["tf", "ss", "zpk", "sos"] | None = None,
) -> ct.TransferFunction | ct.StateSpace | SOSForm:
    """Controller from a :func:`to_json` document.

    Parameters
    ----------
    source : dict or str or os.PathLike
        The document, or the path of a file written by :func:`write_json`.
    form : {"tf", "ss", "zpk", "sos"}, optional
        What to rebuild: the transfer function (``"tf"``, coefficients as stored),
        the state space (``"ss"``, only for a state-space export), the transfer
        function from zeros, poles and gain (``"zpk"``) or the :class:`SOSForm`
        (``"sos"``). Default: the exported model's own type (``"tf"`` or ``"ss"``),
        identical to it.

    Returns
    -------
    control.TransferFunction or control.StateSpace or SOSForm
    """
    forms = ("tf", "ss", "zpk", "sos")
    if form is not None and form not in forms:
        raise ValueError(f"`form` must be one of {forms} or None, got {form!r}.")
    doc = _read(source)
    dt = float(doc["dt"])
    form = form or doc.get("source", "tf")
    if form == "sos":
        return SOSForm.from_dict(doc["sos"])
    if form == "ss":
        if "state_space" not in doc:
            raise ValueError("`form` = 'ss': `source` holds no state space (a TF export).")
        m = doc["state_space"]
        n = len(m["A"])
        A = np.asarray(m["A"], dtype=float).reshape(n, n)
        B = np.asarray(m["B"], dtype=float).reshape(n, 1)
        C = np.asarray(m["C"], dtype=float).reshape(1, n)
        return ct.ss(A, B, C, np.asarray(m["D"], dtype=float).reshape(1, 1), dt)
    if form == "zpk":
        z = _complex_array(doc["zpk"]["zeros"], "zeros")
        p = _complex_array(doc["zpk"]["poles"], "poles")
        k = float(doc["zpk"]["gain"])
        num = k * np.real(np.poly(z)) if z.size else np.array([k])
        den = np.real(np.poly(p)) if p.size else np.ones(1)
        return ct.tf(num, den, dt)
    tf = doc["transfer_function"]
    return ct.tf(np.asarray(tf["num"], dtype=float), np.asarray(tf["den"], dtype=float), dt)
