"""Faults never crash the run and never move the robot: each test shows the robot holding and the
run either going on or stopping with a clear message.

- perception dropout: unsafe after ``perception_timeout_frames``, hold, resume;
- a policy that outputs NaN, or raises: the skill fails, the robot holds, the run goes on;
- a missing or corrupt checkpoint: a ScenarioError at the ``checkpoint:`` line, before any tick;
- tick overruns: logged; ``max_overruns`` in a row: hold (nothing advances) until on time again;
- simulator divergence: SimulationDiverged, exit status 3 from the CLI, no traceback.
"""

from __future__ import annotations

import struct
import zipfile
from collections.abc import Callable
from pathlib import Path
from textwrap import dedent
from typing import Any
from unittest import mock

import numpy as np
import pytest
from conftest import Harness, RecordingBackend

from rhino_bt.compile import CompiledTree, compile_tree
from rhino_bt.dsl import parse_scenario
from rhino_bt.errors import ScenarioError
from rhino_bt.intent.source import ScriptIntentionSource
from rhino_bt.occupancy import initial_state
from rhino_bt.policies.base import (
    LEARNED_POLICY_TYPES,
    Policy,
    PolicyFactory,
    PolicyInput,
    PolicyOutput,
    ReturnPolicy,
)
from rhino_bt.policies.standin import DryPolicies
from rhino_bt.robots.h1 import GROUPS, H1
from rhino_bt.runtime.clock import SimClock
from rhino_bt.runtime.log import TickLog, read_log
from rhino_bt.runtime.loop import MAX_CONSECUTIVE_OVERRUNS, Tickable, TickLoop
from rhino_bt.runtime.session import run_dry
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import Scenario, Script, Skill

ROOT = Path(__file__).resolve().parent.parent
ARMS = np.r_[GROUPS["left_arm"].slice, GROUPS["right_arm"].slice]

SCENARIO = """
scenario: faults
robot: h1
hands: {left: [plate], right: [can]}
initial: {left: empty, right: empty}
skills:
  pick_can:
    kind: manipulation
    arm: right
    start: {right: empty}
    end: {right: can}
    nominal_s: 3
    policy: {type: act, checkpoint: checkpoints/pick_can.pt}
  get_plate:
    kind: manipulation
    arm: left
    start: {left: empty}
    end: {left: plate}
    nominal_s: 3
intentions:
  idle: {skill: idle}
  pointing_can: {skill: pick_can}
  handing_plate: {skill: get_plate}
"""

POINT_THEN_HAND = """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 4.5, intention: handing_plate, hold_s: 1.0}
"""


class _Faulty:
    """Wraps a policy: from ``after_s`` of the skill on, NaN targets or an exception."""

    def __init__(self, inner: Policy, fault: str, after_s: float) -> None:
        self.inner, self.fault, self.after_s = inner, fault, after_s

    def reset(self, skill: Skill, observation: object, start_pose: np.ndarray) -> None:
        self.inner.reset(skill, observation, start_pose)  # type: ignore[arg-type]

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        out = self.inner.step(inputs)
        if inputs.elapsed_s < self.after_s:
            return out
        if self.fault == "raise":
            raise RuntimeError("boom: a bug in the learned policy")
        q = out.q.copy()
        q[GROUPS["right_arm"].start] = np.nan if self.fault == "nan" else np.inf
        return PolicyOutput(q, out.progress)


class FaultyPolicies:
    """DryPolicies whose ``skill`` policy develops ``fault`` after ``after_s``."""

    def __init__(self, inner: PolicyFactory, skill: str, fault: str, after_s: float = 1.0) -> None:
        self.inner, self.skill, self.fault, self.after_s = inner, skill, fault, after_s

    def policy_for(self, skill: Skill) -> Policy:
        policy = self.inner.policy_for(skill)
        return _Faulty(policy, self.fault, self.after_s) if skill.name == self.skill else policy

    def return_policy(self, skill: Skill) -> ReturnPolicy:
        return self.inner.return_policy(skill)


def faulty_build(skill: str, fault: str) -> Callable[[Scenario, PolicyFactory], Tickable]:
    def build(scenario: Scenario, policies: PolicyFactory) -> Tickable:
        return compile_tree(scenario, FaultyPolicies(policies, skill, fault))

    return build


