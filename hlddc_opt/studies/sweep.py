"""Sampling-period study: every design method at every period, one table.

The note finds HLDDC "very sensitive to the sampling period"; this module
measures it. For each period T and each method it designs a controller from the
same plant data, then reports the controller poles, the loop (exactly from a
plant model when one is given, else by the data-based Nyquist check), the step
metrics and the interpolation errors on the note's target and on the
aliasing-aware target. A design that fails is a row with its error message, not
an exception. The designs can run in parallel, on any ``concurrent.futures``
executor (a process pool, a Dask cluster: :mod:`hlddc_opt.studies.parallel`), with the
same rows as a serial run.

Several plants (one data set per plant, as :func:`hlddc_opt.design` takes them, and
optionally one model per plant): each row's design is one controller for every plant
(the Tustin baseline: that of the first data set, :func:`hlddc_opt.tustin_baseline`),
measured on every plant (:attr:`SweepRow.plants`); the row's metrics are the worst case
over the plants (:attr:`SweepRow.worst_plant` says which). One data set, given alone or
in a list of one, gives the same rows.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, field, fields

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import defaults
from .._format import readable
from .._json import PlainData, jsonable
from .._memo import Memo, shared_call, sharing
from ..analysis.assess import Assessment, Candidate, Target, _assess_one, loop_inputs
from ..analysis.sampled import evaluate
from ..context import plant_sequence
from ..data import FrequencyData, check_sampling_time, target_grid
from ..denoise import denoise
from ..ideal import ideal_discrete
from .catalogue import AWARE_TARGET, NOTE_TARGET, ROUTES, SWEEP, Route, build, routes
from .parallel import map_tasks

__all__ = ["DEFAULT_METHODS", "SweepResult", "SweepRow", "sampling_sweep"]

#: (label, method, options) of the sweep (:data:`hlddc_opt.studies.catalogue.SWEEP`): the
#: note's target and the aliasing-aware one.
DEFAULT_METHODS: tuple[Route, ...] = routes(SWEEP)

#: The two targets the errors are measured on: SweepRow's ``*_note`` and ``*_exact``.
# the two targets the errors are measured on (ideal_discrete's keywords only)
_TARGETS = (
    ("note", {k: v for k, v in NOTE_TARGET.items() if k != "target"}),
    ("exact", AWARE_TARGET),
)
#: Grid of the data-based loop check (the default of :func:`~hlddc_opt.analysis.assess`).
_LOOP_POINTS = 2000
#: The designs of a period share what they derive alike (the denoising decision, the
#: targets, the loop plant, the tracking objective, the Loewner routes:
#: :mod:`hlddc_opt._memo`); False: every design derives everything itself (the rows are
#: the same, bitwise; ``tests/studies/test_sweep.py`` checks it).
SHARE = True


@dataclass(frozen=True)
class SweepRow(PlainData):
    """One design at one period (JSON-friendly; NaN where not applicable).

    Attributes
    ----------
    sampling_time : float
        The period T (s).
    label, method : str
        The route's label and method (:mod:`hlddc_opt.studies.catalogue`).
    ok : bool
        Whether the design was made; `error` says why not.
    error : str or None
        The design's error, on one line.
    order : int or None
        Controller order.
    poles : list of [float, float]
        Controller poles as ``[re, im]``.
    pole_radius, free_pole_radius : float
        Largest pole modulus, of all poles and of those away from ``z = 1``.
    stable, spectral_radius, ise, overshoot, settling_time, u_max
        The exact loop (:class:`~hlddc_opt.Evaluation`), with a plant model.
    max_error_note, median_error_note : float
        Relative interpolation error on the note's target.
    max_error_exact, median_error_exact : float
        Relative interpolation error on the aliasing-aware target.
    loop_check_stable : bool or None
        The data-based loop check (None: undecided or marginal, or no check).
    loop_verdict : str or None
        Its verdict: ``"stable"``, ``"unstable"``, ``"marginal"`` or ``"undecided"``
        (:class:`~hlddc_opt.LoopCheck`); None without a check.
    loop_modulus_margin : float
        Its modulus margin ``min |1 + L|``.
    design_time : float
        Time of the design (s).
    status : str or None
        The refinement's status.
    initial_objective, final_objective : float
        The refinement's objective before and after.
    start_ise : float
        ISE of the refinement's start (its Loewner design), with a plant model.
    plants : list of dict
        The same loop metrics per plant (one entry per data set): ``stable``,
        ``spectral_radius``, ``ise``, ``overshoot``, ``settling_time``, ``u_max``, the
        ``max_error_*``/``median_error_*`` on that plant's targets,
        ``loop_check_stable``, ``loop_verdict``, ``loop_modulus_margin``, ``start_ise``.
        The row's own fields are their worst case: ``stable`` (True only if every
        loop is; None without models), the largest ``spectral_radius``, ``ise``,
        ``overshoot``, ``settling_time``, ``u_max``, errors and ``start_ise``,
        ``loop_check_stable`` (False if one is, else None if one is undecided), the
        worst ``loop_verdict`` (unstable, undecided, marginal, stable; None if a plant
        has no check), the smallest ``loop_modulus_margin``; NaN when a plant's value
        is missing.
    worst_plant : int or None
        Index of the worst plant: the first whose exact loop is unstable, else the one
        with the largest ISE (with models); without models, the first whose loop check
        is not stable, else the smallest modulus margin. None for a failed design.
    """

    sampling_time: float
    label: str
    method: str
    ok: bool
    error: str | None = None
    order: int | None = None
    poles: list = field(default_factory=list)
    pole_radius: float = math.nan
    free_pole_radius: float = math.nan
    stable: bool | None = None
    spectral_radius: float = math.nan
    ise: float = math.nan
    overshoot: float = math.nan
    settling_time: float = math.nan
    u_max: float = math.nan
    max_error_note: float = math.nan
    median_error_note: float = math.nan
    max_error_exact: float = math.nan
    median_error_exact: float = math.nan
    loop_check_stable: bool | None = None
    loop_verdict: str | None = None
    loop_modulus_margin: float = math.nan
    design_time: float = math.nan
    status: str | None = None
    initial_objective: float = math.nan
    final_objective: float = math.nan
    start_ise: float = math.nan
    plants: list = field(default_factory=list)
    worst_plant: int | None = None


@dataclass(frozen=True, eq=False)
class SweepResult:
    """All rows of a sweep, with the options used.

    Attributes
    ----------
    rows : list of SweepRow
        Period by period, method by method.
    periods : list of float
        The periods (s).
    labels : list of str
        The method labels, in order.
    options : dict
        Order, grid, methods, data band and whether a plant model was used.
    """

    rows: list[SweepRow]
    periods: list[float]
    labels: list[str]
    options: dict

    def select(self, label: str) -> list[SweepRow]:
        """Rows of one method label, in period order."""
        return [r for r in self.rows if r.label == label]

    def to_dict(self) -> dict:
        """JSON-friendly dict (NaN and inf become None, through :mod:`hlddc_opt._json`)."""
        rows = [asdict(r) for r in self.rows]
        return jsonable({"options": self.options, "periods": self.periods, "rows": rows})

    def table(self) -> str:
        """The rows as a fixed-width text table."""
        head = (
            f"{'T':>7} {'method':<13} {'ok':>3} {'n':>2} {'|p|max':>7} {'stable':>6} {'rho':>7} "
            f"{'ISE':>9} {'OS%':>6} {'t_s':>7} {'max e':>7} {'med e':>7} {'max e*':>7} "
            f"{'med e*':>7} {'time s':>7}"
        )
        lines = [head, "-" * len(head)]
        for r in self.rows:
            st = "-" if r.stable is None else ("yes" if r.stable else "NO")
            lines.append(
                f"{r.sampling_time:7.4g} {r.label:<13} {'y' if r.ok else 'n':>3} "
                f"{'-' if r.order is None else r.order:>2} {readable(r.pole_radius, '7.4f')} "
                f"{st:>6} {readable(r.spectral_radius, '7.4f')} {r.ise:9.3e} "
                f"{readable(r.overshoot, '6.2f')} {readable(r.settling_time, '7.3f')} "
                f"{readable(r.max_error_note, '7.3f')} {readable(r.median_error_note, '7.4f')} "
                f"{readable(r.max_error_exact, '7.3f')} {readable(r.median_error_exact, '7.4f')} "
                f"{r.design_time:7.3f}" + ("" if r.ok else f"  {r.error}")
            )
        lines.append("e: error on the note's target; e*: on the aliasing-aware target")
        n = int(self.options.get("plants", 1))
        if n > 1:
            lines.append(f"stable..e*: the worst case over the {n} plants (SweepRow.plants)")
        return "\n".join(lines)


def _as_methods(methods: Sequence) -> list[Route]:
    out = []
    for m in methods:
        if isinstance(m, str):
            match = [d for d in DEFAULT_METHODS if d.label == m]
            if not match:  # any other design of the catalogue (not a printed controller)
                match = [r for r in ROUTES if r.label == m and r.method != "note"]
            if not match:
                names = [d.label for d in DEFAULT_METHODS]
                raise ValueError(
                    f"`methods`: unknown label {m!r}; known: {names} and the designs of "
                    "hlddc_opt.studies.catalogue.ROUTES."
                )
            out.append(match[0])
        else:
            label, method, opts = m
            out.append(Route(str(label), str(method), dict(opts)))
    return out


def sampling_sweep(
    data: FrequencyData | Sequence[FrequencyData],
    reference: ct.LTI,
    periods: ArrayLike,
    *,
    order: int,
    methods: Sequence = DEFAULT_METHODS,
    plant: ct.LTI | Sequence[ct.LTI] | None = None,
    grid_points: int = defaults.SWEEP_GRID,
    grid_low: float | None = None,
    lddc_data: FrequencyData | None = None,
    design_options: dict | None = None,
    t_final: float | None = None,
    progress: bool | Callable[[int, int, str], None] = False,
    executor: Executor | None = None,
) -> SweepResult:
    """Design with every method at every sampling period and measure the loops.

    Each (period, method) design and its assessment is one task of
    :func:`~hlddc_opt.studies.parallel.map_tasks`: with an `executor` they run in
    parallel, and the rows are the same as in a serial run, in the same order
    (every number but the wall time `design_time`). What the designs of one
    period share (target grid, targets, the discrete plant of the loop check, the
    denoising decision) is computed once per period, as a task of its own, and what
    several designs derive alike (targets, loop plant, tracking objective, Loewner
    route: :mod:`hlddc_opt._memo`) once: serially, once per sweep; on an executor, once
    per task, the period's pieces travelling with its tasks.

    Parameters
    ----------
    data : FrequencyData or sequence of FrequencyData
        Continuous plant data, ideally reaching well beyond the Nyquist
        frequency of the smallest period (they feed the aliasing terms); or one data
        set per plant: every design is one controller for all (module notes), each
        keeping its own target grid.
    reference : control.LTI
        Continuous reference model.
    periods : array_like
        Sampling periods T (s).
    order : int
        Controller order for every method.
    methods : sequence, optional
        Labels of :data:`DEFAULT_METHODS` or ``(label, method, options)``
        tuples; ``method`` is ``"tustin"`` or a :func:`design` method and
        ``options`` are passed to it.
    plant : control.LTI or sequence of control.LTI, optional
        Plant model for the exact loop analysis; without it, the loop is
        checked from the data only (:func:`loop_check`). With several data sets, one
        model per data set, in the same order.
    grid_points : int, optional
        Size of the target grid at each period (:func:`target_grid`): the design's
        grid with one data set; with several, the grid of the errors only (each
        design chooses its grids from its data, as :func:`hlddc_opt.design` does).
    grid_low : float, optional
        Lowest target frequency (rad/s); default: the lowest data frequency.
    lddc_data : FrequencyData, optional
        Data for the continuous L-DDC of the Tustin baseline; default: `data` (the
        first data set) thinned to 200 log-spread points.
    design_options : dict, optional
        Extra options per method name, e.g. ``{"convex": {"integrator": True}}``.
    t_final : float, optional
        Horizon of the step responses.
    progress : bool or callable, optional
        ``True``: a tqdm bar on stderr when stderr is a terminal (nothing
        otherwise); a callable ``f(i, n, label)``, called as each design is
        done (``i`` of ``n``, label ``"T=... method"``).
    executor : concurrent.futures.Executor, optional
        Where the tasks run, e.g. ``ProcessPoolExecutor(2)`` or
        ``dask.distributed.Client(...).get_executor()``
        (:func:`~hlddc_opt.studies.parallel.dask_executor`); default: serially here.
        The inputs travel to it by pickle.

    Returns
    -------
    SweepResult

    Raises
    ------
    ValueError
        An empty sequence of data sets, data sets of different shapes, or not one
        model per data set.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> res = ho.sampling_sweep(ex.measured_data(300), ex.reference, [0.5, 1.0], order=2,
    ...                         methods=["tustin", "exact-loewner"], plant=ex.plant)
    >>> [(r.sampling_time, r.label, r.ok, bool(r.stable)) for r in res.rows]
    [(0.5, 'tustin', True, True), (0.5, 'exact-loewner', True, True),
     (1.0, 'tustin', True, True), (1.0, 'exact-loewner', True, True)]

    Two plants (the motor and a heavier load), one controller per row, the worst case:

    >>> import control as ct
    >>> heavy = ct.tf(ex.plant.num[0][0], [0.007, 0.07, 0.1001])
    >>> w = ex.measured_data(300).omega
    >>> two = [ex.measured_data(300), ho.FrequencyData.from_model(heavy, w)]
    >>> res = ho.sampling_sweep(two, ex.reference, [1.0], order=2, methods=["exact-loewner"],
    ...                         plant=[ex.plant, heavy])
    >>> r = res.rows[0]
    >>> len(r.plants), r.ise == max(p["ise"] for p in r.plants), bool(r.stable)
    (2, True, True)
    """
    datas, plants = _plants(data, plant)
    data = datas[0]
    periods = [check_sampling_time(t, "periods") for t in np.atleast_1d(periods)]
    specs = _as_methods(methods)
    inputs = _Inputs(
        data=datas,
        reference=reference,
        plant=plants,
        order=order,
        grid_points=grid_points,
        grid_low=grid_low,
        lddc_data=data.thin(200) if lddc_data is None else lddc_data,
        design_options=dict(design_options or {}),
        t_final=t_final,
        memo=Memo() if SHARE else None,
        designs=any(spec.method not in ("tustin", "note") for spec in specs),
    )
    shared = map_tasks(_period_task, [(inputs, T) for T in periods], executor=executor)
    jobs = [(inputs, p, spec) for p in shared for spec in specs]
    labels = [f"T={p.sampling_time:g} {spec.label}" for _, p, spec in jobs]
    rows = map_tasks(_row_task, jobs, executor=executor, progress=progress, labels=labels)
    return SweepResult(
        rows=rows,
        periods=[float(t) for t in periods],
        labels=[s[0] for s in specs],
        options={
            "order": order,
            "grid_points": grid_points,
            "grid_low": grid_low,
            "methods": [[s[0], s[1], {k: str(v) for k, v in s[2].items()}] for s in specs],
            "data_band": [float(data.omega[0]), float(data.omega[-1])],
            "data_points": data.nfreq,
            "plant_model": plant is not None,
            "plants": len(datas),
        },
    )


def _is_sequence(x: object) -> bool:
    return isinstance(x, Sequence) and not isinstance(x, str)


def _plants(data: object, plant: object) -> tuple[tuple[FrequencyData, ...], tuple | None]:
    """The data sets (checked, one or several) and the models (None, or one per set)."""
    datas = plant_sequence(data)
    if plant is None:
        return datas, None
    models = tuple(plant) if _is_sequence(plant) else (plant,)
    if len(models) != len(datas):
        raise ValueError(
            f"`plant` must be one model per data set ({len(datas)}), got {len(models)}."
        )
    return datas, models


@dataclass(frozen=True, eq=False)
class _Inputs:
    """What every task of a sweep reads (plain data: it is pickled to the workers)."""

    data: tuple[FrequencyData, ...]
    reference: ct.LTI
    plant: tuple[ct.LTI, ...] | None
    order: int
    grid_points: int
    grid_low: float | None
    lddc_data: FrequencyData
    design_options: dict
    t_final: float | None
    memo: Memo | None = None
    designs: bool = True


@dataclass(frozen=True, eq=False)
class _Period:
    """What the designs of one period share: per plant its target grid, its targets and
    the loop check's plant (or why there is none), and the memo of the pieces derived so
    far (:mod:`hlddc_opt._memo`)."""

    sampling_time: float
    grids: list[NDArray]
    targets: list[list[Target]]
    loop_plants: list[tuple | None]
    loop_errors: list[str | None]
    memo: Memo | None = None


def _period_task(job: tuple[_Inputs, float]) -> _Period:
    """Task: the pieces of period ``T`` every method's design and assessment use."""
    inputs, T = job
    grids, targets, pds, errors = [], [], [], []
    with sharing(inputs.memo, enabled=inputs.memo is not None) as memo:
        for data in inputs.data:
            g = target_grid(data, T, inputs.grid_points, low=inputs.grid_low)
            pd, pd_error = None, None
            try:
                pd = loop_inputs(data, T, n=_LOOP_POINTS)
            except (ValueError, np.linalg.LinAlgError) as exc:
                pd_error = " ".join(
                    f"data-based loop check not possible: {type(exc).__name__}: {exc}".split()
                )
            grids.append(g)
            targets.append(_targets(data, inputs.reference, T, g))
            pds.append(pd)
            errors.append(pd_error)
            if memo is not None and inputs.designs:
                # the decision every design with denoise="auto" makes first, as it calls
                # it (hlddc_opt.context._denoised): once here, not once per design
                shared_call(denoise, data, force=False)
    return _Period(T, grids, targets, pds, errors, memo)


