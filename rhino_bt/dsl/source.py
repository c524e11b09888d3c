"""Reading a YAML file into nodes that keep their line and column, safely.

Only the parser's events are used (libyaml's parser when available, for speed) and nodes are
built here: nothing is constructed by PyYAML, so no tag can run code and no scalar is typed by
YAML 1.1's rules (``on`` stays the word ``on``). The schema code in :mod:`rhino_bt.dsl.reader`
decides every value's type from its raw text.

Hostile input is refused before or while composing: files over :data:`MAX_BYTES`, NUL bytes,
invalid UTF-8, tabs in indentation, anchors and aliases (so an alias bomb costs nothing),
nesting deeper than :data:`MAX_DEPTH`, more than one document.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from rhino_bt.errors import Diagnostic, Mark

MAX_BYTES = 1 << 20
"""Largest file accepted (1 MiB): scenarios are a few hundred lines."""

MAX_DEPTH = 32
"""Deepest nesting of maps and lists accepted."""


class _Refused(yaml.YAMLError):
    """A construct the loader refuses (alias, anchor, too deep), with where it is."""

    def __init__(self, mark: object, message: str, hint: str) -> None:
        super().__init__(message)
        self.mark = mark
        self.message = message
        self.hint = hint


_EVENTS_LOADER: type = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""libyaml's parser when PyYAML has it (20 times faster), else PyYAML's own."""

_NO_ANCHORS = "anchors and aliases are not allowed in scenarios: write the value out"


def _m(mark: object) -> Any:
    """libyaml's marks have the same line/column attributes as PyYAML's."""
    return mark


def _compose(text: str) -> Node | None:
    """Build nodes from the parser's events, refusing anchors, aliases, deep nesting and
    several documents. Iterative, so nesting never reaches Python's recursion limit."""
    root: Node | None = None
    stack: list[tuple[Node, list[Node]]] = []
    documents = 0

    def add(node: Node) -> None:
        nonlocal root
        if stack:
            stack[-1][1].append(node)
        else:
            root = node

    for event in yaml.parse(text, Loader=_EVENTS_LOADER):
        if isinstance(event, yaml.DocumentStartEvent):
            documents += 1
            if documents > 1:
                raise _Refused(
                    event.start_mark,
                    "more than one YAML document",
                    "a scenario is one document: remove the second '---'",
                )
            continue
        if isinstance(event, yaml.AliasEvent):
            raise _Refused(event.start_mark, f"alias '*{event.anchor}' is not supported", _NO_ANCHORS)
        anchor = getattr(event, "anchor", None)
        if anchor is not None:
            raise _Refused(event.start_mark, f"anchor '&{anchor}' is not supported", _NO_ANCHORS)
        if isinstance(event, yaml.ScalarEvent):
            style = event.style or None
            add(ScalarNode("", event.value, _m(event.start_mark), _m(event.end_mark), style=style))
        elif isinstance(event, yaml.SequenceStartEvent | yaml.MappingStartEvent):
            if len(stack) >= MAX_DEPTH:
                raise _Refused(
                    event.start_mark,
                    f"nesting deeper than {MAX_DEPTH} levels",
                    "a scenario never needs this much nesting",
                )
            cls = SequenceNode if isinstance(event, yaml.SequenceStartEvent) else MappingNode
            stack.append((cls("", [], _m(event.start_mark), _m(event.end_mark)), []))
        elif isinstance(event, yaml.SequenceEndEvent | yaml.MappingEndEvent):
            node, items = stack.pop()
            node.end_mark = event.end_mark
            if isinstance(node, MappingNode):
                node.value = list(zip(items[::2], items[1::2], strict=True))
            else:
                node.value = items
            add(node)
    return root


def yaml_mark(file: str, mark: object) -> Mark:
    """A 1-based :class:`Mark` from PyYAML's 0-based one (1:1 when there is none)."""
    line = getattr(mark, "line", None)
    column = getattr(mark, "column", None)
    if not isinstance(line, int) or not isinstance(column, int):
        return Mark(file, 1, 1)
    return Mark(file, line + 1, column + 1)


def _position(text: str, index: int) -> tuple[int, int]:
    """1-based line and column of a character index."""
    index = max(0, min(index, len(text)))
    line = text.count("\n", 0, index) + 1
    start = text.rfind("\n", 0, index) + 1
    return line, index - start + 1


def _tabs(text: str, file: str) -> list[Diagnostic]:
    """One error per line whose indentation holds a tab (at most 10)."""
    found: list[Diagnostic] = []
    for number, line in enumerate(text.split("\n"), start=1):
        stripped = line.lstrip(" \t")
        indent = line[: len(line) - len(stripped)]
        if "\t" in indent and stripped and not stripped.startswith("#"):
            found.append(
                Diagnostic(
                    Mark(file, number, indent.index("\t") + 1),
                    "tab character in indentation",
                    "YAML indentation must use spaces, not tabs",
                )
            )
            if len(found) >= 10:
                break
    return found


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip(" "))


