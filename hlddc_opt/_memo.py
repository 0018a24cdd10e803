"""Pieces shared by designs of the same data: results of pure steps, kept by their inputs.

A sampling-period sweep designs the same plant data with a dozen routes at each period,
and every design derives the same pieces again: the denoising decision (the same data),
the targets, the loop plant and the tracking objective (the same data at the same T).
Within ``with sharing():`` the steps that are pure functions of their inputs
(:func:`hlddc_opt.denoise.denoise`, :func:`hlddc_opt.ideal_discrete` as a design calls
it, :func:`hlddc_opt.loop_plant`, :meth:`hlddc_opt.tracking.TrackingObjective.from_data`,
the Loewner route) are computed once per distinct input and the result is handed out
again: the same object, so every number downstream is the same, to the last bit, as
without the memo. Outside such a block (the default) nothing is kept.

Inputs are keyed by content, not identity: a 128-bit BLAKE2 digest of the arrays, the
scalars and the models (``FrequencyData``, python-control transfer functions and state
spaces, ndarrays, numbers, strings, None, and tuples, lists and dicts of them). A
memo pickles with the pieces that pickle (python-control 0.10's ``StateSpace`` does not:
the denoising decision, whose fit is one, and the Loewner routes stay behind): a sweep
on an executor sends the pieces of a period to the workers with the period's tasks
(:mod:`hlddc_opt.studies.sweep`).
"""

from __future__ import annotations

import contextvars
import hashlib
import pickle
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

import numpy as np

__all__ = ["Kept", "Memo", "fingerprint", "scope", "shared_call", "sharing"]

R = TypeVar("R")


class Memo:
    """Results of pure functions, by the digest of the function and its arguments.

    Examples
    --------
    >>> from hlddc_opt._memo import Memo, shared_call, sharing
    >>> calls = []
    >>> def square(x):
    ...     calls.append(x)
    ...     return x * x
    >>> with sharing(Memo()) as memo:
    ...     shared_call(square, 3), shared_call(square, 3), shared_call(square, 4)
    (9, 9, 16)
    >>> calls, len(memo)
    ([3, 4], 2)
    """

    def __init__(self) -> None:
        self._store: dict[bytes, Any] = {}
        self.hits = 0

    def __len__(self) -> int:
        return len(self._store)

    def __getstate__(self) -> dict:
        # the entries that pickle, each pickled on its own (python-control 0.10's
        # StateSpace does not pickle: a piece holding one stays behind)
        kept = {}
        for key, value in self._store.items():
            try:
                kept[key] = pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
            except (pickle.PicklingError, AttributeError, TypeError):
                continue
        return {"entries": kept, "hits": self.hits}

    def __setstate__(self, state: dict) -> None:
        self._store = {key: pickle.loads(raw) for key, raw in state["entries"].items()}
        self.hits = state["hits"]

    def call(self, fn: Callable[..., R], *args: Any, **kwargs: Any) -> R:
        """``fn(*args, **kwargs)``, computed the first time these inputs come.

        Arguments that cannot be keyed (an object of another type) bypass the memo.
        """
        try:
            key = fingerprint((f"{fn.__module__}.{fn.__qualname__}", args, sorted(kwargs.items())))
        except TypeError:
            return fn(*args, **kwargs)
        if key in self._store:
            self.hits += 1
            return self._store[key]
        value = fn(*args, **kwargs)
        self._store[key] = value
        return value


