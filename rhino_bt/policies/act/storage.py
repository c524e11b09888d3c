"""An ACT skill policy on disk: its weights, configuration, normalisation and joints in one file.

The file (``kind`` ``act``, :mod:`rhino_bt.checkpoint`) holds the policy's ``state_dict`` and
five metadata documents:

- ``config``: the :class:`~rhino_bt.policies.act.configuration.ACTConfig`;
- ``normalisation``: the :class:`ACTNormalisation` of the training set (the policy reads and
  writes normalised joints, the robot does not), ``{"state": {"mean": [...], "std": [...]},
  "action": {...}}``;
- ``training``: how it was trained (free: the command, the data, the losses, the time);
- ``skill``: the skill it performs;
- ``joints``: the names of the state's joints and of the action's, in the vectors' order;
- ``views``: each camera view it looks through (:class:`~rhino_bt.signals.CameraSpec`: camera,
  crop, size), as recorded: a run asks its backend for exactly these.

:func:`load_act` refuses a file of another kind, weights that do not fit the configuration and
joint lists that do not fit its widths, naming the file and saying what to do.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rhino_bt.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from rhino_bt.normalisation import Normalisation, NormalisationParts
from rhino_bt.policies.act.configuration import ACTConfig
from rhino_bt.policies.act.modeling import ACTPolicy
from rhino_bt.signals import CameraSpec

KIND = "act"
"""The checkpoint kind of an ACT skill policy."""


@dataclass(frozen=True)
class ACTNormalisation(NormalisationParts):
    """Per-joint mean and standard deviation of the training set's states and actions.

    The policy reads ``state.normalise(q)`` and gives actions that ``action.unnormalise`` takes
    back to joint targets. Its document is ``{"state": {"mean", "std"}, "action": {...}}``
    (:class:`~rhino_bt.normalisation.NormalisationParts`).

    Args:
        state: the joint state's (``state_dim``).
        action: an action's (``action_dim``).
    """

    state: Normalisation
    action: Normalisation

    @classmethod
    def identity(cls, state_dim: int, action_dim: int) -> ACTNormalisation:
        """Joints read and given as they are (a policy not trained yet).

        Args:
            state_dim: width of the joint state.
            action_dim: width of one action.

        Returns:
            The normalisation.
        """
        return cls(Normalisation.identity(state_dim), Normalisation.identity(action_dim))

    @classmethod
    def fit(cls, states: np.ndarray, actions: np.ndarray) -> ACTNormalisation:
        """The normalisation of a training set.

        Args:
            states: (..., state_dim) joint states.
            actions: (..., action_dim) actions (frames, or chunks of them).

        Returns:
            The means and stds (at least :data:`~rhino_bt.normalisation.STD_FLOOR`), over every row.

        Raises:
            ValueError: for an empty set or non-finite values, naming the state or the action.
        """
        parts: dict[str, Normalisation] = {}
        for part, values in (("state", states), ("action", actions)):
            try:
                parts[part] = Normalisation.fit(values)
            except ValueError as exc:
                raise ValueError(f"the {part}s: {exc}") from exc
        return cls(**parts)


@dataclass(frozen=True)
class LoadedACT:
    """A policy read from its file, in eval mode.

    Args:
        model: the network.
        config: its configuration.
        norm: the training set's normalisation.
        skill: the skill it performs.
        state_joints: the names of the state's joints, in order.
        action_joints: the names of the action's joints, in order.
        training: how it was trained (its ``training`` document).
        path: the file.
        views: the camera views it reads, in ``config.image_views`` order.
    """

    model: ACTPolicy
    config: ACTConfig
    norm: ACTNormalisation
    skill: str
    state_joints: tuple[str, ...]
    action_joints: tuple[str, ...]
    training: Mapping[str, Any]
    path: Path
    views: tuple[CameraSpec, ...] = ()


def _check_layout(config: ACTConfig, norm: ACTNormalisation, state_joints: Sequence[str],
                  action_joints: Sequence[str]) -> None:
    """Raise ValueError when the joints or the normalisation do not fit the configuration's widths."""
    if len(state_joints) != config.state_dim or norm.state.dim != config.state_dim:
        raise ValueError(f"the state is {config.state_dim} wide, but {len(state_joints)} state joints and a "
                         f"{norm.state.dim}-wide state normalisation were given")
    if len(action_joints) != config.action_dim or norm.action.dim != config.action_dim:
        raise ValueError(f"an action is {config.action_dim} wide, but {len(action_joints)} action joints and a "
                         f"{norm.action.dim}-wide action normalisation were given")
    if not all(isinstance(j, str) for j in (*state_joints, *action_joints)):
        raise ValueError("joint names must be strings")


