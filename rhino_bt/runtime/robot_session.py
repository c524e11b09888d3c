"""Running a scenario on the real H1 (or the simulator bridge) over DDS: ``tick --robot h1``.

:func:`run_h1` is :func:`rhino_bt.runtime.session.run_dry`'s sibling for the robot:

- the backend is :class:`rhino_bt.backends.h1_dds.backend.H1DdsBackend`, connected before the first
  tick (it refuses to start without a fresh ``LowState_``);
- the clock is the wall clock (30 Hz deadlines);
- intentions come from :func:`rhino_bt.intent.source.intention_source` (``--intention``): the
  script (the oracle, as ``--sim`` does: the person in front of the robot performs the script's
  timeline), or the scenario's learned model reading the perceived human's features; without
  ``--intention``, the learned model when the scenario names one;
- the policies (``--policies``) are the timed stand-ins of ``--dry`` by default
  (:class:`rhino_bt.policies.standin.DryPolicies`: the arm moves out and back along a fixed
  bump, progress by the clock), or ``learned``: the scenario's own policies
  (:class:`rhino_bt.policies.learned.LearnedPolicies`: each ``type: act`` skill's ACT from its
  checkpoint, the stand-ins for every other skill), which read the measured joints and the head
  camera's views. The views come through a camera adapter
  (:class:`rhino_bt.backends.camera.DdsCamera` on ``rt/rhino/head_camera``: what
  ``sim-bridge --camera`` publishes); a view that does not come fails its skill and the robot
  holds. The scripted experts read the simulated world and have no place here;
- the human observation comes from the backend's perception adapter
  (:mod:`rhino_bt.backends.perception`): the ``rt/rhino/human_hands`` and
  ``rt/rhino/human_features`` topics (see :mod:`rhino_bt.backends.h1_dds.messages`); without
  the hand points the safety guard holds the robot, without the features the learned
  intention source sees no human.

The backend is closed (hold, then damping) however the run ends: normally, by Ctrl-C, by a
lost robot or by an error.

:func:`dry_run_h1` connects, reads, prints the state and sends nothing (``--dry-run``).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import TextIO

from rhino_bt.backends.camera import DdsCamera
from rhino_bt.compile import compile_tree
from rhino_bt.intent.source import intention_source
from rhino_bt.policies.base import PolicyFactory
from rhino_bt.policies.learned import LearnedPolicies, learned_selection
from rhino_bt.policies.standin import DryPolicies, ForcedOutcomes
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.runtime.clock import WallClock
from rhino_bt.runtime.log import TickLog
from rhino_bt.runtime.loop import TickLoop
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import OutcomeEvent, Script
from rhino_bt.signals import CameraSpec

ROBOT_POLICY_KINDS: tuple[str, ...] = ("standin", "learned")
"""The policy factories a run on the robot can use (``--policies``; the first is the default)."""


def run_h1(
    script: Script,
    *,
    domain: int,
    iface: str,
    seconds: float | None = None,
    log_path: str | Path | None = None,
    intention: str | None = None,
    policies: str = "standin",
) -> RunSummary:
    """Run a script on the H1 over DDS, in real time.

    Args:
        script: the script to play.
        domain: the DDS domain (the real H1: 0; ``rhino-bt sim-bridge``: 1).
        iface: the network interface the robot is on.
        seconds: how long to run; the script's ``duration_s`` when None.
        log_path: where to write the JSON-lines tick log, or None.
        intention: where intentions come from: ``oracle``, ``learned``, or None for the
            scenario's default (:func:`rhino_bt.intent.source.intention_source`).
        policies: ``standin`` (the timed stand-ins) or ``learned`` (the scenario's ACT skills,
            the stand-ins for the rest, the head camera's views from ``rt/rhino/head_camera``):
            :data:`ROBOT_POLICY_KINDS`.

    Returns:
        The run's summary.

    Raises:
        ValueError: for an unknown ``intention`` or ``policies``.
        rhino_bt.errors.ScenarioError: for a learned intention or skill policy without a usable
            checkpoint, at its scenario line (before anything connects).
        RobotNotFound: no fresh ``LowState_`` at start (nothing was sent).
        RobotLost: the robot's state stopped coming during the run (held, then released).
    """
    from rhino_bt.backends.h1_dds.backend import DdsSettings, H1DdsBackend  # needs cyclonedds (the h1 extra)

    scenario = script.scenario
    profile = PROFILES[scenario.robot]
    # Made before the backend connects: a missing or mismatched model stops the run before
    # anything is sent.
    factory, views = robot_policies(script, policies)
    tree = compile_tree(scenario, factory)
    source = intention_source(intention, script)
    camera: DdsCamera | None = None
    if views:
        from rhino_bt.backends.h1_dds.dds import DdsNode  # needs cyclonedds (the h1 extra)

        camera = DdsCamera(DdsNode(domain, iface), views)
    print(f"h1 over DDS: {_describe_policies(factory, views)}", file=sys.stderr)
    backend = H1DdsBackend(profile, DdsSettings(domain=domain, iface=iface), camera=camera)
    log = TickLog(log_path) if log_path is not None else None
    try:
        backend.connect()
        loop = TickLoop(tree, backend, source, WallClock(), log)
        return loop.run(seconds if seconds is not None else script.duration_s)
    finally:
        backend.close()
        if log is not None:
            log.close()
        c = backend.counters
        print(
            f"h1 over DDS: {c.lowcmd_sent} LowCmd sent, {c.lowstate_taken} LowState read, "
            f"{c.watchdog_holds} watchdog hold(s), {c.stale_holds} hold(s) on a stale LowState; "
            "ended by a hold, then a release to damping",
            file=sys.stderr,
        )
        if camera is not None:
            print(
                f"h1 over DDS: camera: {camera.frames_taken} view frame(s) taken, {camera.stale_captures} tick(s) "
                f"with a view left out as older than {camera.timeout_s:g} s",
                file=sys.stderr,
            )


def robot_policies(script: Script, kind: str = "standin",
                   motions: str = "standin") -> tuple[PolicyFactory, tuple[CameraSpec, ...]]:
    """The policy factory of a run on the robot, and the camera views it reads.

    Args:
        script: the script (its scenario's skills and their ``policy:`` entries, its forced
            outcomes for the stand-ins).
        kind: the manipulation skills': ``standin`` or ``learned`` (:data:`ROBOT_POLICY_KINDS`).
        motions: the motion skills': ``standin`` or ``learned`` (the motion diffusion model, a
            late generation held through: the robot's clock does not wait).

    Returns:
        The factory, and the views its learned policies look through (none for the stand-ins).

    Raises:
        ValueError: for another kind (``experts`` among them: the experts read the simulated world).
        rhino_bt.errors.ScenarioError: for a learned policy's checkpoint that is missing or does not
            fit, at its scenario line.
    """
    scenario = script.scenario
    profile = PROFILES[scenario.robot]
    standins = DryPolicies(profile, ForcedOutcomes(e for e in script.timeline if isinstance(e, OutcomeEvent)))
    for asked in (kind, motions):
        if asked not in ROBOT_POLICY_KINDS:
            raise ValueError(f"unknown policies {asked!r} on the robot; known: {', '.join(ROBOT_POLICY_KINDS)} (the "
                             "experts read the simulated world: --sim)")
    if kind == "standin" and motions == "standin":
        return standins, ()
    only = learned_selection(scenario, skills=kind == "learned", motions=motions == "learned")
    learned = LearnedPolicies(scenario, profile, standins, only=only)
    return learned, learned.views()


def _describe_policies(factory: PolicyFactory, views: tuple[CameraSpec, ...]) -> str:
    """One line: which skills run learned, and the views they read."""
    if not isinstance(factory, LearnedPolicies):
        return "policies: the timed stand-ins"
    learned = [f"{name} ({kind})" for name, kind in factory.kinds().items() if kind != "fallback"]
    line = f"policies: learned: {', '.join(learned) or 'none'}; the other skills the timed stand-ins"
    if views:
        line += f"; camera views {', '.join(v.name for v in views)} from rt/rhino/head_camera"
    return line


def dry_run_h1(domain: int, iface: str, out: TextIO) -> None:
    """Connect to the H1, read its state, print it; send nothing.

    Args:
        domain: the DDS domain.
        iface: the network interface.
        out: where to print.

    Raises:
        RobotNotFound: no fresh ``LowState_`` came.
    """
    from rhino_bt.backends.h1_dds.backend import DdsSettings, H1DdsBackend  # needs cyclonedds (the h1 extra)

    backend = H1DdsBackend(PROFILES["h1"], DdsSettings(domain=domain, iface=iface), dry_run=True)
    try:
        backend.connect()
        time.sleep(0.2)  # let the hand and human topics arrive too
        print(backend.describe(), file=out)
        print("dry run: nothing was sent", file=out)
    finally:
        backend.close()
