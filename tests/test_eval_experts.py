"""``rhino-bt eval experts``: the per-skill table and JSON, with a fake and the real episode."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path

import pytest

from rhino_bt import cli
from rhino_bt.dsl import load_scenario
from rhino_bt.eval import experts as E
from rhino_bt.eval.episode import run_episode
from rhino_bt.scenario import Scenario

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Fake:
    success: bool
    time_s: float


def fake_episode(
    scenario: Scenario, skill_name: str, *, layout_seed: int, person_seed: int, ood: bool, perturb: int = 0
) -> Fake:
    # pick_can succeeds on even layouts in 4 s; everything else always, in 2 s + person
    if skill_name == "pick_can":
        return Fake(layout_seed % 2 == 0, 4.0)
    return Fake(True, 2.0 + person_seed)


def test_table_rates_and_json(tmp_path: Path) -> None:
    out, err = io.StringIO(), io.StringIO()
    target = tmp_path / "e.json"
    status = E.eval_experts_command(
        "dining", layouts=4, people=2, json_path=target, episode=fake_episode, out=out, err=err
    )
    assert status == 0
    skills = E.manipulation_skills(load_scenario(ROOT / "scenarios" / "dining.yaml"))
    data = json.loads(target.read_text())
    assert [s["skill"] for s in data["skills"]] == skills
    rows = {s["skill"]: s for s in data["skills"]}
    assert rows["pick_can"]["n"] == 8 and rows["pick_can"]["success_rate"] == 0.5
    assert rows["pick_can"]["mean_time_s"] == 4.0
    other = next(s for s in skills if s != "pick_can")
    assert rows[other]["success_rate"] == 1.0 and rows[other]["mean_time_s"] == 2.5
    table = out.getvalue()
    assert "skill" in table and "success rate" in table and "mean time s" in table
    assert any(line.startswith("pick_can") and "50.0%" in line and "4.0" in line for line in table.splitlines())
    assert f"{len(skills) * 8}/{len(skills) * 8}" in err.getvalue()


def test_cli_default_json_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(E, "run_episode", fake_episode)
    assert cli.main(["eval", "experts", "--scenario", "office", "--layouts", "2", "--ood"]) == 0
    data = json.loads((tmp_path / "runs" / "eval_experts_office_ood.json").read_text())
    assert data["ood"] is True and data["layouts"] == 2 and data["people"] == 1


def test_cli_help_teaches_by_example(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli.main(["eval", "--help"])
    assert "rhino-bt eval experts --scenario dining" in capsys.readouterr().out


def test_real_episode_runs_one_layout(tmp_path: Path) -> None:
    scenario = load_scenario(ROOT / "scenarios" / "dining.yaml")
    rows = E.evaluate(scenario, run_episode, layouts=1, people=1, skills=["pick_can"])
    assert rows[0].skill == "pick_can" and rows[0].n == 1
