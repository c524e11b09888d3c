"""The Policy protocol: what a skill leaf asks for joint targets and progress every tick.

A policy runs one skill. The leaf calls ``reset()`` when the skill starts and ``step()`` on
every tick it runs; the policy answers with joint targets for the whole robot and, when it has
one, a progress value in [0, 1] that the leaf compares with the skill's success threshold
(ACT's learned success head, a scripted expert's phase, the timed stand-in's clock).

- Policies know skills and observations, never the tree.
- A policy that cannot go on raises :class:`PolicyFailure`; the leaf fails the skill
  (occupancy unchanged) and the robot holds.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from rhino_bt.backends.base import Observation
from rhino_bt.scenario import Skill


class PolicyFailure(RuntimeError):
    """A policy cannot produce a command: the skill fails."""


@dataclass(frozen=True)
class PolicyInput:
    """What a policy sees on one tick.

    Args:
        observation: the backend's reading.
        elapsed_s: time the skill has run, pauses excluded.
        occupancy: what each hand holds and the world-state values now.
    """

    observation: Observation
    elapsed_s: float
    occupancy: Mapping[str, str]


@dataclass(frozen=True)
class PolicyOutput:
    """A policy's answer for one tick.

    Args:
        q: joint targets for the whole robot, in the profile's order.
        progress: how far the skill is, in [0, 1], or None when the policy cannot tell.
    """

    q: np.ndarray
    progress: float | None


class Policy(Protocol):
    """Runs one skill."""

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """The skill starts now from ``start_pose``."""
        ...

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """Joint targets and progress for this tick.

        Raises:
            PolicyFailure: when the policy cannot go on.
        """
        ...


class PolicyFactory(Protocol):
    """Makes the policy of each skill when the tree is compiled."""

    def policy_for(self, skill: Skill) -> Policy:
        """The policy that runs ``skill`` (forward or as a reverse)."""
        ...

    def return_policy(self, skill: Skill) -> Policy:
        """The policy that drives back to the pose saved when ``skill`` started."""
        ...
