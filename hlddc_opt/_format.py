"""Numbers for people: fixed-point where it reads well, scientific where it would not.

A fixed-point format prints a diverging loop's ``u_max`` (1e200) as a 200-digit
integer; :func:`readable` switches such a number to scientific notation, so that every
table and line the toolbox prints stays one short line.
"""

from __future__ import annotations

import math

__all__ = ["FIXED_LIMIT", "readable"]

#: numbers of at least this modulus are written in scientific notation by a fixed format
FIXED_LIMIT = 1e6


def readable(x: float, spec: str = ".4g") -> str:
    """`x` formatted with `spec`, in scientific notation when a fixed format would be long.

    Parameters
    ----------
    x : float
        The number (an int is formatted as it is).
    spec : str, optional
        A format specification (``".3f"``, ``"7.4f"``, ``".3e"``, ...). A fixed-point
        one (ending in ``f``) gives way to ``.2e`` (of the same width) for
        ``|x| >= FIXED_LIMIT``; infinities and NaN are written ``inf``, ``-inf``,
        ``nan``.

    Returns
    -------
    str

    Examples
    --------
    >>> from hlddc_opt._format import readable
    >>> readable(0.25, ".3f"), readable(3.2e200, ".3f"), readable(float("inf"), "7.2f")
    ('0.250', '3.20e+200', '    inf')
    """
    if isinstance(x, bool):
        return format(x, "")
    xf = float(x)
    if spec.endswith("f") and math.isfinite(xf) and abs(xf) >= FIXED_LIMIT:
        width = spec[:-1].split(".")[0]
        return f"{xf:{width}.2e}"
    return f"{x:{spec}}"