def save_act(path: Path, model: ACTPolicy, norm: ACTNormalisation, *, skill: str, state_joints: Sequence[str],
             action_joints: Sequence[str], training: Mapping[str, Any], views: Sequence[CameraSpec] = (),
             compact: bool = True) -> None:
    """Write a policy with everything needed to run it to ``path`` (whole or not at all).

    ``compact`` writes what running it needs, in half the bytes and without the CVAE's encoder:
    the weights as float16 (read back as float32), and the configuration with ``use_vae`` off,
    which predicts the same (at run time the latent is zero either way; ``training`` keeps
    ``trained_with_vae``). A skill's file is then about 7 MB instead of 22, and every skill of
    both scenarios fits the 200 MB the repository allows for them. The training's resume file
    keeps everything.

    Args:
        path: the file (``.safetensors``).
        model: the policy.
        norm: its training set's normalisation.
        skill: the skill it performs.
        state_joints: the names of the state's joints, in order.
        action_joints: the names of the action's joints, in order.
        training: how it was trained (JSON-serialisable).
        views: the camera views of ``model.config.image_views``, in that order.
        compact: float16 weights without the CVAE encoder (above).

    Raises:
        ValueError: when the joints, the normalisation or the views do not fit the configuration.
    """
    _check_layout(model.config, norm, state_joints, action_joints)
    if tuple(v.name for v in views) != model.config.image_views:
        raise ValueError(f"the views {[v.name for v in views]} are not the configuration's {model.config.image_views}")
    config, tensors, record = model.config, dict(model.state_dict()), dict(training)
    if compact:
        record["trained_with_vae"] = config.use_vae
        config = replace(config, use_vae=False)
        tensors = {k: v.to(torch.float16) if v.is_floating_point() else v for k, v in tensors.items()
                   if not k.startswith("vae_encoder")}
    save_checkpoint(path, KIND, tensors, {
        "config": config.to_dict(), "normalisation": norm.to_dict(), "training": record,
        "skill": skill, "joints": {"state": list(state_joints), "action": list(action_joints)},
        "views": [asdict(v) for v in views],
    })


def load_act(path: Path, skill: str | None = None) -> LoadedACT:
    """Read a policy; with ``skill``, check it performs that skill.

    Args:
        path: the file.
        skill: the skill it must perform; None: any.

    Returns:
        The policy in eval mode, with its configuration, normalisation, skill and joints.

    Raises:
        rhino_bt.checkpoint.CheckpointError: for a missing or unreadable file, another kind, a bad
            document, weights that do not fit the configuration, or another skill.
    """
    checkpoint = load_checkpoint(path, KIND)
    try:
        config = ACTConfig.from_dict(checkpoint.document("config"))
        norm = ACTNormalisation.from_dict(checkpoint.document("normalisation"))
        joints = checkpoint.document("joints")
        found = checkpoint.document("skill")
        if not isinstance(found, str) or not isinstance(joints, Mapping):
            raise ValueError("its skill is not a name or its joints are not {'state': [...], 'action': [...]}")
        state_joints, action_joints = tuple(joints["state"]), tuple(joints["action"])
        _check_layout(config, norm, state_joints, action_joints)
        views = tuple(CameraSpec(**{**v, "crop": tuple(v["crop"])}) for v in checkpoint.documents.get("views", []))
        if config.image_views and tuple(v.name for v in views) != config.image_views:
            raise ValueError(f"its views {[v.name for v in views]} are not its configuration's {config.image_views}")
    except (ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(f"{path}: {exc}; train it again") from exc
    if skill is not None and found != skill:
        raise CheckpointError(f"{path}: a policy of skill {found!r}, expected {skill!r}; "
                              f"give the file of the {skill} policy")
    model = ACTPolicy(config)
    checkpoint.load_weights(model)
    return LoadedACT(model, config, norm, found, state_joints, action_joints,
                     checkpoint.documents.get("training", {}), path, views)
