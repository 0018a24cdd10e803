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
"""

from __future__ import annotations

from typing import Literal

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._models import check_continuous_model, evaluate_model
from .aliasing import sampled_plant
from .data import FrequencyData, _check_omega, as_frequency_data, check_sampling_time
from .sampling import discretize

__all__ = [
    "check_grid",
    "check_reference",
    "ideal_continuous",
    "ideal_discrete",
    "model_matching_controller",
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


def ideal_continuous(data: FrequencyData, reference: ct.LTI) -> FrequencyData:
    """Ideal continuous controller data of L-DDC, equation (kstarjw) of the note.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data ``Φ_i = P(jω_i)``.
    reference : control.TransferFunction or control.StateSpace
        Continuous, proper, stable reference model M.

    Returns
    -------
    FrequencyData
        ``K*(jω_i)`` on the data's frequencies (continuous).

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> ex = ho.examples.dc_motor()
    >>> K = ho.ideal_continuous(ex.data_lddc, ex.reference)
    >>> K.nfreq
    100
    """
    data = as_frequency_data(data, "data", continuous=True)
    check_reference(reference, data.shape[0])
    mval = evaluate_model(reference, 1j * data.omega)
    k = model_matching_controller(data.response, mval, data.omega)
    return FrequencyData(data.omega, k)


def ideal_discrete(
    data: FrequencyData,
    reference: ct.LTI,
    sampling_time: float,
    *,
    grid: ArrayLike | None = None,
    aliasing: int | str = 0,
    reference_sampling: ReferenceSampling = "note",
    feedthrough: ArrayLike | None = None,
    full_output: bool = False,
) -> FrequencyData | tuple[FrequencyData, dict]:
    """Ideal discrete controller data ``Ψ_i = K_d*(e^{jω_iT})``.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous plant data ``P(jω)``.
    reference : control.TransferFunction or control.StateSpace
        Continuous, proper, stable reference model M.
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
    full_output : bool, optional
        Also return a dict with the discrete plant and reference values and the
        :class:`AliasingReport`.

    Returns
    -------
    FrequencyData
        Discrete data (``sampling_time = T``) on the target grid.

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
    check_reference(reference, data.shape[0])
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
        data, t, aliasing=aliasing, omega=w, feedthrough=feedthrough, full_output=True
    )
    if reference_sampling == "note":
        md = evaluate_model(reference, 1j * w)
    else:
        md = evaluate_model(discretize(reference, t), np.exp(1j * w * t))
    psi = model_matching_controller(pd.response, md, w)
    out = FrequencyData(w, psi, t)
    if full_output:
        info = {"plant": pd, "reference": FrequencyData(w, md, t), "aliasing": report}
        return out, info
    return out
