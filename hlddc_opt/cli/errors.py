"""The errors of ``hlddc``: what is one line on stderr, and with which exit code.

An error for the user is a :class:`CLIError` (or one of :data:`INPUT_ERRORS` and
:data:`RUN_ERRORS`), printed by :func:`hlddc_opt.cli.main` as one line
(:func:`one_line`, :func:`exc_line`).
"""

from __future__ import annotations

__all__ = ["INPUT_ERRORS", "RUN_ERRORS", "CLIError"]

#: Exceptions that mean "the input is not acceptable" (exit code 2, one line).
INPUT_ERRORS = (ValueError, TypeError, NotImplementedError, ImportError, KeyError)
#: Exceptions of a computation that failed (exit code 2, one line: "computation failed").
RUN_ERRORS = (RuntimeError, ArithmeticError)


class CLIError(Exception):
    """An error for the user: one line on stderr and exit code `code`."""

    def __init__(self, message: str, code: int = 2) -> None:
        super().__init__(message)
        self.code = code


def one_line(text: str) -> str:
    return " ".join(str(text).split())


def exc_line(exc: BaseException) -> str:
    return one_line(str(exc)) or type(exc).__name__
