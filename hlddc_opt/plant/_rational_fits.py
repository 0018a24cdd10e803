"""The rational fits that the validation of unstable poles and RHP zeros scores.

Rule 1's fits (:func:`_fits`), their score ``χ`` and the fit-free noise estimate; the
candidates in the right half-plane and their spread over the other fits (rule 2); the
stable fits with the candidates reflected (rule 3) and the effect of a reflected zero;
the corner factor that takes the poles and zeros at ``s = 0`` out of the data and puts
them back in the fit. The rules are in the notes of :mod:`hlddc_opt.plant`, which uses
these in :func:`hlddc_opt.plant.plant_facts`.
"""

from __future__ import annotations

from collections.abc import Iterator

import control as ct
import numpy as np
from numpy.typing import NDArray

from ..data import FrequencyData
from ..realization import conditioned_realization

#: stable-constrained vector-fitting relocations of rule 3
STABLE_RELOCATIONS = 6


# --------------------------------------------------------------------- the fits
def _noise_estimate(h: NDArray, w: NDArray) -> float:
    """A fit-free estimate of the relative noise: each point against the linear
    interpolation (in log ω) of its neighbours, ``σ̂² = median(r²/(1 + a² + b²))/ln 2``
    (``|n|²`` of complex Gaussian noise is exponential: its median is ``σ² ln 2``).
    Smooth exact data give their curvature term, small on a dense grid."""
    if h.size < 5:
        return 0.0
    x = np.log(w)
    a = (x[2:] - x[1:-1]) / (x[2:] - x[:-2])
    b = 1.0 - a
    pred = a * h[:-2] + b * h[2:]
    r2 = np.abs(h[1:-1] - pred) ** 2 / np.maximum(np.abs(h[1:-1]), np.finfo(float).tiny) ** 2
    return float(np.sqrt(np.median(r2 / (1 + a**2 + b**2)) / np.log(2)))


def _chi(model: ct.LTI, data: FrequencyData, shape: NDArray) -> float:
    """RMS relative error of `model` on the data, divided by the std's shape."""
    h = data.siso
    val = data.evaluate(model)[0, 0]
    rel = np.abs(val - h) / np.maximum(np.abs(h), np.finfo(float).tiny) / shape
    return float(np.sqrt(np.mean(rel**2)))


def _fits(
    reps: list[tuple[str, FrequencyData, int]], given: ct.LTI | None
) -> Iterator[tuple[str, ct.LTI, FrequencyData, int]]:
    """The fits of rule 1, one at a time: of all the points, then the even and the odd
    ones, each in every representation of `reps` (``(label, data, k)``: the data times
    ``Π s/(s + c_i)`` over ``k`` corners); the `given` fit in place of the first fit of
    the plain data. The caller stops when it has two acceptable ones."""
    from ..adaptive import adaptive_fit, exact_fit  # layer 3; imported here: a light module

    n = reps[0][1].nfreq
    for part, idx in (("all", None), ("even", np.arange(0, n, 2)), ("odd", np.arange(1, n, 2))):
        for label, data, k in reps:
            name = f"{part} points{label}"
            if idx is None and k == 0 and given is not None:
                yield "given fit", given, data, k
                continue
            sub = data if idx is None else data.select(idx)
            if sub.nfreq < 8:
                continue
            try:
                # exact data: the cheap exact fit (None for any other data)
                quick = exact_fit(sub) if sub.std is None else None
                yield name, (quick or adaptive_fit(sub)).system, data, k
            except (ValueError, np.linalg.LinAlgError):
                continue


