"""The Unitree H1 upper body with Inspire hands and a 2-DoF active head, as a robot profile.

Joint names, ranges and speed limits are from the H1 facts sheet (``reference/h1/FACTS.md``
§2): per arm shoulder pitch/roll/yaw, elbow and wrist roll; per hand the six actuated Inspire
joints; the head's yaw and pitch servos (not in any Unitree file: their ranges here are the
project's choice for the TeleVision-style active head).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from rhino_bt.robots.profile import RobotProfile, build_groups
from rhino_bt.scenario import EMPTY

_ARM = ("shoulder_pitch_joint", "shoulder_roll_joint", "shoulder_yaw_joint", "elbow_joint", "hand_joint")
_HAND = (
    "thumb_proximal_yaw_joint",
    "thumb_proximal_pitch_joint",
    "index_proximal_joint",
    "middle_proximal_joint",
    "ring_proximal_joint",
    "pinky_proximal_joint",
)

JOINT_NAMES: tuple[str, ...] = (
    *(f"left_{j}" for j in _ARM),
    *(f"right_{j}" for j in _ARM),
    *(f"L_{j}" for j in _HAND),
    *(f"R_{j}" for j in _HAND),
    "head_yaw_joint",
    "head_pitch_joint",
)

GROUPS = build_groups([("left_arm", 5), ("right_arm", 5), ("left_hand", 6), ("right_hand", 6), ("head", 2)])

_LEFT_ARM_RANGE = [(-2.87, 2.87), (-0.34, 3.11), (-1.3, 4.45), (-1.25, 2.61), (-3.0543, 3.0543)]
_RIGHT_ARM_RANGE = [(-2.87, 2.87), (-3.11, 0.34), (-4.45, 1.3), (-1.25, 2.61), (-3.0543, 3.0543)]
_HAND_RANGE = [(-0.1, 1.3), (-0.1, 0.6), (0.0, 1.7), (0.0, 1.7), (0.0, 1.7), (0.0, 1.7)]
_HEAD_RANGE = [(-1.0, 1.0), (-0.5, 0.8)]
_RANGES = _LEFT_ARM_RANGE + _RIGHT_ARM_RANGE + _HAND_RANGE + _HAND_RANGE + _HEAD_RANGE

_ARM_VEL = [9.0, 9.0, 20.0, 20.0, 12.0]
_VELOCITY = np.array(_ARM_VEL + _ARM_VEL + [0.5] * 12 + [3.0, 3.0])

# Arms hang forward-bent, elbows at 90 degrees: the pose the released code idles in.
_ARM_REST = np.array([0.0, 0.0, 0.0, 1.57, 0.0])
_HAND_OPEN = np.zeros(6)
_HAND_HOLDING = np.array([0.6, 0.3, 1.0, 1.0, 1.0, 1.0])
_HEAD_DOWN = np.array([0.0, 0.35])


def idle_pose(hands: Mapping[str, str]) -> np.ndarray:
    """Rule 9: the idle pose that fits what the hands hold (closed fingers on an object)."""
    left = _HAND_OPEN if hands.get("left", EMPTY) == EMPTY else _HAND_HOLDING
    right = _HAND_OPEN if hands.get("right", EMPTY) == EMPTY else _HAND_HOLDING
    return np.concatenate([_ARM_REST, _ARM_REST, left, right, _HEAD_DOWN])


H1 = RobotProfile(
    name="h1",
    joint_names=JOINT_NAMES,
    groups=GROUPS,
    lower=np.array([lo for lo, _ in _RANGES]),
    upper=np.array([hi for _, hi in _RANGES]),
    velocity=_VELOCITY,
    idle_pose=idle_pose,
)

PROFILES: dict[str, RobotProfile] = {"h1": H1}
"""Robot profiles by the name a scenario's ``robot:`` gives."""
