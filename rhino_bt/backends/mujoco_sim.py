"""The simulation backend: the Backend protocol against a MuJoCo world with the leader human.

One tick (``period_s``, 1/30 s) of this backend:

- ``read(t)``: the robot's measured joints from the simulator, its 14 safety key points from
  forward kinematics (pinocchio, on the measured joints: the same computation the real robot
  gets), and what perception would report of the human (``LeaderHuman.observe``): hand
  points and features in the robot's base frame, or None while the script says perception is
  lost.
- ``write(command)``: the joint targets go to the position actuators; the physics then runs
  ``substeps`` steps of the world's timestep, and the human is posed for the next tick.

The backend knows MuJoCo and the world, nothing of trees.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from rhino_bt.backends.base import Command, HumanObservation, Observation, RobotState
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.sim.world import World


class KeyPointModel(Protocol):
    """Forward kinematics of the safety key points."""

    def key_points(self, q: np.ndarray) -> np.ndarray:
        """The 14 key points (pelvis frame) for the joint vector ``q``."""
        ...


class SimulatedHuman(Protocol):
    """The leader human as the backend drives it."""

    def step(self, t: float) -> None:
        """Pose the human for time ``t``."""
        ...

    def observe(self, t: float) -> HumanObservation | None:
        """What perception reports at ``t`` (None while perception is lost)."""
        ...


class MujocoSimBackend:
    """The robot and the human in a MuJoCo world (see the module docstring).

    Args:
        world: the built world.
        profile: the robot profile (joint order of commands and readings).
        kinematics: forward kinematics for the safety key points.
        human: the leader human, or None for an empty scene.
        period_s: the tick period.
    """

    def __init__(
        self,
        world: World,
        profile: RobotProfile,
        kinematics: KeyPointModel,
        human: SimulatedHuman | None,
        period_s: float,
    ) -> None:
        self.world = world
        self.profile = profile
        self.kinematics = kinematics
        self.human = human
        self.period_s = period_s
        timestep = float(world.model.opt.timestep)
        self.substeps = max(1, round(period_s / timestep))
        self._t = 0.0
        if human is not None:
            human.step(0.0)

    def read(self, t: float) -> Observation:
        """The measured robot, its key points, and the human observation at ``t``."""
        q = self.world.robot_q()
        robot = RobotState(q, self.world.robot_dq(), self.kinematics.key_points(q))
        human = self.human.observe(t) if self.human is not None else None
        return Observation(t, robot, human)

    def write(self, command: Command) -> None:
        """Set the position targets and advance the physics by one tick."""
        q = np.asarray(command.q, dtype=float)
        if not np.all(np.isfinite(q)):
            q = self.world.robot_q()  # never send NaN to the actuators: hold instead
        self.world.set_ctrl(self.profile.clamp(q))
        for _ in range(self.substeps):
            self.world.step()
        self._t += self.period_s
        if self.human is not None:
            self.human.step(self._t)

    def close(self) -> None:
        """Nothing to release (the world is garbage-collected)."""


def objects_in(world: World, names: Sequence[str]) -> list[str]:
    """The names among ``names`` that the world has, in order."""
    return [name for name in names if name in world.objects]
