"""``rhino-bt train skills`` writes each skill's ACT where its scenario says, resumable; the tree
runs it with ``--policies learned`` from the head camera and the joints alone; a missing
checkpoint is an error at its scenario line before the run."""

from __future__ import annotations

import json
import re
import shutil
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from rhino_bt.checkpoint import load_checkpoint
from rhino_bt.cli import main
from rhino_bt.datasets.format import EPISODES, EpisodeMeta, FileEntry, Manifest, split_of, write_episode
from rhino_bt.learn.run import curve_path, resume_path
from rhino_bt.learn.skill_frames import SkillFrames
from rhino_bt.policies.act.storage import load_act
from rhino_bt.policies.joints import skill_joints
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.scenario import Arm, Skill
from rhino_bt.signals import CameraSpec

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
MODELS = SCENARIOS.parent / "models"
H1 = PROFILES["h1"]


def test_a_skill_sees_and_drives_its_arm_its_hand_and_the_head() -> None:
    right = skill_joints(H1, Skill("pick_can", arm=Arm.RIGHT))
    assert len(right) == 13 and right[:5] == tuple(H1.joint_names[5:10]) and right[-2:] == ("head_yaw_joint",
                                                                                         "head_pitch_joint")
    assert all(not j.startswith(("left", "L_")) for j in right)
    assert len(skill_joints(H1, Skill("stamp", arm=Arm.DUAL))) == 24
    with pytest.raises(ValueError, match="moves no arm"):
        skill_joints(H1, Skill("wave", arm=Arm.NONE))


def _recording(directory: Path, episodes: int = 6, frames: int = 40) -> Path:
    """A small skills recording of pick_can: the right arm moving, the image brightening with it."""
    view = CameraSpec()
    manifest = Manifest("skills", "dining", "", "test", {"what": "skills"})
    rng = np.random.default_rng(0)
    for i in range(episodes):
        person = 45 if i % 3 == 0 else i  # every third episode a validation person's
        layout = 100 + i
        t = np.linspace(0.0, 1.0, frames, dtype=np.float32)[:, None]
        state = np.tile(H1.idle_pose({}).astype(np.float32), (frames, 1))
        state[:, 5:10] += t * np.array([0.5, -0.2, 0.1, -0.6, 0.3], np.float32) + rng.normal(0, 0.01, (1, 5))
        action = np.concatenate([state[1:], state[-1:]])
        images = np.zeros((frames, view.height, view.width, 3), np.uint8) + (t[:, :, None, None] * 200).astype(np.uint8)
        success = np.zeros(frames, np.uint8)
        success[-10:] = 1
        meta = EpisodeMeta(kind="skill", scenario="dining", index=i, layout=layout, person=person, ood=False, perturb=0,
                           fps=30.0, frames=frames, skill="pick_can", outcome="success", success=True,
                           joint_names=tuple(H1.joint_names), views={"head": asdict(view)})
        path = f"{EPISODES}/pick_can/ep_{i:06d}.h5"
        digest = write_episode(directory / path, meta, {
            "timestamp": np.arange(frames, dtype=np.float32) / 30, "frame_index": np.arange(frames, dtype=np.int32),
            "observation.state": state, "observation.velocity": np.zeros_like(state), "action": action,
            "action.hold": np.zeros(frames, bool), "observation.images.head": images, "success": success,
        })
        manifest.files.append(FileEntry(path, digest, frames, split_of(layout, person), layout, person, False,
                                        "pick_can", "success"))
    manifest.save(directory)
    return directory


