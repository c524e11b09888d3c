"""Progress from the world: a skill's success check stands in for a policy that reports none.

SkillLeaf ends a manipulation when its policy's progress passes the success threshold
(rule 8 of docs/semantics.md). A learned policy has its success head for that, a scripted expert its
phases; a policy that gives no progress (``None``) would never end but by its timeout. In the
simulation the world can say instead: :class:`SuccessCheckedPolicy` reports progress 1.0 once
the skill's success check (its record's, :mod:`rhino_bt.policies.sim_skills`) holds, 0.0 before.

- A policy that does report progress is passed through untouched.
- The check compares with a snapshot taken when the skill started (the lamp's state, the stamp
  marks so far), so "the lamp toggled" means toggled by this run.
"""

from __future__ import annotations

import numpy as np

from rhino_bt.policies.base import Policy, PolicyInput, PolicyOutput
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.scenario import Skill
from rhino_bt.signals import Observation
from rhino_bt.sim.success import SkillStart
from rhino_bt.sim.world import World


class SuccessCheckedPolicy:
    """A policy whose missing progress comes from the skill's success check.

    Args:
        inner: the policy that moves the robot.
        world: the simulated world the check reads.
    """

    def __init__(self, inner: Policy, world: World) -> None:
        self.inner = inner
        self.world = world
        self._skill: Skill | None = None
        self._start: SkillStart | None = None

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """Reset the inner policy and snapshot the world for the check."""
        self._skill = skill
        self._start = SkillStart.capture(self.world)
        self.inner.reset(skill, observation, start_pose)

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """The inner policy's command; its progress, or the check's verdict when it has none."""
        out = self.inner.step(inputs)
        if out.progress is not None or self._skill is None or self._start is None:
            return out
        record = SKILLS.get(self._skill.name)
        if record is None:
            return out
        return PolicyOutput(out.q, 1.0 if record.success(self.world, self._start) else 0.0, out.phase)
