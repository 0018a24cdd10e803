"""Frequency-response data: one layout, validated once at the boundary.

Every frequency response in the toolbox is a :class:`FrequencyData`: a strictly
increasing 1-D array ``omega`` (rad/s) and a complex array ``response`` of shape
``(p, m, N)`` (outputs, inputs, frequencies), the layout of python-control's
``FrequencyResponseData``.  Continuous data (``sampling_time=None``) are values on
``s = jω``; discrete data (``sampling_time=T``) are values on ``z = e^{jωT}``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import defaults
from ._models import ss_matrices
from .realization import state_space_response

__all__ = ["FrequencyData", "as_frequency_data", "check_sampling_time", "target_grid"]


def check_sampling_time(sampling_time: Any, name: str = "sampling_time") -> float:
    """Return `sampling_time` as a positive finite float or raise.

    Parameters
    ----------
    sampling_time : float
        The value to check.
    name : str, optional
        Argument name for the message.

    Returns
    -------
    float

    Raises
    ------
    TypeError
        Not a number.
    ValueError
        Not positive and finite.
    """
    if isinstance(sampling_time, bool) or sampling_time is None:
        raise TypeError(f"`{name}` must be a positive number (seconds), got {sampling_time!r}.")
    try:
        value = float(sampling_time)
    except (TypeError, ValueError):
        raise TypeError(
            f"`{name}` must be a positive number (seconds), got {sampling_time!r}."
        ) from None
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"`{name}` must be a positive finite number (seconds), got {value!r}.")
    return value


def _check_omega(omega: ArrayLike, name: str = "omega") -> NDArray[np.float64]:
    # complex values first: the conversion to float would warn (ComplexWarning)
    if np.iscomplexobj(np.asarray(omega)):
        raise TypeError(f"`{name}` must be real (rad/s), got complex values.")
    try:
        w = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"`{name}` must be a 1-D array of real frequencies (rad/s).") from None
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"`{name}` must be a non-empty 1-D array, got shape {w.shape}.")
    if not np.all(np.isfinite(w)):
        raise ValueError(f"`{name}` must be finite.")
    if np.any(w <= 0):
        raise ValueError(f"`{name}` must be > 0 (rad/s); got min {w.min()!r}.")
    d = np.diff(w)
    if np.any(d == 0):
        i = int(np.flatnonzero(d == 0)[0])
        raise ValueError(f"`{name}` must not contain duplicates; {w[i]!r} appears twice.")
    if np.any(d < 0):
        raise ValueError(f"`{name}` must be strictly increasing.")
    return w


@dataclass(frozen=True, eq=False, init=False)
class FrequencyData:
    """Frequency-response samples of an LTI system.

    Parameters
    ----------
    omega : array_like, shape (N,)
        Frequencies in rad/s, finite, > 0 and strictly increasing.
    response : array_like, shape (N,) or (p, m, N)
        Complex response at ``omega``. A 1-D array is a SISO response and is
        stored as shape ``(1, 1, N)``.
    sampling_time : float, optional
        ``None`` (default) for continuous data, ``H(jω)``; a period ``T > 0`` for
        discrete data, ``H(e^{jωT})``, in which case every frequency must lie
        strictly below the Nyquist frequency ``π/T``.
    std : float or array_like, shape (N,), optional
        Relative standard deviation of the measurement, ``std_i ≈ σ(H_i)/|H_i|``
        (a scalar for all frequencies, or one per frequency), as a frequency-response
        analyser reports it. The fits then weight each point by it and choose their
        order against it; without it the noise level is estimated from the data.
    unstable_poles : int, optional
        Number of poles of the plant in the open right half-plane (continuous data)
        or outside the unit circle (discrete data). The Nyquist criterion needs it:
        ``loop_check``, the refinement's loop condition and its central controller
        count encirclements with it. ``None`` (default): not declared, assumed 0,
        and a warning is issued when a rational fit of the data shows unstable poles.

    Attributes
    ----------
    omega : ndarray, shape (N,)
    response : ndarray, shape (p, m, N)
    sampling_time : float or None
    std : ndarray, shape (N,), or None
    unstable_poles : int or None

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> import hlddc_opt as ho
    >>> w = np.logspace(-1, 3, 100)
    >>> data = ho.FrequencyData.from_model(ct.tf([1], [1, 1]), w)
    >>> data.shape, data.nfreq
    ((1, 1), 100)
    """

    omega: NDArray[np.float64]
    response: NDArray[np.complex128]
    sampling_time: float | None
    std: NDArray[np.float64] | None
    unstable_poles: int | None

    def __init__(
        self,
        omega: ArrayLike,
        response: ArrayLike,
        sampling_time: float | None = None,
        *,
        std: ArrayLike | None = None,
        unstable_poles: int | None = None,
    ) -> None:
        w = _check_omega(omega)
        try:
            h = np.array(response, dtype=complex)
        except (TypeError, ValueError):
            raise TypeError("`response` must be an array of complex numbers.") from None
        if h.ndim == 1:
            h = h.reshape(1, 1, -1)
        if h.ndim != 3 or h.shape[-1] != w.size:
            raise ValueError(
                f"`response` must have shape ({w.size},) or (p, m, {w.size}) to match "
                f"`omega`, got {np.shape(response)}."
            )
        if h.shape[0] == 0 or h.shape[1] == 0:
            raise ValueError(f"`response` must have at least one output and input, got {h.shape}.")
        if not np.all(np.isfinite(h)):
            bad = np.flatnonzero(~np.all(np.isfinite(h), axis=(0, 1)))
            raise ValueError(
                f"`response` must be finite; NaN or inf at omega = {w[bad[0]]!r} "
                f"({bad.size} frequencies)."
            )
        if sampling_time is not None:
            sampling_time = check_sampling_time(sampling_time)
            nyquist = np.pi / sampling_time
            if w[-1] >= nyquist:
                raise ValueError(
                    f"`omega` must lie below the Nyquist frequency π/T = {nyquist:.6g} rad/s "
                    f"for discrete data; got max {w[-1]:.6g} rad/s."
                )
        std = _check_std(std, w.size)
        if unstable_poles is not None:
            if isinstance(unstable_poles, bool) or not isinstance(
                unstable_poles, int | np.integer
            ):
                raise TypeError(
                    "`unstable_poles` must be a non-negative integer or None, "
                    f"got {unstable_poles!r}."
                )
            if unstable_poles < 0:
                raise ValueError(f"`unstable_poles` must be >= 0, got {unstable_poles}.")
            unstable_poles = int(unstable_poles)
        w.setflags(write=False)
        h.setflags(write=False)
        object.__setattr__(self, "omega", w)
        object.__setattr__(self, "response", h)
        object.__setattr__(self, "sampling_time", sampling_time)
        object.__setattr__(self, "std", std)
        object.__setattr__(self, "unstable_poles", unstable_poles)

    # ------------------------------------------------------------------ views
    @property
    def nfreq(self) -> int:
        """Number of frequencies N."""
        return self.omega.size

    @property
    def shape(self) -> tuple[int, int]:
        """``(p, m)``: numbers of outputs and inputs."""
        return self.response.shape[0], self.response.shape[1]

    @property
    def issiso(self) -> bool:
        """True for one input and one output."""
        return self.shape == (1, 1)

    @property
    def isdiscrete(self) -> bool:
        """True for data on the unit circle (``sampling_time`` set)."""
        return self.sampling_time is not None

    @property
    def nyquist(self) -> float | None:
        """Nyquist frequency π/T in rad/s (``None`` for continuous data)."""
        return None if self.sampling_time is None else np.pi / self.sampling_time

    @property
    def points(self) -> NDArray[np.complex128]:
        """Evaluation points: ``jω`` (continuous) or ``e^{jωT}`` (discrete)."""
        if self.sampling_time is None:
            return 1j * self.omega
        return np.exp(1j * self.omega * self.sampling_time)

    @property
    def siso(self) -> NDArray[np.complex128]:
        """The response as a 1-D array, shape (N,); `ValueError` if not SISO."""
        if not self.issiso:
            raise ValueError(f"expected SISO data, got {self.shape[0]}x{self.shape[1]}.")
        return self.response[0, 0]

    def __repr__(self) -> str:
        kind = "continuous" if self.sampling_time is None else f"dt={self.sampling_time:g}"
        extra = ""
        if self.std is not None:
            extra += f", std≈{float(np.sqrt(np.mean(self.std**2))):.2g}"
        if self.unstable_poles is not None:
            extra += f", unstable_poles={self.unstable_poles}"
        return (
            f"FrequencyData({self.shape[0]}x{self.shape[1]}, N={self.nfreq}, "
            f"omega=[{self.omega[0]:.4g}, {self.omega[-1]:.4g}] rad/s, {kind}{extra})"
        )

    def __len__(self) -> int:
        return self.nfreq

    def select(self, mask: ArrayLike) -> FrequencyData:
        """Subset of the frequencies (boolean mask or integer indices)."""
        idx = np.asarray(mask)
        w = self.omega[idx]
        if w.size == 0:
            raise ValueError("`mask` selects no frequency.")
        return FrequencyData(
            w,
            self.response[..., idx],
            self.sampling_time,
            std=None if self.std is None else self.std[idx],
            unstable_poles=self.unstable_poles,
        )

    def thin(self, n: int) -> FrequencyData:
        """At most `n` frequencies, evenly spread over the indices (the first and last kept).

        Parameters
        ----------
        n : int
            Number of frequencies to keep (>= 2).

        Returns
        -------
        FrequencyData
            `self` when it has at most `n` frequencies.

        Examples
        --------
        >>> import numpy as np, hlddc_opt as ho
        >>> d = ho.FrequencyData(np.arange(1.0, 11.0), np.ones(10))
        >>> d.thin(4).omega
        array([ 1.,  4.,  7., 10.])
        """
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
            raise ValueError(f"`n` must be an integer >= 2, got {n!r}.")
        if self.nfreq <= n:
            return self
        return self.select(np.unique(np.linspace(0, self.nfreq - 1, int(n)).astype(int)))

    def log_spread(self, n: int) -> FrequencyData:
        """At most `n` of the frequencies, log-uniformly spread (no interpolation).

        The nearest data frequency to each of `n` log-spaced points between the first
        and the last, without repeats: the note's grid rule applied to measured data.

        Parameters
        ----------
        n : int
            Number of frequencies wanted (>= 2).

        Returns
        -------
        FrequencyData
            `self` when it has at most `n` frequencies.

        Examples
        --------
        >>> import numpy as np, hlddc_opt as ho
        >>> d = ho.FrequencyData(np.linspace(1.0, 1000.0, 1000), np.ones(1000))
        >>> d.log_spread(4).omega
        array([   1.,   10.,  100., 1000.])
        """
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
            raise ValueError(f"`n` must be an integer >= 2, got {n!r}.")
        if self.nfreq <= n:
            return self
        logw = np.log(self.omega)
        wanted = np.linspace(logw[0], logw[-1], int(n))
        pos = np.clip(np.searchsorted(logw, wanted), 1, self.nfreq - 1)
        nearer_left = wanted - logw[pos - 1] <= logw[pos] - wanted
        return self.select(np.unique(np.where(nearer_left, pos - 1, pos)))

    def band(self, low: float = 0.0, high: float = np.inf) -> FrequencyData:
        """Frequencies with ``low <= omega < high``."""
        return self.select((self.omega >= low) & (self.omega < high))

    def with_response(
        self,
        response: ArrayLike,
        *,
        std: ArrayLike | None = None,
        unstable_poles: int | None = None,
    ) -> FrequencyData:
        """Same grid and kind, another response (``std`` and ``unstable_poles`` as given).

        Parameters
        ----------
        response : array_like, shape (N,) or (p, m, N)
            The new response.
        std : float or array_like, optional
            Its relative standard deviation.
        unstable_poles : int, optional
            Its number of unstable poles.

        Returns
        -------
        FrequencyData
        """
        return FrequencyData(
            self.omega, response, self.sampling_time, std=std, unstable_poles=unstable_poles
        )

    def evaluate(self, model: ct.LTI) -> NDArray[np.complex128]:
        """Response of `model` on this grid's points, shape (p, m, N).

        A discrete `model` must have this data's sampling time.
        """
        if not isinstance(model, ct.LTI):
            raise TypeError(f"`model` must be a python-control LTI object, got {type(model)}.")
        if self.sampling_time is None and not ct.isctime(model, strict=False):
            raise ValueError("`model` must be continuous-time to compare with continuous data.")
        if self.sampling_time is not None and (
            ct.isctime(model, strict=True)
            or not np.isclose(float(model.dt), self.sampling_time, rtol=1e-12, atol=0)
        ):
            raise ValueError(
                f"`model` must be discrete with dt = {self.sampling_time} to compare "
                "with these data."
            )
        a, b, c, d = ss_matrices(model)
        return state_space_response(a, b, c, d, self.points)

    def relative_error(self, model: ct.LTI) -> NDArray[np.float64]:
        """``‖H(x_i) − H_i‖ / ‖H_i‖`` per frequency (Frobenius norms), shape (N,)."""
        diff = self.evaluate(model) - self.response
        num = np.sqrt(np.sum(np.abs(diff) ** 2, axis=(0, 1)))
        den = np.sqrt(np.sum(np.abs(self.response) ** 2, axis=(0, 1)))
        return num / np.maximum(den, np.finfo(float).tiny)

    def to_frd(self) -> ct.FrequencyResponseData:
        """The data as a python-control ``FrequencyResponseData``."""
        resp = self.siso if self.issiso else self.response
        if self.sampling_time is None:
            return ct.frd(resp, self.omega)
        return ct.frd(resp, self.omega, dt=self.sampling_time)

    # ------------------------------------------------------------ constructors
    @classmethod
    def from_model(
        cls,
        plant: ct.LTI | Callable[[complex], Any],
        omega: ArrayLike,
    ) -> FrequencyData:
        """Sample a model at `omega`.

        Parameters
        ----------
        plant : control.LTI or callable
            A python-control ``TransferFunction``/``StateSpace`` (continuous or
            discrete; a discrete model gives discrete data with its ``dt``), a
            ``FrequencyResponseData`` (interpolated by python-control), or a
            callable ``s -> H(s)`` evaluated at ``s = jω`` (continuous data).
        omega : array_like, shape (N,)
            Frequencies in rad/s.
        """
        w = _check_omega(omega)
        if isinstance(plant, ct.FrequencyResponseData):
            try:
                resp = np.asarray(plant.eval(w, squeeze=False))
            except ValueError as exc:  # frequencies not in the FRD's list
                raise ValueError(f"`omega` cannot be evaluated on the FRD `plant`: {exc}") from exc
            dt = None if ct.isctime(plant, strict=False) or not plant.dt else float(plant.dt)
            return cls(w, resp.reshape(plant.noutputs, plant.ninputs, -1), dt)
        if isinstance(plant, ct.LTI):
            if plant.dt is True:
                raise ValueError(
                    "`plant` is discrete with an unspecified sampling time (dt=True); "
                    "give it a numeric dt."
                )
            dt = None if ct.isctime(plant, strict=False) or plant.dt in (0, None) else plant.dt
            pts = 1j * w if dt is None else np.exp(1j * w * dt)
            resp = np.asarray(plant(pts, squeeze=False)).reshape(plant.noutputs, plant.ninputs, -1)
            return cls(w, resp, None if dt is None else float(dt))
        if callable(plant):
            vals = [np.atleast_2d(np.asarray(plant(1j * wi), dtype=complex)) for wi in w]
            resp = np.stack(vals, axis=-1)
            return cls(w, resp)
        raise TypeError(
            "`plant` must be a python-control LTI object or a callable s -> H(s), "
            f"got {type(plant).__name__}."
        )


def _check_std(std: ArrayLike | None, n: int) -> NDArray[np.float64] | None:
    if std is None:
        return None
    try:
        s = np.array(std, dtype=float)
    except (TypeError, ValueError):
        raise TypeError("`std` must be a positive number or an array of N of them.") from None
    if s.ndim == 0:
        s = np.full(n, float(s))
    if s.shape != (n,):
        raise ValueError(f"`std` must be a scalar or have shape ({n},), got {s.shape}.")
    if not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError("`std` must be positive and finite (a relative standard deviation).")
    s.setflags(write=False)
    return s


def as_frequency_data(data: Any, name: str = "data", *, continuous: bool | None = None):
    """Convert user data to :class:`FrequencyData` once, at the public boundary.

    Parameters
    ----------
    data : FrequencyData or control.FrequencyResponseData
        The user's data.
    name : str, optional
        Argument name for the messages.
    continuous : bool, optional
        With True (or False), the data must be continuous (or discrete).

    Returns
    -------
    FrequencyData
    """
    if isinstance(data, FrequencyData):
        out = data
    elif isinstance(data, ct.FrequencyResponseData):
        dt = None if ct.isctime(data, strict=False) or not data.dt else float(data.dt)
        resp = np.asarray(data.frdata).reshape(data.noutputs, data.ninputs, -1)
        out = FrequencyData(np.asarray(data.omega, dtype=float), resp, dt)
    else:
        raise TypeError(
            f"`{name}` must be a FrequencyData or a control.FrequencyResponseData, "
            f"got {type(data).__name__}; build one with FrequencyData(omega, response) "
            "or FrequencyData.from_model(plant, omega)."
        )
    if continuous is True and out.isdiscrete:
        raise ValueError(
            f"`{name}` must be continuous-time frequency data (H(jω)); got discrete data "
            f"with sampling_time={out.sampling_time}."
        )
    if continuous is False and not out.isdiscrete:
        raise ValueError(f"`{name}` must be discrete-time frequency data (H(e^{{jωT}})).")
    return out


def target_grid(
    data: FrequencyData, sampling_time: float, n: int | None = None, *, low: float | None = None
) -> NDArray[np.float64]:
    """At most `n` data frequencies in ``[low, 0.95 π/T)``, log-spread: the target grid rule.

    The note's rule (n log-spaced points up to :data:`hlddc_opt.defaults.TARGET_BAND`
    ``× π/T``) applied to measured data: the nearest data frequency to each log-spaced
    point, without repeats and without interpolation (:meth:`FrequencyData.log_spread`).
    :func:`hlddc_opt.design` uses it with ``n =`` :data:`~hlddc_opt.defaults.MAX_GRID`,
    the sweep and the command line with :data:`~hlddc_opt.defaults.SWEEP_GRID`.

    Parameters
    ----------
    data : FrequencyData
        Continuous plant data.
    sampling_time : float
        Sampling period T (s).
    n : int, optional
        Number of frequencies (>= 2); default :data:`hlddc_opt.defaults.SWEEP_GRID`.
    low : float, optional
        Lowest frequency (rad/s); default: the lowest data frequency.

    Returns
    -------
    ndarray
        At most `n` data frequencies, increasing (all of them when there are fewer).

    Raises
    ------
    ValueError
        When no data frequency lies in the band.

    Examples
    --------
    >>> import numpy as np, hlddc_opt as ho
    >>> d = ho.FrequencyData(np.logspace(-2, 2, 41), np.ones(41))
    >>> ho.target_grid(d, 1.0, 3)
    array([0.01      , 0.15848932, 2.51188643])
    """
    t = check_sampling_time(sampling_time)
    top = defaults.TARGET_BAND * np.pi / t
    avail = data.band(0.0 if low is None else float(low), top)
    if avail.nfreq == 0:
        raise ValueError(
            f"`data` has no frequency below {defaults.TARGET_BAND:g} π/T = {top:.6g} rad/s "
            "for the target; pass `grid=`."
        )
    return avail.log_spread(defaults.SWEEP_GRID if n is None else n).omega
