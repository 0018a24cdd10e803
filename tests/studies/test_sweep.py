"""Sampling sweeps run serially, on a process pool and on a Dask cluster; progress; the CLI."""

import concurrent.futures as cf
import dataclasses
import gc
import io
import json
import math
import multiprocessing
import os
import signal
import sys
import time

import dask
import pytest

import hlddc_opt as ho
from hlddc_opt import cli
from hlddc_opt.io import write_frequency_data_csv
from hlddc_opt.studies.parallel import BLAS_ENV, dask_executor, map_tasks, show_progress_bar

PERIODS = [0.5, 1.0]
#: two cheap routes of the catalogue, and one whose design fails (a row with its error)
METHODS = ["tustin", "exact-loewner", ("broken", "loewner", {"reference_sampling": "nope"})]
DC_REF = "second-order wn=1 zeta=1"
DC_PLANT = "[0.01]/[0.005, 0.06, 0.1001]"


def _sweep(dc, periods=PERIODS, methods=METHODS, **kw):
    return ho.sampling_sweep(
        dc.measured_data(300), dc.reference, periods, order=2, methods=methods,
        plant=dc.plant, **kw,
    )  # fmt: skip


def _same(a, b):
    """Equal, NaN equal to NaN (floats compared with ==, no tolerance)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


def _rows(result):
    """The rows as dicts, without the wall time of each design (the one number that differs)."""
    out = []
    for r in result.rows:
        d = dataclasses.asdict(r)
        assert d.pop("design_time") >= 0
        out.append(d)
    return out


#: the progress callback's calls during the serial sweep
CALLS: list[tuple[int, int, str]] = []


@pytest.fixture(scope="module")
def serial(dc):
    CALLS.clear()
    return _sweep(dc, progress=lambda i, n, label: CALLS.append((i, n, label)))


@pytest.fixture(scope="module")
def dask_pool():
    """A real two-worker LocalCluster (dask_executor), dask's own BLAS defaults removed and
    a user's OMP_NUM_THREADS=3 in the environment."""
    with (
        pytest.MonkeyPatch.context() as mp,
        dask.config.set({"distributed.nanny.pre-spawn-environ": {}}),
    ):
        mp.setenv("OMP_NUM_THREADS", "3")
        with dask_executor(2) as ex:
            yield ex


def test_serial_rows_in_order_with_the_failure_as_a_row(serial):
    keys = [(r.sampling_time, r.label) for r in serial.rows]
    assert keys == [(T, m) for T in PERIODS for m in ("tustin", "exact-loewner", "broken")]
    by = {(r.sampling_time, r.label): r for r in serial.rows}
    assert all(
        by[T, m].ok and by[T, m].stable for T in PERIODS for m in ("tustin", "exact-loewner")
    )
    assert not by[0.5, "broken"].ok
    assert "reference_sampling" in by[0.5, "broken"].error


@pytest.mark.slow  # worker processes start and import the toolbox
def test_process_pool_gives_the_serial_rows(dc, serial):
    # spawn: the pool must not fork a process that runs the Dask client's threads
    ctx = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(2, mp_context=ctx) as pool:
        par = _sweep(dc, executor=pool)
    assert _same(_rows(par), _rows(serial))
    assert par.periods == serial.periods
    assert par.labels == serial.labels
    assert par.options == serial.options


@pytest.mark.slow  # worker processes start and import the toolbox
def test_dask_cluster_gives_the_serial_rows(dc, serial, dask_pool):
    par = _sweep(dc, executor=dask_pool)
    assert _same(_rows(par), _rows(serial))


@pytest.mark.slow
def test_dask_workers_run_one_blas_thread(dask_pool):
    # dask's default pre-spawn-environ is emptied by the fixture: these are ours, set
    # before the workers start (OpenBLAS reads them when it loads), the user's 3 overridden
    got = map_tasks(os.environ.get, list(BLAS_ENV) * 2, executor=dask_pool)
    assert got == ["1"] * (2 * len(BLAS_ENV))


@pytest.mark.slow
def test_dask_workers_leave_interrupts_to_the_client(dask_pool):
    # ^C in a terminal reaches the workers too: they ignore it, this process closes them
    got = map_tasks(signal.getsignal, [signal.SIGINT] * 4, executor=dask_pool)
    assert got == [signal.SIG_IGN] * 4


