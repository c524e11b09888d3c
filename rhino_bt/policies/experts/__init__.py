"""Scripted experts: the policy factory of the simulation, one expert per skill.

Each expert module registers its skills (:mod:`rhino_bt.policies.sim_skills`: the expert,
the success check, the human's part, what the stand-in reaches for): ``manipulation`` (can,
sponge, stamp), ``dining``, ``office``, ``book`` (pick_book) and ``motions``. The manipulation
experts are inverse kinematics on the simulator's object poses, smooth joint-space phases and
the grasp constraint of :mod:`rhino_bt.sim.grasp`.

:class:`ExpertPolicies` is a :class:`rhino_bt.policies.base.PolicyFactory`:

- a skill with a registered record gets its expert;
- a manipulation skill **without one** falls back to the reach *stand-in*
  :class:`rhino_bt.policies.sim_standin.ReachStandInPolicy` (it grasps nothing), with a logging
  warning once per skill; a motion without one is an error (:func:`rhino_bt.eval.support.missing_for`
  says so before a run);
- idle gets :class:`rhino_bt.policies.experts.base.ClearingIdle` (the idle pose, reached without
  sweeping the table); ``return_policy`` the :class:`rhino_bt.policies.standin.ReturnToStartPolicy`.

The episodes of one skill are in :mod:`rhino_bt.eval.episode`.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from rhino_bt.policies.base import Policy
from rhino_bt.policies.experts import book, dining, manipulation, motions, office  # noqa: F401  (they register their skills)
from rhino_bt.policies.experts.base import ClearingIdle
from rhino_bt.policies.experts.dining import PLATE_HALF_H, PickPlateFromTable
from rhino_bt.policies.experts.manipulation import PickExpert
from rhino_bt.policies.sim_skills import SKILLS, motion_experts
from rhino_bt.policies.sim_standin import SimStandInPolicies
from rhino_bt.policies.standin import ForcedOutcomes
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import Skill, SkillKind
from rhino_bt.sim.world import World

log = logging.getLogger(__name__)
_warned: set[str] = set()

__all__ = ["SKILLS", "ExpertPolicies", "grip_offset"]


def grip_offset(name: str) -> np.ndarray:
    """Where a robot hand holds ``name`` once a pick has grasped it: the object's origin less
    the palm site's position (world axes, m), from the grasp point of the pick's expert.

    The held object keeps that offset as the arm moves (the grasp weld), so a robot at rest
    holding it has it there; the intention recorder poses held objects with it.

    Args:
        name: an object some pick expert grasps (can, sponge, stamp, plate).

    Returns:
        The offset (3,).

    Raises:
        KeyError: when no pick expert grasps ``name``.
    """
    if name == "plate":  # by its rim, the palm over the rim and above the plate's top
        grip = PickPlateFromTable
        return np.array([0.0, -grip.rim_in, -(grip.press_z + PLATE_HALF_H)])
    for record in SKILLS.values():
        expert = record.expert
        if isinstance(expert, type) and issubclass(expert, PickExpert) and expert.obj_name == name:
            return np.array([0.0, 0.0, -expert.grasp_dz])
    raise KeyError(f"no pick expert grasps {name!r}")


class ExpertPolicies(SimStandInPolicies):
    """The experts' policy factory (module docstring): the stand-ins' factory, whose reach
    stand-in is the fallback of a manipulation without an expert and whose return to the start
    pose is the experts' too.

    Args:
        world: the simulated world.
        kinematics: the robot's pinocchio model.
        profile: the robot profile.
        human: the ``LeaderHuman`` across the table, or None (the experts' reactions read it).
        outcomes: the script's forced outcomes (used by the stand-in fallbacks only).
    """

    def __init__(
        self,
        world: World,
        kinematics: H1Kinematics,
        profile: RobotProfile,
        human: Any = None,
        outcomes: ForcedOutcomes | None = None,
    ) -> None:
        super().__init__(world, kinematics, profile, outcomes)
        self.human = human

    def policy_for(self, skill: Skill) -> Policy:
        """The policy that runs ``skill``."""
        if skill.kind is SkillKind.IDLE:
            return ClearingIdle(self.world, self.kinematics, self.profile, skill.name, self.human)
        record = SKILLS.get(skill.name)
        if record is not None:
            return record.expert(self.world, self.kinematics, self.profile, skill.name, self.human)
        if skill.kind is SkillKind.MOTION:
            raise KeyError(f"no motion expert for {skill.name!r}; motions: {', '.join(motion_experts())}")
        if skill.name not in _warned:
            _warned.add(skill.name)
            log.warning("no scripted expert for %r yet: running the reach stand-in", skill.name)
        return super().policy_for(skill)
