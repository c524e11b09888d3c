"""The interactive-motion model's data and training on a small motions recording: the windows are
the history up to a frame and the commanded joints after it, classed by the gesture shown, of one
split each; ``rhino-bt train motions`` writes a model, its curve and a resume file, goes on after a
stop and refuses another configuration in the same place; a model file reads back bit for bit and
a broken one is a CheckpointError; the paper's baselines train."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
import torch

from rhino_bt.checkpoint import CheckpointError, save_checkpoint
from rhino_bt.cli import main
from rhino_bt.datasets.format import Manifest, open_episode
from rhino_bt.errors import RhinoError
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.learn.motion_frames import MotionFrames
from rhino_bt.learn.motions import MotionTrainingConfig, model_config, train_motions
from rhino_bt.learn.run import curve_path, resume_path
from rhino_bt.policies.diffusion.modeling import MotionDiffusion
from rhino_bt.policies.diffusion.storage import KIND, load_motion_model, motion_inputs, motion_joints, save_motion_model
from rhino_bt.robots.h1 import PROFILES

torch.set_num_threads(1)

DINING = resolve_scenario("dining")
H1 = PROFILES["h1"]
TINY = {"dim_model": 16, "n_heads": 2, "n_layers": 1, "dim_feedforward": 32, "diffusion_steps": 20,
        "sampling_steps": 5}
"""A model small enough to train in a blink (the sizes are the configuration's fields)."""
FAST = MotionTrainingConfig(epochs=2, batch_size=32, stride=8, warmup_steps=2)


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two waves and two handshakes; seed 0 puts the first wave's person (46) in the validation split."""
    out = tmp_path_factory.mktemp("motions") / "data"
    assert main(["record", "motions", "--scenario", "dining", "--skill", "wave", "--skill", "shake_hands",
                 "--episodes", "2", "--seed", "0", "--out", str(out)]) == 0
    return out


def _frames(recording: Path, split: str) -> MotionFrames:
    return MotionFrames.load(recording, DINING, H1, (split,))


def _train(recording: Path, out: Path, **kwargs: object) -> list[dict[str, float]]:
    options: dict[str, object] = {"training": FAST, "config_changes": TINY, "threads": 1, "stream": io.StringIO()}
    options.update(kwargs)
    return train_motions(DINING, recording, out, **options)  # type: ignore[arg-type]


def test_a_window_is_the_history_up_to_its_end_and_the_commanded_joints_after_it(recording: Path) -> None:
    frames = _frames(recording, "train")
    norm = frames.fit_normalisation()
    batch = frames.window(frames.ends, norm)
    w = len(frames.ends)
    assert batch.human is not None and batch.human.shape == (w, 30, 48 + 1 + 5)  # features, flag, one-hot
    assert batch.robot.shape == (w, 30, 22) and batch.future.shape == (w, 10, 22)  # arms 2 x 5, hands 2 x 6
    assert batch.occupancy.shape == (w, 5) and batch.intention.shape == (w,)
    ends = torch.as_tensor(frames.ends)
    assert torch.equal(batch.robot[:, -1], torch.as_tensor(frames.robot)[ends])  # the history ends at the end
    assert torch.equal(batch.future[:, 0], torch.as_tensor(frames.robot)[ends + 1])  # the target is what follows
    past, future = frames.window_frames(frames.ends)
    assert np.all(frames.episode[past[:, 0]] == frames.episode[future[:, -1]])  # never across episodes
    starts = np.flatnonzero(np.diff(frames.episode, prepend=-1))
    firsts = frames.ends[np.flatnonzero(np.diff(frames.episode[frames.ends], prepend=-1))]
    assert list(firsts - starts) == [29, 29, 29]  # from motion_start - 1: the gesture before the reaction
    lasts = np.append(starts[1:], len(frames)) - 1
    assert list(future[np.append(np.flatnonzero(np.diff(frames.episode[frames.ends])), w - 1), -1]) == list(lasts)
    joints = motion_joints(H1)
    assert joints == H1.joint_names[:22] and "head_yaw_joint" not in joints  # profile order, no head
    with open_episode(recording / frames.paths[0]) as episode:
        action = episode["action"][:, [episode.meta.joint_names.index(j) for j in joints]]
        occupancy = episode["observation.occupancy"]
    assert np.array_equal(frames.robot[:len(action)], action)  # the targets, not the measured joints
    human = batch.human.numpy()
    assert np.all(human[..., 49:].sum(-1) == 2)  # one value of each of the two variables
    assert np.array_equal(human[0, :, 49:][:, [0, 2]], np.ones((30, 2))) and occupancy[0].tolist() == [0, 0]
    unseen = np.flatnonzero(~frames.valid[past.reshape(-1)])
    assert len(unseen)  # the tracker dropped a frame: its features are the training mean, its flag 0
    rows = human.reshape(-1, human.shape[-1])[unseen]
    assert np.array_equal(rows[:, :48], np.broadcast_to(norm.human.mean[:48], (len(unseen), 48)))
    assert np.all(rows[:, 48] == 0) and np.all(human.reshape(-1, 54)[:, 48][frames.valid[past.reshape(-1)]] == 1)


def test_a_windows_class_is_its_gestures_index_in_the_scenarios_intentions(recording: Path) -> None:
    frames = _frames(recording, "train")
    assert frames.inputs.classes == tuple(DINING.intentions) and frames.n_classes == len(DINING.intentions)
    for number, path in enumerate(frames.paths):
        with open_episode(recording / path) as episode:
            gesture = episode.meta.extra["gesture"]
        mine = frames.ends[frames.episode[frames.ends] == number]
        assert set(frames.intention[mine]) == {list(DINING.intentions).index(gesture)}
    assert set(frames.intention[frames.ends]) == {list(DINING.intentions).index(g) for g in ("waving", "shaking_hand")}


def test_the_train_and_validation_windows_come_from_their_own_splits(recording: Path) -> None:
    train, val = _frames(recording, "train"), _frames(recording, "validation")
    split = Manifest.load(recording).split
    assert sorted(train.paths) == sorted(split["train"]) and sorted(val.paths) == sorted(split["validation"])
    assert not set(train.paths) & set(val.paths) and val.paths == ("episodes/wave/ep_000000.h5",)
    norm = train.fit_normalisation()
    assert np.allclose(norm.robot.mean, train.robot.mean(0)) and not np.allclose(norm.robot.mean, val.robot.mean(0))
    assert np.array_equal(norm.human.std[48:], np.ones(6))  # flag and one-hot read as they are


def test_a_recording_of_another_scenario_is_refused_naming_its_own(recording: Path) -> None:
    with pytest.raises(RhinoError, match=r"recorded in scenario 'dining'.*--scenario dining"):
        MotionFrames.load(recording, resolve_scenario("office"), H1, ("train",))


def test_training_writes_the_model_and_its_curve_goes_on_after_a_stop_and_refuses_another_config(
    recording: Path, tmp_path: Path
) -> None:
    out = tmp_path / "motion.safetensors"
    first = _train(recording, out, max_minutes=0)  # stops after epoch 1 of 2
    assert [h["epoch"] for h in first] == [1]
    assert out.is_file() and curve_path(out).is_file() and resume_path(out).is_file()
    stream = io.StringIO()
    history = _train(recording, out, stream=stream)  # goes on: epoch 2 only
    assert "resuming after epoch 1 of 2" in stream.getvalue()
    assert [h["epoch"] for h in history] == [1, 2] and history[0] == first[0]
    saved = out.read_bytes()
    again = _train(recording, out)  # finished: nothing is trained again
    assert again == history and out.read_bytes() == saved
    loaded = load_motion_model(out)
    best = min(history, key=lambda h: h["val_loss"])
    assert loaded.training["history"][-1]["epoch"] == best["epoch"] and loaded.training["variant"] == "full"
    with pytest.raises(RhinoError, match="another config"):
        _train(recording, out, config_changes={**TINY, "dim_model": 32})
    with pytest.raises(RhinoError, match="another training"):
        _train(recording, out, training=MotionTrainingConfig(epochs=3, batch_size=32, stride=8, warmup_steps=2))


def test_the_command_line_trains_motions_and_refuses_what_is_not_for_them(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "m.safetensors"
    base = ["train", "motions", "--scenario", "dining", "--data", str(recording), "--threads", "1"]
    assert main([*base, "--out", str(out), "--epochs", "1", "--stride", "40", "--batch-size", "16"]) == 0
    assert "best validation loss" in capsys.readouterr().out
    loaded = load_motion_model(out)
    assert loaded.config.n_layers == 2 and loaded.training["size"] == "cpu"  # cpu_config by default
    assert main([*base, "--out", str(out), "--variant", "no_details"]) == 2
    assert "no_details is not one of motions'" in capsys.readouterr().err
    assert main([*base]) == 2
    assert "--out FILE" in capsys.readouterr().err


def test_a_model_file_reads_back_bit_for_bit_and_a_broken_one_is_a_checkpoint_error(
    recording: Path, tmp_path: Path
) -> None:
    frames = _frames(recording, "train")
    inputs = motion_inputs(DINING, H1)
    config = model_config(inputs, "cpu", "full", TINY)
    norm = frames.fit_normalisation()
    torch.manual_seed(3)
    model = MotionDiffusion(config, norm)
    path = tmp_path / "m.safetensors"
    save_motion_model(path, model, config, norm, {"note": "test"}, inputs)
    loaded = load_motion_model(path)
    assert loaded.config == config and loaded.inputs == inputs and loaded.training == {"note": "test"}
    assert loaded.joints == motion_joints(H1) and loaded.classes == tuple(DINING.intentions)
    assert not loaded.model.training
    mine, theirs = model.state_dict(), loaded.model.state_dict()
    assert mine.keys() == theirs.keys()
    assert all(mine[k].dtype == theirs[k].dtype and torch.equal(mine[k], theirs[k]) for k in mine)
    assert np.array_equal(loaded.normalisation.human.std, norm.human.std)
    batch = frames.window(frames.ends[:2], norm)
    samples = [m.sample(batch.human, batch.robot, batch.occupancy, batch.intention,
                        torch.Generator().manual_seed(5)) for m in (model, loaded.model)]
    assert torch.equal(samples[0], samples[1])
    with pytest.raises(CheckpointError, match="rhino-bt train motions"):
        load_motion_model(tmp_path / "missing.safetensors")
    broken = tmp_path / "broken.safetensors"
    broken.write_bytes(path.read_bytes()[:1000])
    with pytest.raises(CheckpointError, match="not a readable safetensors"):
        load_motion_model(broken)
    other = tmp_path / "other.safetensors"
    save_checkpoint(other, "act", {"x": torch.zeros(1)}, {})
    with pytest.raises(CheckpointError, match="expected 'motion-diffusion'"):
        load_motion_model(other)
    wider = tmp_path / "wider.safetensors"
    save_checkpoint(wider, KIND, dict(model.state_dict()), {
        "config": {**config.to_dict(), "dim_model": 32}, "normalisation": norm.to_dict(), "inputs": inputs.to_dict()})
    with pytest.raises(CheckpointError, match="weights do not fit"):
        load_motion_model(wider)
    fewer = tmp_path / "fewer.safetensors"
    save_checkpoint(fewer, KIND, dict(model.state_dict()), {
        "config": config.to_dict(), "normalisation": norm.to_dict(),
        "inputs": {**inputs.to_dict(), "joints": list(inputs.joints[:-1])}})
    with pytest.raises(CheckpointError, match="21 joints for a robot frame of 22"):
        load_motion_model(fewer)


@pytest.mark.parametrize(("variant", "field"), [("no_diffusion", "use_diffusion"), ("no_human", "use_human")])
def test_the_papers_baselines_train(recording: Path, tmp_path: Path, variant: str, field: str) -> None:
    out = tmp_path / f"{variant}.safetensors"
    history = _train(recording, out, variant=variant,
                     training=MotionTrainingConfig(epochs=1, batch_size=32, stride=8, warmup_steps=2))
    assert len(history) == 1 and np.isfinite(history[0]["val_loss"])
    loaded = load_motion_model(out)
    assert getattr(loaded.config, field) is False and loaded.training["variant"] == variant
    frames = _frames(recording, "validation")
    batch = frames.window(frames.ends[:1], loaded.normalisation)
    human = None if variant == "no_human" else batch.human
    assert loaded.model.sample(human, batch.robot, batch.occupancy, batch.intention).shape == (1, 10, 22)
