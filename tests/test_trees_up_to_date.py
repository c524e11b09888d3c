"""trees/*.dot are what `rhino-bt render --all` writes today."""

from __future__ import annotations

from pathlib import Path

import pytest

from rhino_bt.dsl import load_scenario
from rhino_bt.render import project_scenarios, scenario_outputs

TREES = Path(__file__).resolve().parent.parent / "trees"
STALE = "trees/ is stale: run `rhino-bt render --all`"


@pytest.mark.parametrize("scenario", ["dining", "office"])
def test_trees_up_to_date(scenario: str) -> None:
    paths = {p.stem: p for p in project_scenarios()}
    assert scenario in paths, f"scenarios/{scenario}.yaml is missing"
    outputs = scenario_outputs(load_scenario(paths[scenario]))
    assert sorted(outputs) == [f"{scenario}.dot", f"{scenario}_occupancy.dot"]
    for name, text in outputs.items():
        path = TREES / name
        assert path.exists(), f"{STALE} ({path.name} is missing)"
        assert path.read_text(encoding="utf-8") == text, f"{STALE} ({path.name} differs)"
