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
from .._json import PlainData, jsonable
from .._memo import Memo, shared_call, sharing
from ..analysis.assess import Assessment, Candidate, Target, _assess_one
from ..analysis.sampled import evaluate
from ..data import FrequencyData, as_frequency_data, check_sampling_time, target_grid
from ..denoise import denoise
from ..ideal import ideal_discrete
from ..loop import loop_plant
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
        The data-based loop check.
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
    loop_modulus_margin: float = math.nan
    design_time: float = math.nan
    status: str | None = None
    initial_objective: float = math.nan
    final_objective: float = math.nan
    start_ise: float = math.nan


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
                f"{'-' if r.order is None else r.order:>2} "
                f"{r.pole_radius:7.4f} {st:>6} {r.spectral_radius:7.4f} {r.ise:9.3e} "
                f"{r.overshoot:6.2f} {r.settling_time:7.3f} {r.max_error_note:7.3f} "
                f"{r.median_error_note:7.4f} {r.max_error_exact:7.3f} {r.median_error_exact:7.4f} "
                f"{r.design_time:7.3f}" + ("" if r.ok else f"  {r.error}")
            )
        lines.append("e: error on the note's target; e*: on the aliasing-aware target")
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
    data: FrequencyData,
    reference: ct.LTI,
    periods: ArrayLike,
    *,
    order: int,
    methods: Sequence = DEFAULT_METHODS,
    plant: ct.LTI | None = None,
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
    data : FrequencyData
        Continuous plant data, ideally reaching well beyond the Nyquist
        frequency of the smallest period (they feed the aliasing terms).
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
    plant : control.LTI, optional
        Plant model for the exact loop analysis; without it, the loop is
        checked from the data only (:func:`loop_check`).
    grid_points : int, optional
        Size of the target grid at each period (:func:`target_grid`).
    grid_low : float, optional
        Lowest target frequency (rad/s); default: the lowest data frequency.
    lddc_data : FrequencyData, optional
        Data for the continuous L-DDC of the Tustin baseline; default: `data`
        thinned to 200 log-spread points.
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

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> res = ho.sampling_sweep(ex.measured_data(300), ex.reference, [0.5, 1.0], order=2,
    ...                         methods=["tustin", "exact-loewner"], plant=ex.plant)
    >>> [(r.sampling_time, r.label, r.ok, bool(r.stable)) for r in res.rows]
    [(0.5, 'tustin', True, True), (0.5, 'exact-loewner', True, True),
     (1.0, 'tustin', True, True), (1.0, 'exact-loewner', True, True)]
    """
    data = as_frequency_data(data, "data", continuous=True)
    periods = [check_sampling_time(t, "periods") for t in np.atleast_1d(periods)]
    specs = _as_methods(methods)
    inputs = _Inputs(
        data=data,
        reference=reference,
        plant=plant,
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
        },
    )


@dataclass(frozen=True, eq=False)
class _Inputs:
    """What every task of a sweep reads (plain data: it is pickled to the workers)."""

    data: FrequencyData
    reference: ct.LTI
    plant: ct.LTI | None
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
    """What the designs of one period share: target grid, targets, the loop check's plant,
    and the memo of the pieces derived so far (:mod:`hlddc_opt._memo`)."""

    sampling_time: float
    grid: NDArray
    targets: list[Target]
    loop_plant: tuple[FrequencyData, list[str]] | None
    loop_error: str | None
    memo: Memo | None = None


def _period_task(job: tuple[_Inputs, float]) -> _Period:
    """Task: the pieces of period ``T`` every method's design and assessment use."""
    inputs, T = job
    data = inputs.data
    with sharing(inputs.memo, enabled=inputs.memo is not None) as memo:
        g = target_grid(data, T, inputs.grid_points, low=inputs.grid_low)
        pd, pd_error = None, None
        try:
            pd = loop_plant(data, T, n=_LOOP_POINTS)
        except (ValueError, np.linalg.LinAlgError) as exc:
            pd_error = " ".join(
                f"data-based loop check not possible: {type(exc).__name__}: {exc}".split()
            )
        targets = _targets(data, inputs.reference, T, g)
        if memo is not None and inputs.designs:
            # the decision every design with denoise="auto" makes first, as it calls it
            # (hlddc_opt.context._denoised): once here, not once per design
            shared_call(denoise, data, force=False)
    return _Period(T, g, targets, pd, pd_error, memo)


def _row_task(job: tuple[_Inputs, _Period, Route]) -> SweepRow:
    """Task: one method's design at one period, assessed, as a row."""
    inputs, period, spec = job
    with sharing(period.memo, enabled=period.memo is not None):
        return _row(inputs, period, spec)


def _row(inputs: _Inputs, period: _Period, spec: Route) -> SweepRow:
    T = period.sampling_time
    extra = inputs.design_options.get(spec.method, {})
    cand, dtime = _design(
        spec, inputs.data, inputs.reference, T, inputs.order, period.grid, inputs.lddc_data, extra
    )
    if not cand.available:
        return _one_row(T, spec, cand, dtime, Assessment(candidate=cand))
    a = _assess_one(
        cand,
        reference=inputs.reference,
        plant=inputs.plant,
        loop_plant_data=period.loop_plant,
        loop_error=period.loop_error,
        targets=period.targets,
        t_final=inputs.t_final,
    )
    start = math.nan
    res = cand.result
    if inputs.plant is not None and res is not None and res.refinement is not None:
        # the refinements on one target start from the same Loewner design: simulated once
        start = shared_call(
            evaluate, inputs.plant, inputs.reference, res.initial, inputs.t_final
        ).ise
    return _one_row(T, spec, cand, dtime, a, start)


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
    data: FrequencyData,
    reference: ct.LTI,
    T: float,
    order: int,
    grid: NDArray,
    lddc_data: FrequencyData,
    extra: dict,
) -> tuple[Candidate, float]:
    """The route's design at period `T` as a candidate (a failure is a candidate too)."""
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            # the default route chooses its own grid from the data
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


def _one_row(
    T: float, spec: Route, cand: Candidate, dtime: float, a: Assessment, start: float = math.nan
) -> SweepRow:
    """The sweep row of one assessed design."""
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
    for key, err in a.errors.items():
        kw[f"max_error_{key}"] = float(np.max(err))
        kw[f"median_error_{key}"] = float(np.median(err))
    if a.evaluation is not None:
        # the loop metrics SweepRow has columns for (the evaluation may report more)
        kw.update({k: v for k, v in a.evaluation.to_dict().items() if k in _ROW_FIELDS})
    if a.loop is not None:
        kw["loop_check_stable"] = a.loop.stable
        kw["loop_modulus_margin"] = a.loop.modulus_margin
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
        start_ise=float(start),
        **kw,
    )