def recorded_run(
    script: Script, log_path: Path, build: Callable[[Scenario, PolicyFactory], Tickable]
) -> tuple[RunSummary, list[dict[str, Any]], RecordingBackend]:
    with mock.patch("rhino_bt.runtime.session.DryBackend", RecordingBackend):
        summary = run_dry(script, log_path=log_path, build=build)
    backend = RecordingBackend.last
    assert backend is not None
    return summary, read_log(log_path), backend


# ------------------------------------------------------------------------------ perception dropout


def test_perception_dropout_holds_the_robot_and_the_skill_resumes(harness: Harness) -> None:
    r = harness.run(SCENARIO, "  - {t: 1.0, intention: pointing_can, hold_s: 1.0}\n"
                    "  - {t: 2.5, perception_lost_s: 1.0}\n", duration_s=7)
    held = [rec["tick"] for rec in r.log if rec["paused"]]
    assert held and held[0] == 75 + 3 - 1  # lost from tick 75, unsafe on the third tick without
    onset = r.measured[held[0]]
    for k in held:
        assert r.commands[k].hold and np.array_equal(r.commands[k].q, onset)
        assert np.array_equal(r.measured[k], onset)  # the robot did not move
    pick = r.run_of("pick_can")
    assert pick.result is not None and pick.result.value == "success"  # and went on afterwards


# ------------------------------------------------------------------------------ policy faults


@pytest.mark.parametrize("fault", ["nan", "inf", "raise"])
def test_a_policy_fault_fails_the_skill_holds_the_robot_and_the_run_goes_on(
    harness: Harness, fault: str, caplog: pytest.LogCaptureFixture
) -> None:
    script = harness.script(SCENARIO, POINT_THEN_HAND, duration_s=10)
    summary, log, backend = recorded_run(script, harness.root / "log.jsonl", faulty_build("pick_can", fault))
    runs = {r.skill: r for r in summary.runs if r.role.value != "idle"}
    pick = runs["pick_can"]
    assert pick.result is not None and pick.result.value == "failed"
    k = pick.end_tick
    assert k is not None and k == pick.start_tick + 30  # the first tick with elapsed >= 1 s
    # that tick's command is a hold of the measured pose: the robot does not move
    assert backend.commands[k].hold and log[k]["hold"] and log[k]["command"] == "pick_can"
    assert np.array_equal(backend.commands[k].q, backend.measured[k])
    assert np.array_equal(backend.measured[k + 1], backend.measured[k])
    assert all(np.all(np.isfinite(c.q)) for c in backend.commands)  # nothing non-finite reached the robot
    # then idle takes over gently (the filter's ramp from the measured pose, 1 rad/s)
    step = np.abs(backend.commands[k + 1].q[ARMS] - backend.measured[k + 1][ARMS])
    assert step.max() <= 1.0 / 30.0 + 1e-9
    # the run goes on: the next request is served, the occupancy is unchanged by the failure
    get = runs["get_plate"]
    assert get.result is not None and get.result.value == "success"
    assert summary.final == {"left": "plate", "right": "empty"}
    faults = summary.faults
    assert any("skill pick_can failed" in line for line in faults)
    assert "pick_can" in caplog.text  # the reason is logged
    if fault == "raise":
        assert "boom" in caplog.text
    else:
        assert "not finite" in caplog.text


# ------------------------------------------------------------------------------ checkpoints


class CheckpointPolicies(DryPolicies):
    """Dry stand-ins that claim to load learned policies: their checkpoints are verified."""

    checkpoint_types = LEARNED_POLICY_TYPES


def checkpoint_line(text: str) -> int:
    return next(i for i, line in enumerate(dedent(text).splitlines(), 1) if "checkpoint:" in line)


def scenario_file(tmp_path: Path) -> Scenario:
    path = tmp_path / "faults.yaml"
    path.write_text(dedent(SCENARIO), encoding="utf-8")
    return parse_scenario(path.read_text(encoding="utf-8"), str(path))


def test_a_missing_checkpoint_names_the_scenario_line_before_the_run_starts(tmp_path: Path) -> None:
    scenario = scenario_file(tmp_path)
    with pytest.raises(ScenarioError) as error:
        compile_tree(scenario, CheckpointPolicies(H1))
    (diagnostic,) = error.value.errors
    assert diagnostic.mark.file.endswith("faults.yaml") and diagnostic.mark.line == checkpoint_line(SCENARIO)
    assert "does not exist" in str(diagnostic) and "pick_can" in str(diagnostic)
    assert str(error.value).startswith(f"{tmp_path / 'faults.yaml'}:{checkpoint_line(SCENARIO)}:")


