"""Model specifications given as text: continuous transfer functions, never evaluated.

:func:`parse_reference` (and :func:`parse_plant`) read a continuous transfer
function from a short text; literal lists are read with :func:`ast.literal_eval`
and checked to contain numbers only, nothing is ever evaluated as code:

* ``"[1]/[1, 2, 1]"`` or ``"1/1,2,1"``: numerator and denominator coefficients,
  highest power of s first;
* ``"zpk zeros=[] poles=[-1, -1] gain=1"``: zeros, poles (complex as
  ``-1+2j``, in conjugate pairs) and gain;
* ``"second-order wn=1 zeta=0.7"``: ``gain wn²/(s² + 2ζ wn s + wn²)``;
* ``"first-order tau=0.5"``: ``gain/(τ s + 1)``; ``gain=`` is optional (1).

A square p × p model (MIMO) is written with its entries in one of these forms:

* ``"diag(S1; S2; ...)"``: the entries Si on the diagonal, zeros elsewhere;
  ``"diag(S)"`` with one entry is S on every channel of the data's p × p shape
  (``size``), e.g. ``"diag(second-order wn=0.1 zeta=1)"``;
* ``"matrix(S11; S12 | S21; S22)"``: every entry, rows separated by ``|``, the
  entries of a row by ``;``, ``0`` for a zero entry, e.g. the quadruple tank
  ``"matrix([2.6]/[62, 1]; [1.5]/[1426, 85, 1] | [1.4]/[2700, 120, 1]; [2.8]/[90, 1])"``.

Given a size p > 1, a single SISO specification is refused (write ``diag(S)``):
the toolbox does not guess that it is meant for every channel.

Every problem is a :class:`~hlddc_opt.exceptions.ModelSpecError` (a ``ValueError``;
``ReferenceSpecError`` is its former name) with a one-line message that starts with
what the model is (``reference``, ``plant model``) and the text it was given.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Callable, Sequence

import control as ct
import numpy as np
from numpy.typing import NDArray

from .exceptions import ModelSpecError

__all__ = ["parse_plant", "parse_reference", "parse_transfer_function"]

#: Longest specification accepted (literal_eval is safe, but not free).
MAX_SPEC_LENGTH = 4000
_MIMO = re.compile(r"^(?P<form>diag|matrix)\s*\((?P<body>.*)\)$", re.I | re.S)
_MIMO_USAGE = (
    "diag(S) (the same on every channel), diag(S1; S2; ...) or matrix(S11; S12 | S21; S22)"
)


# ================================================================== literals
def _short(spec: str) -> str:
    s = " ".join(spec.split())
    return repr(s if len(s) <= 60 else s[:57] + "...")


def _literal(text: str, what: str, spec: str, name: str) -> object:
    try:
        return ast.literal_eval(text.strip())
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        raise ModelSpecError(
            f"{name} {_short(spec)}: {what} {text.strip()!r} is not a number or a list of numbers."
        ) from None


def _is_number(x: object) -> bool:
    return isinstance(x, int | float | complex) and not isinstance(x, bool)


def _numbers(value: object, what: str, spec: str, name: str, *, real: bool) -> list:
    seq = list(value) if isinstance(value, list | tuple) else [value]
    if not all(_is_number(x) for x in seq):
        raise ModelSpecError(f"{name} {_short(spec)}: {what} must contain numbers only.")
    if real and any(isinstance(x, complex) for x in seq):
        raise ModelSpecError(f"{name} {_short(spec)}: {what} must be real.")
    if not all(np.isfinite(complex(x)) for x in seq):
        raise ModelSpecError(f"{name} {_short(spec)}: {what} must be finite.")
    return seq


def _coefficients(text: str, what: str, spec: str, name: str) -> NDArray[np.float64]:
    t = text.strip()
    if not t:
        raise ModelSpecError(f"{name} {_short(spec)}: the {what} is empty.")
    if not t.startswith(("[", "(")):
        t = "[" + t + "]"
    if not t.endswith(("]", ")")):
        raise ModelSpecError(f"{name} {_short(spec)}: the {what} list is not closed.")
    value = _literal(t, f"the {what}", spec, name)
    coeffs = _numbers(value, f"the {what}", spec, name, real=True)
    if not coeffs:
        raise ModelSpecError(f"{name} {_short(spec)}: the {what} has no coefficient.")
    return np.array(coeffs, dtype=float)


# ================================================================== keywords
_KV = re.compile(r"\s*(?P<key>[A-Za-z_]\w*)\s*=\s*(?P<val>\[[^\[\]]*\]|\([^()]*\)|[^\s,\[\]()=]+)")


def _keywords(text: str, spec: str, name: str) -> dict[str, str]:
    out: dict[str, str] = {}
    pos = 0
    text = text.rstrip()
    while pos < len(text):
        m = _KV.match(text, pos)
        if not m:
            rest = text[pos:].strip()
            raise ModelSpecError(
                f"{name} {_short(spec)}: cannot read {rest[:30]!r}; expected key=value."
            )
        key = m.group("key").lower()
        if key in out:
            raise ModelSpecError(f"{name} {_short(spec)}: `{key}` given twice.")
        out[key] = m.group("val")
        pos = m.end()
        if pos < len(text) and text[pos] == ",":
            pos += 1
    return out


def _scalar(
    kw: dict[str, str], key: str, spec: str, name: str, default: float | None = None
) -> float:
    if key not in kw:
        if default is None:
            raise ModelSpecError(f"{name} {_short(spec)}: `{key}=` is missing.")
        return default
    value = _literal(kw[key], f"`{key}`", spec, name)
    if isinstance(value, list | tuple):
        raise ModelSpecError(f"{name} {_short(spec)}: `{key}` must be one number.")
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
        raise ModelSpecError(
            f"{name} {_short(spec)}: complex `{key}` must come in conjugate pairs "
            "(real coefficients)."
        )
    return vals


def _form_keywords(
    text: str, allowed: Sequence[str], form: str, spec: str, name: str
) -> dict[str, str]:
    """The ``key=value`` pairs after a form name, refusing keys the form does not know."""
    kw = _keywords(text, spec, name)
    extra = sorted(set(kw) - set(allowed))
    if extra:
        raise ModelSpecError(
            f"{name} {_short(spec)}: unknown key(s) {', '.join(extra)} for {form!r} "
            f"(known: {', '.join(allowed)})."
        )
    return kw


# ===================================================================== forms
Polynomials = tuple[NDArray[np.float64], NDArray[np.float64]]


def _zpk(text: str, spec: str, name: str) -> Polynomials:
    kw = _form_keywords(text, ("zeros", "poles", "gain"), "zpk", spec, name)
    if "poles" not in kw:
        raise ModelSpecError(f"{name} {_short(spec)}: `poles=` is missing.")
    z = _roots(kw, "zeros", spec, name)
    p = _roots(kw, "poles", spec, name)
    k = _scalar(kw, "gain", spec, name, default=1.0)
    num = k * np.real(np.poly(z)) if z.size else np.array([k])
    den = np.real(np.poly(p)) if p.size else np.array([1.0])
    return num, den


def _second_order(text: str, spec: str, name: str) -> Polynomials:
    kw = _form_keywords(text, ("wn", "zeta", "gain"), "second-order", spec, name)
    wn = _scalar(kw, "wn", spec, name)
    zeta = _scalar(kw, "zeta", spec, name)
    k = _scalar(kw, "gain", spec, name, default=1.0)
    if wn <= 0:
        raise ModelSpecError(f"{name} {_short(spec)}: `wn` must be > 0 (rad/s).")
    return np.array([k * wn**2]), np.array([1.0, 2 * zeta * wn, wn**2])


def _first_order(text: str, spec: str, name: str) -> Polynomials:
    kw = _form_keywords(text, ("tau", "gain"), "first-order", spec, name)
    tau = _scalar(kw, "tau", spec, name)
    k = _scalar(kw, "gain", spec, name, default=1.0)
    if tau <= 0:
        raise ModelSpecError(f"{name} {_short(spec)}: `tau` must be > 0 (s).")
    return np.array([k]), np.array([tau, 1.0])


#: Form name as written (lower case) -> the builder of its (numerator, denominator).
_FORMS: dict[str, Callable[[str, str, str], Polynomials]] = {
    "zpk": _zpk,
    "second-order": _second_order,
    "second_order": _second_order,
    "secondorder": _second_order,
    "2nd-order": _second_order,
    "first-order": _first_order,
    "first_order": _first_order,
    "firstorder": _first_order,
    "1st-order": _first_order,
}

_USAGE = (
    "expected 'NUM/DEN' (e.g. '[1]/[1, 2, 1]'), 'zpk zeros=[...] poles=[...] gain=K', "
    "'second-order wn=W zeta=Z' or 'first-order tau=TAU'"
)


def _num_den(text: str, spec: str, name: str) -> Polynomials:
    if text.count("/") != 1:
        raise ModelSpecError(f"{name} {_short(spec)}: cannot read it; {_USAGE}.")
    left, right = text.split("/")
    num = _coefficients(left, "numerator", spec, name)
    den = _coefficients(right, "denominator", spec, name)
    return num, den


# ==================================================================== public
def parse_transfer_function(
    spec: str, *, require_stable: bool = True, name: str = "reference", size: int | None = None
) -> ct.TransferFunction:
    """Continuous transfer function from a text specification (no code is evaluated).

    Parameters
    ----------
    spec : str
        ``"NUM/DEN"`` coefficient lists, ``"zpk zeros=[..] poles=[..] gain=K"``,
        ``"second-order wn=W zeta=Z [gain=G]"`` or ``"first-order tau=TAU [gain=G]"``;
        for a p × p model ``"diag(S1; ...; Sp)"``, ``"diag(S)"`` or
        ``"matrix(S11; S12 | S21; S22)"`` (module documentation).
    require_stable : bool, optional
        Refuse poles with ``Re p >= 0`` (default True), in every entry.
    name : str, optional
        What the model is, for the error messages.
    size : int, optional
        The p of the p × p model wanted (the data's): a MIMO specification must
        have that size (``diag(S)`` is repeated p times), and for p > 1 a SISO one
        is refused. Default: the size written.

    Returns
    -------
    control.TransferFunction
        Continuous (dt = 0), proper, with finite coefficients; p × p for a MIMO
        specification.

    Raises
    ------
    ModelSpecError
        The text cannot be read, or the model is improper, not finite, zero or
        (with `require_stable`) not stable.
    TypeError
        `spec` is not a string.

    Examples
    --------
    >>> from hlddc_opt.specs import parse_transfer_function
    >>> G = parse_transfer_function("zpk poles=[-1, 2] gain=3", require_stable=False)
    >>> G.num[0][0].tolist(), G.den[0][0].tolist()
    ([3.0], [1.0, -1.0, -2.0])
    >>> M = parse_transfer_function("diag(second-order wn=0.1 zeta=1)", size=2)
    >>> M.noutputs, M.ninputs, M.den[1][1].tolist(), M.num[0][1].tolist()
    (2, 2, [1.0, 0.2, 0.01], [0.0])
    """
    if not isinstance(spec, str):
        raise TypeError(f"`spec` must be a string, got {type(spec).__name__}.")
    if size is not None and (isinstance(size, bool) or not isinstance(size, int) or size < 1):
        raise ValueError(f"`size` must be a positive integer or None, got {size!r}.")
    text = spec.strip()
    if not text:
        raise ModelSpecError(f"{name}: empty specification; {_USAGE}.")
    if len(text) > MAX_SPEC_LENGTH:
        raise ModelSpecError(f"{name}: specification longer than {MAX_SPEC_LENGTH} characters.")
    mimo = _MIMO.match(text)
    if mimo:
        return _matrix_model(mimo, spec, name, require_stable, size)
    if size is not None and size > 1:
        raise ModelSpecError(
            f"{name} {_short(spec)}: one transfer function for {size}x{size} data; write "
            f"{_MIMO_USAGE}."
        )
    return _siso_model(text, spec, name, require_stable)


def _siso_model(text: str, spec: str, name: str, require_stable: bool) -> ct.TransferFunction:
    head, rest = [*re.split(r"\s+", text, maxsplit=1), ""][:2]
    build = _FORMS.get(head.lower())
    if build is None and "=" in head:
        raise ModelSpecError(f"{name} {_short(spec)}: missing the form name; {_USAGE}.")
    num, den = build(rest, spec, name) if build is not None else _num_den(text, spec, name)
    return _validated(num, den, spec, name, require_stable)


def _entries(form: str, body: str, spec: str, name: str, size: int | None) -> list[list[str]]:
    """The entries' texts of ``diag(...)`` / ``matrix(...)``, p × p ('0' off a diagonal)."""
    rows = [[e.strip() for e in row.split(";")] for row in body.split("|")]
    if any(not e for row in rows for e in row):
        raise ModelSpecError(f"{name} {_short(spec)}: an empty entry; expected {_MIMO_USAGE}.")
    if form == "diag":
        if len(rows) > 1:
            raise ModelSpecError(f"{name} {_short(spec)}: `|` is for matrix(...), not diag(...).")
        diag = rows[0] * size if len(rows[0]) == 1 and size else rows[0]
        rows = [[d if i == j else "0" for j in range(len(diag))] for i, d in enumerate(diag)]
    p = len(rows)
    if any(len(row) != p for row in rows):
        lengths = ", ".join(str(len(row)) for row in rows)
        raise ModelSpecError(
            f"{name} {_short(spec)}: a square matrix is needed, got {p} rows of {lengths} entries."
        )
    if size is not None and p != size:
        raise ModelSpecError(f"{name} {_short(spec)}: {p}x{p}, but the data are {size}x{size}.")
    if all(_is_zero(e) for row in rows for e in row):
        raise ModelSpecError(f"{name} {_short(spec)}: every entry is zero.")
    return rows


def _matrix_model(
    match: re.Match, spec: str, name: str, require_stable: bool, size: int | None
) -> ct.TransferFunction:
    """A p × p transfer matrix from ``diag(...)`` or ``matrix(...)``, entry by entry."""
    rows = _entries(match.group("form").lower(), match.group("body"), spec, name, size)
    num: list[list[list[float]]] = []
    den: list[list[list[float]]] = []
    for i, row in enumerate(rows):
        num.append([])
        den.append([])
        for j, entry in enumerate(row):
            if _is_zero(entry):
                n, d = [0.0], [1.0]
            else:
                what = f"{name} entry ({i + 1}, {j + 1})"
                tf = _siso_model(entry, entry, what, require_stable)
                n, d = list(tf.num[0][0]), list(tf.den[0][0])
            num[-1].append(n)
            den[-1].append(d)
    return ct.tf(num, den)


def _is_zero(entry: str) -> bool:
    try:
        return float(entry) == 0.0
    except ValueError:
        return False


def _validated(
    num: NDArray, den: NDArray, spec: str, name: str, require_stable: bool
) -> ct.TransferFunction:
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise ModelSpecError(f"{name} {_short(spec)}: coefficients must be finite.")
    num = np.trim_zeros(num, "f")
    den = np.trim_zeros(den, "f")
    if den.size == 0:
        raise ModelSpecError(f"{name} {_short(spec)}: the denominator is zero.")
    if num.size == 0:
        raise ModelSpecError(f"{name} {_short(spec)}: the numerator is zero.")
    if num.size > den.size:
        raise ModelSpecError(
            f"{name} {_short(spec)}: not proper (numerator degree {num.size - 1} > "
            f"denominator degree {den.size - 1})."
        )
    poles = np.roots(den)
    if require_stable and poles.size and np.max(poles.real) >= 0:
        worst = poles[np.argmax(poles.real)]
        raise ModelSpecError(
            f"{name} {_short(spec)}: not stable (pole at {worst:.6g}; all poles need Re p < 0)."
        )
    return ct.tf(num, den)


# parse_reference and parse_plant are parse_transfer_function with the model's name and
# stability demand fixed; one factory writes both, and their docstrings, from this template.
_MODEL_DOC = """{model} from a text specification: proper, finite{stable}.

The same as ``parse_transfer_function(spec, require_stable={require_stable},
name={name!r}, size=size)``; error messages start with {name!r}.

Parameters
----------
spec : str
    The model as text, in one of the forms of :func:`parse_transfer_function`
    (``"NUM/DEN"``, ``"zpk ..."``, ``"second-order ..."``, ``"first-order ..."``;
    ``"diag(...)"``, ``"matrix(...)"`` for a p × p model).
size : int, optional
    The p of the p × p model wanted (that of the data), see
    :func:`parse_transfer_function`.

Returns
-------
control.TransferFunction
    Continuous (dt = 0).

Raises
------
ModelSpecError
    The text cannot be read, or the model is improper, not finite or zero{unstable}.
TypeError
    `spec` is not a string.

Examples
--------
{examples}
"""


def _model_parser(
    public: str, model: str, name: str, *, require_stable: bool, examples: str
) -> Callable[..., ct.TransferFunction]:
    def parse(spec: str, *, size: int | None = None) -> ct.TransferFunction:
        return parse_transfer_function(spec, require_stable=require_stable, name=name, size=size)

    parse.__name__ = parse.__qualname__ = public
    parse.__doc__ = _MODEL_DOC.format(
        model=model,
        name=name,
        require_stable=require_stable,
        stable=", stable" if require_stable else ", maybe unstable",
        unstable=" or not stable" if require_stable else "",
        examples=examples.strip(),
    )
    return parse


parse_reference = _model_parser(
    "parse_reference",
    "Reference model M(s)",
    "reference",
    require_stable=True,
    examples="""
>>> from hlddc_opt.specs import parse_reference
>>> M = parse_reference("second-order wn=1 zeta=1")
>>> [float(c) for c in M.den[0][0]]
[1.0, 2.0, 1.0]
>>> parse_reference("1/1,2,1").den[0][0].tolist()
[1.0, 2.0, 1.0]
""",
)

parse_plant = _model_parser(
    "parse_plant",
    "Plant model P(s)",
    "plant model",
    require_stable=False,
    examples="""
>>> from hlddc_opt.specs import parse_plant
>>> P = parse_plant("[1]/[1, -1]")  # unstable plants are allowed
>>> [float(p.real) for p in P.poles()]
[1.0]
""",
)
