"""Checkpoints: safetensors files whose metadata say what they are.

Every learned part of rhino-bt is stored the same way, so a file can be opened without running
any of its code (no pickle):

- the tensors are the model's ``state_dict`` (and, in a training run's resume file, the
  optimiser's state under ``optimizer/``);
- the metadata (strings, as safetensors keeps them) hold ``rhino_bt.kind`` (``intention``,
  ...), ``rhino_bt.format`` (:data:`CHECKPOINT_FORMAT`) and JSON documents: the configuration,
  the feature normalisation, how it was trained.

:func:`load_checkpoint` turns every way a file can be wrong (missing, truncated, another kind,
another format) into a :class:`CheckpointError` that names the file and says what to do.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError, safe_open
from safetensors.torch import load_file, save_file

from rhino_bt.errors import RhinoError

CHECKPOINT_FORMAT = "1"
"""The version of this layout of tensors and metadata."""


TRAINED_BY: dict[str, str] = {"intention": "rhino-bt train intention", "act": "rhino-bt train skills",
                              "motion-diffusion": "rhino-bt train motions",
                              "motion-encoder": "rhino-bt train motion-encoder"}
"""The command that makes a checkpoint of each kind (for the errors' hints)."""


class CheckpointError(RhinoError):
    """A checkpoint that cannot be used: missing, unreadable, or of another kind."""


@dataclass(frozen=True)
class Checkpoint:
    """A loaded checkpoint.

    Args:
        path: the file.
        kind: what it holds (``intention``).
        tensors: its tensors by name.
        documents: its JSON metadata documents, parsed, by name.
    """

    path: Path
    kind: str
    tensors: Mapping[str, torch.Tensor]
    documents: Mapping[str, Any]

    def document(self, name: str) -> Any:
        """The metadata document ``name``.

        Raises:
            CheckpointError: when the file has none of that name.
        """
        if name not in self.documents:
            raise CheckpointError(f"{self.path}: no {name!r} in its metadata; train it again with this rhino-bt")
        return self.documents[name]

    def load_weights(self, model: torch.nn.Module) -> None:
        """Its tensors into ``model``'s weights and buffers, then eval mode.

        Each tensor is cast to the dtype of the weight it fills (a compact float16 file into
        float32 weights).

        Args:
            model: the network its configuration builds.

        Raises:
            CheckpointError: when the tensors do not fit the network (names or shapes).
        """
        try:
            model.load_state_dict(dict(self.tensors))
        except RuntimeError as exc:
            raise CheckpointError(f"{self.path}: its weights do not fit its configuration ({exc}); "
                                  "train it again") from exc
        model.eval()


def save_checkpoint(path: Path, kind: str, tensors: Mapping[str, torch.Tensor], documents: Mapping[str, Any]) -> None:
    """Write a checkpoint whole or not at all (a temporary file, then a rename).

    Args:
        path: where to write it.
        kind: what it holds.
        tensors: the tensors (made contiguous and moved to the CPU here).
        documents: JSON-serialisable metadata documents.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    metadata = {"rhino_bt.kind": kind, "rhino_bt.format": CHECKPOINT_FORMAT}
    metadata.update({f"rhino_bt.{name}": json.dumps(doc, sort_keys=True) for name, doc in documents.items()})
    tmp = path.with_name(path.name + ".part")
    save_file({k: v.detach().to("cpu").contiguous() for k, v in tensors.items()}, str(tmp), metadata=metadata)
    os.replace(tmp, path)


def load_checkpoint(path: Path, kind: str) -> Checkpoint:
    """Read a checkpoint of ``kind``.

    Raises:
        CheckpointError: when the file is missing, is not a safetensors file, or holds another
            kind or format.
    """
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint; train it ({TRAINED_BY.get(kind, 'rhino-bt train')}) or "
                              "give another path")
    try:
        tensors = load_file(str(path))
        with safe_open(str(path), framework="pt") as f:
            metadata = f.metadata() or {}
    except (SafetensorError, OSError, ValueError) as exc:
        raise CheckpointError(f"{path}: not a readable safetensors checkpoint ({exc}); train it again") from exc
    found = metadata.get("rhino_bt.kind")
    if found != kind:
        raise CheckpointError(f"{path}: holds {found or 'no rhino-bt model'!s}, expected {kind!r}")
    if metadata.get("rhino_bt.format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: checkpoint format {metadata.get('rhino_bt.format')}, this rhino-bt reads "
                              f"{CHECKPOINT_FORMAT}; train it again")
    documents: dict[str, Any] = {}
    for key, value in metadata.items():
        if key.startswith("rhino_bt.") and key not in ("rhino_bt.kind", "rhino_bt.format"):
            try:
                documents[key.removeprefix("rhino_bt.")] = json.loads(value)
            except json.JSONDecodeError as exc:
                raise CheckpointError(f"{path}: metadata {key!r} is not JSON ({exc}); train it again") from exc
    return Checkpoint(path, kind, tensors, documents)


def optimizer_state(optimizer: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """An optimiser's state as tensors (``optimizer/<param>/<name>``) and a JSON document (the
    parameter groups and the non-tensor values), for a resume file."""
    state = optimizer.state_dict()
    tensors: dict[str, torch.Tensor] = {}
    scalars: dict[str, dict[str, Any]] = {}
    for index, values in state["state"].items():
        for name, value in values.items():
            if isinstance(value, torch.Tensor):
                tensors[f"optimizer/{index}/{name}"] = value
            else:
                scalars.setdefault(str(index), {})[name] = value
    return tensors, {"param_groups": state["param_groups"], "scalars": scalars}


def restore_optimizer(optimizer: torch.optim.Optimizer, tensors: Mapping[str, torch.Tensor],
                      document: Mapping[str, Any]) -> None:
    """Load what :func:`optimizer_state` saved into ``optimizer``."""
    state: dict[int, dict[str, Any]] = {}
    for key, value in tensors.items():
        if key.startswith("optimizer/"):
            _, index, name = key.split("/", 2)
            state.setdefault(int(index), {})[name] = value
    for index, values in document.get("scalars", {}).items():
        state.setdefault(int(index), {}).update(values)
    optimizer.load_state_dict({"state": state, "param_groups": document["param_groups"]})