def torch_zip(path: Path, payload: bytes = b"\x80\x02}q\x00.") -> None:
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("pick_can/data.pkl", payload)
        archive.writestr("pick_can/version", "3\n")


@pytest.mark.parametrize(
    ("content", "problem"),
    [
        (b"", "is empty"),
        (b"this is not a checkpoint at all", "not a PyTorch checkpoint"),
        (b"PK\x03\x04 truncated zip", "corrupt"),
    ],
)
def test_a_corrupt_checkpoint_is_a_clear_error(tmp_path: Path, content: bytes, problem: str) -> None:
    scenario = scenario_file(tmp_path)
    (tmp_path / "checkpoints").mkdir()
    (tmp_path / "checkpoints" / "pick_can.pt").write_bytes(content)
    with pytest.raises(ScenarioError) as error:
        compile_tree(scenario, CheckpointPolicies(H1))
    assert problem in str(error.value) and f":{checkpoint_line(SCENARIO)}:" in str(error.value)


def test_a_zip_checkpoint_with_a_bad_crc_is_corrupt(tmp_path: Path) -> None:
    scenario = scenario_file(tmp_path)
    (tmp_path / "checkpoints").mkdir()
    path = tmp_path / "checkpoints" / "pick_can.pt"
    torch_zip(path, b"\x80\x02}q\x00." * 50)
    data = bytearray(path.read_bytes())
    data[60] ^= 0xFF  # a flipped byte inside data.pkl's stored bytes
    path.write_bytes(bytes(data))
    with pytest.raises(ScenarioError, match="corrupt"):
        compile_tree(scenario, CheckpointPolicies(H1))


@pytest.mark.parametrize("kind", ["zip", "legacy", "safetensors"])
def test_well_formed_checkpoints_pass(tmp_path: Path, kind: str) -> None:
    scenario = scenario_file(tmp_path)
    (tmp_path / "checkpoints").mkdir()
    path = tmp_path / "checkpoints" / "pick_can.pt"
    if kind == "zip":
        torch_zip(path)
    elif kind == "legacy":
        path.write_bytes(b"\x80\x02\x8a\x0al\xfc\x9cF\xf9 j\xa8P\x19.rest of the pickle")
    else:
        header = b'{"w": {"dtype": "F32", "shape": [1], "data_offsets": [0, 4]}}'
        path.write_bytes(struct.pack("<Q", len(header)) + header + b"\x00" * 4)
    assert isinstance(compile_tree(scenario, CheckpointPolicies(H1)), CompiledTree)


def test_runs_without_learned_policies_need_no_checkpoint(harness: Harness) -> None:
    # the dry stand-ins (and the sim's stand-ins and experts) load nothing: no check, the run goes
    r = harness.run(SCENARIO, "  - {t: 1.0, intention: pointing_can, hold_s: 1.0}\n", duration_s=6)
    assert r.run_of("pick_can").result is not None


def test_the_checkpoint_error_comes_before_any_tick(tmp_path: Path, harness: Harness) -> None:
    script = harness.script(SCENARIO, "  - {t: 1.0, intention: pointing_can, hold_s: 1.0}\n", duration_s=3)
    log_path = tmp_path / "never.jsonl"

    def build(scenario: Scenario, policies: PolicyFactory) -> Tickable:
        return compile_tree(scenario, CheckpointPolicies(H1))

    with pytest.raises(ScenarioError, match="does not exist"):
        run_dry(script, log_path=log_path, build=build)
    assert not log_path.exists()


# ------------------------------------------------------------------------------ tick overruns


class LateClock(SimClock):
    """Simulated time in which the ticks of ``late`` take two periods of work."""

    def __init__(self, late: range, period: float) -> None:
        super().__init__()
        self.late, self.period, self.tick = late, period, -1

    def wait_until(self, deadline: float) -> None:
        super().wait_until(deadline)
        self.tick += 1
        if self.tick in self.late:
            self._now = deadline + 2 * self.period  # this tick's work ends after the next deadline


def overrun_run(harness: Harness, late: range) -> tuple[RunSummary, list[dict[str, Any]], RecordingBackend]:
    script = harness.script(SCENARIO, "  - {t: 1.0, intention: pointing_can, hold_s: 1.0}\n", duration_s=7)
    scenario = script.scenario
    tree = compile_tree(scenario, DryPolicies(H1))
    backend = RecordingBackend(H1, script, H1.idle_pose(initial_state(scenario).as_dict()), scenario.period_s)
    log_path = harness.root / f"overrun{len(late)}.jsonl"
    with TickLog(log_path) as log:
        loop = TickLoop(tree, backend, ScriptIntentionSource(script, list(scenario.intentions)),
                        LateClock(late, scenario.period_s), log)
        summary = loop.run(script.duration_s)
    return summary, read_log(log_path), backend


