"""``rhino-bt eval skills``: learned and expert columns over the same held-out episodes, success by
the simulation's check, early stops of the success head counted apart."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path

from rhino_bt.eval import skills as S
from rhino_bt.scenario import Scenario


@dataclass(frozen=True)
class Outcome:
    success: bool
    time_s: float
    signalled: bool


def fake_episode(scenario: Scenario, skill_name: str, *, layout_seed: int, person_seed: int, ood: bool,
                 perturb: int, policies: str) -> Outcome:
    assert layout_seed >= 1000 and person_seed >= 50  # held-out seeds only
    if policies == "experts":
        return Outcome(True, 5.0, True)
    # the learned pick_can: the even layouts succeed in 6 s, every fourth ends early by its success head
    if skill_name == "pick_can":
        ok = layout_seed % 2 == 0
        return Outcome(ok, 6.0, ok or layout_seed % 4 == 1)
    return Outcome(True, 4.0, True)


def test_the_table_sets_learned_beside_experts_and_counts_early_stops(tmp_path: Path) -> None:
    out = io.StringIO()
    target = tmp_path / "s.json"
    assert S.eval_skills_command("dining", layouts=8, people=[50, 51], skills=["pick_can", "place_can"],
                                 json_path=target, out=out, err=io.StringIO(), episode=fake_episode) == 0
    data = json.loads(target.read_text())
    assert data["scenario"] == "dining" and data["policies"] == "learned"
    assert data["layouts"] == list(range(1000, 1008)) and data["people"] == [50, 51]
    pick = data["skills"]["pick_can"]
    assert pick == {"success": 0.5, "mean_s": 6.0, "early_stop": 0.25, "n": 8}  # layouts 1001 and 1005 stopped early
    assert data["by_policies"]["experts"]["pick_can"]["success"] == 1.0
    table = out.getvalue().splitlines()
    row = next(line for line in table if line.startswith("pick_can"))
    assert "50.0%" in row and "25.0%" in row and "100.0%" in row  # learned, early stops, experts
    assert any(line.startswith("mean over skills") and "75.0%" in line for line in table)


def test_held_out_seeds_pair_each_layout_with_the_people_in_turn() -> None:
    assert S.held_out_seeds(4, 1000, [50, 51, 52]) == [(1000, 50), (1001, 51), (1002, 52), (1003, 50)]
