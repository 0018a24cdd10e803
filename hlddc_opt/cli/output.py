"""``--out`` and ``--export`` of the commands of ``hlddc``: checked before, said after.

An ``--out`` directory holding an earlier output is refused unless ``--force``:
:func:`check_export` and :func:`check_out` before any work; :func:`clear_out` removes
the earlier output just before writing; :func:`print_files` and :func:`print_export`
say what was written.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .errors import CLIError

__all__ = ["EXPORT_KINDS"]

#: What ``--export`` accepts (the files of ``report.write.CONTROLLER_FILES``).
EXPORT_KINDS = ("c", "sos", "json")


def print_files(files: Any) -> None:
    names = [files.json.name, files.markdown.name, *(p.name for p in files.figures.values())]
    print(f"\nreport written to {files.directory}: {', '.join(names)}")


def check_export(args: argparse.Namespace) -> None:
    """``--export`` writes beside the report: it needs ``--out`` (checked before any work)."""
    if args.export and not args.out:
        raise CLIError(
            "--export needs --out DIR: the controller files are written beside the report."
        )


def print_export(args: argparse.Namespace, label: str, files: dict, why: str = "") -> None:
    names = ", ".join(p.name for p in files.values())
    print(f"controller {label!r}{why} exported to {Path(args.out)}: {names}")


def check_out(args: argparse.Namespace) -> list[Path]:
    """``--out DIR``: the earlier output it holds (the files hlddc writes there), refused
    unless ``--force``; checked before any work. Returns what ``--force`` will remove."""
    if not getattr(args, "out", None):
        return []
    from ..report.write import owned_files  # matplotlib: not for `--help`

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise CLIError(f"cannot write the output: --out {args.out} is a file, not a directory.")
    earlier = owned_files(out)
    if earlier and not getattr(args, "force", False):
        raise CLIError(
            f"--out {args.out} holds an earlier output ({_names(earlier)}): give another "
            "directory, or --force to replace it (hlddc then removes its own files there)."
        )
    return earlier


def _names(files: list[Path], most: int = 6) -> str:
    names = [f.name for f in files]
    return ", ".join(names[:most]) + (
        f" and {len(names) - most} more" if len(names) > most else ""
    )


def clear_out(args: argparse.Namespace, earlier: list[Path]) -> None:
    """Remove the earlier output of ``--out`` (``--force``), just before writing."""
    for f in earlier:
        f.unlink(missing_ok=True)
    if earlier:
        print(f"--force: removed the earlier output in {Path(args.out)}: {_names(earlier)}")
