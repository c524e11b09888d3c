"""Robot profiles: the joints a robot exposes to skills, grouped, with limits and idle poses.

A profile is the robot as the tree and the policies see it: a flat vector of joint position
targets in a fixed order (for the H1 upper body: arms 2x5, hands 2x6, head 2), the groups
that slice it, the joint ranges and speed limits, and the idle pose that fits what the hands
hold (rule 9 of docs/semantics.md). Backends translate this vector to their own actuators.

The limits the command filter (:mod:`rhino_bt.runtime.command_filter`) enforces between every
policy and every backend also live here: the joint ranges, the speed limits, the acceleration
limits, and the speed ramp of the first command (:class:`VelocityRamp`). The names of the
safety key points (in the order the kinematics returns them) name the nearest pair in logs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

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
class VelocityRamp:
    """A speed limit that grows from ``start`` to ``end`` over ``duration_s`` after a (re)start.

    The command filter applies it to ``groups`` from the first command of a run and from the
    first command after every hold; other joints keep their plain speed limits. The limit of a
    joint is the smaller of the ramp's value and the joint's own speed limit.

    Args:
        start: the speed limit at the first command (rad/s).
        end: the speed limit once the ramp is over (rad/s).
        duration_s: how long the ramp takes.
        groups: the joint groups it applies to.
    """

    start: float
    end: float
    duration_s: float
    groups: tuple[str, ...]

    def limit(self, since_s: float) -> float:
        """The ramp's speed limit ``since_s`` seconds after the (re)start."""
        share = 1.0 if self.duration_s <= 0.0 else min(1.0, max(0.0, since_s / self.duration_s))
        return self.start + (self.end - self.start) * share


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
        acceleration: the command filter's limits on speeding up (rad/s²; inf: none), or None
            for none at all.
        command_velocity: the command filter's speed limits (rad/s; inf: none), or None to use
            ``velocity``.
        ramp: the command filter's speed ramp after a (re)start, or None for none.
        key_point_names: the safety key points' names, in the order of the kinematics (and of
            ``RobotState.key_points``).
    """

    name: str
    joint_names: tuple[str, ...]
    groups: Mapping[str, JointGroup]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    idle_pose: Callable[[Mapping[str, str]], np.ndarray]
    acceleration: np.ndarray | None = None
    command_velocity: np.ndarray | None = None
    ramp: VelocityRamp | None = None
    key_point_names: tuple[str, ...] = field(default=())

    @property
    def n_joints(self) -> int:
        """Length of the joint vector."""
        return len(self.joint_names)

    def clamp(self, q: np.ndarray) -> np.ndarray:
        """``q`` clipped to the joint ranges."""
        clipped: np.ndarray = np.clip(q, self.lower, self.upper)
        return clipped

    def group_mask(self, names: tuple[str, ...]) -> np.ndarray:
        """A boolean mask over the joint vector: True on the joints of the named groups."""
        mask = np.zeros(self.n_joints, dtype=bool)
        for name in names:
            mask[self.groups[name].slice] = True
        return mask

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
