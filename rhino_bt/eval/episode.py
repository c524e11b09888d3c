"""Episodes of one skill: the skill's start reached through the physics, then the skill alone.

An episode runs on a simulation rig (:mod:`rhino_bt.eval.rig`) through the one tick loop, as
``tick --sim`` does: the safety guard and its supervisor, the command filter, the failure hold.
Only the task tree is smaller: the skill's own leaf (:func:`rhino_bt.compile.compile_skill_tree`).

- :func:`prerequisites`: the skills that lead from the scenario's initial state to the skill's
  start, from the occupancy graph: the tree's own plan, or one through the human's parts where
  the tree has none (it never inserts settle_cap, but handover_cap needs the cap on the rack).
- :func:`prepare_start` runs each prerequisite as a skill of its own, its human part played: an
  object a skill starts holding (place_can, stamp_paper) is grasped by the grasp constraint,
  never put into the hand by setting its pose.
- :func:`start_skill` gives the human the skill's part (its record's ``human``,
  :mod:`rhino_bt.policies.sim_skills`: the plate it offers, the take of what the robot holds
  out) and any further events, their times counted from the skill's start.
- :func:`run_skill` compiles the skill's tree with the rig's policies and ticks it until the
  skill's run ends (its success threshold, its timeout, a failure) or a time limit; the result
  carries whether the skill's success check (its record's ``success``) held.
- :func:`run_episode` is all of it for one layout and person: the episode of
  ``rhino-bt eval experts``.
- :func:`start_motion` and :func:`gesture_shown` start an expressive motion's episode: the
  world at the motion's start, the person showing its gesture, and the robot perceiving it (the
  oracle in place of the intention model) for as long as it is shown. The motion recorder, the
  motion videos and the motion benchmark all start their episodes so.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from rhino_bt.compile import compile_skill_tree
from rhino_bt.eval.checked import SuccessCheckedPolicy
from rhino_bt.eval.rig import SimRig, build_rig
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.intent.source import IntentionSource, ScriptIntentionSource
from rhino_bt.nodes.planner import SkillRun
from rhino_bt.occupancy import OccupancyGraph, initial_state
from rhino_bt.policies.base import Policy
from rhino_bt.policies.experts.base import ScriptedExpert
from rhino_bt.policies.sim_skills import SKILLS, HumanPart
from rhino_bt.runtime.clock import Clock
from rhino_bt.runtime.loop import TickFrame, TickObserver
from rhino_bt.runtime.session import script_for
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import IntentionEvent, Scenario, Script, SkillResult, TimelineEvent, motion_intentions
from rhino_bt.sim.human import LeaderHuman
from rhino_bt.sim.success import SkillStart
from rhino_bt.sim.tracking import DEFAULT_TRACKING, TrackingNoise
from rhino_bt.sim.world import World

SLACK_S = 10.0
"""How long past its timeout a skill may run before an episode is cut (a pause that never ends)."""


@dataclass(frozen=True)
class SkillOutcome:
    """How one skill ran on a rig.

    Args:
        skill: the skill.
        run: its run as the planner recorded it, or None when it never started.
        success: the run ended in success and the skill's success check held.
        time_s: how long the skill ran (s; pauses of the guard excluded).
        progress: the policy's last progress.
        timed_out: the run ended by its timeout or by the episode's limit.
        t0: the world's time when the skill started (its human part's zero).
        policy: the policy that ran it.
        summary: the tick loop's summary of the skill's ticks (their timings).
    """

    skill: str
    run: SkillRun | None
    success: bool
    time_s: float
    progress: float
    timed_out: bool
    t0: float
    policy: Policy
    summary: RunSummary | None = None

    @property
    def reactions(self) -> tuple[tuple[float, str, str], ...]:
        """The expert's reaction log (sim times, ``start`` / ``end``); empty for other policies."""
        policy = unwrapped(self.policy)
        return tuple(policy.reaction_log) if isinstance(policy, ScriptedExpert) else ()


def unwrapped(policy: Policy) -> Policy:
    """The policy that moves the robot, without the success check the rig wraps it in."""
    return policy.inner if isinstance(policy, SuccessCheckedPolicy) else policy


def human_part(skill: str) -> HumanPart | None:
    """The human's part in ``skill`` (its record's), or None."""
    record = SKILLS.get(skill)
    return record.human if record is not None else None


