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
- A policy fault fails the skill (``failed``, occupancy unchanged) and the command of that
  tick is a hold of the measured pose; the run goes on (idle, or the next request). A fault is
  a :class:`~rhino_bt.policies.base.PolicyFailure`, any other exception the policy raises
  (logged with its traceback), or an answer that cannot be sent: targets that are not finite
  (NaN, inf) or not one per joint, or a progress that is not finite.
- Stopped from above while running (another branch took over): the run ends ``interrupted``
  (manipulation) or ``ended`` (motion, idle).

Ports (blackboard keys): reads ``planner``, ``observation``, ``intent``; writes ``command``.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from py_trees.common import Status

from rhino_bt.nodes import blackboard
from rhino_bt.nodes.base import RhinoBehaviour
from rhino_bt.nodes.planner import PlannerState, Role, SkillRun
from rhino_bt.occupancy import State
from rhino_bt.policies.base import Policy, PolicyFailure, PolicyInput, PolicyOutput
from rhino_bt.scenario import Skill, SkillResult, SuccessSpec
from rhino_bt.signals import Command

log = logging.getLogger(__name__)


def output_fault(out: PolicyOutput, n_joints: int) -> str | None:
    """Why a policy's answer cannot be sent, or None when it can.

    Args:
        out: the policy's answer.
        n_joints: the length of the robot's joint vector.

    Returns:
        A short reason (``targets not finite``), or None.
    """
    q = np.asarray(out.q)
    if q.shape != (n_joints,):
        return f"targets of shape {q.shape}, expected ({n_joints},)"
    if not np.all(np.isfinite(q)):
        return "targets not finite (NaN or inf)"
    if out.progress is not None and not math.isfinite(out.progress):
        return "progress not finite"
    return None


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
        super().__init__(
            label or skill.name,
            namespace,
            read=(blackboard.PLANNER, blackboard.OBSERVATION, blackboard.INTENT),
            write=(blackboard.COMMAND,),
        )
        self.skill = skill
        self.policy = policy
        self.fixed_role = role
        self.success = success or skill.success
        self.restore: State | None = None
        """For a reverse: the state its success restores (set by ReverseSkillInterrupt)."""
        self.run: SkillRun | None = None
        self._fresh = False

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
        except PolicyFailure as failure:
            return self._fail(planner, str(failure))
        except Exception as error:  # a learned policy's bug must not take the robot down
            log.exception("policy of %s raised", self.skill.name)
            return self._fail(planner, f"the policy raised {type(error).__name__}: {error}")
        bad = output_fault(out, observation.robot.q.shape[0])
        if bad is not None:
            return self._fail(planner, bad)
        self.bb.command.set(Command(out.q, source=self.skill.name))
        run.progress, run.phase = out.progress, out.phase
        result = planner.outcome(self.skill, self.success, run, out.progress, self.bb.intent.get())
        return Status.RUNNING if result is None else self._end(planner, result)

    def _fail(self, planner: PlannerState, why: str) -> Status:
        """A policy fault: hold the measured pose this tick, end the run ``failed``."""
        observation = self.bb.observation.get()
        self.feedback_message = why
        log.warning("skill %s failed at t %.2f s: %s", self.skill.name, planner.t, why)
        self.bb.command.set(Command(observation.robot.q.copy(), hold=True, source=self.skill.name))
        return self._end(planner, SkillResult.FAILED)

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
