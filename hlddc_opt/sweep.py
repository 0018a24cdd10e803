"""Sampling-period study: every design method at every period, one table.

The note finds HLDDC "very sensitive to the sampling period"; this module
measures it. For each period T and each method it designs a controller from the
same plant data, then reports the controller poles, the loop (exactly from a
plant model when one is given, else by the data-based Nyquist check), the step
metrics and the interpolation errors on the note's target and on the
aliasing-aware target. A design that fails is a row with its error message, not
an exception.
"""

from __future__ import annotations

import math
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .analysis.sampled import evaluate
from .data import FrequencyData, as_frequency_data, check_sampling_time
from .design import design, tustin_baseline
from .ideal import ideal_discrete
from .loop import loop_check, loop_plant

__all__ = ["DEFAULT_METHODS", "SweepResult", "SweepRow", "sampling_sweep", "target_grid"]

NOTE = {"aliasing": 0, "reference_sampling": "note"}
EXACT = {"aliasing": "auto", "reference_sampling": "zoh"}

#: (label, method, options): the note's target and the aliasing-aware one.
DEFAULT_METHODS: tuple[tuple[str, str, dict], ...] = (
    ("tustin", "tustin", {}),
    ("loewner", "loewner", NOTE),
    ("convex", "convex", NOTE),
    ("nonlinear", "nonlinear", NOTE),
    ("loewner-aa", "loewner", EXACT),
    ("convex-aa", "convex", EXACT),
    ("nonlinear-aa", "nonlinear", EXACT),
)


def target_grid(
    data: FrequencyData, sampling_time: float, n: int = 50, *, low: float | None = None
) -> NDArray[np.float64]:
    """`n` data frequencies in ``[low, 0.95 π/T)``, log-uniformly spread (no interpolation).

    The note's rule (n log-spaced points up to ``0.95 ω_N``) applied to measured
    data: the nearest data frequency to each log-spaced point, without repeats.
    `low` defaults to the lowest data frequency.
    """
    top = 0.95 * np.pi / sampling_time
    avail = data.omega[data.omega < top]
    if low is not None:
        avail = avail[avail >= low]
    if avail.size == 0:
        raise ValueError(f"`data` has no frequency below 0.95 π/T = {top:.4g} rad/s.")
    if avail.size <= n:
        return avail
    wanted = np.logspace(np.log10(avail[0]), np.log10(avail[-1]), n)
    idx = np.unique(np.abs(np.log(avail)[:, None] - np.log(wanted)[None, :]).argmin(axis=0))
    return avail[idx]


@dataclass(frozen=True)
class SweepRow:
    """One design at one period (JSON-friendly; NaN where not applicable)."""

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


@dataclass(frozen=True, eq=False)
class SweepResult:
    """All rows of a sweep, with the options used."""

    rows: list[SweepRow]
    periods: list[float]
    labels: list[str]
    options: dict

    def select(self, label: str) -> list[SweepRow]:
        """Rows of one method label, in period order."""
        return [r for r in self.rows if r.label == label]

    def to_dict(self) -> dict:
        """JSON-friendly dict (NaN and inf become None)."""

        def clean(v: Any) -> Any:
            if isinstance(v, float) and not math.isfinite(v):
                return None
            if isinstance(v, list):
                return [clean(x) for x in v]
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            return v

        rows = [asdict(r) for r in self.rows]
        return clean({"options": self.options, "periods": self.periods, "rows": rows})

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


def _progress_bar(i: int, n: int, label: str) -> None:
    width = 30
    done = int(width * i / n)
    sys.stderr.write(f"\r[{'#' * done}{'.' * (width - done)}] {i}/{n} {label:<24}")
    if i == n:
        sys.stderr.write("\n")
    sys.stderr.flush()


def _as_methods(methods: Sequence) -> list[tuple[str, str, dict]]:
    out = []
    for m in methods:
        if isinstance(m, str):
            match = [d for d in DEFAULT_METHODS if d[0] == m]
            if not match:
                names = [d[0] for d in DEFAULT_METHODS]
                raise ValueError(f"`methods`: unknown label {m!r}; known: {names}.")
            out.append(match[0])
        else:
            label, method, opts = m
            out.append((str(label), str(method), dict(opts)))
    return out


