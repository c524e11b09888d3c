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
import os
import sys
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import torch
import torch.nn.functional as F
from tqdm import tqdm

from rhino_bt.checkpoint import load_checkpoint, optimizer_state, restore_optimizer, save_checkpoint
from rhino_bt.datasets.format import Manifest
from rhino_bt.errors import RhinoError
from rhino_bt.eval.metrics import mean_ap, per_class_ap
from rhino_bt.eval.plots import draw_curves
from rhino_bt.intent.model.configuration import TrainingConfig, default_config
from rhino_bt.intent.model.features import Normalisation
from rhino_bt.intent.model.frames import IntentionFrames
from rhino_bt.intent.model.modeling import IntentionModel, build_model
from rhino_bt.intent.model.predict import predict_windows
from rhino_bt.intent.model.storage import save_model

RESUME_KIND = "intention-training"
"""The checkpoint kind of a resume file."""
VALIDATION_STRIDE = 3
"""Validation scores every third window (neighbouring windows are nearly the same)."""


def resume_path(out: Path) -> Path:
    """The resume file of a model file."""
    return out.with_name(out.name.removesuffix(".safetensors") + ".resume.safetensors")


def curve_path(out: Path) -> Path:
    """The training-curve PNG of a model file."""
    return out.with_name(out.name.removesuffix(".safetensors") + ".curve.png")


@dataclass
class Distributed:
    """This process's place in a ``torchrun`` job (one process alone: rank 0 of 1)."""

    rank: int = 0
    world: int = 1
    local_rank: int = 0

    @classmethod
    def from_environment(cls) -> Distributed:
        """Read torchrun's ``RANK``, ``WORLD_SIZE`` and ``LOCAL_RANK``."""
        return cls(int(os.environ.get("RANK", 0)), int(os.environ.get("WORLD_SIZE", 1)),
                   int(os.environ.get("LOCAL_RANK", 0)))

    @property
    def main(self) -> bool:
        """Whether this process scores, saves and reports."""
        return self.rank == 0


def learning_rate(step: int, total: int, training: TrainingConfig) -> float:
    """Linear warm-up, then cosine decay to a tenth of the peak."""
    if step < training.warmup_steps:
        return training.lr * (step + 1) / training.warmup_steps
    progress = min(1.0, (step - training.warmup_steps) / max(1, total - training.warmup_steps))
    return training.lr * (0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * progress)))


def _device(name: str, dist: Distributed) -> torch.device:
    if name == "cuda":
        if not torch.cuda.is_available():
            raise RhinoError("train intention --device cuda: no CUDA device here (this torch is "
                             f"{torch.__version__}); use --device cpu")
        return torch.device("cuda", dist.local_rank)
    if name != "cpu":
        raise RhinoError(f"train intention --device {name}: expected cpu or cuda")
    return torch.device("cpu")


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
    dev = _device(device, dist)
    if dist.world > 1:
        torch.distributed.init_process_group("nccl" if dev.type == "cuda" else "gloo")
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
    identity = {"config": config.to_json(), "training": training.to_json(), "data": str(data)}
    if resume.is_file():
        state = load_checkpoint(resume, RESUME_KIND)
        before = state.document("identity")
        differs = [k for k in ("config", "training") if before.get(k) != identity[k]]
        if differs:
            raise RhinoError(f"{resume}: a training run of another {' and '.join(differs)} is there; give another "
                             "--out, or delete that file to start again")
        model.load_state_dict({k.removeprefix("model/"): v for k, v in state.tensors.items() if k.startswith("model/")})
        restore_optimizer(optimizer, state.tensors, state.document("optimizer"))
        history = list(state.document("history"))
        norm = Normalisation.from_json(state.document("normalisation"))
        if dist.main:
            print(f"{out}: resuming after epoch {len(history)} of {training.epochs}", file=stream)
    net: torch.nn.Module = model
    if dist.world > 1:
        net = torch.nn.parallel.DistributedDataParallel(model, device_ids=[dev.index] if dev.type == "cuda" else None)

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
                group["lr"] = learning_rate(epoch * steps_per_epoch + k, total_steps, training)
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
            if dist.world > 1:
                torch.distributed.barrier()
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
        opt_tensors, opt_doc = optimizer_state(optimizer)
        save_checkpoint(resume, RESUME_KIND, {**{f"model/{k}": v for k, v in model.state_dict().items()},
                                              **opt_tensors},
                        {"identity": identity, "optimizer": opt_doc, "history": history,
                         "normalisation": norm.to_json()})
        draw_curves(history, curve_path(out), f"intention model ({variant}) on {data.name}: {len(train)} training "
                    f"frames, {len(val)} validation frames")
        if dist.world > 1:
            torch.distributed.barrier()
        if max_minutes is not None and (time.monotonic() - started) / 60 > max_minutes and epoch + 1 < training.epochs:
            print(f"{out}: stopped after epoch {epoch + 1} (--max-minutes {max_minutes:g}); the same command goes on",
                  file=stream)
            break
    if dist.world > 1:
        torch.distributed.destroy_process_group()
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
