"""What every training command of rhino-bt shares: processes, devices, files, the schedule, resuming.

A training run (``rhino-bt train intention``, ``rhino-bt train skills``) writes three files beside
each other:

- the model file ``OUT`` (``*.safetensors``), rewritten whenever the validation score is the best
  so far;
- the *resume file* (:func:`resume_path`): weights, optimiser, the history of the epochs so far
  and the run's *identity* (its configuration, and the data's :func:`data_digest`). The same
  command again goes on from the last whole epoch (:func:`load_resume`, :func:`resumed_history`);
  a run of another identity into the same file is refused, naming what differs, never silently
  mixed (a finished run on an older recording is not taken for this one's);
- the training curve (:func:`curve_path`), a PNG drawn after every epoch.

Under ``torchrun`` each process reads its rank from the environment (:class:`Distributed`);
the first one scores, saves and draws.

The epoch loop of every training is built of the same pieces: the epoch's order of samples
(:func:`epoch_order`), torch seeded for the epoch and the process (:func:`epoch_generator`),
the steps over that order behind a progress bar, each process taking its share of a batch
(:class:`EpochSteps`, :meth:`Distributed.share`), the learning rate of each step
(:class:`Schedule`), one update (:func:`update`), the best validation score so far
(:class:`Best`, :func:`best_epoch`) and what every model file's training record says
(:func:`run_record`).
"""

from __future__ import annotations

