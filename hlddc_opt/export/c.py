"""A discrete controller as a self-contained C99 source (an SOS cascade, DF2T).

The source is the template ``templates/controller.c`` (package data), filled in
by :func:`to_c` with the controller's name, sampling time and coefficients.
"""

from __future__ import annotations

import os
import re
from importlib import resources
from pathlib import Path
from string import Template
from typing import Any, Literal

import control as ct
import numpy as np

from .._json import versions
from .sos import SOSForm, _as_sos, _check_tol

__all__ = ["to_c", "write_c"]

# fmt: off
_C_KEYWORDS = frozenset((
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double",
    "else", "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long",
    "register", "restrict", "return", "short", "signed", "sizeof", "static", "struct",
    "switch", "typedef", "union", "unsigned", "void", "volatile", "while", "_Bool",
    "_Complex", "_Imaginary",
))
# fmt: on
_C_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_TEMPLATE = "controller.c"


def _check_c_name(name: Any) -> str:
    if not isinstance(name, str):
        raise TypeError(f"`name` must be a str, got {type(name).__name__}.")
    if not _C_IDENT.match(name):
        raise ValueError(
            f"`name` must be a valid C identifier ([A-Za-z_][A-Za-z0-9_]*), got {name!r}."
        )
    if name in _C_KEYWORDS:
        raise ValueError(f"`name` must not be a C keyword, got {name!r}.")
    if name.startswith("__") or re.match(r"_[A-Z]", name):
        raise ValueError(f"`name` must not be a reserved C identifier (__x, _X), got {name!r}.")
    return name


def _c_literal(x: float, precision: str) -> str:
    if precision == "float":
        return f"{float(np.float32(x)):.8e}f"
    return f"{float(x):.16e}"


def _template() -> Template:
    """The C source template, read from the package data."""
    path = resources.files(__package__) / "templates" / _TEMPLATE
    return Template(path.read_text(encoding="utf-8"))


def _integrator_comment(form: SOSForm) -> str:
    """The header lines on the integrator (each ending with a newline)."""
    if form.integrator_section is None:
        return " *                No integrator (no pole at z = 1).\n"
    return (
        f" *                Section {form.integrator_section} is the integrator: "
        "denominator 1 - z^-1,\n"
        " *                its pole exactly at z = 1 in any precision.\n"
    )


def _coefficient_rows(form: SOSForm, real: str) -> tuple[str, str]:
    """The C initialisers of the numerators ``b0, b1, b2`` and denominators ``a1, a2``."""

    def rows(block: np.ndarray) -> str:
        return ",\n".join(
            "    {" + ", ".join(_c_literal(c, real) for c in row) + "}" for row in block
        )

    return rows(form.sections[:, :3]), rows(form.sections[:, 4:])


def _fields(form: SOSForm, name: str, real: str) -> dict[str, str]:
    """The values of the template's placeholders."""
    poles = form.poles()
    b_rows, a_rows = _coefficient_rows(form, real)
    return {
        "name": name,
        "NAME": name.upper(),
        "version": str(versions()["hlddc_opt"]),
        "dt": repr(form.dt),
        "n_sections": str(form.n_sections),
        "integrator": _integrator_comment(form),
        "order": str(form.order),
        "pole_radius": f"{float(np.max(np.abs(poles))) if poles.size else 0.0:.6f}",
        "real": real,
        "digits": (
            "17 significant digits" if real == "double" else "9 significant digits (float32)"
        ),
        "gain": _c_literal(form.gain, real),
        "b_rows": b_rows,
        "a_rows": a_rows,
    }


def to_c(
    controller: ct.LTI | SOSForm,
    *,
    precision: Literal["double", "float"] = "double",
    name: str = "hlddc_controller",
    integrator_tol: float = 1e-9,
) -> str:
    """A self-contained C99 source implementing the controller as an SOS cascade.

    The source needs no header and no library. Its first part (between
    ``#ifndef NAME_H`` and ``#endif``) declares the state type and the two
    functions; copy it into ``name.h`` to call the controller from other files::

        typedef struct { <real> w[N][2]; } name_state;
        void   name_reset(name_state *s);               /* zero state  */
        <real> name_step(name_state *s, <real> e);      /* u_k from e_k */

    Call ``name_step`` once per sampling period with ``e_k = r_k − y_k``; it returns
    ``u_k`` (``u_k = K(z) e_k``). The arithmetic is that of
    :func:`hlddc_opt.export.simulate_sos` (the gain on the input, then direct form
    II transposed per section), so the two agree to the last bit when the compiler
    does not fuse multiply-adds (``-ffp-contract=off``; the default of GCC under
    ``-std=c99``).

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace or SOSForm
        Discrete SISO controller (converted by :func:`hlddc_opt.export.to_sos`) or
        its sections.
    precision : {"double", "float"}, optional
        C type of coefficients, state and arithmetic. Coefficients are written
        with 17 significant digits (double) or, rounded to float32, with 9 and the
        ``f`` suffix (float): both read back exactly.
    name : str, optional
        Prefix of every C name (a valid C identifier, not a keyword).
    integrator_tol : float, optional
        Passed to :func:`hlddc_opt.export.to_sos`.

    Returns
    -------
    str
        The C source.

    Raises
    ------
    ValueError
        If `precision` or `name` is invalid.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> from hlddc_opt.export import to_c
    >>> src = to_c(ho.examples.dc_motor().hlddc_note, precision="float", name="motor")
    >>> "float motor_step(motor_state *s, float e)" in src
    True
    """
    if precision not in ("double", "float"):
        raise ValueError(f"`precision` must be 'double' or 'float', got {precision!r}.")
    name = _check_c_name(name)
    form = _as_sos(controller, _check_tol(integrator_tol, "integrator_tol"))
    return _template().substitute(_fields(form, name, precision))


def write_c(controller: ct.LTI | SOSForm, path: str | os.PathLike, **options: Any) -> Path:
    """Write :func:`to_c` of `controller` to `path`; return the path.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace or SOSForm
        Discrete SISO controller.
    path : str or os.PathLike
        Output file (``.c``).
    **options
        Keyword options of :func:`to_c` (``precision``, ``name``, ``integrator_tol``).

    Returns
    -------
    pathlib.Path
    """
    out = Path(path)
    out.write_text(to_c(controller, **options), encoding="utf-8")
    return out