def _row_task(job: tuple[_Inputs, _Period, Route]) -> SweepRow:
    """Task: one method's design at one period, assessed on every plant, as a row."""
    inputs, period, spec = job
    with sharing(period.memo, enabled=period.memo is not None):
        return _row(inputs, period, spec)


def _row(inputs: _Inputs, period: _Period, spec: Route) -> SweepRow:
    T = period.sampling_time
    extra = inputs.design_options.get(spec.method, {})
    several = len(inputs.data) > 1
    # one data set: designed on the sweep's grid; several: each keeps the design's own
    data = list(inputs.data) if several else inputs.data[0]
    grid = None if several else period.grids[0]
    cand, dtime = _design(
        spec, data, inputs.reference, T, inputs.order, grid, inputs.lddc_data, extra
    )
    if not cand.available:
        return _one_row(T, spec, cand, dtime, [Assessment(candidate=cand)])
    res = cand.result
    assessments, starts = [], []
    for i in range(len(inputs.data)):
        model = None if inputs.plant is None else inputs.plant[i]
        assessments.append(
            _assess_one(
                cand,
                reference=inputs.reference,
                plant=model,
                loop_plant_data=period.loop_plants[i],
                loop_error=period.loop_errors[i],
                targets=period.targets[i],
                t_final=inputs.t_final,
            )
        )
        start = math.nan
        if model is not None and res is not None and res.refinement is not None:
            # the refinements on one target start from the same Loewner design: simulated
            # once
            start = shared_call(evaluate, model, inputs.reference, res.initial, inputs.t_final).ise
        starts.append(start)
    return _one_row(T, spec, cand, dtime, assessments, starts)