import hashlib
import math
import os
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import torch
from tqdm import tqdm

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
    device: torch.device = field(default_factory=lambda: torch.device("cpu"))
    """Where the job's collective operations run (set by :meth:`start`)."""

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
        self.device = device
        if self.world > 1:
            torch.distributed.init_process_group("nccl" if device.type == "cuda" else "gloo")

    def main_says(self, flag: bool) -> bool:
        """The main process's ``flag``, on every process (its own for one process alone).

        Only the main process keeps the clock of ``--max-minutes``; the others must stop after
        the same epoch, or they wait in the next one for a process that has left.
        """
        if self.world == 1:
            return flag
        value = torch.tensor([int(flag)], device=self.device)
        torch.distributed.broadcast(value, src=0)
        return bool(value.item())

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

    def share(self, batch: np.ndarray, batch_size: int) -> np.ndarray:
        """This process's part of one step's samples.

        Args:
            batch: the step's samples over all processes (at most ``batch_size``).
            batch_size: the batch size over all processes.

        Returns:
            The rank's ``batch_size // world`` samples (at least one); the batch's first sample
            where a short last batch leaves this rank none (every process must take the step).
        """
        local = max(1, batch_size // self.world)
        mine = batch[self.rank * local:(self.rank + 1) * local]
        return mine if len(mine) else batch[:1]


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
class Schedule:
    """The learning rate of every step of a run (:func:`cosine_lr` over all its epochs).

    Args:
        steps_per_epoch: the steps of one epoch.
        total_steps: the steps of the whole run.
        warmup_steps: steps of linear warm-up.
    """

    steps_per_epoch: int
    total_steps: int
    warmup_steps: int

    @classmethod
    def of(cls, samples: int, stride: int, batch_size: int, epochs: int, warmup_steps: int) -> Schedule:
        """The schedule of ``epochs`` epochs over every ``stride``-th of ``samples`` samples.

        Args:
            samples: the samples an epoch takes every ``stride``-th of.
            stride: as :func:`epoch_order`.
            batch_size: samples per step (over all processes).
            epochs: the run's epochs.
            warmup_steps: steps of linear warm-up.

        Returns:
            The schedule.
        """
        steps_per_epoch = math.ceil(math.ceil(samples / stride) / batch_size)
        return cls(steps_per_epoch, steps_per_epoch * epochs, warmup_steps)

    def apply(self, optimizer: torch.optim.Optimizer, epoch: int, step: int, peak: float | None = None) -> None:
        """Set every parameter group's learning rate for ``step`` (0-based) of ``epoch`` (0-based).

        Args:
            optimizer: its groups' ``lr`` are set.
            epoch: the epoch.
            step: the step within the epoch.
            peak: the peak learning rate of every group; None: each group's own ``"peak"`` entry
                (groups of different rates, e.g. a backbone's).
        """
        for group in optimizer.param_groups:
            group["lr"] = cosine_lr(epoch * self.steps_per_epoch + step, self.total_steps,
                                    group["peak"] if peak is None else peak, self.warmup_steps)


def epoch_order(samples: np.ndarray, seed: int, epoch: int, stride: int) -> np.ndarray:
    """The samples one epoch visits, in the order it visits them.

    Args:
        samples: the run's samples (their indices or anchors).
        seed: the run's seed.
        epoch: the epoch (0-based).
        stride: the epoch takes every ``stride``-th sample.

    Returns:
        Every ``stride``-th of ``samples`` from a random offset (so that the epochs see different
        samples), shuffled; drawn from a generator of ``(seed, epoch)`` alone, so that a resumed
        run visits what it would have visited without the stop.
    """
    rng = np.random.default_rng([seed, epoch])
    order = samples[int(rng.integers(stride))::stride]
    return order[rng.permutation(len(order))]


def epoch_generator(seed: int, epoch: int, dist: Distributed, device: torch.device | None = None
                    ) -> torch.Generator:
    """Seed torch for one epoch of one process, and a generator of the same seed.

    Args:
        seed: the run's seed.
        epoch: the epoch (0-based).
        dist: this process's place (every process draws other noise).
        device: the generator's device (default the CPU).

    Returns:
        A generator for the training's own draws; torch's global generators (dropout,
        ``randn_like``) are seeded with the same seed. A resumed run draws as it would have
        without the stop.
    """
    epoch_seed = seed * 100_003 + epoch * 7919 + dist.rank
    torch.manual_seed(epoch_seed)
    return torch.Generator(device=device or "cpu").manual_seed(epoch_seed)


class EpochSteps:
    """One epoch's steps over its order, this process's share of each batch, behind a progress bar.

    Iterating gives ``(step, samples)``: the 0-based step and this process's samples of it
    (:meth:`Distributed.share`); the bar (on the first process only) closes after the last step.

    Args:
        order: the epoch's samples (:func:`epoch_order`).
        batch_size: samples per step (over all processes).
        dist: this process's place.
        desc: the bar's label (``motions epoch 3/30``).
        stream: where the bar goes.
        every: the bar shows the mean loss of the last ``every`` steps every ``every`` steps.
    """

    def __init__(self, order: np.ndarray, batch_size: int, dist: Distributed, desc: str, stream: TextIO,
                 every: int = 10) -> None:
        self.order = order
        self.batch_size = batch_size
        self.dist = dist
        self.every = every
        self.bar = tqdm(range(0, len(order), batch_size), desc=desc, unit="batch", file=stream, disable=not dist.main,
                        leave=False, dynamic_ncols=True)

    def __iter__(self) -> Iterator[tuple[int, np.ndarray]]:
        for step, start in enumerate(self.bar):
            yield step, self.dist.share(self.order[start:start + self.batch_size], self.batch_size)
        self.bar.close()

    def show(self, step: int, losses: Sequence[float]) -> None:
        """Show the mean of the last losses on the bar, every ``every`` steps.

        Args:
            step: the step just taken.
            losses: the epoch's losses so far.
        """
        if step % self.every == 0:
            self.bar.set_postfix(loss=f"{np.mean(losses[-self.every:]):.3f}")


def update(optimizer: torch.optim.Optimizer, loss: torch.Tensor, parameters: Iterable[torch.nn.Parameter],
           max_norm: float) -> None:
    """One optimiser step on ``loss``: the gradients cleared, back-propagated, clipped to a norm of
    ``max_norm`` over ``parameters`` (a bad batch does not throw the weights far), applied."""
    optimizer.zero_grad(set_to_none=True)
    loss.backward()  # type: ignore[no-untyped-call]
    torch.nn.utils.clip_grad_norm_(parameters, max_norm)
    optimizer.step()


def best_epoch(history: Sequence[Mapping[str, float]], key: str, *, larger: bool = False
               ) -> Mapping[str, float] | None:
    """The epoch of ``history`` with the best ``key``.

    Args:
        history: the epochs so far.
        key: the score (``val_loss``); epochs without it (other processes') are passed over.
        larger: whether a larger score is better (an mAP) rather than a smaller one (a loss).

    Returns:
        The first epoch of the best score, or None when no epoch has one.
    """
    scored = [h for h in history if key in h]
    if not scored:
        return None
    return (max if larger else min)(scored, key=lambda h: h[key])


@dataclass
class Best:
    """The best validation score so far, which a new epoch must beat to rewrite the model file.

    Args:
        value: the best score so far (infinitely bad before the first).
        larger: whether a larger score is better.
    """

    value: float
    larger: bool = False

    @classmethod
    def of(cls, history: Sequence[Mapping[str, float]], key: str, *, larger: bool = False) -> Best:
        """The best ``key`` of a (resumed) run's ``history`` (:func:`best_epoch`)."""
        best = best_epoch(history, key, larger=larger)
        if best is None:
            return cls(-math.inf if larger else math.inf, larger)
        return cls(best[key], larger)

    def improves(self, value: float) -> bool:
        """Whether ``value`` beats the best so far; it is the best so far then."""
        better = value > self.value if self.larger else value < self.value
        if better:
            self.value = value
        return better


def run_record(data: Path, model: torch.nn.Module, training: Mapping[str, Any], history: Sequence[Mapping[str, float]],
               dist: Distributed, device: str) -> dict[str, Any]:
    """What every model file's training record says of its run (each training adds its own).

    Args:
        data: the recording trained on (its manifest's commit and command are recorded).
        model: the model (its parameters are counted).
        training: the training configuration as a dict.
        history: the epochs so far.
        dist: the run's processes.
        device: the device's name (``cpu``, ``cuda``).

    Returns:
        The record's common part: the data, the training, the history, the processes, device,
        threads and torch, the seconds trained and the parameters.
    """
    manifest = Manifest.load(data)
    return {
        "data": str(data), "data_commit": manifest.commit, "data_command": dict(manifest.command),
        "training": dict(training), "history": list(history), "processes": dist.world, "device": device,
        "threads": torch.get_num_threads(), "torch": torch.__version__,
        "seconds": sum(h.get("seconds", 0.0) for h in history),
        "parameters": sum(p.numel() for p in model.parameters()),
    }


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


def resumed_history(resumed: Resumed | None, out: Path, epochs: int, dist: Distributed, stream: TextIO
                    ) -> list[dict[str, float]]:
    """The epochs a run goes on after: a resumed run's (the first process says so), or none.

    Args:
        resumed: what :func:`load_resume` gave back.
        out: the model file (named in the line).
        epochs: the run's epochs.
        dist: this process's place.
        stream: where the line goes.

    Returns:
        The resumed run's history, or a new empty one.
    """
    if resumed is None:
        return []
    if dist.main:
        print(f"{out}: resuming after epoch {len(resumed.history)} of {epochs}", file=stream)
    return resumed.history


def save_resume(
    path: Path, kind: str, identity: Mapping[str, Any], model: torch.nn.Module, optimizer: torch.optim.Optimizer,
    history: Sequence[Mapping[str, float]], documents: Mapping[str, Any] | None = None,
) -> None:
    """Write a run's resume file (weights, optimiser, history, identity and ``documents``)."""
    opt_tensors, opt_doc = optimizer_state(optimizer)
    tensors = {**{f"model/{k}": v for k, v in model.state_dict().items()}, **opt_tensors}
    save_checkpoint(path, kind, tensors, {"identity": dict(identity), "optimizer": opt_doc,
                                          "history": list(history), **dict(documents or {})})
