"""A discrete controller as plain files: a JSON document of all its forms, an SOS table.

:func:`to_json` gives the document (a plain dict), :func:`write_json` writes it and
:func:`from_json` rebuilds the controller from it in any of its forms. The
document is strict JSON data under the toolbox's one policy (:mod:`hlddc_opt._json`).

Integrity
---------
The document holds one controller several times: its transfer function, its
zeros, poles and gain, its second-order sections, its difference equation (and
its state space, for a state-space export). :func:`from_json` refuses a document
whose forms do not describe one controller, whatever form is asked for: each
form is evaluated on :data:`CHECK_POINTS` points of the unit circle and every
pair must agree within :data:`CONSISTENCY_RTOL` times the evaluation's own
condition number (below). A numerator multiplied by 10, a pole moved, a
truncated file, non-finite coefficients, a bad ``dt``, an unknown format or
version are each a ``ValueError`` naming the file (or ``source``) and the entry.

MIMO controllers
----------------
Second-order sections, zeros and poles, difference equations are SISO forms: a
p × m controller is exported as its state space only, ``x_{k+1} = A x_k + B e_k``,
``u_k = C x_k + D e_k`` (the same format and version, with a ``shape`` entry and no
``transfer_function``, ``zpk``, ``sos`` and ``difference_equation``). Its second
form, for the integrity check, is its frequency response ``K(e^{jθ})`` stored at
:data:`MIMO_CHECK_THETA`: :func:`from_json` refuses a document whose matrices do
not have the shapes ``A (n, n)``, ``B (n, m)``, ``C (p, n)``, ``D (p, m)`` of its
``shape`` ``[p, m]``, are not finite, or no longer give that response, within
``CONSISTENCY_RTOL · (|C| |RB| + |CR| |B| + |CR| |A| |RB| + |D|)`` entry by entry
(absolute values, ``R = (zI − A)⁻¹``: the first-order change of ``K(z)`` under
relative changes of ``CONSISTENCY_RTOL`` in every matrix entry).

The tolerance at a point ``z`` on the unit circle is, with ``N(z)/D(z)`` the stored
transfer function, ``‖N‖₁ = Σ|n_k|`` and ``‖D‖₁ = Σ|d_k|``,
``CONSISTENCY_RTOL · (‖N‖₁ + |K(z)| ‖D‖₁)/|D(z)|``: the first-order change of
``K(z)`` under relative changes of ``CONSISTENCY_RTOL`` in every coefficient, so
that a well-conditioned controller is held to about ``1e-9`` relative and an
ill-conditioned one (poles clustered near ``z = 1``) to what its coefficients can
fix. The pole the SOS form sets to exactly 1 (the integrator, within the
``integrator_tol`` recorded in the ``sos`` entry) adds its own, exact difference
``|K(z)| |p − 1|/|z − 1|``.

:func:`write_sos_csv` writes the second-order sections as a small CSV table
(``b0,b1,b2,a0,a1,a2`` per row, the gain, ``dt`` and the difference equation in
``#`` comment lines): ``numpy.loadtxt(path, delimiter=",")`` reads the sections,
:func:`read_sos_csv` the whole :class:`~hlddc_opt.export.SOSForm`.
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path
from typing import Any, Literal

import control as ct
import numpy as np
from numpy.typing import NDArray

from .._json import jsonable, versions, write
from .._models import ss_matrices
from ..realization import state_space_response
from ._ss import check_response, is_mimo, matrix, mimo_matrices
from ._zpk import tf_coefficients, zpk
from .sos import SOSForm, _as_sos, _check_controller, difference_equation, to_sos

__all__ = [
    "CHECK_POINTS",
    "CONSISTENCY_RTOL",
    "JSON_FORMAT",
    "JSON_VERSION",
    "MIMO_CHECK_THETA",
    "from_json",
    "read_sos_csv",
    "to_json",
    "write_json",
    "write_sos_csv",
]

JSON_FORMAT = "hlddc_opt.controller"
JSON_VERSION = 1
#: Relative coefficient accuracy to which the forms of a document must agree.
CONSISTENCY_RTOL = 1e-9
#: Points ``e^{jθ}``, ``θ = π k/64`` (k = 1 … 64), on which the forms are compared.
CHECK_POINTS = np.exp(1j * np.pi * np.arange(1, 65) / 64)
#: Angles ``θ = π k/8`` (k = 1 … 8) at which a MIMO document stores ``K(e^{jθ})``.
MIMO_CHECK_THETA = np.pi * np.arange(1, 9) / 8
_CONVENTION = (
    "u_k = K(z) e_k, e_k = r_k - y_k the control error read at instant k T; "
    "u_k is held (zero-order hold) until (k+1) T"
)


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
        Discrete-time, proper controller, dt = T: SISO, or p × m (then exported
        as its state space only, see the module documentation).
    integrator_tol : float, optional
        Passed to :func:`hlddc_opt.export.to_sos` (SISO).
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
        ``[re, im]`` pairs, ``gain``), ``sos`` (:meth:`SOSForm.to_dict` and the
        ``integrator_tol`` used), ``difference_equation`` (``b``, ``a``). Plain
        lists and floats only; all finite. A MIMO document has ``shape``
        (``[p, m]``), ``state_space`` and ``response`` (``theta``, ``re``, ``im``;
        ``K(e^{jθ})`` with shape (8, p, m)) in place of the SISO forms.

    Examples
    --------
    >>> import json, hlddc_opt as ho
    >>> from hlddc_opt.export import from_json, to_json
    >>> K = ho.examples.dc_motor().hlddc_note
    >>> doc = json.loads(json.dumps(to_json(K)))
    >>> from_json(doc).num[0][0].tolist() == K.num[0][0].tolist()
    True

    A 2 × 2 controller (two discrete PI channels) is exported as its state space:

    >>> import control as ct
    >>> pi = ct.ss(ct.tf([1.2, -1.0], [1, -1], 0.5))
    >>> doc = json.loads(json.dumps(to_json(ct.append(pi, pi), name="pi")))
    >>> doc["shape"], from_json(doc).nstates
    ([2, 2], 2)
    """
    if name is not None and not isinstance(name, str):
        raise TypeError(f"`name` must be a str or None, got {type(name).__name__}.")
    if metadata is not None and not isinstance(metadata, dict):
        raise TypeError(f"`metadata` must be a dict or None, got {type(metadata).__name__}.")
    if is_mimo(controller):
        return _mimo_document(controller, name, metadata)
    _check_controller(controller)
    form = to_sos(controller, integrator_tol=integrator_tol)
    zeros, poles, k = zpk(controller)
    b, a = difference_equation(controller)
    doc: dict[str, Any] = {
        **_head(controller, name),
        "convention": _CONVENTION,
        "source": "tf" if isinstance(controller, ct.TransferFunction) else "ss",
        "transfer_function": _transfer_function(controller, b, a),
        "zpk": {"variable": "z", "zeros": zeros, "poles": poles, "gain": k},
        "sos": {**form.to_dict(), "integrator_tol": float(integrator_tol)},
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


def _head(controller: ct.LTI, name: str | None) -> dict[str, Any]:
    """The first entries of every document: format, version, generator, name, dt."""
    return {
        "format": JSON_FORMAT,
        "version": JSON_VERSION,
        "generator": f"hlddc_opt {versions()['hlddc_opt']}",
        "name": name,
        "dt": float(controller.dt),
    }


def _mimo_document(
    controller: ct.LTI, name: str | None, metadata: dict[str, Any] | None
) -> dict[str, Any]:
    """The document of a p × m controller: its state space and its check response."""
    A, B, C, D = mimo_matrices(controller)
    h = state_space_response(A, B, C, D, np.exp(1j * MIMO_CHECK_THETA))  # (p, m, 8)
    if not np.all(np.isfinite(h)):
        raise ValueError(
            "`controller` has a pole on the unit circle at a check point z = e^(j pi k/8) "
            "(MIMO_CHECK_THETA): its response there is infinite."
        )
    doc: dict[str, Any] = {
        **_head(controller, name),
        "convention": _CONVENTION.replace("u_k = K(z) e_k", "u_k = K(z) e_k (vectors)"),
        "source": "ss",
        "shape": [int(D.shape[0]), int(D.shape[1])],
        "state_space": {
            "equations": "x_(k+1) = A x_k + B e_k, u_k = C x_k + D e_k",
            **dict(zip("ABCD", (A, B, C, D), strict=True)),
        },
        "response": {
            "variable": "z = exp(j theta)",
            "theta": MIMO_CHECK_THETA,
            "re": np.moveaxis(h.real, -1, 0),
            "im": np.moveaxis(h.imag, -1, 0),
        },
    }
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
        Discrete controller, SISO or p × m (state space only).
    path : str or os.PathLike
        Output file.
    **options
        Keyword options of :func:`to_json`.

    Returns
    -------
    pathlib.Path
    """
    return write(path, to_json(controller, **options))


# ======================================================================== reading
def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _load(source: Any) -> tuple[dict[str, Any], str]:
    """The document of `source` (a dict or a path) and how messages name it."""
    if isinstance(source, dict):
        return source, "`source`"
    if not isinstance(source, str | os.PathLike):
        raise TypeError(f"`source` must be a dict or a path, got {type(source).__name__}.")
    where = os.fspath(source)
    try:
        text = Path(source).read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ValueError(
            f"{where}: not a UTF-8 text file, so not a controller document."
        ) from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(
            f"{where}: not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno}): "
            "the file is truncated or corrupt; export the controller again (write_json)."
        ) from None
    if not isinstance(doc, dict):
        raise ValueError(f"{where}: a JSON object is expected, got a JSON {type(doc).__name__}.")
    return doc, where


def _check_header(doc: dict[str, Any], where: str) -> float:
    """Format, version, keys and ``dt`` of a document; returns ``dt``."""
    if doc.get("format") != JSON_FORMAT:
        raise ValueError(
            f"{where}: not an {JSON_FORMAT} document (format={doc.get('format')!r}); "
            "write it with hlddc_opt.export.write_json."
        )
    v = doc.get("version")
    if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= JSON_VERSION:
        raise ValueError(
            f"{where}: unknown version {v!r} of the {JSON_FORMAT} format; this hlddc_opt "
            f"reads version {JSON_VERSION} (a newer file needs a newer hlddc_opt)."
        )
    keys = _MIMO_KEYS if "shape" in doc else ("dt", "transfer_function", "zpk", "sos")
    missing = [k for k in keys if k not in doc]
    if missing:
        raise ValueError(f"{where}: the document lacks the key(s) {missing}.")
    if doc.get("source", "tf") not in ("tf", "ss"):
        raise ValueError(f"{where}: `source` must be 'tf' or 'ss', got {doc.get('source')!r}.")
    return _number(doc["dt"], "dt", where, positive=True)


def _number(value: Any, entry: str, where: str, *, positive: bool = False) -> float:
    what = "a positive, finite number" if positive else "a finite number"
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{where}: `{entry}` must be {what}, got {value!r}.")
    x = float(value)
    if not math.isfinite(x) or (positive and x <= 0):
        raise ValueError(f"{where}: `{entry}` must be {what}, got {value!r}.")
    return x


def _array(value: Any, entry: str, where: str, ndim: int) -> NDArray[np.float64]:
    """A finite float array with `ndim` dimensions (JSON null and NaN are refused)."""
    try:
        arr = np.asarray(value, dtype=float)  # a null becomes NaN, refused below
    except (TypeError, ValueError):
        raise ValueError(f"{where}: `{entry}` must be an array of numbers.") from None
    if arr.size == 0:
        return arr.reshape((0,) * ndim)
    if arr.ndim != ndim:
        raise ValueError(f"{where}: `{entry}` must have {ndim} dimension(s), got {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{where}: `{entry}` has non-finite values (NaN, infinity or null).")
    return arr


def _roots(value: Any, entry: str, where: str) -> NDArray[np.complex128]:
    arr = _array(value, entry, where, 2)
    if arr.size and arr.shape[1] != 2:
        raise ValueError(f"{where}: `{entry}` must be a list of [re, im] pairs.")
    return arr[:, 0] + 1j * arr[:, 1] if arr.size else np.zeros(0, complex)


def _entry(doc: dict[str, Any], key: str, where: str, keys: tuple[str, ...]) -> dict[str, Any]:
    e = doc[key]
    if not isinstance(e, dict):
        raise ValueError(f"{where}: `{key}` must be a JSON object, got {type(e).__name__}.")
    missing = [k for k in keys if k not in e]
    if missing:
        raise ValueError(f"{where}: `{key}` lacks the key(s) {missing}.")
    return e


class _Forms:
    """The forms of one document, parsed and checked one by one."""

    def __init__(self, doc: dict[str, Any], where: str, dt: float) -> None:
        tf = _entry(doc, "transfer_function", where, ("num", "den"))
        self.num = _array(tf["num"], "transfer_function.num", where, 1)
        self.den = _array(tf["den"], "transfer_function.den", where, 1)
        if not np.any(self.den):
            raise ValueError(f"{where}: `transfer_function.den` is zero.")
        if np.trim_zeros(self.num, "f").size > np.trim_zeros(self.den, "f").size:
            raise ValueError(f"{where}: `transfer_function` is improper (not causal).")
        z = _entry(doc, "zpk", where, ("zeros", "poles", "gain"))
        self.zeros = _roots(z["zeros"], "zpk.zeros", where)
        self.poles = _roots(z["poles"], "zpk.poles", where)
        self.gain = _number(z["gain"], "zpk.gain", where)
        s = _entry(doc, "sos", where, ("sections", "gain", "dt"))
        try:
            self.sos = SOSForm.from_dict(s)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{where}: `sos`: {_one_line(exc)}") from None
        if self.sos.dt != dt:
            raise ValueError(f"{where}: `sos.dt` = {self.sos.dt!r} differs from `dt` = {dt!r}.")
        self.integrator_tol = _number(s.get("integrator_tol", 1e-9), "sos.integrator_tol", where)
        self.ba = None
        if "difference_equation" in doc:
            d = _entry(doc, "difference_equation", where, ("b", "a"))
            b = _array(d["b"], "difference_equation.b", where, 1)
            a = _array(d["a"], "difference_equation.a", where, 1)
            if a.size == 0 or a[0] == 0:
                raise ValueError(f"{where}: `difference_equation.a` must start with a0 != 0.")
            self.ba = (b, a)
        self.ss = None
        if "state_space" in doc:
            self.ss = self._state_space(_entry(doc, "state_space", where, tuple("ABCD")), where)
        elif doc.get("source") == "ss":
            raise ValueError(f"{where}: `source` is 'ss' but there is no `state_space` entry.")

    @staticmethod
    def _state_space(m: dict[str, Any], where: str) -> tuple[NDArray, ...]:
        A, B, C, D = (_array(m[k], f"state_space.{k}", where, 2) for k in "ABCD")
        n = A.shape[0]
        if A.shape != (n, n) or B.shape != (n, 1) or C.shape != (1, n) or D.shape != (1, 1):
            raise ValueError(
                f"{where}: `state_space` shapes do not fit a SISO model: A {A.shape}, "
                f"B {B.shape}, C {C.shape}, D {D.shape}."
            )
        return A, B, C, D

    def responses(self, z: NDArray[np.complex128]) -> dict[str, NDArray[np.complex128]]:
        """Each form evaluated at the points `z`."""
        with np.errstate(all="ignore"):
            out = {
                "transfer_function": np.polyval(self.num, z) / np.polyval(self.den, z),
                "zpk": self.gain
                * np.prod(z[:, None] - self.zeros[None, :], axis=1)
                / np.prod(z[:, None] - self.poles[None, :], axis=1),
                "sos": self.sos(z),
            }
            if self.ba is not None:
                b, a = self.ba
                out["difference_equation"] = np.polyval(b[::-1], 1 / z) / np.polyval(
                    a[::-1], 1 / z
                )
            if self.ss is not None:
                A, B, C, D = self.ss
                h = np.full(z.shape, D[0, 0], dtype=complex)
                if A.size:
                    x = np.linalg.solve(z[:, None, None] * np.eye(A.shape[0]) - A, B)
                    h = h + (C @ x)[:, 0, 0]
                out["state_space"] = h
        return out

    def tolerances(self, z: NDArray[np.complex128]) -> tuple[NDArray, NDArray, NDArray]:
        """Per point: the coefficient tolerance, the integrator-snap term, the points kept."""
        n_z, d_z = np.polyval(self.num, z), np.polyval(self.den, z)
        d1 = np.sum(np.abs(self.den))
        keep = np.abs(d_z) > 1e-6 * d1  # not on a pole of the unit circle
        with np.errstate(all="ignore"):
            k = np.abs(n_z / d_z)
            tol = CONSISTENCY_RTOL * (np.sum(np.abs(self.num)) + k * d1) / np.abs(d_z)
            snap = np.zeros(z.shape)
            if self.sos.integrator_section is not None and self.poles.size:
                delta = float(np.min(np.abs(self.poles - 1.0)))
                if delta <= self.integrator_tol:
                    snap = k * delta / np.abs(z - 1.0)
        return tol, snap, keep


_MIMO_KEYS = ("dt", "shape", "state_space", "response")


def _mimo_forms(doc: dict[str, Any], where: str) -> tuple[NDArray, ...]:
    """The state space of a MIMO document, its shapes and its stored response checked."""
    shape = doc["shape"]
    if (
        not isinstance(shape, list)
        or len(shape) != 2
        or not all(isinstance(x, int) and not isinstance(x, bool) and x >= 1 for x in shape)
    ):
        raise ValueError(f"{where}: `shape` must be [p, m], two positive integers, got {shape!r}.")
    p, m = shape
    ss = _entry(doc, "state_space", where, tuple("ABCD"))
    a = ss["A"]
    n = len(a) if isinstance(a, list) else -1
    if n < 0:
        raise ValueError(f"{where}: `state_space.A` must be a square matrix (a list of rows).")
    dims = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}
    A, B, C, D = (matrix(ss[k], f"state_space.{k}", where, dims[k]) for k in "ABCD")
    r = _entry(doc, "response", where, ("theta", "re", "im"))
    theta = _array(r["theta"], "response.theta", where, 1)
    k = theta.size
    re_, im_ = (_array(r[x], f"response.{x}", where, 3) for x in ("re", "im"))
    if k == 0 or re_.shape != (k, p, m) or im_.shape != (k, p, m):
        raise ValueError(
            f"{where}: `response.re` and `response.im` must have shape ({k}, {p}, {m}) "
            f"(theta, outputs, inputs), got {re_.shape} and {im_.shape}."
        )
    stored = np.moveaxis(re_ + 1j * im_, 0, -1)
    check_response((A, B, C, D), theta, stored, where, CONSISTENCY_RTOL)
    return A, B, C, D


def _check_consistency(forms: _Forms, where: str) -> None:
    """Refuse a document whose forms do not describe one controller (module docstring)."""
    z = CHECK_POINTS
    resp = forms.responses(z)
    tol, snap, keep = forms.tolerances(z)
    names = list(resp)

    def excess(a: str, b: str) -> tuple[float, int]:
        t = 2 * tol + (snap if "sos" in (a, b) else 0.0)
        with np.errstate(invalid="ignore"):
            r = np.where(keep, np.abs(resp[a] - resp[b]) / t, 0.0)
        r = np.where(np.isnan(r), np.inf, r)
        i = int(np.argmax(r))
        return float(r[i]), i

    clusters: list[list[str]] = []
    for name in names:
        for c in clusters:
            if all(excess(name, other)[0] <= 1.0 for other in c):
                c.append(name)
                break
        else:
            clusters.append([name])
    if len(clusters) == 1:
        return
    clusters.sort(key=len, reverse=True)
    ratio, i = max(excess(a, b) for a in clusters[0] for b in clusters[1])
    if len(clusters) == 2 and len(clusters[1]) < len(clusters[0]):
        verb = "disagrees" if len(clusters[1]) == 1 else "disagree"
        what = f"{', '.join(clusters[1])} {verb} with {', '.join(clusters[0])}"
        if len(clusters[0]) > 1:
            what += " (which agree with each other)"
    else:
        what = " vs ".join("{" + ", ".join(c) + "}" for c in clusters)
    raise ValueError(
        f"{where}: the forms of the controller disagree: {what}; at z = e^(j{np.angle(z[i]):.3g})"
        f" the difference is {ratio:.3g} times the tolerance (CONSISTENCY_RTOL = "
        f"{CONSISTENCY_RTOL:g}). The document was edited or corrupted: export the controller "
        "again (write_json)."
    )


def from_json(
    source: dict[str, Any] | str | os.PathLike,
    *,
    form: Literal["tf", "ss", "zpk", "sos"] | None = None,
) -> ct.TransferFunction | ct.StateSpace | SOSForm:
    """Controller from a :func:`to_json` document, its forms checked against each other.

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

    Raises
    ------
    ValueError
        Naming the file (or ``source``) and the entry: not JSON (a truncated
        file), another format, an unknown version, a missing key, a ``dt`` that is
        not a positive number, non-finite or malformed coefficients, or forms that
        describe different controllers (checked whatever `form` is; see the module
        documentation for the tolerance).

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> from hlddc_opt.export import from_json, to_json
    >>> doc = to_json(ho.examples.dc_motor().hlddc_note)
    >>> doc["transfer_function"]["num"] = [42.44, 39.45, 2.366]  # tampered: 10 x K
    >>> from_json(doc)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: `source`: the forms of the controller disagree: transfer_function ...
    """
    forms_ = ("tf", "ss", "zpk", "sos")
    if form is not None and form not in forms_:
        raise ValueError(f"`form` must be one of {forms_} or None, got {form!r}.")
    doc, where = _load(source)
    dt = _check_header(doc, where)
    if "shape" in doc:
        quad = _mimo_forms(doc, where)
        if form not in (None, "ss"):
            p, m = doc["shape"]
            raise ValueError(
                f"`form` = {form!r}: {where} is a {p}x{m} controller, exported as its state "
                "space only (form 'ss' or None)."
            )
        return ct.ss(*quad, dt)
    forms = _Forms(doc, where, dt)
    _check_consistency(forms, where)
    form = form or doc.get("source", "tf")
    if form == "sos":
        return forms.sos
    if form == "ss":
        if forms.ss is None:
            raise ValueError(f"`form` = 'ss': {where} holds no state space (a TF export).")
        return ct.ss(*forms.ss, dt)
    if form == "zpk":
        z, p, k = forms.zeros, forms.poles, forms.gain
        num = k * np.real(np.poly(z)) if z.size else np.array([k])
        den = np.real(np.poly(p)) if p.size else np.ones(1)
        return ct.tf(num, den, dt)
    return ct.tf(forms.num, forms.den, dt)


# =================================================================== SOS table
_SOS_HEADER = "b0,b1,b2,a0,a1,a2"
_SOS_FIELD = re.compile(r"^#\s*(gain|dt|integrator_section)\s*=\s*(\S+)(?:\s.*)?$")


def _csv_numbers(values: NDArray) -> str:
    return ", ".join(f"{float(v):.17g}" for v in values)


def write_sos_csv(
    controller: ct.LTI | SOSForm, path: str | os.PathLike, *, integrator_tol: float = 1e-9
) -> Path:
    """Write the second-order sections as a CSV table with ``#`` comment lines.

    One row ``b0,b1,b2,a0,a1,a2`` per section (17 significant digits, exact), read
    by ``numpy.loadtxt(path, delimiter=",", ndmin=2)``; the comment lines give the
    structure, the gain (applied at the input of the cascade, as in the C code of
    :func:`hlddc_opt.export.to_c`), ``dt``, the integrator's section and the
    difference equation ``b``, ``a`` (that of the controller's own coefficients,
    :func:`hlddc_opt.export.difference_equation`). :func:`read_sos_csv` reads it back.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace or SOSForm
        Discrete SISO controller (converted by :func:`hlddc_opt.export.to_sos`).
    path : str or os.PathLike
        Output file.
    integrator_tol : float, optional
        Passed to :func:`hlddc_opt.export.to_sos`.

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import os, tempfile, numpy as np, hlddc_opt as ho
    >>> from hlddc_opt.export import read_sos_csv, to_sos, write_sos_csv
    >>> K = ho.examples.dc_motor().hlddc_note
    >>> path = write_sos_csv(K, os.path.join(tempfile.mkdtemp(), "k_sos.csv"))
    >>> np.loadtxt(path, delimiter=",", ndmin=2).shape
    (2, 6)
    >>> bool(np.array_equal(read_sos_csv(path).sections, to_sos(K).sections))
    True
    """
    form = _as_sos(controller, integrator_tol)
    own = not isinstance(controller, SOSForm)
    b, a = difference_equation(controller) if own else form.difference_equation()
    i = form.integrator_section
    lines = [
        f"# hlddc_opt controller: second-order sections in q = z^-1, dt = {form.dt:g} s",
        "# K(z) = gain * prod_i (b0 + b1 q + b2 q^2)/(a0 + a1 q + a2 q^2), one row per section,",
        "# each run in direct form II transposed, the gain at the input of the cascade;",
        "# u_k = K(z) e_k with e_k = r_k - y_k, u_k held until the next instant.",
        f"# gain = {form.gain:.17g}",
        f"# dt = {form.dt:.17g}",
        f"# integrator_section = {'none' if i is None else i}"
        + ("" if i is None else "  (row index from 0; its pole is exactly z = 1)"),
        "# difference equation u_k = sum_i b_i e_(k-i) - sum_(i>=1) a_i u_(k-i):",
        f"#   b = {_csv_numbers(b)}",
        f"#   a = {_csv_numbers(a)}",
        f"# {_SOS_HEADER}",
        *(",".join(f"{float(c):.17g}" for c in row) for row in form.sections),
    ]
    out = Path(path)
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return out


def read_sos_csv(path: str | os.PathLike) -> SOSForm:
    """The :class:`SOSForm` of a file written by :func:`write_sos_csv`.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file.

    Returns
    -------
    SOSForm

    Raises
    ------
    ValueError
        Naming the file, when a field (``gain``, ``dt``) is missing or the rows
        are not sections.
    """
    where = os.fspath(path)
    text = Path(path).read_text(encoding="utf-8")
    fields = {}
    for line in text.splitlines():
        m = _SOS_FIELD.match(line.strip())
        if m:
            fields[m.group(1)] = m.group(2)
    missing = [k for k in ("gain", "dt", "integrator_section") if k not in fields]
    if missing:
        raise ValueError(f"{where}: no '# {missing[0]} = ...' line: not an SOS table.")
    try:
        rows = np.loadtxt(path, delimiter=",", ndmin=2, comments="#")
        i = fields["integrator_section"]
        return SOSForm(
            rows, float(fields["gain"]), float(fields["dt"]), None if i == "none" else int(i)
        )
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: not an SOS table ({_one_line(exc)}).") from None