def _targets(data: FrequencyData, reference: ct.LTI, T: float, grid: NDArray) -> list[Target]:
    """The note's target and the aliasing-aware one at period `T` (those that exist)."""
    out = []
    for key, opts in _TARGETS:
        try:
            # the call of hlddc_opt.context._plant: the designs on this target share it
            tgt, _ = shared_call(
                ideal_discrete,
                data,
                reference,
                T,
                grid=grid,
                aliasing=opts["aliasing"],
                reference_sampling=opts["reference_sampling"],
                feedthrough=None,
                full_output=True,
            )
        except (ValueError, np.linalg.LinAlgError):
            continue
        out.append(Target(key, key, key, tgt))
    return out


def _design(
    spec: Route,
    data: FrequencyData | list[FrequencyData],
    reference: ct.LTI,
    T: float,
    order: int,
    grid: NDArray | None,
    lddc_data: FrequencyData,
    extra: dict,
) -> tuple[Candidate, float]:
    """The route's design at period `T` as a candidate (a failure is a candidate too)."""
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            # the default route chooses its own grid from the data (several data sets:
            # every route does)
            g = None if spec.method == "default" else grid
            made = build(spec, data, reference, T, order, grid=g, lddc_data=lddc_data, **extra)
    except (ValueError, RuntimeError, np.linalg.LinAlgError, ArithmeticError) as exc:
        failure = f"{type(exc).__name__}: {exc}".splitlines()[0][:200]
        return Candidate(spec.label, failure=failure), time.perf_counter() - t0
    dtime = time.perf_counter() - t0
    if isinstance(made, ct.LTI):
        return Candidate(spec.label, made, kind=spec.kind), dtime
    return Candidate.from_result(spec.label, made, kind=spec.kind), dtime


