"""An interactive-motion model on disk: its weights, configuration, normalisation and inputs in one file.

The file (``kind`` ``motion-diffusion``, :mod:`rhino_bt.checkpoint`: safetensors, no pickle)
holds the :class:`~rhino_bt.policies.diffusion.modeling.MotionDiffusion`'s ``state_dict`` as
float32 (its normalisation buffers included) and these metadata documents:

- ``config``: the :class:`~rhino_bt.policies.diffusion.configuration.MotionDiffusionConfig`;
- ``normalisation``: the :class:`~rhino_bt.policies.diffusion.modeling.MotionNormalisation` of
  the training set (the same values as the buffers, readable without torch);
- ``inputs``: what the vectors mean (:class:`MotionInputs`): the scenario, its intention classes
  (the model's class ``i`` is ``classes[i]``), the robot joints of a robot frame in order, the
  occupancy variables and values of the one-hot, and which recorded array the robot frames are
  (``action``: the joint targets);
- ``training``: how it was trained (free: the command, the data, the losses, the time).

**A human frame** (:func:`human_frames`, the same code for training and for a run) is
``human_dim = 48 + 1 + occupancy_dim`` wide: the perceived human's 48 motion features (its 36 6D
rotations and 12 hand joints, the first 48 of the 67 perceived features), a perceived flag (1
when the person was perceived that frame) and the occupancy one-hot (one column per value of
every variable, in the variables' order), as the intention model's body input is laid out. A
frame where the person was not perceived has the flag 0 and its motion features at the training
mean (the normalisation's), so the model reads 0 there, as it did in training.

:func:`load_motion_model` refuses a missing file, a file of another kind, a bad document,
inputs that do not fit the configuration's widths and weights that do not fit the configuration,
each as a :class:`~rhino_bt.checkpoint.CheckpointError` naming the file and what to do.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rhino_bt.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from rhino_bt.policies.diffusion.configuration import MotionDiffusionConfig
from rhino_bt.policies.diffusion.modeling import MotionDiffusion, MotionNormalisation
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import Scenario

KIND = "motion-diffusion"
"""The checkpoint kind of an interactive-motion model."""
MOTION_FEATURES = 48
"""The perceived human features the model reads: the 36 6D rotations and the 12 hand joints."""
ROBOT_SOURCES = ("action", "observation.state")
"""The recorded arrays a robot frame can be: the joint targets, or the measured joints."""
TRAIN_HINT = "rhino-bt train motions --scenario S --data DIR --out FILE"
"""The command that makes such a file (for the errors' hints)."""
MOTION_GROUPS = ("left_arm", "right_arm", "left_hand", "right_hand")
"""The profile's joint groups of a robot frame."""


def human_dim(occupancy_dim: int) -> int:
    """The width of a human frame for an occupancy one-hot of ``occupancy_dim`` columns."""
    return MOTION_FEATURES + 1 + occupancy_dim


def human_frames(features: np.ndarray, valid: np.ndarray, occupancy: np.ndarray, fill: np.ndarray) -> np.ndarray:
    """The model's human frames of N perceived frames (module docstring).

    Args:
        features: (N, F) perceived features, F >= 48 (the first 48 are read; anything where not
            perceived).
        valid: (N,) whether the person was perceived.
        occupancy: (N, occupancy_dim) the occupancy one-hot of each frame.
        fill: (48,) the motion features of a frame where the person was not perceived (the
            training mean: ``normalisation.human.mean[:48]``).

    Returns:
        (N, 48 + 1 + occupancy_dim) float32.

    Raises:
        ValueError: for arrays whose shapes do not fit together.
    """
    features = np.asarray(features, np.float32)
    valid = np.asarray(valid, bool).reshape(-1)
    occupancy = np.asarray(occupancy, np.float32)
    fill = np.asarray(fill, np.float32).reshape(-1)
    n = len(valid)
    if features.ndim != 2 or features.shape[0] != n or features.shape[1] < MOTION_FEATURES:
        raise ValueError(f"features must be ({n}, >= {MOTION_FEATURES}), got {features.shape}")
    if occupancy.ndim != 2 or occupancy.shape[0] != n:
        raise ValueError(f"occupancy must be ({n}, occupancy_dim), got {occupancy.shape}")
    if fill.shape != (MOTION_FEATURES,):
        raise ValueError(f"fill must be ({MOTION_FEATURES},), got {fill.shape}")
    motion = np.where(valid[:, None], features[:, :MOTION_FEATURES], fill[None, :])
    return np.concatenate([motion, valid[:, None].astype(np.float32), occupancy], axis=1).astype(np.float32)


@dataclass(frozen=True)
class MotionInputs:
    """What a model's vectors mean (the file's ``inputs`` document).

    Args:
        scenario: the scenario's id it was trained for.
        classes: the intention classes in the scenario's order (class ``i`` is ``classes[i]``).
        joints: the robot joints of a robot frame, in order.
        occupancy_variables: the occupancy one-hot's variables, in order.
        occupancy_values: each variable's values, in the one-hot's order.
        robot_source: the recorded array a robot frame is (one of :data:`ROBOT_SOURCES`).

    Raises:
        ValueError: for an empty or non-string name, values of another number of variables, or
            an unknown robot source.
    """

    scenario: str
    classes: tuple[str, ...]
    joints: tuple[str, ...]
    occupancy_variables: tuple[str, ...]
    occupancy_values: tuple[tuple[str, ...], ...]
    robot_source: str = "action"

    def __post_init__(self) -> None:
        object.__setattr__(self, "classes", tuple(self.classes))
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "occupancy_variables", tuple(self.occupancy_variables))
        object.__setattr__(self, "occupancy_values", tuple(tuple(v) for v in self.occupancy_values))
        names = (self.scenario, *self.classes, *self.joints, *self.occupancy_variables,
                 *(v for values in self.occupancy_values for v in values))
        if not all(isinstance(n, str) and n for n in names):
            raise ValueError("the scenario, classes, joints and occupancy must be non-empty strings")
        if len(self.occupancy_values) != len(self.occupancy_variables):
            raise ValueError(f"{len(self.occupancy_variables)} occupancy variables but values for "
                             f"{len(self.occupancy_values)}")
        if self.robot_source not in ROBOT_SOURCES:
            raise ValueError(f"robot_source must be one of {ROBOT_SOURCES}, got {self.robot_source!r}")

    @property
    def occupancy_dim(self) -> int:
        """Width of the occupancy one-hot: one column per value of every variable."""
        return sum(len(v) for v in self.occupancy_values)

    def occupancy_onehot(self, occupancy: Mapping[str, str]) -> np.ndarray:
        """The one-hot of one occupancy (each variable's value), in the model's column order.

        Args:
            occupancy: every variable's value.

        Returns:
            (occupancy_dim,) float32.

        Raises:
            KeyError: for a variable the occupancy lacks; ValueError for a value the model lacks.
        """
        out = np.zeros(self.occupancy_dim, np.float32)
        base = 0
        for variable, values in zip(self.occupancy_variables, self.occupancy_values, strict=True):
            out[base + values.index(occupancy[variable])] = 1.0
            base += len(values)
        return out

    def differences(self, config: MotionDiffusionConfig) -> list[str]:
        """What does not fit ``config``'s widths, in words (empty when everything fits).

        Args:
            config: the model's configuration.

        Returns:
            One line per misfit.
        """
        out = []
        if len(self.joints) != config.robot_dim:
            out.append(f"{len(self.joints)} joints for a robot frame of {config.robot_dim}")
        if len(self.classes) != config.n_classes:
            out.append(f"{len(self.classes)} intention classes for a model of {config.n_classes}")
        if self.occupancy_dim != config.occupancy_dim:
            out.append(f"an occupancy one-hot of {self.occupancy_dim} columns for a model of {config.occupancy_dim}")
        if human_dim(self.occupancy_dim) != config.human_dim:
            out.append(f"a human frame of {human_dim(self.occupancy_dim)} features for a model of {config.human_dim}")
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {"scenario": self.scenario, "classes": list(self.classes), "joints": list(self.joints),
                "occupancy_variables": list(self.occupancy_variables),
                "occupancy_values": [list(v) for v in self.occupancy_values], "robot_source": self.robot_source}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> MotionInputs:
        """The inputs a :meth:`to_dict` dict describes.

        Args:
            data: the dict.

        Returns:
            The inputs.

        Raises:
            ValueError: for a missing key or a bad value.
        """
        try:
            return cls(str(data["scenario"]), tuple(data["classes"]), tuple(data["joints"]),
                       tuple(data["occupancy_variables"]), tuple(tuple(v) for v in data["occupancy_values"]),
                       str(data["robot_source"]))
        except (KeyError, TypeError) as exc:
            raise ValueError(f"not a motion model's inputs: {exc!r}") from exc