def _scored_fits(
    reps: list[tuple[str, FrequencyData, int]],
    given: ct.LTI | None,
    shape: NDArray,
    accept: float,
    omega_min: float,
    zeros: bool = True,
) -> list[tuple[float, str, ct.LTI, FrequencyData, int]]:
    """Rule 1: the fits of :func:`_fits` scored (``χ`` on all the points), best first, as
    ``(χ, name, model, data, k)``; made until two are acceptable (``χ <= accept``) or the
    first acceptable one leaves nothing to confirm (:func:`_nothing_to_confirm`; its
    zeros only with `zeros`)."""
    scored = []
    for name, model, rep, k in _fits(reps, given):
        try:
            chi = _chi(model, rep, shape)
        except ValueError:
            continue
        if np.isfinite(chi):
            scored.append((chi, name, model, rep, k))
        if sum(s[0] <= accept for s in scored) >= 2 or _nothing_to_confirm(
            scored, accept, omega_min, zeros
        ):
            break
    scored.sort(key=lambda t: t[0])
    return scored


def _candidates(values: NDArray, omega_min: float) -> NDArray[np.complex128]:
    """Poles or zeros in the open right half-plane, clear of the axis."""
    values = np.atleast_1d(np.asarray(values, dtype=complex))
    values = values[np.isfinite(values)]
    thresh = np.maximum(1e-3 * np.abs(values), 0.1 * omega_min)
    return values[values.real > thresh]


def _nothing_to_confirm(
    scored: list[tuple], accept: float, omega_min: float, zeros: bool = True
) -> bool:
    """Whether the first acceptable fit shows no right-half-plane pole or zero: then no
    second fit can change the facts (a candidate of any fit counts only when another
    acceptable fit confirms it), and it is not made (a fit of 1000 points is about 0.4 s,
    a third of a default design)."""
    first = next((s for s in scored if s[0] <= accept), None)
    if first is None:
        return False
    model = first[2]
    return not (
        _candidates(ct.poles(model), omega_min).size
        or (zeros and _candidates(ct.zeros(model), omega_min).size)
    )


def _spread(p: complex, others: list[NDArray]) -> float:
    """Distance from `p` to the nearest candidate of the other fits (inf if none)."""
    return min((float(np.min(np.abs(o - p))) for o in others if o.size), default=np.inf)


def _reflect(p: NDArray) -> NDArray:
    return np.where(p.real > 0, -p.real + 1j * p.imag, p)


def _stable_chi(model: ct.LTI, data: FrequencyData, shape: NDArray, group: NDArray) -> float:
    """Rule 3: the best χ of a fit without the unstable poles `group` of `model`.

    Two fits, the better counts: the poles of `model` with `group` reflected into the
    left half-plane and the residues refitted on every point (weights ``1/(|h| s)``, so
    that the residual is :func:`_chi`'s); and :data:`STABLE_RELOCATIONS` vector-fitting
    relocations from all the poles reflected, every unstable pole flipped back into the
    left half-plane after each (a stable model of the same order)."""
    from ..vectfit import fit_residues, relocate_poles

    scale = float(data.omega[-1])
    x = 1j * data.omega / scale
    h = data.siso
    wt = 1.0 / (np.maximum(np.abs(h), np.finfo(float).tiny) * shape)
    poles = np.atleast_1d(ct.poles(model)).astype(complex)
    hit = np.array([np.min(np.abs(p - group)) <= 1e-9 * max(1.0, abs(p)) for p in poles])
    best = fit_residues(x, h, wt, np.where(hit, _reflect(poles), poles) / scale)
    current = _reflect(poles / scale)
    for _ in range(STABLE_RELOCATIONS + 1):
        fit = fit_residues(x, h, wt, current)
        if fit.chi < best.chi:
            best = fit
        try:
            current = _reflect(relocate_poles(x, h, wt, current))
        except np.linalg.LinAlgError:
            break
        if not np.all(np.isfinite(current)):
            break
    return float(best.chi)


def _reflected(model: ct.LTI, data: FrequencyData, shape: NDArray, drop: NDArray) -> ct.StateSpace:
    """`model` with the poles `drop` reflected into the left half-plane and the residues
    refitted on every point (weights ``1/(|h| s)``)."""
    from ..vectfit import fit_residues

    scale = float(data.omega[-1])
    h = data.siso
    wt = 1.0 / (np.maximum(np.abs(h), np.finfo(float).tiny) * shape)
    poles = np.atleast_1d(ct.poles(model)).astype(complex)
    hit = np.array([np.min(np.abs(p - drop)) <= 1e-9 * max(1.0, abs(p)) for p in poles])
    fit = fit_residues(
        1j * data.omega / scale, h, wt, np.where(hit, _reflect(poles), poles) / scale
    )
    return ct.ss(fit.a * scale, fit.b * scale, fit.c, fit.d)


