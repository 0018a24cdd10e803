"""A discrete controller as a self-contained C99 source (an SOS cascade, DF2T; a MIMO
controller as a state space).

The source is the template ``templates/controller.c`` (SISO) or
``templates/controller_ss.c`` (MIMO), package data, filled in by :func:`to_c` with
the controller's name, sampling time and coefficients.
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
from ._ss import is_mimo, mimo_matrices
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
_TEMPLATE_SS = "controller_ss.c"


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


def _template(name: str = _TEMPLATE) -> Template:
    """A C source template, read from the package data."""
    path = resources.files(__package__) / "templates" / name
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


def _matrix_rows(m: np.ndarray, real: str) -> str:
    """The C initialiser of a matrix, one row per line."""
    return ",\n".join("    {" + ", ".join(_c_literal(c, real) for c in row) + "}" for row in m)


def _ss_fields(controller: ct.LTI, name: str, real: str) -> dict[str, str]:
    """The placeholders of the state-space template. Without states, one state whose
    rows and columns are zero (C99 has no empty arrays): the same controller."""
    A, B, C, D = mimo_matrices(controller)
    n, (p, m) = A.shape[0], D.shape
    poles = np.linalg.eigvals(A) if n else np.zeros(0)
    if n == 0:
        A, B, C = np.zeros((1, 1)), np.zeros((1, m)), np.zeros((p, 1))
    return {
        "name": name,
        "NAME": name.upper(),
        "version": str(versions()["hlddc_opt"]),
        "dt": repr(float(controller.dt)),
        "n_states": str(A.shape[0]),
        "padded": "" if n else " (a zero state: the controller is a static gain)",
        "n_inputs": str(m),
        "n_outputs": str(p),
        "pole_radius": f"{float(np.max(np.abs(poles))) if poles.size else 0.0:.6f}",
        "real": real,
        "digits": (
            "17 significant digits" if real == "double" else "9 significant digits (float32)"
        ),
        **{f"{k}_rows": _matrix_rows(v, real) for k, v in zip("ABCD", (A, B, C, D), strict=True)},
    }


def to_c(
    controller: ct.LTI | SOSForm,
    *,
    precision: Literal["double", "float"] = "double",
    name: str = "hlddc_controller",
    integrator_tol: float = 1e-9,
) -> str:
    """A self-contained C99 source implementing the controller (SOS cascade or state space).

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

    A p × m controller (MIMO) is implemented as its state space instead
    (second-order sections are SISO), in the coordinates of
    :func:`hlddc_opt.export.to_json` (a ``StateSpace`` as given: export
    ``DesignResult.system``)::

        typedef struct { <real> x[N]; } name_state;
        void name_reset(name_state *s);
        void name_step(name_state *s, const <real> e[M], <real> u[P]);

    which computes ``u_k = C x_k + D e_k``, then ``x_{k+1} = A x_k + B e_k``, each
    row as ``(C x)_i + (D e)_i``, the two sums over the columns in index order.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace or SOSForm
        Discrete SISO controller (converted by :func:`hlddc_opt.export.to_sos`) or
        its sections; or a discrete p × m controller (state space).
    precision : {"double", "float"}, optional
        C type of coefficients, state and arithmetic. Coefficients are written
        with 17 significant digits (double) or, rounded to float32, with 9 and the
        ``f`` suffix (float): both read back exactly.
    name : str, optional
        Prefix of every C name (a valid C identifier, not a keyword).
    integrator_tol : float, optional
        Passed to :func:`hlddc_opt.export.to_sos` (SISO; unused for MIMO).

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

    >>> import control as ct
    >>> pi = ct.ss(ct.tf([1.2, -1.0], [1, -1], 0.5))
    >>> src = to_c(ct.append(pi, pi), name="tanks")
    >>> "#define TANKS_N_INPUTS 2" in src and "void tanks_step(tanks_state *s" in src
    True
    """
    if precision not in ("double", "float"):
        raise ValueError(f"`precision` must be 'double' or 'float', got {precision!r}.")
    name = _check_c_name(name)
    if is_mimo(controller):
        return _template(_TEMPLATE_SS).substitute(_ss_fields(controller, name, precision))
    form = _as_sos(controller, _check_tol(integrator_tol, "integrator_tol"))
    return _template().substitute(_fields(form, name, precision))


def write_c(controller: ct.LTI | SOSForm, path: str | os.PathLike, **options: Any) -> Path:
    """Write :func:`to_c` of `controller` to `path`; return the path.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace or SOSForm
        Discrete controller, SISO or p × m (see :func:`to_c`).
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
