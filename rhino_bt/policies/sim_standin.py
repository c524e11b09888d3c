"""The ``--sim`` stand-in policy: reach toward the skill's object and back, in joint space.

Until the scripted experts exist, every manipulation skill in the simulation runs this
*stand-in* (named as such in logs and docs): it does not grasp or place anything.

- On start, the arm(s) of the skill solve a small inverse-kinematics problem (damped least
  squares on pinocchio's model of the same MJCF) for a hand position just above the skill's
  object, and the head turns to look at it.
- The arm moves from its start pose to that reach pose and back along a smooth bump, in joint
  space, within the speed limits of the profile.
- Progress is the clock's, as for ``--dry``: ``elapsed / nominal_s`` (a forced ``timeout``
  never passes 0.5, a forced ``failed`` raises half-way), so a script gives the same skill
  sequence in ``--sim`` as in ``--dry``.

What each skill reaches for is its record's ``reach`` (:mod:`rhino_bt.policies.sim_skills`).
"""

from __future__ import annotations

import numpy as np

from rhino_bt.policies.base import Policy
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.policies.standin import DryPolicies, ForcedOutcomes, TimedStandInPolicy
from rhino_bt.robots.ik import look_at, solve_reach
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import Arm, Skill, SkillKind
from rhino_bt.signals import Observation
from rhino_bt.sim.world import World

_HOVER_M = 0.10
_TABLE_SPOT = {"left": np.array([0.42, 0.22, 0.0]), "right": np.array([0.42, -0.22, 0.0])}
_HUMAN_SPOT = np.array([0.62, 0.0, 0.25])


class ReachStandInPolicy(TimedStandInPolicy):
    """Reach toward the skill's object and back (see the module docstring); a stand-in.

    The timed stand-in of ``--dry`` with a planned reach: its clock, forced outcomes and
    out-and-back bump, toward the IK pose of the skill's object instead of a fixed offset.

    Args:
        world: the simulated world (object positions).
        kinematics: the robot's pinocchio model.
        profile: the robot profile.
        outcomes: the script's forced outcomes, as in ``--dry``.
    """

    def __init__(
        self, world: World, kinematics: H1Kinematics, profile: RobotProfile, outcomes: ForcedOutcomes | None
    ) -> None:
        super().__init__(profile, outcomes)
        self.world = world
        self.kinematics = kinematics

    def target_point(self, skill: Skill, side: str) -> np.ndarray:
        """Where the ``side`` hand reaches for ``skill``, in the pelvis frame."""
        pelvis: np.ndarray = np.asarray(self.world.data.xpos[self.world.model.body("pelvis").id])
        record = SKILLS.get(skill.name)
        name = record.reach if record is not None else "table"
        if name == "human":
            human: np.ndarray = _HUMAN_SPOT.copy()
            return human
        if name == "table" or name not in self.world.objects:
            top = self.world.object_pos("table")[2] - pelvis[2] + self.world.objects["table"].half_size[2]
            spot: np.ndarray = _TABLE_SPOT[side].copy()
            spot[2] = top + _HOVER_M
            return spot
        point: np.ndarray = self.world.object_pos(name) - pelvis
        point[2] += self.world.objects[name].half_size[2] + _HOVER_M
        return point

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """Plan the reach pose of this run: the bump's far end."""
        super().reset(skill, observation, start_pose)
        sides = {Arm.LEFT: ("left",), Arm.RIGHT: ("right",), Arm.DUAL: ("left", "right")}.get(skill.arm, ())
        reach = start_pose.copy()
        focus = np.array([0.5, 0.0, 0.0])
        for side in sides:
            point = self.target_point(skill, side)
            reach = solve_reach(self.kinematics, self.profile, reach, side, point)
            focus = point
        self._offset = look_at(self.profile, reach, focus) - start_pose


class SimStandInPolicies(DryPolicies):
    """The policy factory of ``--sim`` until the experts exist: every policy a stand-in.

    The factory of ``--dry`` (motions along the timed stand-in's bump, idle holding the idle
    pose, an interrupted skill's return to its start pose), but that manipulations reach for
    their object (:class:`ReachStandInPolicy`).

    Args:
        world: the simulated world.
        kinematics: the robot's pinocchio model.
        profile: the robot profile.
        outcomes: the script's forced outcomes.
    """

    def __init__(
        self, world: World, kinematics: H1Kinematics, profile: RobotProfile, outcomes: ForcedOutcomes | None = None
    ) -> None:
        super().__init__(profile, outcomes)
        self.world = world
        self.kinematics = kinematics

    def policy_for(self, skill: Skill) -> Policy:
        """The stand-in that runs ``skill``."""
        if skill.kind is SkillKind.MANIPULATION:
            return ReachStandInPolicy(self.world, self.kinematics, self.profile, self.outcomes)
        return super().policy_for(skill)