def _zero_effect(z: complex, omega: NDArray, shape: NDArray) -> float:
    """RMS relative change of the data when the zero `z` is reflected, ``|r − 1|`` with
    ``r = (1 + s/z̄)/(1 − s/z)`` at ``s = jω`` (and its conjugate for a pair)."""
    s = 1j * omega
    r = (1 + s / np.conj(z)) / (1 - s / z)
    if abs(z.imag) > 1e-9 * abs(z):
        r = r * (1 + s / z) / (1 - s / np.conj(z))
    return float(np.sqrt(np.mean((np.abs(r - 1) / shape) ** 2)))


def _pairs(values: NDArray) -> list[NDArray]:
    """Real values and conjugate pairs, each as a group (upper member first)."""
    groups = []
    for v in values:
        if v.imag < -1e-9 * max(1.0, abs(v)):
            continue
        if abs(v.imag) <= 1e-9 * max(1.0, abs(v)):
            groups.append(np.array([complex(v.real)]))
        else:
            groups.append(np.array([v, np.conj(v)]))
    return groups


def _corners(k: int, corner: float) -> NDArray:
    """Distinct corners ``c_i = ω_c 3^{−i}`` (a multiple pole is a hard fit)."""
    return corner * 3.0 ** -np.arange(abs(k))


def _corner_factor(s: NDArray, k: int, corner: float) -> NDArray:
    """``Π s/(s + c_i)`` over ``|k|`` corners, inverted for ``k < 0``."""
    f = np.ones_like(s)
    for c in _corners(k, corner):
        f = f * s / (s + c)
    return f if k > 0 else 1.0 / f


def _with_origin(model: ct.LTI, k: int, corner: float) -> ct.StateSpace:
    """The fit of ``P Π s/(s + c_i)`` back to one of ``P``: the factor cancelled the
    plant's ``k`` integrators and put poles at the corners ``−c_i``, so its poles nearest
    them are removed and ``k`` exact integrators put in (for ``k < 0``, the zeros nearest
    the corners removed and exact zeros at ``s = 0`` put in), the gain kept at
    ``s = j c_0``. Falls back to the product with ``Π (s + c_i)/s`` when the fit has no
    pole (zero) within 10 % of a corner."""
    sys = ct.ss(model)
    if k == 0:
        return sys
    corners = _corners(k, corner)
    num, den = np.poly(-corners), np.r_[1.0, np.zeros(abs(k))]
    product = sys * ct.ss(ct.tf(num, den) if k > 0 else ct.tf(den, num))
    zeros = list(np.atleast_1d(ct.zeros(sys)).astype(complex))
    poles = list(np.atleast_1d(ct.poles(sys)).astype(complex))
    at_corner = poles if k > 0 else zeros
    for c in corners:
        if not at_corner:
            return product
        j = int(np.argmin(np.abs(np.array(at_corner) + c)))
        if abs(at_corner[j] + c) > 0.1 * c:
            return product
        at_corner.pop(j)
    (poles if k > 0 else zeros).extend([0.0] * abs(k))
    zeros = [z for z in zeros if abs(z) < 1e4 * corner]  # beyond: numerically at infinity
    s0 = 1j * corners[0]
    shape = np.prod([s0 - z for z in zeros]) / np.prod([s0 - p for p in poles])
    gain = complex(np.asarray(product(s0))) / shape
    if abs(gain.imag) > 1e-6 * abs(gain):
        return product
    num = float(gain.real) * np.real(np.poly(zeros)) if zeros else np.array([gain.real])
    return ct.ss(*conditioned_realization(ct.tf(num, np.real(np.poly(poles)))))