def motion_joints(profile: RobotProfile) -> tuple[str, ...]:
    """The joints of a robot frame: both arms and both hands, in the profile's order.

    Args:
        profile: the robot profile.

    Returns:
        The joint names (the H1's: 5 + 5 arm joints, 6 + 6 hand joints).

    Raises:
        KeyError: for a profile without one of :data:`MOTION_GROUPS`.
    """
    index = sorted(k for g in MOTION_GROUPS for k in range(profile.groups[g].start, profile.groups[g].stop))
    return tuple(profile.joint_names[k] for k in index)


def motion_inputs(scenario: Scenario, profile: RobotProfile) -> MotionInputs:
    """What a motion model of ``scenario`` reads: its classes (the intentions, in order), the
    robot's arm and hand joints, and the occupancy variables with their values.

    Args:
        scenario: the scenario.
        profile: its robot's profile.

    Returns:
        The inputs (robot frames from the joint targets, ``action``).
    """
    variables = tuple(scenario.variables)
    return MotionInputs(scenario.id, tuple(scenario.intentions), motion_joints(profile), variables,
                        tuple(tuple(scenario.domain(v)) for v in variables), "action")


@dataclass(frozen=True)
class LoadedMotionModel:
    """A model read from its file, in eval mode.

    Args:
        model: the network (with its normalisation).
        config: its configuration.
        normalisation: the training set's.
        inputs: what its vectors mean.
        training: how it was trained (its ``training`` document).
        path: the file.
    """

    model: MotionDiffusion
    config: MotionDiffusionConfig
    normalisation: MotionNormalisation
    inputs: MotionInputs
    training: Mapping[str, Any]
    path: Path

    @property
    def joints(self) -> tuple[str, ...]:
        """The robot joints of a robot frame, in order."""
        return self.inputs.joints

    @property
    def classes(self) -> tuple[str, ...]:
        """The intention classes, in the model's order."""
        return self.inputs.classes

    def human_frames(self, features: np.ndarray, valid: np.ndarray, occupancy: np.ndarray) -> np.ndarray:
        """:func:`human_frames` with this model's training mean for the frames not perceived.

        Args:
            features: (N, >= 48) perceived features.
            valid: (N,) whether the person was perceived.
            occupancy: (N, occupancy_dim) the occupancy one-hot.

        Returns:
            (N, human_dim) float32.

        Raises:
            ValueError: for arrays whose shapes do not fit together.
        """
        return human_frames(features, valid, occupancy, self.normalisation.human.mean[:MOTION_FEATURES])


