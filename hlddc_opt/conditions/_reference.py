"""A reference that meets the interpolation conditions: :func:`admissible_reference`.

Re-exported by :mod:`hlddc_opt.conditions`, whose notes give the conditions; the
construction is in the function's notes.
"""

from __future__ import annotations

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._models import evaluate_model
from ..data import FrequencyData, as_frequency_data, check_sampling_time
from ..plant import PlantFacts, plant_facts
from ..sampling import discretize
from ._positions import _groups, _taylor_at_one, _unstable_positions, sampled_plant_zeros


# ------------------------------------------------------------ admissible reference
def _series_coefficients(num: NDArray, den: NDArray, n: int) -> NDArray:
    """First `n` Taylor coefficients at 0 (ascending) of ``num/den`` (descending polys)."""
    a = np.zeros(n)
    b = np.zeros(n)
    na, nb = num[::-1], den[::-1]
    a[: min(n, na.size)] = na[:n]
    b[: min(n, nb.size)] = nb[:n]
    out = np.zeros(n)
    for k in range(n):
        out[k] = (a[k] - np.dot(out[:k], b[k:0:-1])) / b[0]
    return out


def admissible_reference(
    data: FrequencyData,
    bandwidth: float,
    *,
    damping: float = 1.0,
    sampling_time: float | None = None,
    relative_degree: int = 2,
    unstable_poles: ArrayLike | None = None,
    facts: PlantFacts | None = None,
) -> ct.TransferFunction:
    """A reference model that meets the plant's interpolation conditions.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        Continuous SISO plant data; their integrators, RHP zeros and (declared or
        validated) unstable poles set the conditions (:func:`hlddc_opt.plant_facts`).
    bandwidth : float
        ``ω_b`` (rad/s): the natural frequency of the reference's poles. Unstable poles
        need ``ω_b`` above them (else the numerator grows large: overshoot).
    damping : float, optional
        ``ζ`` of the dominant pole pair, in (0, 1] (1: real double pole).
    sampling_time : float, optional
        T of the sampled loop: the conditions at the unstable poles are met by the
        ZOH-sampled ``M_d`` at ``e^{pT}`` exactly (module notes).
    relative_degree : int, optional
        ``r >= 1`` of M (numerator degree ``c − 1``, denominator ``c − 1 + r``).
    unstable_poles : array_like, optional
        The plant's unstable poles (rad/s); default: the data's validated estimate.
    facts : PlantFacts, optional
        :func:`hlddc_opt.plant_facts` of `data`, if already known.

    Returns
    -------
    control.TransferFunction
        ``M(s) = A(s) n(s)/d(s)``: proper, stable, ``M(0) = 1``.

    Raises
    ------
    ValueError
        Bad arguments, a plant with zeros at ``s = 0`` (no reference with ``M(0) = 1``
        is admissible), declared unstable poles whose positions are unknown, or a
        singular system of conditions.

    Notes
    -----
    ``d(s) = (s² + 2ζω_b s + ω_b²)(s + ω_b)^{n_d − 2}`` (for ``n_d >= 2``; ``s + ω_b``
    for ``n_d = 1``), ``A(s) = Π (z_i − s)/(z̄_i + s)`` the all-pass factor of the plant's
    RHP zeros (``|A(jω)| = 1``, ``A(0) = 1``, ``M(z_i) = 0``), and
    ``n(s) = Σ_{k<c} n_k (s/ω_b)^k`` with ``c`` real linear conditions on the ``n_k``:

    * ``1 − M = O(s^{max(p, 1)})`` (``M(0) = 1``, and ``p`` plant integrators): the
      Taylor coefficients of ``M`` at 0 are those of 1 up to ``s^{max(p,1) − 1}``; with
      `sampling_time`, ``1 − M_d = O((z − 1)^{max(p, 1)})`` instead, the same at
      ``z = 1`` on the ZOH-sampled ``M_d`` (linear in the ``n_k`` too). For ``p >= 2`` the
      continuous condition does not give the sampled one: with ``M = (3s + 1)/(s + 1)³``
      and ``1/s²`` at ``T = 0.1``, ``1 − M_d`` has a zero at 1 and another near it, the
      ideal controller a zero at ``z = 1`` next to a pole, and the designs a closed-loop
      pole at ``|z| >= 0.9995`` (a decay 200 times slower than M);
    * at each unstable pole ``p_u`` (a pair gives two real conditions):
      ``M(p_u) = 1``, or with `sampling_time` ``M_d(e^{p_u T}) = 1``, where
      ``M_d = Σ n_k B_{k,d}`` is linear in the ``n_k`` (the ZOH discretisation of
      ``M = Σ n_k B_k``, ``B_k = A (s/ω_b)^k / d``, is linear in ``n``);

    * with `sampling_time`, at each zero ``ζ`` of the sampled plant on or outside the
      unit circle (:func:`sampled_plant_zeros`, from the data's validated fit):
      ``M_d(ζ) = 0``, else the ideal controller has an unstable pole there (on
      ``1/(s²(s + 1))`` at ``T = 0.1``, ``ζ = −3.64``: no route finds a stabilising
      start without it);

    ``n_d = c − 1 + r``, so the square system has exactly one solution (when it is
    regular). With the conditions met, ``K* = M/(P(1 − M))`` cancels no plant
    integrator and no unstable pole, and keeps the RHP zeros out of its poles.

    Examples
    --------
    >>> import numpy as np, control as ct, hlddc_opt as ho
    >>> w = np.logspace(-2, 3, 500)
    >>> data = ho.FrequencyData.from_model(ct.tf([1], [1, 0, 0]), w)  # 1/s²
    >>> M = ho.admissible_reference(data, 1.0)
    >>> np.round(M.num[0][0], 6).tolist(), np.round(M.den[0][0], 6).tolist()
    ([3.0, 1.0], [1.0, 3.0, 3.0, 1.0])
    """
    data = as_frequency_data(data, "data", continuous=True)
    if not data.issiso:
        raise ValueError("admissible_reference() handles SISO plant data.")
    wb = _positive(bandwidth, "bandwidth")
    zeta = _positive(damping, "damping")
    if zeta > 1:
        raise ValueError(f"`damping` must be in (0, 1], got {damping!r}.")
    t = None if sampling_time is None else check_sampling_time(sampling_time)
    if isinstance(relative_degree, bool) or not isinstance(relative_degree, int | np.integer):
        raise TypeError(f"`relative_degree` must be an integer >= 1, got {relative_degree!r}.")
    if relative_degree < 1:
        raise ValueError(f"`relative_degree` must be >= 1, got {relative_degree}.")
    facts = plant_facts(data) if facts is None else facts
    if facts.zeros_at_origin:
        raise ValueError(
            f"the plant has {facts.zeros_at_origin} zero(s) at s = 0 (its data rise with "
            f"slope {facts.slope:.2f} at low frequency): no reference with M(0) = 1 is "
            "admissible, a step cannot be tracked. An internally stable loop needs M to "
            f"vanish at s = 0, e.g. M = {2 * zeta * wb:.4g} s/(s² + {2 * zeta * wb:.4g} s + "
            f"{wb**2:.4g}) (no step tracking)."
        )
    poles, unlocated = _unstable_positions(data, facts, unstable_poles)
    if unlocated:
        raise ValueError(
            f"the data declare {unlocated} unstable pole(s) but no validated fit of them says "
            "where (plant_facts(data).reason); pass their positions, unstable_poles=[...]."
        )
    p_int = max(facts.integrators, 1)
    reps = _groups(poles)
    zetas = [] if t is None else _groups(sampled_plant_zeros(facts, t))

    def count(values: list[complex]) -> int:
        return sum(1 if abs(v.imag) <= 1e-9 * max(1.0, abs(v)) else 2 for v in values)

    c = p_int + count(reps) + count(zetas)
    n_d = c - 1 + int(relative_degree)
    pair = np.array([1.0, 2 * zeta * wb, wb**2])
    if n_d == 1:
        d = np.array([1.0, wb])
    else:
        d = np.polymul(pair, np.poly(np.full(n_d - 2, -wb)))
    a_num, a_den = np.array([1.0]), np.array([1.0])
    for z in facts.rhp_zeros:  # all-pass Π (z − s)/(z̄ + s), real coefficients overall
        a_num = np.polymul(a_num, [-1.0, z])
        a_den = np.polymul(a_den, [1.0, np.conj(z)])
    a_num, a_den = np.real_if_close(a_num, tol=1e6).real, np.real_if_close(a_den, tol=1e6).real
    den = np.polymul(a_den, d)
    basis_num = [np.polymul(a_num, np.r_[wb**-k, np.zeros(k)]) for k in range(c)]
    rows, rhs = [], []
    if t is None:  # 1 − M = O(s^p_int): the Taylor coefficients of M at 0 are those of 1
        taylor = np.array([_series_coefficients(b, den, p_int) for b in basis_num])
    else:  # 1 − M_d = O((z − 1)^p_int): the same at z = 1, in (z − 1)/(ω_b T)
        basis_d = [discretize(ct.tf(b, den), t) for b in basis_num]
        taylor = np.array([_taylor_at_one(m, p_int, wb * t) for m in basis_d])
    for j in range(p_int):
        rows.append(taylor[:, j])
        rhs.append(1.0 if j == 0 else 0.0)
    targets = [(p, 1.0) for p in reps] + [(zeta, 0.0) for zeta in zetas]
    for k, (p, value) in enumerate(targets):
        if t is None:
            vals = np.array([np.polyval(b, p) / np.polyval(den, p) for b in basis_num])
        else:
            zp = np.exp(p * t) if k < len(reps) else p
            vals = np.array([complex(evaluate_model(m, [zp])[0, 0, 0]) for m in basis_d])
        rows.append(vals.real)
        rhs.append(value)
        if abs(p.imag) > 1e-9 * max(1.0, abs(p)):
            rows.append(vals.imag)
            rhs.append(0.0)
    a = np.array(rows, dtype=float)
    if np.linalg.cond(a) > 1e12:
        raise ValueError(
            "the interpolation conditions are singular for this bandwidth (an unstable "
            "pole too close to another condition?); try another `bandwidth`."
        )
    coef = np.linalg.solve(a, np.array(rhs))
    num = np.zeros(1)
    for k, b in zip(coef, basis_num, strict=True):
        num = np.polyadd(num, k * b)
    num = np.trim_zeros(num, "f")
    return ct.tf(num, den)


def _positive(value: object, name: str) -> float:
    if isinstance(value, bool):
        raise TypeError(f"`{name}` must be a positive number, got {value!r}.")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"`{name}` must be a positive number, got {value!r}.") from None
    if not np.isfinite(x) or x <= 0:
        raise ValueError(f"`{name}` must be a positive finite number, got {value!r}.")
    return x
