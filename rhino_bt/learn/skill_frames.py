"""The frames of one skill's demonstrations, as ACT trains on them.

A skills recording (``rhino-bt record skills``, docs/datasets.md) holds one HDF5 file per
episode. :class:`SkillFrames` gathers the episodes of one skill and one split into flat arrays:

- which episodes: the skill's own (``meta.skill``), successful or interrupted part-way (an
  interrupted demonstration is a good one that stops early; the reverse skill's episode that
  follows it is the reverse's own data). Failed, timed-out and unreached episodes are left out;
- which joints (:func:`~rhino_bt.policies.joints.skill_joints`): its arm(s), its hand(s) and
  the head, 13 or 24;
- per frame: the state (those joints, measured), the action (those joints' targets), each
  camera view (uint8 RGB at the recorded size), and the success label;
- a *sample* is a frame that is not a safety hold (``action.hold``) with the ``chunk`` actions
  that follow it in its episode, padded with the episode's last action past its end
  (:meth:`SkillFrames.chunks`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rhino_bt.datasets.format import Manifest, open_episode
from rhino_bt.errors import RhinoError
from rhino_bt.signals import CameraSpec

KEPT_OUTCOMES = ("success", "interrupted")
"""The outcomes of the demonstrations trained on."""


@dataclass
class SkillFrames:
    """One skill's demonstration frames of some splits (module docstring).

    Args:
        skill: the skill's name.
        joints: the state's and the action's joints.
        views: the camera views' names.
        specs: the camera views as recorded (camera, crop, size), in ``views`` order.
        state: (N, J) float32 measured joints.
        action: (N, J) float32 joint targets.
        images: view -> (N, H, W, 3) uint8.
        success: (N,) float32 success label.
        episode_end: (N,) int64, the index one past the last frame of each frame's episode.
        anchors: the frames a sample may start at (not a safety hold).
        episodes: how many episodes.
    """

    skill: str
    joints: tuple[str, ...]
    views: tuple[str, ...]
    specs: tuple[CameraSpec, ...]
    state: np.ndarray
    action: np.ndarray
    images: dict[str, np.ndarray]
    success: np.ndarray
    episode_end: np.ndarray
    anchors: np.ndarray
    episodes: int

    @classmethod
    def load(cls, directory: Path, skill: str, joints: Sequence[str], splits: Sequence[str]) -> SkillFrames:
        """Read a skill's episodes of ``splits`` from a skills recording.

        Args:
            directory: the recording (its manifest lists the episodes).
            skill: the skill.
            joints: the joints to keep (:func:`skill_joints`).
            splits: ``train``, ``validation``.

        Raises:
            rhino_bt.errors.RhinoError: when the directory is no skills recording or holds no
                kept episode of the skill in those splits.
        """
        manifest = Manifest.load(directory)
        entries = [f for f in manifest.files if f.skill == skill and f.split in splits and f.outcome in KEPT_OUTCOMES
                   and f.frames > 0]
        if not entries:
            raise RhinoError(f"{directory}: no {'/'.join(splits)} episode of {skill!r} that succeeded or was "
                             f"interrupted; record it: rhino-bt record skills --scenario S --skill {skill} --out "
                             f"{directory}")
        parts: dict[str, list[np.ndarray]] = {"state": [], "action": [], "success": [], "hold": []}
        images: dict[str, list[np.ndarray]] = {}
        views: tuple[str, ...] = ()
        specs: tuple[CameraSpec, ...] = ()
        for entry in entries:
            with open_episode(directory / entry.path) as episode:
                meta = episode.meta
                try:
                    columns = [meta.joint_names.index(j) for j in joints]
                except ValueError as exc:
                    raise RhinoError(f"{directory / entry.path}: {exc}; recorded for another robot?") from exc
                if not views:
                    views = tuple(sorted(meta.views))
                    specs = tuple(CameraSpec(**{**meta.views[v], "crop": tuple(meta.views[v]["crop"])}) for v in views)
                parts["state"].append(np.asarray(episode["observation.state"], np.float32)[:, columns])
                parts["action"].append(np.asarray(episode["action"], np.float32)[:, columns])
                parts["success"].append(np.asarray(episode["success"], np.float32))
                parts["hold"].append(np.asarray(episode["action.hold"], bool))
                for view in views:
                    images.setdefault(view, []).append(np.asarray(episode[f"observation.images.{view}"]))
        lengths = np.array([len(s) for s in parts["success"]])
        ends = np.repeat(np.cumsum(lengths), lengths).astype(np.int64)
        hold = np.concatenate(parts["hold"])
        return cls(
            skill=skill, joints=tuple(joints), views=views, specs=specs,
            state=np.concatenate(parts["state"]), action=np.concatenate(parts["action"]),
            images={v: np.concatenate(images[v]) for v in views}, success=np.concatenate(parts["success"]),
            episode_end=ends, anchors=np.flatnonzero(~hold), episodes=len(entries),
        )

    def __len__(self) -> int:
        return len(self.success)

    def chunks(self, frames: np.ndarray, chunk: int) -> tuple[np.ndarray, np.ndarray]:
        """The action chunks that follow ``frames``: (B, chunk) frame indices and their pad mask.

        Past its episode's end a chunk repeats the episode's last frame, marked as padding.
        """
        steps = frames[:, None] + np.arange(chunk)[None, :]
        last = self.episode_end[frames][:, None] - 1
        pad = steps > last
        return np.minimum(steps, last), pad