def _content_lines(lines: list[str], before: int) -> list[int]:
    """Indices of the lines above ``before`` that hold more than a comment, nearest first."""
    indices = range(min(before, len(lines)) - 1, -1, -1)
    return [i for i in indices if lines[i].strip() and not lines[i].lstrip().startswith("#")]


def _open_columns(lines: list[str], before: int) -> list[tuple[int, int]]:
    """(indentation, 1-based line) of the keys and items still open above line ``before``:
    the nearest line, then each line above it that is indented less, up to the top level."""
    found: list[tuple[int, int]] = []
    for i in _content_lines(lines, before):
        indent = _indent(lines[i])
        if not found or indent < found[-1][0]:
            found.append((indent, i + 1))
    return found


def _spaces(n: int) -> str:
    return f"{n} space" + ("" if n == 1 else "s")


def _misindented(lines: list[str], line: int) -> str:
    """The hint for a line (0-based) whose indentation lines up with no key or item above it."""
    here = _indent(lines[line]) if line < len(lines) else 0
    columns = _open_columns(lines, line)
    if columns and here > columns[0][0]:
        indent, number = columns[0]
        return (
            f"indentation: line {line + 1} ({_spaces(here)}) is deeper than line {number} ({_spaces(indent)}), "
            f"which has its value already: indent line {line + 1} like line {number}, or check whether "
            f"line {number} is indented too little"
        )
    above = ", ".join(f"{_spaces(indent)} on line {number}" for indent, number in columns)
    return (
        f"indentation: line {line + 1} is indented {_spaces(here)}, which lines up with no key above it "
        f"({above}): indent it like the keys it belongs with"
    )


def _continued(lines: list[str], line: int) -> str:
    """The hint for a ``key: value`` line (0-based) read as the rest of the value above it."""
    keyed = next((i for i in _content_lines(lines, line) if re.match(r"\s*(- )?[^\s#][^:]*:(\s|$)", lines[i])), None)
    if keyed is None:
        return f"indentation: line {line + 1} is indented deeper than the line above it"
    key = lines[keyed].strip().removeprefix("- ").split(":", 1)[0]
    return (
        f"indentation: line {line + 1} ({_spaces(_indent(lines[line]))}) is deeper than '{key}' on line "
        f"{keyed + 1} ({_spaces(_indent(lines[keyed]))}), so it is read as more of the value of '{key}': "
        f"indent line {line + 1} like its sibling keys, or check the indentation of line {keyed + 1}"
    )


_BRACKETS = {"flow sequence": ("[", "]"), "flow mapping": ("{", "}")}


def syntax_hint(text: str, exc: yaml.MarkedYAMLError) -> str:
    """The likely cause of a YAML syntax error and the line where it probably is.

    Reads PyYAML's and libyaml's messages (they word them differently) and the text around
    the error: indentation that lines up with nothing, a ``key: value`` read as the rest of
    the value above, a missing ``:`` or space after it, an unclosed bracket or quote, a
    character that needs quotes.

    Args:
        text: the file's text.
        exc: the parser's error (its problem and context marks are 0-based).

    Returns:
        The hint (the parser's own context when no cause is recognised; "" when it has none).
    """
    lines = text.split("\n")
    problem = exc.problem or ""
    context = exc.context or ""
    mark, start = exc.problem_mark, exc.context_mark
    line, col = (mark.line, mark.column) if mark is not None else (0, 0)
    here = lines[line] if line < len(lines) else ""
    char = here[col : col + 1]
    opened = f"line {start.line + 1}, column {start.column + 1}" if start is not None else "above"
    if "mapping values are not allowed" in problem:
        first = here.find(": ")
        if 0 <= first < col:
            return f"a second ': ' on line {line + 1}: put the value in quotes when it holds ': '"
        return _continued(lines, line)
    if "could not find expected ':'" in problem and start is not None:
        written = lines[start.line].strip() if start.line < len(lines) else ""
        glued = re.match(r"([^\s:]+):(\S)", written)
        if glued:
            key = glued.group(1)
            return f"a missing space on line {start.line + 1}: write '{key}: {written[len(key) + 1 :]}'"
        key, _, value = written.partition(" ")
        shown = f"{key}: {value.strip()}" if value.strip() else f"{key}:"
        return f"a missing ':' on line {start.line + 1}: write '{shown}'"
    for kind, (left, right) in _BRACKETS.items():
        if kind in context:
            if "end of stream" in problem:
                return f"the '{left}' at {opened} is never closed: add '{right}'"
            if char in "]}" and char and char != right:
                return f"the '{left}' at {opened} is closed by '{char}' on line {line + 1}: write '{right}'"
            return (
                f"the '{left}' at {opened} is not closed before line {line + 1}: add '{right}', "
                "or a ',' between two items"
            )
    if "end of stream" in problem and "quoted scalar" in context:
        return f"the quote at {opened} is never closed: close it on the same line"
    if "cannot start any token" in problem and char:
        return f"'{char}' cannot start a value: put the value in quotes"
    if ("expected '-' indicator" in problem or "block collection" in context) and start is not None:
        return (
            f"line {line + 1} is in the list that starts at line {start.line + 1} but is no item: start it "
            "with '- ', or indent it less to end the list"
        )
    if "expected key" in problem or "expected <block end>" in problem:
        if char in ("}", "]"):
            return f"a '{char}' on line {line + 1} that no bracket opened: remove it or check the brackets"
        if start is not None and char == "-" and col == start.column:
            return (
                f"a list item among the keys of the map at line {start.line + 1}: put a list under its own "
                "key ('key:', then its items indented below it)"
            )
        return _misindented(lines, line)
    if context and start is not None and start is not mark:
        return f"{context} at line {start.line + 1}"
    return context