def sampling_sweep(
    data: FrequencyData,
    reference: ct.LTI,
    periods: ArrayLike,
    *,
    order: int,
    methods: Sequence = DEFAULT_METHODS,
    plant: ct.LTI | None = None,
    grid_points: int = 50,
    grid_low: float | None = None,
    lddc_data: FrequencyData | None = None,
    design_options: dict | None = None,
    t_final: float | None = None,
    progress: bool | Callable[[int, int, str], None] = False,
) -> SweepResult:
    """Design with every method at every sampling period and measure the loops.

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
        ``True``: a progress bar on stderr; a callable ``f(i, n, label)``.

    Returns
    -------
    SweepResult
    """
    data = as_frequency_data(data, "data", continuous=True)
    periods = [check_sampling_time(t, "periods") for t in np.atleast_1d(periods)]
    specs = _as_methods(methods)
    design_options = dict(design_options or {})
    if lddc_data is None:
        lddc_data = data.select(np.unique(np.linspace(0, data.nfreq - 1, 200).astype(int)))
    report = _progress_bar if progress is True else (progress or None)
    rows: list[SweepRow] = []
    n_total = len(periods) * len(specs)
    count = 0
    for T in periods:
        g = target_grid(data, T, grid_points, low=grid_low)
        loop_pd = loop_plant(data, T)[0]  # once per period, for every design
        targets = {}
        for key, opts in (("note", NOTE), ("exact", EXACT)):
            try:
                targets[key] = ideal_discrete(data, reference, T, grid=g, **opts)
            except (ValueError, np.linalg.LinAlgError):
                targets[key] = None
        for label, method, opts in specs:
            count += 1
            if report:
                report(count, n_total, f"T={T:g} {label}")
            rows.append(
                _one_row(
                    data, lddc_data, reference, T, order, label, method, opts,
                    design_options.get(method, {}), g, targets, plant, t_final, loop_pd,
                )
            )  # fmt: skip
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


def _one_row(
    data, lddc_data, reference, T, order, label, method, opts, extra, g, targets, plant, t_final,
    loop_pd,
) -> SweepRow:  # fmt: skip
    t0 = time.perf_counter()
    status = None
    objectives: dict[str, float] = {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if method == "tustin":
                K = tustin_baseline(lddc_data, reference, T, order)
            else:
                res = design(data, reference, T, order, method, grid=g, **opts, **extra)
                K = res.controller
                if res.refinement is not None:
                    status = str(res.refinement.status)
                    objectives = {
                        "initial_objective": res.refinement.initial_objective,
                        "final_objective": res.refinement.final_objective,
                    }
    except (ValueError, RuntimeError, np.linalg.LinAlgError, ArithmeticError) as exc:
        return SweepRow(
            sampling_time=T,
            label=label,
            method=method,
            ok=False,
            error=f"{type(exc).__name__}: {exc}".splitlines()[0][:200],
            design_time=time.perf_counter() - t0,
        )
    dtime = time.perf_counter() - t0
    poles = np.atleast_1d(ct.poles(K))
    free = poles[np.abs(poles - 1.0) > 1e-9]
    kw: dict[str, Any] = dict(objectives)
    for key, tgt in targets.items():
        if tgt is not None:
            err = tgt.relative_error(K)
            kw[f"max_error_{key}"] = float(np.max(err))
            kw[f"median_error_{key}"] = float(np.median(err))
    if plant is not None:
        ev = evaluate(plant, reference, K, t_final)
        kw.update(ev.metrics())
    if loop_pd is not None:
        chk = loop_check(data, K, plant_discrete=loop_pd)
        kw["loop_check_stable"] = chk.stable
        kw["loop_modulus_margin"] = chk.modulus_margin
    return SweepRow(
        sampling_time=T,
        label=label,
        method=method,
        ok=True,
        order=int(poles.size),
        poles=[[float(p.real), float(p.imag)] for p in poles],
        pole_radius=float(np.max(np.abs(poles))) if poles.size else 0.0,
        free_pole_radius=float(np.max(np.abs(free))) if free.size else 0.0,
        design_time=dtime,
        status=status,
        **kw,
    )
