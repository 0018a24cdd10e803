"""The report's plain data: what ``report.json`` holds, before it is written.

:func:`model_summary` and :func:`data_summary` say what a model and a data set are;
a :class:`PlantSection` is one plant of a report; ``_document`` gathers the inputs,
the targets, the candidates' entries (:meth:`Assessment.to_dict
<hlddc_opt.analysis.assess.Assessment.to_dict>` with the design's diagnostics), the
plants, the figures and the conventions (:data:`CONVENTIONS`) into one document, which
:func:`hlddc_opt.report.write.write_report` writes as strict JSON and
:mod:`hlddc_opt.report.markdown` renders as ``report.md``.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from .._json import jsonable, versions
from .._models import ss_matrices
from ..analysis.assess import Assessment, Target
from ..data import FrequencyData
from ..loop_margins import Margins

__all__ = ["CONVENTIONS", "MIMO_CONVENTIONS", "PlantSection", "data_summary", "model_summary"]

#: What the conventions say for square p × p designs, in place of the SISO wording.
MIMO_CONVENTIONS = {
    "interpolation_error": "||K(z_i) - Psi_i||_F / ||Psi_i||_F (Frobenius norms)",
    "step_responses": "y[i][j]: output i for a unit step on reference channel j",
    "loop_check": "winding of det(I + P_d-(z) K(z)) around 0 on the unit circle",
}

#: How the report's numbers are to be read (recorded in ``report.json``).
CONVENTIONS = {
    "sampler": "y_k = y(kT-), just before the hold switches",
    "discrete_plant": "P_d-(z) = P_d(z) - P_inf (1 - z^-1)",
    "holder": "R(s) = (1 - exp(-sT))/(sT)",
    "interpolation_error": "|K(z_i) - Psi_i| / |Psi_i|",
    "complex_numbers": "[re, im]",
}


@dataclass(frozen=True, eq=False)
class PlantSection:
    """One plant of a report: the candidates assessed on it and the design's margins.

    A report of one controller for several plants has one section per plant; a single
    plant may have one too (its margins table and figure).

    Attributes
    ----------
    label : str
        The plant's name in tables and legends (the data file's name).
    assessments : sequence of Assessment
        The candidates on this plant (its model and its data,
        :func:`~hlddc_opt.analysis.assess`), in the order of the report's candidates.
    targets : sequence of Target
        This plant's targets (their keys unique in the report).
    margins : Margins or None
        The design's loop on this plant (:attr:`hlddc_opt.PlantResult.margins`).
    design : str or None
        The label of the design the margins are of.
    tracking_ise : float or None
        The design's step-tracking ISE predicted from this plant's data.
    bounds : dict
        The hard bounds' peaks on this plant's loop grid, by key (``"S"``, ``"KS"``,
        ``"T"``): ``{"what", "peak", "omega"}`` (``|W·X|`` at most 1 when met).
    data : FrequencyData or None
        The plant data.
    """

    label: str
    assessments: Sequence[Assessment] = field(default=(), repr=False)
    targets: Sequence[Target] = field(default=(), repr=False)
    margins: Margins | None = field(default=None, repr=False)
    design: str | None = None
    tracking_ise: float | None = None
    bounds: dict = field(default_factory=dict)
    data: FrequencyData | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """The plant's name, data, candidates, margins, tracking ISE and bounds, plain."""
        return jsonable(
            {
                "label": self.label,
                "data": None if self.data is None else data_summary(self.data),
                "designs": [a.to_dict() for a in self.assessments],
                "design": self.design,
                "margins": None if self.margins is None else self.margins.to_dict(),
                "tracking_ise": self.tracking_ise,
                "bounds": self.bounds,
            }
        )