def test_same_on_rows_is_strict():
    # the comparison above would notice a last-bit difference and a lost NaN
    assert not _same([{"x": 0.1 + 0.2}], [{"x": 0.3}])
    assert not _same({"x": math.nan}, {"x": 0.0})
    assert _same({"x": [math.nan, 1.0]}, {"x": [math.nan, 1.0]})


# ---------------------------------------------------------------- map_tasks
def _slow_identity(x):
    time.sleep(0.02 * (3 - x))  # the first task finishes last
    return x


def _fail_on_two(x):
    if x == 2:
        raise ArithmeticError("task 2 failed")
    return x


def test_map_tasks_keeps_the_task_order_and_reports_completions():
    seen = []
    with cf.ThreadPoolExecutor(3) as ex:
        out = map_tasks(_slow_identity, [0, 1, 2], executor=ex, progress=lambda *a: seen.append(a),
                        labels=["a", "b", "c"])  # fmt: skip
    assert out == [0, 1, 2]
    assert [i for i, _, _ in seen] == [1, 2, 3]
    assert {n for _, n, _ in seen} == {3}
    assert sorted(lab for _, _, lab in seen) == ["a", "b", "c"]
    assert seen[0][2] == "c"  # completion order, not submission order


def test_map_tasks_raises_the_task_error():
    with cf.ThreadPoolExecutor(2) as ex, pytest.raises(ArithmeticError, match="task 2 failed"):
        map_tasks(_fail_on_two, [0, 1, 2, 3], executor=ex)
    with pytest.raises(ArithmeticError, match="task 2 failed"):
        map_tasks(_fail_on_two, [0, 1, 2, 3])


def test_map_tasks_bad_arguments():
    with pytest.raises(TypeError, match="`executor`"):
        map_tasks(abs, [1], executor=object())
    with pytest.raises(TypeError, match="`progress`"):
        map_tasks(abs, [1], progress="yes")
    with pytest.raises(ValueError, match="`labels`"):
        map_tasks(abs, [1, 2], labels=["one"])


def test_dask_executor_bad_arguments():
    with pytest.raises(ValueError, match="one of `workers`"), dask_executor():
        pass
    with pytest.raises(ValueError, match="one of `workers`"), dask_executor(2, scheduler="x:1"):
        pass
    with pytest.raises(ValueError, match="`workers` must be an integer >= 1"), dask_executor(0):
        pass
    with pytest.raises(TypeError, match="`workers` must be an integer"), dask_executor("2"):
        pass


@pytest.mark.slow
def test_dask_executor_unreachable_scheduler():
    with (
        pytest.raises(OSError, match=r"127\.0\.0\.1:9"),
        dask_executor(scheduler="tcp://127.0.0.1:9", timeout=0.5),
    ):
        pass


# ----------------------------------------------------------------- progress
class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_bar_only_on_a_terminal():
    assert show_progress_bar(_Terminal()) is True
    assert show_progress_bar(io.StringIO()) is False
    assert show_progress_bar(object()) is False


def test_progress_callable_gets_each_design_in_order(serial):
    names = [f"T={T:g} {m}" for T in PERIODS for m in ("tustin", "exact-loewner", "broken")]
    assert [(i + 1, 6, label) for i, label in enumerate(names)] == CALLS


def test_progress_true_prints_nothing_when_stderr_is_not_a_terminal(dc, capsys):
    _sweep(dc, [1.0], ["tustin"], progress=True)
    cap = capsys.readouterr()
    assert cap.err == ""
    assert cap.out == ""


def test_progress_true_draws_a_bar_on_a_terminal(dc, monkeypatch):
    monkeypatch.setattr(sys, "stderr", _Terminal())
    _sweep(dc, [0.5, 1.0], ["tustin"], progress=True)
    text = sys.stderr.getvalue()
    assert "2/2" in text
    assert "100%" in text
    assert "T=1 tustin" in text


def test_progress_false_prints_nothing_on_a_terminal(monkeypatch):
    monkeypatch.setattr(sys, "stderr", _Terminal())
    assert map_tasks(abs, [-1, -2], progress=False) == [1, 2]
    assert sys.stderr.getvalue() == ""
    map_tasks(abs, [-1, -2], progress=True)
    assert "2/2" in sys.stderr.getvalue()


# ---------------------------------------------------------------------- CLI
@pytest.fixture(scope="module")
def dc_csv(tmp_path_factory, dc):
    path = tmp_path_factory.mktemp("sweep") / "dc.csv"
    write_frequency_data_csv(path, dc.measured_data(300))
    return path


