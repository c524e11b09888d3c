"""The safety hold in the MuJoCo simulation (rule 10): a human hand reaches for the moving right
arm during pick_can; while unsafe the actuators' targets are the measured pose at the onset,
unchanged to the last bit (no drift), and pick_can resumes and succeeds afterwards, later by
exactly the paused ticks."""

from __future__ import annotations

from pathlib import Path
from typing import Any
from unittest import mock

import numpy as np

from rhino_bt.backends.mujoco_sim import MujocoSimBackend
from rhino_bt.dsl import parse_script
from rhino_bt.eval.rig import SimOptions, run_sim
from rhino_bt.robots.h1 import H1
from rhino_bt.runtime.log import read_log
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.signals import Command, Observation

ROOT = Path(__file__).resolve().parent.parent


def sim_run(tmp_path: Path, events: str) -> tuple[RunSummary, list[dict[str, Any]], np.ndarray, np.ndarray]:
    """Run pick_can in the dining world; returns the summary, the log, ctrl and measured q per tick."""
    text = (
        f"scenario: {ROOT / 'scenarios' / 'dining.yaml'}\nduration_s: 11\ntimeline:\n"
        "  - {t: 1.0, intention: pointing_can, hold_s: 1.0}\n" + events
    )
    script = parse_script(text, str(tmp_path / "script.yaml"), tmp_path)
    ctrl: list[np.ndarray] = []
    measured: list[np.ndarray] = []
    write, read = MujocoSimBackend.write, MujocoSimBackend.read

    def recording_write(self: MujocoSimBackend, command: Command) -> None:
        write(self, command)
        ctrl.append(self.world.data.ctrl[self.world.robot.actuator_ids].copy())

    def recording_read(self: MujocoSimBackend, t: float) -> Observation:
        observation = read(self, t)
        measured.append(observation.robot.q.copy())
        return observation

    log_path = tmp_path / f"log{len(events)}.jsonl"
    with mock.patch.object(MujocoSimBackend, "write", recording_write), mock.patch.object(
        MujocoSimBackend, "read", recording_read
    ):
        # the reach stand-in: its progress is the clock's, so the pause shifts its end exactly
        summary = run_sim(script, log_path=log_path, options=SimOptions(policies="standin", intention="oracle"))
    return summary, read_log(log_path), np.array(ctrl), np.array(measured)


def test_sim_hold_keeps_the_onset_pose_without_drift_and_the_skill_resumes(tmp_path: Path) -> None:
    plain, _, _, _ = sim_run(tmp_path, "")
    summary, log, ctrl, measured = sim_run(tmp_path, "  - {t: 3.0, hand_near_s: 1.5}\n")
    paused = [r["tick"] for r in log if r["paused"]]
    assert paused, "the hand never came inside the safety distance"
    first, last = paused[0], paused[-1]
    assert paused == list(range(first, last + 1))  # one pause
    pick = next(r for r in summary.runs if r.skill == "pick_can")
    assert pick.start_tick < first and pick.end_tick is not None and pick.end_tick > last  # during the skill
    # the onset tick: the supervisor's FK pair is on the right arm, the hold is the measured pose
    onset = log[first]
    assert onset["unsafe"] and onset["min_dist_m"] < 0.10 and onset["nearest_pair"][0].startswith("right_kp_")
    for k in range(first, last + 1):
        assert log[k]["command"] == "safety" and log[k]["hold"] and log[k]["filter"] == "passed"
        assert np.array_equal(ctrl[k], ctrl[first])  # no drift, bit for bit
    assert np.allclose(ctrl[first], H1.clamp(measured[first]), atol=0.0)
    # nothing advanced: pick_can ends later by the paused ticks, and succeeds
    plain_pick = next(r for r in plain.runs if r.skill == "pick_can")
    assert plain_pick.end_tick is not None
    assert pick.start_tick == plain_pick.start_tick
    assert pick.end_tick - plain_pick.end_tick == len(paused)
    assert pick.result is not None and pick.result.value == "success"
    assert summary.final == {"left": "empty", "right": "can"}