_ROW_FIELDS = frozenset(f.name for f in fields(SweepRow))
#: the per-plant metrics of a row (SweepRow.plants) and how the row's worst case is taken
_LARGEST = ("spectral_radius", "ise", "overshoot", "settling_time", "u_max", "start_ise")


def _plant_metrics(a: Assessment, start: float) -> dict:
    """One plant's loop metrics of a row: the exact loop, the errors, the loop check."""
    kw: dict = {
        "stable": None,
        **dict.fromkeys(_LARGEST, math.nan),
        "loop_check_stable": None,
        "loop_verdict": None,
        "loop_modulus_margin": math.nan,
    }
    for key, err in a.errors.items():
        kw[f"max_error_{key}"] = float(np.max(err))
        kw[f"median_error_{key}"] = float(np.median(err))
    if a.evaluation is not None:
        # the loop metrics SweepRow has columns for (the evaluation may report more)
        kw.update({k: v for k, v in a.evaluation.to_dict().items() if k in _ROW_FIELDS})
    if a.loop is not None:
        kw["loop_check_stable"] = a.loop.stable
        kw["loop_verdict"] = a.loop.verdict
        kw["loop_modulus_margin"] = a.loop.modulus_margin
    kw["start_ise"] = float(start)
    return kw


def _nan_extreme(values: list, largest: bool = True) -> float:
    vals = [math.nan if v is None else float(v) for v in values]
    if any(math.isnan(v) for v in vals):
        return math.nan
    return max(vals) if largest else min(vals)


