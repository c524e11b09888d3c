"""The training windows of the interactive-motion model, from a motions recording.

**What it reads.** A motions recording (``rhino-bt record motions``, docs/datasets.md): a
``manifest.json`` of kind ``motions`` listing one HDF5 file per episode, each episode one person
showing one expressive gesture while the expert reacts. Of each episode file:

- the attributes (:class:`~rhino_bt.datasets.format.EpisodeMeta`): ``scenario``, ``joint_names``
  (the columns of the joint arrays), ``occupancy_variables`` and ``occupancy_values``,
  ``outcome`` and, in ``extra``, ``gesture`` (the intention shown) and ``motion_start`` (the
  first frame of the robot's reaction; the frames before it are the gesture with the robot
  still);
- ``observation.human.features`` (N, 67) float32, of which the first 48 (36 6D rotations and 12
  hand joints) are the motion features, and ``observation.human.valid`` (N,) bool;
- ``observation.occupancy`` (N, V) int8, each variable's value as an index;
- ``action`` (N, J) float32, the joint targets written each tick (after the command filter).

Which episodes: those of the split(s) asked for (train: people and layouts outside the
validation ones; validation: people 45 to 49 or layouts 900 to 999) whose outcome is
``success``; a failed episode (the world not brought to the motion's start, or the motion's
check failing) is left out.

**A robot frame** is the arm and hand joints
(:func:`~rhino_bt.policies.diffusion.storage.motion_joints`): the profile's groups
``left_arm``, ``right_arm``, ``left_hand``, ``right_hand`` in the profile's order (on the H1:
5 + 5 arm joints, then 6 + 6 hand joints, 22), the head left out. The frames are the *commanded*
joints (``action``), not the measured ones (``observation.state``): at playback the model's
prediction is written as the next joint targets, so it must predict targets (the measured
joints lag them, up to a radian on a waving hand); and its history must be the same quantity,
the targets written before (which the tick loop knows exactly), since the loss's velocity term
takes the first predicted frame against the last history frame.

**A window** is named by its *end* ``t``, the last history frame (the "now" of a prediction):

- the human's ``history`` frames ``t - history + 1 .. t`` (:func:`human_frames`: the 48 motion
  features, the perceived flag and the occupancy one-hot; a frame not perceived has its motion
  features at the training mean);
- the robot's ``history`` frames of the same frames;
- the occupancy one-hot at ``t``;
- the intention class: the episode's gesture, as an index into the scenario's intentions
  (their declaration order, ``idle`` first);
- the target: the robot's ``horizon`` frames ``t + 1 .. t + horizon``.

The first window of an episode ends at ``motion_start - 1``: its history is the gesture before
the robot reacted (30 frames, the recorder's), and its target the reaction's first frames, as
when the motion skill starts at run time. The windows end at every frame from there on while the
target fits in the episode; windows that would run past an episode's end (or start before its
first frame) are not used, never padded, so every target is a real continuation.

:meth:`MotionFrames.fit_normalisation` fits the model's
:class:`~rhino_bt.policies.diffusion.modeling.MotionNormalisation` on a (training) split.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from rhino_bt.datasets.format import Manifest, open_episode
from rhino_bt.errors import RhinoError
from rhino_bt.intent.model.configuration import InputLayout
from rhino_bt.intent.model.features import occupancy_onehot
from rhino_bt.normalisation import Normalisation
from rhino_bt.policies.diffusion.modeling import MotionBatch, MotionNormalisation
from rhino_bt.policies.diffusion.storage import (
    MOTION_FEATURES,
    MotionInputs,
    human_dim,
    human_frames,
    motion_inputs,
)
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import Scenario

KEPT_OUTCOMES = ("success",)
"""The outcomes of the episodes trained on."""
RECORD_HINT = "rhino-bt record motions --scenario S --out DIR"
"""The command that makes a motions recording (for the errors' hints)."""


@dataclass
class MotionFrames:
    """The frames and windows of one or more splits of a motions recording (module docstring).

    Args:
        inputs: what the vectors mean (scenario, classes, joints, occupancy).
        history: the frames of a window's history.
        horizon: the frames of a window's target.
        features: (N, 48) float32 motion features as recorded (zeros where not perceived).
        valid: (N,) bool, whether the person was perceived.
        occupancy: (N, occupancy_dim) float32, the occupancy one-hot.
        robot: (N, robot_dim) float32, the commanded arm and hand joints.
        intention: (N,) int64, the episode's class.
        episode: (N,) int64, the index into ``paths`` of each frame's episode.
        ends: (W,) int64, the end frame of every usable window, ascending.
        paths: the episode files, as the manifest lists them.
        splits: the splits read.
    """

    inputs: MotionInputs
    history: int
    horizon: int
    features: np.ndarray
    valid: np.ndarray
    occupancy: np.ndarray
    robot: np.ndarray
    intention: np.ndarray
    episode: np.ndarray
    ends: np.ndarray
    paths: tuple[str, ...]
    splits: tuple[str, ...]

    @classmethod
    def load(cls, directory: Path, scenario: Scenario, profile: RobotProfile, splits: Sequence[str], *,
             history: int = 30, horizon: int = 10) -> MotionFrames:
        """Read the successful episodes of ``splits`` of a motions recording.

        Args:
            directory: the recording (its manifest lists the episodes).
            scenario: the scenario it was recorded in (its intentions are the classes).
            profile: the scenario's robot profile (the joints).
            splits: ``train``, ``validation``.
            history: frames of a window's history.
            horizon: frames of a window's target.

        Returns:
            The frames and windows.

        Raises:
            rhino_bt.errors.RhinoError: for a directory that is no motions recording, one of
                another scenario or robot, or one without a usable window in those splits.
        """
        manifest = Manifest.load(directory)
        if manifest.kind != "motions":
            raise RhinoError(f"{directory}: a {manifest.kind} recording, not a motions one; record one: {RECORD_HINT}")
        splits = tuple(splits)
        entries = [f for f in manifest.files if f.split in splits and f.outcome in KEPT_OUTCOMES and f.frames > 0]
        if not entries:
            raise RhinoError(f"{directory}: no successful {'/'.join(splits)} episode; record more episodes "
                             f"({RECORD_HINT} --episodes N): the validation split is people 45-49 and "
                             f"layouts 900-999")
        inputs = motion_inputs(scenario, profile)
        layout = InputLayout.of(scenario)
        parts: dict[str, list[np.ndarray]] = {k: [] for k in ("features", "valid", "occupancy", "robot",
                                                               "intention", "episode", "ends")}
        offset = 0
        for number, entry in enumerate(entries):
            path = directory / entry.path
            with open_episode(path) as episode:
                meta = episode.meta
                if meta.scenario != scenario.id:
                    raise RhinoError(f"{path}: recorded in scenario {meta.scenario!r}, not {scenario.id!r}; give "
                                     f"--scenario {meta.scenario}")
                if (meta.occupancy_variables != layout.variables
                        or tuple(map(tuple, meta.occupancy_values)) != layout.values):
                    raise RhinoError(f"{path}: its occupancy variables {list(meta.occupancy_variables)} or their "
                                     f"values are not the scenario's; record it again")
                missing = [j for j in inputs.joints if j not in meta.joint_names]
                if missing:
                    raise RhinoError(f"{path}: no joints {missing}; recorded for another robot?")
                gesture = meta.extra.get("gesture")
                if gesture not in inputs.classes:
                    raise RhinoError(f"{path}: its gesture {gesture!r} is not an intention of {scenario.id} "
                                     f"({', '.join(inputs.classes)}); record it again")
                if "motion_start" not in meta.extra:
                    raise RhinoError(f"{path}: no motion_start in its attributes; not a motions episode, record "
                                     "it again")
                columns = [meta.joint_names.index(j) for j in inputs.joints]
                robot = np.asarray(episode[inputs.robot_source], np.float32)[:, columns]
                features = np.asarray(episode["observation.human.features"], np.float32)[:, :MOTION_FEATURES]
                valid = np.asarray(episode["observation.human.valid"], bool)
                occupancy = occupancy_onehot(layout, np.asarray(episode["observation.occupancy"]))
            n = len(robot)
            first = max(int(meta.extra["motion_start"]) - 1, history - 1)
            ends = np.arange(first, n - horizon, dtype=np.int64)
            parts["features"].append(features)
            parts["valid"].append(valid)
            parts["occupancy"].append(occupancy)
            parts["robot"].append(robot)
            parts["intention"].append(np.full(n, inputs.classes.index(gesture), np.int64))
            parts["episode"].append(np.full(n, number, np.int64))
            parts["ends"].append(ends + offset)
            offset += n
        ends = np.concatenate(parts["ends"])
        if not len(ends):
            raise RhinoError(f"{directory}: its {'/'.join(splits)} episodes are too short for one window of "
                             f"{history} + {horizon} frames; record longer gestures")
        return cls(
            inputs=inputs, history=history, horizon=horizon,
            features=np.concatenate(parts["features"]), valid=np.concatenate(parts["valid"]),
            occupancy=np.concatenate(parts["occupancy"]), robot=np.concatenate(parts["robot"]),
            intention=np.concatenate(parts["intention"]), episode=np.concatenate(parts["episode"]), ends=ends,
            paths=tuple(e.path for e in entries), splits=splits,
        )

    def __len__(self) -> int:
        """The frames read (the windows are :attr:`ends`)."""
        return len(self.robot)

    @property
    def human_dim(self) -> int:
        """Width of a human frame: 48 motion features, the perceived flag, the occupancy one-hot."""
        return human_dim(self.occupancy_dim)

    @property
    def robot_dim(self) -> int:
        """Width of a robot frame."""
        return int(self.robot.shape[1])

    @property
    def occupancy_dim(self) -> int:
        """Width of the occupancy one-hot."""
        return int(self.occupancy.shape[1])

    @property
    def n_classes(self) -> int:
        """The intention classes (the scenario's intentions)."""
        return len(self.inputs.classes)

    def fit_normalisation(self) -> MotionNormalisation:
        """The model's normalisation, fitted on these frames (fit it on the train split).

        The motion features' mean and std are over the perceived frames; the perceived flag and
        the occupancy one-hot are read as they are (mean 0, std 1), since a one-hot column that
        never changed in training would otherwise be divided by the std floor and a new value at
        run time read as a huge one. The robot's are over every frame read.

        Returns:
            The normalisation.

        Raises:
            ValueError: when no frame is perceived.
        """
        motion = Normalisation.fit(self.features[self.valid])
        rest = self.human_dim - MOTION_FEATURES
        human = Normalisation(np.concatenate([motion.mean, np.zeros(rest, np.float32)]),
                              np.concatenate([motion.std, np.ones(rest, np.float32)]))
        return MotionNormalisation(human, Normalisation.fit(self.robot))

    def window_frames(self, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The frame indices of windows: (B, history) of the history and (B, horizon) of the target.

        Args:
            ends: (B,) window ends (values of :attr:`ends`).

        Returns:
            The history's frames ``end - history + 1 .. end`` and the target's ``end + 1 .. end + horizon``.
        """
        ends = np.asarray(ends, np.int64)
        past = ends[:, None] + np.arange(-self.history + 1, 1)[None, :]
        future = ends[:, None] + np.arange(1, self.horizon + 1)[None, :]
        return past, future

    def window(self, ends: np.ndarray, normalisation: MotionNormalisation) -> MotionBatch:
        """The windows ending at ``ends``, in raw values, as the model's loss takes them.

        Args:
            ends: (B,) window ends (values of :attr:`ends`).
            normalisation: the training split's (its human mean fills the frames not perceived).

        Returns:
            human (B, history, human_dim), robot (B, history, robot_dim), occupancy
            (B, occupancy_dim) at the end frame, intention (B,) and future (B, horizon, robot_dim).
        """
        ends = np.asarray(ends, np.int64)
        past, future = self.window_frames(ends)
        rows = past.reshape(-1)
        human = human_frames(self.features[rows], self.valid[rows], self.occupancy[rows],
                             normalisation.human.mean[:MOTION_FEATURES])
        return MotionBatch(
            human=torch.from_numpy(human.reshape(len(ends), self.history, self.human_dim)),
            robot=torch.from_numpy(self.robot[past]),
            occupancy=torch.from_numpy(self.occupancy[ends]),
            intention=torch.from_numpy(self.intention[ends]),
            future=torch.from_numpy(self.robot[future]),
        )
