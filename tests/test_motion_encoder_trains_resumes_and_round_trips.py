"""The evaluation's motion encoder: ``rhino-bt train motion-encoder`` learns to tell the gestures
of a small motions recording apart from the robot's 10-frame clips, writes the encoder, its curve
and a resume file, goes on after a stop and refuses another configuration in the same place; the
file reads back to the same latents, and a missing or foreign one is an error naming the command
that trains it."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
import torch

from rhino_bt.checkpoint import CheckpointError, save_checkpoint
from rhino_bt.cli import main
from rhino_bt.errors import RhinoError
from rhino_bt.eval.motion_encoder import KIND, MotionEncoder, encode, load_motion_encoder
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.learn.motion_encoder import EncoderTrainingConfig, clips_of, train_motion_encoder
from rhino_bt.learn.motion_frames import MotionFrames
from rhino_bt.learn.run import curve_path, resume_path
from rhino_bt.robots.h1 import PROFILES

torch.set_num_threads(1)

DINING = resolve_scenario("dining")
FAST = EncoderTrainingConfig(epochs=2, batch_size=32, warmup_steps=2, lr=3e-3)
TINY = {"hidden": 16, "latent_dim": 8}


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two waves and two handshakes; seed 0 puts the first wave's person (46) in the validation split."""
    out = tmp_path_factory.mktemp("motions") / "data"
    assert main(["record", "motions", "--scenario", "dining", "--skill", "wave", "--skill", "shake_hands",
                 "--episodes", "2", "--seed", "0", "--out", str(out)]) == 0
    return out


def _train(recording: Path, out: Path, **kwargs: object) -> list[dict[str, float]]:
    options: dict[str, object] = {"training": FAST, "config_changes": TINY, "threads": 1, "stream": io.StringIO()}
    options.update(kwargs)
    return train_motion_encoder(DINING, recording, out, **options)  # type: ignore[arg-type]


def test_the_encoder_learns_to_tell_the_gestures_apart_from_the_robots_clips(recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "encoder.safetensors"
    history = _train(recording, out, training=EncoderTrainingConfig(epochs=4, batch_size=32, warmup_steps=2, lr=3e-3))
    frames = MotionFrames.load(recording, DINING, PROFILES["h1"], ("train",))
    clips, labels = clips_of(frames)
    assert clips.shape[1:] == (10, 22) and set(labels) == {list(DINING.intentions).index("waving"),
                                                           list(DINING.intentions).index("shaking_hand")}
    _, future = frames.window_frames(frames.ends)
    assert np.array_equal(clips, frames.robot[future])  # the real targets of the motion model's windows
    loaded = load_motion_encoder(out)
    latents, recognised = encode(loaded.model, clips)
    assert latents.shape == (len(clips), 8)
    shares = np.bincount(labels) / len(labels)
    assert (recognised == labels).mean() > max(shares) + 0.1  # better than always the commoner gesture
    assert history[-1]["train_loss"] < history[0]["train_loss"]


def test_training_goes_on_after_a_stop_and_refuses_another_config(recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "encoder.safetensors"
    first = _train(recording, out, max_minutes=0)  # stops after epoch 1 of 2
    assert [h["epoch"] for h in first] == [1]
    assert out.is_file() and curve_path(out).is_file() and resume_path(out).is_file()
    stream = io.StringIO()
    history = _train(recording, out, stream=stream)
    assert "resuming after epoch 1 of 2" in stream.getvalue()
    assert [h["epoch"] for h in history] == [1, 2] and history[0] == first[0]
    saved = out.read_bytes()
    assert _train(recording, out) == history and out.read_bytes() == saved  # finished: nothing trained again
    loaded = load_motion_encoder(out)
    assert loaded.training["history"] == history  # the file is the last epoch's (a fixed schedule)
    assert loaded.training["clips"]["validation"] > 0
    with pytest.raises(RhinoError, match="another config"):
        _train(recording, out, config_changes={**TINY, "latent_dim": 4})
    with pytest.raises(RhinoError, match="another training"):
        _train(recording, out, training=EncoderTrainingConfig(epochs=3, batch_size=32, warmup_steps=2))


def test_an_encoder_file_reads_back_to_the_same_latents_and_a_bad_one_says_how_to_train_it(
    recording: Path, tmp_path: Path
) -> None:
    out = tmp_path / "encoder.safetensors"
    _train(recording, out, training=EncoderTrainingConfig(epochs=1, batch_size=32, warmup_steps=2))
    loaded = load_motion_encoder(out)
    assert not loaded.model.training
    assert loaded.inputs.classes == tuple(DINING.intentions) and loaded.config.robot_dim == 22
    again = MotionEncoder(loaded.config, loaded.model.normalisation)
    again.load_state_dict(loaded.model.state_dict())
    clips = torch.as_tensor(np.random.default_rng(0).normal(size=(5, 10, 22)), dtype=torch.float32)
    assert np.array_equal(encode(again, clips)[0], encode(loaded.model, clips)[0])
    clips = clips_of(MotionFrames.load(recording, DINING, PROFILES["h1"], ("train",)))[0].astype(np.float64)
    norm = loaded.model.normalisation  # its own, of the train split's clips: the joints and their velocities
    assert np.allclose(norm.joints.mean, clips.reshape(-1, 22).mean(0), rtol=1e-5, atol=1e-7)
    velocity_std = np.maximum(np.diff(clips, axis=1).reshape(-1, 22).std(0), 1e-3)
    assert np.allclose(norm.velocity.std, velocity_std, rtol=1e-5) and velocity_std.min() == 1e-3
    with pytest.raises(CheckpointError, match="rhino-bt train motion-encoder"):
        load_motion_encoder(tmp_path / "missing.safetensors")
    other = tmp_path / "other.safetensors"
    save_checkpoint(other, "motion-diffusion", {"x": torch.zeros(1)}, {})
    with pytest.raises(CheckpointError, match="expected 'motion-encoder'"):
        load_motion_encoder(other)
    bent = tmp_path / "bent.safetensors"
    save_checkpoint(bent, KIND, dict(loaded.model.state_dict()), {
        "config": {**loaded.config.to_dict(), "kernel": 2}, "normalisation": loaded.model.normalisation.to_dict(),
        "inputs": loaded.inputs.to_dict()})
    with pytest.raises(CheckpointError, match=r"kernel must be odd.*rhino-bt train motion-encoder"):
        load_motion_encoder(bent)


def test_the_command_line_trains_the_encoder_and_asks_for_what_it_needs(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "e.safetensors"
    base = ["train", "motion-encoder", "--scenario", "dining", "--data", str(recording), "--threads", "1"]
    assert main([*base, "--out", str(out), "--epochs", "1", "--batch-size", "64"]) == 0
    assert "validation accuracy" in capsys.readouterr().out
    assert load_motion_encoder(out).training["training"]["batch_size"] == 64
    assert main(base) == 2
    assert "--out FILE" in capsys.readouterr().err
