"""Loading scenarios and scripts from files or text, and the ``rhino-bt validate`` command."""

from __future__ import annotations

import logging
from collections.abc import Iterable
from pathlib import Path
from typing import TextIO

from yaml.nodes import MappingNode, Node, ScalarNode

from rhino_bt.dsl.reader import Reader
from rhino_bt.dsl.scenario_reader import read_scenario
from rhino_bt.dsl.script_reader import read_script
from rhino_bt.dsl.source import compose_text, read_file
from rhino_bt.errors import Diagnostic, ScenarioError, Severity
from rhino_bt.scenario import Scenario, Script

log = logging.getLogger("rhino_bt.dsl")

_Result = tuple[Scenario | Script | None, list[Diagnostic]]


def _has_errors(diagnostics: Iterable[Diagnostic]) -> bool:
    return any(d.severity is Severity.ERROR for d in diagnostics)


def is_script(root: Node | None) -> bool:
    """True when a document is a script: it has ``timeline`` or ``duration_s``, or its
    ``scenario`` names a ``.yaml``/``.yml`` file."""
    if not isinstance(root, MappingNode):
        return False
    for key, value in root.value:
        if not isinstance(key, ScalarNode):
            continue
        if key.value in ("timeline", "duration_s"):
            return True
        if key.value == "scenario" and isinstance(value, ScalarNode) and str(value.value).endswith((".yaml", ".yml")):
            return True
    return False


# --------------------------------------------------------------------------- internals


def _scenario_from_root(root: Node, filename: str) -> tuple[Scenario | None, list[Diagnostic]]:
    r = Reader(filename)
    scenario = read_scenario(r, root)
    diagnostics = r.finish()
    return (None if _has_errors(diagnostics) else scenario), diagnostics


def _scenario_from_text(text: str, filename: str) -> tuple[Scenario | None, list[Diagnostic]]:
    root, diagnostics = compose_text(text, filename)
    if root is None:
        return None, diagnostics
    return _scenario_from_root(root, filename)


def _scenario_from_file(path: Path, shown: str) -> tuple[Scenario | None, list[Diagnostic]]:
    text, diagnostics = read_file(path, shown)
    if text is None:
        return None, diagnostics
    return _scenario_from_text(text, shown)


def _script_from_root(root: Node, filename: str, base_dir: Path) -> tuple[Script | None, list[Diagnostic]]:
    r = Reader(filename)
    script, scenario_diagnostics = read_script(r, root, base_dir, _scenario_from_file)
    diagnostics = [*scenario_diagnostics, *r.finish()]
    return (None if _has_errors(diagnostics) else script), diagnostics


def _script_from_text(text: str, filename: str, base_dir: Path) -> tuple[Script | None, list[Diagnostic]]:
    root, diagnostics = compose_text(text, filename)
    if root is None:
        return None, diagnostics
    return _script_from_root(root, filename, base_dir)


def _from_file(path: str | Path, kind: str) -> _Result:
    """Load a file as ``scenario``, ``script`` or ``any`` (decided by content)."""
    name = str(path)
    text, diagnostics = read_file(path)
    if text is None:
        return None, diagnostics
    root, diagnostics = compose_text(text, name)
    if root is None:
        return None, diagnostics
    if kind == "script" or (kind == "any" and is_script(root)):
        return _script_from_root(root, name, Path(path).parent)
    return _scenario_from_root(root, name)


def _finish(result: _Result) -> Scenario | Script:
    value, diagnostics = result
    if value is None or _has_errors(diagnostics):
        raise ScenarioError(diagnostics)
    for diagnostic in diagnostics:
        log.warning("%s", diagnostic)
    return value


# --------------------------------------------------------------------------- public API


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file.

    Warnings are logged (logger ``rhino_bt.dsl``) and do not stop loading.

    Raises:
        ScenarioError: with every diagnostic, when the file is invalid.
    """
    value = _finish(_from_file(path, "scenario"))
    assert isinstance(value, Scenario)
    return value


def load_script(path: str | Path) -> Script:
    """Load and validate a script file and the scenario it names (relative to the script).

    Raises:
        ScenarioError: with every diagnostic of the script and its scenario.
    """
    value = _finish(_from_file(path, "script"))
    assert isinstance(value, Script)
    return value


def load(path: str | Path) -> Scenario | Script:
    """Load a scenario or a script, deciding by content (see :func:`is_script`).

    Raises:
        ScenarioError: with every diagnostic, when the file is invalid.
    """
    return _finish(_from_file(path, "any"))


def parse_scenario(text: str, filename: str = "<string>") -> Scenario:
    """Parse and validate scenario text (for tests).

    Raises:
        ScenarioError: with every diagnostic, when the text is invalid.
    """
    value = _finish(_scenario_from_text(text, filename))
    assert isinstance(value, Scenario)
    return value


def parse_script(text: str, filename: str, base_dir: Path) -> Script:
    """Parse and validate script text; its ``scenario:`` is relative to ``base_dir``.

    Raises:
        ScenarioError: with every diagnostic of the script and its scenario.
    """
    value = _finish(_script_from_text(text, filename, Path(base_dir)))
    assert isinstance(value, Script)
    return value


def check_file(path: str | Path) -> list[Diagnostic]:
    """Every error and warning of a scenario or script file; never raises for bad input."""
    return _from_file(path, "any")[1]


def _summary(value: Scenario | Script) -> str:
    if isinstance(value, Scenario):
        return f"scenario {value.id}: {len(value.skills)} skills, {len(value.intentions)} intentions"
    return f"script: {len(value.timeline)} events over {value.duration_s:g} s, scenario {value.scenario.id}"


def validate_command(paths: list[str], out: TextIO, err: TextIO) -> int:
    """``rhino-bt validate FILE...``: check each file, print its diagnostics.

    Each diagnostic goes to ``err`` as ``FILE:LINE:COL: error: message (hint)``; each valid file
    gets ``FILE: ok (...)`` on ``out``.

    Returns:
        0 when every file is valid (warnings allowed), 2 when any has an error.
    """
    if not paths:
        err.write("rhino-bt validate: no files given\n")
        return 2
    status = 0
    for path in paths:
        value, diagnostics = _from_file(path, "any")
        for diagnostic in diagnostics:
            err.write(f"{diagnostic}\n")
        if value is None or _has_errors(diagnostics):
            status = 2
        else:
            out.write(f"{path}: ok ({_summary(value)})\n")
    return status
