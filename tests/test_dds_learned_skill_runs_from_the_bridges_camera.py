"""A learned skill runs on the robot's path: ACT over DDS, from the head camera sim-bridge publishes.

``sim-bridge --camera`` renders its head view and publishes it on ``rt/rhino/head_camera``;
``tick --robot h1 --policies learned`` builds the scenario's ACT for pick_can (every other skill
the timed stand-ins) and reads the view through the DDS camera adapter. The checkpoint is an
untrained ACT of the real layout (13 joints, the default head view): only the plumbing is tested
here, not the skill's success (an untrained success head stays below the threshold, so the skill
runs until the run ends). The fast half (the message, the adapter's newest and stale frames) is
tests/test_dds_camera_views_reach_the_policy.py.

Slow (the bridge renders in real time for the run's 6 s, plus the start of both processes):
``python -m pytest -m slow tests/test_dds_learned_skill_runs_from_the_bridges_camera.py``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import DDS_INSTALL, import_or_missing, require_opengl

import_or_missing("cyclonedds", DDS_INSTALL)

from test_dds_camera_views_reach_the_policy import act_scenario  # noqa: E402
from test_dds_loopback import CLI, isolated, start_bridge, stop_bridge  # noqa: E402

from rhino_bt.normalisation import Normalisation  # noqa: E402
from rhino_bt.policies.act.configuration import cpu_config  # noqa: E402
from rhino_bt.policies.act.modeling import ACTPolicy  # noqa: E402
from rhino_bt.policies.act.storage import ACTNormalisation, save_act  # noqa: E402
from rhino_bt.policies.joints import skill_joints  # noqa: E402
from rhino_bt.robots.h1 import PROFILES  # noqa: E402
from rhino_bt.runtime.log import read_log  # noqa: E402
from rhino_bt.scenario import Arm, Skill  # noqa: E402
from rhino_bt.signals import CameraSpec  # noqa: E402

H1 = PROFILES["h1"]


def untrained_pick_can(path: Path) -> None:
    """An untrained ACT for pick_can of the real layout, its actions kept near the idle pose."""
    joints = skill_joints(H1, Skill("pick_can", arm=Arm.RIGHT))
    idle = H1.idle_pose({})[[H1.joint_names.index(j) for j in joints]]
    torch.manual_seed(0)
    model = ACTPolicy(cpu_config(len(joints), len(joints)))
    # a small action spread: the untrained outputs stay within about 0.1 rad of the idle pose
    norm = ACTNormalisation(Normalisation(idle, np.ones(len(joints))), Normalisation(idle, np.full(len(joints), 0.05)))
    save_act(path, model, norm, skill="pick_can", state_joints=joints, action_joints=joints,
             training={"what": "untrained, for the DDS plumbing test"}, views=(CameraSpec(),))


@pytest.mark.slow
def test_pick_can_runs_its_act_over_dds_from_the_bridges_head_camera(tmp_path: Path) -> None:
    require_opengl()
    scenario = act_scenario(tmp_path)
    untrained_pick_can(tmp_path / "models" / "checkpoints" / "dining" / "pick_can.safetensors")
    script = scenario.parent / "pick.yaml"
    script.write_text("scenario: dining.yaml\nduration_s: 6\ntimeline:\n"
                      "  - {t: 0.5, intention: pointing_can, hold_s: 1.5}\n")
    log, summary, bridge_log = tmp_path / "ticks.jsonl", tmp_path / "summary.json", tmp_path / "bridge.log"
    result = isolated(
        start_bridge(25, bridge_log, f"--script {script} --camera")
        + f"OMP_NUM_THREADS=1 {CLI} tick {script} --robot h1 --iface lo --domain 25 --policies learned "
        f"--intention oracle --log {log} --json {summary}\nSTATUS=$?\n"
        + stop_bridge()
        + "exit $STATUS\n",
        timeout=240,
    )
    bridge = bridge_log.read_text() if bridge_log.exists() else ""
    said = result.stdout + result.stderr + "\n--- bridge:\n" + bridge
    assert result.returncode == 0, said
    assert "policies: learned: pick_can (act)" in result.stderr, said
    rows = list(read_log(log))
    acting = [r for r in rows if r["skill"] == "pick_can"]
    # pick_can ran its ACT a tick at a time from about t 0.7 s to the end: images came every tick
    assert len(acting) > 90, said
    assert {r["phase"] for r in acting} == {"act"}, said
    assert all(r["progress"] is not None and 0.0 <= float(str(r["progress"])) <= 1.0 for r in acting), said
    faults = json.loads(summary.read_text())["faults"]
    assert not [f for f in faults if "policy fault" in f], said
    assert "camera view this tick" not in result.stderr, said  # no view missing ...
    assert "frames of that view are refused" not in result.stderr, said  # ... and none refused
    assert " camera frame(s) (" in bridge, said
    frames = int(result.stderr.split("h1 over DDS: camera: ")[1].split(" ")[0])
    assert frames > 0.5 * 30 * 6, said  # the bridge's 30 Hz, less what a loaded machine makes it skip
