"""The planner state: the rules of docs/semantics.md that are not local to one branch of the tree.

A compiled tree reacts to the human through one small mutable object, shared by its nodes
through the tree's own blackboard namespace (key ``planner``). It holds

- the *request*: the last accepted intention and the case of it that was chosen;
- the *owner*: the request whose branch may drive the robot now. It differs from the request
  only while an interrupted manipulation is being undone (rule 6): the old branch keeps the
  robot until its reverse skill or return-to-start has finished, then the new branch gets it;
- the *plan*: the skills still to run for the owner (prerequisites, then the target);
- the *active run*: the one skill running now (at most one at a time);
- the *occupancy*: what the hands hold and the world-state values, changed only by a
  successful end (``end`` and ``effects``) or a successful reverse (restoring the start);
- the acceptance bookkeeping of rule 1 (cooldown, the candidate run already decided);
- the record of every run and of every accepted intention not served as asked (refused for
  lack of a path, dropped or a cancel ignored under ``on_interrupt: none``), which the run
  summary reports.

Acceptance (rules 1-5) is :meth:`PlannerState.consider`, called once per task tick by the
``AcceptIntention`` node; the skill nodes call :meth:`start_run` and :meth:`end_run`. The
state knows the scenario and the occupancy graph, nothing of py_trees, so the plain state
machine of ``rhino-bt bench`` reuses it exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from rhino_bt.intent.debouncer import IntentReading
from rhino_bt.occupancy import OccupancyGraph, State, apply_transition, initial_state
from rhino_bt.scenario import IDLE, OnInterrupt, Scenario, Skill, SkillKind, SkillResult, SuccessSpec

_EPS = 1e-9
"""Timers are sums of tick periods: compare them with this slack."""


@dataclass(frozen=True)
class Request:
    """An accepted intention and the case of it that applies.

    Args:
        intention: the intention's name.
        case: index of the case in the intention's cases.
        skill: the case's target skill, None for cancel.
    """

    intention: str
    case: int
    skill: str | None


class Role(str, Enum):
    """Why a skill runs."""

    TARGET = "target"
    """The skill the accepted intention asked for."""
    PREREQUISITE = "prerequisite"
    """Inserted by the resolver before the target."""
    REVERSE = "reverse"
    """Undoing an interrupted manipulation (rule 6)."""
    RETURN_TO_START = "return_to_start"
    """Driving back to the pose an interrupted manipulation started from (rule 6)."""
    IDLE = "idle"
    """Holding the idle pose (rule 9)."""

    @property
    def counts_as_skill(self) -> bool:
        """Whether a script's ``expect.skills`` lists runs of this role."""
        return self in (Role.TARGET, Role.PREREQUISITE, Role.REVERSE)


class UnwindMode(str, Enum):
    """How an interrupted manipulation hands the robot over (rule 6)."""

    UNDO = "undo"
    """The reverse skill or the return to the start pose runs first."""
    FINISH = "finish"
    """The skill completes first (``on_interrupt: finish``)."""


@dataclass
class Unwind:
    """An interruption in progress: who gets the robot once the old branch lets go."""

    mode: UnwindMode
    skill: str
    pending: Request | None


@dataclass
class SkillRun:
    """One run of a skill, as the summary reports it.

    Args:
        skill: the skill's name.
        start_tick: tick on which it started.
        start_t: time at which it started.
        role: why it runs.
        origin: the occupancy state when it started.
        end_tick, end_t, result: filled in when it ends.
    """

    skill: str
    start_tick: int
    start_t: float
    role: Role
    origin: State
    start_pose: np.ndarray | None = None
    elapsed_s: float = 0.0
    progress: float | None = None
    """The policy's last progress (the tick log's ``progress``)."""
    phase: str | None = None
    """The policy's last phase (the tick log's ``phase``)."""
    end_tick: int | None = None
    end_t: float | None = None
    result: SkillResult | None = None

    def as_dict(self) -> dict[str, object]:
        """The run for the summary and the JSON log."""
        return {
            "skill": self.skill,
            "role": self.role.value,
            "start_tick": self.start_tick,
            "start_t": round(self.start_t, 6),
            "end_tick": self.end_tick,
            "end_t": None if self.end_t is None else round(self.end_t, 6),
            "result": None if self.result is None else self.result.value,
        }


