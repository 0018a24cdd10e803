"""The refinement's result, and the stability radius it resolves."""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import NDArray

from .. import defaults
from .._json import jsonable
from ..data import FrequencyData
from ..loop import DATA_DECAY, LoopCheck
from .structure import Structure

__all__ = ["RefinementResult", "resolve_radius"]


@dataclass(frozen=True, eq=False)
class RefinementResult:
    """A refined controller and the story of its solve.

    Attributes
    ----------
    system : control.StateSpace
        The controller (dt = T).
    controller : control.TransferFunction
        The same as a transfer function ``N/(F D)``.
    method : str
        ``"convex"`` or ``"nonlinear"``.
    structure : Structure
        Order, fixed factor (integrator) and properness.
    objective : str
        ``"interpolation"`` or ``"model_matching"``.
    weights : ndarray, shape (N,)
        ``w_i``.
    initial_objective, final_objective : float
        ``J`` of the starting controller and of the result (same weights).
    history : list of float
        ``J`` of each iterate (convex iterations, then the nonlinear solve).
    iterations : int
        Convex iterations, plus IPOPT iterations for the nonlinear method.
    status : str
        ``"converged"``, ``"max_iter"``, IPOPT's return status, ...
    solver : str
        ``"CLARABEL"`` or ``"CLARABEL+IPOPT"``.
    solve_time, run_time : float
        Time in the solvers, and of the whole refinement (s).
    error : ndarray, shape (N,)
        Relative interpolation error per frequency.
    poles : ndarray
        Controller poles.
    stability_radius : float
    guarantees : dict of str
        What holds and how it was established (``controller_poles``, ``loop``).
    loop_check : LoopCheck or None
        A posteriori data-based check of the loop on the dense grid.
    central : str
        Which stabilising controller served as the first loop central.
    central_failures : list of (str, str)
        The candidates passed over before it, and why.
    loop_checks : tuple of LoopCheck
        The loop check on each plant (one for a single data set: `loop_check` itself).
    objectives : tuple of float
        ``J`` on each plant (`final_objective` aggregates them).
    bound : dict or None
        The worst hard bound of the result (plant, bound, frequency, value), None
        without bounds.
    """

    system: ct.StateSpace = field(repr=False)
    controller: ct.TransferFunction = field(repr=False)
    method: str
    structure: Structure = field(repr=False)
    objective: str
    weights: NDArray = field(repr=False)
    initial_objective: float
    final_objective: float
    history: list = field(repr=False)
    iterations: int
    status: str
    solver: str
    solve_time: float
    run_time: float
    error: NDArray = field(repr=False)
    poles: NDArray = field(repr=False)
    stability_radius: float
    guarantees: dict = field(repr=False)
    loop_check: LoopCheck | None = field(repr=False)
    central: str
    central_failures: list = field(default_factory=list, repr=False)
    loop_checks: tuple = field(default=(), repr=False)
    objectives: tuple = field(default=(), repr=False)
    bound: dict | None = field(default=None, repr=False)

    @property
    def improvement(self) -> float:
        """Relative decrease of the objective, ``1 − J_final/J_initial``."""
        return 1.0 - self.final_objective / self.initial_objective

    def to_dict(self) -> dict:
        """The scalar story of the solve as plain data (JSON-serialisable)."""
        return jsonable(
            {
                "method": self.method,
                "objective": self.objective,
                "initial_objective": self.initial_objective,
                "final_objective": self.final_objective,
                "improvement": self.improvement,
                "iterations": self.iterations,
                "status": self.status,
                "solver": self.solver,
                "solve_time": self.solve_time,
                "run_time": self.run_time,
                "stability_radius": self.stability_radius,
                "integrator": self.structure.integrator,
                "strictly_proper": self.structure.strictly_proper,
                "guarantees": dict(self.guarantees),
                "central": self.central,
                "central_failures": [list(f) for f in self.central_failures],
                "objectives": list(self.objectives),
                "bound": self.bound,
            }
        )


def resolve_radius(
    radius: float | str,
    reference: ct.LTI | None,
    sampling_time: float,
    plant: FrequencyData | None = None,
) -> float:
    """``stability_radius``, ``"auto"`` resolved: ``e^{−σT}``, ``σ = 0.02 min|p(M)|``,
    and no closer to the circle than ``1 − c ω_min T`` (``ω_min`` the plant data's
    lowest frequency, ``c`` = :data:`hlddc_opt.loop.DATA_DECAY`).

    A controller pole closer to the circle decays slower than the data's lowest
    frequency: its dynamics lie below the data, where the loop check can only
    extrapolate (measured: the delay plant ``e^{−5s}/(s + 1)`` with data from
    0.01 rad/s, ``T = 0.5``, ``M = 1/(10s + 1)²``: the radius 0.999 let a pole pair sit at
    ``|z| = 0.99895`` and the true loop had ``ρ = 1.0010``; the bound here is 0.995).

    Parameters
    ----------
    radius : float or "auto"
        The option (a number is taken as given).
    reference : control.LTI or None
        The reference model (its slowest pole sets σ).
    sampling_time : float
        T (s).
    plant : FrequencyData, optional
        The continuous plant data (their lowest frequency bounds the radius).

    Returns
    -------
    float
    """
    if radius != "auto":
        return float(radius)
    poles = np.atleast_1d(ct.poles(reference)) if reference is not None else np.zeros(0)
    if poles.size == 0:
        r = 0.98
    else:
        sigma = defaults.DECAY_FRACTION * float(np.min(np.abs(poles)))
        r = float(np.clip(np.exp(-sigma * sampling_time), defaults.LOWER_RADIUS, 1.0 - 1e-7))
    if plant is not None:
        lowest = 1.0 - DATA_DECAY * float(plant.omega[0]) * sampling_time
        r = min(r, max(defaults.LOWER_RADIUS, lowest))
    return r
