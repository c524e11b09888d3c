"""The paper's Algorithm 1 as a plain state machine: the baseline of ``rhino-bt bench`` only.

This module exists to measure the compiled behaviour tree against: it is what a careful
engineer would write by hand instead of a tree, a loop over a ``switch`` on the robot's
current activity, and it must behave exactly like the tree (the bench and
``tests/test_baseline.py`` check that their outputs are identical). It is not a second
runtime: scenarios run through :func:`rhino_bt.compile.compile_tree`.

What it shares with the tree, so that only the *execution structure* differs:

- Rules 1-5 (acceptance, cooldown, the request, the owner, interruption bookkeeping) and the
  record of runs and refusals: :class:`~rhino_bt.nodes.planner.PlannerState`, the very object
  the tree's nodes use (``consider``, ``start_run``, ``end_run``, ``hand_over``,
  ``finish_request``, ``refuse_owner``).
- The occupancy graph and its cheapest-path plans (rule 7).
- The policies (the same :class:`~rhino_bt.policies.base.PolicyFactory`, e.g. ``DryPolicies``).
- The safety decision of docs/safety.md (distance, perception timeout, hysteresis):
  :class:`~rhino_bt.nodes.safety.SafetyMonitor`, the py_trees-free core of the tree's
  SafetySupervisor.

What it writes by hand (the tree's IntentionSwitch, OccupancyResolver, ReverseSkillInterrupt,
SkillLeaf and SafetyGuard), as one ``switch`` over :class:`Mode` per tick::

    if unsafe:                       hold the pose at the onset of the pause (rule 10)
    accept the candidate             PlannerState.consider (rules 1-5)
    if the owner changed:            the running skill ends (interrupted / ended)
    switch mode:
      STOPPED       -> start idle, or plan the owner's request (refuse when no path)
      IDLE          -> hold the idle pose (rule 9)
      RUNNING_PLAN  -> step the plan's head skill; on success the next one starts
                       (re-planned when its start no longer holds); an UNDO interruption
                       -> UNDOING, a FINISH one -> FINISHING
      FINISHING     -> the interrupted skill completes, then the pending request is served
      UNDOING       -> the reverse skill / return to start runs, then the pending request
                       is served (rule 6)

The machine has the same duck type as :class:`~rhino_bt.compile.CompiledTree` (``scenario``,
``planner``, ``paused``, ``safety``, ``tick``), so :class:`~rhino_bt.runtime.loop.TickLoop`
drives it unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from rhino_bt.compile import RETURN_SUCCESS
from rhino_bt.intent.debouncer import IntentReading
from rhino_bt.nodes.blackboard import TickClock
from rhino_bt.nodes.planner import PlannerState, Request, Role, SkillRun, UnwindMode
from rhino_bt.nodes.safety import KeyPoints, SafetyMonitor, SafetyReport, robot_points
from rhino_bt.occupancy import OccupancyGraph, State
from rhino_bt.policies.base import Policy, PolicyFactory, PolicyFailure, PolicyInput
from rhino_bt.runtime.session import run_dry
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import (
    IDLE,
    OnInterrupt,
    Scenario,
    Script,
    Skill,
    SkillResult,
    SuccessSpec,
)
from rhino_bt.signals import Command, Observation

_EPS = 1e-9
_MAX_HANDOVERS = 4
"""As the tree's IntentionSwitch: at most this many activities start within one tick."""


# --------------------------------------------------------------------------- the machine


class Mode(str, Enum):
    """What the robot is doing: the states of Algorithm 1's switch."""

    STOPPED = "stopped"
    """Nothing runs (before the first tick, or the last activity has just ended)."""
    IDLE = "idle"
    """No request: the idle skill holds the pose that fits the hands (rule 9)."""
    RUNNING_PLAN = "running_plan"
    """A skill of the owner's plan runs (prerequisites, then the target)."""
    FINISHING = "finishing"
    """An interrupted ``finish``/``none`` skill completes, then the pending request's turn."""
    UNDOING = "undoing"
    """An interrupted manipulation is undone: its reverse skill or the return to start."""


@dataclass
class _Step:
    """The one skill running now, with what a SkillLeaf would hold for it."""

    skill: Skill
    policy: Policy
    success: SuccessSpec
    run: SkillRun
    restore: State | None = None
    fresh: bool = True


def _key(owner: Request | None) -> tuple[str, int] | None:
    return None if owner is None else (owner.intention, owner.case)


