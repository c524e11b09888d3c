"""The dry backend: a kinematic stand-in robot and a script-driven stand-in human.

It lets any scenario run with no physics (``rhino-bt tick --dry``). Both halves are stand-ins
and named as such:

- The robot follows each command at the profile's joint speed limits, one tick at a time, and
  reports 14 safety key points from a simple stand-in kinematics (seven points per arm along a
  line from the shoulder to the hand, displaced by the arm's joints).
- The human stands across the table with both hands at rest, 0.6 m from the robot. During a
  script's ``hand_near_s`` event one hand is 0.05 m from the right wrist (inside the default
  0.10 m); during ``perception_lost_s`` there is no human observation at all.
"""

from __future__ import annotations

import numpy as np

from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import HandNearEvent, PerceptionLostEvent, Script
from rhino_bt.signals import Command, HumanObservation, Observation, RobotState

_SHOULDER = {"left": np.array([0.0, 0.2, 0.45]), "right": np.array([0.0, -0.2, 0.45])}
_FOREARM = np.array([0.3, 0.0, -0.25])
_FRACTIONS = np.array([0.0, 0.15, 0.35, 0.5, 2 / 3, 0.8, 1.0])
_HUMAN_AT_REST = np.array([0.9, 0.0, 0.2])
_NEAR_OFFSET = np.array([0.05, 0.0, 0.0])


def standin_key_points(profile: RobotProfile, q: np.ndarray) -> np.ndarray:
    """Stand-in kinematics: 7 points per arm on a line from shoulder to hand (14 x 3)."""
    points = []
    for side in ("left", "right"):
        arm = q[profile.arm_group(side).slice]
        hand = _SHOULDER[side] + _FOREARM + 0.1 * np.array([-arm[0], arm[1], -arm[3]])
        points.append(_SHOULDER[side] + _FRACTIONS[:, None] * (hand - _SHOULDER[side]))
    return np.vstack(points)


class DryBackend:
    """Kinematic stand-in robot + script-driven stand-in human (see the module docstring).

    Args:
        profile: the robot profile.
        script: the script whose safety events the human performs.
        q0: the starting pose (the idle pose of the initial occupancy, usually).
        period_s: the tick period, which bounds how far a joint moves per tick.
    """

    def __init__(self, profile: RobotProfile, script: Script, q0: np.ndarray, period_s: float) -> None:
        self.profile = profile
        self.period_s = period_s
        self.q = profile.clamp(np.asarray(q0, dtype=float).copy())
        self.dq = np.zeros_like(self.q)
        self._near = [(e.t, e.t + e.duration_s) for e in script.timeline if isinstance(e, HandNearEvent)]
        self._lost = [(e.t, e.t + e.duration_s) for e in script.timeline if isinstance(e, PerceptionLostEvent)]

    @staticmethod
    def _within(spans: list[tuple[float, float]], t: float) -> bool:
        return any(start - 1e-9 <= t < end - 1e-9 for start, end in spans)

    def read(self, t: float) -> Observation:
        """The stand-in robot's joints and key points, and the stand-in human's hands."""
        key_points = standin_key_points(self.profile, self.q)
        human: HumanObservation | None
        if self._within(self._lost, t):
            human = None
        else:
            hands = np.repeat(_HUMAN_AT_REST[None, :], 10, axis=0)
            if self._within(self._near, t):
                hands[0] = key_points[13] + _NEAR_OFFSET
            human = HumanObservation(hands)
        return Observation(t, RobotState(self.q.copy(), self.dq.copy(), key_points), human)

    def write(self, command: Command) -> None:
        """Move toward the targets at the speed limits for one tick."""
        target = self.profile.clamp(command.q)
        step = np.clip(target - self.q, -self.profile.velocity * self.period_s, self.profile.velocity * self.period_s)
        self.dq = step / self.period_s
        self.q = self.q + step

    def close(self) -> None:
        """Nothing to release."""
