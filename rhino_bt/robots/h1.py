"""The Unitree H1 upper body with Inspire hands and a 2-DoF active head, as a robot profile.

Joint names, ranges and speed limits are from Unitree's H1 URDF with Inspire hands
(``h1_with_hand.urdf`` of Unitree's ``unitree_ros``): per arm shoulder
pitch/roll/yaw, elbow and wrist roll; per hand the six actuated Inspire
joints; the head's yaw and pitch servos (not in any Unitree file: their ranges here are the
project's choice for the TeleVision-style active head).

Also defined here, because every consumer of the joint vector needs the same values: the
position-servo gains and torque limits per joint (the simulator's actuators), and the names
of the 14 safety key points (the paper's "14 key points across each arm", read as seven per arm,
left arm first; docs/safety.md), which the model file carries as sites and
:mod:`rhino_bt.robots.kinematics` computes with pinocchio.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from rhino_bt.robots.profile import RobotProfile, VelocityRamp, build_groups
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

ARM_MIRROR = np.array([1.0, -1.0, -1.0, 1.0, -1.0])
"""The signs that mirror a left-arm pose to the right arm (shoulder pitch and elbow keep theirs;
shoulder roll, shoulder yaw and wrist roll flip, as the two arms' joint axes do in Unitree's H1
URDF)."""

GROUPS = build_groups([("left_arm", 5), ("right_arm", 5), ("left_hand", 6), ("right_hand", 6), ("head", 2)])

_LEFT_ARM_RANGE = [(-2.87, 2.87), (-0.34, 3.11), (-1.3, 4.45), (-1.25, 2.61), (-3.0543, 3.0543)]
_RIGHT_ARM_RANGE = [(-2.87, 2.87), (-3.11, 0.34), (-4.45, 1.3), (-1.25, 2.61), (-3.0543, 3.0543)]
_HAND_RANGE = [(-0.1, 1.3), (-0.1, 0.6), (0.0, 1.7), (0.0, 1.7), (0.0, 1.7), (0.0, 1.7)]
# Head pitch reaches down to 1.2 rad: the real H1's fixed D435 looks 0.89 rad down (Unitree's H1 URDF,
# d435 rpy), and the table top is that far below the camera.
_HEAD_RANGE = [(-1.0, 1.0), (-0.5, 1.2)]
_RANGES = _LEFT_ARM_RANGE + _RIGHT_ARM_RANGE + _HAND_RANGE + _HAND_RANGE + _HEAD_RANGE

_ARM_VEL = [9.0, 9.0, 20.0, 20.0, 12.0]

# Arms at rest. NB: at q = 0 the H1's forearm already points forward (elbow bent 90 degrees,
# Unitree's H1 URDF: the hand base at x 0.282 in the pelvis frame); elbow +1.57 hangs the forearm down.
_ARM_REST = np.array([0.0, 0.0, 0.0, 1.57, 0.0])
_HAND_OPEN = np.zeros(6)
_HAND_HOLDING = np.array([0.6, 0.3, 1.0, 1.0, 1.0, 1.0])
# The head looks down at the table, as the real robot's fixed D435 does (0.89 rad, Unitree's H1 URDF).
_HEAD_DOWN = np.array([0.0, 0.9])


def idle_pose(hands: Mapping[str, str]) -> np.ndarray:
    """Rule 9: the idle pose that fits what the hands hold (closed fingers on an object)."""
    left = _HAND_OPEN if hands.get("left", EMPTY) == EMPTY else _HAND_HOLDING
    right = _HAND_OPEN if hands.get("right", EMPTY) == EMPTY else _HAND_HOLDING
    return np.concatenate([_ARM_REST, _ARM_REST, left, right, _HEAD_DOWN])


# Position-servo gains per joint (Nm/rad, Nm s/rad) and torque limits (Nm, Unitree's H1 URDF efforts).
# Arms: kp 120, kd 6, as the released RHINO code commands them. Inspire fingers: effort 1 Nm,
# gains that close a finger in about 0.1 s. Head: two Dynamixel-class servos (about 4 Nm).
_ARM_KP = [120.0] * 5
_ARM_KD = [6.0] * 5
_ARM_EFFORT = [40.0, 40.0, 18.0, 18.0, 6.0]
_HAND_KP = [2.0] * 6
_HAND_KD = [0.05] * 6
_HAND_EFFORT = [1.0] * 6
_HEAD_KP = [10.0, 10.0]
_HEAD_KD = [0.5, 0.5]
_HEAD_EFFORT = [4.0, 4.0]

KP: np.ndarray = np.array(_ARM_KP * 2 + _HAND_KP * 2 + _HEAD_KP)
"""Position gain of each joint's servo, in :data:`JOINT_NAMES` order (Nm/rad)."""
KD: np.ndarray = np.array(_ARM_KD * 2 + _HAND_KD * 2 + _HEAD_KD)
"""Velocity gain of each joint's servo (Nm s/rad)."""
EFFORT: np.ndarray = np.array(_ARM_EFFORT * 2 + _HAND_EFFORT * 2 + _HEAD_EFFORT)
"""Torque limit of each joint (Nm): Unitree's H1 URDF efforts; the head's is the project's choice."""

KEY_POINT_KINDS: tuple[str, ...] = (
    "shoulder_pitch",
    "shoulder_yaw",
    "elbow",
    "wrist",
    "upper_arm_mid",
    "forearm_mid",
    "forearm_third",
)
"""The seven key points per arm (docs/safety.md): the shoulder pitch, shoulder yaw, elbow and wrist
joint origins; the midpoints shoulder yaw-elbow and elbow-wrist; the point one third of the way
from the elbow to the wrist."""

