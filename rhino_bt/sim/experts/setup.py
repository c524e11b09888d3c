"""Episodes of one skill driven by its expert: the start state, and one run at 30 Hz.

- :func:`prepare_start` puts a freshly built world into a state the skill can start from. For a
  skill that starts holding something (place_can, place_sponge, place_stamp, stamp_paper), it
  runs the forward expert (pick_can, ...) in the physics first: the object is grasped by the
  grasp constraint, never put into the hand by setting its pose. Skills that start from the
  layout need nothing.
- :func:`run_episode` builds the world for one layout and person, prepares the start, and runs
  the skill's expert at the scenario's rate (``world.step`` substeps, the human posed idle)
  until the policy's progress passes the success threshold after the warm-up, or the skill's
  ``timeout_s``. Success is the skill's success check (:data:`rhino_bt.sim.success.SUCCESS_CHECKS`)
  at that moment, and an episode that runs to the timeout fails.
- ``run_episode(..., timeline=[DisturbEvent(1.0, "take_can", 2.0), ...])`` plays a script
  timeline against the skill: once the start is prepared, a fresh ``LeaderHuman`` is built
  with that timeline, its event times counted from the skill's start, and ``on_hold =
  world.hold`` (so that ``world.held_by`` knows what the human takes); it is posed every tick
  (after the physics, so before the policy's next step), and the grasp rules know it.
  ``EpisodeResult.reactions`` is the expert's reaction log (sim times, ``start`` / ``end``),
  ``EpisodeResult.t0`` the sim time at which the skill started.
- A hand-over skill (:data:`HUMAN_SCRIPTS`: get_plate_from_human, handover_plate, pick_tissue,
  settle_cap, handover_cap, pick_book) gets its human part the same way (:func:`skill_human`): its own
  timeline (played before any ``timeline`` given): what the human holds at the start (the plate
  or cap it offers) and the ``take`` of what the robot holds out. A prerequisite with a human
  part (settle_cap before handover_cap) gets it too.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from rhino_bt.backends.base import Observation, RobotState
from rhino_bt.policies.base import Policy, PolicyInput
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import IntentionEvent, Scenario, Skill, TakeEvent, TimelineEvent
from rhino_bt.sim.experts import dining, office
from rhino_bt.sim.success import SUCCESS_CHECKS, SkillStart
from rhino_bt.sim.world import TIMESTEP, World, build_world

PREREQUISITES: dict[str, tuple[str, ...]] = {
    "place_can": ("pick_can",),
    "place_sponge": ("pick_sponge",),
    "place_stamp": ("pick_stamp",),
    "stamp_paper": ("pick_stamp",),
    **dining.PREREQUISITES,
    **office.PREREQUISITES,
}
"""Skill -> the forward skills run (in the physics) before it can start."""


@dataclass(frozen=True)
class HumanSetup:
    """How the human takes part in a skill that needs one (a hand-over).

    Args:
        timeline: returns the script events the human plays, their times counted from the
            skill's start (played before any ``timeline`` given to :func:`run_episode`).
        holding: what the human holds when the skill starts, object -> hand.
    """

    timeline: Callable[[], list[TimelineEvent]]
    holding: Mapping[str, str] = field(default_factory=dict)


HUMAN_SCRIPTS: dict[str, HumanSetup] = {
    "get_plate_from_human": HumanSetup(lambda: [IntentionEvent(0.0, "handing_plate", hold_s=6.0)], {"plate": "right"}),
    "handover_plate": HumanSetup(lambda: [TakeEvent(0.0, "plate", within_s=15.0)]),
    "pick_tissue": HumanSetup(lambda: [TakeEvent(0.0, "tissue", within_s=15.0)]),
    "settle_cap": HumanSetup(lambda: [IntentionEvent(0.0, "handing_cap", hold_s=6.0)], {"cap": "left"}),
    "handover_cap": HumanSetup(lambda: [TakeEvent(0.0, "cap", within_s=15.0)]),
    "pick_book": HumanSetup(lambda: [TakeEvent(0.0, "book", within_s=15.0)]),
}
"""Skill -> the human's part in it: :func:`run_episode` builds its ``LeaderHuman`` from this
when the skill starts (the skill cannot succeed without the human: it offers the plate, or
takes what the robot hands over, the ``take`` events of a script)."""


@dataclass(frozen=True)
class EpisodeResult:
    """One episode of one skill.

    Args:
        skill: the skill.
        success: its success check held when it ended.
        time_s: how long the skill ran (s).
        progress: the last progress value.
        timed_out: it ran to its timeout.
        prepared: the start state was reached (False: the prerequisite failed; not run).
        reactions: the expert's reaction log.
    """

    skill: str
    success: bool
    time_s: float
    progress: float
    timed_out: bool
    prepared: bool = True
    reactions: tuple[tuple[float, str, str], ...] = ()
    t0: float = 0.0
    """The sim time at which the skill started (the timeline's zero)."""


def _scenario(scenario: Scenario | str) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    from rhino_bt.dsl import load_scenario
    from rhino_bt.sim.evaluate import scenario_path

    return load_scenario(scenario_path(scenario))


def _observation(world: World) -> Observation:
    return Observation(t=float(world.data.time), robot=RobotState(q=world.robot_q(), dq=world.robot_dq()), human=None)


def drive(
    world: World,
    policy: Policy,
    skill: Skill,
    *,
    rate_hz: float = 30.0,
    max_s: float | None = None,
    human: Any = None,
    occupancy: dict[str, str] | None = None,
    stop_on_success: bool = True,
    on_step: Any = None,
) -> tuple[float, float, bool]:
    """Run ``policy`` for ``skill`` at ``rate_hz`` until it succeeds or times out.

    Each tick: the policy's step, the physics (``world.step``), then ``human.step`` at the new
    sim time (so the human is posed before the policy's next step), then ``on_step()``.

    Returns:
        (elapsed s, last progress, whether it ran to the time limit).
    """
    dt = 1.0 / rate_hz
    substeps = max(1, round(dt / TIMESTEP))
    limit = max_s if max_s is not None else (skill.timeout_s or 15.0)
    policy.reset(skill, _observation(world), world.robot_q())
    elapsed, progress = 0.0, 0.0
    occ = occupancy or {}
    while elapsed < limit - 1e-9:
        out = policy.step(PolicyInput(_observation(world), elapsed, occ))
        progress = out.progress if out.progress is not None else 0.0
        if stop_on_success and elapsed >= skill.success.warmup_s and progress > skill.success.threshold:
            return elapsed, progress, False
        world.set_ctrl(out.q)
        world.step(substeps)
        elapsed += dt
        if human is not None:
            human.step(float(world.data.time))
        if on_step is not None:
            on_step()
    return elapsed, progress, True


def prepare_start(
    world: World, skill_name: str, kinematics: H1Kinematics, human: Any = None, scenario: Scenario | str | None = None
) -> bool:
    """Bring ``world`` into a state ``skill_name`` can start from, through the physics.

    Args:
        world: a freshly built (or reset) world.
        skill_name: the skill about to run.
        kinematics: the robot's pinocchio model.
        human: the ``LeaderHuman``, or None.
        scenario: the scenario (default: the world's name).

    Returns:
        Whether every prerequisite skill succeeded.
    """
    from rhino_bt.robots.h1 import H1
    from rhino_bt.sim.experts import ExpertPolicies

    sc = _scenario(scenario or world.name)
    ok = True
    for name in PREREQUISITES.get(skill_name, ()):
        skill = sc.skills[name]
        acting = human
        if human is not None and name in HUMAN_SCRIPTS:  # the prerequisite needs the human's part too
            acting = skill_human(world, sc.id, name, human.person, human.base_pos) or human
        factory = ExpertPolicies(world, kinematics, H1, human=acting)
        drive(world, factory.policy_for(skill), skill, rate_hz=sc.rate_hz, human=acting)
        ok = ok and bool(SUCCESS_CHECKS[name](world, SkillStart.capture(world)))
    if human is not None and world.grasp is not None:
        world.grasp.human = human
    return ok


def skill_human(
    world: World,
    scenario_id: str,
    skill_name: str,
    person: Any,
    base_pos: tuple[float, ...],
    timeline: Sequence[TimelineEvent] = (),
) -> Any:
    """The leader human that plays a skill's part (:data:`HUMAN_SCRIPTS`) from now on.

    Args:
        world: the world (its current time is the skill's start).
        scenario_id: the scenario.
        skill_name: the skill about to run.
        person: the simulated person.
        base_pos: the robot's pelvis position (the human's observations are relative to it).
        timeline: further events, in seconds from the skill's start (disturbances).

    Returns:
        A fresh ``LeaderHuman`` posed for now and wired to the grasp constraint, or None when the
        skill has no human part and no events.
    """
    from rhino_bt.sim.human import LeaderHuman

    t0 = float(world.data.time)
    setup = HUMAN_SCRIPTS.get(skill_name)
    script = [*(setup.timeline() if setup is not None else ()), *timeline]
    if not script and setup is None:
        return None
    human = LeaderHuman(
        world.model,
        world.data,
        person,
        world.perturbation.timeline((replace(e, t=e.t + t0) for e in script), person.seed),
        scenario_id,
        base_pos=base_pos,
        holding=dict(setup.holding) if setup is not None else {},
        on_hold=world.hold,
        offered=world.offering,
        holder_of=world.holder_of,
    )
    human.step(t0)
    if world.grasp is not None:
        world.grasp.human = human
    return human


def run_episode(
    scenario: Scenario | str,
    skill_name: str,
    *,
    layout_seed: int,
    person_seed: int,
    ood: bool,
    max_s: float | None = None,
    profile: RobotProfile | None = None,
    timeline: Sequence[TimelineEvent] = (),
    on_step: Any = None,
    perturb: int = 0,
) -> EpisodeResult:
    """One episode of ``skill_name`` driven by its expert (module docstring).

    Args:
        scenario: the scenario, its name (``dining``) or its file.
        skill_name: the skill.
        layout_seed: the world's layout seed.
        person_seed: the person (``rhino_bt.sim.human.Person.sample``).
        ood: the out-of-distribution world.
        max_s: a time limit shorter than the skill's timeout.
        profile: the robot profile (default: H1).
        timeline: script events the human plays during the skill (e.g. ``DisturbEvent``), their
            times counted from the skill's start.
        on_step: called ``(world, human, policy)`` after every tick of the skill (for tests
            and logs), or None.
        perturb: the perturbation seed (:mod:`rhino_bt.sim.perturb`; 0: none).

    Returns:
        The episode's result.
    """
    from rhino_bt.robots.h1 import H1
    from rhino_bt.sim.experts import ExpertPolicies
    from rhino_bt.sim.human import LeaderHuman, Person
    from rhino_bt.sim.perturb import Perturbation

    sc = _scenario(scenario)
    prof = profile or H1
    perturbation = Perturbation(perturb)
    person = perturbation.person(Person.sample(person_seed))
    world = build_world(sc.world, seed=layout_seed, ood=ood, person=person, perturbation=perturbation)
    kinematics = H1Kinematics()
    pelvis = world.data.xpos[world.model.body("pelvis").id].copy()
    human = LeaderHuman(world.model, world.data, person, [], sc.id, base_pos=tuple(pelvis))
    human.step(float(world.data.time))
    world.grasp.human = human
    prepared = prepare_start(world, skill_name, kinematics, human, sc)
    skill = sc.skills[skill_name]
    if not prepared:
        return EpisodeResult(skill_name, False, 0.0, 0.0, False, prepared=False)
    t0 = float(world.data.time)
    human = skill_human(world, sc.id, skill_name, person, tuple(pelvis), timeline) or human
    policy = ExpertPolicies(world, kinematics, prof, human=human).policy_for(skill)
    start = SkillStart.capture(world)
    watch = None if on_step is None else (lambda: on_step(world, human, policy))
    elapsed, progress, timed_out = drive(
        world, policy, skill, rate_hz=sc.rate_hz, max_s=max_s, human=human, on_step=watch
    )
    ok = bool(SUCCESS_CHECKS[skill_name](world, start)) and not timed_out
    reactions = tuple(getattr(policy, "reaction_log", ()))
    return EpisodeResult(skill_name, ok, float(np.round(elapsed, 4)), progress, timed_out, True, reactions, t0)
