"""``rhino-bt train skills``: one ACT policy per manipulation skill, from a skills recording.

For each skill (forward and reverse skills alike: a reverse is a skill in its own right, trained
on the episodes recorded of it, most of them starting where an interrupted forward skill
stopped):

- the frames of its successful and interrupted demonstrations (:mod:`rhino_bt.learn.skill_frames`):
  the train split to learn from, the validation split to score (people 45 to 49, layouts 900
  to 999);
- the configuration: :func:`~rhino_bt.policies.act.configuration.cpu_config` (``--size cpu``,
  the default: a policy step within the 30 Hz tick on two cores) or the paper's
  (``--size paper``, for a GPU);
- an epoch visits every ``stride``-th sample (from a random offset) in a seeded random order,
  with the paper's image augmentation (colour, small affine and perspective, blur) and joint
  noise; the loss is ACT's (L1 on the chunk, the CVAE's KL, weighted 10) plus the success
  head's cross entropy on the recorded success label;
- after each epoch the validation split is scored (L1, success cross entropy, and the success
  head's accuracy), the model file is rewritten when the validation loss is the best so far,
  the resume file and the curve are rewritten (:mod:`rhino_bt.learn.run`).

The model file is where the scenario's ``policy: {type: act, checkpoint: ...}`` says. Runs are
resumable (the same command goes on) and can be cut with ``--max-minutes``; under ``torchrun``
each process trains on its share of every batch.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import torch

from rhino_bt.errors import RhinoError, did_you_mean
from rhino_bt.eval.plots import draw_curves
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.learn.run import (
    Best,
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
from rhino_bt.learn.skill_frames import SkillFrames
from rhino_bt.policies.act.augment import AugmentConfig, augment_images
from rhino_bt.policies.act.configuration import (
    ACTION,
    ACTION_IS_PAD,
    OBS_IMAGES,
    OBS_STATE,
    SUCCESS,
    ACTConfig,
    cpu_config,
    paper_config,
)
from rhino_bt.policies.act.modeling import ACTPolicy
from rhino_bt.policies.act.storage import ACTNormalisation, save_act
from rhino_bt.policies.base import checkpoint_path
from rhino_bt.policies.joints import skill_joints
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.scenario import Scenario, SkillKind

RESUME_KIND = "act-training"
"""The checkpoint kind of a skill training's resume file."""
SIZES = ("cpu", "paper")
"""The model sizes ``--size`` names."""


@dataclass(frozen=True)
class SkillTrainingConfig:
    """How a skill policy is trained.

    Args:
        epochs: passes over the samples (each ``stride``-th).
        batch_size: samples per step (over all processes).
        lr: the peak learning rate (AdamW; warm-up, then cosine decay to a tenth).
        lr_backbone: the vision backbone's peak learning rate.
        weight_decay: AdamW's weight decay.
        warmup_steps: steps of linear warm-up.
        stride: one epoch visits every ``stride``-th sample.
        state_noise: std of the noise on the normalised joint state.
        augment: whether the images are augmented.
        seed: the seed of the initialisation and the order.
    """

    epochs: int = 20
    batch_size: int = 32
    lr: float = 1e-4
    lr_backbone: float = 1e-4
    weight_decay: float = 1e-4
    warmup_steps: int = 200
    stride: int = 2
    state_noise: float = 0.02
    augment: bool = True
    seed: int = 0


def model_config(size: str, joints: int, frames: SkillFrames, chunk_size: int = 30) -> ACTConfig:
    """The ACT configuration of ``size`` for a skill of ``joints`` joints and ``frames``' views.

    Raises:
        rhino_bt.errors.RhinoError: for a size that is not one of :data:`SIZES`.
    """
    views = frames.views
    shape = frames.images[views[0]].shape[1:3] if views else (120, 160)
    image_size = (int(shape[0]), int(shape[1]))
    if size == "cpu":
        return cpu_config(joints, joints, views, image_size, chunk_size=chunk_size)
    if size == "paper":
        return paper_config(joints, joints, views, image_size, chunk_size=chunk_size)
    raise RhinoError(f"train skills --size {size}: expected one of {', '.join(SIZES)}")


class _Batches:
    """Tensors of samples: normalised joints, chunks, images in [0, 1], success labels."""

    def __init__(self, frames: SkillFrames, norm: ACTNormalisation, config: ACTConfig, device: torch.device) -> None:
        self.frames = frames
        self.config = config
        self.device = device
        self.state = torch.as_tensor(norm.state.normalise(frames.state))
        self.action = torch.as_tensor(norm.action.normalise(frames.action))
        self.success = torch.as_tensor(frames.success)

    def batch(self, index: np.ndarray, augment: AugmentConfig | None, generator: torch.Generator | None
              ) -> dict[str, torch.Tensor]:
        steps, pad = self.frames.chunks(index, self.config.chunk_size)
        out = {
            OBS_STATE: self.state[index],
            ACTION: self.action[torch.as_tensor(steps)],
            ACTION_IS_PAD: torch.as_tensor(pad),
            SUCCESS: self.success[index],
        }
        for view in self.config.image_views:
            images = torch.as_tensor(self.frames.images[view][index]).permute(0, 3, 1, 2).float() / 255.0
            if augment is not None:
                images = augment_images(images, augment, generator)
            out[f"{OBS_IMAGES}.{view}"] = images
        return {k: v.to(self.device) for k, v in out.items()}