def _scenario_with_one_act_skill(tmp_path: Path) -> Path:
    """dining.yaml with pick_can's ACT and every other skill's expert; its models beside it."""
    text = (SCENARIOS / "dining.yaml").read_text()
    others = r"policy: \{type: act, checkpoint: \.\./models/checkpoints/dining/(?!pick_can\.)[a-z_]+\.safetensors\}"
    text = re.sub(others, "policy: {type: scripted}", text)
    folder = tmp_path / "scenarios"
    folder.mkdir()
    (folder / "dining.yaml").write_text(text)
    (tmp_path / "models" / "checkpoints" / "dining").mkdir(parents=True)
    shutil.copy(MODELS / "checkpoints" / "dining" / "intention.safetensors",
                tmp_path / "models" / "checkpoints" / "dining" / "intention.safetensors")
    return folder / "dining.yaml"


def test_frames_are_the_skills_chunks_padded_past_each_episodes_end(tmp_path: Path) -> None:
    data = _recording(tmp_path / "data")
    joints = skill_joints(H1, Skill("pick_can", arm=Arm.RIGHT))
    train = SkillFrames.load(data, "pick_can", joints, ("train",))
    assert train.episodes == 4 and len(train) == 160 and train.state.shape == (160, 13)
    assert train.images["head"].shape == (160, 120, 160, 3) and train.specs == (CameraSpec(),)
    steps, pad = train.chunks(np.array([0, 35]), 10)
    assert steps[0].tolist() == list(range(10)) and not pad[0].any()
    assert steps[1].tolist() == [35, 36, 37, 38, 39, 39, 39, 39, 39, 39]  # the episode ends at frame 40
    assert pad[1].tolist() == [False] * 5 + [True] * 5


def test_training_writes_the_scenarios_checkpoint_and_the_tree_runs_it(tmp_path: Path,
                                                                        capsys: pytest.CaptureFixture[str]) -> None:
    data = _recording(tmp_path / "data")
    scenario = _scenario_with_one_act_skill(tmp_path)
    out = tmp_path / "models" / "checkpoints" / "dining" / "pick_can.safetensors"
    args = ["train", "skills", "--scenario", str(scenario), "--skill", "pick_can", "--data", str(data),
            "--stride", "4", "--batch-size", "16", "--threads", "1"]
    assert main([*args, "--epochs", "2", "--max-minutes", "0"]) == 0  # stops after epoch 1
    assert out.is_file() and curve_path(out).is_file()
    assert [h["epoch"] for h in load_checkpoint(resume_path(out), "act-training").document("history")] == [1]
    assert main([*args, "--epochs", "2"]) == 0  # goes on: epoch 2
    assert [h["epoch"] for h in load_checkpoint(resume_path(out), "act-training").document("history")] == [1, 2]
    loaded = load_act(out, skill="pick_can")
    assert loaded.views == (CameraSpec(),) and len(loaded.action_joints) == 13
    capsys.readouterr()

    script = tmp_path / "scenarios" / "pick.yaml"
    script.write_text("scenario: dining.yaml\nduration_s: 4\ntimeline:\n  - {t: 0.5, intention: pointing_can, "
                      "hold_s: 1.5}\n")
    log = tmp_path / "run.jsonl"
    assert main(["tick", str(script), "--sim", "--policies", "learned", "--intention", "oracle", "--log", str(log),
                 "--quiet"]) in (0, 1)
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    acting = [r for r in rows if r["skill"] == "pick_can"]
    assert len(acting) > 30  # the learned pick_can ran, a tick at a time, from the head camera
    assert {r["phase"] for r in acting} == {"act"}
    assert all(r["progress"] is not None and 0.0 <= r["progress"] <= 1.0 for r in acting)  # the success head


def test_learned_policies_without_their_checkpoints_stop_at_the_scenario_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = _scenario_with_one_act_skill(tmp_path)
    script = tmp_path / "scenarios" / "pick.yaml"
    script.write_text("scenario: dining.yaml\nduration_s: 2\ntimeline: []\n")
    assert main(["tick", str(script), "--sim", "--policies", "learned", "--intention", "oracle"]) == 2
    err = capsys.readouterr().err
    line = next(n for n, text in enumerate(scenario.read_text().splitlines(), 1) if "pick_can.safetensors" in text)
    assert f"dining.yaml:{line}" in err and "does not exist" in err
