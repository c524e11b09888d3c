"""``tick --sim`` on a scenario the simulation cannot play stops before building anything: exit 2,
one message listing all it lacks and what to run instead."""

from __future__ import annotations

from pathlib import Path

import pytest

from rhino_bt import dsl
from rhino_bt.cli import main
from rhino_bt.eval.support import missing_for

ROOT = Path(__file__).resolve().parent.parent

SCENARIO = """\
scenario: bar
hands: {right: [cup]}
skills:
  pick_cup: {start: {right: empty}, end: {right: cup}}
  dance: {kind: motion}
intentions:
  drinking: {skill: pick_cup}
  waving: {skill: dance}
"""

SCRIPT = """\
scenario: bar.yaml
duration_s: 5
timeline:
  - {t: 1.0, intention: drinking}
  - {t: 3.0, intention: waving}
"""


@pytest.fixture
def script(tmp_path: Path) -> Path:
    (tmp_path / "bar.yaml").write_text(SCENARIO, encoding="utf-8")
    path = tmp_path / "bar_demo.yaml"
    path.write_text(SCRIPT, encoding="utf-8")
    return path


def test_tick_sim_lists_the_world_gestures_and_experts_it_lacks(
    script: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["tick", str(script), "--sim"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith(f"rhino-bt: error: tick --sim cannot run {script}: the simulation lacks what it needs")
    assert f"{script.parent / 'bar.yaml'}: no world (write 'world: NAME'; simulated worlds: dining, office)" in err
    assert f"{script}:4:5: intention 'drinking': the simulated human has no gesture for it" in err
    assert "'waving'" not in err  # the simulated human has that gesture
    assert f"{script.parent / 'bar.yaml'}:5:3: motion 'dance': no scripted expert" in err
    assert "instead: --dry in place of --sim" in err
    assert "GESTURES of rhino_bt/sim/gestures.py" in err


def test_the_reach_stand_ins_need_no_motion_expert(script: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tick", str(script), "--sim", "--policies", "standin"]) == 2
    err = capsys.readouterr().err
    assert "no world" in err and "drinking" in err and "dance" not in err


def test_the_project_demos_lack_nothing() -> None:
    for name in ("dining_demo", "office_demo"):
        demo = dsl.load_script(ROOT / "scenarios" / "scripts" / f"{name}.yaml")
        assert missing_for(demo.scenario, timeline=demo.timeline, experts=True) == []
