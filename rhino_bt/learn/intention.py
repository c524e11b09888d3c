"""``rhino-bt train intention``: the intention model from an intention recording, resumable.

One epoch visits every ``stride``-th training window (from a random offset, so the epochs see
different frames) in a seeded random order; after it the model is scored on the validation split
(people 45 to 49 and layouts 900 to 999: docs/datasets.md), and:

- the *resume file* (``OUT`` with ``.resume.safetensors`` for its suffix) is rewritten: weights,
  optimiser, the epochs so far. The same command again goes on from the last whole epoch; a
  different configuration into the same file is refused, naming what differs;
- the model file ``OUT`` is rewritten when the validation mAP is the best so far, with its
  configuration, normalisation and training record (:mod:`rhino_bt.intent.model.storage`);
- the training curve is drawn beside it (``OUT`` with ``.curve.png``).

``--max-minutes`` stops after the epoch that passes the limit, for runs in pieces. Under
``torchrun`` every process trains on its share of each batch (DistributedDataParallel, gloo on
the CPU, NCCL on GPUs) and the first one scores, saves and draws.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import torch
import torch.nn.functional as F

from rhino_bt.eval.metrics import mean_ap, per_class_ap
from rhino_bt.eval.plots import draw_curves
from rhino_bt.intent.model.configuration import TrainingConfig, default_config
from rhino_bt.intent.model.frames import IntentionFrames
from rhino_bt.intent.model.modeling import IntentionModel, build_model
from rhino_bt.intent.model.predict import predict_windows
from rhino_bt.intent.model.storage import save_model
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
from rhino_bt.normalisation import Normalisation
from rhino_bt.sim.perception import FEATURE_DIM

RESUME_KIND = "intention-training"
"""The checkpoint kind of a resume file."""
VALIDATION_STRIDE = 3
"""Validation scores every third window (neighbouring windows are nearly the same)."""


def _score(model: IntentionModel, frames: IntentionFrames, body: torch.Tensor, details: torch.Tensor
           ) -> tuple[float, float]:
    ends = np.arange(0, len(frames), VALIDATION_STRIDE)
    probs = predict_windows(model, frames, body, details, ends)
    labels = frames.label[ends]
    loss = float(-np.log(np.clip(probs[np.arange(len(ends)), labels], 1e-8, 1)).mean())
    return loss, mean_ap(per_class_ap(probs, labels, model.config.n_classes))


def train_intention(
    data: Path,
    out: Path,
    *,
    variant: str = "full",
    training: TrainingConfig | None = None,
    device: str = "cpu",
    threads: int | None = None,
    max_minutes: float | None = None,
    stream: TextIO | None = None,
) -> list[dict[str, float]]:
    """Train (or go on training) an intention model (module docstring).

    Args:
        data: the intention recording (its train and validation splits are used).
        out: the model file to write.
        variant: ``full``, ``no_details`` or ``last_frame`` (:func:`default_config`).
        training: the training configuration (default :class:`TrainingConfig`).
        device: ``cpu`` or ``cuda``.
        threads: torch's CPU threads (default: torch's own choice).
        max_minutes: stop after the epoch that passes this many minutes.
        stream: where the progress bar and the epochs' lines go (default stderr).

    Returns:
        The per-epoch history (``epoch``, ``train_loss``, ``val_loss``, ``val_map``, ``seconds``).

    Raises:
        rhino_bt.errors.RhinoError: for a recording that is not an intention recording, a
            resume file of another configuration, or a device that is not here.
    """
    training = training or TrainingConfig()
    stream = stream or sys.stderr
    dist = Distributed.from_environment()
    if threads:
        torch.set_num_threads(threads)
    dev = training_device(device, dist, "train intention")
    dist.start(dev)
    started = time.monotonic()

    train = IntentionFrames.load(data, ("train",))
    val = IntentionFrames.load(data, ("validation",))
    norm = train.fit_normalisation()
    config = default_config(train.layout, variant)
    torch.manual_seed(training.seed)
    model = build_model(config).to(dev)
    optimizer = torch.optim.AdamW(model.parameters(), lr=training.lr, weight_decay=training.weight_decay)
    resume = resume_path(out)
    identity = {"config": config.to_json(), "training": training.to_json(), "data": data_digest(data)}
    resumed = load_resume(resume, RESUME_KIND, identity, model, optimizer, ("config", "training", "data"))
    if resumed is not None:
        norm = Normalisation.from_dict(resumed.documents["normalisation"], dim=FEATURE_DIM)
    history = resumed_history(resumed, out, training.epochs, dist, stream)
    net = dist.wrap(model, dev)

    body_np, details_np = train.inputs(norm)
    body, details = torch.as_tensor(body_np, device=dev), torch.as_tensor(details_np, device=dev)
    vb, vd = (torch.as_tensor(a, device=dev) for a in val.inputs(norm))
    labels = torch.as_tensor(train.label, device=dev)
    schedule = Schedule.of(len(train), training.stride, training.batch_size, training.epochs, training.warmup_steps)
    best = Best.of(history, "val_map", larger=True)

    for epoch in range(len(history), training.epochs):
        epoch_started = time.monotonic()
        ends = epoch_order(np.arange(len(train)), training.seed, epoch, training.stride)
        epoch_generator(training.seed, epoch, dist)  # torch's own draws: the features' noise, the dropout
        net.train()
        losses: list[float] = []
        steps = EpochSteps(ends, training.batch_size, dist, f"epoch {epoch + 1}/{training.epochs}", stream, every=20)
        for k, batch in steps:
            idx = torch.as_tensor(train.window_index(batch, config.window), device=dev)
            b, d = body[idx], details[idx]
            if training.features_noise > 0:
                b = b + training.features_noise * torch.randn_like(b)
                d = d + training.features_noise * torch.randn_like(d)
            schedule.apply(optimizer, epoch, k, training.lr)
            loss = F.cross_entropy(net(b, d), labels[idx[:, -1]])
            update(optimizer, loss, model.parameters(), 1.0)
            losses.append(loss.item())
            steps.show(k, losses)
        if not dist.main:
            dist.barrier()
            history.append({"epoch": epoch + 1})
            if dist.main_says(False):  # the main process's --max-minutes
                break
            continue
        val_loss, val_map = _score(model, val, vb, vd)
        seconds = time.monotonic() - epoch_started
        history.append({"epoch": epoch + 1, "train_loss": float(np.mean(losses)), "val_loss": val_loss,
                        "val_map": val_map, "seconds": seconds})
        print(f"epoch {epoch + 1}/{training.epochs}: train loss {np.mean(losses):.4f}, val loss {val_loss:.4f}, "
              f"val mAP {val_map:.4f} ({seconds:.0f} s)", file=stream, flush=True)
        if best.improves(val_map):
            save_model(out, model, norm, _record(data, variant, model, training, history, dist, device))
        save_resume(resume, RESUME_KIND, identity, model, optimizer, history, {"normalisation": norm.to_dict()})
        draw_curves(history, curve_path(out), f"intention model ({variant}) on {data.name}: {len(train)} training "
                    f"frames, {len(val)} validation frames")
        dist.barrier()
        if dist.main_says(out_of_time(started, max_minutes, epoch, training.epochs, out, stream)):
            break
    dist.stop()
    return history


def _record(data: Path, variant: str, model: IntentionModel, training: TrainingConfig,
            history: list[dict[str, float]], dist: Distributed, device: str) -> Mapping[str, Any]:
    return {"variant": variant, **run_record(data, model, asdict(training), history, dist, device)}
