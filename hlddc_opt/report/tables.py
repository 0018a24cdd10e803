"""The comparison table: one row model, rendered as fixed-width text or as Markdown.

:func:`comparison_table` is what ``hlddc demo`` and ``hlddc design`` print;
:func:`markdown_table` is the same table in ``report.md``. Both read one
:class:`Row` per assessment (the numbers of :meth:`Assessment.to_dict
<hlddc_opt.analysis.Assessment.to_dict>`) and share the number formatting and
the wording of the data-based loop verdict; only the spelling differs (a text
terminal has ``-`` and ``inf``, Markdown ``–`` and ``∞``).

With square p × p loops (MIMO), the ISE column is the sum over the p × p step
responses (output i for a unit step on reference j), and more columns follow:
``ISE rj``, the sum over the outputs for the step on reference j, and the
interaction, the worst off-diagonal peak ``max_{i≠j, t} |y_ij(t)|``; a MIMO
controller is listed by its state space (states, shape, largest pole modulus)
instead of its coefficients, and the data-based loop check is the winding of
``det(I + L)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._format import readable
from ..analysis.assess import Assessment, Target
from ..studies.sweep import SweepResult

__all__ = [
    "Row",
    "comparison_table",
    "markdown_table",
    "rows",
    "sweep_loop_table",
    "verdict_word",
]


@dataclass(frozen=True)
class Row:
    """One line of the comparison table.

    Attributes
    ----------
    label : str
        The candidate's label.
    failure : str or None
        Why there is no controller (the row then says only this).
    metrics : dict or None
        Exact-loop metrics (``stable``, ``spectral_radius``, ``ise``, ...);
        ``None`` without a plant model.
    errors : dict of str to (float, float)
        Largest and median interpolation error by target key.
    loop : dict or None
        The data-based check (``stable``, ``approximate``, ``modulus_margin``).
    controller : dict or None
        ``num``, ``den``, ``poles``, ``zeros``, ``pole_radius``.
    """

    label: str
    failure: str | None = None
    metrics: dict | None = None
    errors: dict = field(default_factory=dict)
    loop: dict | None = None
    controller: dict | None = None

    @property
    def available(self) -> bool:
        """True when there is a controller."""
        return self.controller is not None

    @classmethod
    def from_assessment(cls, a: Assessment) -> Row:
        """The row of an assessment."""
        d = a.to_dict()
        if not d["available"]:
            return cls(label=d["label"], failure=d["failure"] or "n/a")
        errors = {k: (v["max"], v["median"]) for k, v in d["interpolation_error"].items()}
        return cls(
            label=d["label"],
            metrics=d["metrics"],
            errors=errors,
            loop=d["loop_check"],
            controller=d["controller"],
        )


def rows(assessments: Sequence[Assessment]) -> list[Row]:
    """One :class:`Row` per assessment.

    Parameters
    ----------
    assessments : sequence of Assessment
        From :func:`~hlddc_opt.analysis.assess`.

    Returns
    -------
    list of Row
    """
    return [Row.from_assessment(a) for a in assessments]


# ============================================================ shared spelling
@dataclass(frozen=True)
class _Spelling:
    missing: str
    inf: str
    neg_inf: str
    true: str
    false: str
    stable: str
    unstable: str
    approximate: str


_TEXT = _Spelling("-", "inf", "inf", "True", "False", "yes", "NO", "~")
_MARKDOWN = _Spelling("–", "∞", "−∞", "yes", "**NO**", "stable", "**UNSTABLE**", " (approximate)")


def _num(x: Any, spec: str, sp: _Spelling, width: int = 0) -> str:
    """`x` formatted with `spec`, right-aligned to `width`; ``None`` and NaN are missing."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        s = sp.missing
    elif isinstance(x, bool | np.bool_):
        s = sp.true if x else sp.false
    elif isinstance(x, float) and math.isinf(x):
        s = sp.inf if x > 0 else sp.neg_inf
    elif isinstance(x, int | float):
        s = readable(x, spec)
    else:
        s = str(x)
    return f"{s:>{width}}"


