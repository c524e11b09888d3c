"""Errors that users read: every problem names its file, line and column, and a hint.

A scenario or script is checked as a whole before anything runs, so problems are collected as
:class:`Diagnostic` values and raised together in one :class:`ScenarioError`. The printed form
follows the compilers' convention that editors understand::

    scenarios/dining.yaml:42:11: error: unknown skill 'pick_cna' (did you mean 'pick_can'?)

Internal errors (bugs) are never wrapped: they keep their traceback.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import Enum


class Severity(str, Enum):
    """How bad a diagnostic is: errors stop the run, warnings are printed and ignored."""

    ERROR = "error"
    WARNING = "warning"


@dataclass(frozen=True)
class Mark:
    """A place in a source file, 1-based line and column.

    Args:
        file: the path as the user gave it.
        line: 1-based line number (0 when the whole file is meant).
        col: 1-based column number (0 when the whole line is meant).
    """

    file: str
    line: int = 0
    col: int = 0

    def __str__(self) -> str:
        if self.line <= 0:
            return self.file
        if self.col <= 0:
            return f"{self.file}:{self.line}"
        return f"{self.file}:{self.line}:{self.col}"


@dataclass(frozen=True)
class Diagnostic:
    """One problem found in a user's file.

    Args:
        mark: where the problem is.
        message: what is wrong, in the user's words ("unknown skill 'pick_cna'").
        hint: what to do about it, or "" when the message says it all.
        severity: error or warning.
    """

    mark: Mark
    message: str
    hint: str = ""
    severity: Severity = Severity.ERROR

    def __str__(self) -> str:
        hint = f" ({self.hint})" if self.hint else ""
        return f"{self.mark}: {self.severity.value}: {self.message}{hint}"


class RhinoError(Exception):
    """Base of the errors rhino-bt raises for bad input; the CLI prints them without a traceback."""

    exit_code: int = 2


class ScenarioError(RhinoError):
    """A scenario or script is invalid: carries every diagnostic found, errors and warnings.

    Args:
        diagnostics: the problems, in file order.
    """

    def __init__(self, diagnostics: Sequence[Diagnostic]) -> None:
        self.diagnostics: tuple[Diagnostic, ...] = tuple(diagnostics)
        super().__init__("\n".join(str(d) for d in self.diagnostics))

    @property
    def errors(self) -> tuple[Diagnostic, ...]:
        """The diagnostics of severity error."""
        return tuple(d for d in self.diagnostics if d.severity is Severity.ERROR)


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    """A hint naming the closest valid spelling, or listing the valid names.

    Args:
        name: what the user wrote.
        choices: the names that would have been valid.

    Returns:
        "did you mean 'x'?" when one choice is close, else "expected one of: a, b, c"
        (or "" when there are no choices at all).
    """
    options = sorted(set(choices))
    close = difflib.get_close_matches(name, options, n=1, cutoff=0.6)
    if close:
        return f"did you mean '{close[0]}'?"
    if not options:
        return ""
    shown = ", ".join(options[:12]) + (", ..." if len(options) > 12 else "")
    return f"expected one of: {shown}"
