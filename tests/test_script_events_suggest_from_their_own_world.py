"""A script's ``disturb:`` and ``take:`` suggest only what its own scenario's world has."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import world_script_errors

from rhino_bt.dsl import parse_script
from rhino_bt.errors import ScenarioError


def test_a_misspelt_disturbance_in_an_office_script_suggests_the_office_ones() -> None:
    err = world_script_errors("office", "  - {t: 3.0, disturb: take_cna}\n")
    assert "unknown disturbance 'take_cna' (disturbances in this world: cover_paper)" in err
    assert "take_can" not in err


def test_a_misspelt_take_in_an_office_script_suggests_the_office_objects() -> None:
    err = world_script_errors("office", "  - {t: 3.0, take: plat}\n")
    assert "the robot hands over no 'plat' (objects to take in this world: cap, book)" in err
    assert "'plate'" not in err


def test_another_worlds_disturbance_names_this_worlds_instead() -> None:
    err = world_script_errors("office", "  - {t: 3.0, disturb: take_can}\n")
    assert "acts on the dining world's can; this scenario's world is 'office'" in err
    assert "(disturbances in this world: cover_paper)" in err


def test_a_scenario_without_a_world_has_no_disturbances_or_takes(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text("scenario: s\nhands: {right: [plate]}\n", encoding="utf-8")
    text = "scenario: s.yaml\nduration_s: 10\ntimeline:\n  - {t: 1, disturb: take_can}\n  - {t: 2, take: plate}\n"
    with pytest.raises(ScenarioError) as info:
        parse_script(text, "t.yaml", tmp_path)
    lines = [str(d) for d in info.value.diagnostics]
    assert len(lines) == 2
    assert lines[0].startswith("t.yaml:4:21: error: disturbance 'take_can' acts on the dining world's can; "
                               "this scenario names no world (without a world there are no disturbances;")
    assert lines[1].startswith("t.yaml:5:18: error: 'plate' is in the dining world; this scenario names no world")