def _same_normalisation(a: MotionNormalisation, b: MotionNormalisation) -> bool:
    return all(np.array_equal(getattr(getattr(a, part), v), getattr(getattr(b, part), v))
               for part in ("human", "robot") for v in ("mean", "std"))


def save_motion_model(path: Path, model: MotionDiffusion, config: MotionDiffusionConfig,
                      normalisation: MotionNormalisation, training_record: Mapping[str, Any],
                      inputs: MotionInputs) -> None:
    """Write a model with everything needed to run it to ``path`` (whole or not at all).

    Args:
        path: the file (``.safetensors``).
        model: the model.
        config: its configuration (``model.config``).
        normalisation: its training set's (the one the model applies).
        training_record: how it was trained (JSON-serialisable).
        inputs: what its vectors mean.

    Raises:
        ValueError: when the configuration is not the model's, the normalisation not the one
            the model applies, or the inputs do not fit the configuration's widths.
    """
    if config != model.config:
        raise ValueError("the configuration is not the model's")
    if not _same_normalisation(normalisation, model.normalisation):
        raise ValueError("the normalisation is not the one the model applies (set_normalisation it first)")
    misfits = inputs.differences(config)
    if misfits:
        raise ValueError(f"the inputs do not fit the configuration: {'; '.join(misfits)}")
    save_checkpoint(path, KIND, dict(model.state_dict()), {
        "config": config.to_dict(), "normalisation": normalisation.to_dict(), "inputs": inputs.to_dict(),
        "training": dict(training_record),
    })


