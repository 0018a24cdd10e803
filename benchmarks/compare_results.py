"""Compare the numbers of two runs of a benchmark (issue 18: rows identical within 1e-9).

Walks two JSON documents written by the same benchmark (``benchmarks/results/*.json``)
in parallel and reports every number whose relative difference exceeds ``--rtol``,
ignoring wall-clock fields (``*time*``, ``elapsed``, ``seconds``, dates, versions) and
the text of messages. Route labels renamed by issue 18 (``"convex-aa"`` →
``"exact-convex-relative"``, ...) are mapped before the comparison, so that a run of
main's code can be compared with a run of this tree.

Usage: ``python benchmarks/compare_results.py BASE.json NEW.json [--rtol 1e-9]``;
exits 1 when a number differs.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

#: the catalogue labels before issue 18 and after
RENAMED = {
    "tustin (ours)": "tustin",
    "loewner": "note-loewner",
    "convex": "note-convex",
    "nonlinear": "note-nonlinear",
    "loewner-aa": "exact-loewner",
    "convex-aa": "exact-convex-relative",
    "nonlinear-aa": "exact-nonlinear-relative",
    "tracking": "exact-convex-tracking",
    "tracking-nl": "exact-nonlinear-tracking",
    "convex-aa mm": "exact-convex-mm",
    "convex-aa (mm weight)": "exact-convex-mm",
    "convex (mm weight)": "note-convex-mm",
    "nonlinear-aa (mm weight)": "exact-nonlinear-mm",
}
SKIP = ("time", "elapsed", "seconds", "date", "versions", "machine", "wall", "speed")


def _skip(key: str) -> bool:
    k = key.lower()
    return any(s in k for s in SKIP)


def _label(x):
    return RENAMED.get(x, x) if isinstance(x, str) else x


def _norm(x):
    """Labels renamed, in values and in dict keys."""
    if isinstance(x, dict):
        return {_label(k): _norm(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_norm(v) for v in x]
    return _label(x)


def compare(a, b, path: str, rtol: float, out: list) -> None:
    """Append ``(path, a, b)`` for every number that differs beyond `rtol`."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b), key=str):
            if _skip(str(k)):
                continue
            if k not in a or k not in b:
                out.append((f"{path}/{k}", a.get(k, "<missing>"), b.get(k, "<missing>")))
                continue
            compare(a[k], b[k], f"{path}/{k}", rtol, out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append((f"{path}[len]", len(a), len(b)))
            return
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            compare(x, y, f"{path}[{i}]", rtol, out)
    elif isinstance(a, bool) or isinstance(b, bool):
        if a != b:
            out.append((path, a, b))
    elif isinstance(a, int | float) and isinstance(b, int | float):
        if math.isnan(a) and math.isnan(b):
            return
        if abs(a - b) > rtol * max(abs(a), abs(b)) and abs(a - b) > 1e-300:
            out.append((path, a, b))
    elif (a is None or b is None) and a != b:
        out.append((path, a, b))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base")
    ap.add_argument("new")
    ap.add_argument("--rtol", type=float, default=1e-9)
    ap.add_argument("--show", type=int, default=30, help="differences printed")
    args = ap.parse_args(argv)
    with open(args.base, encoding="utf-8") as f:
        a = _norm(json.load(f))
    with open(args.new, encoding="utf-8") as f:
        b = _norm(json.load(f))
    diffs: list = []
    compare(a, b, "", args.rtol, diffs)
    for path, x, y in diffs[: args.show]:
        print(f"{path}: {x!r} -> {y!r}")
    print(f"{len(diffs)} difference(s) beyond rtol {args.rtol:g}")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