class Kept:
    """The values of the latest `size` keys, the least recently used dropped first;
    safe to share between threads. Unlike :class:`Memo`, always on: for objects that are
    costly to make and that the caller checks before use (a solver built for a
    program's structure, a contour and the plant it belongs to).

    Parameters
    ----------
    size : int
        How many values are kept (0: none).

    Examples
    --------
    >>> from hlddc_opt._memo import Kept
    >>> kept = Kept(2)
    >>> kept.put("a", 1); kept.put("b", 2); kept.get("a"); kept.put("c", 3)
    1
    >>> kept.get("b"), kept.get("a"), len(kept)
    (None, 1, 2)
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self._values: OrderedDict[Any, Any] = OrderedDict()
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._values)

    def get(self, key: Any) -> Any:
        """The value of `key` (now the most recently used), or None."""
        with self._lock:
            value = self._values.get(key)
            if value is not None:
                self._values.move_to_end(key)
            return value

    def put(self, key: Any, value: Any) -> None:
        """Keep `value` for `key`, dropping the least recently used beyond :attr:`size`."""
        with self._lock:
            self._values[key] = value
            self._values.move_to_end(key)
            while len(self._values) > self.size:
                self._values.popitem(last=False)

    def clear(self) -> None:
        with self._lock:
            self._values.clear()


_ACTIVE: contextvars.ContextVar[Memo | None] = contextvars.ContextVar("hlddc_memo", default=None)


@contextmanager
def sharing(memo: Memo | None = None, *, enabled: bool = True) -> Iterator[Memo | None]:
    """Share the pieces of the designs made inside the block (module docs).

    Parameters
    ----------
    memo : Memo, optional
        The store to use (e.g. one kept from an earlier block); default: a new one.
    enabled : bool, optional
        False: no memo inside the block (every piece computed afresh).

    Yields
    ------
    Memo or None
        The store in use (None when not `enabled`).
    """
    active = (memo if memo is not None else Memo()) if enabled else None
    token = _ACTIVE.set(active)
    try:
        yield active
    finally:
        _ACTIVE.reset(token)


@contextmanager
def scope() -> Iterator[Memo]:
    """A memo for the block unless one is active (then that one): the pieces one design
    derives twice (the plant facts of the denoising decision and of the final check,
    the loop plant of the refinement and of the check) are computed once.

    Yields
    ------
    Memo
        The store in use.
    """
    active = _ACTIVE.get()
    if active is not None:
        yield active
        return
    with sharing() as memo:
        yield memo


def shared_call(fn: Callable[..., R], *args: Any, **kwargs: Any) -> R:
    """``fn(*args, **kwargs)`` through the active memo (:func:`sharing`), if any.

    Parameters
    ----------
    fn : callable
        A pure function of its arguments (same inputs, same result, no side effect that
        matters).
    *args, **kwargs
        Its arguments. Pass them the same way at every call site that should share a
        result (a keyword and a positional argument are different keys).

    Returns
    -------
    object
        Its result (the very object computed the first time, inside a memo).
    """
    memo = _ACTIVE.get()
    if memo is None:
        return fn(*args, **kwargs)
    return memo.call(fn, *args, **kwargs)


def fingerprint(value: Any) -> bytes:
    """The 128-bit BLAKE2 digest of a (nested) value by content.

    Parameters
    ----------
    value : object
        ``FrequencyData``, a python-control ``TransferFunction`` or ``StateSpace``, an
        ndarray, a number, a string, None, or a tuple, list or dict of them.

    Returns
    -------
    bytes

    Raises
    ------
    TypeError
        For a value of another type.

    Examples
    --------
    >>> import numpy as np
    >>> from hlddc_opt._memo import fingerprint
    >>> fingerprint((np.arange(3.0), "a")) == fingerprint((np.array([0.0, 1, 2]), "a"))
    True
    >>> fingerprint(0.0) == fingerprint(-0.0)
    False
    """
    h = hashlib.blake2b(digest_size=16)
    _feed(h, value)
    return h.digest()


def _feed(h: Any, x: Any) -> None:
    if x is None or isinstance(x, bool | str):
        h.update(f"{type(x).__name__}:{x!r};".encode())
    elif isinstance(x, np.generic):
        _feed(h, x.item())
    elif isinstance(x, int | float | complex):
        h.update(f"{type(x).__name__}:{x!r};".encode())
    elif isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        if a.dtype == object:
            raise TypeError("object arrays are not keyed")
        h.update(f"nd:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes())
    elif isinstance(x, tuple | list):
        h.update(f"{type(x).__name__}[{len(x)};".encode())
        for item in x:
            _feed(h, item)
        h.update(b"]")
    elif isinstance(x, dict):
        _feed(h, sorted(x.items()))
    else:
        _feed_object(h, x)


def _feed_object(h: Any, x: Any) -> None:
    from .data import FrequencyData  # layer 1, like this module; imported when used

    if isinstance(x, FrequencyData):
        h.update(b"FrequencyData")
        _feed(h, (x.omega, x.response, x.sampling_time, x.std, x.unstable_poles))
        return
    import control as ct  # already loaded by every caller that keys a model

    if isinstance(x, ct.TransferFunction):
        h.update(b"TransferFunction")
        _feed(h, ([list(r) for r in x.num], [list(r) for r in x.den], x.dt))
    elif isinstance(x, ct.StateSpace):
        h.update(b"StateSpace")
        _feed(h, (x.A, x.B, x.C, x.D, x.dt))
    else:
        raise TypeError(f"cannot key a {type(x).__name__}")
