"""``rhino-bt train motion-encoder``: the evaluation's motion encoder, trained as a gesture classifier.

``rhino-bt eval motion`` measures FID, Diversity and MModality on the latents of a motion
encoder (:mod:`rhino_bt.eval.motion_encoder`). The RHINO authors did not release the training
of theirs, so ours is trained here, as action-conditioned motion generation trains its
recognition networks: to tell a clip's gesture (the episode's intention) from the clip alone,
by cross-entropy. The training follows the project's other trainings (:mod:`rhino_bt.learn.run`):

- **the clips** are the real targets of the motion model's training windows
  (:mod:`rhino_bt.learn.motion_frames`): the robot's next ``horizon`` (10) frames of commanded
  arm and hand joints after each window's end, every window of the recording's train split
  (the validation split, people 45 to 49 and layouts 900 to 999, is scored after each epoch);
  the encoder's normalisation (of the joints and of their velocities) is fitted on the train
  split's clips;
- **the optimiser**: AdamW at 1e-3 with a short linear warm-up, then cosine decay to a tenth;
  batch 256; an epoch visits every ``stride``-th clip (1: all) in a seeded random order;
- **the file** is rewritten after every epoch: the encoder is a measuring instrument, and a
  fixed schedule's last epoch makes the same instrument of the same recording, where picking
  an epoch by a validation score would pick by the few validation people (on the dining
  recording about an eighth of the clips cannot be told apart, and the validation loss of
  those grows from the first epoch while the accuracy holds or rises); the validation
  cross-entropy and accuracy are recorded every epoch and drawn in the training curve beside
  the file, to show that the gestures are told apart for people not trained on.

On the dining training recording (240 episodes, about 42,000 frames, 27,000 training clips)
an epoch takes about a second on one CPU thread: the network has about 42,000 parameters.

Runs are resumable (the same command goes on after the last whole epoch; another
configuration, training or recording into the same file is refused) and can be cut with
``--max-minutes``. One process: the model is too small for ``torchrun`` to pay off.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO, TypedDict

import numpy as np
import torch
import torch.nn.functional as F

from rhino_bt.errors import RhinoError
from rhino_bt.eval.motion_encoder import EncoderNormalisation, MotionEncoder, MotionEncoderConfig, save_motion_encoder
from rhino_bt.eval.plots import draw_curves
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.learn.motion_frames import MotionFrames
from rhino_bt.learn.motions import MotionTrainingConfig
from rhino_bt.learn.run import (
    Distributed,
    EpochSteps,
    Schedule,
    curve_path,
    data_digest,
    epoch_generator,
    epoch_order,
    load_resume,
    out_of_time,
    resume_path,
    resumed_history,
    run_record,
    save_resume,
    training_device,
    update,
)
from rhino_bt.policies.diffusion.storage import motion_inputs
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.scenario import Scenario

if TYPE_CHECKING:
    from typing_extensions import Unpack  # typing's own from Python 3.11

RESUME_KIND = "motion-encoder-training"
"""The checkpoint kind of a motion encoder training's resume file."""
HISTORY = 30
"""The motion model's history: the windows, so the clips, start where its windows do."""
SCORE_BATCH = 2048
"""Clips per forward pass when scoring."""


@dataclass(frozen=True)
class EncoderTrainingConfig(MotionTrainingConfig):
    """How the motion encoder is trained: the motion model's fields, with the defaults of a small
    classifier (20 epochs of every clip, batch 256, a peak learning rate of 1e-3, 20 warm-up
    steps)."""

    epochs: int = 20
    batch_size: int = 256
    lr: float = 1e-3
    warmup_steps: int = 20
    stride: int = 1


def encoder_config(frames: MotionFrames, changes: Mapping[str, Any] | None = None) -> MotionEncoderConfig:
    """The encoder's configuration for a recording's clips.

    Args:
        frames: the windows (their joints, classes and horizon).
        changes: further fields to set (a test's tiny encoder).

    Returns:
        The configuration.

    Raises:
        rhino_bt.errors.RhinoError: for a field the configuration refuses.
    """
    try:
        return MotionEncoderConfig(**{"robot_dim": frames.robot_dim, "n_classes": frames.n_classes,
                                      "horizon": frames.horizon, **dict(changes or {})})
    except (ValueError, TypeError) as exc:
        raise RhinoError(f"train motion-encoder: {exc}") from exc


