"""Schema-driven reading of YAML nodes: every value's type comes from the field it fills.

A :class:`Reader` collects diagnostics as it goes and never raises for bad input: each getter
returns None (after reporting) when a value is unusable, so that the caller can go on with a
default and report every other problem too.

Scalars are read from their raw text: ``on`` and ``off`` are words, numbers must look like
numbers (``15``, ``0.85``, ``1e-3``), booleans are ``true`` or ``false``; a quoted scalar is
always a string.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from rhino_bt.errors import Diagnostic, Mark, Severity, did_you_mean

MAX_ERRORS = 100
"""Errors kept per file; further ones are counted and summed up in one last diagnostic."""

NAME_RE = re.compile(r"[a-z][a-z0-9_]*\Z")
"""Ids of scenarios, skills, intentions, objects and state variables."""

VALUE_RE = re.compile(r"[A-Za-z0-9_]+\Z")
"""State values: words of letters, digits and underscores (``on``, ``rack``, ``2``)."""

_INT_RE = re.compile(r"[-+]?[0-9]{1,30}\Z")
_FLOAT_RE = re.compile(r"(?=.{1,40}\Z)[-+]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][-+]?[0-9]+)?\Z")
_NULLS = frozenset({"", "~", "null", "Null", "NULL"})
_TRUE = frozenset({"true", "True", "TRUE"})
_FALSE = frozenset({"false", "False", "FALSE"})
_YAML11_BOOLS = frozenset({"yes", "no", "on", "off", "y", "n", "Yes", "No", "On", "Off", "YES", "NO", "ON", "OFF"})


def describe(node: Node) -> str:
    """A short description of what a node is, for "found ..." messages."""
    if isinstance(node, MappingNode):
        return "a map"
    if isinstance(node, SequenceNode):
        return "a list"
    if isinstance(node, ScalarNode):
        if is_null(node):
            return "nothing"
        text = str(node.value)
        if len(text) > 40:
            text = text[:37] + "..."
        return f"'{text}'"
    return "something else"  # pragma: no cover


def is_null(node: Node) -> bool:
    """True for an empty plain scalar, ``~`` or ``null``."""
    return isinstance(node, ScalarNode) and node.style is None and node.value in _NULLS


def is_plain(node: Node) -> bool:
    """True for an unquoted scalar."""
    return isinstance(node, ScalarNode) and node.style is None


@dataclass
class Entry:
    """One key of a YAML map, with its value node."""

    key: str
    key_node: Node
    value: Node


@dataclass
class Reader:
    """Reads nodes of one file, collecting every problem.

    Args:
        file: the name every diagnostic carries.
    """

    file: str
    diagnostics: list[Diagnostic] = field(default_factory=list)
    dropped: int = 0
    """Errors not kept because :data:`MAX_ERRORS` were already reported."""
    _errors: int = 0

    # ----------------------------------------------------------------------- reporting

    def mark(self, node: Node) -> Mark:
        """The 1-based position where a node starts."""
        return Mark(self.file, node.start_mark.line + 1, node.start_mark.column + 1)

    @property
    def full(self) -> bool:
        """True once :data:`MAX_ERRORS` errors are kept: later ones are only counted."""
        return self._errors >= MAX_ERRORS

    def error(self, where: Node | Mark, message: str, hint: str = "") -> None:
        """Report an error at a node or mark (counted only, once the reader is full)."""
        if self.full:
            self.dropped += 1
            return
        mark = where if isinstance(where, Mark) else self.mark(where)
        self._errors += 1
        self.diagnostics.append(Diagnostic(mark, message, hint))

    def finish(self) -> list[Diagnostic]:
        """The diagnostics in file order, plus a note of how many errors were not kept."""
        found = sorted(self.diagnostics, key=lambda d: (d.mark.line, d.mark.col))
        if self.dropped:
            last = found[-1].mark if found else Mark(self.file, 1, 1)
            found.append(Diagnostic(last, f"too many errors: {self.dropped} more not shown", "fix these first"))
        return found

    def warn(self, where: Node | Mark, message: str, hint: str = "") -> None:
        """Report a warning at a node or mark."""
        mark = where if isinstance(where, Mark) else self.mark(where)
        self.diagnostics.append(Diagnostic(mark, message, hint, Severity.WARNING))

    @property
    def error_count(self) -> int:
        """How many errors have been reported so far (kept or dropped)."""
        return self._errors + self.dropped

    # ----------------------------------------------------------------------- structure

    def mapping(self, node: Node, what: str) -> dict[str, Entry] | None:
        """The entries of a map, in order; reports a non-map, non-scalar keys and duplicates.

        Duplicate keys are reported at the second occurrence; the first one is kept.
        A null value (``skills:`` with nothing after it) is read as an empty map.
        """
        if is_null(node):
            return {}
        if not isinstance(node, MappingNode):
            self.error(node, f"expected a map for {what}, found {describe(node)}")
            return None
        entries: dict[str, Entry] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, ScalarNode) or is_null(key_node):
                self.error(key_node, f"a key in {what} must be a name, found {describe(key_node)}")
                continue
            key = str(key_node.value)
            if key in entries:
                first = entries[key].key_node.start_mark.line + 1
                self.error(
                    key_node,
                    f"duplicate key '{key}' in {what}",
                    f"first given at line {first}; each key may appear once",
                )
                continue
            entries[key] = Entry(key, key_node, value_node)
        return entries

    def known_keys(self, entries: dict[str, Entry], allowed: Iterable[str], what: str) -> None:
        """Report every key not in ``allowed``, with a did-you-mean hint."""
        allowed = tuple(allowed)
        for entry in entries.values():
            if entry.key not in allowed:
                hint = "" if self.full else did_you_mean(entry.key, allowed)
                self.error(entry.key_node, f"unknown key '{entry.key}' in {what}", hint)

    def sequence(self, node: Node, what: str) -> list[Node] | None:
        """The items of a list (a null value is an empty list)."""
        if is_null(node):
            return []
        if not isinstance(node, SequenceNode):
            self.error(node, f"expected a list for {what}, found {describe(node)}")
            return None
        return list(node.value)

    def listed(self, node: Node, what: str, meaning: str) -> list[Node] | None:
        """The items of a list; a single value written without brackets is one error and is
        then read as the list it was meant to be, so that it causes no further errors.

        Args:
            node: the value node.
            what: the key, for messages (``hands.left``).
            meaning: what the list holds, for the hint (``the objects the left hand may hold``).

        Returns:
            The items (for ``cloth``: one item, for ``plate, cup``: two), or None for a map.
        """
        if not isinstance(node, ScalarNode) or is_null(node):
            return self.sequence(node, what)
        words = [word.strip() for word in str(node.value).split(",")]
        self.error(
            node,
            f"expected a list for {what}, found {describe(node)}",
            f"write [{', '.join(words)}]: {what} lists {meaning}",
        )
        return [ScalarNode("", word, node.start_mark, node.end_mark, style=node.style) for word in words]

    # ----------------------------------------------------------------------- scalars

    def scalar(self, node: Node, what: str) -> str | None:
        """The raw text of a non-null scalar."""
        if not isinstance(node, ScalarNode):
            self.error(node, f"expected a single value for {what}, found {describe(node)}")
            return None
        if is_null(node):
            self.error(node, f"missing value for {what}")
            return None
        return str(node.value)

    def string(self, node: Node, what: str) -> str | None:
        """Any text (an empty string is allowed when quoted)."""
        if isinstance(node, ScalarNode) and not is_null(node):
            return str(node.value)
        return self.scalar(node, what)

    def name(self, node: Node, what: str) -> str | None:
        """An id matching ``[a-z][a-z0-9_]*``."""
        text = self.scalar(node, what)
        if text is None:
            return None
        if not NAME_RE.match(text):
            self.error(
                node,
                f"invalid {what} '{text}'",
                "a name is lower-case letters, digits and '_', starting with a letter",
            )
            return None
        return text

    def choice(self, node: Node, what: str, choices: Iterable[str]) -> str | None:
        """One word of a fixed set."""
        choices = tuple(choices)
        text = self.scalar(node, what)
        if text is None:
            return None
        if text not in choices:
            self.error(node, f"{what} cannot be '{text}'", did_you_mean(text, choices))
            return None
        return text

    def boolean(self, node: Node, what: str) -> bool | None:
        """``true`` or ``false``."""
        text = self.scalar(node, what)
        if text is None:
            return None
        if is_plain(node) and text in _TRUE:
            return True
        if is_plain(node) and text in _FALSE:
            return False
        hint = "write true or false"
        if text in _YAML11_BOOLS:
            hint = f"'{text}' is a word here: write true or false"
        self.error(node, f"expected true or false for {what}, found {describe(node)}", hint)
        return None

    def _numeral(self, node: Node, what: str, pattern: re.Pattern[str], expected: str) -> str | None:
        """The text of an unquoted scalar that ``pattern`` matches; else an error that ``expected``
        (``a whole number``) was due."""
        text = self.scalar(node, what)
        if text is None:
            return None
        if not is_plain(node) or not pattern.match(text):
            self.error(node, f"expected {expected} for {what}, found {describe(node)}")
            return None
        return text

    def integer(self, node: Node, what: str, minimum: int | None = None) -> int | None:
        """A whole number, at least ``minimum``."""
        text = self._numeral(node, what, _INT_RE, "a whole number")
        if text is None:
            return None
        value = int(text)
        if minimum is not None and value < minimum:
            self.error(node, f"{what} must be at least {minimum}, found {value}")
            return None
        return value

    def number(
        self,
        node: Node,
        what: str,
        *,
        low: float | None = None,
        low_open: bool = False,
        high: float | None = None,
    ) -> float | None:
        """A number in a range: ``low`` (excluded when ``low_open``) to ``high`` (included)."""
        text = self._numeral(node, what, _FLOAT_RE, "a number")
        if text is None:
            return None
        value = float(text)
        if not math.isfinite(value):
            self.error(node, f"expected a finite number for {what}, found {describe(node)}")
            return None
        bad = (low is not None and (value < low or (low_open and value == low))) or (high is not None and value > high)
        if bad:
            self.error(node, f"{what} must be {_range_text(low, low_open, high)}, found {text}")
            return None
        return value


def _range_text(low: float | None, low_open: bool, high: float | None) -> str:
    def fmt(x: float) -> str:
        return str(int(x)) if float(x).is_integer() else str(x)

    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{fmt(low)}, {fmt(high)}]"
    if low is not None:
        return f"{'>' if low_open else '>='} {fmt(low)}"
    if high is not None:  # pragma: no cover - no field has only an upper bound
        return f"<= {fmt(high)}"
    return "a number"  # pragma: no cover


def plain_value(node: Node, depth: int = 0) -> object:
    """A free-form value (policy params): YAML's core types read from the raw text."""
    if isinstance(node, MappingNode):
        return {
            str(k.value) if isinstance(k, ScalarNode) else repr(k): plain_value(v, depth + 1) for k, v in node.value
        }
    if isinstance(node, SequenceNode):
        return [plain_value(item, depth + 1) for item in node.value]
    text = str(node.value)
    if not is_plain(node):
        return text
    if text in _NULLS:
        return None
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    if _INT_RE.match(text):
        return int(text)
    if _FLOAT_RE.match(text):
        return float(text)
    return text
