"""How much of the refinement a SISO and a MIMO design share (issue 18), under cProfile.

Four designs run under ``cProfile``: the DC motor (order 2) and the quadruple tank (order
4, where the refinement improves on the Loewner start), each with ``method="convex"`` and
``method="nonlinear"``, default options otherwise, each run once before it is profiled
(so that the profile sees the design, not the imports). Every function defined in
``hlddc_opt/refine/`` that a profile saw is collected (file, line, name); comprehensions,
lambdas and module bodies, which Python 3.11 runs as code objects of their own, are not
functions and are left out. The figure is the share of those functions that both a SISO
and a MIMO design ran: ``|SISO ∩ MIMO| / |SISO ∪ MIMO|``.

Usage: ``python benchmarks/refine_sharing.py`` (this tree; with ``PYTHONPATH=DIR``, a
worktree of an earlier commit gives its figure); writes
``benchmarks/results/refine_sharing.json`` and exits 1 if the share is below 35 %.
"""

from __future__ import annotations

import cProfile
import pstats
import sys
import warnings
from pathlib import Path

import hlddc_opt as ho
from hlddc_opt import _json

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "benchmarks" / "results"
REFINE = str(Path(ho.__file__).resolve().parent / "refine")
REQUIRED = 0.35
#: code objects that are not functions (Python 3.11 runs comprehensions as their own)
NOT_FUNCTIONS = ("<listcomp>", "<genexpr>", "<dictcomp>", "<setcomp>", "<lambda>", "<module>")


def _functions(call) -> set[tuple[str, int, str]]:
    prof = cProfile.Profile()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        call()  # imports and first-call caches out of the profile
        prof.runcall(call)
    stats = pstats.Stats(prof)
    return {
        (Path(f).name, line, name)
        for (f, line, name) in stats.stats  # type: ignore[attr-defined]
        if f.startswith(REFINE) and name not in NOT_FUNCTIONS
    }


def main() -> int:
    dc = ho.examples.dc_motor()
    tank = ho.examples.quadruple_tank()
    dc_data, tank_data = dc.measured_data(), tank.measured_data()
    seen: dict[str, set] = {}
    for method in ("convex", "nonlinear"):
        seen[f"siso {method}"] = _functions(
            lambda m=method: ho.design(dc_data, dc.reference, dc.sampling_time, order=2, method=m)
        )
        seen[f"mimo {method}"] = _functions(
            lambda m=method: ho.design(
                tank_data, tank.reference, tank.sampling_time, order=4, method=m
            )
        )
    siso = seen["siso convex"] | seen["siso nonlinear"]
    mimo = seen["mimo convex"] | seen["mimo nonlinear"]
    both, union = siso & mimo, siso | mimo
    share = len(both) / len(union)
    print(f"{'design':<16} {'refine/ functions':>18}")
    for k, v in seen.items():
        print(f"{k:<16} {len(v):18d}")
    print(f"shared by SISO and MIMO: {len(both)} of {len(union)} ({100 * share:.1f} %)")
    ok = share >= REQUIRED
    print(f"[{'ok' if ok else 'FAIL'}] at least {100 * REQUIRED:.0f} % shared")
    RESULTS.mkdir(parents=True, exist_ok=True)
    _json.write(
        RESULTS / "refine_sharing.json",
        {
            "designs": {k: sorted(f"{f}:{line}:{n}" for f, line, n in v) for k, v in seen.items()},
            "shared": sorted(f"{f}:{line}:{n}" for f, line, n in both),
            "shared_count": len(both),
            "union_count": len(union),
            "share": share,
            "tree": str(Path(ho.__file__).resolve().parent),
            "checks": [{"claim": f"share >= {REQUIRED}", "ok": ok}],
            "versions": _json.versions(),
        },
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
