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
    modulus_margin : float
        Robustness of the loop, ``min |1 + P_d K| >= m`` on the loop grid (``1/m``
        bounds the peak sensitivity; 0.5 is the classical 6 dB). The refinement
        imposes ``min(m, 0.99 × the margin of the stabilising central controller)``;
        0 disables it [0.5].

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
    modulus_margin: float | None = None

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
    m = given.get("modulus_margin", 0.0)
    if not (_is_real(m) and 0 <= m < 1):
        raise ValueError(f"`modulus_margin` must be in [0, 1), got {m!r}.")
    if "parametrization" in given:
        _choice("parametrization", given["parametrization"], ("reflection", "polar"))
    if "hessian" in given:
        _choice("hessian", given["hessian"], ("exact", "gauss-newton"))
    so = given.get("solver_options")
    if so is not None and not isinstance(so, dict):
        raise TypeError(f"`solver_options` must be a dict or None, got {type(so)}.")
