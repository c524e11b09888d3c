"""Scripted experts: the policy factory of the simulation, one expert per skill.

:class:`ExpertPolicies` is a :class:`rhino_bt.policies.base.PolicyFactory`:

- a manipulation skill gets its scripted expert from
  :data:`EXPERTS`, merged from the registries of ``manipulation`` (can, sponge, stamp), ``dining``,
  ``office`` and ``book`` (pick_book) (inverse kinematics on the simulator's
  object poses, smooth joint-space phases, the grasp constraint of :mod:`rhino_bt.sim.grasp`);
  a manipulation skill **without an expert yet** falls back to the reach *stand-in*
  :class:`rhino_bt.sim.standin.ReachStandInPolicy` (it grasps nothing), with a logging warning
  once per skill;
- a motion gets ``rhino_bt.sim.experts.motions.motion_expert(skill, world, kinematics, profile,
  human)``;
- idle gets :class:`rhino_bt.sim.experts.base.ClearingIdle` (the idle pose, reached without
  sweeping the table); ``return_policy`` the
  :class:`rhino_bt.policies.standin.ReturnToStartPolicy`.

:func:`~rhino_bt.sim.experts.setup.prepare_start` and
:func:`~rhino_bt.sim.experts.setup.run_episode` run single-skill episodes.
"""

from __future__ import annotations

import logging
from typing import Any

from rhino_bt.policies.base import Policy, ReturnPolicy
from rhino_bt.policies.standin import ForcedOutcomes, ReturnToStartPolicy
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import Skill, SkillKind
from rhino_bt.sim.experts import book, dining, manipulation, office
from rhino_bt.sim.experts.base import ClearingIdle, ScriptedExpert
from rhino_bt.sim.experts.motions import motion_expert
from rhino_bt.sim.standin import ReachStandInPolicy
from rhino_bt.sim.world import World

EXPERTS: dict[str, type[ScriptedExpert]] = {
    **manipulation.EXPERTS,
    **dining.EXPERTS,
    **office.EXPERTS,
    **book.EXPERTS,
}
"""Skill -> its expert, for every skill whose expert works (the modules' registries merged)."""

log = logging.getLogger(__name__)
_warned: set[str] = set()

__all__ = ["EXPERTS", "ExpertPolicies"]


class ExpertPolicies:
    """The experts' policy factory (module docstring).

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
        self.world = world
        self.kinematics = kinematics
        self.profile = profile
        self.human = human
        self.outcomes = outcomes
        if human is not None and world.grasp is not None:
            world.grasp.human = human

    def policy_for(self, skill: Skill) -> Policy:
        """The policy that runs ``skill``."""
        if skill.kind is SkillKind.IDLE:
            return ClearingIdle(self.world, self.kinematics, self.profile, skill.name, self.human)
        if skill.kind is SkillKind.MOTION:
            policy: Policy = motion_expert(skill.name, self.world, self.kinematics, self.profile, self.human)
            return policy
        expert = EXPERTS.get(skill.name)
        if expert is None:
            if skill.name not in _warned:
                _warned.add(skill.name)
                log.warning("no scripted expert for %r yet: running the reach stand-in", skill.name)
            return ReachStandInPolicy(self.world, self.kinematics, self.profile, self.outcomes)
        return expert(self.world, self.kinematics, self.profile, skill.name, self.human)

    def return_policy(self, skill: Skill) -> ReturnPolicy:
        """The return to the pose saved when ``skill`` started."""
        return ReturnToStartPolicy(self.profile)