# ===================================================================== inputs
def model_summary(model: ct.LTI) -> dict[str, Any]:
    """Numerator and denominator of a SISO model, for a report's inputs.

    Parameters
    ----------
    model : control.LTI
        SISO model; or a p × m one, summarised by its ``shape`` and, for a
        transfer matrix, the ``num`` and ``den`` of each entry (``entries``, p
        lists of m), for a state space its matrices (``state_space``).

    Returns
    -------
    dict
        ``{"num", "den"}`` (arrays); MIMO: ``{"shape", "entries"}`` or
        ``{"shape", "state_space"}``.

    Examples
    --------
    >>> import control as ct
    >>> from hlddc_opt.report import model_summary
    >>> m = ct.tf([[[1], [0]], [[0], [2]]], [[[1, 1], [1]], [[1], [1, 2]]])
    >>> s = model_summary(m)
    >>> s["shape"], s["entries"][1][1]["den"].tolist()
    ([2, 2], [1.0, 2.0])
    """
    if (model.noutputs, model.ninputs) != (1, 1):
        shape = [int(model.noutputs), int(model.ninputs)]
        if isinstance(model, ct.StateSpace):
            return {
                "shape": shape,
                "state_space": dict(zip("ABCD", ss_matrices(model), strict=True)),
            }
        return {
            "shape": shape,
            "entries": [
                [
                    {"num": np.asarray(n, dtype=float), "den": np.asarray(d, dtype=float)}
                    for n, d in zip(nr, dr, strict=True)
                ]
                for nr, dr in zip(model.num, model.den, strict=True)
            ],
        }
    t = model if isinstance(model, ct.TransferFunction) else ct.tf(model)
    return {"num": np.asarray(t.num[0][0]), "den": np.asarray(t.den[0][0])}


def data_summary(data: FrequencyData) -> dict[str, Any]:
    """Points, band and shape of frequency data, for a report's inputs.

    Parameters
    ----------
    data : FrequencyData
        The data.

    Returns
    -------
    dict
        ``{"points", "band_rad_s", "shape", "std", "unstable_poles"}``: ``std`` is None
        or the median and largest relative standard deviation (``{"median", "max"}``),
        ``unstable_poles`` the declared count (None: not declared).
    """
    std = None
    if data.std is not None:
        std = {"median": float(np.median(data.std)), "max": float(np.max(data.std))}
    return {
        "points": data.nfreq,
        "band_rad_s": [float(data.omega[0]), float(data.omega[-1])],
        "shape": list(data.shape),
        "std": std,
        "unstable_poles": data.unstable_poles,
    }


# ==================================================================== entries
def _entry(a: Assessment, targets: Sequence[Target]) -> dict:
    """The assessment's plain data, the target titles and the design's diagnostics."""
    out = a.to_dict()
    if not out["available"]:
        return out
    titles = {t.key: t.title for t in targets}
    out["interpolation_error"] = {
        k: {**v, "target": titles.get(k)} for k, v in out["interpolation_error"].items()
    }
    res = a.candidate.result
    out["design"] = res.to_dict() if res is not None else None
    return out


def _document(
    title: str,
    assessments: Sequence[Assessment],
    *,
    sampling_time: float,
    reference: ct.LTI,
    inputs: Mapping[str, Any],
    targets: Sequence[Target],
    figs: dict[str, str],
    problems: list[str],
    extra: Mapping[str, Any] | None,
    sections: Sequence[PlantSection] = (),
) -> dict:
    mimo = (reference.noutputs, reference.ninputs) != (1, 1)
    if mimo:
        reference_model = model_summary(reference)
    else:
        num_den = jsonable(reference)
        reference_model = {"num": num_den["num"], "den": num_den["den"]}
    doc = {
        "report": "hlddc_opt",
        "title": title,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "inputs": dict(inputs),
        "reference_model": reference_model,
        "sampling_time": float(sampling_time),
        "nyquist_frequency": float(np.pi / sampling_time),
        "targets": [
            {
                "key": t.key,
                "title": t.title,
                "symbol": t.symbol,
                "points": int(t.data.nfreq),
                "band": [float(t.data.omega[0]), float(t.data.omega[-1])],
            }
            for t in targets
        ],
        "designs": [_entry(a, targets) for a in assessments],
        "plants": [sec.to_dict() for sec in sections],
        "figures": figs,
        "problems": problems,
        "versions": versions(),
        "conventions": {**CONVENTIONS, **(MIMO_CONVENTIONS if mimo else {})},
    }
    if extra:
        doc["extra"] = dict(extra)
    return doc