def _cli_sweep(dc_csv, out, *extra):
    return ["sweep", "--data", str(dc_csv), "--reference", DC_REF, "--plant-model", DC_PLANT,
            "--order", "2", "--periods", "0.5,1.0", "--methods", "tustin",
            "--out", str(out), *extra]  # fmt: skip


def _table_without_times(text):
    # the table, without the last column (the wall time of each design) nor the files' line
    table = text.split("\nsweep written to ")[0]
    return [line.rsplit(maxsplit=1)[0] for line in table.splitlines() if line.strip()]


def _json_rows(path):
    doc = json.loads((path / "sweep.json").read_text(encoding="utf-8"))
    for r in doc["rows"]:
        r.pop("design_time")
    return doc


@pytest.mark.slow  # worker processes start and import the toolbox
def test_cli_workers_gives_the_serial_table_and_json(dc_csv, tmp_path, capsys, monkeypatch):
    assert cli.main(_cli_sweep(dc_csv, tmp_path / "serial")) == 0
    serial = capsys.readouterr()
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    assert cli.main(_cli_sweep(dc_csv, tmp_path / "dask", "--workers", "2")) == 0
    dask_run = capsys.readouterr()
    # the environment of this process is as it was (dask's nanny writes into it)
    assert os.environ["OMP_NUM_THREADS"] == "3"
    assert "MALLOC_TRIM_THRESHOLD_" not in os.environ
    assert dask_run.err == ""  # no progress bar off a terminal, no warning, no log
    table = _table_without_times(serial.out)
    assert len(table) == 5  # header, rule, 2 rows, legend
    assert _table_without_times(dask_run.out) == table
    one, two = _json_rows(tmp_path / "serial"), _json_rows(tmp_path / "dask")
    assert one.keys() == two.keys()
    assert len(one["rows"]) == 2
    assert one["rows"] == two["rows"]
    assert one["inputs"]["data_file"] == two["inputs"]["data_file"]


def test_cli_bad_scheduler_is_one_line_and_exit_code_2(dc_csv, tmp_path, capsys):
    rc = cli.main(_cli_sweep(dc_csv, tmp_path, "--scheduler", "not-an-address"))
    gc.collect()  # a Client that failed to connect must not complain when collected
    cap = capsys.readouterr()
    assert rc == 2
    lines = cap.err.splitlines()
    assert len(lines) == 1, cap.err
    assert lines[0].startswith("hlddc: error: cannot reach the Dask scheduler at 'not-an-address'")
    assert cap.out == ""


def test_cli_workers_and_scheduler_exclude_each_other(dc_csv, tmp_path, capsys):
    rc = cli.main(_cli_sweep(dc_csv, tmp_path, "--workers", "2", "--scheduler", "tcp://x:1"))
    assert rc == 2
    assert "not allowed with argument" in capsys.readouterr().err
    assert cli.main(_cli_sweep(dc_csv, tmp_path, "--workers", "0")) == 2


def test_methods_take_the_catalogue_designs_and_refuse_printed_controllers():
    from hlddc_opt.studies.sweep import _as_methods

    (mm,) = _as_methods(["exact-convex-mm"])
    assert mm.method == "convex"
    assert mm.options["weight"] == "model_matching"
    with pytest.raises(ValueError, match="unknown label 'tustin \\(note\\)'"):
        _as_methods(["tustin (note)"])


@pytest.mark.slow
def test_the_designs_of_a_period_share_their_pieces_with_the_same_rows(dc, monkeypatch):
    """With the memo (the default) the designs of a period take the denoising decision,
    the targets, the loop plant and the Loewner route from it; without, each derives
    them: the rows are the same to the last bit."""
    from hlddc_opt import _memo
    from hlddc_opt.studies import sweep

    memos = []

    class Spy(_memo.Memo):
        def __init__(self):
            super().__init__()
            memos.append(self)

    monkeypatch.setattr(sweep, "Memo", Spy)
    methods = ["tustin", "note-loewner", "exact-loewner", "exact-convex-relative", "default"]
    shared = _sweep(dc, methods=methods)
    (memo,) = memos
    # per period at least: 4 denoising decisions, 3 targets, 2 loop plants, 1 route
    assert memo.hits >= 10 * len(PERIODS)
    monkeypatch.setattr(sweep, "SHARE", False)
    alone = _sweep(dc, methods=methods)
    assert len(memos) == 1
    assert _same(_rows(shared), _rows(alone))