class Unserved(str, Enum):
    """Why an accepted intention is not served as asked."""

    REFUSED = "refused"
    """Rule 7: no case of it matches, or no path on the occupancy graph leads to its skill."""
    DROPPED = "dropped"
    """Rule 6, ``on_interrupt: none``: the running skill finishes and the intention is dropped."""
    IGNORED = "ignored"
    """Rule 4 under ``on_interrupt: none``: a cancel does not stop the running skill, which
    finishes (the rest of its plan is dropped, then the robot idles)."""


@dataclass(frozen=True)
class Refusal:
    """An accepted intention that is not served as asked: refused, dropped or an ignored cancel.

    Args:
        intention: the intention's name.
        tick: the tick it was accepted on.
        t: that tick's time.
        reason: why, in words.
        kind: refused (rule 7), dropped or ignored (``on_interrupt: none``).
    """

    intention: str
    tick: int
    t: float
    reason: str
    kind: Unserved = Unserved.REFUSED

    def as_dict(self) -> dict[str, object]:
        """The refusal for the summary and the JSON log."""
        return {
            "intention": self.intention,
            "tick": self.tick,
            "t": round(self.t, 6),
            "kind": self.kind.value,
            "reason": self.reason,
        }


@dataclass
class PlannerState:
    """The shared state of one compiled tree (see the module docstring).

    Args:
        scenario: the validated scenario.
        graph: its occupancy graph (built once, shared with the resolvers).
    """

    scenario: Scenario
    graph: OccupancyGraph
    occupancy: State = field(init=False)
    request: Request | None = None
    owner: Request | None = None
    plan: list[str] = field(default_factory=list)
    active: SkillRun | None = None
    unwind: Unwind | None = None
    cooldown: int = 0
    tick: int = 0
    t: float = 0.0
    dt: float = 0.0
    accepted: str | None = None
    runs: list[SkillRun] = field(default_factory=list)
    refusals: list[Refusal] = field(default_factory=list)
    _decided_run: int = -1

    def __post_init__(self) -> None:
        self.occupancy = initial_state(self.scenario)

    # ------------------------------------------------------------------ queries

    def skill(self, name: str) -> Skill:
        """The scenario's skill of that name."""
        return self.scenario.skills[name]

    @property
    def manipulation_running(self) -> bool:
        """True while a manipulation skill (forward or reverse) runs."""
        return self.active is not None and self.scenario.skills[self.active.skill].is_manipulation

    @property
    def plan_holds_manipulation(self) -> bool:
        """True while the plan still holds a manipulation skill (rule 3's "continue")."""
        return any(self.scenario.skills[name].is_manipulation for name in self.plan)

    def threshold_for(self, intention: str) -> int:
        """Rule 1: the consecutive-candidate count that accepts ``intention`` now."""
        params = self.scenario.planner
        if self.manipulation_running:
            if self.scenario.intentions[intention].is_cancel:
                return params.cancel_frames
            return params.interrupt_frames
        return params.stable_frames

    def choose_case(self, intention: str, state: State) -> Request | None:
        """The first case of ``intention`` whose ``when`` holds in ``state``, as a request."""
        for index, case in enumerate(self.scenario.intentions[intention].cases):
            if state.meets(case.when):
                return Request(intention, index, case.skill)
        return None

    # ------------------------------------------------------------------ rules 1-5

    def begin_tick(self, tick: int, t: float, dt: float) -> None:
        """Start a task tick: the clock as the runtime saw it."""
        self.tick, self.t, self.dt = tick, t, dt
        self.accepted = None

    def consider(self, reading: IntentReading) -> None:
        """Rules 1-5: accept the debounced candidate when its time has come, and act on it.

        Called once per task tick, before any branch runs; does nothing while paused (the
        task tree is not ticked then).

        Args:
            reading: the debouncer's output for this tick.
        """
        if self.cooldown > 0:
            self.cooldown -= 1
            return
        name = reading.candidate
        if reading.run_id == self._decided_run or name not in self.scenario.intentions:
            return
        if reading.count < self.threshold_for(name):
            return
        current = self.request.intention if self.request is not None else IDLE
        if name == current:
            self._decided_run = reading.run_id  # already being served: this run is spent
            return
        idle = self.means_idle(name)
        if idle and (self.manipulation_running or self.plan_holds_manipulation):
            return  # rule 3: the plan goes on; idle stays pending while the human idles
        self._decided_run = reading.run_id
        self._accept(name, idle)

    def means_idle(self, intention: str) -> bool:
        """True for ``idle`` and for any intention whose every case leads to the idle skill."""
        if intention == IDLE:
            return True
        return all(case.skill == IDLE for case in self.scenario.intentions[intention].cases)

    def _accept(self, name: str, idle: bool) -> None:
        intention = self.scenario.intentions[name]
        if idle or intention.is_cancel:
            self.accepted = name
            running = self._uninterruptible()
            if intention.is_cancel and running is not None:
                reason = f"'{running}' has on_interrupt: none: it finishes, then the robot idles"
                self.refusals.append(Refusal(name, self.tick, self.t, reason, Unserved.IGNORED))
            self._switch_to(None)
            return
        after = self._state_after_interruption()
        if after is None:  # on_interrupt: none drops the new intention
            self.accepted = name
            reason = f"'{self._uninterruptible()}' has on_interrupt: none: it finishes"
            self.refusals.append(Refusal(name, self.tick, self.t, reason, Unserved.DROPPED))
            return
        request = self.choose_case(name, after)
        if request is None or request.skill is None:
            self._refuse(name, f"no case of '{name}' matches {after}")
            return
        target = self.scenario.skills[request.skill]
        if self.graph.plan(after, target.precondition) is None:
            self._refuse(name, f"no path from {after} to what '{target.name}' needs")
            return
        self.accepted = name
        self._switch_to(request)

    def _refuse(self, name: str, reason: str) -> None:
        self.refusals.append(Refusal(name, self.tick, self.t, reason))

    def _uninterruptible(self) -> str | None:
        """The running manipulation that nothing interrupts (``on_interrupt: none``), or None."""
        if self.unwind is not None or not self.manipulation_running or self.active is None:
            return None
        skill = self.skill(self.active.skill)
        return skill.name if skill.on_interrupt is OnInterrupt.NONE else None

    def _state_after_interruption(self) -> State | None:
        """The state the new plan will start from (rule 5); None when J is to be dropped."""
        if self.unwind is not None:
            if self.unwind.mode is UnwindMode.FINISH and self.active is not None:
                return apply_transition(self.scenario, self.occupancy, self.skill(self.active.skill).transition)
            return self.occupancy
        if self._uninterruptible() is not None:
            return None
        if not self.manipulation_running or self.active is None:
            return self.occupancy
        if self.skill(self.active.skill).on_interrupt is OnInterrupt.FINISH:
            return apply_transition(self.scenario, self.occupancy, self.skill(self.active.skill).transition)
        return self.occupancy

    def _switch_to(self, request: Request | None) -> None:
        """Make ``request`` the request; hand the robot over now or after the interruption."""
        self.request = request
        if self.unwind is not None:
            self.unwind.pending = request  # an interruption is not itself interrupted
            return
        if self.manipulation_running and self.active is not None:
            mode = self.skill(self.active.skill).on_interrupt
            if mode is OnInterrupt.NONE:  # cancel under a no-interrupt skill: it completes, then idle
                self.unwind = Unwind(UnwindMode.FINISH, self.active.skill, None)
                del self.plan[1:]
                return
            kind = UnwindMode.FINISH if mode is OnInterrupt.FINISH else UnwindMode.UNDO
            self.unwind = Unwind(kind, self.active.skill, request)
            del self.plan[1:]  # only the interrupted skill is left of the old plan
            return
        self.owner = request
        self.plan.clear()

    # ------------------------------------------------------------------ plan and runs

    def hand_over(self) -> None:
        """The interrupted branch has let go: the pending request's branch gets the robot."""
        pending = self.unwind.pending if self.unwind is not None else None
        self.unwind = None
        self.owner = pending
        self.plan.clear()

    def finish_request(self) -> None:
        """The owner's plan has ended (served, or dropped after a failure): idle."""
        if self.request == self.owner:
            self.request = None
        self.owner = None
        self.plan.clear()

    def advance(self) -> Skill | None:
        """The plan's head is done: the plan moves on to its next skill.

        Returns:
            The skill now at the head, or None when the plan is done (the caller serves the
            request: :meth:`finish_request`).
        """
        del self.plan[0]
        return self.skill(self.plan[0]) if self.plan else None

    def make_plan(self, target: Skill) -> bool:
        """Rule 7: the owner's plan, prerequisites then ``target``, from the current state.

        Args:
            target: the owner's target skill.

        Returns:
            True when a plan was made; False when no path exists (the owner is refused).
        """
        steps = self.graph.plan(self.occupancy, target.precondition)
        if steps is None:
            self.refuse_owner(f"no path from {self.occupancy} to what '{target.name}' needs")
            return False
        self.plan[:] = [*steps, target.name]
        return True

    def outcome(
        self, skill: Skill, success: SuccessSpec, run: SkillRun, progress: float | None, reading: IntentReading
    ) -> SkillResult | None:
        """Rule 8: how a running skill ends on this tick, or None while it goes on.

        Args:
            skill: the running skill.
            success: its success rule (return-to-start has its own).
            run: its run, with the elapsed time.
            progress: the policy's progress this tick.
            reading: the debouncer's reading (a motion mirrors the human's gesture).
        """
        if skill.kind is SkillKind.IDLE:
            return None
        timed_out = skill.timeout_s is not None and run.elapsed_s >= skill.timeout_s - _EPS
        if skill.kind is SkillKind.MOTION:
            mirrored = self.owner.intention if self.owner is not None else None
            if reading.candidate != mirrored and reading.count >= self.scenario.planner.stable_frames:
                return SkillResult.ENDED
            return SkillResult.TIMEOUT if timed_out else None
        if progress is not None and run.elapsed_s >= success.warmup_s - _EPS and progress >= success.threshold + _EPS:
            return SkillResult.SUCCESS
        return SkillResult.TIMEOUT if timed_out else None

    def refuse_owner(self, reason: str) -> None:
        """The owner's plan cannot be made from the state the interruption left: refuse it."""
        if self.owner is not None:
            self._refuse(self.owner.intention, reason)
        self.finish_request()

    def start_run(self, skill: str, role: Role, pose: np.ndarray | None) -> SkillRun:
        """Record that ``skill`` starts now.

        Args:
            skill: the skill's name.
            role: why it runs.
            pose: the measured joint pose at the start (for return-to-start).
        """
        run = SkillRun(skill, self.tick, self.t, role, self.occupancy, pose)
        self.active = run
        self.runs.append(run)
        return run

    def end_run(self, run: SkillRun, result: SkillResult, *, restore: State | None = None) -> None:
        """Record that ``run`` ended, and apply what its result means (rule 8).

        Args:
            run: the run that ends.
            result: how it ended.
            restore: for a successful reverse, the state to restore instead of the
                skill's own transition.
        """
        run.end_tick, run.end_t, run.result = self.tick, self.t, result
        skill = self.skill(run.skill)
        if result is SkillResult.SUCCESS:
            if restore is not None:
                self.occupancy = restore
            elif skill.kind is SkillKind.MANIPULATION and run.role is not Role.RETURN_TO_START:
                self.occupancy = apply_transition(self.scenario, self.occupancy, skill.transition)
        if skill.is_manipulation:
            self.cooldown = self.scenario.planner.cooldown_frames
        if self.active is run:
            self.active = None
