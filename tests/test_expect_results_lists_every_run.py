"""``expect.results``: a word checks a skill's last run, a list checks every run in order."""

from __future__ import annotations

from pathlib import Path

import pytest

from rhino_bt.dsl import parse_script
from rhino_bt.errors import ScenarioError
from rhino_bt.runtime.session import run_dry
from rhino_bt.scenario import SkillResult

SCENARIO = """\
scenario: toy
hands: {right: [can]}
skills:
  pick_can: {start: {right: empty}, end: {right: can}, reverse: place_can, nominal_s: 3}
  place_can: {start: {right: can}, end: {right: empty}, reverse: pick_can, nominal_s: 3}
intentions:
  pointing_can: {skill: pick_can}
  cancel: {cancel: true}
"""

# pick_can is cancelled (interrupted, place_can undoes it), then asked for again (success)
TIMELINE = """\
scenario: toy.yaml
duration_s: 20
timeline:
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, intention: cancel, hold_s: 1.0}
  - {t: 8.0, intention: pointing_can, hold_s: 1.0}
"""


def _problems(tmp_path: Path, results: str) -> list[str]:
    (tmp_path / "toy.yaml").write_text(SCENARIO, encoding="utf-8")
    script = parse_script(f"{TIMELINE}expect:\n  results: {results}\n", "t.yaml", tmp_path)
    assert script.expect is not None
    return run_dry(script).check(script.expect)


def test_a_list_of_results_is_read_in_run_order(tmp_path: Path) -> None:
    (tmp_path / "toy.yaml").write_text(SCENARIO, encoding="utf-8")
    script = parse_script(f"{TIMELINE}expect:\n  results: {{pick_can: [interrupted, success]}}\n", "t.yaml", tmp_path)
    assert script.expect is not None and script.expect.results is not None
    assert script.expect.results["pick_can"] == (SkillResult.INTERRUPTED, SkillResult.SUCCESS)


def test_a_list_checks_every_run_and_a_word_the_last(tmp_path: Path) -> None:
    assert _problems(tmp_path, "{pick_can: [interrupted, success], place_can: success}") == []
    assert _problems(tmp_path, "{pick_can: success}") == []  # the last run only
    assert _problems(tmp_path, "{pick_can: [success]}") == [
        "results of pick_can (every run): expected ['success'], got ['interrupted', 'success']"
    ]
    assert _problems(tmp_path, "{pick_can: interrupted}") == [
        "result of pick_can (its last run): expected interrupted, got success"
    ]


def test_a_bad_result_in_a_list_is_reported_at_its_item(tmp_path: Path) -> None:
    (tmp_path / "toy.yaml").write_text(SCENARIO, encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        parse_script(f"{TIMELINE}expect:\n  results: {{pick_can: [interupted, success]}}\n", "t.yaml", tmp_path)
    (diagnostic,) = info.value.diagnostics
    assert str(diagnostic).startswith("t.yaml:8:24: error: result of 'pick_can' cannot be 'interupted'")
    assert diagnostic.hint == "did you mean 'interrupted'?"
