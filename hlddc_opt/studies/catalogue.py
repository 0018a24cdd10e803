"""The one design catalogue: every route the demo, the sweeps and the benchmarks compare.

A route is ``(label, method, options)``: ``method`` is ``"note"`` (a controller
printed in the note), ``"tustin"`` (the L-DDC-then-Tustin baseline,
:func:`~hlddc_opt.tustin_baseline`) or a :func:`~hlddc_opt.design` method, and
``options`` are the keyword options of that call. Two targets recur: the note's
(:data:`NOTE_TARGET`: aliasing 0, the note's sampled reference, labels starting with
``note-``) and the exact one (:data:`AWARE_TARGET`: the exact ``P_d⁻`` from the data
and the ZOH-sampled reference, labels starting with ``exact-``). A label is never a
method name: ``"note-convex"`` is ``design(method="convex", target="note")``, and
``design(method="convex")`` itself, with every choice left to the data, is
``"default"``. The weight or objective follows: ``-relative`` (``weight="relative"``),
``-mm`` (``weight="model_matching"``), ``-tracking`` (``objective="tracking"``).

:func:`build` makes a design from a route on given data; :func:`build_example`
does it for one of the note's examples, with the data and grid each route uses
there. This module is plain data at import (the solvers are loaded by
:func:`build`), so that ``hlddc --help`` lists the labels without loading
python-control.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any, NamedTuple

if TYPE_CHECKING:
    import control as ct
    from numpy.typing import ArrayLike

    from ..data import FrequencyData
    from ..examples import Example
    from ..synthesis import DesignResult

__all__ = [
    "AWARE_TARGET",
    "DEMO",
    "EXAMPLE_ORDERS",
    "NOTE_TARGET",
    "ROUTES",
    "SWEEP",
    "Route",
    "build",
    "build_example",
    "design_methods",
    "route",
    "routes",
]

#: The note's target: aliasing 0 (``P(jω)R(jω)``) and the note's sampled reference.
NOTE_TARGET = {"target": "note", "aliasing": 0, "reference_sampling": "note"}
#: The aliasing-aware target: ``P_d⁻`` from the data beyond Nyquist, ZOH-sampled reference.
AWARE_TARGET = {"aliasing": "auto", "reference_sampling": "zoh"}
_MM = {"weight": "model_matching"}
#: the interpolation objective with the relative weight, as the routes had it before
#: ``design`` chose its objective from the data (they stay comparable across releases)
_REL = {"weight": "relative"}
_TRACK = {"objective": "tracking"}

#: Methods that refine at fixed order (cvxpy / CasADi); the others are closed-form.
#: ``"default"`` is :func:`~hlddc_opt.design` with no option at all (a refinement).
_REFINED = ("convex", "nonlinear", "default")

#: The note's examples by name (``Example.name``) and the controller order the note uses.
EXAMPLE_ORDERS = {"dc-motor": 2, "flexible-transmission": 8}


class Route(NamedTuple):
    """One design route: ``(label, method, options)``.

    Parameters
    ----------
    label : str
        Name in tables, legends and JSON.
    method : str
        ``"note"``, ``"tustin"`` or a :func:`~hlddc_opt.design` method.
    options : dict
        Keyword options of the call (for ``"note"``: ``{"controller": name}``,
        the :class:`~hlddc_opt.examples.Example` attribute).
    """

    label: str
    method: str
    options: dict

    @property
    def kind(self) -> str:
        """``"note"`` (printed in the note), ``"baseline"`` (Tustin) or ``"design"``."""
        return {"note": "note", "tustin": "baseline"}.get(self.method, "design")

    @property
    def refined(self) -> bool:
        """True for the convex and nonlinear refinements."""
        return self.method in _REFINED

    @property
    def aliasing_aware(self) -> bool:
        """True when the route designs on the aliasing-aware target (the default's)."""
        if self.method in ("note", "tustin"):
            return False
        default = 0 if self.options.get("target") == "note" else "auto"
        return self.options.get("aliasing", default) != 0


def _route(label: str, method: str, *options: Mapping[str, Any]) -> Route:
    merged: dict[str, Any] = {}
    for o in options:
        merged.update(o)
    return Route(label, method, merged)


#: Every route, by label (one label each).
ROUTES: tuple[Route, ...] = (
    _route("tustin (note)", "note", {"controller": "tustin_note"}),
    _route("hlddc (note)", "note", {"controller": "hlddc_note"}),
    _route("tustin", "tustin"),
    _route("note-loewner", "loewner", NOTE_TARGET),
    _route("note-convex", "convex", NOTE_TARGET),
    _route("note-nonlinear", "nonlinear", NOTE_TARGET),
    _route("exact-loewner", "loewner", AWARE_TARGET),
    _route("exact-convex-relative", "convex", AWARE_TARGET, _REL),
    _route("exact-nonlinear-relative", "nonlinear", AWARE_TARGET, _REL),
    _route("default", "default"),
    _route("exact-convex-tracking", "convex", AWARE_TARGET, _TRACK),
    _route("exact-nonlinear-tracking", "nonlinear", AWARE_TARGET, _TRACK),
    _route("note-convex-mm", "convex", NOTE_TARGET, _MM),
    _route("exact-convex-mm", "convex", AWARE_TARGET, _MM),
    _route("exact-nonlinear-mm", "nonlinear", AWARE_TARGET, _MM),
)

#: The routes of a sampling-period sweep (:func:`hlddc_opt.sampling_sweep`).
SWEEP = (
    "tustin",
    "note-loewner",
    "note-convex",
    "note-nonlinear",
    "exact-loewner",
    "exact-convex-relative",
    "exact-nonlinear-relative",
    "default",
    "exact-convex-tracking",
)
#: The rows of ``hlddc demo``, in order.
DEMO = (
    "tustin (note)",
    "tustin",
    "hlddc (note)",
    "note-loewner",
    "exact-loewner",
    "note-convex",
    "exact-convex-relative",
    "note-nonlinear",
    "exact-nonlinear-relative",
    "exact-convex-mm",
    "default",
)

_BY_LABEL = {r.label: r for r in ROUTES}


def route(label: str) -> Route:
    """The route called `label`.

    Parameters
    ----------
    label : str
        A label of :data:`ROUTES`.

    Returns
    -------
    Route

    Raises
    ------
    ValueError
        For an unknown label.

    Examples
    --------
    >>> from hlddc_opt.studies import catalogue
    >>> r = catalogue.route("exact-convex-relative")
    >>> r.method, r.options
    ('convex', {'aliasing': 'auto', 'reference_sampling': 'zoh', 'weight': 'relative'})
    """
    try:
        return _BY_LABEL[label]
    except KeyError:
        raise ValueError(f"unknown route {label!r}; known: {list(_BY_LABEL)}.") from None


def routes(labels: Iterable[str]) -> tuple[Route, ...]:
    """The routes called `labels`, in their order.

    Parameters
    ----------
    labels : iterable of str
        Labels of :data:`ROUTES` (e.g. :data:`SWEEP`, :data:`DEMO`).

    Returns
    -------
    tuple of Route
    """
    return tuple(route(x) for x in labels)


def design_methods() -> tuple[str, ...]:
    """The :func:`~hlddc_opt.design` methods of the catalogue, in order of appearance.

    Returns
    -------
    tuple of str
        ``("loewner", "convex", "nonlinear")``: ``hlddc design --method`` offers these.
    """
    skip = ("note", "tustin", "default")
    return tuple(dict.fromkeys(r.method for r in ROUTES if r.method not in skip))


def build(
    spec: Route,
    data: FrequencyData,
    reference: ct.LTI,
    sampling_time: float,
    order: int,
    *,
    grid: ArrayLike | None = None,
    lddc_data: FrequencyData | None = None,
    **options: Any,
) -> DesignResult | ct.TransferFunction:
    """Make the design of route `spec` on `data`.

    Parameters
    ----------
    spec : Route
        The route (``"tustin"`` or a design method; ``"note"`` routes need
        :func:`build_example`).
    data : FrequencyData or list of FrequencyData
        Continuous plant data; or one data set per plant (a list or tuple: one
        controller for all, :func:`~hlddc_opt.design`; the ``"tustin"`` route designs on
        the first, :func:`~hlddc_opt.tustin_baseline`).
    reference : control.LTI
        Continuous reference model M.
    sampling_time : float
        Sampling period T (s).
    order : int
        Controller order.
    grid : array_like, optional
        Target grid of :func:`~hlddc_opt.design` (rad/s); one data set only.
    lddc_data : FrequencyData, optional
        Data of the continuous L-DDC of a ``"tustin"`` route; default: `data` (each
        data set) thinned to 200 points (:meth:`~hlddc_opt.FrequencyData.thin`).
    **options
        More keyword options of the call, after the route's own.

    Returns
    -------
    DesignResult or control.TransferFunction
        The design, or the Tustin controller.

    Raises
    ------
    ValueError
        For a ``"note"`` route (a printed controller is no design).
    """
    # imported here: the catalogue is read by `hlddc --help`, which must not load
    # python-control and the solvers
    from ..synthesis import design, tustin_baseline

    if spec.method == "note":
        raise ValueError(f"route {spec.label!r} is a controller printed in the note.")
    if spec.method == "tustin":
        if lddc_data is not None:
            lddc = lddc_data
        elif isinstance(data, list | tuple):  # several plants: the first one's baseline
            lddc = [d.thin(200) for d in data]
        else:
            lddc = data.thin(200)
        return tustin_baseline(
            lddc, reference, sampling_time, order=order, **spec.options, **options
        )
    return design(
        data,
        reference,
        sampling_time,
        order=order,
        method=None if spec.method == "default" else spec.method,
        grid=grid,
        **spec.options,
        **options,
    )


def build_example(
    spec: Route,
    example: Example,
    order: int,
    measured: FrequencyData,
    *,
    aware_grid: ArrayLike | None = None,
) -> DesignResult | ct.TransferFunction:
    """Make the design of route `spec` for one of the note's examples.

    The data each route uses there: the printed controllers as printed; the
    Tustin baseline from the note's L-DDC data (``example.data_lddc``); the
    Loewner design on the note's target from the note's own data (Algorithm 1);
    the refinements on the note's target from `measured`, on the note's grid, so
    that the loop condition covers the whole ``(0, π/T)``; the aliasing-aware
    routes from `measured` on `aware_grid`.

    Parameters
    ----------
    spec : Route
        The route.
    example : Example
        The note's example (:mod:`hlddc_opt.examples`).
    order : int
        Controller order.
    measured : FrequencyData
        The plant measured over a wide band (``example.measured_data(...)``).
    aware_grid : array_like, optional
        Target grid of the aliasing-aware routes (rad/s); default: the note's
        grid ``example.omega``.

    Returns
    -------
    DesignResult or control.TransferFunction
    """
    if spec.method == "note":
        return getattr(example, spec.options["controller"])
    T, M = example.sampling_time, example.reference
    if spec.method == "tustin":
        return build(spec, measured, M, T, order, lddc_data=example.data_lddc)
    if spec.method == "default":
        return build(spec, measured, M, T, order)  # no option at all: its own grid
    if spec.aliasing_aware:
        grid = example.omega if aware_grid is None else aware_grid
        return build(spec, measured, M, T, order, grid=grid)
    if spec.refined:
        return build(spec, measured, M, T, order, grid=example.omega)
    return build(spec, example.data, M, T, order)
