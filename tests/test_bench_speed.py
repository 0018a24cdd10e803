"""benchmarks/speed.py's ISE check: per design, else against the base's own scatter."""

import importlib.util
from pathlib import Path

import pytest

SPEED = Path(__file__).resolve().parents[1] / "benchmarks" / "speed.py"


@pytest.fixture(scope="module")
def speed():
    spec = importlib.util.spec_from_file_location("bench_speed", SPEED)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _row(base, new, tight=None):
    """A row as `measure` writes it, with the tight-gap run when the base moved."""
    keys = [f"draw {i}" for i in range(len(base))]
    rel = max(abs(b - n) / max(abs(b), abs(n)) for b, n in zip(base, new, strict=True))
    row = {"ise_rel": rel}
    if tight is not None:
        moved = max(abs(b - t) / max(abs(b), abs(t)) for b, t in zip(base, tight, strict=True))
        row["tight_gap"] = {
            "against_base": moved,
            "ise": dict(zip(keys, tight, strict=True)),
            "ise_base": dict(zip(keys, base, strict=True)),
            "ise_new": dict(zip(keys, new, strict=True)),
        }
    return row


def test_each_design_within_one_percent_passes(speed):
    ok, _, fig = speed.ise_check(_row([1.0, 2.0], [1.005, 1.99]))
    assert ok
    assert fig["criterion"] == "each"


def test_a_difference_the_base_does_not_show_itself_fails(speed):
    # the base at the tight gap does not move: no noise floor to appeal to
    ok, _, fig = speed.ise_check(_row([1.0, 2.0], [1.04, 2.0], tight=[1.001, 2.0]))
    assert not ok
    assert fig["criterion"] == "each"


def test_scatter_within_the_bases_own_passes_and_a_shift_fails(speed):
    base = [1.0, 1.0, 1.0, 1.0]
    tight = [1.07, 0.98, 1.0, 1.0]  # the base's own largest move: 7 %
    ok, _, fig = speed.ise_check(_row(base, [1.045, 0.965, 1.0, 1.0], tight))
    assert ok
    assert fig["criterion"] == "noise floor"
    assert fig["beyond_rtol"] == 2
    # every draw 3 % worse: within the scatter one by one, but a systematic change
    ok, _, fig = speed.ise_check(_row(base, [1.03, 1.03, 1.03, 1.03], tight))
    assert not ok
    assert fig["mean_signed"] == pytest.approx(0.03)
    # one draw beyond the base's own largest move
    ok, _, _ = speed.ise_check(_row(base, [1.09, 0.95, 1.0, 0.97], tight))
    assert not ok
