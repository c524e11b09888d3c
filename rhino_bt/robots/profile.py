"""Robot profiles: the joints a robot exposes to skills, grouped, with limits and idle poses.

A profile is the robot as the tree and the policies see it: a flat vector of joint position
targets in a fixed order (for the H1 upper body: arms 2x5, hands 2x6, head 2), the groups
that slice it, the joint ranges and speed limits, and the idle pose that fits what the hands
hold (DESIGN §4 rule 9). Backends translate this vector to their own actuators.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointGroup:
    """A named slice of the joint vector (``left_arm``, ``right_hand``, ``head``)."""

    name: str
    start: int
    stop: int

    @property
    def slice(self) -> slice:
        """The group's slice of the joint vector."""
        return slice(self.start, self.stop)


@dataclass(frozen=True)
class RobotProfile:
    """What a robot exposes to skills.

    Args:
        name: the profile's name (``h1``).
        joint_names: every commanded joint, in vector order.
        groups: the named slices of the vector, by name.
        lower, upper: joint position limits (rad).
        velocity: joint speed limits (rad/s).
        idle_pose: the pose idle holds, given what each hand holds.
    """

    name: str
    joint_names: tuple[str, ...]
    groups: Mapping[str, JointGroup]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    idle_pose: Callable[[Mapping[str, str]], np.ndarray]

    @property
    def n_joints(self) -> int:
        """Length of the joint vector."""
        return len(self.joint_names)

    def clamp(self, q: np.ndarray) -> np.ndarray:
        """``q`` clipped to the joint ranges."""
        clipped: np.ndarray = np.clip(q, self.lower, self.upper)
        return clipped

    def arm_group(self, side: str) -> JointGroup:
        """The arm joints of ``left`` or ``right``."""
        return self.groups[f"{side}_arm"]


def build_groups(spec: list[tuple[str, int]]) -> dict[str, JointGroup]:
    """Consecutive groups from (name, size) pairs, in order."""
    groups: dict[str, JointGroup] = {}
    start = 0
    for name, size in spec:
        groups[name] = JointGroup(name, start, start + size)
        start += size
    return groups