def _score(model: ACTPolicy, batches: _Batches, batch_size: int) -> dict[str, float]:
    """Validation: L1, the success cross entropy and accuracy, over every anchor frame."""
    model.eval()
    sums = {"l1": 0.0, "success": 0.0, "correct": 0.0, "n": 0.0}
    anchors = batches.frames.anchors
    with torch.no_grad():
        for i in range(0, len(anchors), batch_size):
            index = anchors[i:i + batch_size]
            batch = batches.batch(index, None, None)
            actions, probability = model.predict_chunk(batch)
            keep = ~batch[ACTION_IS_PAD]
            l1 = (actions - batch[ACTION]).abs().mean(-1)[keep].mean()
            label = batch[SUCCESS]
            p = probability.clamp(1e-6, 1 - 1e-6)
            bce = -(label * p.log() + (1 - label) * (1 - p).log()).mean()
            n = len(index)
            sums["l1"] += float(l1) * n
            sums["success"] += float(bce) * n
            sums["correct"] += float(((probability > 0.5).float() == label).float().sum())
            sums["n"] += n
    total = max(sums["n"], 1.0)
    return {"val_l1": sums["l1"] / total, "val_success": sums["success"] / total,
            "val_success_acc": sums["correct"] / total}


def train_skill(
    scenario: Scenario,
    skill_name: str,
    data: Path,
    out: Path,
    *,
    size: str = "cpu",
    training: SkillTrainingConfig | None = None,
    device: str = "cpu",
    threads: int | None = None,
    max_minutes: float | None = None,
    stream: TextIO | None = None,
) -> list[dict[str, float]]:
    """Train (or go on training) one skill's ACT policy (module docstring).

    Args:
        scenario: the scenario (the skill's arm).
        skill_name: the skill.
        data: the skills recording.
        out: the model file to write.
        size: ``cpu`` or ``paper`` (:func:`model_config`).
        training: the training configuration.
        device: ``cpu`` or ``cuda``.
        threads: torch's CPU threads (default: torch's own choice).
        max_minutes: stop after the epoch that passes this many minutes.
        stream: where the progress bar and the epochs' lines go (default stderr).

    Returns:
        The per-epoch history.

    Raises:
        rhino_bt.errors.RhinoError: for a recording without the skill's episodes, a resume file
            of another configuration, or a device that is not here.
    """
    training = training or SkillTrainingConfig()
    stream = stream or sys.stderr
    dist = Distributed.from_environment()
    if threads:
        torch.set_num_threads(threads)
    dev = training_device(device, dist, "train skills")
    dist.start(dev)
    started = time.monotonic()
    profile = PROFILES[scenario.robot]
    joints = skill_joints(profile, scenario.skills[skill_name])
    train = SkillFrames.load(data, skill_name, joints, ("train",))
    val = SkillFrames.load(data, skill_name, joints, ("validation",))
    norm = ACTNormalisation.fit(train.state, train.action)
    config = replace(model_config(size, len(joints), train), state_noise=training.state_noise)
    torch.manual_seed(training.seed)
    model = ACTPolicy(config).to(dev)
    backbone = [p for n, p in model.named_parameters() if n.startswith("backbone.")]
    rest = [p for n, p in model.named_parameters() if not n.startswith("backbone.")]
    optimizer = torch.optim.AdamW([{"params": rest, "lr": training.lr, "peak": training.lr},
                                   {"params": backbone, "lr": training.lr_backbone, "peak": training.lr_backbone}],
                                  weight_decay=training.weight_decay)
    identity = {"config": config.to_dict(), "training": asdict(training), "data": data_digest(data),
                "skill": skill_name}
    resume = resume_path(out)
    resumed = load_resume(resume, RESUME_KIND, identity, model, optimizer, ("config", "training", "data", "skill"))
    if resumed is not None:
        norm = ACTNormalisation.from_dict(resumed.documents["normalisation"])
    history = resumed_history(resumed, out, training.epochs, dist, stream)
    net = dist.wrap(model, dev)
    batches, val_batches = _Batches(train, norm, config, dev), _Batches(val, norm, config, dev)
    augment = AugmentConfig() if training.augment else None
    schedule = Schedule.of(len(train.anchors), training.stride, training.batch_size, training.epochs,
                           training.warmup_steps)
    best = Best.of(history, "val_loss")

    for epoch in range(len(history), training.epochs):
        epoch_started = time.monotonic()
        order = epoch_order(train.anchors, training.seed, epoch, training.stride)
        generator = epoch_generator(training.seed, epoch, dist)  # the augmentation; torch's own: the dropout
        net.train()
        parts: dict[str, list[float]] = {"loss": [], "l1": [], "kl": [], "success": []}
        steps = EpochSteps(order, training.batch_size, dist, f"{skill_name} epoch {epoch + 1}/{training.epochs}",
                           stream)
        for k, index in steps:
            schedule.apply(optimizer, epoch, k)  # each group's own peak: the backbone's may differ
            loss, terms = net(batches.batch(index, augment, generator))
            update(optimizer, loss, model.parameters(), 10.0)
            parts["loss"].append(float(loss.detach()))
            for name in ("l1", "kl", "success"):
                parts[name].append(terms[name])
            steps.show(k, parts["loss"])
        if not dist.main:
            dist.barrier()
            history.append({"epoch": epoch + 1})
            if dist.main_says(False):  # the main process's --max-minutes
                break
            continue
        scores = _score(model, val_batches, max(training.batch_size, 64))
        val_loss = scores["val_l1"] + config.success_weight * scores["val_success"]
        seconds = time.monotonic() - epoch_started
        history.append({"epoch": epoch + 1, "train_loss": float(np.mean(parts["loss"])),
                        "train_l1": float(np.mean(parts["l1"])), "train_kl": float(np.mean(parts["kl"])),
                        "train_success": float(np.mean(parts["success"])), "val_loss": val_loss, **scores,
                        "seconds": seconds})
        print(f"{skill_name} epoch {epoch + 1}/{training.epochs}: train loss {np.mean(parts['loss']):.4f}, "
              f"val L1 {scores['val_l1']:.4f}, val success CE {scores['val_success']:.4f} "
              f"(accuracy {scores['val_success_acc']:.3f}) ({seconds:.0f} s)", file=stream, flush=True)
        if best.improves(val_loss):
            save_act(out, model, norm, skill=skill_name, state_joints=joints, action_joints=joints, views=train.specs,
                     training=_record(data, skill_name, size, model, train, val, training, history, dist, device))
        save_resume(resume, RESUME_KIND, identity, model, optimizer, history, {"normalisation": norm.to_dict()})
        draw_curves(history, curve_path(out), f"ACT {skill_name} on {data.name}: {train.episodes} training episodes "
                    f"({len(train)} frames), {val.episodes} validation", score="val_success_acc")
        dist.barrier()
        if dist.main_says(out_of_time(started, max_minutes, epoch, training.epochs, out, stream)):
            break
    dist.stop()
    return history


