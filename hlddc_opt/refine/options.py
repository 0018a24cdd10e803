"""The refinement's options, in one validated dataclass.

:func:`hlddc_opt.design` accepts them as keywords (``design(..., weight="model_matching")``)
and :func:`hlddc_opt.refine.refine` as keywords or as one :class:`RefineOptions`;
the list of valid names comes from the dataclass fields, so that a new option is
declared once.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["DEFAULT_MODULUS_MARGIN", "RefineOptions"]

DEFAULT_MODULUS_MARGIN = 0.5


def _is_real(x: Any) -> bool:
    return isinstance(x, int | float | np.integer | np.floating) and not isinstance(x, bool)


@dataclass(frozen=True)
class RefineOptions:
    """Options of the fixed-order refinement (keyword options of :func:`hlddc_opt.design`).

    Parameters
    ----------
    integrator : bool or "auto"
        Fix the factor ``z − 1``; "auto": when the reference has unit static gain and
        the plant a finite one.
    strictly_proper : bool
        Numerator of degree ``order − 1`` (one sample of computation delay).
    stability_radius : float or "auto"
        Free controller poles inside ``|z| <= stability_radius`` (the integrator
        excepted). ``"auto"`` (default): ``e^{−σT}`` with ``σ`` a fiftieth of the
        reference's slowest pole, a minimum decay rate that does not depend on T (a
        fixed radius in z is T-dependent in disguise: ``e^{−aT} > 0.98`` as soon as
        ``aT < 0.02``, which cut off the poles small-T designs need); ``0.982`` for
        the DC motor at T = 0.9 s, where the former default 0.98 was tuned. Without a
        reference: 0.98.
    weight : {"relative", "uniform", "model_matching"} or array
        ``w_i`` of the objective, see :func:`hlddc_opt.refine.problem.resolve_weight`.
    objective : {"interpolation", "model_matching", "tracking"}
        Fit the controller data; the loop ``T = P_d K/(1 + P_d K)`` to ``M``; or
        minimise the loop's true continuous-time tracking error for a unit step (ISE,
        intersample behaviour included), predicted from the plant data
        (:func:`hlddc_opt.tracking_ise`; needs integral action and plant data that
        reach beyond Nyquist, ideally 3× or more).
    loop : bool or "auto"
        Impose the closed-loop condition ("auto": when plant data are given).
    max_iter : int
        Convex iterations.
    rtol : float
        Stop when the best objective decreased by less than `rtol` (relative) over
        the last 3 iterations.
    solver_options : dict, optional
        Passed to Clarabel (convex) or IPOPT (nonlinear; keys without the ``ipopt.``
        prefix accepted).
    loop_grid_size : int
        Dense grid over ``(0, π/T)`` for the a posteriori loop check (a quarter of it
        carries the constraint).
    parametrization : {"reflection", "polar"}
        Denominator of the nonlinear method: reflection coefficients of second-order
        sections, or radius/angle of its roots.
    hessian : {"exact", "gauss-newton"}
        Objective Hessian given to IPOPT by the nonlinear method.
    modulus_margin : float
        Robustness of the loop, ``min |1 + P_d K| >= m`` on the loop grid (``1/m``
        bounds the peak sensitivity; 0.5 is the classical 6 dB). The refinement
        imposes ``min(m, 0.99 × the margin of the stabilising central controller)``;
        0 disables it.

    Raises
    ------
    ValueError
        An option out of its range, named in the message.
    """

    integrator: bool | Literal["auto"] = "auto"
    strictly_proper: bool = False
    stability_radius: float | Literal["auto"] = "auto"
    weight: str | ArrayLike = "relative"
    objective: Literal["interpolation", "model_matching", "tracking"] = "interpolation"
    loop: bool | Literal["auto"] = "auto"
    max_iter: int = 30
    rtol: float = 2e-3
    solver_options: dict[str, Any] | None = field(default=None, compare=False)
    loop_grid_size: int = 2000
    parametrization: Literal["reflection", "polar"] = "reflection"
    hessian: Literal["exact", "gauss-newton"] = "exact"
    modulus_margin: float = DEFAULT_MODULUS_MARGIN

    def __post_init__(self) -> None:
        if self.integrator not in (True, False, "auto"):
            raise ValueError(
                f"`integrator` must be True, False or 'auto', got {self.integrator!r}."
            )
        if self.stability_radius != "auto" and not (
            _is_real(self.stability_radius) and 0 < self.stability_radius < 1
        ):
            raise ValueError(
                f"`stability_radius` must be 'auto' or in (0, 1), got {self.stability_radius!r}."
            )
        if self.objective not in ("interpolation", "model_matching", "tracking"):
            raise ValueError(
                "`objective` must be 'interpolation', 'model_matching' or 'tracking', "
                f"got {self.objective!r}."
            )
        if self.loop not in (True, False, "auto"):
            raise ValueError(f"`loop` must be True, False or 'auto', got {self.loop!r}.")
        for name in ("max_iter", "loop_grid_size"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
                raise ValueError(f"`{name}` must be a positive integer, got {v!r}.")
        if not (_is_real(self.rtol) and 0 < self.rtol < 1):
            raise ValueError(f"`rtol` must be in (0, 1), got {self.rtol!r}.")
        if not (_is_real(self.modulus_margin) and 0 <= self.modulus_margin < 1):
            raise ValueError(f"`modulus_margin` must be in [0, 1), got {self.modulus_margin!r}.")
        if self.parametrization not in ("reflection", "polar"):
            raise ValueError(
                f"`parametrization` must be 'reflection' or 'polar', got {self.parametrization!r}."
            )
        if self.hessian not in ("exact", "gauss-newton"):
            raise ValueError(f"`hessian` must be 'exact' or 'gauss-newton', got {self.hessian!r}.")
        if self.solver_options is not None and not isinstance(self.solver_options, dict):
            raise TypeError(
                f"`solver_options` must be a dict or None, got {type(self.solver_options)}."
            )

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
        """The options as plain data (``solver_options`` left out)."""
        out = {f: getattr(self, f) for f in self.names() if f != "solver_options"}
        if not isinstance(self.weight, str):
            out["weight"] = "array"
        return out