KEY_POINT_NAMES: tuple[str, ...] = tuple(f"{side}_kp_{kind}" for side in ("left", "right") for kind in KEY_POINT_KINDS)
"""The 14 key points, left arm first; also the names of the model's sites at them."""

H1 = RobotProfile(
    name="h1",
    joint_names=JOINT_NAMES,
    groups=GROUPS,
    lower=np.array([lo for lo, _ in _RANGES]),
    upper=np.array([hi for _, hi in _RANGES]),
    velocity=np.array(_ARM_VEL + _ARM_VEL + [0.5] * 12 + [3.0, 3.0]),
    idle_pose=idle_pose,
    # The command filter's limits. Arms and head: the speed limits above, and limits on speeding
    # up (rad/s²; the project's choice, no Unitree figure: an arm joint reaches the ramp's final
    # 6 rad/s in 0.15 s). Fingers: no speed limit in the filter (inf), since the Inspire hand's
    # own controller ramps its targets; the filter still clamps their range and rejects NaN.
    acceleration=np.array([40.0] * 10 + [np.inf] * 12 + [20.0, 20.0]),
    command_velocity=np.array(_ARM_VEL + _ARM_VEL + [np.inf] * 12 + [3.0, 3.0]),
    # RHINO's released code: the arms' joint speed limit ramps from 1 to 6 rad/s over 3 s.
    ramp=VelocityRamp(start=1.0, end=6.0, duration_s=3.0, groups=("left_arm", "right_arm")),
    key_point_names=KEY_POINT_NAMES,
)

PROFILES: dict[str, RobotProfile] = {"h1": H1}
"""Robot profiles by the name a scenario's ``robot:`` gives."""


# ----------------------------------------------------------------------------- the real H1 over DDS
# the unitree_go IDL: LowCmd_/LowState_ have 20 motor slots; Unitree's H1 examples: the right arm's come first.

DDS_ARM_MOTORS: dict[str, int] = {
    "right_shoulder_pitch_joint": 12,
    "right_shoulder_roll_joint": 13,
    "right_shoulder_yaw_joint": 14,
    "right_elbow_joint": 15,
    "left_shoulder_pitch_joint": 16,
    "left_shoulder_roll_joint": 17,
    "left_shoulder_yaw_joint": 18,
    "left_elbow_joint": 19,
}
"""Profile joint -> DDS motor slot, for the eight arm joints the protocol carries."""

DDS_LOCKED_MOTORS: tuple[int, ...] = (0, 1, 2, 3, 4, 5, 6, 7, 8, 10, 11)
"""Legs and torso: locked at the pose measured at start (slot 9 is unused)."""
DDS_LOCKED_KP = 300.0
"""Gain that locks the legs and torso (Unitree's xr_teleoperate H1 arm controller)."""
DDS_LOCKED_KD = 5.0
"""Damping of the locked legs and torso, and of every motor once released."""
DDS_WEAK_MOTORS: frozenset[int] = frozenset({10, 11, *DDS_ARM_MOTORS.values()})
"""Ankles and arms: mode 0x01 ("weak" motors); the others take 0x0A (Unitree's H1 low-level examples)."""

DDS_WRIST = "held"
"""How the wrist roll (``*_hand_joint``) is driven over DDS: it has no slot in the public
protocol, so it is *held*: never commanded, assumed at :data:`WRIST_HOLD_RAD`, and the backend
warns once when a skill asks for another angle."""
WRIST_HOLD_RAD = 0.0
"""The angle the held wrist roll is assumed (and, in the simulator bridge, servoed) at."""

INSPIRE_ORDER: tuple[str, ...] = tuple(
    f"{side}_{joint}_joint"
    for side in ("R", "L")
    for joint in (
        "pinky_proximal",
        "ring_proximal",
        "middle_proximal",
        "index_proximal",
        "thumb_proximal_pitch",
        "thumb_proximal_yaw",
    )
)
"""The profile joint of each Inspire DDS slot (the H1's Inspire hand service, Unitree's DFX examples:
right hand first; pinky, ring, middle, index, thumb bend, thumb rotation)."""

_INSPIRE_RANGE = {"pinky_proximal": (0.0, 1.7), "ring_proximal": (0.0, 1.7), "middle_proximal": (0.0, 1.7),
                  "index_proximal": (0.0, 1.7), "thumb_proximal_pitch": (0.0, 0.5),
                  "thumb_proximal_yaw": (-0.1, 1.3)}
INSPIRE_LOWER: np.ndarray = np.array([_INSPIRE_RANGE[n[2:-6]][0] for n in INSPIRE_ORDER])
"""Radians at Inspire 1.0 (open), per slot."""
INSPIRE_UPPER: np.ndarray = np.array([_INSPIRE_RANGE[n[2:-6]][1] for n in INSPIRE_ORDER])
"""Radians at Inspire 0.0 (closed), per slot."""


def inspire_from_rad(rad: np.ndarray) -> np.ndarray:
    """Inspire units (1 = open, 0 = closed) of finger angles in :data:`INSPIRE_ORDER`.

    Args:
        rad: 12 joint angles (rad), in Inspire slot order.

    Returns:
        12 values in [0, 1].
    """
    out: np.ndarray = np.clip((INSPIRE_UPPER - rad) / (INSPIRE_UPPER - INSPIRE_LOWER), 0.0, 1.0)
    return out


def rad_from_inspire(units: np.ndarray) -> np.ndarray:
    """Finger angles (rad) of Inspire units, the inverse of :func:`inspire_from_rad`.

    Args:
        units: 12 values (1 = open), in Inspire slot order.

    Returns:
        12 joint angles (rad).
    """
    out: np.ndarray = INSPIRE_UPPER - np.clip(units, 0.0, 1.0) * (INSPIRE_UPPER - INSPIRE_LOWER)
    return out
