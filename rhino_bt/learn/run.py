"""What every training command of rhino-bt shares: processes, devices, files, the schedule, resuming.

A training run (``rhino-bt train intention``, ``rhino-bt train skills``) writes three files beside
each other:

- the model file ``OUT`` (``*.safetensors``), rewritten whenever the validation score is the best
  so far;
- the *resume file* (:func:`resume_path`): weights, optimiser, the history of the epochs so far
  and the run's *identity* (its configuration, and the data's :func:`data_digest`). The same
  command again goes on from the last whole epoch; a run of another identity into the same
  file is refused, naming what differs, never silently mixed (a finished run on an older
  recording is not taken for this one's);
- the training curve (:func:`curve_path`), a PNG drawn after every epoch.

Under ``torchrun`` each process reads its rank from the environment (:class:`Distributed`);
the first one scores, saves and draws.
"""

from __future__ import annotations

import hashlib
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import torch

from rhino_bt.checkpoint import load_checkpoint, optimizer_state, restore_optimizer, save_checkpoint
from rhino_bt.datasets.format import Manifest
from rhino_bt.errors import RhinoError


def data_digest(directory: Path) -> str:
    """A recording's fingerprint: the sha256 over its manifest's files and their sha256s (the same
    recording again gives the same digest; another recording into the same folder does not)."""
    digest = hashlib.sha256()
    for entry in Manifest.load(directory).files:
        digest.update(f"{entry.path}\0{entry.sha256}\n".encode())
    return digest.hexdigest()


def resume_path(out: Path) -> Path:
    """The resume file of a model file (``m.safetensors`` -> ``m.resume.safetensors``)."""
    return out.with_name(out.name.removesuffix(".safetensors") + ".resume.safetensors")


def curve_path(out: Path) -> Path:
    """The training-curve PNG of a model file (``m.safetensors`` -> ``m.curve.png``)."""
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

    def start(self, device: torch.device) -> None:
        """Join the job's process group (nothing for one process alone)."""
        if self.world > 1:
            torch.distributed.init_process_group("nccl" if device.type == "cuda" else "gloo")

    def barrier(self) -> None:
        """Wait for every process (nothing for one process alone)."""
        if self.world > 1:
            torch.distributed.barrier()

    def stop(self) -> None:
        """Leave the process group (nothing for one process alone)."""
        if self.world > 1:
            torch.distributed.destroy_process_group()

    def wrap(self, model: torch.nn.Module, device: torch.device) -> torch.nn.Module:
        """The module to train: ``model`` itself, or under DistributedDataParallel in a job."""
        if self.world == 1:
            return model
        ids = [device.index] if device.type == "cuda" else None
        return torch.nn.parallel.DistributedDataParallel(model, device_ids=ids)


def training_device(name: str, dist: Distributed, command: str) -> torch.device:
    """The device a training command asked for.

    Args:
        name: ``cpu`` or ``cuda``.
        dist: this process's place (its GPU is its local rank).
        command: the command, for the error (``train intention``).

    Raises:
        rhino_bt.errors.RhinoError: for ``cuda`` without a CUDA device, or another name.
    """
    if name == "cuda":
        if not torch.cuda.is_available():
            raise RhinoError(f"{command} --device cuda: no CUDA device here (this torch is "
                             f"{torch.__version__}); use --device cpu")
        return torch.device("cuda", dist.local_rank)
    if name != "cpu":
        raise RhinoError(f"{command} --device {name}: expected cpu or cuda")
    return torch.device("cpu")


def out_of_time(started: float, max_minutes: float | None, epoch: int, epochs: int, out: Path,
                stream: TextIO) -> bool:
    """Whether a run in pieces stops after ``epoch`` (0-based): ``max_minutes`` have passed since
    ``started`` (``time.monotonic()``) and epochs are left; says so on ``stream``."""
    if max_minutes is None or (time.monotonic() - started) / 60 <= max_minutes or epoch + 1 >= epochs:
        return False
    print(f"{out}: stopped after epoch {epoch + 1} (--max-minutes {max_minutes:g}); the same command goes on",
          file=stream)
    return True


def cosine_lr(step: int, total: int, peak: float, warmup_steps: int) -> float:
    """Linear warm-up to ``peak``, then cosine decay to a tenth of it at ``total`` steps."""
    if step < warmup_steps:
        return peak * (step + 1) / warmup_steps
    progress = min(1.0, (step - warmup_steps) / max(1, total - warmup_steps))
    return peak * (0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * progress)))


@dataclass(frozen=True)
class Resumed:
    """What a resume file gives back: the epochs so far and the documents saved beside them."""

    history: list[dict[str, float]]
    documents: Mapping[str, Any]


def load_resume(
    path: Path, kind: str, identity: Mapping[str, Any], model: torch.nn.Module, optimizer: torch.optim.Optimizer,
    compare: Sequence[str],
) -> Resumed | None:
    """Restore a run from its resume file, or None when there is none.

    Args:
        path: the resume file (:func:`resume_path`).
        kind: its checkpoint kind (``intention-training``).
        identity: this run's identity (JSON-able).
        model: restored in place.
        optimizer: restored in place.
        compare: the identity's keys that must be equal to go on.

    Raises:
        rhino_bt.errors.RhinoError: when the file is of a run whose ``compare`` keys differ.
        rhino_bt.checkpoint.CheckpointError: for a file that is not a resume file of ``kind``.
    """
    if not path.is_file():
        return None
    state = load_checkpoint(path, kind)
    before = state.document("identity")
    differs = [k for k in compare if before.get(k) != identity.get(k)]
    if differs:
        raise RhinoError(f"{path}: a training run of another {' and '.join(differs)} is there; give another "
                         "--out, or delete that file to start again")
    model.load_state_dict({k.removeprefix("model/"): v for k, v in state.tensors.items() if k.startswith("model/")})
    restore_optimizer(optimizer, state.tensors, state.document("optimizer"))
    documents = {k: state.document(k) for k in state.documents if k not in ("identity", "optimizer", "history")}
    return Resumed(list(state.document("history")), documents)


def save_resume(
    path: Path, kind: str, identity: Mapping[str, Any], model: torch.nn.Module, optimizer: torch.optim.Optimizer,
    history: Sequence[Mapping[str, float]], documents: Mapping[str, Any] | None = None,
) -> None:
    """Write a run's resume file (weights, optimiser, history, identity and ``documents``)."""
    opt_tensors, opt_doc = optimizer_state(optimizer)
    tensors = {**{f"model/{k}": v for k, v in model.state_dict().items()}, **opt_tensors}
    save_checkpoint(path, kind, tensors, {"identity": dict(identity), "optimizer": opt_doc,
                                          "history": list(history), **dict(documents or {})})
