"""The signals that pass between the stages of one tick: what a robot reads, what it is told.

- :class:`RobotState`: the measured joints (and speeds) of the robot.
- :class:`HumanFeatures` and :class:`HumanObservation`: what perception reports of the human.
- :class:`Observation`: one tick's reading, the robot and the human together.
- :class:`Command`: the joint position targets a tick sends (or a hold).

They are the ground floor every stage shares: backends produce observations and take
commands, the simulated world's perception fills the human's part, the tree's nodes and the
policies read them. Plain frozen dataclasses of numpy arrays: nothing here knows a tree, a
backend or MuJoCo.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HAND_POINTS: tuple[str, ...] = ("wrist", "thumb_tip", "index_tip", "middle_tip", "pinky_tip")
"""The five points perception reports per hand, in the order of ``HumanObservation.hand_points``."""

HUMAN_POINT_NAMES: tuple[str, ...] = tuple(f"{side}_{kind}" for side in ("left", "right") for kind in HAND_POINTS)
"""The ten human hand points by name, left hand first (the order of ``hand_points``' rows)."""


@dataclass(frozen=True)
class RobotState:
    """The robot as measured.

    Args:
        q: joint positions, in the profile's order (rad).
        dq: joint velocities (rad/s).
        key_points: the safety key points (14 x 3, metres, robot base frame), when the
            backend computes them; None lets the safety supervisor do its own kinematics.
    """

    q: np.ndarray
    dq: np.ndarray
    key_points: np.ndarray | None = None


@dataclass(frozen=True)
class HumanFeatures:
    """What the perception stack reports of the human beyond the hand points (docs/sim.md, Perception).

    All positions are in the robot's base frame (the pelvis), metres.

    Args:
        rotations_6d: 6D rotations (first two columns of the rotation matrix) of the
            shoulders, elbows and wrists, in the order L shoulder, L elbow, L wrist, R shoulder,
            R elbow, R wrist (6 x 6 = 36 values).
        hand_joints: 6 finger joint angles per hand, left then right (12).
        hand_xy: the x, y of the left and right wrist (2 x 2).
        head_z: the height of the head.
        nearest_object: per hand (left, right), the nearest scene object's name, or None.
        nearest_distance: per hand, the distance to that object (m).
        nearest_iou: per hand, the overlap (intersection over union) of the hand's and the
            object's boxes in the robot's head-camera image, in [0, 1].
    """

    rotations_6d: np.ndarray
    hand_joints: np.ndarray
    hand_xy: np.ndarray
    head_z: float
    nearest_object: tuple[str | None, str | None]
    nearest_distance: np.ndarray
    nearest_iou: np.ndarray


@dataclass(frozen=True)
class HumanObservation:
    """What perception reports of the human this tick.

    Args:
        hand_points: wrist and four finger points per hand (10 x 3, metres, robot base frame),
            left hand first.
        features: the rest of the perception output, when the backend has it (the dry
            stand-in human has none).
    """

    hand_points: np.ndarray
    features: HumanFeatures | None = None


@dataclass(frozen=True)
class Observation:
    """One tick's reading.

    Args:
        t: the backend's time (s).
        robot: the measured robot state.
        human: the human observation, or None when perception has nothing this tick.
    """

    t: float
    robot: RobotState
    human: HumanObservation | None


@dataclass(frozen=True)
class Command:
    """Joint position targets for one tick.

    Args:
        q: targets in the profile's order.
        hold: True when this is a hold of the measured pose (safety pause or fault).
        source: what produced it (a skill's name, ``idle`` or ``safety``), for logs.
    """

    q: np.ndarray
    hold: bool = False
    source: str = ""
