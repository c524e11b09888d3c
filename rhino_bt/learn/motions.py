"""``rhino-bt train motions``: the interactive-motion diffusion model from a motions recording.

One model serves every expressive motion of a scenario (wave, shake hands, cheers, ...): the
intention it is conditioned on says which. The training follows the project's other trainings
(:mod:`rhino_bt.learn.run`):

- the windows (:mod:`rhino_bt.learn.motion_frames`): the train split to learn from, the
  validation split (people 45 to 49, layouts 900 to 999) to score; the normalisation is fitted
  on the train split;
- the configuration: :func:`~rhino_bt.policies.diffusion.configuration.cpu_config`
  (``--size cpu``, the default: a guided DDIM-30 sample within the tick on two cores) or
  :func:`~rhino_bt.policies.diffusion.configuration.paper_config` (``--size paper``), and the
  variant: ``full`` (the paper's model), ``no_diffusion`` (the baseline that regresses the
  future, ``use_diffusion=False``) or ``no_human`` (the baseline without human motion,
  ``use_human=False``);
- the optimiser: AdamW at the paper's learning rate, 1e-4 (a short linear warm-up, then cosine
  decay to a tenth); the batch: 64 at ``--size cpu`` and the paper's 512 at ``--size paper``.
  A step of 64 took about 1.8 s on one thread of a busy 2-core CPU; 30 episodes of each of
  the six dining motions (roughly 27,000 windows) make about 210 steps an epoch at stride 2,
  some 6 minutes (an estimate from that step time), so 30 epochs run in pieces
  (``--max-minutes``). The paper's 512 would make an epoch of 26 steps of about 15 s: fewer
  updates for the same time on a CPU;
- an epoch visits every ``stride``-th window (from a random offset) in a seeded random order; the
  loss is the model's (:meth:`~rhino_bt.policies.diffusion.modeling.MotionDiffusion.loss`: the
  reconstruction of ``x0`` plus 5 times its velocity, with the intention dropped one time in
  ten for the classifier-free guidance);
- after each epoch the validation split is scored by the same loss in eval mode with a
  generator of a fixed seed (:data:`VALIDATION_SEED`), so every epoch meets the same timesteps
  and noise on the same windows and the scores compare across epochs; ``val_gain`` is
  ``1 - val_loss / hold_loss``, the share of the loss of holding the last frame (the
  zero-velocity baseline, on the same windows) the model removes. The model file is rewritten
  when the validation loss is the best so far (:mod:`rhino_bt.policies.diffusion.storage`),
  the resume file and the training curve are rewritten.

Runs are resumable (the same command goes on after the last whole epoch; another configuration,
training or recording into the same file is refused), can be cut with ``--max-minutes``, and
under ``torchrun`` every process trains on its share of every batch.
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
from torch import nn

from rhino_bt.errors import RhinoError
from rhino_bt.eval.plots import draw_curves
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.learn.motion_frames import MotionFrames
from rhino_bt.learn.run import (
    Best,
    Distributed,
    EpochSteps,
    Schedule,
    best_epoch,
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
from rhino_bt.policies.diffusion.configuration import MotionDiffusionConfig, cpu_config, paper_config
from rhino_bt.policies.diffusion.modeling import MotionBatch, MotionDiffusion, MotionNormalisation, motion_loss
from rhino_bt.policies.diffusion.storage import MotionInputs, human_dim, motion_inputs, save_motion_model
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.scenario import Scenario

if TYPE_CHECKING:
    from typing_extensions import Unpack  # typing's own from Python 3.11

RESUME_KIND = "motion-diffusion-training"
"""The checkpoint kind of a motion training's resume file."""
SIZES = ("cpu", "paper")
"""The model sizes ``--size`` names."""
VARIANTS: Mapping[str, Mapping[str, bool]] = {
    "full": {},
    "no_diffusion": {"use_diffusion": False},
    "no_human": {"use_human": False},
}
"""The ``--variant`` names and the configuration fields each sets (the paper's baselines)."""
VALIDATION_SEED = 0
"""The seed of the validation's timesteps and noise (the same every epoch)."""
VALIDATION_STRIDE = 2
"""Validation scores every second window (neighbouring windows are nearly the same)."""
PAPER_BATCH = 512
"""The paper's batch size (the default of ``--size paper``)."""