def _worst_case(per_plant: list[dict]) -> tuple[dict, int]:
    """The row's fields from the plants' metrics (:class:`SweepRow`), and the worst plant."""
    out: dict = {}
    keys = dict.fromkeys(k for m in per_plant for k in m)
    for key in keys:
        vals = [m.get(key, math.nan) for m in per_plant]
        if key in ("stable", "loop_check_stable"):
            out[key] = False if False in vals else None if None in vals else True
        elif key == "loop_verdict":
            rank = {"stable": 0, "marginal": 1, "undecided": 2, "unstable": 3}
            out[key] = None if None in vals else max(vals, key=lambda v: rank.get(v, 2))
        elif key == "loop_modulus_margin":
            out[key] = _nan_extreme(vals, largest=False)
        else:
            out[key] = _nan_extreme(vals)
    if any(m["stable"] is not None for m in per_plant):
        bad = [i for i, m in enumerate(per_plant) if m["stable"] is False]
        ise = [m["ise"] for m in per_plant]
        worst = bad[0] if bad else int(np.nanargmax(ise)) if not np.all(np.isnan(ise)) else 0
    else:
        bad = [i for i, m in enumerate(per_plant) if m["loop_check_stable"] is not True]
        mm = np.array([m["loop_modulus_margin"] for m in per_plant], dtype=float)
        worst = bad[0] if bad else int(np.nanargmin(mm)) if not np.all(np.isnan(mm)) else 0
    return out, worst


