"""Controllers ready to implement: second-order sections, difference equation, JSON, C.

* :mod:`.sos`: :class:`SOSForm`, :func:`to_sos`, :func:`difference_equation`,
  :func:`simulate_sos` (the forms, and the cascade as it runs);
* :mod:`.serialize`: :func:`to_json` / :func:`write_json` / :func:`from_json`, a
  plain JSON document with all forms, checked against each other on load;
  :func:`write_sos_csv` / :func:`read_sos_csv`, the sections as a CSV table;
* :mod:`.c`: :func:`to_c` / :func:`write_c`, a self-contained C99 source.

A MIMO (p × m) controller is exported as its state space only: the JSON document
holds its matrices (and its response at a few points, to check them on load),
the C source steps ``u_k = C x_k + D e_k``, ``x_{k+1} = A x_k + B e_k``; SOS forms,
difference equations and SOS tables are SISO.

What rounding the implemented coefficients does to the controller and the loop
is analysis: :func:`hlddc_opt.analysis.quantization_check`.
"""

from .c import to_c, write_c
from .serialize import from_json, read_sos_csv, to_json, write_json, write_sos_csv
from .sos import SOSForm, difference_equation, simulate_sos, to_sos

__all__ = [
    "SOSForm",
    "difference_equation",
    "from_json",
    "read_sos_csv",
    "simulate_sos",
    "to_c",
    "to_json",
    "to_sos",
    "write_c",
    "write_json",
    "write_sos_csv",
]
