"""Same script, same log; two trees in one process never share blackboard keys; demos check."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import py_trees
import pytest
from conftest import scenario_of

from rhino_bt.compile import compile_tree
from rhino_bt.dsl import load_script
from rhino_bt.intent.debouncer import IntentReading
from rhino_bt.nodes.blackboard import TickClock
from rhino_bt.policies.standin import DryPolicies
from rhino_bt.robots.h1 import H1, idle_pose
from rhino_bt.runtime.log import WALL_CLOCK_FIELDS, read_log
from rhino_bt.runtime.session import run_dry
from rhino_bt.signals import HumanObservation, Observation, RobotState

ROOT = Path(__file__).resolve().parent.parent
DEMOS = sorted((ROOT / "scenarios" / "scripts").glob("*_demo.yaml"))

SMALL = """
scenario: twins
robot: h1
hands: {left: [], right: [can]}
initial: {left: empty, right: empty}
skills:
  pick_can: {kind: manipulation, start: {right: empty}, end: {right: can}, nominal_s: 3}
intentions:
  idle: {skill: idle}
  pointing_can: {skill: pick_can}
"""


@pytest.mark.parametrize("demo", DEMOS, ids=[p.stem for p in DEMOS])
def test_same_script_gives_the_same_log(tmp_path: Path, demo: Path) -> None:
    script = load_script(demo)
    first, second = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    run_dry(script, log_path=first)
    run_dry(script, log_path=second)
    a, b = read_log(first), read_log(second)
    assert len(a) == len(b) == round(script.duration_s * 30) + 1
    assert a == b
    raw = read_log(first, drop_wall_clock=False)[0]
    assert set(raw) >= WALL_CLOCK_FIELDS  # the only fields left out are the wall-clock ones
    assert set(raw) - WALL_CLOCK_FIELDS == set(a[0])


@pytest.mark.parametrize("demo", DEMOS, ids=[p.stem for p in DEMOS])
def test_demo_scripts_pass_their_expect_blocks(demo: Path) -> None:
    script = load_script(demo)
    assert script.expect is not None
    summary = run_dry(script)
    assert summary.check(script.expect) == []


def _inputs(tick: int, pointing: bool) -> tuple[TickClock, Observation, IntentReading]:
    q = idle_pose({"left": "empty", "right": "empty"})
    robot = RobotState(q.copy(), np.zeros_like(q), np.zeros((14, 3)))
    human = HumanObservation(np.full((10, 3), 5.0))  # far away: safe
    name = "pointing_can" if pointing else "idle"
    reading = IntentReading(raw=name, candidate=name, count=tick + 1, run_id=1, confidence=1.0)
    return TickClock(tick, tick / 30, 1 / 30 if tick else 0.0), Observation(tick / 30, robot, human), reading


def test_two_trees_in_one_process_do_not_share_blackboard_keys() -> None:
    scenario = scenario_of(SMALL)
    first = compile_tree(scenario, DryPolicies(H1))
    second = compile_tree(scenario, DryPolicies(H1))
    assert first.namespace != second.namespace
    assert first.planner is not second.planner

    def keys(namespace: str) -> set[str]:
        return {k for k in py_trees.blackboard.Blackboard.storage if k.startswith(namespace + "/")}

    assert keys(first.namespace) and keys(second.namespace)
    assert keys(first.namespace).isdisjoint(keys(second.namespace))
    before = dict(py_trees.blackboard.Blackboard.storage)
    for k in range(25):  # pointing_can from count 1: accepted on tick 19 (count 20)
        first.tick(*_inputs(k, pointing=True))
    assert first.planner.request is not None and first.planner.request.intention == "pointing_can"
    assert [r.skill for r in first.planner.runs if r.role.value != "idle"] == ["pick_can"]
    # the other tree: planner untouched, none of its blackboard entries rewritten
    assert second.planner.request is None and second.planner.runs == [] and second.planner.tick == 0
    for key in keys(second.namespace):
        assert py_trees.blackboard.Blackboard.storage[key] is before[key]
    second_planner = py_trees.blackboard.Blackboard.storage[second.namespace + "/planner"]
    assert second_planner is second.planner
    assert py_trees.blackboard.Blackboard.storage[first.namespace + "/planner"] is first.planner