@dataclass(frozen=True)
class MotionTrainingConfig:
    """How a motion model is trained.

    Args:
        epochs: passes over the windows (each ``stride``-th).
        batch_size: windows per step (over all processes); 64 for the CPU, the paper's 512 for
            a GPU (:func:`default_training`).
        lr: the peak learning rate (AdamW; the paper's 1e-4).
        weight_decay: AdamW's weight decay (torch's default).
        warmup_steps: steps of linear warm-up before the cosine decay.
        stride: one epoch visits every ``stride``-th window.
        seed: the seed of the initialisation, the order, the noise and the dropout.
    """

    epochs: int = 30
    batch_size: int = 64
    lr: float = 1e-4
    weight_decay: float = 1e-2
    warmup_steps: int = 100
    stride: int = 2
    seed: int = 0


def default_training(size: str, seed: int = 0) -> MotionTrainingConfig:
    """The training of ``size``: batch 64 for ``cpu``, the paper's 512 for ``paper``.

    Args:
        size: one of :data:`SIZES`.
        seed: the seed.

    Returns:
        The training configuration.

    Raises:
        rhino_bt.errors.RhinoError: for a size that is not one of :data:`SIZES`.
    """
    if size not in SIZES:
        raise RhinoError(f"train motions --size {size}: expected one of {', '.join(SIZES)}")
    return MotionTrainingConfig(batch_size=PAPER_BATCH if size == "paper" else 64, seed=seed)


def model_config(inputs: MotionInputs, size: str, variant: str,
                 changes: Mapping[str, Any] | None = None) -> MotionDiffusionConfig:
    """The configuration of ``size`` and ``variant`` for a scenario's ``inputs``.

    Args:
        inputs: what the model reads (its widths).
        size: ``cpu`` or ``paper``.
        variant: one of :data:`VARIANTS`.
        changes: further fields to set (a test's tiny model: ``{"dim_model": 32, ...}``).

    Returns:
        The configuration.

    Raises:
        rhino_bt.errors.RhinoError: for an unknown size or variant, or a field the
            configuration refuses.
    """
    if size not in SIZES:
        raise RhinoError(f"train motions --size {size}: expected one of {', '.join(SIZES)}")
    if variant not in VARIANTS:
        raise RhinoError(f"train motions --variant {variant}: expected one of {', '.join(VARIANTS)}")
    build = cpu_config if size == "cpu" else paper_config
    try:
        return build(human_dim(inputs.occupancy_dim), len(inputs.joints), inputs.occupancy_dim, len(inputs.classes),
                     **{**VARIANTS[variant], **dict(changes or {})})
    except (ValueError, TypeError) as exc:
        raise RhinoError(f"train motions: {exc}") from exc


class _Loss(nn.Module):
    """The model's loss as a module's forward, so that DistributedDataParallel sees the pass."""

    def __init__(self, model: MotionDiffusion) -> None:
        super().__init__()
        self.model = model

    def forward(self, batch: MotionBatch, generator: torch.Generator) -> dict[str, torch.Tensor]:
        return self.model.loss(batch, generator)


def _validation_ends(frames: MotionFrames) -> np.ndarray:
    return frames.ends[::VALIDATION_STRIDE]


def _score(model: MotionDiffusion, frames: MotionFrames, norm: MotionNormalisation, batch_size: int,
           device: torch.device) -> dict[str, float]:
    """The validation loss at fixed timesteps and noise (module docstring)."""
    model.eval()
    generator = torch.Generator(device=device).manual_seed(VALIDATION_SEED)
    sums = {"total": 0.0, "recon": 0.0, "velocity": 0.0}
    ends = _validation_ends(frames)
    with torch.no_grad():
        for i in range(0, len(ends), batch_size):
            index = ends[i:i + batch_size]
            terms = model.loss(frames.window(index, norm).to(device), generator)
            for name in sums:
                sums[name] += float(terms[name]) * len(index)
    n = max(len(ends), 1)
    return {"val_loss": sums["total"] / n, "val_recon": sums["recon"] / n, "val_velocity": sums["velocity"] / n}


