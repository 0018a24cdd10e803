"""One assessment path: every controller measured the same way.

:func:`assess` measures a list of :class:`Candidate` controllers (designs,
baselines, the note's printed controllers): the exact sampled-data loop when a
plant model is given (:func:`~hlddc_opt.evaluate`), the data-based discrete
Nyquist check when plant data are given (:func:`~hlddc_opt.loop.nyquist_check`
on the discrete plant computed once, :func:`~hlddc_opt.loop_plant`), and the
relative interpolation errors on each :class:`Target`. The reports, the
command line, the sweeps and the benchmarks all read their numbers from the
:class:`Assessment` it returns.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from .. import defaults
from .._json import PlainData, jsonable
from .._models import ss_matrices
from ..data import FrequencyData
from ..loop import LoopCheck, loop_plant, nyquist_check
from ..realization import conditioned_realization
from ..synthesis import DesignResult
from .sampled import Evaluation, evaluate

__all__ = ["Assessment", "Candidate", "Target", "assess"]


@dataclass(frozen=True, eq=False)
class Candidate(PlainData):
    """A controller to assess, or a design that could not be made.

    Attributes
    ----------
    label : str
        Name in tables and legends.
    controller : control.LTI or None
        Discrete SISO controller (dt = T); ``None`` when `failure` is set.
    result : DesignResult or None
        The design that produced it, when there is one (diagnostics).
    failure : str or None
        Why there is no controller (``"n/a: ..."``).
    kind : str
        ``"design"``, ``"baseline"`` or ``"note"`` (printed in the note).
    """

    label: str
    controller: ct.LTI | None = field(default=None, repr=False)
    result: DesignResult | None = field(default=None, repr=False)
    failure: str | None = None
    kind: str = "design"

    @classmethod
    def from_result(cls, label: str, result: DesignResult, *, kind: str = "design") -> Candidate:
        """Candidate from a :class:`~hlddc_opt.DesignResult`."""
        return cls(label=label, controller=result.controller, result=result, kind=kind)

    @property
    def available(self) -> bool:
        """True when there is a controller."""
        return self.controller is not None


@dataclass(frozen=True, eq=False)
class Target:
    """Discrete target data the interpolation errors are measured on.

    Attributes
    ----------
    key : str
        Identifier in JSON (``"note"``, ``"aliasing_aware"`` ...).
    title : str
        Description for a person.
    symbol : str
        Column symbol in tables (``"e"``, ``"e*"``).
    data : FrequencyData
        ``K_d*(e^{jω_iT})`` (``DesignResult.target``).
    short : str
        Short name for legends (default: `key`).
    """

    key: str
    title: str
    symbol: str
    data: FrequencyData = field(repr=False)
    short: str = ""


@dataclass(frozen=True, eq=False)
class Assessment:
    """What is known about one candidate.

    Attributes
    ----------
    candidate : Candidate
    evaluation : Evaluation or None
        Exact hybrid loop (only with a plant model).
    loop : LoopCheck or None
        Data-based loop check (only with plant data).
    loop_reasons : list of str
        Why the data-based check is approximate (the reasons of the discrete
        plant computed for it, then the check's own).
    errors : dict of str to ndarray
        Relative interpolation error per frequency, by target key.
    notes : list of str
        Problems met while assessing (a failed simulation, ...).
    """

    candidate: Candidate
    evaluation: Evaluation | None = field(default=None, repr=False)
    loop: LoopCheck | None = field(default=None, repr=False)
    loop_reasons: list = field(default_factory=list)
    errors: dict = field(default_factory=dict, repr=False)
    notes: list = field(default_factory=list)

    @property
    def label(self) -> str:
        """The candidate's label."""
        return self.candidate.label

    def to_dict(self) -> dict[str, Any]:
        """Plain data: the controller, the metrics, the errors (largest, median), the check.

        Returns
        -------
        dict
            ``label``, ``kind``, ``available``, ``failure``; when there is a
            controller also ``controller`` (coefficients, poles, zeros),
            ``metrics`` (``None`` without a plant model), ``interpolation_error``
            (``max`` and ``median`` by target key), ``loop_check`` (``None``
            without plant data) and ``notes``.
        """
        c = self.candidate
        out: dict[str, Any] = {
            "label": c.label,
            "kind": c.kind,
            "available": c.available,
            "failure": c.failure,
        }
        if not c.available:
            return out
        out["controller"] = _controller_entry(c.controller)
        ev = self.evaluation
        out["metrics"] = None
        if ev is not None:
            out["metrics"] = {**ev.to_dict(), "final_value": ev.final_value, "t_final": ev.t_final}
        out["interpolation_error"] = {
            key: {"max": float(np.max(e)), "median": float(np.median(e))}
            for key, e in self.errors.items()
        }
        out["loop_check"] = self._loop_entry()
        out["notes"] = list(self.notes)
        return out

    def _loop_entry(self) -> dict[str, Any] | None:
        chk = self.loop
        if chk is None:
            return None
        return {
            "stable": chk.stable,
            "winding": chk.winding,
            "unstable_controller_poles": chk.unstable_controller_poles,
            "circle_poles": chk.circle_poles,
            "modulus_margin": chk.modulus_margin,
            "approximate": bool(chk.approximate or self.loop_reasons),
            "reasons": self.loop_reasons,
            "grid_points": int(chk.omega.size) if chk.omega is not None else None,
        }


def _controller_entry(k: ct.LTI) -> dict[str, Any]:
    if (k.noutputs, k.ninputs) != (1, 1):
        # MIMO: the state space (a transfer matrix has no one num/den)
        a, b, c, d = ss_matrices(k) if isinstance(k, ct.StateSpace) else conditioned_realization(k)
        poles = np.linalg.eigvals(a).astype(complex) if a.size else np.zeros(0, complex)
        return {
            "dt": float(k.dt),
            "order": int(a.shape[0]),
            "shape": [k.noutputs, k.ninputs],
            "state_space": {"A": a, "B": b, "C": c, "D": d},
            "poles": poles,
            "pole_radius": float(np.max(np.abs(poles))) if poles.size else 0.0,
        }
    tf = jsonable(k)  # {"num", "den", "dt"} of a SISO model
    poles = np.atleast_1d(ct.poles(k))
    return {
        "num": tf["num"],
        "den": tf["den"],
        "dt": float(k.dt),
        "order": len(tf["den"]) - 1,
        "poles": poles,
        "zeros": np.atleast_1d(ct.zeros(k)),
        "pole_radius": float(np.max(np.abs(poles))) if poles.size else 0.0,
    }


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def _assess_one(
    cand: Candidate,
    *,
    reference: ct.LTI,
    plant: ct.LTI | None,
    loop_plant_data: tuple[FrequencyData, list[str]] | None,
    loop_error: str | None,
    targets: Sequence[Target],
    t_final: float | None,
) -> Assessment:
    k = cand.controller
    notes: list[str] = []
    ev = None
    if plant is not None:
        try:
            ev = evaluate(plant, reference, k, t_final)
        except (ValueError, np.linalg.LinAlgError, ArithmeticError) as exc:
            notes.append(f"simulation failed: {_one_line(exc)}")
    chk, reasons = None, []
    if loop_plant_data is not None:
        pd, pd_reasons = loop_plant_data
        try:
            chk = nyquist_check(pd, k, reasons=pd_reasons)
            reasons = list(chk.reasons)
        except (ValueError, np.linalg.LinAlgError) as exc:
            notes.append(f"loop check failed: {_one_line(exc)}")
    elif loop_error:
        notes.append(loop_error)
    errors = {}
    for tgt in targets:
        try:
            errors[tgt.key] = np.asarray(tgt.data.relative_error(k), dtype=float)
        except ValueError as exc:
            notes.append(f"error on {tgt.key} not computed: {_one_line(exc)}")
    return Assessment(
        candidate=cand, evaluation=ev, loop=chk, loop_reasons=reasons, errors=errors, notes=notes
    )


def assess(
    candidates: Sequence[Candidate],
    *,
    sampling_time: float,
    reference: ct.LTI,
    plant: ct.LTI | None = None,
    data: FrequencyData | None = None,
    targets: Sequence[Target] = (),
    t_final: float | None = None,
    loop_points: int = defaults.LOOP_GRID,
) -> list[Assessment]:
    """Measure every candidate: exact loop, data-based loop check, interpolation errors.

    Parameters
    ----------
    candidates : sequence of Candidate
        The controllers (and failed designs, kept as they are).
    sampling_time : float
        Sampling period T (s); every controller has dt = T.
    reference : control.LTI
        Continuous reference model M.
    plant : control.LTI, optional
        Continuous plant model; with it each loop is simulated exactly.
    data : FrequencyData, optional
        Continuous plant data (SISO); with them each loop is checked by the
        discrete Nyquist criterion, the discrete plant being computed once.
    targets : sequence of Target
        Target data for the interpolation errors.
    t_final : float, optional
        Horizon of the step responses (s).
    loop_points : int, optional
        Grid size of the data-based loop check over ``(0, π/T)``.

    Returns
    -------
    list of Assessment
        In the order of `candidates`. A simulation, check or error that cannot
        be computed is a note of its assessment, not an exception.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> from hlddc_opt.analysis import Candidate, assess
    >>> ex = ho.examples.dc_motor()
    >>> [a] = assess([Candidate("note", ex.hlddc_note)], sampling_time=ex.sampling_time,
    ...              reference=ex.reference, plant=ex.plant)
    >>> bool(a.evaluation.stable), a.loop is None
    (True, True)
    """
    pd, pd_error = None, None
    if data is not None and any(c.available for c in candidates):
        try:
            pd = loop_plant(data, sampling_time, n=loop_points)
        except (ValueError, np.linalg.LinAlgError) as exc:
            pd_error = f"data-based loop check not possible: {_one_line(exc)}"
    return [
        _assess_one(
            c,
            reference=reference,
            plant=plant,
            loop_plant_data=pd,
            loop_error=pd_error,
            targets=targets,
            t_final=t_final,
        )
        if c.available
        else Assessment(candidate=c)
        for c in candidates
    ]