def load_motion_model(path: Path) -> LoadedMotionModel:
    """Read a model.

    Args:
        path: the file.

    Returns:
        The model in eval mode, with its configuration, normalisation and inputs.

    Raises:
        rhino_bt.checkpoint.CheckpointError: for a missing or unreadable file, another kind, a bad
            document, inputs that do not fit the configuration, or weights that do not fit it.
    """
    if not path.is_file():
        raise CheckpointError(f"{path}: no such motion model; train it ({TRAIN_HINT}) or give another path")
    checkpoint = load_checkpoint(path, KIND)
    try:
        config = MotionDiffusionConfig.from_dict(checkpoint.document("config"))
        normalisation = MotionNormalisation.from_dict(checkpoint.document("normalisation"))
        inputs = MotionInputs.from_dict(checkpoint.document("inputs"))
        misfits = inputs.differences(config)
        if misfits:
            raise ValueError(f"its inputs do not fit its configuration: {'; '.join(misfits)}")
        model = MotionDiffusion(config, normalisation)
    except (ValueError, TypeError) as exc:
        raise CheckpointError(f"{path}: {exc}; train it again ({TRAIN_HINT})") from exc
    checkpoint.load_weights(model)
    if not _same_normalisation(normalisation, model.normalisation):
        raise CheckpointError(f"{path}: its normalisation document and its weights' normalisation differ; "
                              "train it again")
    return LoadedMotionModel(model, config, normalisation, inputs, checkpoint.documents.get("training", {}), path)


def class_index(inputs: MotionInputs, intention: str) -> int:
    """The model's class of an intention.

    Args:
        inputs: the model's inputs.
        intention: the intention's name.

    Returns:
        Its index in ``inputs.classes``.

    Raises:
        ValueError: for an intention the model was not trained with.
    """
    try:
        return inputs.classes.index(intention)
    except ValueError:
        raise ValueError(f"intention {intention!r} is not one of the model's classes {list(inputs.classes)}") from None


def joint_columns(inputs: MotionInputs, joint_names: Sequence[str]) -> np.ndarray:
    """Where a robot frame's joints are in a full joint vector of ``joint_names``.

    Args:
        inputs: the model's inputs.
        joint_names: the robot's joints, in its vector's order.

    Returns:
        (robot_dim,) int64 column indices.

    Raises:
        ValueError: for a joint of the model the robot lacks.
    """
    names = list(joint_names)
    missing = [j for j in inputs.joints if j not in names]
    if missing:
        raise ValueError(f"the robot lacks the model's joints {missing}")
    return np.array([names.index(j) for j in inputs.joints], np.int64)