def _one_row(
    T: float,
    spec: Route,
    cand: Candidate,
    dtime: float,
    assessments: list[Assessment],
    starts: list[float] | None = None,
) -> SweepRow:
    """The sweep row of one design assessed on every plant."""
    if not cand.available:
        return SweepRow(
            sampling_time=T,
            label=spec.label,
            method=spec.method,
            ok=False,
            error=cand.failure,
            design_time=dtime,
        )
    poles = np.atleast_1d(ct.poles(cand.controller))
    free = poles[np.abs(poles - 1.0) > 1e-9]
    kw: dict = {}
    ref = cand.result.refinement if cand.result is not None else None
    if ref is not None:
        kw["initial_objective"] = ref.initial_objective
        kw["final_objective"] = ref.final_objective
    starts = starts if starts is not None else [math.nan] * len(assessments)
    per_plant = [_plant_metrics(a, st) for a, st in zip(assessments, starts, strict=True)]
    worst, worst_plant = _worst_case(per_plant)
    kw.update({k: v for k, v in worst.items() if k in _ROW_FIELDS})
    return SweepRow(
        sampling_time=T,
        label=spec.label,
        method=spec.method,
        ok=True,
        order=int(poles.size),
        poles=[[float(p.real), float(p.imag)] for p in poles],
        pole_radius=float(np.max(np.abs(poles))) if poles.size else 0.0,
        free_pole_radius=float(np.max(np.abs(free))) if free.size else 0.0,
        design_time=dtime,
        status=None if ref is None else str(ref.status),
        plants=per_plant,
        worst_plant=worst_plant,
        **kw,
    )