def _verdict_word(stable: bool | None, verdict: str | None, sp: _Spelling) -> str:
    """The word of a loop verdict: stable, unstable, or (``stable`` None) the verdict's
    own word, ``undecided`` or ``marginal``: never "stable" when the data cannot say."""
    if stable is True:
        return sp.stable
    if stable is False:
        return sp.unstable
    if verdict in ("undecided", "marginal"):
        return verdict
    return sp.missing if verdict is None else "undecided"


def verdict_word(stable: bool | None, verdict: str | None, *, markdown: bool = False) -> str:
    """The word a table prints for a loop check's verdict.

    Parameters
    ----------
    stable : bool or None
        :attr:`hlddc_opt.LoopCheck.stable`.
    verdict : str or None
        :attr:`hlddc_opt.LoopCheck.verdict` (``"stable"``, ``"unstable"``, ``"marginal"``,
        ``"undecided"``); None: no check.
    markdown : bool, optional
        Markdown spelling (``stable``, ``**UNSTABLE**``) instead of text (``yes``, ``NO``).

    Returns
    -------
    str
        ``stable`` True: yes/stable; False: NO/UNSTABLE; None: ``undecided`` or
        ``marginal`` (never a word of stability when the data cannot certify it), or
        ``-`` without a check.

    Examples
    --------
    >>> from hlddc_opt.report.tables import verdict_word
    >>> verdict_word(True, "stable"), verdict_word(None, "marginal"), verdict_word(False, "")
    ('yes', 'marginal', 'NO')
    """
    return _verdict_word(stable, verdict, _MARKDOWN if markdown else _TEXT)


def _loop_word(row: Row, sp: _Spelling) -> str:
    """The verdict of the data-based check (stable, unstable, undecided or marginal), and
    whether approximate."""
    if row.loop is None:
        return sp.missing
    word = _verdict_word(row.loop["stable"], row.loop.get("verdict") or "undecided", sp)
    return word + (sp.approximate if row.loop["approximate"] else "")


def _error_pair(row: Row, key: str) -> tuple[float | None, float | None]:
    return row.errors.get(key, (None, None))


def fmt_poly(c: Sequence[float]) -> str:
    """Polynomial coefficients as ``[a, b, ...]`` with 5 significant digits."""
    return "[" + ", ".join(f"{x:.5g}" for x in np.atleast_1d(c)) + "]"


#: Exact-loop columns: key of the metrics, text heading and width, Markdown heading, format.
_METRICS = (
    ("spectral_radius", "rho", 7, "ρ", ".4f"),
    ("ise", "ISE", 9, "ISE", ".3e"),
    ("overshoot", "OS %", 6, "overshoot %", ".2f"),
    ("settling_time", "t_s", 6, "settling s", ".2f"),
    ("u_max", "u_max", 7, "max abs u", ".3f"),
)


def _size(table: Sequence[Row]) -> int:
    """The largest loop size p among the rows (1: every loop SISO)."""
    sizes = [len(r.metrics.get("ise_channels") or [[]]) for r in table if r.metrics]
    sizes += [r.controller["shape"][0] for r in table if r.controller and "shape" in r.controller]
    return max([1, *sizes])


def _channel_metrics(row: Row, p: int) -> list[float | None]:
    """``ISE rj`` for each reference j, then the interaction (None when not simulated)."""
    m = row.metrics or {}
    ise = m.get("ise_channels")
    if ise is None or len(ise) != p:
        return [None] * (p + 1)
    return [float(np.sum(np.asarray(ise, dtype=float)[:, j])) for j in range(p)] + [
        m.get("interaction")
    ]


def _label_width(table: Sequence[Row]) -> int:
    """Width of the design column: the longest label and a space, at least 18."""
    return max([18, *(len(r.label) + 1 for r in table)])


