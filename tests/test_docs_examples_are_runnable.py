"""Every ``rhino-bt`` command in the docs' shell blocks parses, names files that exist, and the
cheap ones (validate, render as DOT, tick --dry) run and succeed."""

from __future__ import annotations

import glob
import re
import shlex
from collections.abc import Iterator
from pathlib import Path

import pytest

from rhino_bt.cli import build_parser, main

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted(ROOT.glob("*/README.md"))]
FENCE = re.compile(r"^\s*```\s*(\w*)\s*$")
SHELL_BLOCKS = {"", "sh", "bash", "shell", "console"}
SEPARATORS = {"&&", "||", ";", "|"}
INPUTS = ("files", "target", "script", "scenario")
"""The parsed arguments that name files to read (outputs such as --log and -o are not checked)."""
OUTPUTS = {"-o", "--output", "--log", "--json"}
NAMED_SCENARIOS = {"eval", "sim-bridge", "record", "train"}
"""Commands whose --scenario may be a name of scenarios/."""


def _commands_in(tokens: list[str]) -> Iterator[list[str]]:
    """The argument lists of the ``rhino-bt`` commands in a shell line's tokens (``sh -c '...'`` too)."""
    segment: list[str] = []
    for token in [*tokens, ";"]:
        if token not in SEPARATORS:
            segment.append(token)
            continue
        if segment[:1] == ["rhino-bt"]:
            yield segment[1:]
        elif "-c" in segment[:-1] and "sh" in segment:
            yield from _commands_in(shlex.split(segment[segment.index("-c") + 1], comments=True))
        segment = []


def doc_commands() -> list[tuple[str, list[str]]]:
    """(``FILE:LINE``, arguments) of every ``rhino-bt`` command in the docs' shell code blocks."""
    found: list[tuple[str, list[str]]] = []
    for doc in DOCS:
        language: str | None = None
        for number, line in enumerate(doc.read_text(encoding="utf-8").splitlines(), start=1):
            fence = FENCE.match(line)
            if fence:
                language = fence.group(1) if language is None else None
                continue
            if language in SHELL_BLOCKS and "rhino-bt" in line:
                where = f"{doc.relative_to(ROOT)}:{number}"
                found.extend((where, argv) for argv in _commands_in(shlex.split(line, comments=True)))
    return found


COMMANDS = doc_commands()


def _expand(argv: list[str]) -> list[str]:
    """Shell globs expanded as the shell would from the project's root."""
    expanded: list[str] = []
    for arg in argv:
        matches = sorted(glob.glob(arg, root_dir=ROOT)) if "*" in arg else []
        expanded.extend(matches or [arg])
    return expanded


def _inputs(argv: list[str]) -> list[Path]:
    """The files a command reads, as paths under the project's root."""
    args = build_parser().parse_args(argv)
    paths: list[Path] = []
    for name in INPUTS:
        value = getattr(args, name, None)
        for item in value if isinstance(value, list) else [value]:
            if not isinstance(item, str):
                continue
            named = name == "scenario" and args.command in NAMED_SCENARIOS and not item.endswith((".yaml", ".yml"))
            paths.append(ROOT / "scenarios" / f"{item}.yaml" if named else ROOT / item)
    return paths


def _cheap(argv: list[str]) -> bool:
    """Whether running the command costs no simulation, robot, Graphviz or wall-clock wait."""
    if argv[0] == "validate":
        return True
    if argv[0] == "render":
        return "--format" not in argv or argv[argv.index("--format") + 1] == "dot"
    return argv[0] == "tick" and "--dry" in argv and "--realtime" not in argv


def test_the_docs_have_commands_to_check() -> None:
    assert len(COMMANDS) >= 20
    assert {argv[0] for _, argv in COMMANDS} >= {"validate", "render", "tick", "bench", "eval", "sim-bridge"}


@pytest.mark.parametrize(("where", "argv"), COMMANDS, ids=[f"{w} {' '.join(a)}" for w, a in COMMANDS])
def test_a_docs_command_parses_and_names_existing_files(where: str, argv: list[str]) -> None:
    argv = _expand(argv)
    try:
        paths = _inputs(argv)
    except SystemExit:
        pytest.fail(f"{where}: 'rhino-bt {' '.join(argv)}' does not parse")
    missing = [str(p.relative_to(ROOT)) for p in paths if not p.exists()]
    assert not missing, f"{where}: 'rhino-bt {' '.join(argv)}' names files that do not exist: {missing}"


@pytest.mark.parametrize(
    ("where", "argv"),
    [(w, a) for w, a in COMMANDS if _cheap(a)],
    ids=[f"{w} {' '.join(a)}" for w, a in COMMANDS if _cheap(a)],
)
def test_a_cheap_docs_command_runs(
    where: str, argv: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(ROOT)
    argv = _expand(argv)
    argv = [str(tmp_path / Path(a).name) if i and argv[i - 1] in OUTPUTS else a for i, a in enumerate(argv)]
    if argv[0] == "render" and not set(argv) & OUTPUTS:
        argv += ["-o", str(tmp_path)]  # never write the project's trees/ from a test
    assert main(argv) == 0, f"{where}: {capsys.readouterr().err}"