def test_overruns_are_logged_and_several_in_a_row_hold_until_a_tick_is_on_time(harness: Harness) -> None:
    plain, _, _ = overrun_run(harness, range(0))
    late = range(80, 90)  # ten late ticks during pick_can (started on tick 51)
    summary, log, backend = overrun_run(harness, late)
    assert [rec["tick"] for rec in log if rec["overrun"]] == list(late)
    assert summary.overruns == len(late)
    # the first MAX_CONSECUTIVE_OVERRUNS late ticks run as usual; every tick after that many late
    # ones in a row holds, the first on-time tick included (its predecessors were late)
    held = [rec["tick"] for rec in log if rec["command"] == "overrun"]
    assert held == list(range(late.start + MAX_CONSECUTIVE_OVERRUNS, late.stop + 1))
    onset = backend.measured[held[0]]
    for k in held:
        assert log[k]["hold"] and np.array_equal(backend.commands[k].q, onset)
        assert np.array_equal(backend.measured[k], onset)
    assert log[late.stop + 1]["command"] == "pick_can"  # on time again: the skill goes on
    # nothing advanced while held: pick_can ends later by the held ticks, and succeeds. Late ticks
    # that still tick the tree count the time that really passed: ticks 81 and 82 come two
    # periods after the late tick before them, so the skill is that much further along.
    pick = next(r for r in summary.runs if r.skill == "pick_can")
    plain_pick = next(r for r in plain.runs if r.skill == "pick_can")
    assert pick.result is not None and pick.result.value == "success"
    assert pick.end_tick is not None and plain_pick.end_tick is not None
    assert pick.end_tick - plain_pick.end_tick == len(held) - (MAX_CONSECUTIVE_OVERRUNS - 1)
    assert any("overruns in a row" in line for line in summary.faults)


def test_the_overrun_hold_threshold_is_a_parameter(harness: Harness) -> None:
    script = harness.script(SCENARIO, "", duration_s=2)
    scenario = script.scenario
    tree = compile_tree(scenario, DryPolicies(H1))
    backend = RecordingBackend(H1, script, H1.idle_pose({}), scenario.period_s)
    loop = TickLoop(tree, backend, ScriptIntentionSource(script, list(scenario.intentions)),
                    LateClock(range(10, 20), scenario.period_s), max_overruns=8)
    loop.run(script.duration_s)
    held = [k for k, c in enumerate(backend.commands) if c.source == "overrun"]
    assert held == list(range(18, 21))


# ------------------------------------------------------------------------------ simulator divergence


def _diverging_step(after_s: float) -> Callable[..., None]:
    from rhino_bt.sim.world import World

    step = World.step

    def diverging(self: World, n: int = 1) -> None:
        step(self, n)
        if self.data.time > after_s:
            self.data.qvel[0] = np.nan  # the physics blows up

    return diverging


def test_simulator_divergence_stops_the_run_with_a_clear_error() -> None:
    from rhino_bt.backends.mujoco_sim import SimulationDiverged
    from rhino_bt.dsl import load_script
    from rhino_bt.eval.rig import run_sim

    script = load_script(ROOT / "scenarios" / "scripts" / "dining_demo.yaml")
    with mock.patch("rhino_bt.sim.world.World.step", _diverging_step(1.0)), pytest.raises(SimulationDiverged) as error:
        run_sim(script, seconds=3.0)
    message = str(error.value)
    # MuJoCo resets a world whose state blew up, with a warning: the warning is what gives it away
    assert "diverged at t 1.0" in message and "bad qvel" in message and "the run stopped" in message


def test_simulator_divergence_exits_3_from_the_cli_without_a_traceback(capsys: pytest.CaptureFixture[str]) -> None:
    from rhino_bt.cli import main

    with mock.patch("rhino_bt.sim.world.World.step", _diverging_step(0.5)):
        status = main(["tick", "--sim", "--seconds", "2", "--quiet"])
    err = capsys.readouterr().err
    assert status == 3
    assert err.startswith("rhino-bt: error: the simulation diverged") and "Traceback" not in err