def _controller_line(row: Row, lw: int = 18) -> str:
    """A MIMO controller in one line: its state space (a SISO one has num and den)."""
    k = row.controller
    shape = "x".join(str(x) for x in k.get("shape", ("?", "?")))
    return (
        f"{row.label:<{lw}} state space, {k.get('order')} states, {shape}, largest pole modulus "
        f"{k.get('pole_radius', math.nan):.5g}"
    )


def _mimo_legend(p: int) -> list[str]:
    return [
        f"ISE: summed over the {p}x{p} step responses (output i, step on reference j); ISE rj: "
        "over the outputs for the step on reference j; inter: worst off-diagonal peak "
        "max |y_ij(t)|, i != j"
    ]


# ======================================================================= text
def comparison_table(
    assessments: Sequence[Assessment], targets: Sequence[Target] = (), *, details: bool = True
) -> str:
    """The assessments as a fixed-width text table, then the controllers.

    Parameters
    ----------
    assessments : sequence of Assessment
        From :func:`~hlddc_opt.analysis.assess`.
    targets : sequence of Target, optional
        One pair of error columns (largest, median) per target.
    details : bool, optional
        Also the controllers' coefficients and the legend (default); False: the table
        only (the second plant's of a design for several plants).

    Returns
    -------
    str
        Columns: exact-loop stability, spectral radius, ISE, overshoot (%),
        settling time (s) and ``max |u_k|`` (with a plant model; ``-``
        otherwise), the relative interpolation errors on each target, and the
        data-based loop check (``yes``, ``NO``, or ``undecided``/``marginal`` when the
        data cannot certify the loop; ``~``: approximate); then each controller's
        coefficients and a legend of the symbols. With p × p loops, the
        columns ``ISE r1`` … ``ISE rp`` and ``inter`` follow ``u_max`` (module
        documentation).
    """
    table = rows(assessments)
    p = _size(table)
    lw = _label_width(table)
    head = f"{'design':<{lw}} {'stable':>6}" + "".join(
        f" {name:>{w}}" for _, name, w, _, _ in _METRICS
    )
    if p > 1:
        head += "".join(f" {f'ISE r{j + 1}':>9}" for j in range(p)) + f" {'inter':>9}"
    for tgt in targets:
        head += f" {'max ' + tgt.symbol:>8} {'med ' + tgt.symbol:>8}"
    words = {id(r): _loop_word(r, _TEXT) for r in table if r.available}
    loop_w = max([5, *(len(w) for w in words.values())])
    head += f" {'loop':>{loop_w}}"
    lines = [head, "-" * len(head)]
    for row in table:
        if not row.available:
            lines.append(f"{row.label:<{lw}} {row.failure}"[: len(head) + 40])
            continue
        m = row.metrics or {}
        line = f"{row.label:<{lw}} {_num(m.get('stable'), '', _TEXT, 6)}"
        line += "".join(f" {_num(m.get(k), spec, _TEXT, w)}" for k, _, w, _, spec in _METRICS)
        if p > 1:
            *ise, inter = _channel_metrics(row, p)
            line += "".join(f" {_num(x, '.3e', _TEXT, 9)}" for x in ise)
            line += f" {_num(inter, '.2e', _TEXT, 9)}"
        for tgt in targets:
            mx, md = _error_pair(row, tgt.key)
            line += f" {_num(mx, '.3f', _TEXT, 8)} {_num(md, '.4f', _TEXT, 8)}"
        lines.append(line + f" {words[id(row)]:>{loop_w}}")
    if not details:
        return "\n".join(lines)
    lines.append("")
    for row in table:
        if row.available and "num" not in row.controller:
            lines.append(_controller_line(row, lw))
        elif row.available:
            lines.append(f"{row.label:<{lw}} num {fmt_poly(row.controller['num'])}")
            lines.append(f"{'':<{lw}} den {fmt_poly(row.controller['den'])}")
    lines.append("")
    for tgt in targets:
        lines.append(f"{tgt.symbol}: relative interpolation error on {tgt.title}")
    if p > 1:
        lines += _mimo_legend(p)
    lines.append(
        f"loop: data-based discrete Nyquist check{' on det(I + L)' if p > 1 else ''} (no plant "
        "model used); ~ approximate; undecided or marginal: the data cannot certify the loop "
        "(a pole near the unit circle, data not covering the band), see the report"
    )
    if not any(row.metrics is not None for row in table):
        lines.append("stable..u_max: need a plant model (--plant-model)")
    return "\n".join(lines)


