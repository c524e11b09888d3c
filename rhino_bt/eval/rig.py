"""The simulation rig: one way to put a simulated run together, for every command and harness.

A :class:`SimRig` is the MuJoCo world of a scenario with its leader human, the human's
perception through the head camera (and a tracker's errors: :mod:`rhino_bt.sim.tracking`),
the simulation backend with the camera views asked for, and the robot's kinematics:

- :func:`build_rig` builds it for a layout seed, a person seed, in or out of distribution and
  under a perturbation seed; the robot starts at the idle pose of the scenario's initial state.
- :meth:`SimRig.play` gives the human a timeline to play from now on (a script, or a skill's
  human part after its prerequisites); the human is rebuilt in one place
  (:meth:`~rhino_bt.sim.human.LeaderHuman.in_world`), so the grasp rules, the world's hold
  bookkeeping and the perception always see the same human.
- :meth:`SimRig.policies` is the policy factory of a run: the scripted experts (progress from
  the world's success check where an expert reports none) or the reach stand-ins.
- :meth:`SimRig.loop` is the one :class:`~rhino_bt.runtime.loop.TickLoop` over a tree and
  this rig's backend; observers and ``until`` make episodes, metrics and recorders of it.

:func:`run_sim` is ``rhino-bt tick --sim``: a whole script on a rig, with a log, a video or the
viewer. The episodes of one skill (:mod:`rhino_bt.eval.episode`) and the safety evaluation
(:mod:`rhino_bt.eval.safety`) are built on the same rig and loop.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import mujoco.viewer
import numpy as np

from rhino_bt.backends.mujoco_sim import MujocoSimBackend, objects_in
from rhino_bt.compile import CompiledTree, compile_tree
from rhino_bt.errors import RhinoError
from rhino_bt.eval.checked import SuccessCheckedPolicy
from rhino_bt.eval.support import require_sim
from rhino_bt.intent.source import IntentionSource, intention_source
from rhino_bt.occupancy import initial_state
from rhino_bt.policies.base import Policy, PolicyFactory, ReturnPolicy
from rhino_bt.policies.experts import ExpertPolicies
from rhino_bt.policies.experts.motions import ClearedMotion, motion_clearance
from rhino_bt.policies.learned import LearnedPolicies, learned_selection
from rhino_bt.policies.sim_standin import SimStandInPolicies
from rhino_bt.policies.standin import ForcedOutcomes
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.runtime.clock import Clock, SimClock, WallClock
from rhino_bt.runtime.command_filter import CommandFilter
from rhino_bt.runtime.log import TickLog
from rhino_bt.runtime.loop import Tickable, TickLoop, TickObserver
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import OutcomeEvent, Scenario, Script, Skill, TimelineEvent
from rhino_bt.signals import CameraSpec
from rhino_bt.sim.human import HeadCameraHuman, LeaderHuman, Person
from rhino_bt.sim.perception import SCENARIO_OBJECTS
from rhino_bt.sim.perturb import Perturbation
from rhino_bt.sim.tracking import DEFAULT_TRACKING, TrackedHuman, TrackingNoise
from rhino_bt.sim.video import Overlay, VideoRecorder
from rhino_bt.sim.world import World, build_world

POLICY_KINDS: tuple[str, ...] = ("experts", "standin", "learned")
"""The policy factories a simulated run can use (``--policies``)."""
MOTION_POLICIES: tuple[str, ...] = ("experts", "learned")
"""Where a simulated run's motion skills come from (``--motions``)."""