def _hold_loss(frames: MotionFrames, norm: MotionNormalisation, velocity_weight: float) -> float:
    """The validation loss of holding the last history frame (the zero-velocity baseline)."""
    batch = frames.window(_validation_ends(frames), norm)
    std, mean = torch.from_numpy(norm.robot.std), torch.from_numpy(norm.robot.mean)
    last = (batch.robot[:, -1] - mean) / std
    target = (batch.future - mean) / std
    held = last.unsqueeze(1).expand_as(target)
    return float(motion_loss(held, target, last, velocity_weight)["total"])


def train_motions(
    scenario: Scenario,
    data: Path,
    out: Path,
    *,
    variant: str = "full",
    size: str = "cpu",
    training: MotionTrainingConfig | None = None,
    config_changes: Mapping[str, Any] | None = None,
    device: str = "cpu",
    threads: int | None = None,
    max_minutes: float | None = None,
    stream: TextIO | None = None,
) -> list[dict[str, float]]:
    """Train (or go on training) a scenario's interactive-motion model (module docstring).

    Args:
        scenario: the scenario (its intentions are the classes, its robot the joints).
        data: the motions recording (its train and validation splits are used).
        out: the model file to write (``.safetensors``).
        variant: ``full``, ``no_diffusion`` or ``no_human`` (:data:`VARIANTS`).
        size: ``cpu`` or ``paper`` (:func:`model_config`).
        training: the training configuration (default :func:`default_training` of ``size``).
        config_changes: further configuration fields (tests train a tiny model with them).
        device: ``cpu`` or ``cuda``.
        threads: torch's CPU threads (default: torch's own choice).
        max_minutes: stop after the epoch that passes this many minutes.
        stream: where the progress bar and the epochs' lines go (default stderr).

    Returns:
        The per-epoch history (``epoch``, ``train_loss``, ``val_loss``, ``val_recon``,
        ``val_velocity``, ``val_gain``, ``seconds``, ...).

    Raises:
        rhino_bt.errors.RhinoError: for a recording that is not a motions recording of the
            scenario, a size, variant or configuration field that is not one, a resume file of
            another configuration, training or recording, or a device that is not here.
    """
    training = training or default_training(size)
    stream = stream or sys.stderr
    dist = Distributed.from_environment()
    if threads:
        torch.set_num_threads(threads)
    dev = training_device(device, dist, "train motions")
    profile = PROFILES[scenario.robot]
    inputs = motion_inputs(scenario, profile)
    config = model_config(inputs, size, variant, config_changes)
    dist.start(dev)
    started = time.monotonic()
    train = MotionFrames.load(data, scenario, profile, ("train",), history=config.history, horizon=config.horizon)
    val = MotionFrames.load(data, scenario, profile, ("validation",), history=config.history,
                            horizon=config.horizon)
    norm = train.fit_normalisation()
    torch.manual_seed(training.seed)
    model = MotionDiffusion(config, norm).to(dev)
    optimizer = torch.optim.AdamW(model.parameters(), lr=training.lr, weight_decay=training.weight_decay)
    identity = {"config": config.to_dict(), "training": asdict(training), "data": data_digest(data),
                "inputs": inputs.to_dict()}
    resume = resume_path(out)
    resumed = load_resume(resume, RESUME_KIND, identity, model, optimizer, ("config", "training", "data", "inputs"))
    if resumed is not None:
        norm = MotionNormalisation.from_dict(resumed.documents["normalisation"])
    history = resumed_history(resumed, out, training.epochs, dist, stream)
    net = dist.wrap(_Loss(model), dev)
    hold = _hold_loss(val, norm, config.velocity_weight)
    schedule = Schedule.of(len(train.ends), training.stride, training.batch_size, training.epochs,
                           training.warmup_steps)
    best = Best.of(history, "val_loss")

    for epoch in range(len(history), training.epochs):
        epoch_started = time.monotonic()
        order = epoch_order(train.ends, training.seed, epoch, training.stride)
        generator = epoch_generator(training.seed, epoch, dist, dev)  # timesteps, noise; torch's own: the dropout
        net.train()
        parts: dict[str, list[float]] = {"total": [], "recon": [], "velocity": []}
        steps = EpochSteps(order, training.batch_size, dist, f"motions epoch {epoch + 1}/{training.epochs}", stream)
        for k, index in steps:
            schedule.apply(optimizer, epoch, k, training.lr)
            terms = net(train.window(index, norm).to(dev), generator)
            update(optimizer, terms["total"], model.parameters(), 1.0)
            for name in parts:
                parts[name].append(float(terms[name].detach()))
            steps.show(k, parts["total"])
        if not dist.main:
            dist.barrier()
            history.append({"epoch": epoch + 1})
            if dist.main_says(False):  # the main process's --max-minutes
                break
            continue
        scores = _score(model, val, norm, max(training.batch_size, 64), dev)
        seconds = time.monotonic() - epoch_started
        history.append({"epoch": epoch + 1, "train_loss": float(np.mean(parts["total"])),
                        "train_recon": float(np.mean(parts["recon"])),
                        "train_velocity": float(np.mean(parts["velocity"])), **scores,
                        "val_gain": 1.0 - scores["val_loss"] / hold if hold > 0 else 0.0, "seconds": seconds})
        print(f"motions epoch {epoch + 1}/{training.epochs}: train loss {np.mean(parts['total']):.4f}, val loss "
              f"{scores['val_loss']:.4f} (holding the last frame: {hold:.4f}) ({seconds:.0f} s)", file=stream,
              flush=True)
        if best.improves(scores["val_loss"]):
            save_motion_model(out, model, config, norm,
                              _record(data, variant, size, model, train, val, training, history, hold, dist, device),
                              inputs)
        save_resume(resume, RESUME_KIND, identity, model, optimizer, history, {"normalisation": norm.to_dict()})
        draw_curves(history, curve_path(out), f"motion model ({variant}, {size}) on {data.name}: "
                    f"{len(train.paths)} training episodes ({len(train.ends)} windows), {len(val.paths)} validation",
                    score="val_gain")
        dist.barrier()
        if dist.main_says(out_of_time(started, max_minutes, epoch, training.epochs, out, stream)):
            break
    dist.stop()
    return history