def _record(data: Path, skill: str, size: str, model: ACTPolicy, train: SkillFrames, val: SkillFrames,
            training: SkillTrainingConfig, history: list[dict[str, float]], dist: Distributed, device: str
            ) -> Mapping[str, Any]:
    return {
        "skill": skill, "size": size, "episodes": {"train": train.episodes, "validation": val.episodes},
        "frames": {"train": len(train), "validation": len(val)},
        **run_record(data, model, asdict(training), history, dist, device),
    }


def act_skills(scenario: Scenario) -> tuple[str, ...]:
    """The scenario's skills whose policy is ACT (manipulation skills and their reverses)."""
    return tuple(name for name, skill in scenario.skills.items()
                 if skill.kind is SkillKind.MANIPULATION and skill.policy.type == "act")


def train_skills_command(
    scenario_name: str,
    data: Path,
    *,
    skills: Sequence[str] = (),
    size: str = "cpu",
    training: SkillTrainingConfig | None = None,
    device: str = "cpu",
    threads: int | None = None,
    max_minutes: float | None = None,
    stream: TextIO | None = None,
) -> int:
    """``rhino-bt train skills``: each skill's policy into the file its scenario names.

    Raises:
        rhino_bt.errors.RhinoError: for a skill the scenario has no ACT policy for, a skill
            whose policy names no checkpoint, or what :func:`train_skill` raises.
    """
    scenario = resolve_scenario(scenario_name)
    known = act_skills(scenario)
    for name in skills:
        if name not in known:
            raise RhinoError(f"train skills --skill {name}: {scenario.id} has no ACT skill of that name"
                             f"{did_you_mean(name, known)}; its ACT skills: {', '.join(known)}")
    started = time.monotonic()
    for name in skills or known:
        skill = scenario.skills[name]
        out = checkpoint_path(scenario, skill)
        if out is None:
            raise RhinoError(f"{scenario.source}:{skill.mark.line}: skill {name!r} names no policy checkpoint; "
                             "add policy: {type: act, checkpoint: FILE.safetensors}")
        left = None if max_minutes is None else max_minutes - (time.monotonic() - started) / 60
        if left is not None and left <= 0 and name != (skills or known)[0]:
            print(f"train skills: --max-minutes {max_minutes:g} spent before {name}; the same command goes on",
                  file=stream or sys.stderr)
            break
        history = train_skill(scenario, name, data, out, size=size, training=training, device=device,
                              threads=threads, max_minutes=left, stream=stream)
        done = len(history) >= (training or SkillTrainingConfig()).epochs
        print(f"{out}: {name}, {len(history)} epochs{'' if done else ' so far'}", file=sys.stdout)
        if not done:
            break
    return 0