def prerequisites(scenario: Scenario, skill: str) -> tuple[str, ...]:
    """The skills an episode of ``skill`` runs first, from the scenario's initial state.

    The plan the tree's own resolver would make (resolvable skills only), or, when there is
    none, the cheapest one through the skills that need the human's part (handover_cap: the
    human hands the cap to the rack first, settle_cap).

    Raises:
        KeyError: when no series of skills reaches the skill's start.
    """
    start, goal = initial_state(scenario), scenario.skills[skill].precondition
    plan = OccupancyGraph(scenario).plan(start, goal)
    if plan is None:
        plan = OccupancyGraph(scenario, resolvable_only=False).plan(start, goal)
    if plan is None:
        raise KeyError(f"no series of skills of {scenario.id} reaches the start of {skill}")
    return plan


def start_skill(rig: SimRig, skill: str, timeline: Sequence[TimelineEvent] = ()) -> LeaderHuman:
    """The human's part in ``skill`` and ``timeline``, played from now on (when there is any).

    Returns:
        The human now playing (unchanged when the skill has no part and no events are given).
    """
    part = human_part(skill)
    if part is None and not timeline:
        return rig.human
    events = [*(part.timeline() if part is not None else ()), *timeline]
    return rig.play(events, dict(part.holding) if part is not None else {})


def run_skill(
    rig: SimRig,
    skill: str,
    *,
    max_s: float | None = None,
    observers: Sequence[TickObserver] = (),
    policy: Policy | None = None,
    source: IntentionSource | None = None,
    clock: Clock | None = None,
) -> SkillOutcome:
    """Run ``skill`` alone on ``rig`` through the tick loop until its run ends (module docstring).

    Args:
        rig: the rig, its human already playing the skill's part (:func:`start_skill`).
        skill: the skill.
        max_s: a time limit shorter than the skill's timeout and :data:`SLACK_S`.
        observers: see every tick (metrics, traces, recorders).
        policy: the skill's policy; the rig's expert when None.
        source: the intention the robot perceives, on the episode's clock (0 when the skill
            starts); the human shows nothing when None. A motion runs while its gesture is
            perceived and ends ``stable_frames`` after it stops.
        clock: the loop's clock (default: the simulated one, as fast as the machine goes; a
            :class:`~rhino_bt.runtime.clock.WallClock` for a run at the robot's pace).

    Returns:
        The outcome.
    """
    scenario = rig.scenario
    spec = scenario.skills[skill]
    policy = policy if policy is not None else rig.policies().policy_for(spec)
    tree = compile_skill_tree(scenario, skill, policy, key_points=rig.kinematics.key_points)
    if source is None:  # the human shows nothing
        source = ScriptIntentionSource(script_for(scenario, 0.0), list(scenario.intentions))
    t0 = float(rig.world.data.time)
    start = SkillStart.capture(rig.world)
    limit = max_s if max_s is not None else (spec.timeout_s or 15.0) + SLACK_S

    def ended(frame: TickFrame) -> bool:
        runs = frame.tree.planner.runs
        return bool(runs) and runs[-1].result is not None

    summary = rig.loop(tree, source, clock=clock, observers=observers).run(limit, until=ended)
    run = tree.planner.runs[-1] if tree.planner.runs else None
    result = run.result if run is not None else None
    record = SKILLS.get(skill)
    success = result is SkillResult.SUCCESS and record is not None and bool(record.success(rig.world, start))
    return SkillOutcome(
        skill,
        run,
        success,
        round(run.elapsed_s, 4) if run is not None else 0.0,
        run.progress or 0.0 if run is not None else 0.0,
        result is None or result is SkillResult.TIMEOUT,
        t0,
        policy,
        summary,
    )


def prepare_start(rig: SimRig, skill: str) -> bool:
    """Bring the rig's world into a state ``skill`` can start from, through the physics.

    Args:
        rig: a freshly built rig.
        skill: the skill about to run.

    Returns:
        Whether every prerequisite skill succeeded.
    """
    ok = True
    for name in prerequisites(rig.scenario, skill):
        had_part = human_part(name) is not None
        start_skill(rig, name)
        ok = run_skill(rig, name).success and ok
        if had_part:  # the prerequisite's hand-over is over: the human stands idle again
            rig.play()
    return ok


def start_motion(rig: SimRig, motion: str, hold_s: float) -> tuple[bool, str]:
    """Bring the world to ``motion``'s start and have the person begin its gesture.

    Args:
        rig: a freshly built rig.
        motion: an expressive motion of the rig's scenario (one an intention asks for).
        hold_s: how long the person shows the gesture (s, from now).

    Returns:
        Whether the start was reached (:func:`prepare_start`; the gesture is played either way,
        so a recording keeps its failed episodes) and the gesture: the intention that asks for
        ``motion``.

    Raises:
        KeyError: for a skill no intention asks for as a motion.
    """
    prepared = prepare_start(rig, motion)
    gesture = motion_intentions(rig.scenario)[motion]
    rig.play([IntentionEvent(0.0, gesture, hold_s=hold_s)])
    return prepared, gesture


