"""``eval`` and ``sim-bridge`` take ``--scenario NAME`` or a scenario file, and say what the simulation lacks."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pytest

from rhino_bt.cli import main
from rhino_bt.eval import experts as evaluate
from rhino_bt.scenario import Scenario

ROOT = Path(__file__).resolve().parent.parent
WORLDLESS = "scenario: bar\nhands: {right: [cup]}\nskills:\n  pick_cup: {start: {right: empty}, end: {right: cup}}\n"


@dataclass(frozen=True)
class _Done:
    success: bool = True
    time_s: float = 1.0


def _episode(scenario: Scenario, skill_name: str, **_: object) -> _Done:
    return _Done()


def test_eval_experts_takes_a_scenario_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(evaluate, "run_episode", _episode)
    target = tmp_path / "e.json"
    argv = ["eval", "experts", "--scenario", str(ROOT / "scenarios" / "office.yaml"), "--layouts", "1"]
    assert main([*argv, "--skill", "pick_book", "--json", str(target)]) == 0
    assert json.loads(target.read_text(encoding="utf-8"))["scenario"] == "office"
    assert "pick_book" in capsys.readouterr().out


@pytest.mark.parametrize("what", ["experts", "safety"])
def test_eval_of_a_scenario_the_simulation_cannot_play_lists_what_it_lacks(
    what: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bar.yaml"
    path.write_text(WORLDLESS, encoding="utf-8")
    assert main(["eval", what, "--scenario", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"rhino-bt: error: eval {what} cannot run {path}: the simulation lacks what it needs")
    assert f"{path}: no world" in err
    assert f"{path}:4:3: skill 'pick_cup': no simulated skill registered" in err


@pytest.mark.parametrize("command", [["eval", "experts"], ["eval", "safety"], ["sim-bridge"]])
def test_a_misspelt_scenario_name_gets_did_you_mean(command: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*command, "--scenario", "dinning"]) == 2
    err = capsys.readouterr().err
    assert "--scenario dinning: no scenario of that name in scenarios/ (did you mean 'dining'?)" in err


def test_sim_bridge_takes_a_scenario_file_and_says_what_the_simulation_lacks(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bar.yaml"
    path.write_text(WORLDLESS, encoding="utf-8")
    assert main(["sim-bridge", "--scenario", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"rhino-bt: error: sim-bridge cannot run {path}: the simulation lacks what it needs")
    assert f"{path}: no world" in err


def test_sim_bridge_refuses_a_scenario_of_another_world(capsys: pytest.CaptureFixture[str]) -> None:
    office = ROOT / "scenarios" / "office.yaml"
    assert main(["sim-bridge", "--world", "dining", "--scenario", str(office)]) == 2
    assert f"{office} plays the office world, not dining" in capsys.readouterr().err