def clips_of(frames: MotionFrames) -> tuple[np.ndarray, np.ndarray]:
    """The real future clips of every window and their gestures.

    Args:
        frames: the windows.

    Returns:
        (W, horizon, robot_dim) float32 joints and (W,) int64 classes.
    """
    _, future = frames.window_frames(frames.ends)
    return frames.robot[future], frames.intention[frames.ends]


def _score(model: MotionEncoder, clips: torch.Tensor, labels: torch.Tensor) -> dict[str, float]:
    """The validation cross-entropy and accuracy, in eval mode."""
    model.eval()
    loss, correct = 0.0, 0
    with torch.no_grad():
        for start in range(0, len(clips), SCORE_BATCH):
            logits = model(clips[start:start + SCORE_BATCH])
            target = labels[start:start + SCORE_BATCH]
            loss += float(F.cross_entropy(logits, target, reduction="sum"))
            correct += int((logits.argmax(1) == target).sum())
    n = max(len(clips), 1)
    return {"val_loss": loss / n, "val_accuracy": correct / n}


def train_motion_encoder(
    scenario: Scenario,
    data: Path,
    out: Path,
    *,
    training: EncoderTrainingConfig | None = None,
    config_changes: Mapping[str, Any] | None = None,
    device: str = "cpu",
    threads: int | None = None,
    max_minutes: float | None = None,
    stream: TextIO | None = None,
) -> list[dict[str, float]]:
    """Train (or go on training) a scenario's motion encoder (module docstring).

    Args:
        scenario: the scenario (its intentions are the classes, its robot the joints).
        data: a motions recording (its train and validation splits are used).
        out: the encoder file to write (``.safetensors``).
        training: the training configuration (default :class:`EncoderTrainingConfig`).
        config_changes: further configuration fields (tests train a tiny encoder with them).
        device: ``cpu`` or ``cuda``.
        threads: torch's CPU threads (default: torch's own choice).
        max_minutes: stop after the epoch that passes this many minutes.
        stream: where the progress bar and the epochs' lines go (default stderr).

    Returns:
        The per-epoch history (``epoch``, ``train_loss``, ``train_accuracy``, ``val_loss``,
        ``val_accuracy``, ``seconds``).

    Raises:
        rhino_bt.errors.RhinoError: for a recording that is not a motions recording of the
            scenario, a configuration field that is not one, a resume file of another
            configuration, training or recording, or a device that is not here.
    """
    training = training or EncoderTrainingConfig()
    stream = stream or sys.stderr
    dist = Distributed()
    if threads:
        torch.set_num_threads(threads)
    dev = training_device(device, dist, "train motion-encoder")
    profile = PROFILES[scenario.robot]
    inputs = motion_inputs(scenario, profile)
    started = time.monotonic()
    horizon = int(dict(config_changes or {}).get("horizon", MotionEncoderConfig.horizon))
    train = MotionFrames.load(data, scenario, profile, ("train",), history=HISTORY, horizon=horizon)
    val = MotionFrames.load(data, scenario, profile, ("validation",), history=HISTORY, horizon=horizon)
    config = encoder_config(train, config_changes)
    train_array, train_label_array = clips_of(train)
    norm = EncoderNormalisation.fit(train_array)
    torch.manual_seed(training.seed)
    model = MotionEncoder(config, norm).to(dev)
    optimizer = torch.optim.AdamW(model.parameters(), lr=training.lr, weight_decay=training.weight_decay)
    identity = {"config": config.to_dict(), "training": asdict(training), "data": data_digest(data),
                "inputs": inputs.to_dict()}
    resume = resume_path(out)
    resumed = load_resume(resume, RESUME_KIND, identity, model, optimizer, ("config", "training", "data", "inputs"))
    if resumed is not None:
        norm = EncoderNormalisation.from_dict(resumed.documents["normalisation"])
    history = resumed_history(resumed, out, training.epochs, dist, stream)
    train_clips, train_labels = torch.from_numpy(train_array).to(dev), torch.from_numpy(train_label_array).to(dev)
    val_clips, val_labels = (torch.from_numpy(a).to(dev) for a in clips_of(val))
    schedule = Schedule.of(len(train_clips), training.stride, training.batch_size, training.epochs,
                           training.warmup_steps)

    for epoch in range(len(history), training.epochs):
        epoch_started = time.monotonic()
        order = epoch_order(np.arange(len(train_clips)), training.seed, epoch, training.stride)
        epoch_generator(training.seed, epoch, dist, dev)  # torch's own generator: the dropout
        model.train()
        losses: list[float] = []
        correct = 0
        steps = EpochSteps(order, training.batch_size, dist,
                           f"motion encoder epoch {epoch + 1}/{training.epochs}", stream)
        for k, index in steps:
            schedule.apply(optimizer, epoch, k, training.lr)
            picked = torch.from_numpy(index).to(dev)
            logits = model(train_clips[picked])
            loss = F.cross_entropy(logits, train_labels[picked])
            update(optimizer, loss, model.parameters(), 1.0)
            losses.append(float(loss.detach()))
            correct += int((logits.argmax(1) == train_labels[picked]).sum())
            steps.show(k, losses)
        scores = _score(model, val_clips, val_labels)
        seconds = time.monotonic() - epoch_started
        history.append({"epoch": epoch + 1, "train_loss": float(np.mean(losses)),
                        "train_accuracy": correct / max(len(order), 1), **scores, "seconds": seconds})
        print(f"motion encoder epoch {epoch + 1}/{training.epochs}: train loss {np.mean(losses):.4f}, val loss "
              f"{scores['val_loss']:.4f}, val accuracy {scores['val_accuracy']:.3f} ({seconds:.0f} s)", file=stream,
              flush=True)
        record = {"episodes": {"train": len(train.paths), "validation": len(val.paths)},
                  "clips": {"train": len(train_clips), "validation": len(val_clips)},
                  **run_record(data, model, asdict(training), history, dist, device)}
        save_motion_encoder(out, model, inputs, record)
        save_resume(resume, RESUME_KIND, identity, model, optimizer, history, {"normalisation": norm.to_dict()})
        draw_curves(history, curve_path(out), f"motion encoder on {data.name}: {len(train.paths)} training "
                    f"episodes ({len(train_clips)} clips), {len(val.paths)} validation", score="val_accuracy")
        if out_of_time(started, max_minutes, epoch, training.epochs, out, stream):
            break
    return history