def gesture_shown(scenario: Scenario, gesture: str, hold_s: float) -> ScriptIntentionSource:
    """The robot perceives ``gesture`` for ``hold_s`` from the episode's start, then idle.

    The oracle stand-in for the intention model, for episodes that measure a motion alone.

    Args:
        scenario: the scenario.
        gesture: the intention shown.
        hold_s: for how long (s).

    Returns:
        The intention source.
    """
    shown = IntentionEvent(0.0, gesture, hold_s=hold_s)
    return ScriptIntentionSource(Script(scenario, duration_s=hold_s, timeline=(shown,)), list(scenario.intentions))


@dataclass(frozen=True)
class EpisodeResult:
    """One episode of one skill.

    Args:
        skill: the skill.
        success: the run ended in success and its success check held.
        time_s: how long the skill ran (s).
        progress: the last progress value.
        timed_out: it ran to its timeout.
        prepared: the start state was reached (False: a prerequisite failed; not run).
        reactions: the expert's reaction log (sim times, ``start`` / ``end``).
        t0: the sim time at which the skill started (the timeline's zero).
        signalled: the policy's own progress ended the run in success (ACT's success head, an
            expert's phases), whether the success check then held or not.
    """

    skill: str
    success: bool
    time_s: float
    progress: float
    timed_out: bool
    prepared: bool = True
    reactions: tuple[tuple[float, str, str], ...] = ()
    t0: float = 0.0
    signalled: bool = False


def run_episode(
    scenario: Scenario | str,
    skill_name: str,
    *,
    layout_seed: int,
    person_seed: int,
    ood: bool,
    max_s: float | None = None,
    timeline: Sequence[TimelineEvent] = (),
    on_step: Callable[[World, LeaderHuman, Policy], None] | None = None,
    perturb: int = 0,
    tracking: TrackingNoise | None = DEFAULT_TRACKING,
    policies: str = "experts",
) -> EpisodeResult:
    """One episode of ``skill_name`` driven by its expert (module docstring), or by another
    of the rig's policies (``policies``: ``learned`` for the scenario's own).

    Args:
        scenario: the scenario, its name (``dining``) or its file.
        skill_name: the skill.
        layout_seed: the world's layout seed.
        person_seed: the person (``rhino_bt.sim.human.Person.sample``).
        ood: the out-of-distribution world.
        max_s: a time limit shorter than the skill's timeout.
        timeline: script events the human plays during the skill (e.g. ``DisturbEvent``), their
            times counted from the skill's start.
        on_step: called with the world, the human now playing and the skill's policy (the
            expert itself) on every tick of the skill, once the tick's command is decided and
            before the physics runs it (for tests and logs); not on its prerequisites' ticks.
        perturb: the perturbation seed (:mod:`rhino_bt.sim.perturb`; 0: none).
        tracking: the perception's errors (:mod:`rhino_bt.sim.tracking`); None: exact.
        policies: the rig's policy factory that runs the skill (:meth:`SimRig.policies`); its
            prerequisites are always brought about by the experts.

    Returns:
        The episode's result.
    """
    sc = scenario if isinstance(scenario, Scenario) else resolve_scenario(scenario)
    rig = build_rig(sc, layout=layout_seed, person=person_seed, ood=ood, perturb=perturb, holding={}, tracking=tracking)
    if not prepare_start(rig, skill_name):
        return EpisodeResult(skill_name, False, 0.0, 0.0, False, prepared=False)
    start_skill(rig, skill_name, timeline)
    policy = rig.policies(policies, learned=(skill_name,)).policy_for(sc.skills[skill_name])
    watch: list[TickObserver] = []
    if on_step is not None:
        expert = unwrapped(policy)
        watch.append(lambda frame: on_step(rig.world, rig.human, expert))
    outcome = run_skill(rig, skill_name, max_s=max_s, observers=watch, policy=policy)
    signalled = outcome.run is not None and outcome.run.result is SkillResult.SUCCESS
    return EpisodeResult(
        skill_name, outcome.success, outcome.time_s, outcome.progress, outcome.timed_out, True,
        outcome.reactions, outcome.t0, signalled,
    )