@dataclass
class SimRig:
    """A scenario's simulated world, human, perception and backend (module docstring).

    Args:
        scenario: the scenario.
        world: the MuJoCo world.
        person: the simulated person across the table (perturbed).
        human: the human now playing (:meth:`play` replaces it).
        sensor: the head camera's exact perception of the human (the oracle's view).
        perceived: the tracker between the sensor and the robot (noise, dropouts, latency:
            :mod:`rhino_bt.sim.tracking`), as the backend reads it; the sensor itself when the
            rig was built without tracking errors.
        backend: the simulation backend.
        kinematics: the robot's pinocchio model (the safety supervisor's FK, the experts' IK).
        profile: the robot profile.
    """

    scenario: Scenario
    world: World
    person: Person
    human: LeaderHuman
    sensor: HeadCameraHuman
    perceived: TrackedHuman | HeadCameraHuman
    backend: MujocoSimBackend
    kinematics: H1Kinematics
    profile: RobotProfile
    command_filter: CommandFilter
    """The filter between every tree and the backend, kept across the loops of one rig: its
    speed ramp starts once, when the rig's first command does, as in one whole run."""
    outcomes: ForcedOutcomes = field(default_factory=lambda: ForcedOutcomes(()))
    """The script's forced outcomes (the stand-ins' only)."""

    def play(
        self, timeline: Iterable[TimelineEvent] = (), holding: Mapping[str, str] | None = None,
        *, now: float | None = None,
    ) -> LeaderHuman:
        """From ``now`` on the human plays ``timeline`` (times from then), holding ``holding``.

        Args:
            timeline: the events.
            holding: what the human holds from the start, object -> hand.
            now: the clock the human keeps: the backend's tick time when None (a run); a
                recording that poses the human without the physics keeps its own.

        Returns:
            The new human (also :attr:`human`, and what the perception and grasp rules see).
        """
        self.human = LeaderHuman.in_world(
            self.world, self.scenario.id, timeline, now=self.backend.t if now is None else now, holding=holding
        )
        self.sensor.human = self.human
        return self.human

    def policies(self, kind: str = "experts", learned: Sequence[str] | None = None,
                 motions: str = "experts") -> PolicyFactory:
        """The run's policy factory: ``experts``, ``standin`` or ``learned`` (:data:`POLICY_KINDS`).

        ``learned`` builds each manipulation skill's policy from the scenario's ``policy:`` entry
        (ACT from its checkpoint) and switches the backend's camera views to those the learned
        policies read. ``learned`` limits that to some skills (an evaluation of one skill needs
        only its checkpoint). ``motions`` says the same of the motion skills: ``experts`` (the
        scripted ones) or ``learned`` (the scenario's motion diffusion model, in lockstep with the
        simulated clock).

        Raises:
            ValueError: for another kind.
            rhino_bt.errors.ScenarioError: for a learned policy's checkpoint that cannot be used.
        """
        if kind == "learned" or motions == "learned":
            only = learned_selection(self.scenario, skills=kind == "learned", motions=motions == "learned",
                                     named=learned)
            fallback = self.policies("experts" if kind == "learned" else kind)
            factory = LearnedPolicies(self.scenario, self.profile, fallback, only=only, lockstep=True,
                                      motion_lead_in=self._cleared)
            views = factory.views()
            if views:
                self.backend.set_cameras(views)
            return factory
        if kind == "experts":
            experts = ExpertPolicies(self.world, self.kinematics, self.profile, self.human, self.outcomes)
            return SuccessChecked(experts, self.world)
        if kind == "standin":
            return SimStandInPolicies(self.world, self.kinematics, self.profile, self.outcomes)
        raise ValueError(f"unknown policies {kind!r}; known: {', '.join(POLICY_KINDS)}")

    def _cleared(self, skill: Skill, motion: Policy) -> Policy:
        """A generated motion that starts as the experts' do: the hands off the table first."""
        return ClearedMotion(motion, motion_clearance(skill.name, self.world, self.kinematics, self.profile,
                                                      self.human))

    def loop(
        self,
        tree: Tickable,
        source: IntentionSource,
        *,
        clock: Clock | None = None,
        log: TickLog | None = None,
        on_tick: Callable[[dict[str, object]], None] | None = None,
        observers: Sequence[TickObserver] = (),
    ) -> TickLoop:
        """The tick loop of ``tree`` against this rig's backend (simulated clock by default)."""
        return TickLoop(
            tree, self.backend, source, clock or SimClock(), log, on_tick, self.command_filter, observers=observers
        )

    @property
    def pelvis(self) -> np.ndarray:
        """The robot's pelvis in the world (the base of every observation)."""
        return np.asarray(self.human.base_pos, dtype=float)


def build_rig(
    scenario: Scenario,
    *,
    layout: int = 0,
    person: int = 0,
    ood: bool = False,
    perturb: int = 0,
    timeline: Iterable[TimelineEvent] = (),
    holding: Mapping[str, str] | None = None,
    outcomes: ForcedOutcomes | None = None,
    cameras: Sequence[CameraSpec] = (),
    tracking: TrackingNoise | None = DEFAULT_TRACKING,
) -> SimRig:
    """Build a scenario's rig (module docstring).

    Args:
        scenario: the scenario (its ``world`` names the simulated world).
        layout: the seed of the table's layout.
        person: the seed of the simulated person.
        ood: the out-of-distribution variant of the world.
        perturb: the perturbation seed (:mod:`rhino_bt.sim.perturb`; 0: none).
        timeline: what the human plays from the start.
        holding: what the human holds at the start, object -> hand; None gives what the
            scenario's initial state says the human has (office: ``cap: human``) to its left hand.
        outcomes: the script's forced outcomes (the stand-ins').
        cameras: the camera views every observation carries (none by default: rendering costs
            about 6 to 9 ms a view on two cores).
        tracking: the perception's errors (docs/perception.md), seeded by the layout, person
            and perturbation seeds; None: the robot perceives the simulated human exactly.

    Returns:
        The rig, its robot at the idle pose of the initial state.

    Raises:
        rhino_bt.sim.camera.CameraError: for a view of a camera the world lacks, or no OpenGL.
    """
    profile = PROFILES[scenario.robot]
    perturbation = Perturbation(perturb)
    who = perturbation.person(Person.sample(person))
    world = build_world(scenario.world, seed=layout, ood=ood, person=who, perturbation=perturbation)
    start = initial_state(scenario).as_dict()
    world.start_robot(profile.idle_pose(start))
    if holding is None:
        holding = {name: "left" for name, value in start.items() if value == "human" and name in world.objects}
    human = LeaderHuman.in_world(world, scenario.id, timeline, holding=holding)
    sensor = HeadCameraHuman(human, objects_in(world, SCENARIO_OBJECTS.get(scenario.world, ())))
    perceived: TrackedHuman | HeadCameraHuman = sensor
    if tracking is not None:
        perceived = TrackedHuman(sensor, tracking, seed=tracking_seed(layout, person, perturb))
    backend = MujocoSimBackend(world, profile, perceived, scenario.period_s, cameras)
    return SimRig(
        scenario, world, who, human, sensor, perceived, backend, H1Kinematics(), profile,
        CommandFilter(profile, scenario.period_s), outcomes or ForcedOutcomes(()),
    )