def compose_text(text: str, file: str) -> tuple[Node | None, list[Diagnostic]]:
    """Compose YAML text into a node tree.

    Args:
        text: the file's text.
        file: the name diagnostics carry.

    Returns:
        The root node (None when the text could not be read) and the problems found.
    """
    if len(text) > MAX_BYTES or len(text.encode("utf-8", "surrogatepass")) > MAX_BYTES:
        return None, [
            Diagnostic(
                Mark(file, 1, 1),
                f"file is larger than {MAX_BYTES} bytes",
                "a scenario is a few hundred lines at most",
            )
        ]
    nul = text.find("\0")
    if nul >= 0:
        line, col = _position(text, nul)
        return None, [
            Diagnostic(
                Mark(file, line, col),
                "NUL byte: this looks like a binary file",
                "give a YAML text file",
            )
        ]
    if text.startswith("\ufeff"):
        text = text[1:]
    tabs = _tabs(text, file)
    if tabs:
        return None, tabs
    if not text.strip():
        return None, [Diagnostic(Mark(file, 1, 1), "empty file", "a scenario is a YAML mapping")]
    try:
        root = _compose(text)
    except _Refused as exc:
        return None, [Diagnostic(yaml_mark(file, exc.mark), exc.message, exc.hint)]
    except yaml.reader.ReaderError as exc:
        index = exc.position
        if _EVENTS_LOADER is not yaml.SafeLoader:  # libyaml counts UTF-8 bytes
            index = len(text.encode("utf-8", "surrogatepass")[:index].decode("utf-8", "ignore"))
        line, col = _position(text, index)
        char = exc.character
        code = char if isinstance(char, int) else ord(str(char)[:1] or " ")
        return None, [
            Diagnostic(
                Mark(file, line, col),
                f"character U+{code:04X} is not allowed",
                "YAML files may hold printable characters only",
            )
        ]
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "invalid YAML"
        if "nesting depth" in problem:  # PyYAML >= 6.0.4 stops deep nesting in its scanner
            return None, [
                Diagnostic(
                    yaml_mark(file, mark),
                    f"nesting deeper than {MAX_DEPTH} levels",
                    "a scenario never needs this much nesting",
                )
            ]
        return None, [Diagnostic(yaml_mark(file, mark), f"invalid YAML: {problem}", syntax_hint(text, exc))]
    except yaml.YAMLError as exc:  # pragma: no cover - every PyYAML error above is marked
        return None, [Diagnostic(Mark(file, 1, 1), f"invalid YAML: {exc}")]
    except RecursionError:  # pragma: no cover - MAX_DEPTH stops nesting long before
        return None, [Diagnostic(Mark(file, 1, 1), "nesting too deep")]
    if root is None:
        return None, [Diagnostic(Mark(file, 1, 1), "empty file", "a scenario is a YAML mapping")]
    return root, []


def read_file(path: str | Path, name: str | None = None) -> tuple[str | None, list[Diagnostic]]:
    """Read a file as UTF-8 text, refusing missing files, folders, big or binary files.

    Args:
        path: the file to read.
        name: the name diagnostics carry (the path as given when None).

    Returns:
        The text (None when it could not be read) and the problems found, which name the
        file as the user gave it.
    """
    name = str(path) if name is None else name
    p = Path(path)
    try:
        if p.is_dir():
            hint = "give a scenario or script file"
            return None, [Diagnostic(Mark(name), "is a directory", hint)]
        if not p.exists():
            return None, [Diagnostic(Mark(name), "no such file")]
        size = os.path.getsize(p)
        if size > MAX_BYTES:
            return None, [
                Diagnostic(
                    Mark(name),
                    f"file is larger than {MAX_BYTES} bytes",
                    "a scenario is a few hundred lines at most",
                )
            ]
        data = p.read_bytes()
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        return None, [Diagnostic(Mark(name), f"cannot read: {reason}")]
    nul = data.find(b"\0")
    if nul >= 0:
        prefix = data[:nul].decode("utf-8", "replace")
        line, col = _position(prefix, len(prefix))
        return None, [
            Diagnostic(
                Mark(name, line, col),
                "NUL byte: this looks like a binary file",
                "give a YAML text file",
            )
        ]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        prefix = data[: exc.start].decode("utf-8", "replace")
        line, col = _position(prefix, len(prefix))
        return None, [
            Diagnostic(
                Mark(name, line, col),
                f"invalid UTF-8 byte 0x{data[exc.start]:02x}",
                "save the file as UTF-8 text",
            )
        ]
    return text, []
