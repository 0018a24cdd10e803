"""Import time of ``import hlddc_opt`` (issue 8): this tree against an earlier commit.

Each tree is imported in a fresh interpreter with ``python -X importtime -c "import
hlddc_opt"`` and that tree first on ``PYTHONPATH``; the figure is the cumulative time of
the ``hlddc_opt`` line, the best of ``--repeat`` runs. Also recorded: which of the heavy
dependencies (cvxpy, CasADi, matplotlib, python-control, scipy) the import loaded. The
earlier commit is checked out in a temporary ``git worktree``, removed afterwards.

Usage: ``python benchmarks/import_time.py [--base REV] [--repeat N]`` (default: the
commit before the structure work, ``c088622``); writes
``benchmarks/results/import_time.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from datetime import UTC, datetime
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "benchmarks" / "results"
HEAVY = ("cvxpy", "casadi", "matplotlib", "control", "scipy")
_PROBE = f"import sys, hlddc_opt; print(','.join(m for m in {HEAVY!r} if m in sys.modules))"


def _env(tree: Path) -> dict:
    return {**os.environ, "PYTHONPATH": str(tree)}


def import_time(tree: Path, repeat: int) -> dict:
    """Best cumulative import time (s) of ``hlddc_opt`` from `tree`, and what it loads."""
    times = []
    for _ in range(repeat):
        out = subprocess.run(
            [sys.executable, "-X", "importtime", "-c", "import hlddc_opt"],
            capture_output=True, text=True, env=_env(tree), cwd=tempfile.gettempdir(),
            check=True,
        )  # fmt: skip
        line = [x for x in out.stderr.splitlines() if x.rstrip().endswith("| hlddc_opt")][-1]
        times.append(int(line.split("|")[1]) * 1e-6)
    loaded = subprocess.run(
        [sys.executable, "-c", _PROBE],
        capture_output=True, text=True, env=_env(tree), cwd=tempfile.gettempdir(), check=True,
    ).stdout.strip()  # fmt: skip
    return {"best_s": min(times), "runs_s": times, "loads": [m for m in loaded.split(",") if m]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="c088622", help="the earlier commit (default c088622)")
    ap.add_argument("--repeat", type=int, default=5, help="runs per tree (best is kept)")
    args = ap.parse_args(argv)
    base = subprocess.run(
        ["git", "rev-parse", args.base], capture_output=True, text=True, cwd=REPO, check=True
    ).stdout.strip()
    with tempfile.TemporaryDirectory(prefix="import_base_") as tmp:
        wt = Path(tmp) / "tree"
        subprocess.run(["git", "worktree", "add", "--detach", str(wt), base], cwd=REPO,
                       check=True, capture_output=True)  # fmt: skip
        try:
            rows = {
                "base": import_time(wt, args.repeat),
                "current": import_time(REPO, args.repeat),
            }
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(wt)], cwd=REPO,
                           check=False, capture_output=True)  # fmt: skip
    print(f"{'tree':<10} {'import s':>9}  loads")
    for name, r in rows.items():
        print(f"{name:<10} {r['best_s']:9.4f}  {', '.join(r['loads']) or '-'}")
    ratio = rows["base"]["best_s"] / rows["current"]["best_s"]
    checks = [
        ("import hlddc_opt loads none of cvxpy, CasADi, matplotlib", not (
            {"cvxpy", "casadi", "matplotlib"} & set(rows["current"]["loads"])
        ), ", ".join(rows["current"]["loads"]) or "none"),
        ("import faster than at the base commit", ratio > 1, f"{ratio:.0f}x faster"),
    ]  # fmt: skip
    print("\n== checks ==")
    for claim, ok, value in checks:
        print(f"[{'ok' if ok else 'FAIL'}] {claim}: {value}")
    RESULTS.mkdir(exist_ok=True)
    doc = {
        "benchmark": "import_time",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": sys.version.split()[0],
        "base_commit": base,
        "repeat": args.repeat,
        "trees": rows,
        "checks": [{"claim": c, "ok": ok, "value": v} for c, ok, v in checks],
    }
    (RESULTS / "import_time.json").write_text(json.dumps(doc, indent=2) + "\n")
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
