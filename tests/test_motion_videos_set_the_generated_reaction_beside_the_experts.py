"""The motion videos: three captioned columns (the person from the head camera, the expert's reaction,
the generated one) a frame per tick of the longer run, the shorter run's last frame held; one MP4
per motion from the scenario's motion checkpoint; an unknown motion is refused by name."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from conftest import require_opengl

from rhino_bt.errors import RhinoError
from rhino_bt.eval.motion_video import VIEW, compose, motion_videos
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.policies.diffusion import MotionDiffusion, MotionNormalisation, cpu_config
from rhino_bt.policies.diffusion.storage import human_dim, motion_inputs, save_motion_model
from rhino_bt.robots.h1 import H1

torch.set_num_threads(1)

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _runs(n: int, value: int) -> list[np.ndarray]:
    return [np.full((VIEW[1], 2 * VIEW[0], 3), value + k, np.uint8) for k in range(n)]


def test_the_columns_are_the_person_the_expert_and_the_generated_reaction() -> None:
    expert, generated = _runs(5, 10), _runs(3, 100)
    frames = compose(expert, generated, "wave", 30.0)
    assert len(frames) == 5  # the longer run's length
    w = VIEW[0]
    body = frames[4][30:30 + VIEW[1]]  # below the caption band
    assert body.shape == (VIEW[1], 3 * w, 3)
    assert (body[:, :w] == 14).all() and (body[:, w:2 * w] == 14).all()  # the expert's head camera and overview
    assert (body[:, 2 * w:] == 102).all()  # the generated run's last frame, held
    with pytest.raises(ValueError):
        compose([], generated, "wave", 30.0)


def test_one_video_per_motion_from_the_scenarios_motion_model(tmp_path: Path) -> None:
    require_opengl()
    scenario = resolve_scenario("dining")
    inputs = motion_inputs(scenario, H1)
    c = cpu_config(human_dim(inputs.occupancy_dim), len(inputs.joints), inputs.occupancy_dim, len(inputs.classes),
                   dim_model=32, n_heads=4, n_layers=1, dim_feedforward=32, sampling_steps=3)
    model = MotionDiffusion(c, MotionNormalisation.identity(c.human_dim, c.robot_dim))
    save_motion_model(tmp_path / "motion.safetensors", model, c, model.normalisation, {}, inputs)
    (tmp_path / "scenarios").mkdir()
    text = (SCENARIOS / "dining.yaml").read_text().replace("../models/checkpoints/dining/motion.safetensors",
                                                         str(tmp_path / "motion.safetensors"))
    (tmp_path / "scenarios" / "dining.yaml").write_text(text)
    out = tmp_path / "videos"
    written = motion_videos(str(tmp_path / "scenarios" / "dining.yaml"), out, motions=["wave"])
    assert written == [out / "wave.mp4"]
    video = cv2.VideoCapture(str(written[0]))
    assert int(video.get(cv2.CAP_PROP_FRAME_WIDTH)) == 3 * VIEW[0]
    assert int(video.get(cv2.CAP_PROP_FRAME_COUNT)) > 60  # the gesture's seconds, a frame per tick
    with pytest.raises(RhinoError, match="not a motion"):
        motion_videos("dining", out, motions=["pick_can"])