def tracking_seed(layout: int, person: int, perturb: int) -> int:
    """The perception errors' seed of a rig: its own for every layout, person and perturbation."""
    return int(np.random.SeedSequence([layout, person, perturb, 0x7AC]).generate_state(1)[0])


class SuccessChecked:
    """A policy factory whose manipulation policies without progress end by the success check."""

    def __init__(self, inner: PolicyFactory, world: World) -> None:
        self.inner = inner
        self.world = world

    def policy_for(self, skill: Skill) -> Policy:
        """The inner factory's policy, checked by the world when it is a manipulation's."""
        policy = self.inner.policy_for(skill)
        return SuccessCheckedPolicy(policy, self.world) if skill.is_manipulation else policy

    def return_policy(self, skill: Skill) -> ReturnPolicy:
        """The inner factory's return policy."""
        return self.inner.return_policy(skill)


# ------------------------------------------------------------------------- tick --sim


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
        perturb: the perturbation seed (0: none).
        exact_perception: perceive the simulated person exactly, without the tracker's errors
            (:mod:`rhino_bt.sim.tracking`).
        intention: where intentions come from: ``oracle`` (the script), ``learned`` (the
            scenario's intention model), None for learned when the scenario names a model
            (:func:`rhino_bt.intent.source.intention_source`).
        motions: the motion skills' policies: ``experts`` (scripted) or ``learned`` (the
            scenario's motion diffusion model).
    """

    layout: int = 0
    person: int | None = None
    ood: bool = False
    video: str | Path | None = None
    realtime: bool = False
    viewer: bool = False
    policies: str = "experts"
    perturb: int = 0
    exact_perception: bool = False
    intention: str | None = None
    motions: str = "experts"


def overlay_of(record: dict[str, object]) -> Overlay:
    """The video's caption of one tick-log record."""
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
    Skills run the scripted experts (:class:`rhino_bt.policies.experts.ExpertPolicies`), or with
    ``options.policies == "standin"`` the reach stand-ins
    (:class:`rhino_bt.policies.sim_standin.SimStandInPolicies`).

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
            (:func:`rhino_bt.eval.support.missing_for`).
    """
    opts = options or SimOptions()
    require_sim(
        script.scenario, "tick --sim", source=script.source, timeline=script.timeline,
        experts=opts.policies in ("experts", "learned"),
        instead="--dry in place of --sim runs it with timed stand-ins, no physics",
    )
    scenario = script.scenario
    rig = build_rig(
        scenario,
        layout=opts.layout,
        person=script.people.seed if opts.person is None else opts.person,
        ood=opts.ood,
        perturb=opts.perturb,
        timeline=script.timeline,
        outcomes=ForcedOutcomes(e for e in script.timeline if isinstance(e, OutcomeEvent)),
        tracking=None if opts.exact_perception else DEFAULT_TRACKING,
    )
    source = intention_source(opts.intention, script)
    policies = rig.policies(opts.policies, motions=opts.motions)
    tree: CompiledTree = compile_tree(scenario, policies, key_points=rig.kinematics.key_points)
    log = TickLog(log_path) if log_path is not None else None
    viewer = open_viewer(rig.world.model, rig.world.data) if opts.viewer else None
    video: VideoRecorder | None = None
    if opts.video is not None:  # safety markers: spheres that overlap when a pair is inside threshold_m
        radius = scenario.safety.threshold_m / 2
        video = VideoRecorder(opts.video, rig.world.model, fps=scenario.rate_hz, marker_radius=radius)

    def on_tick(record: dict[str, object]) -> None:
        if video is not None:
            video.add(rig.world.data, overlay_of(record))
        if viewer is not None:
            viewer.sync()

    watching = video is not None or viewer is not None
    try:
        clock = WallClock() if opts.realtime else SimClock()
        loop = rig.loop(tree, source, clock=clock, log=log, on_tick=on_tick if watching else None)
        return loop.run(seconds if seconds is not None else script.duration_s)
    finally:
        if viewer is not None:
            viewer.close()
        if video is not None:
            video.close()
        if log is not None:
            log.close()
        rig.backend.close()


class ViewerError(RhinoError):
    """The interactive viewer cannot open (no display)."""


def open_viewer(model: mujoco.MjModel, data: mujoco.MjData) -> Any:
    """MuJoCo's passive viewer on the run's model and data.

    Raises:
        ViewerError: when there is no display to show it on.
    """
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise ViewerError("--viewer needs a display (none is set); use --video FILE.mp4 to watch a run headless")
    return mujoco.viewer.launch_passive(model, data)
