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

import math
import sys
import time
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import torch
import torch.nn.functional as F
from tqdm import tqdm

from rhino_bt.datasets.format import Manifest
from rhino_bt.eval.metrics import mean_ap, per_class_ap
from rhino_bt.eval.plots import draw_curves
from rhino_bt.intent.model.configuration import TrainingConfig, default_config
from rhino_bt.intent.model.features import Normalisation
from rhino_bt.intent.model.frames import IntentionFrames
from rhino_bt.intent.model.modeling import IntentionModel, build_model
from rhino_bt.intent.model.predict import predict_windows
from rhino_bt.intent.model.storage import save_model
from rhino_bt.learn.run import (
    Distributed,
    cosine_lr,
    curve_path,
    data_digest,
    load_resume,
    out_of_time,
    resume_path,
    save_resume,
    training_device,
)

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
    history: list[dict[str, float]] = []
    resume = resume_path(out)
    identity = {"config": config.to_json(), "training": training.to_json(), "data": data_digest(data)}
    resumed = load_resume(resume, RESUME_KIND, identity, model, optimizer, ("config", "training", "data"))
    if resumed is not None:
        history = resumed.history
        norm = Normalisation.from_json(resumed.documents["normalisation"])
        if dist.main:
            print(f"{out}: resuming after epoch {len(history)} of {training.epochs}", file=stream)
    net = dist.wrap(model, dev)

    body_np, details_np = train.inputs(norm)
    body, details = torch.as_tensor(body_np, device=dev), torch.as_tensor(details_np, device=dev)
    vb, vd = (torch.as_tensor(a, device=dev) for a in val.inputs(norm))
    labels = torch.as_tensor(train.label, device=dev)
    per_epoch = math.ceil(len(train) / training.stride)
    steps_per_epoch = math.ceil(per_epoch / training.batch_size)
    total_steps = steps_per_epoch * training.epochs
    local_batch = max(1, training.batch_size // dist.world)
    best = max((h["val_map"] for h in history), default=-1.0)

    for epoch in range(len(history), training.epochs):
        epoch_started = time.monotonic()
        rng = np.random.default_rng([training.seed, epoch])
        ends = np.arange(int(rng.integers(training.stride)), len(train), training.stride)
        ends = ends[rng.permutation(len(ends))]
        torch.manual_seed(training.seed * 100_003 + epoch * 7919 + dist.rank)
        net.train()
        losses = []
        bar = tqdm(range(0, len(ends), training.batch_size), desc=f"epoch {epoch + 1}/{training.epochs}",
                   unit="batch", file=stream, disable=not dist.main, leave=False, dynamic_ncols=True)
        for k, i in enumerate(bar):
            batch = ends[i:i + training.batch_size][dist.rank * local_batch:(dist.rank + 1) * local_batch]
            if not len(batch):
                batch = ends[i:i + 1]
            idx = torch.as_tensor(train.window_index(batch, config.window), device=dev)
            b, d = body[idx], details[idx]
            if training.features_noise > 0:
                b = b + training.features_noise * torch.randn_like(b)
                d = d + training.features_noise * torch.randn_like(d)
            for group in optimizer.param_groups:
                group["lr"] = cosine_lr(epoch * steps_per_epoch + k, total_steps, training.lr, training.warmup_steps)
            loss = F.cross_entropy(net(b, d), labels[idx[:, -1]])
            optimizer.zero_grad(set_to_none=True)
            loss.backward()  # type: ignore[no-untyped-call]
            torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
            optimizer.step()
            losses.append(loss.item())
            if k % 20 == 0:
                bar.set_postfix(loss=f"{np.mean(losses[-20:]):.3f}")
        bar.close()
        if not dist.main:
            dist.barrier()
            history.append({"epoch": epoch + 1})
            continue
        val_loss, val_map = _score(model, val, vb, vd)
        seconds = time.monotonic() - epoch_started
        history.append({"epoch": epoch + 1, "train_loss": float(np.mean(losses)), "val_loss": val_loss,
                        "val_map": val_map, "seconds": seconds})
        print(f"epoch {epoch + 1}/{training.epochs}: train loss {np.mean(losses):.4f}, val loss {val_loss:.4f}, "
              f"val mAP {val_map:.4f} ({seconds:.0f} s)", file=stream, flush=True)
        if val_map > best:
            best = val_map
            save_model(out, model, norm, _record(data, variant, model, training, history, dist, device))
        save_resume(resume, RESUME_KIND, identity, model, optimizer, history, {"normalisation": norm.to_json()})
        draw_curves(history, curve_path(out), f"intention model ({variant}) on {data.name}: {len(train)} training "
                    f"frames, {len(val)} validation frames")
        dist.barrier()
        if out_of_time(started, max_minutes, epoch, training.epochs, out, stream):
            break
    dist.stop()
    return history


def _record(data: Path, variant: str, model: IntentionModel, training: TrainingConfig,
            history: list[dict[str, float]], dist: Distributed, device: str) -> Mapping[str, Any]:
    manifest = Manifest.load(data)
    return {
        "variant": variant, "data": str(data), "data_commit": manifest.commit, "data_command": dict(manifest.command),
        "training": asdict(training), "history": history, "processes": dist.world, "device": device,
        "threads": torch.get_num_threads(), "torch": torch.__version__, "seconds": sum(h.get("seconds", 0.0)
                                                                                     for h in history),
        "parameters": sum(p.numel() for p in model.parameters()),
    }
