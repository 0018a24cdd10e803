"""The refinement's options, in one validated dataclass.

:func:`hlddc_opt.design` accepts them as keywords (``design(..., weight="model_matching")``)
and :func:`hlddc_opt.refine.refine` as keywords or as one :class:`RefineOptions`;
the list of valid names comes from the dataclass fields, so that a new option is
declared once. Every field defaults to ``None``, "unset": :meth:`RefineOptions.resolved`
fills it from :data:`hlddc_opt.defaults.REFINE` (the design context first chooses the
objective and the weight from the data, :mod:`hlddc_opt.defaults`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from . import defaults

__all__ = ["RefineOptions"]


def _is_real(x: Any) -> bool:
    return isinstance(x, int | float | np.integer | np.floating) and not isinstance(x, bool)


@dataclass(frozen=True)
class RefineOptions:
    """Options of the fixed-order refinement (keyword options of :func:`hlddc_opt.design`).

    Every field defaults to None (unset): :meth:`resolved` takes the value of
    :data:`hlddc_opt.defaults.REFINE`, given below in brackets.

    Parameters
    ----------
    integrator : bool or "auto"
        Fix the factor ``z − 1``; "auto": when the ideal controller has an integrator
        (:func:`hlddc_opt.integral_action`) ["auto"].
    strictly_proper : bool
        Numerator of degree ``order − 1`` (one sample of computation delay) [False].
    stability_radius : float or "auto"
        Free controller poles inside ``|z| <= stability_radius`` (the integrator
        excepted). ``"auto"`` (default): ``e^{−σT}`` with ``σ`` a fiftieth of the
        reference's slowest pole, a minimum decay rate that does not depend on T (a
        fixed radius in z is T-dependent in disguise: ``e^{−aT} > 0.98`` as soon as
        ``aT < 0.02``, which cut off the poles small-T designs need); ``0.982`` for
        the DC motor at T = 0.9 s, where the former default 0.98 was tuned. Without a
        reference: 0.98 ["auto"].
    weight : {"relative", "uniform", "model_matching"} or array
        ``w_i`` of the objective, see :func:`hlddc_opt.refine.problem.resolve_weight`
        [chosen by the design context; "relative" for a bare refinement].
    objective : {"interpolation", "model_matching", "tracking"}
        Fit the controller data; the loop ``T = P_d K/(1 + P_d K)`` to ``M``; or
        minimise the loop's true continuous-time tracking error for a unit step (ISE,
        intersample behaviour included), predicted from the plant data
        (:func:`hlddc_opt.tracking_ise`; needs integral action and plant data that
        reach beyond Nyquist, ideally 3× or more) [chosen by the design context;
        "interpolation" for a bare refinement].
    loop : bool or "auto"
        Impose the closed-loop condition ("auto": when plant data are given) ["auto"].
    max_iter : int
        Convex iterations [30].
    rtol : float
        Stop when the best objective decreased by less than `rtol` (relative) over
        the last 3 iterations [2e-3].
    solver_options : dict, optional
        Passed to Clarabel (convex) or IPOPT (nonlinear; keys without the ``ipopt.``
        prefix accepted).
    loop_grid_size : int
        Dense grid over ``(0, π/T)`` for the a posteriori loop check (a quarter of it
        carries the constraint) [:data:`hlddc_opt.defaults.LOOP_GRID`].
    parametrization : {"reflection", "polar"}
        Denominator of the nonlinear method: reflection coefficients of second-order
        sections, or radius/angle of its roots ["reflection"].
    hessian : {"exact", "gauss-newton"}
        Objective Hessian given to IPOPT by the nonlinear method ["exact"].
    modulus_margin : float or "auto"
        Robustness of the loop, ``min |1 + P_d K| >= m`` on the loop grid (``1/m``
        bounds the peak sensitivity; 0.5 is the classical 6 dB). ``"auto"``: ``m`` =
        :data:`hlddc_opt.defaults.MODULUS_MARGIN` where the stabilising central
        controller carries it (``min(m, 0.99 × its margin)``); a number is a hard bound,
        imposed as asked on every plant (met within 1 % on the whole loop grid) or the
        refinement raises; 0 disables it ["auto"].
    aggregate : {"worst", "mean"}
        With several plants (``design([d1, d2, ...])``): minimise the worst plant's
        objective (an epigraph variable) or their mean ["worst"].
    sensitivity_weight : float, control.LTI, callable or array, optional
        ``W1``: the hard bound ``|W1 S| <= 1`` on every plant's loop up to Nyquist
        (``S = 1/(1 + P_d K)``). A number (a constant weight), an LTI (continuous:
        ``W1(jω)``; discrete, dt = T: ``W1(e^{jωT})``), a callable of ω (rad/s), or an
        array on the loop grid (:func:`hlddc_opt.loop.loop_grid` of ``loop_grid_size``
        points) [None].
    control_weight : control.LTI, callable or array, optional
        ``W2``: ``|W2 K S| <= 1``, the control effort [None].
    complementary_weight : control.LTI, callable or array, optional
        ``W3``: ``|W3 T| <= 1`` (``T = P_d K/(1 + P_d K)``: robustness to a
        multiplicative uncertainty of size ``1/|W3|``) [None].
    std_radius : float
        ``k`` of the data's uncertainty disc: with a ``std`` in the plant data, the loop
        condition, the modulus margin and the bounds hold for every response within
        ``k · std · |P_d|`` of the design's at each loop frequency (a robust Nyquist
        condition, SISO); ``k = 2`` leaves a response outside with probability
        ``e^{−4} ≈ 1.8 %`` per frequency for a complex Gaussian error; 0: the nominal
        response only [2.0].
    delay_margin : float, optional
        The loop stays stable with an extra input delay up to this many seconds (an
        uncertainty on ``T``, from the delayed aliasing sum of the data) [None].

    Raises
    ------
    ValueError
        An option out of its range, named in the message.
    """

    integrator: bool | Literal["auto"] | None = None
    strictly_proper: bool | None = None
    stability_radius: float | Literal["auto"] | None = None
    weight: str | ArrayLike | None = None
    objective: Literal["interpolation", "model_matching", "tracking"] | None = None
    loop: bool | Literal["auto"] | None = None
    max_iter: int | None = None
    rtol: float | None = None
    solver_options: dict[str, Any] | None = field(default=None, compare=False)
    loop_grid_size: int | None = None
    parametrization: Literal["reflection", "polar"] | None = None
    hessian: Literal["exact", "gauss-newton"] | None = None
    modulus_margin: float | Literal["auto"] | None = None
    aggregate: Literal["worst", "mean"] | None = None
    sensitivity_weight: Any = field(default=None, compare=False)
    control_weight: Any = field(default=None, compare=False)
    complementary_weight: Any = field(default=None, compare=False)
    std_radius: float | None = None
    delay_margin: float | None = None

    def __post_init__(self) -> None:
        given = {f: getattr(self, f) for f in self.names() if getattr(self, f) is not None}
        _check(given)

    def resolved(self, **choices: Any) -> RefineOptions:
        """Every unset field filled: from `choices` (the design context's), else from
        :data:`hlddc_opt.defaults.REFINE`.

        Parameters
        ----------
        **choices
            Values for unset fields (set ones are kept).

        Returns
        -------
        RefineOptions

        Examples
        --------
        >>> from hlddc_opt.refine import RefineOptions
        >>> RefineOptions(max_iter=5).resolved(weight="uniform").weight
        'uniform'
        """
        values = {}
        for f in self.names():
            v = getattr(self, f)
            values[f] = v if v is not None else choices.get(f, defaults.REFINE[f])
        return RefineOptions(**values)

    def given(self) -> dict[str, Any]:
        """The fields that are set, as keywords."""
        return {f: getattr(self, f) for f in self.names() if getattr(self, f) is not None}

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The option names, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_kwargs(cls, caller: str = "refine()", **kwargs: Any) -> RefineOptions:
        """Build the options from keywords, naming any unknown one.

        Parameters
        ----------
        caller : str, optional
            Name of the function in the error message.
        **kwargs
            Option values.

        Returns
        -------
        RefineOptions

        Examples
        --------
        >>> from hlddc_opt.refine import RefineOptions
        >>> RefineOptions.from_kwargs(weight="uniform").weight
        'uniform'
        """
        unknown = sorted(set(kwargs) - set(cls.names()))
        if unknown:
            raise TypeError(
                f"{caller} got unexpected keyword argument(s) {unknown}; refinement options "
                f"are {list(cls.names())}."
            )
        return cls(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        """The options as plain data (``solver_options`` left out; unset ones are None)."""
        out = {f: getattr(self, f) for f in self.names() if f != "solver_options"}
        if self.weight is not None and not isinstance(self.weight, str):
            out["weight"] = "array"
        for name in ("sensitivity_weight", "control_weight", "complementary_weight"):
            w = out[name]
            if w is not None:
                out[name] = repr(w) if not isinstance(w, np.ndarray) else "array"
        return out


def _choice(name: str, v: Any, allowed: tuple) -> None:
    if not any(v is a or (isinstance(a, str) and v == a) for a in allowed):
        raise ValueError(f"`{name}` must be one of {allowed}, got {v!r}.")


def _check(given: dict[str, Any]) -> None:
    """The ranges of the options that are set; the message names the option."""
    if "integrator" in given and given["integrator"] not in (True, False, "auto"):
        raise ValueError(
            f"`integrator` must be True, False or 'auto', got {given['integrator']!r}."
        )
    r = given.get("stability_radius", "auto")
    if r != "auto" and not (_is_real(r) and 0 < r < 1):
        raise ValueError(f"`stability_radius` must be 'auto' or in (0, 1), got {r!r}.")
    if "objective" in given and given["objective"] not in (
        "interpolation",
        "model_matching",
        "tracking",
    ):
        raise ValueError(
            "`objective` must be 'interpolation', 'model_matching' or 'tracking', "
            f"got {given['objective']!r}."
        )
    if "loop" in given and given["loop"] not in (True, False, "auto"):
        raise ValueError(f"`loop` must be True, False or 'auto', got {given['loop']!r}.")
    for name in ("max_iter", "loop_grid_size"):
        v = given.get(name, 1)
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
            raise ValueError(f"`{name}` must be a positive integer, got {v!r}.")
    if "rtol" in given and not (_is_real(given["rtol"]) and 0 < given["rtol"] < 1):
        raise ValueError(f"`rtol` must be in (0, 1), got {given['rtol']!r}.")
    m = given.get("modulus_margin", "auto")
    if not (isinstance(m, str) and m == "auto") and not (_is_real(m) and 0 <= m < 1):
        raise ValueError(f"`modulus_margin` must be 'auto' or in [0, 1), got {m!r}.")
    if "parametrization" in given:
        _choice("parametrization", given["parametrization"], ("reflection", "polar"))
    if "hessian" in given:
        _choice("hessian", given["hessian"], ("exact", "gauss-newton"))
    if "aggregate" in given:
        _choice("aggregate", given["aggregate"], ("worst", "mean"))
    for name in ("sensitivity_weight", "control_weight", "complementary_weight"):
        w = given.get(name)
        number = np.ndim(w) == 0 and _is_real(w) and w >= 0
        if w is not None and not (
            callable(w) or number or (np.ndim(w) == 1 and not isinstance(w, str))
        ):
            raise TypeError(
                f"`{name}` must be a nonnegative number, a python-control LTI, a callable of "
                f"omega or an array on the loop grid, got {w!r}."
            )
    k = given.get("std_radius", 0.0)
    if not (_is_real(k) and 0 <= k < 100):
        raise ValueError(f"`std_radius` must be a number in [0, 100), got {k!r}.")
    tau = given.get("delay_margin")
    if tau is not None and not (_is_real(tau) and tau > 0):
        raise ValueError(f"`delay_margin` must be a positive number of seconds, got {tau!r}.")
    so = given.get("solver_options")
    if so is not None and not isinstance(so, dict):
        raise TypeError(f"`solver_options` must be a dict or None, got {type(so)}.")
