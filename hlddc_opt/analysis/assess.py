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
from ..loop import LoopCheck, loop_plant, marginal_distance, nyquist_check
from ..plant import plant_integrators, plant_zeros_at_origin
from ..realization import conditioned_realization
from ..synthesis import DesignResult
from .sampled import Evaluation, evaluate

__all__ = ["Assessment", "Candidate", "Target", "assess", "loop_inputs"]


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
            "verdict": chk.verdict,
            "verdict_reasons": list(chk.verdict_reasons),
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


def loop_inputs(
    data: FrequencyData, sampling_time: float, n: int = defaults.LOOP_GRID
) -> tuple[FrequencyData, list[str], dict[str, Any]]:
    """What every data-based loop check of one plant at one period shares, computed once.

    The discrete plant on the loop grid (:func:`~hlddc_opt.loop_plant`), why it is
    approximate, and the rest of :func:`~hlddc_opt.loop_check`'s count: the data's
    declared unstable poles, their integrators and zeros at ``s = 0``, the error of the
    discrete plant (its aliasing estimate, plus ``3 std`` when the data have a ``std``)
    and the marginal distance of their lowest frequency. :func:`assess` and the sweeps
    check each candidate with these, so that a check is the same as
    :func:`~hlddc_opt.loop_check`'s.

    Parameters
    ----------
    data : FrequencyData
        Continuous plant data.
    sampling_time : float
        T (s).
    n : int, optional
        Size of the loop grid over ``(0, π/T)``.

    Returns
    -------
    (FrequencyData, list of str, dict)
        The discrete plant, the reasons, and the keywords of
        :func:`~hlddc_opt.nyquist_check` (``plant_unstable``, ``plant_integrators``,
        ``plant_zeros``, ``error``, ``marginal``).

    Raises
    ------
    ValueError
        Data the discrete plant cannot be computed from.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> from hlddc_opt.analysis.assess import loop_inputs
    >>> P = ct.tf([1.0], [1.0, 1.0, -2.0])  # 1/((s - 1)(s + 2)), one unstable pole
    >>> d = ho.FrequencyData.from_model(P, np.logspace(-2, 3, 600)).with_response(
    ...     ho.FrequencyData.from_model(P, np.logspace(-2, 3, 600)).siso, unstable_poles=1)
    >>> pd, reasons, kw = loop_inputs(d, 0.1)
    >>> kw["plant_unstable"], kw["plant_integrators"]
    (1, 0)
    """
    pd, reasons, rel = loop_plant(data, sampling_time, n=n, full_output=True)
    err = np.where(np.isfinite(rel), rel, 0.0)
    if data.std is not None:
        err = err + 3.0 * np.interp(np.log(pd.omega), np.log(data.omega), data.std)
    kw = {
        "plant_unstable": data.unstable_poles or 0,
        "plant_integrators": plant_integrators(data),
        "plant_zeros": plant_zeros_at_origin(data),
        "error": err,
        "marginal": marginal_distance(data.omega[0], sampling_time),
    }
    return pd, list(reasons), kw


def _assess_one(
    cand: Candidate,
    *,
    reference: ct.LTI,
    plant: ct.LTI | None,
    loop_plant_data: tuple | None,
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
        # (discrete plant, reasons[, the keywords of the count: loop_inputs])
        pd, pd_reasons, *rest = loop_plant_data
        counts = rest[0] if rest else {}
        try:
            chk = nyquist_check(pd, k, reasons=pd_reasons, **counts)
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
        discrete Nyquist criterion as :func:`~hlddc_opt.loop_check` does (declared
        unstable poles, integrators, ``std`` counted), the discrete plant being computed
        once (:func:`loop_inputs`).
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
            pd = loop_inputs(data, sampling_time, n=loop_points)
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
