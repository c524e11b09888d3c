"""SkillLeaf: runs one policy for one skill and reports how it ends.

- On start (``initialise``): records a run in the planner (with the measured pose, which
  return-to-start drives back to) and resets the policy.
- Every tick: adds the tick's period to the run's elapsed time (not on the start tick, and not
  while paused, since a paused tree is not ticked), asks the policy for joint targets and
  progress, and writes the command.
- A manipulation (and a reverse) succeeds after ``warmup_s`` once progress > ``threshold``;
  it fails with ``timeout`` after ``timeout_s`` (rule 8). Only success changes the occupancy.
- A motion mirrors the human's gesture: it ends (SUCCESS, result ``ended``) once another
  intention, idle included, has been the candidate for ``stable_frames`` ticks (rule 8).
- Idle holds the pose that fits what the hands hold and never ends (rule 9).
- A policy fault (:class:`~rhino_bt.policies.base.PolicyFailure`) fails the skill (``failed``).
- Stopped from above while running (another branch took over): the run ends ``interrupted``
  (manipulation) or ``ended`` (motion, idle).

Ports (blackboard keys): reads ``planner``, ``observation``, ``intent``; writes ``command``.
"""

from __future__ import annotations

from py_trees.common import Status

from rhino_bt.backends.base import Command
from rhino_bt.nodes import blackboard
from rhino_bt.nodes.base import RhinoBehaviour
from rhino_bt.nodes.planner import PlannerState, Role, SkillRun
from rhino_bt.occupancy import State
from rhino_bt.policies.base import Policy, PolicyFailure, PolicyInput
from rhino_bt.scenario import Skill, SkillResult, SuccessSpec


class SkillLeaf(RhinoBehaviour):
    """One skill, one policy (see the module docstring).

    Args:
        skill: the skill it runs.
        policy: the policy that runs it.
        namespace: the tree's blackboard namespace.
        role: a fixed role (``reverse``, ``return_to_start``, ``idle``), or None to take
            ``target`` or ``prerequisite`` from the plan.
        success: overrides the skill's success rule (return-to-start ends on arrival).
        label: what DOT shows; the skill's name by default.
    """

    def __init__(
        self,
        skill: Skill,
        policy: Policy,
        namespace: str,
        *,
        role: Role | None = None,
        success: SuccessSpec | None = None,
        label: str | None = None,
    ) -> None:
        super().__init__(label or skill.name, namespace)
        self.skill = skill
        self.policy = policy
        self.fixed_role = role
        self.success = success or skill.success
        self.restore: State | None = None
        """For a reverse: the state its success restores (set by ReverseSkillInterrupt)."""
        self.run: SkillRun | None = None
        self._fresh = False
        self.bb = blackboard.Ports(
            self.name,
            namespace,
            read=(blackboard.PLANNER, blackboard.OBSERVATION, blackboard.INTENT),
            write=(blackboard.COMMAND,),
        )

    def _role(self, planner: PlannerState) -> Role:
        if self.fixed_role is not None:
            return self.fixed_role
        owner = planner.owner
        return Role.TARGET if owner is not None and owner.skill == self.skill.name else Role.PREREQUISITE

    def initialise(self) -> None:
        """Record the run's start and reset the policy."""
        planner: PlannerState = self.bb.planner.get()
        observation = self.bb.observation.get()
        pose = observation.robot.q.copy()
        self.run = planner.start_run(self.skill.name, self._role(planner), pose)
        self._fresh = True
        self.policy.reset(self.skill, observation, pose)

    def update(self) -> Status:
        """Advance the policy one tick and decide whether the skill has ended."""
        planner: PlannerState = self.bb.planner.get()
        run = self.run
        assert run is not None
        if self._fresh:
            self._fresh = False
        else:
            run.elapsed_s += planner.dt
        observation = self.bb.observation.get()
        try:
            out = self.policy.step(PolicyInput(observation, run.elapsed_s, planner.occupancy.as_dict()))
        except PolicyFailure as fault:
            self.feedback_message = str(fault)
            self.bb.command.set(Command(observation.robot.q.copy(), hold=True, source=self.skill.name))
            return self._end(planner, SkillResult.FAILED)
        self.bb.command.set(Command(out.q, source=self.skill.name))
        result = planner.outcome(self.skill, self.success, run, out.progress, self.bb.intent.get())
        return Status.RUNNING if result is None else self._end(planner, result)

    def _end(self, planner: PlannerState, result: SkillResult) -> Status:
        assert self.run is not None
        planner.end_run(self.run, result, restore=self.restore if result is SkillResult.SUCCESS else None)
        self.run = None
        ok = result in (SkillResult.SUCCESS, SkillResult.ENDED)
        return Status.SUCCESS if ok else Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        """Stopped from above while running: the run ends interrupted (or ended)."""
        if new_status == Status.INVALID and self.run is not None:
            result = SkillResult.INTERRUPTED if self.skill.is_manipulation else SkillResult.ENDED
            self.bb.planner.get().end_run(self.run, result)
            self.run = None