class AlgorithmOneMachine:
    """Algorithm 1 of the paper as a hand-written state machine (see the module docstring).

    Args:
        scenario: the validated scenario.
        policies: makes each skill's policy (the same factory the tree is compiled with).
        key_points: the robot kinematics for the safety decision; None takes the key points
            the backend reports.
    """

    def __init__(self, scenario: Scenario, policies: PolicyFactory, *, key_points: KeyPoints | None = None) -> None:
        self.scenario = scenario
        self.planner = PlannerState(scenario, OccupancyGraph(scenario))
        self.mode = Mode.STOPPED
        self.key_points = key_points
        self._paused = False
        self._safety = SafetyReport(False, None, None, 0)
        self._monitor = SafetyMonitor(scenario.safety)
        self._hold: np.ndarray | None = None
        self._serving: tuple[str, int] | None = None
        self._step: _Step | None = None
        self._command: Command | None = None
        self._policies = {name: policies.policy_for(skill) for name, skill in scenario.skills.items()}
        self._returns = {
            name: policies.return_policy(skill)
            for name, skill in scenario.skills.items()
            if skill.is_manipulation and skill.on_interrupt in (OnInterrupt.REVERSE, OnInterrupt.RETURN_TO_START)
        }

    # ------------------------------------------------------------------ the tick loop's view

    @property
    def paused(self) -> bool:
        """Whether the last tick was paused by the safety decision."""
        return self._paused

    @property
    def safety(self) -> SafetyReport:
        """The latest safety report."""
        return self._safety

    def tick(self, clock: TickClock, observation: Observation, reading: IntentReading) -> Command | None:
        """One pass of Algorithm 1's loop.

        Args:
            clock: the tick's number, time and period.
            observation: the backend's reading.
            reading: the debouncer's output.

        Returns:
            This tick's command, or None when no skill wrote one.
        """
        self._command = None
        human = observation.human
        if human is None:
            self._safety = self._monitor.update(None, None)
        else:
            robot = robot_points(observation, self.key_points)
            self._safety = self._monitor.update(robot, human.hand_points)
        if self._safety.unsafe:  # rule 10: nothing advances, hold the pose of the onset
            if not self._paused or self._hold is None:
                self._hold = observation.robot.q.copy()
            self._paused = True
            return Command(self._hold, hold=True, source="safety")
        self._paused = False
        planner = self.planner
        planner.begin_tick(clock.tick, clock.t, clock.dt)
        planner.consider(reading)  # rules 1-5: the one shared implementation
        for _ in range(_MAX_HANDOVERS):
            owner = planner.owner
            key = _key(owner)
            if key != self._serving and self.mode is not Mode.STOPPED:
                self._halt()  # another intention owns the robot: what runs ends now
            self._serving = key
            if self._execute(owner, observation, reading):
                break  # else it has ended and handed over: the next owner starts at once
        return self._command

    # ------------------------------------------------------------------ the switch

    def _execute(self, owner: Request | None, observation: Observation, reading: IntentReading) -> bool:
        """Advance the current activity one tick; True while it goes on."""
        planner = self.planner
        if self.mode is Mode.STOPPED:
            if owner is None:
                idle = self.scenario.skills[IDLE]
                self._start(idle, Role.IDLE, self._policies[IDLE], idle.success, observation)
                self.mode = Mode.IDLE
            elif self._make_plan(owner):
                self.mode = Mode.RUNNING_PLAN
            else:
                return False  # refused: nothing changes, the robot idles
        if self.mode is Mode.IDLE:
            if self._advance(observation, reading) is None:
                return True
            self.mode = Mode.STOPPED
            return False
        if self.mode is Mode.RUNNING_PLAN:
            return self._run_plan(owner, observation, reading)
        if self.mode is Mode.FINISHING:
            if self._advance(observation, reading) is None:
                return True
            planner.hand_over()
            self.mode = Mode.STOPPED
            return False
        # Mode.UNDOING
        if self._advance(observation, reading) is None:
            return True
        planner.hand_over()  # undone, whatever the result: the pending request's turn
        self.mode = Mode.STOPPED
        return False

    def _run_plan(self, owner: Request | None, observation: Observation, reading: IntentReading) -> bool:
        """RUNNING_PLAN: the plan's head runs; the next starts on the same tick when it ends."""
        planner = self.planner
        assert owner is not None
        while True:
            if self._step is None:  # the plan's head starts
                skill = planner.skill(planner.plan[0])
                role = Role.TARGET if owner.skill == skill.name else Role.PREREQUISITE
                self._start(skill, role, self._policies[skill.name], skill.success, observation)
            elif planner.unwind is not None:  # another intention was accepted (rule 6)
                if planner.unwind.mode is UnwindMode.UNDO:
                    self._begin_undo(observation)
                else:
                    self.mode = Mode.FINISHING
                return self._execute(owner, observation, reading)
            result = self._advance(observation, reading)
            if result is None:
                return True
            if result not in (SkillResult.SUCCESS, SkillResult.ENDED):
                planner.finish_request()  # a failed step drops the rest of the plan (rule 8)
                self.mode = Mode.STOPPED
                return False
            head = planner.advance()
            if head is None:
                planner.finish_request()  # served
                self.mode = Mode.STOPPED
                return False
            if not planner.occupancy.meets(head.precondition) and not self._make_plan(owner):
                self.mode = Mode.STOPPED
                return False

    def _make_plan(self, owner: Request) -> bool:
        """Rule 7: prerequisites then the target, from the current state; refuse without a path."""
        assert owner.skill is not None
        return self.planner.make_plan(self.planner.skill(owner.skill))

    def _begin_undo(self, observation: Observation) -> None:
        """Rule 6: the running manipulation is interrupted; its undo starts on this tick."""
        step = self._step
        assert step is not None
        origin, start_pose = step.run.origin, step.run.start_pose
        self._halt()
        skill = step.skill
        if skill.on_interrupt is OnInterrupt.REVERSE and skill.reverse is not None:
            reverse = self.scenario.skills[skill.reverse]
            self._start(reverse, Role.REVERSE, self._policies[reverse.name], reverse.success, observation)
            assert self._step is not None
            self._step.restore = origin
        else:
            policy = self._returns[skill.name]
            policy.set_goal(start_pose)
            self._start(skill, Role.RETURN_TO_START, policy, RETURN_SUCCESS, observation)
        self.mode = Mode.UNDOING

    # ------------------------------------------------------------------ one skill

    def _start(self, skill: Skill, role: Role, policy: Policy, success: SuccessSpec, observation: Observation) -> None:
        pose = observation.robot.q.copy()
        run = self.planner.start_run(skill.name, role, pose)
        policy.reset(skill, observation, pose)
        self._step = _Step(skill, policy, success, run)

    def _halt(self) -> None:
        """The running skill is stopped from outside: interrupted (manipulation) or ended."""
        step = self._step
        if step is not None:
            result = SkillResult.INTERRUPTED if step.skill.is_manipulation else SkillResult.ENDED
            self.planner.end_run(step.run, result)
        self._step = None
        self.mode = Mode.STOPPED

    def _advance(self, observation: Observation, reading: IntentReading) -> SkillResult | None:
        """Step the running skill (rule 8); its result when it ends this tick, else None."""
        planner = self.planner
        step = self._step
        assert step is not None
        run = step.run
        if step.fresh:
            step.fresh = False
        else:
            run.elapsed_s += planner.dt
        skill = step.skill
        try:
            out = step.policy.step(PolicyInput(observation, run.elapsed_s, planner.occupancy.as_dict()))
        except PolicyFailure:
            self._command = Command(observation.robot.q.copy(), hold=True, source=skill.name)
            return self._end(SkillResult.FAILED)
        self._command = Command(out.q, source=skill.name)
        result = planner.outcome(skill, step.success, run, out.progress, reading)
        return None if result is None else self._end(result)

    def _end(self, result: SkillResult) -> SkillResult:
        step = self._step
        assert step is not None
        restore = step.restore if result is SkillResult.SUCCESS else None
        self.planner.end_run(step.run, result, restore=restore)
        self._step = None
        return result


# --------------------------------------------------------------------------- runs


def run_baseline(script: Script, seconds: float | None = None) -> RunSummary:
    """Run a script with the state machine, as ``run_dry`` runs it with the compiled tree.

    Same backend (dry), intention source (the script), clock (simulated) and policies (the
    timed stand-ins); deterministic.

    Args:
        script: the script to play.
        seconds: how long to run; the script's ``duration_s`` when None.

    Returns:
        The run's summary.
    """
    return run_dry(script, seconds=seconds, build=AlgorithmOneMachine)
