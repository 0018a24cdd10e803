"""What rounding the implemented coefficients does to a controller and its loop.

A controller is implemented with finite-precision coefficients: the direct form's
``b``, ``a`` (:func:`hlddc_opt.export.difference_equation`) or the second-order
sections and gain (:func:`hlddc_opt.export.to_sos`). :func:`quantization_check`
rounds them (float32, n significant digits, n decimals as the note prints),
rebuilds the controller as it runs (direct form II transposed, or the cascade),
and reports its poles, the integrator's drift, the exact closed-loop spectral
radius with the discrete plant (:func:`hlddc_opt.discretize`,
:func:`hlddc_opt.analysis.closed_loop`) and the error of its frequency response.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import control as ct
import numpy as np
from numpy.typing import NDArray

from .._json import jsonable
from .._models import check_same_dt, ss_matrices
from ..data import check_sampling_time
from ..export import SOSForm, difference_equation, to_sos
from ..sampling import discretize
from .sampled import closed_loop

__all__ = ["QuantizationReport", "QuantizationRow", "quantization_check"]

Rounding = str | int
_FORMS = ("tf", "sos")


def _parse_rounding(r: Any) -> tuple[str, int | None, str]:
    """``(kind, digits, label)``; kind in float64, float32, sig, dec."""
    if isinstance(r, bool):
        raise TypeError(f"`roundings` entries must be str or int, got {r!r}.")
    if isinstance(r, int | np.integer):
        if r < 1:
            raise ValueError(f"`roundings`: significant digits must be >= 1, got {r}.")
        return "sig", int(r), f"{int(r)} sig"
    if isinstance(r, str):
        if r in ("float64", "float32"):
            return r, None, r
        m = re.fullmatch(r"\s*(\d+)\s*(sig|dec)\s*", r)
        if m and int(m.group(1)) >= (1 if m.group(2) == "sig" else 0):
            d = int(m.group(1))
            return m.group(2), d, f"{d} {m.group(2)}"
    raise ValueError(
        "`roundings` entries must be 'float64', 'float32', an int n (n significant "
        f"digits), 'Nsig' or 'Ndec' (N decimals), got {r!r}."
    )


def _round(x: NDArray, kind: str, digits: int | None) -> NDArray[np.float64]:
    x = np.asarray(x, dtype=float)
    if kind == "float64":
        return x.copy()
    if kind == "float32":
        return x.astype(np.float32).astype(float)
    if kind == "sig":
        return np.array([float(f"{v:.{digits - 1}e}") for v in x.ravel()]).reshape(x.shape)
    return np.array([float(f"{v:.{digits}f}") for v in x.ravel()]).reshape(x.shape)


def _direct_form_ss(b: NDArray, a: NDArray, dt: float) -> ct.StateSpace:
    """Direct form II transposed of ``b(z⁻¹)/a(z⁻¹)`` (``a[0] = 1``) as a state space."""
    n = a.size - 1
    if n == 0:
        return ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[b[0]]], dt)
    A = np.zeros((n, n))
    A[:, 0] = -a[1:]
    A[:-1, 1:] = np.eye(n - 1)
    B = (b[1:] - a[1:] * b[0]).reshape(n, 1)
    C = np.zeros((1, n))
    C[0, 0] = 1.0
    return ct.ss(A, B, C, [[b[0]]], dt)


def _spectral_radius(plant_d: ct.StateSpace, controller: ct.StateSpace) -> float:
    """Spectral radius of the discrete loop, controller in negative feedback."""
    poles = closed_loop(plant_d, controller).poles
    return float(np.max(np.abs(poles))) if poles.size else 0.0


@dataclass(frozen=True)
class QuantizationRow:
    """One form under one rounding of its coefficients.

    Attributes
    ----------
    form : str
        ``"tf"`` (direct form, difference-equation coefficients) or ``"sos"``.
    rounding : str
        ``"float64"``, ``"float32"``, ``"n sig"`` (n significant digits) or
        ``"n dec"`` (n decimals).
    max_pole_modulus : float
        Largest modulus of the rebuilt controller's poles, the integrator excepted.
    integrator_pole : complex or None
        The rebuilt controller's pole nearest 1 when the controller has an
        integrator (exactly 1 in SOS form), else None.
    integrator_drift : float or None
        ``|integrator_pole| − 1`` (> 0: the integrator diverges).
    controller_stable : bool
        All poles but the integrator strictly inside the unit circle.
    spectral_radius : float
        Closed-loop spectral radius with the discrete plant (exact, from the model).
    stable : bool
        ``spectral_radius < 1``.
    response_error : float
        Largest relative error of the rebuilt controller's frequency response on
        ``z = e^{jθ}``, ``θ`` in ``[1e-3, π]`` (log-spaced, 400 points).
    """

    form: str
    rounding: str
    max_pole_modulus: float
    integrator_pole: complex | None
    integrator_drift: float | None
    controller_stable: bool
    spectral_radius: float
    stable: bool
    response_error: float

    def to_dict(self) -> dict[str, Any]:
        """Plain data (complex as ``[re, im]``, non-finite as None)."""
        return jsonable({f.name: getattr(self, f.name) for f in fields(self)})


@dataclass(frozen=True, eq=False)
class QuantizationReport:
    """The rows of :func:`quantization_check` and what they were computed from.

    Attributes
    ----------
    rows : tuple of QuantizationRow
        One per (form, rounding), forms outer.
    dt : float
        Sampling period T (s).
    integrator : bool
        Whether the controller has an integrator (within ``integrator_tol``).
    nominal_spectral_radius : float
        Closed-loop spectral radius with the controller as given.
    forms, roundings : tuple of str
        What was checked (rounding labels).
    controller : control.LTI
        The controller as given.
    plant : control.StateSpace
        The discrete plant of the loop.
    """

    rows: tuple[QuantizationRow, ...]
    dt: float
    integrator: bool
    nominal_spectral_radius: float
    forms: tuple[str, ...]
    roundings: tuple[str, ...]
    controller: ct.LTI = field(repr=False)
    plant: ct.StateSpace = field(repr=False)

    def __iter__(self) -> Iterator[QuantizationRow]:
        return iter(self.rows)

    def __len__(self) -> int:
        return len(self.rows)

    def row(self, form: str, rounding: Rounding) -> QuantizationRow:
        """The row of `form` under `rounding`.

        Parameters
        ----------
        form : {"tf", "sos"}
            The form.
        rounding : str or int
            As given to :func:`quantization_check` (``"float32"``, ``4``, ``"4dec"``)
            or as labelled in the rows (``"4 sig"``, ``"4 dec"``).

        Returns
        -------
        QuantizationRow

        Raises
        ------
        KeyError
            If the report has no such row.
        """
        label = _parse_rounding(rounding)[2]
        for r in self.rows:
            if r.form == form and r.rounding == label:
                return r
        raise KeyError(f"no row for form={form!r}, rounding={label!r}.")

    def to_dict(self) -> dict[str, Any]:
        """Plain data: the summary and the rows."""
        return jsonable(
            {
                "dt": self.dt,
                "integrator": self.integrator,
                "nominal_spectral_radius": self.nominal_spectral_radius,
                "rows": [r.to_dict() for r in self.rows],
            }
        )

    def table(self) -> str:
        """A plain-text table of the rows."""
        head = (
            f"{'form':<4} {'rounding':<8} {'max|p| (int. exc.)':>18} {'|p_int|-1':>10} "
            f"{'loop rho':>10} {'loop':>8} {'resp. err':>9}"
        )
        lines = [head, "-" * len(head)]
        for r in self.rows:
            drift = "-" if r.integrator_drift is None else f"{r.integrator_drift:+.1e}"
            mark = "" if r.controller_stable else " !"
            lines.append(
                f"{r.form:<4} {r.rounding:<8} {r.max_pole_modulus:>16.6f}{mark:<2} {drift:>10} "
                f"{r.spectral_radius:>10.6f} {'stable' if r.stable else 'UNSTABLE':>8} "
                f"{r.response_error:>9.1e}"
            )
        if not all(r.controller_stable for r in self.rows):
            lines.append("! controller pole on or outside the unit circle (integrator apart)")
        return "\n".join(lines)


def _discrete_plant(plant: Any, t: float) -> ct.StateSpace:
    """``P_d⁻`` of a continuous `plant`, or a discrete `plant` with dt = `t`, as a state space."""
    if not isinstance(plant, ct.TransferFunction | ct.StateSpace):
        raise TypeError(
            "`plant` must be a control.TransferFunction or control.StateSpace, "
            f"got {type(plant).__name__}."
        )
    if plant.ninputs != 1 or plant.noutputs != 1:
        raise ValueError("`plant` must be SISO.")
    if ct.isctime(plant, strict=True):
        return discretize(plant, t)
    check_same_dt(plant, t, "plant")
    if np.any(ss_matrices(plant)[3]):
        raise ValueError(
            "`plant` is discrete with a direct feedthrough; the sampler reads y(kT⁻), so "
            "the discrete plant is strictly proper: give the continuous plant, or "
            "hlddc_opt.discretize(plant, T)."
        )
    return plant if isinstance(plant, ct.StateSpace) else ct.ss(plant)


def _check_options(
    controller: ct.LTI, sampling_time: Any, forms: Any, roundings: Any
) -> tuple[float, list[tuple[str, int | None, str]]]:
    """T and the parsed roundings; the controller must already be checked."""
    t = float(controller.dt)
    if sampling_time is not None:
        check_same_dt(controller, check_sampling_time(sampling_time), "controller")
    if isinstance(forms, str) or not all(f in _FORMS for f in forms) or not len(forms):
        raise ValueError(f"`forms` must be a non-empty sequence of {_FORMS}, got {forms!r}.")
    if isinstance(roundings, str | int) or not len(roundings):
        raise ValueError(f"`roundings` must be a non-empty sequence, got {roundings!r}.")
    return t, [_parse_rounding(r) for r in roundings]


def _rebuilt(
    form: str, kind: str, digits: int | None, direct: tuple[NDArray, NDArray], sos: SOSForm
) -> tuple[NDArray, ct.StateSpace, Any]:
    """Poles, state space (as it runs) and response function of the rounded form."""
    t = sos.dt
    if form == "tf":
        b = _round(direct[0], kind, digits)
        a = _round(direct[1], kind, digits)
        a[0] = 1.0
        poles = np.roots(a).astype(complex) if a.size > 1 else np.zeros(0, complex)

        def response(zg: NDArray) -> NDArray:
            return np.polyval(b[::-1], 1 / zg) / np.polyval(a[::-1], 1 / zg)

        return poles, _direct_form_ss(b, a, t), response
    sec = _round(sos.sections, kind, digits)
    sec[:, 3] = 1.0
    gain = float(_round(np.array([sos.gain]), kind, digits)[0])
    rounded = SOSForm(sec, gain, t, sos.integrator_section)
    return rounded.poles(), rounded.state_space(), rounded


def _row(
    form: str,
    label: str,
    rebuilt: tuple[NDArray, ct.StateSpace, Any],
    plant_d: ct.StateSpace,
    has_int: bool,
    reference: tuple[NDArray, NDArray],
) -> QuantizationRow:
    """The row of one rebuilt form; `reference` is ``(z, K(z))`` of the given controller."""
    poles, ctrl, response = rebuilt
    zg, h0 = reference
    ip = None
    others = poles
    if has_int and poles.size:
        i = int(np.argmin(np.abs(poles - 1.0)))
        ip = complex(poles[i])
        others = np.delete(poles, i)
    pmax = float(np.max(np.abs(others))) if others.size else 0.0
    rho = _spectral_radius(plant_d, ctrl)
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.abs(response(zg) - h0) / np.abs(h0)
    err = float(np.max(np.where(np.isnan(err), np.inf, err)))
    return QuantizationRow(
        form=form,
        rounding=label,
        max_pole_modulus=pmax,
        integrator_pole=ip,
        integrator_drift=None if ip is None else abs(ip) - 1.0,
        controller_stable=bool(pmax < 1.0),
        spectral_radius=rho,
        stable=bool(rho < 1.0),
        response_error=err,
    )


def quantization_check(
    controller: ct.LTI,
    plant: ct.LTI,
    sampling_time: float | None = None,
    *,
    forms: Sequence[str] = ("tf", "sos"),
    roundings: Sequence[Rounding] = ("float64", "float32", 6, 4),
    integrator_tol: float = 1e-9,
) -> QuantizationReport:
    """What rounding the implemented coefficients does to the controller and the loop.

    For each form (``"tf"``: the difference equation's ``b``, ``a``; ``"sos"``: the
    sections of :func:`hlddc_opt.export.to_sos` and the gain) and each rounding, the
    coefficients are rounded, the controller is rebuilt from them (as it runs:
    direct form, or the cascade) and its poles, the closed-loop spectral radius
    with the discrete plant and its frequency-response error are reported.

    Parameters
    ----------
    controller : control.TransferFunction or control.StateSpace
        Discrete SISO controller, dt = T.
    plant : control.TransferFunction or control.StateSpace
        Continuous plant model, discretised by :func:`hlddc_opt.discretize` (ZOH,
        the toolbox's sampling convention), or a discrete plant with dt = T and no
        direct feedthrough.
    sampling_time : float, optional
        T (s); default ``controller.dt``, with which it must agree.
    forms : sequence of {"tf", "sos"}, optional
        Forms to check.
    roundings : sequence, optional
        ``"float64"`` (the form as computed), ``"float32"``, an int n or ``"nsig"``
        (n significant digits), ``"ndec"`` (n decimals, as the note prints).
    integrator_tol : float, optional
        A pole within this distance of 1 is the integrator
        (:func:`hlddc_opt.export.to_sos`); it is reported apart, not in
        ``max_pole_modulus``.

    Returns
    -------
    QuantizationReport
        One :class:`QuantizationRow` per form and rounding.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> from hlddc_opt.analysis import quantization_check
    >>> ex = ho.examples.flexible_transmission()
    >>> rep = quantization_check(ex.hlddc_note, ex.plant, roundings=["float64"])
    >>> round(rep.row("tf", "float64").max_pole_modulus, 4)  # as printed in the note
    1.0002
    """
    direct = difference_equation(controller)  # checks `controller`
    t, parsed = _check_options(controller, sampling_time, forms, roundings)
    sos = to_sos(controller, integrator_tol=integrator_tol)
    plant_d = _discrete_plant(plant, t)
    has_int = sos.integrator_section is not None
    nominal = controller if isinstance(controller, ct.StateSpace) else _direct_form_ss(*direct, t)
    zg = np.exp(1j * np.logspace(-3, np.log10(np.pi), 400))
    with np.errstate(divide="ignore", invalid="ignore"):
        h0 = np.asarray(controller(zg), dtype=complex).reshape(-1)
    rows = [
        _row(f, label, _rebuilt(f, kind, digits, direct, sos), plant_d, has_int, (zg, h0))
        for f in forms
        for kind, digits, label in parsed
    ]
    return QuantizationReport(
        rows=tuple(rows),
        dt=t,
        integrator=has_int,
        nominal_spectral_radius=_spectral_radius(plant_d, nominal),
        forms=tuple(forms),
        roundings=tuple(p[2] for p in parsed),
        controller=controller,
        plant=plant_d,
    )
