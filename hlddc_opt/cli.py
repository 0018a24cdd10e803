"""Command line: ``hlddc demo``."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from . import examples
from .design import design, tustin_baseline
from .sampled import evaluate

EXAMPLES = {"dc-motor": examples.dc_motor, "flexible-transmission": examples.flexible_transmission}


def _fmt_poly(c) -> str:
    return "[" + ", ".join(f"{x:.5g}" for x in np.atleast_1d(c)) + "]"


def demo_rows(name: str) -> list[dict]:
    """Designs of the demo for one example: name, controller and metrics."""
    ex = EXAMPLES[name]()
    T = ex.sampling_time
    order = 2 if name == "dc-motor" else 8
    rows = []
    cands = [
        ("tustin (note)", ex.tustin_note),
        ("tustin (ours)", tustin_baseline(ex.data_lddc, ex.reference, T, order)),
        ("hlddc (note)", ex.hlddc_note),
        ("loewner", design(ex.data, ex.reference, T, order).controller),
    ]
    target = design(ex.data, ex.reference, T, order).target
    for label, k in cands:
        ev = evaluate(ex.plant, ex.reference, k)
        err = target.relative_error(k)
        rows.append(
            {
                "design": label,
                "controller": k,
                "metrics": ev.metrics(),
                "max_error": float(np.max(err)),
                "median_error": float(np.median(err)),
            }
        )
    return rows


def _print_table(rows: list[dict]) -> None:
    head = (
        f"{'design':<16} {'stable':>6} {'rho':>7} {'ISE':>9} {'OS %':>6} {'t_s':>6} "
        f"{'u_max':>7} {'max err':>8} {'med err':>8}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        m = r["metrics"]
        print(
            f"{r['design']:<16} {m['stable']!s:>6} {m['spectral_radius']:7.4f} {m['ise']:9.3e} "
            f"{m['overshoot']:6.2f} {m['settling_time']:6.2f} {m['u_max']:7.3f} "
            f"{r['max_error']:8.3f} {r['median_error']:8.4f}"
        )
    print()
    for r in rows:
        k = r["controller"]
        print(f"{r['design']:<16} num {_fmt_poly(k.num[0][0])}")
        print(f"{'':<16} den {_fmt_poly(k.den[0][0])}")


def _cmd_demo(args: argparse.Namespace) -> int:
    ex = EXAMPLES[args.example]()
    print(f"{ex.description}; T = {ex.sampling_time} s")
    _print_table(demo_rows(args.example))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hlddc", description="Hybrid Loewner data-driven design of digital controllers."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p_demo = sub.add_parser("demo", help="run an embedded example of the note end to end")
    p_demo.add_argument("example", nargs="?", default="dc-motor", choices=sorted(EXAMPLES))
    p_demo.set_defaults(func=_cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hlddc`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