# =================================================================== markdown
def markdown_table(assessments: Sequence[Assessment], targets: Sequence[Target] = ()) -> list[str]:
    """The comparison table as Markdown lines (``report.md``).

    Parameters
    ----------
    assessments : sequence of Assessment
        From :func:`~hlddc_opt.analysis.assess`.
    targets : sequence of Target, optional
        One pair of error columns (largest, median) per target.

    Returns
    -------
    list of str
        The header, the separator and one line per assessment; the exact-loop
        columns only when some loop was simulated (with p × p loops, also the ISE
        per reference channel and the interaction).
    """
    table = rows(assessments)
    has_ev = any(row.metrics is not None for row in table)
    p = _size(table)
    head = ["design"]
    if has_ev:
        head += ["stable", *(md for _, _, _, md, _ in _METRICS)]
    if has_ev and p > 1:
        head += [*(f"ISE r{j + 1}" for j in range(p)), "interaction"]
    for t in targets:
        head += [f"max {t.symbol}", f"median {t.symbol}"]
    head += ["loop check (data)", "modulus margin"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for row in table:
        if not row.available:
            rest = [_MARKDOWN.missing] * (len(head) - 2)
            lines.append("| " + " | ".join([row.label, row.failure, *rest]) + " |")
            continue
        cells = [row.label]
        if has_ev:
            m = row.metrics or {}
            cells.append(_num(m.get("stable"), "", _MARKDOWN))
            cells += [_num(m.get(k), spec, _MARKDOWN) for k, _, _, _, spec in _METRICS]
        if has_ev and p > 1:
            *ise, inter = _channel_metrics(row, p)
            cells += [*(_num(x, ".3e", _MARKDOWN) for x in ise), _num(inter, ".3g", _MARKDOWN)]
        for t in targets:
            cells += [_num(x, ".3g", _MARKDOWN) for x in _error_pair(row, t.key)]
        margin = None if row.loop is None else row.loop["modulus_margin"]
        cells += [_loop_word(row, _MARKDOWN), _num(margin, ".3f", _MARKDOWN)]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


# ====================================================================== sweep
def sweep_loop_table(result: SweepResult) -> str:
    """The data-based loop check of each sweep row, as text.

    Parameters
    ----------
    result : SweepResult
        From :func:`~hlddc_opt.sampling_sweep`; without a plant model its own
        table's exact columns are empty, and this one says what the data tell.

    Returns
    -------
    str
        A blank line, a title and ``T``, method, verdict, modulus margin per
        designed row.
    """
    lw = max([13, *(len(r.label) for r in result.rows)])
    lines = [
        "",
        "data-based loop check (no plant model): stable? and modulus margin min|1 + L|",
        f"{'T':>7} {'method':<{lw}} {'loop':>9} {'margin':>7}",
    ]
    for r in result.rows:
        if not r.ok:
            continue
        st = _verdict_word(r.loop_check_stable, r.loop_verdict, _TEXT)
        m = r.loop_modulus_margin
        ms = "-" if m is None or not np.isfinite(m) else f"{m:.3f}"
        lines.append(f"{r.sampling_time:7.4g} {r.label:<{lw}} {st:>9} {ms:>7}")
    return "\n".join(lines)