class EncoderOptions(TypedDict, total=False):
    """The keyword arguments of :func:`train_motion_encoder` (described, with their defaults,
    there), which :func:`train_motion_encoder_command` passes on as they are."""

    training: EncoderTrainingConfig | None
    config_changes: Mapping[str, Any] | None
    device: str
    threads: int | None
    max_minutes: float | None
    stream: TextIO | None


def train_motion_encoder_command(scenario_name: str, data: Path, out: Path, **options: Unpack[EncoderOptions]) -> int:
    """``rhino-bt train motion-encoder``: a scenario's motion encoder into ``out``
    (:func:`train_motion_encoder`); says the last epoch's validation scores.

    Args:
        scenario_name: a name of scenarios/ or a scenario file.
        data: the motions recording.
        out: the encoder file.
        **options: :func:`train_motion_encoder`'s keyword arguments (:class:`EncoderOptions`).

    Returns:
        0.

    Raises:
        rhino_bt.errors.RhinoError: for a scenario that is not one, or what
            :func:`train_motion_encoder` raises.
    """
    scenario = resolve_scenario(scenario_name)
    history = train_motion_encoder(scenario, data, out, **options)
    training = options.get("training") or EncoderTrainingConfig()
    if history:
        last = history[-1]
        print(f"{out}: validation accuracy {last['val_accuracy']:.3f}, loss {last['val_loss']:.4f} (epoch "
              f"{int(last['epoch'])} of {training.epochs}{'' if len(history) >= training.epochs else ' so far'})")
    return 0
