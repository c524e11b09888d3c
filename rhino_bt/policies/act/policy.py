"""ACTSkillPolicy: a trained ACT running one skill in the tree, every tick.

- Reads only what the real robot has: its measured joints (the skill's arm(s), hand(s) and head,
  the checkpoint's ``joints``) and the camera views it was trained on (the observation's
  ``images``). Nothing of the simulator's state.
- Every tick: one chunk predicted from this tick's reading, temporally ensembled with the chunks
  of the ticks before (ACT's ``exp(-0.01 i)`` weights), the ensembled action un-normalised into
  the skill's joints; every other joint holds the pose the skill started from.
- Progress is the success head's probability: the skill leaf ends the skill when it passes the
  scenario's threshold after the warm-up (or fails it at its timeout), as for any policy.
- A reading without a view it needs, or a prediction that is not finite, is a
  :class:`~rhino_bt.policies.base.PolicyFailure`: the skill fails and the robot holds.
- The prediction runs on ``threads`` of torch's threads (2: both cores of the development
  machine), the rest of the tick waiting for it; torch's setting is put back after it, so the
  learned intention keeps its one thread. One prediction: 14.1 ms median with one thread,
  8.0 ms with two.
"""

from __future__ import annotations

import numpy as np
import torch

from rhino_bt.policies.act.configuration import OBS_IMAGES, OBS_STATE
from rhino_bt.policies.act.modeling import TemporalEnsembler
from rhino_bt.policies.act.storage import LoadedACT
from rhino_bt.policies.base import PolicyFailure, PolicyInput, PolicyOutput
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import Skill
from rhino_bt.signals import Observation


def joint_indices(loaded: LoadedACT, profile: RobotProfile) -> tuple[np.ndarray, np.ndarray]:
    """Where a checkpoint's state and action joints are in the profile's joint vector.

    Raises:
        ValueError: when some of its joints are not the profile's.
    """
    names = list(profile.joint_names)
    missing = [j for j in (*loaded.state_joints, *loaded.action_joints) if j not in names]
    if missing:
        raise ValueError(f"{loaded.path}: joints {missing} are not the {profile.name} robot's")
    return (np.array([names.index(j) for j in loaded.state_joints]),
            np.array([names.index(j) for j in loaded.action_joints]))


class ACTSkillPolicy:
    """One skill run by its trained ACT (module docstring).

    Args:
        loaded: the policy, from :func:`~rhino_bt.policies.act.storage.load_act`.
        profile: the robot profile (joint order).
        threads: torch's threads for the prediction (module docstring).

    Raises:
        ValueError: when the checkpoint's joints are not the profile's.
    """

    def __init__(self, loaded: LoadedACT, profile: RobotProfile, threads: int = 2) -> None:
        self.loaded = loaded
        self.state_index, self.action_index = joint_indices(loaded, profile)
        coeff = loaded.config.temporal_ensemble_coeff
        self.ensembler = TemporalEnsembler(0.0 if coeff is None else coeff, loaded.config.chunk_size)
        self._hold: np.ndarray | None = None
        self.threads = threads

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """The skill starts: no chunks yet; the other joints hold ``start_pose``."""
        self.ensembler.reset()
        self._hold = np.array(start_pose, dtype=float)

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """This tick's targets and the success probability as progress.

        Raises:
            PolicyFailure: for a missing view or a prediction that is not finite.
        """
        obs = inputs.observation
        if self._hold is None:
            self._hold = np.array(obs.robot.q, dtype=float)
        norm = self.loaded.norm
        state = norm.state.normalise(np.asarray(obs.robot.q, np.float32)[self.state_index])
        batch = {OBS_STATE: torch.from_numpy(np.ascontiguousarray(state, np.float32))[None]}
        for view in self.loaded.config.image_views:
            image = obs.images.rgb.get(view)
            if image is None:
                raise PolicyFailure(f"ACT {self.loaded.skill}: no {view!r} camera view this tick (the backend "
                                    "must be asked for the checkpoint's views)")
            pixels = torch.from_numpy(np.ascontiguousarray(image)).permute(2, 0, 1)[None]
            batch[f"{OBS_IMAGES}.{view}"] = pixels.float() / 255.0
        before = torch.get_num_threads()
        torch.set_num_threads(self.threads)
        try:
            with torch.inference_mode():
                chunk, probability = self.loaded.model.predict_chunk(batch)
                action = self.ensembler.update(norm.action.unnormalise(chunk[0]))
        finally:
            torch.set_num_threads(before)
        q = self._hold.copy()
        q[self.action_index] = action.numpy()
        progress = float(probability[0])
        if not (np.all(np.isfinite(q)) and np.isfinite(progress)):
            raise PolicyFailure(f"ACT {self.loaded.skill}: the prediction is not finite")
        return PolicyOutput(q, progress, phase="act")
