"""Map a function over tasks, here or through any ``concurrent.futures.Executor``.

:func:`map_tasks` runs ``fn(task)`` for every task, serially in this process or
on an executor (``concurrent.futures.ProcessPoolExecutor``, or a Dask cluster
through ``dask.distributed.Client(...).get_executor()``), and returns the results
in task order whatever the order they finish in, with an optional progress bar
(tqdm) or callback. :func:`dask_executor` starts a local Dask cluster, or joins a
running one, and closes it afterwards.

A task and its result travel by pickle to and from the workers: `fn` must be a
module-level function and the tasks plain data (numbers, arrays, dataclasses,
python-control models).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import numbers
import os
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from tqdm import tqdm

__all__ = ["BLAS_ENV", "dask_executor", "map_tasks", "show_progress_bar"]

T = TypeVar("T")
R = TypeVar("R")

#: Environment of the workers of :func:`dask_executor`: one BLAS/OpenMP thread per
#: worker process. The workers run side by side, one task each; BLAS threads on top
#: would compete with the other workers for the same cores.
BLAS_ENV = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}


def show_progress_bar(stream: Any = None) -> bool:
    """Whether ``progress=True`` draws a bar: only when `stream` is a terminal.

    Parameters
    ----------
    stream : file-like, optional
        Where the bar would go; default ``sys.stderr``.

    Returns
    -------
    bool
        ``stream.isatty()`` (False for a stream without it).

    Examples
    --------
    >>> import io
    >>> show_progress_bar(io.StringIO())
    False
    """
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    return bool(isatty()) if callable(isatty) else False


def _reporter(
    progress: bool | Callable[[int, int, str], None], n: int
) -> tuple[Callable[[int, int, str], None] | None, tqdm | None]:
    """The callback to call after each task, and the bar to close (or None)."""
    if progress is False or progress is None:
        return None, None
    if progress is True:
        if not show_progress_bar(sys.stderr):
            return None, None
        bar = tqdm(total=n, file=sys.stderr, unit="task", dynamic_ncols=True)

        def update(i: int, n: int, label: str) -> None:
            bar.set_postfix_str(label, refresh=False)
            bar.update(i - bar.n)

        return update, bar
    if callable(progress):
        return progress, None
    raise TypeError(
        f"`progress` must be True, False or a callable f(i, n, label), got {progress!r}."
    )


def map_tasks(
    fn: Callable[[T], R],
    tasks: Sequence[T],
    *,
    executor: cf.Executor | None = None,
    progress: bool | Callable[[int, int, str], None] = False,
    labels: Sequence[str] | None = None,
) -> list[R]:
    """``[fn(t) for t in tasks]``, here or on `executor`, results in task order.

    Parameters
    ----------
    fn : callable
        Function of one task. With an executor it must pickle (a module-level
        function), and so must the tasks and the results.
    tasks : sequence
        The tasks, each passed as the one argument of `fn`.
    executor : concurrent.futures.Executor, optional
        Where to run the tasks (anything with ``submit`` returning a
        ``concurrent.futures.Future``); default: serially in this process.
    progress : bool or callable, optional
        ``True``: a tqdm bar on stderr, drawn only when stderr is a terminal
        (:func:`show_progress_bar`); ``False``: nothing; a callable
        ``f(i, n, label)`` is called each time a task finishes, with ``i`` the
        number of tasks finished so far (1 to ``n``) and the finished task's label.
    labels : sequence of str, optional
        One label per task for the progress (default: the task's index).

    Returns
    -------
    list
        ``fn(tasks[k])`` at index ``k``.

    Raises
    ------
    TypeError
        When `executor` has no ``submit`` method or `progress` is neither a
        bool nor a callable.
    ValueError
        When `labels` and `tasks` differ in length.
    Exception
        The first exception a task raised (with an executor, the tasks not yet
        started are cancelled).

    Examples
    --------
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> with ThreadPoolExecutor(2) as ex:
    ...     map_tasks(abs, [-3, 1, -2], executor=ex)
    [3, 1, 2]
    """
    tasks = list(tasks)
    n = len(tasks)
    names = [str(k) for k in range(n)] if labels is None else [str(x) for x in labels]
    if len(names) != n:
        raise ValueError(f"`labels` has {len(names)} entries for {n} tasks.")
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise TypeError(
            "`executor` must be a concurrent.futures.Executor (with a `submit` method), "
            f"got {type(executor).__name__}."
        )
    report, bar = _reporter(progress, n)
    with bar if bar is not None else contextlib.nullcontext():
        if executor is None:
            out = []
            for k, task in enumerate(tasks):
                out.append(fn(task))
                if report:
                    report(k + 1, n, names[k])
            return out
        return _on_executor(fn, tasks, executor, report, names)


def _on_executor(
    fn: Callable[[T], R],
    tasks: list[T],
    executor: cf.Executor,
    report: Callable[[int, int, str], None] | None,
    names: list[str],
) -> list[R]:
    futures = [executor.submit(fn, t) for t in tasks]
    where = {f: k for k, f in enumerate(futures)}
    out: list[Any] = [None] * len(tasks)
    try:
        for i, f in enumerate(cf.as_completed(futures), 1):
            k = where[f]
            out[k] = f.result()
            if report:
                report(i, len(tasks), names[k])
    finally:
        for f in futures:  # after an error (or ^C): drop the tasks not started yet
            f.cancel()
    return out


@contextlib.contextmanager
def dask_executor(
    workers: int | None = None, *, scheduler: str | None = None, timeout: float = 10.0
) -> Iterator[cf.Executor]:
    """A Dask cluster as an executor: a new local one, or a running one joined.

    The cluster (or the connection) is closed when the ``with`` block ends,
    also on an error or ^C. The workers of a local cluster ignore ^C (this
    process handles it) and log errors only.

    Parameters
    ----------
    workers : int, optional
        Start a local cluster of `workers` processes with one thread each
        (``LocalCluster(n_workers=workers, threads_per_worker=1,
        processes=True)``), their BLAS limited to one thread (:data:`BLAS_ENV`).
    scheduler : str, optional
        Address of a running scheduler to join instead (``Client(scheduler)``),
        e.g. ``"tcp://10.0.0.5:8786"``; its workers keep their own environment.
    timeout : float, optional
        Seconds to wait for the scheduler.

    Yields
    ------
    concurrent.futures.Executor
        ``client.get_executor()``, for :func:`map_tasks`.

    Raises
    ------
    TypeError
        When `workers` is not an integer.
    ValueError
        When neither or both of `workers` and `scheduler` are given, or
        `workers` < 1, or `scheduler` is not an address.
    OSError
        When the scheduler cannot be reached within `timeout`.

    Examples
    --------
    >>> with dask_executor(1) as ex:  # doctest: +SKIP
    ...     map_tasks(abs, [-1, 2], executor=ex)
    [1, 2]
    """
    if (workers is None) == (scheduler is None):
        raise ValueError("give one of `workers` (a local cluster) or `scheduler` (an address).")
    if workers is not None:
        if not isinstance(workers, numbers.Integral) or isinstance(workers, bool):
            raise TypeError(f"`workers` must be an integer, got {type(workers).__name__}.")
        if workers < 1:
            raise ValueError(f"`workers` must be an integer >= 1, got {workers!r}.")
    # dask.distributed loads in ~0.5 s and starts threads: only when a cluster is asked for
    from distributed import Client, LocalCluster

    with contextlib.ExitStack() as stack:
        if scheduler is not None:
            client = stack.enter_context(Client(scheduler, timeout=timeout))
        else:
            stack.enter_context(_spawn_environment(BLAS_ENV))
            cluster = stack.enter_context(
                LocalCluster(
                    n_workers=int(workers),
                    threads_per_worker=1,
                    processes=True,
                    # a free port: the scheduler's HTTP server always starts, and
                    # 8787 may be another cluster's ("Port 8787 is already in use")
                    dashboard_address=":0",
                    # the workers' warnings include one per task cancelled after an
                    # error or ^C (the error itself reaches the caller): errors only
                    silence_logs=logging.ERROR,
                )
            )
            client = stack.enter_context(Client(cluster, timeout=timeout))
            # the workers share this terminal's process group: ^C would print a
            # traceback from each of them, while this process closes the cluster anyway
            client.run(_ignore_interrupts)
        yield client.get_executor()


def _ignore_interrupts() -> None:
    """Run on each worker of a local cluster: SIGINT (^C) is for the process that owns it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def _spawn_environment(env: dict[str, str]) -> Iterator[None]:
    """`env` in ``os.environ`` while the cluster lives, as it was afterwards.

    BLAS reads its thread count when it loads, so the variables must be there
    before a worker process starts: it inherits this process's environment.
    Dask's own ``pre-spawn-environ`` gives way to a variable the user has set,
    and ``LocalCluster(env=...)`` is applied in the worker, later. The nanny
    writes its ``pre-spawn-environ`` into ``os.environ`` as well: those
    variables are restored too.
    """
    import dask  # loaded with distributed (the caller's import)

    nanny = dask.config.get("distributed.nanny.pre-spawn-environ", default=None) or {}
    saved = {k: os.environ.get(k) for k in {*nanny, *env, "PYTHONHASHSEED"}}
    os.environ.update(env)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
