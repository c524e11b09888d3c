"""``rhino-bt record intention`` and ``rhino-bt record motions``: labelled gestures, the robot's
reactions with their history, seeds kept apart."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rhino_bt.cli import main
from rhino_bt.datasets.format import MANIFEST, Manifest, open_episode


def test_a_minute_of_a_person_shows_many_intentions_labelled_per_frame(tmp_path: Path) -> None:
    args = ["record", "intention", "--scenario", "dining", "--people", "3", "--minutes", "1", "--seed", "2"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    manifest = Manifest.load(tmp_path / "a")
    assert [f.path for f in manifest.files] == ["episodes/person_03/part_000.h5"]
    with open_episode(tmp_path / "a" / manifest.files[0].path) as episode:
        meta = episode.meta
        labels, valid = episode["label"], episode["observation.human.valid"]
        occupancy, features = episode["observation.occupancy"], episode["observation.human.features"]
        state = episode["observation.state"]
    assert meta.frames == 1800  # one minute at 30 Hz
    head = [meta.joint_names.index(name) for name in ("head_yaw_joint", "head_pitch_joint")]
    arms = [k for k in range(len(meta.joint_names)) if k not in head]
    empty = meta.occupancy_variables.index("left"), meta.occupancy_variables.index("right")
    holds = (occupancy[:, empty[0]] != 0) | (occupancy[:, empty[1]] != 0)  # value 0: "empty"
    rest = state[~holds][:, arms]
    assert np.ptp(rest, axis=0).max() == 0.0  # arms that hold nothing stand at the idle pose
    carried = np.abs(state[holds][:, arms] - rest[0]).max(axis=1) > 0.05
    assert carried.any() and not carried.all()  # a holding arm at rest, or over the table
    assert np.ptp(state[:, head[0]]) > 0.5 and state[:, head[1]].min() < 0.5  # the head looks about, up to the face
    shown = {meta.classes[i] for i in np.unique(labels)}
    assert "idle" in shown and len(shown) >= 6  # idle and many gestures in one minute
    assert 0.9 < float(valid.mean()) < 1.0  # the tracker drops a few frames
    assert np.all(features[~valid] == 0.0)  # a dropped frame carries no features
    for column, values in enumerate(meta.occupancy_values):
        assert occupancy[:, column].max() < len(values)  # every occupancy is a value of its variable
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    assert (tmp_path / "b" / MANIFEST).read_bytes() == (tmp_path / "a" / MANIFEST).read_bytes()  # seeded


def test_people_above_the_line_are_recorded_for_evaluation_only(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = ["record", "intention", "--scenario", "dining", "--minutes", "1", "--out", str(tmp_path / "x")]
    assert main([*base, "--people", "48-51"]) == 2
    assert "50 is at or above 50" in capsys.readouterr().err  # the first across the line
    assert main([*base, "--people", "49", "--eval"]) == 2
    assert "49 is below 50" in capsys.readouterr().err


def test_a_motion_episode_has_the_gestures_history_then_the_robots_reaction(tmp_path: Path) -> None:
    args = ["record", "motions", "--scenario", "dining", "--skill", "wave", "--episodes", "1", "--out", str(tmp_path)]
    assert main(args) == 0
    (entry,) = Manifest.load(tmp_path).files
    with open_episode(tmp_path / entry.path) as episode:
        meta = episode.meta
        action = episode["action"]
    start = meta.extra["motion_start"]
    assert start == 30 and meta.frames > start + 60  # 30 frames of history, then seconds of waving
    assert meta.outcome == "success"
    history = np.ptp(action[:start], axis=0).max()
    reaction = np.ptp(action[start:], axis=0).max()
    assert history < 1e-3 < 0.3 < reaction  # the robot is still during the history, then it waves
