"""Frequency data of the ideal controller, continuous (L-DDC) and hybrid (HLDDC).

Continuous, the note's equation (kstarjw):

    K*(jω_i) = Φ_i^{-1} M(jω_i) (I − M(jω_i))^{-1}.

Hybrid, the note's equation (kdjwinterp), on ``z_i = e^{jω_i T}``:

    K_d*(z_i) = (Φ_i R(jω_i))^{-1} M(jω_i) (I − M(jω_i))^{-1},

which assumes band-limited signals. The aliasing-aware variant replaces
``Φ_i R(jω_i)`` by the discrete plant ``P_d⁻(z_i)`` of
:func:`hlddc_opt.sampled_plant` and ``M(jω_i)`` by the ZOH-sampled reference
``M_d⁻(z_i)`` (same sampling convention), so that ``K_d = M_d/(P_d⁻(1 − M_d))``
makes the loop match M exactly at the sampling instants.

Square MIMO plants (p × p, p ≥ 2) use the same formulas with matrix products,
``K* = Φ⁻¹ M (I − M)⁻¹`` at each frequency (the order matters: the loop is
``(I + P K)⁻¹ P K = M``); non-square data are refused (square plants are required).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._models import check_continuous_model, evaluate_model, is_static
from .aliasing import sampled_plant
from .data import FrequencyData, _check_omega, as_frequency_data, check_sampling_time
from .plant import (
    _integrators_of,
    _low_frequency_slope,
    _singular_value_slopes,
    plant_integrators,
    unstable_plant_poles,
)
from .realization import conditioned_realization
from .sampling import discretize

__all__ = [
    "IntegralAction",
    "check_grid",
    "check_reference",
    "check_square",
    "ideal_continuous",
    "ideal_discrete",
    "integral_action",
    "model_matching_controller",
    "needs_integrator",
    "plant_integrators",
    "unstable_plant_poles",
]

ReferenceSampling = Literal["note", "zoh"]


def check_grid(grid: ArrayLike, sampling_time: float) -> NDArray[np.float64]:
    """A target grid: valid frequencies, all below the Nyquist frequency ``π/T``.

    Parameters
    ----------
    grid : array_like
        Frequencies (rad/s).
    sampling_time : float
        Sampling period T (s).

    Returns
    -------
    ndarray
    """
    w = _check_omega(grid, "grid")
    nyq = np.pi / sampling_time
    if w[-1] >= nyq:
        raise ValueError(
            f"`grid` must lie below the Nyquist frequency π/T = {nyq:.6g} rad/s; "
            f"got max {w[-1]:.6g} rad/s."
        )
    return w


def check_square(data: FrequencyData, name: str = "data") -> int:
    """The size p of square plant data (m = p), else a ValueError saying so.

    The ideal controller ``K* = P⁻¹ M (I − M)⁻¹`` inverts the plant: the design,
    the targets, the baselines and the loop checks require as many inputs as outputs.

    Parameters
    ----------
    data : FrequencyData
        Plant data, shape (p, m, N).
    name : str, optional
        Argument name, for the message.

    Returns
    -------
    int
        p.

    Examples
    --------
    >>> import numpy as np, hlddc_opt as ho
    >>> from hlddc_opt.ideal import check_square
    >>> check_square(ho.FrequencyData([1.0, 2.0], np.ones((2, 2, 2))))
    2
    """
    p, m = data.shape
    if p != m:
        raise ValueError(
            f"`{name}` is {p}x{m} ({p} outputs, {m} inputs): square plants are required "
            "(as many inputs as outputs), since the ideal controller K* = P⁻¹M(I − M)⁻¹ "
            "inverts the plant."
        )
    return p


def check_reference(reference: object, nout: int) -> ct.LTI:
    """Check the reference model: continuous, proper, stable, ``nout x nout``.

    Parameters
    ----------
    reference : control.LTI
        The reference model M.
    nout : int
        Number of plant outputs.

    Returns
    -------
    control.LTI
        `reference` itself.
    """
    check_continuous_model(reference, "reference")
    if is_static(reference):
        gain = np.asarray(evaluate_model(reference, [0.0]))[..., 0]
        raise ValueError(
            f"`reference` is a static gain (M = {np.round(gain.real, 6).tolist()}): the ideal "
            "controller K* = P⁻¹M(I − M)⁻¹ is then infinite (M = 1) or zero (M = 0); give a "
            "dynamic reference with M(0) = 1, e.g. 1/(τs + 1) with τ the response time you "
            "want."
        )
    if reference.noutputs != nout or reference.ninputs != nout:
        raise ValueError(
            f"`reference` must be {nout}x{nout} to match the plant's outputs, got "
            f"{reference.noutputs}x{reference.ninputs}."
        )
    poles = np.atleast_1d(ct.poles(reference))
    if poles.size and np.max(poles.real) >= 0:
        raise ValueError(
            "`reference` must be stable (all poles with Re p < 0); it has a pole at "
            f"{poles[np.argmax(poles.real)]:.6g}."
        )
    return reference


def model_matching_controller(
    plant: NDArray[np.complex128],
    reference: NDArray[np.complex128],
    omega: NDArray[np.float64],
    *,
    plant_name: str = "data",
) -> NDArray[np.complex128]:
    """``Φ^{-1} M (I − M)^{-1}`` frequency by frequency, shapes ``(p, m, N)``.

    Parameters
    ----------
    plant : ndarray, shape (p, p, N)
        Plant values ``Φ``.
    reference : ndarray, shape (p, p, N)
        Reference values ``M``.
    omega : ndarray, shape (N,)
        Frequencies (rad/s), for the messages.
    plant_name : str, optional
        Argument name of the plant data, for the messages.

    Returns
    -------
    ndarray, shape (p, p, N)

    Raises
    ------
    ValueError
        Naming the frequency where ``Φ`` or ``I − M`` is singular.
    """
    p, m, _ = plant.shape
    if p != m:
        raise ValueError(
            f"`{plant_name}` must be square to be inverted (K* = Φ⁻¹M(I − M)⁻¹), got {p}x{m}."
        )
    phi = np.moveaxis(plant, -1, 0)  # (N, p, p)
    mm = np.moveaxis(reference, -1, 0)
    eye = np.eye(p)
    scale = np.max(np.abs(phi))
    with np.errstate(divide="ignore", invalid="ignore"):
        bad_p = (np.linalg.cond(phi) > 1e12) | (np.max(np.abs(phi), axis=(1, 2)) <= 1e-14 * scale)
        bad_m = np.linalg.cond(eye - mm) > 1e12
    bad_p |= ~np.isfinite(np.linalg.cond(phi))
    bad_m |= ~np.isfinite(np.linalg.cond(eye - mm))
    if np.any(bad_p):
        i = int(np.flatnonzero(bad_p)[0])
        raise ValueError(
            f"`{plant_name}`: the plant response is zero (singular) at omega = "
            f"{omega[i]:.6g} rad/s and cannot be inverted."
        )
    if np.any(bad_m):
        i = int(np.flatnonzero(bad_m)[0])
        raise ValueError(
            f"`reference`: M(jω) = I at omega = {omega[i]:.6g} rad/s, so (I − M)⁻¹ "
            "does not exist; remove that frequency from the data."
        )
    k = np.linalg.solve(phi, mm) @ np.linalg.inv(eye - mm)
    return np.moveaxis(k, 0, -1)


@dataclass(frozen=True)
class IntegralAction:
    """How many integrators the ideal controller has, and why.

    ``K* = P⁻¹ M (1 − M)⁻¹`` has a pole at ``s = 0`` (``z = 1``) of multiplicity
    ``q − ℓ``: ``q`` zeros of ``1 − M`` at 0 (``q = 1`` when ``M(0) = 1``) less the
    plant's ``ℓ`` integrators. This is structure, known from the reference model and
    the low-frequency slope of the data, not a pole position to be detected.

    Attributes
    ----------
    count : int
        ``max(q − ℓ, 0)``: the integrators of ``K*``.
    reference_zeros : int
        ``q``.
    plant_integrators : int
        ``ℓ``, from the slope of ``log|P|`` over the lowest half-decade of the data.
    slope : float
        That slope (``−ℓ`` for a plant whose data reach low enough).
    reason : str
        The decision in words.
    channels : int
        The number of channels p that each carry `count` integrators (1 for SISO).
        For a square p × p plant, ``I − M(s) = s^q N(s)`` with ``N(0)`` invertible and
        a plant ``P(s) = P̃(s)/s^ℓ`` give ``K* ∝ s^{−(q − ℓ)} I`` near ``s = 0``: the
        same integrators in every channel, :attr:`states` of them in all.
    """

    count: int
    reference_zeros: int
    plant_integrators: int
    slope: float
    reason: str
    channels: int = 1

    @property
    def states(self) -> int:
        """Integrator states of the controller, ``count × channels``."""
        return self.count * self.channels

    def to_dict(self) -> dict:
        """The decision as plain data."""
        return {
            "count": self.count,
            "reference_zeros": self.reference_zeros,
            "plant_integrators": self.plant_integrators,
            "slope": self.slope,
            "reason": self.reason,
            "channels": self.channels,
        }


def _zeros_at_origin(num: NDArray, den: NDArray, tol: float = 1e-9) -> int:
    """Multiplicity of ``s = 0`` as a zero of ``1 − num/den`` (coefficients descending)."""
    n = max(num.size, den.size)
    diff = np.pad(den, (n - den.size, 0)) - np.pad(num, (n - num.size, 0))
    scale = max(float(np.max(np.abs(diff))), float(np.max(np.abs(den))))
    q = 0
    for c in diff[::-1]:
        if abs(c) > tol * scale:
            break
        q += 1
    return q


def integral_action(reference: ct.LTI, data: FrequencyData) -> IntegralAction:
    """The integrators of the ideal controller, from the reference and the plant data.

    Parameters
    ----------
    reference : control.TransferFunction or control.StateSpace
        Continuous reference model M, 1 × 1 or p × p like the plant (diagonal or
        full, transfer function or state space).
    data : FrequencyData
        Continuous plant data, SISO or square p × p, reaching low enough for the slope
        to show the plant's own integrators (a decade below the loop's bandwidth).

    Returns
    -------
    IntegralAction

    Raises
    ------
    ValueError
        For square MIMO data whose integral structure is not the same in every
        channel (see Notes).

    Notes
    -----
    Square MIMO (p ≥ 2): the expansion ``I − M(s) = Σ_k N_k s^k`` at ``s = 0`` comes from
    a realisation of M (``N_0 = I − M(0)``, ``N_k = C A^{−(k+1)} B``), without any
    transfer-function conversion; ``q`` is the number of leading ``N_k`` that vanish,
    and ``N_q`` must be invertible (``M(0) = I`` and ``M'(0)`` invertible for ``q = 1``,
    which any diagonal reference with ``M(0) = I`` has). The plant's ``ℓ`` is the
    common low-frequency slope of its singular values, which must agree. Then
    ``K* ∝ s^{−(q − ℓ)} I`` near 0: ``count = max(q − ℓ, 0)`` integrators in each of the
    p channels (:attr:`IntegralAction.states` in all). A structure that differs
    between directions (``N_q`` singular, or a plant that integrates in some
    directions only) is refused rather than half-handled: the route puts
    ``z/(z − 1) I`` back after the fit, which such a structure would not have.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> M = ct.tf([1], [1, 2, 1])
    >>> w = np.logspace(-3, 2, 200)
    >>> ho.integral_action(M, ho.FrequencyData.from_model(ct.tf([1], [1, 1]), w)).count
    1
    >>> ho.integral_action(M, ho.FrequencyData.from_model(ct.tf([1], [1, 1, 0]), w)).count
    0
    """
    data = as_frequency_data(data, "data", continuous=True)
    check_continuous_model(reference, "reference")
    if not data.issiso:
        return _integral_action_mimo(check_reference(reference, check_square(data)), data)
    if reference.ninputs != 1 or reference.noutputs != 1:
        raise ValueError(
            f"`reference` must be 1x1 like the SISO plant, got "
            f"{reference.noutputs}x{reference.ninputs}."
        )
    tf = reference if isinstance(reference, ct.TransferFunction) else ct.tf(reference)
    num = np.atleast_1d(np.asarray(tf.num[0][0], dtype=float))
    den = np.atleast_1d(np.asarray(tf.den[0][0], dtype=float))
    q = _zeros_at_origin(num, den)
    slope = _low_frequency_slope(data)
    ell = _integrators_of(slope)
    count = max(q - ell, 0)
    why = (
        f"1 − M has {q} zero(s) at s = 0"
        + (
            " (M(0) = 1)"
            if q
            else f" (M(0) = {complex(evaluate_model(reference, [0])[0, 0, 0]).real:.6g})"
        )
        + f"; the plant data fall with slope {slope:.2f} below {data.omega[0] * 10**0.5:.3g} rad/s"
        + f" ({ell} integrator(s))"
    )
    return IntegralAction(count, q, ell, slope, why)


def _expansion_at_zero(reference: ct.LTI) -> tuple[int, NDArray]:
    """``q`` and ``N_q`` of ``I − M(s) = Σ_k N_k s^k`` at ``s = 0`` (see integral_action).

    A coefficient vanishes when it is below 1e-9 of its natural scale
    ``‖C‖ ‖A^{−(k+1)}‖ ‖B‖`` (that of ``1 + ‖M(0)‖`` for ``N_0``)."""
    a, b, c, d = conditioned_realization(reference)
    p = d.shape[0]
    ainv = np.linalg.inv(a)  # M is stable: A is invertible
    n0 = np.eye(p) - d + c @ ainv @ b
    if np.linalg.norm(n0, 2) > 1e-9 * (1.0 + np.linalg.norm(np.eye(p) - n0, 2)):
        return 0, n0
    power = ainv
    for q in range(1, a.shape[0] + 1):
        power = power @ ainv
        nq = c @ power @ b
        scale = np.linalg.norm(c, 2) * np.linalg.norm(power, 2) * np.linalg.norm(b, 2)
        if np.linalg.norm(nq, 2) > 1e-9 * scale:
            return q, nq
    raise ValueError("`reference`: I − M(s) vanishes identically; M must not be the identity.")


def _integral_action_mimo(reference: ct.LTI, data: FrequencyData) -> IntegralAction:
    """:func:`integral_action` of a square p × p plant (see its Notes)."""
    p = data.shape[0]
    q, nq = _expansion_at_zero(reference)
    if np.linalg.cond(nq) > 1e8:
        what = (
            "I − M(0) is singular but not zero (M(0) = I in some directions only)"
            if q == 0
            else f"I − M(s) = s^{q} N(s) with N(0) singular (the channels of M differ in "
            "their order of contact with I at s = 0)"
        )
        raise ValueError(
            f"`reference`: {what}; the MIMO route needs the same integral structure in "
            "every channel: M(0) = I with M'(0) invertible (e.g. a diagonal reference with "
            "M(0) = I), or I − M(0) invertible (no integral action)."
        )
    slopes = _singular_value_slopes(data)
    ells = [_integrators_of(float(x)) for x in slopes]
    if len(set(ells)) > 1:
        raise ValueError(
            "`data`: the plant integrates in some directions only (low-frequency slopes of "
            f"its singular values {np.round(slopes, 2).tolist()}); the MIMO route needs the "
            "same number of integrators in every channel."
        )
    ell = ells[0]
    count = max(q - ell, 0)
    why = (
        f"I − M(s) = s^{q} N(s) with N(0) invertible"
        + (" (M(0) = I)" if q else " (M(0) ≠ I: no integral action asked)")
        + f"; the plant's singular values fall with slopes {np.round(slopes, 2).tolist()} "
        f"below {data.omega[0] * 10**0.5:.3g} rad/s ({ell} integrator(s) per channel); "
        f"{count} integrator(s) in each of the {p} channels"
    )
    return IntegralAction(count, q, ell, float(np.mean(slopes)), why, channels=p)


def needs_integrator(
    reference: ct.LTI | None = None,
    plant: FrequencyData | None = None,
    target: FrequencyData | None = None,
) -> bool:
    """Whether the ideal controller needs integral action (see :func:`integral_action`).

    Parameters
    ----------
    reference : control.LTI, optional
        Continuous reference model M.
    plant : FrequencyData, optional
        Continuous plant data.
    target : FrequencyData, optional
        Ideal controller data, used when `reference` or `plant` is missing: ``|Ψ|``
        grows like ``1/ω`` at low frequency.

    Returns
    -------
    bool
    """
    if reference is not None and plant is not None:
        return integral_action(reference, plant).count > 0
    if target is not None:
        if not target.issiso:  # every singular value grows like 1/ω
            return bool(np.max(_singular_value_slopes(target)) < -0.5)
        return bool(_low_frequency_slope(target) < -0.5)
    raise ValueError("needs_integrator() needs a reference and plant data, or target data.")


def _target_std(data: FrequencyData, omega: NDArray) -> NDArray | None:
    """Relative std of the ideal controller data: that of the plant data (``K* ∝ 1/P``
    to first order), interpolated log-linearly at `omega`."""
    if data.std is None:
        return None
    return np.exp(np.interp(np.log(omega), np.log(data.omega), np.log(data.std)))


def ideal_continuous(data: FrequencyData, reference: ct.LTI) -> FrequencyData:
    """Ideal continuous controller data of L-DDC, equation (kstarjw) of the note.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data ``Φ_i = P(jω_i)``, SISO or square p × p (shape (p, p, N)).
    reference : control.TransferFunction or control.StateSpace
        Continuous, proper, stable reference model M, of the plant's shape.

    Returns
    -------
    FrequencyData
        ``K*(jω_i)`` on the data's frequencies (continuous), shape (p, p, N).

    Raises
    ------
    ValueError
        Non-square data (square plants are required), or a reference of another shape.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> K = ho.ideal_continuous(ex.data_lddc, ex.reference)
    >>> K.nfreq
    100
    """
    data = as_frequency_data(data, "data", continuous=True)
    check_reference(reference, check_square(data))
    mval = evaluate_model(reference, 1j * data.omega)
    k = model_matching_controller(data.response, mval, data.omega)
    return FrequencyData(data.omega, k, std=data.std)


def ideal_discrete(
    data: FrequencyData,
    reference: ct.LTI,
    sampling_time: float,
    *,
    grid: ArrayLike | None = None,
    aliasing: int | str = 0,
    reference_sampling: ReferenceSampling = "note",
    feedthrough: ArrayLike | None = None,
    noise: float = 0.0,
    full_output: bool = False,
) -> FrequencyData | tuple[FrequencyData, dict]:
    """Ideal discrete controller data ``Ψ_i = K_d*(e^{jω_iT})``.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data ``P(jω)``, SISO or square p × p (shape (p, p, N)).
    reference : control.TransferFunction or control.StateSpace
        Continuous, proper, stable reference model M, of the plant's shape (diagonal
        or full; a MIMO transfer function is realised without slycot,
        :func:`hlddc_opt.realization.conditioned_realization`).
    sampling_time : float
        Sampling period T > 0 (s).
    grid : array_like, optional
        Target frequencies (rad/s), all below the Nyquist frequency ``π/T``.
        Default: the data's own frequencies, which must then all lie below
        Nyquist (frequencies at or above it are an error, not silently dropped).
    aliasing : int or "auto", optional
        Alias terms of the discrete plant (see :func:`sampled_plant`); 0
        (default) is the note's formula (kdjwinterp), ``Φ_i R(jω_i)``.
    reference_sampling : {"note", "zoh"}, optional
        ``"note"`` (default): ``M(jω_i)`` as in (kdjwinterp); ``"zoh"``: the
        exact ZOH-sampled reference ``M_d⁻(e^{jω_iT})``.
    feedthrough : float or array_like, optional
        Known ``P∞``, passed to :func:`sampled_plant`.
    noise : float, optional
        Relative noise level of the data, passed to :func:`sampled_plant` (with
        ``aliasing="auto"`` the sum stops at a fraction of it).
    full_output : bool, optional
        Also return a dict with the discrete plant and reference values and the
        :class:`AliasingReport`.

    Returns
    -------
    FrequencyData
        Discrete data (``sampling_time = T``) on the target grid, shape (p, p, N):
        ``(P_d⁻)⁻¹ M_d (I − M_d)⁻¹`` at each frequency, matrix products in this order.

    Raises
    ------
    ValueError
        Non-square data (square plants are required), or a reference of another shape.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> Psi = ho.ideal_discrete(ex.data, ex.reference, ex.sampling_time)
    >>> Psi.sampling_time, Psi.nfreq
    (0.9, 50)
    """
    data = as_frequency_data(data, "data", continuous=True)
    t = check_sampling_time(sampling_time)
    check_reference(reference, check_square(data))
    nyq = np.pi / t
    if grid is None:
        if data.omega[-1] >= nyq:
            n_above = int(np.sum(data.omega >= nyq))
            raise ValueError(
                f"`data` has {n_above} frequencies at or above the Nyquist frequency "
                f"π/T = {nyq:.6g} rad/s; the hybrid target lives below it. Pass "
                "`grid=` (target frequencies) to use the rest for the aliasing terms."
            )
        w = data.omega
    else:
        w = check_grid(grid, t)
    if reference_sampling not in ("note", "zoh"):
        raise ValueError(
            f"`reference_sampling` must be 'note' or 'zoh', got {reference_sampling!r}."
        )
    pd, report = sampled_plant(
        data, t, aliasing=aliasing, omega=w, feedthrough=feedthrough, noise=noise, full_output=True
    )
    if reference_sampling == "note":
        md = evaluate_model(reference, 1j * w)
    else:
        md = evaluate_model(discretize(reference, t), np.exp(1j * w * t))
    psi = model_matching_controller(pd.response, md, w)
    out = FrequencyData(w, psi, t, std=_target_std(data, w))
    if full_output:
        info = {"plant": pd, "reference": FrequencyData(w, md, t), "aliasing": report}
        return out, info
    return out