def _record(data: Path, variant: str, size: str, model: MotionDiffusion, train: MotionFrames, val: MotionFrames,
            training: MotionTrainingConfig, history: list[dict[str, float]], hold: float, dist: Distributed,
            device: str) -> Mapping[str, Any]:
    return {
        "variant": variant, "size": size, "episodes": {"train": len(train.paths), "validation": len(val.paths)},
        "windows": {"train": len(train.ends), "validation": len(val.ends)}, "hold_val_loss": hold,
        **run_record(data, model, asdict(training), history, dist, device),
    }


class MotionOptions(TypedDict, total=False):
    """The keyword arguments of :func:`train_motions` (described, with their defaults, there), which
    :func:`train_motions_command` passes on as they are."""

    variant: str
    size: str
    training: MotionTrainingConfig | None
    config_changes: Mapping[str, Any] | None
    device: str
    threads: int | None
    max_minutes: float | None
    stream: TextIO | None


def train_motions_command(scenario_name: str, data: Path, out: Path, **options: Unpack[MotionOptions]) -> int:
    """``rhino-bt train motions``: a scenario's motion model into ``out`` (:func:`train_motions`); says
    the best epoch.

    Args:
        scenario_name: a name of scenarios/ or a scenario file.
        data: the motions recording.
        out: the model file.
        **options: :func:`train_motions`' keyword arguments (:class:`MotionOptions`).

    Returns:
        0.

    Raises:
        rhino_bt.errors.RhinoError: for a scenario that is not one, or what :func:`train_motions`
            raises.
    """
    scenario = resolve_scenario(scenario_name)
    history = train_motions(scenario, data, out, **options)
    training = options.get("training") or default_training(options.get("size", "cpu"))
    best = best_epoch(history, "val_loss")
    if best is not None:
        print(f"{out}: best validation loss {best['val_loss']:.4f} (gain over holding the last frame "
              f"{best['val_gain']:.3f}, epoch {int(best['epoch'])} of {len(history)}"
              f"{'' if len(history) >= training.epochs else ' so far'})")
    return 0
