"""Putting a run together: scenario or script, backend, policies, clock, log.

``rhino-bt tick`` and the tests go through :func:`run_dry` (timed stand-ins, no physics) or
:func:`run_sim` (the MuJoCo world with the leader human); the real robot adds its own
``run_*`` beside them. The simulation's modules (MuJoCo, pinocchio, OpenCV) are imported only
by :func:`run_sim`.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rhino_bt.backends.dry import DryBackend
from rhino_bt.compile import compile_tree
from rhino_bt.errors import RhinoError
from rhino_bt.intent.source import ScriptIntentionSource
from rhino_bt.occupancy import initial_state
from rhino_bt.policies.base import Policy, PolicyFactory, ReturnPolicy
from rhino_bt.policies.standin import DryPolicies, ForcedOutcomes
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.runtime.clock import SimClock, WallClock
from rhino_bt.runtime.log import TickLog
from rhino_bt.runtime.loop import Tickable, TickLoop
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import OutcomeEvent, Scenario, Script, Skill

if TYPE_CHECKING:
    from rhino_bt.sim.video import Overlay


def script_for(scenario: Scenario, seconds: float) -> Script:
    """An empty script (the human idles) for running a bare scenario."""
    return Script(scenario=scenario, duration_s=seconds, source=scenario.source)


def _compile(scenario: Scenario, policies: PolicyFactory) -> Tickable:
    return compile_tree(scenario, policies)


def run_dry(
    script: Script,
    *,
    seconds: float | None = None,
    log_path: str | Path | None = None,
    build: Callable[[Scenario, PolicyFactory], Tickable] = _compile,
    wrap: Callable[[Tickable], Tickable] | None = None,
    realtime: bool = False,
) -> RunSummary:
    """Run a script with the timed stand-in policies on the simulated clock.

    Deterministic: the same script gives the same log, tick for tick (apart from the
    wall-clock field ``dt_ms``).

    Args:
        script: the script to play.
        seconds: how long to run; the script's ``duration_s`` when None.
        log_path: where to write the JSON-lines tick log, or None.
        build: makes what the loop drives from the scenario and the policies: the compiled
            tree by default (the bench passes its plain state machine).
        wrap: wraps what ``build`` made before the loop drives it (the bench's timer).
        realtime: follow the wall clock (a demo to watch) instead of the simulated clock.

    Returns:
        The run's summary.
    """
    scenario = script.scenario
    profile = PROFILES[scenario.robot]
    outcomes = ForcedOutcomes(e for e in script.timeline if isinstance(e, OutcomeEvent))
    tree = build(scenario, DryPolicies(profile, outcomes))
    if wrap is not None:
        tree = wrap(tree)
    q0 = profile.idle_pose(initial_state(scenario).as_dict())
    backend = DryBackend(profile, script, q0, scenario.period_s)
    source = ScriptIntentionSource(script, list(scenario.intentions))
    log = TickLog(log_path) if log_path is not None else None
    try:
        clock = WallClock() if realtime else SimClock()
        loop = TickLoop(tree, backend, source, clock, log)
        return loop.run(seconds if seconds is not None else script.duration_s)
    finally:
        if log is not None:
            log.close()
        backend.close()


@dataclass(frozen=True)
class SimOptions:
    """How a ``--sim`` run is set up.

    Args:
        layout: the seed of the world's random layout.
        person: the seed of the simulated person; the script's ``people.seed`` when None.
        ood: the out-of-distribution variant of the world.
        video: write a video of the run here (MP4), or None.
        realtime: follow the wall clock instead of running as fast as possible.
        viewer: show the run in MuJoCo's interactive viewer (needs a display).
        policies: ``experts`` (the scripted experts, grasping through the grasp constraint,
            progress from the world: the default) or ``standin`` (every manipulation reaches
            toward its object and back, progress by the clock, nothing grasped).
    """

    layout: int = 0
    person: int | None = None
    ood: bool = False
    video: str | Path | None = None
    realtime: bool = False
    viewer: bool = False
    policies: str = "experts"
    perturb: int = 0


def _overlay_of(record: dict[str, object]) -> Overlay:
    from rhino_bt.sim.video import Overlay

    occupancy = record["occupancy"]
    hands = "[" + ", ".join(str(v) for v in occupancy.values()) + "]" if isinstance(occupancy, dict) else ""
    state = record["state"]
    if isinstance(state, dict) and state:
        hands += " " + " ".join(f"{k}={v}" for k, v in state.items())
    distance = record["min_dist_m"]
    shown = "no human" if distance is None else f"{distance:.2f} m"
    unsafe = bool(record["unsafe"])
    return Overlay(
        intention=str(record["candidate"]),
        skill=str(record["skill"] or "idle"),
        occupancy=hands,
        safety=("UNSAFE: holding, " if unsafe else "safe, ") + f"nearest hand {shown}",
        unsafe=unsafe,
        t=float(record["t"]),  # type: ignore[arg-type]
    )


def run_sim(
    script: Script,
    *,
    seconds: float | None = None,
    log_path: str | Path | None = None,
    options: SimOptions | None = None,
) -> RunSummary:
    """Run a script in the MuJoCo world with the scripted leader human.

    The intention source is the *oracle*: the script's ground truth through the debouncer.
    Skills run the scripted experts (:class:`rhino_bt.sim.experts.ExpertPolicies`), or with
    ``options.policies == "standin"`` the reach stand-ins
    (:class:`rhino_bt.sim.standin.SimStandInPolicies`).

    Args:
        script: the script to play.
        seconds: how long to run; the script's ``duration_s`` when None.
        log_path: where to write the JSON-lines tick log, or None.
        options: world, person, video and clock settings.

    Returns:
        The run's summary.

    Raises:
        SimUnsupported: before anything is built, when the simulation lacks the scenario's world,
            a gesture for an intention of the script or an expert for a motion skill
            (:func:`rhino_bt.sim.support.missing_for`).
    """
    import rhino_bt.sim  # noqa: F401  (first: it selects headless OpenGL before MuJoCo is imported)
    from rhino_bt.sim.support import require_sim

    require_sim(
        script.scenario, "tick --sim", source=script.source, timeline=script.timeline,
        experts=(options or SimOptions()).policies == "experts",
        instead="--dry in place of --sim runs it with timed stand-ins, no physics",
    )
    from rhino_bt.backends.mujoco_sim import MujocoSimBackend
    from rhino_bt.robots.kinematics import H1Kinematics
    from rhino_bt.sim.human import HeadCameraHuman, LeaderHuman, Person
    from rhino_bt.sim.perception import SCENARIO_OBJECTS
    from rhino_bt.sim.perturb import Perturbation
    from rhino_bt.sim.standin import SimStandInPolicies
    from rhino_bt.sim.video import VideoRecorder
    from rhino_bt.sim.world import build_world

    opts = options or SimOptions()
    scenario = script.scenario
    profile = PROFILES[scenario.robot]
    perturbation = Perturbation(opts.perturb)
    person = perturbation.person(Person.sample(script.people.seed if opts.person is None else opts.person))
    world = build_world(scenario.world, seed=opts.layout, ood=opts.ood, person=person, perturbation=perturbation)
    world.start_robot(profile.idle_pose(initial_state(scenario).as_dict()))
    kinematics = H1Kinematics()
    pelvis = world.data.xpos[world.model.body("pelvis").id].copy()
    wrist = world.model.site("right_kp_wrist").id
    objects = [name for name in SCENARIO_OBJECTS.get(scenario.world, ()) if name in world.objects]
    # what the scenario's initial state gives the human (office: cap: human) starts in its left
    # hand, as the single-skill episodes set it up (rhino_bt.sim.experts.setup.HUMAN_SCRIPTS)
    start = initial_state(scenario).as_dict()
    holding = {name: "left" for name, value in start.items() if value == "human" and name in world.objects}
    human = LeaderHuman(
        world.model,
        world.data,
        person,
        perturbation.timeline(script.timeline, person.seed),
        scenario.id,
        robot_point_fn=lambda: world.data.site_xpos[wrist].copy(),
        base_pos=tuple(pelvis),
        holding=holding,
        on_hold=world.hold,
        offered=world.offering,
        holder_of=world.holder_of,
    )
    sensor = HeadCameraHuman(human, objects, pelvis)
    backend = MujocoSimBackend(world, profile, sensor, scenario.period_s)
    outcomes = ForcedOutcomes(e for e in script.timeline if isinstance(e, OutcomeEvent))
    factory: PolicyFactory
    if opts.policies == "experts":
        from rhino_bt.sim.experts import ExpertPolicies

        factory = _SuccessChecked(ExpertPolicies(world, kinematics, profile, human, outcomes), world)
    else:
        factory = SimStandInPolicies(world, kinematics, profile, outcomes)
    tree = compile_tree(scenario, factory, key_points=kinematics.key_points)
    source = ScriptIntentionSource(script, list(scenario.intentions))
    log = TickLog(log_path) if log_path is not None else None
    viewer = open_viewer(world.model, world.data) if opts.viewer else None
    video: VideoRecorder | None = None
    if opts.video is not None:  # safety markers: spheres that overlap when a pair is inside threshold_m
        radius = scenario.safety.threshold_m / 2
        video = VideoRecorder(opts.video, world.model, fps=scenario.rate_hz, marker_radius=radius)

    def on_tick(record: dict[str, object]) -> None:
        if video is not None:
            video.add(world.data, _overlay_of(record))
        if viewer is not None:
            viewer.sync()

    watching = video is not None or viewer is not None
    try:
        clock = WallClock() if opts.realtime else SimClock()
        loop = TickLoop(tree, backend, source, clock, log, on_tick if watching else None)
        return loop.run(seconds if seconds is not None else script.duration_s)
    finally:
        if viewer is not None:
            viewer.close()
        if video is not None:
            video.close()
        if log is not None:
            log.close()
        backend.close()


class _SuccessChecked:
    """A policy factory whose manipulation policies without progress end by the success check."""

    def __init__(self, inner: PolicyFactory, world: Any) -> None:
        self.inner = inner
        self.world = world

    def policy_for(self, skill: Skill) -> Policy:
        from rhino_bt.sim.checked import SuccessCheckedPolicy

        policy = self.inner.policy_for(skill)
        return SuccessCheckedPolicy(policy, self.world) if skill.is_manipulation else policy

    def return_policy(self, skill: Skill) -> ReturnPolicy:
        return self.inner.return_policy(skill)


class ViewerError(RhinoError):
    """The interactive viewer cannot open (no display)."""


def open_viewer(model: Any, data: Any) -> Any:
    """MuJoCo's passive viewer on the run's model and data.

    Raises:
        ViewerError: when there is no display to show it on.
    """
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise ViewerError("--viewer needs a display (none is set); use --video FILE.mp4 to watch a run headless")
    import mujoco.viewer

    return mujoco.viewer.launch_passive(model, data)


