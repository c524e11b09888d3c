"""Running a scenario on the real H1 (or the simulator bridge) over DDS: ``tick --robot h1``.

:func:`run_h1` is :func:`rhino_bt.runtime.session.run_dry`'s sibling for the robot:

- the backend is :class:`rhino_bt.backends.h1_dds.backend.H1DdsBackend`, connected before the first
  tick (it refuses to start without a fresh ``LowState_``);
- the clock is the wall clock (30 Hz deadlines);
- intentions come from :func:`rhino_bt.intent.source.intention_source` (``--intention``): the
  script (the oracle, as ``--sim`` does: the person in front of the robot performs the script's
  timeline), or the scenario's learned model reading the perceived human's features; without
  ``--intention``, the learned model when the scenario names one;
- the policies are the timed stand-ins of ``--dry`` (:class:`rhino_bt.policies.standin.DryPolicies`:
  the arm moves out and back along a fixed bump, progress by the clock), named as stand-ins
  until learned policies exist; they need no world model, so they run against the real robot
  as against the bridge;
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

from rhino_bt.compile import compile_tree
from rhino_bt.intent.source import intention_source
from rhino_bt.policies.standin import DryPolicies, ForcedOutcomes
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.runtime.clock import WallClock
from rhino_bt.runtime.log import TickLog
from rhino_bt.runtime.loop import TickLoop
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import OutcomeEvent, Script


def run_h1(
    script: Script,
    *,
    domain: int,
    iface: str,
    seconds: float | None = None,
    log_path: str | Path | None = None,
    intention: str | None = None,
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

    Returns:
        The run's summary.

    Raises:
        ValueError: for an unknown ``intention``.
        rhino_bt.errors.ScenarioError: for ``learned`` without a usable model (before anything
            connects).
        RobotNotFound: no fresh ``LowState_`` at start (nothing was sent).
        RobotLost: the robot's state stopped coming during the run (held, then released).
    """
    from rhino_bt.backends.h1_dds.backend import DdsSettings, H1DdsBackend  # needs cyclonedds (the h1 extra)

    scenario = script.scenario
    profile = PROFILES[scenario.robot]
    outcomes = ForcedOutcomes(e for e in script.timeline if isinstance(e, OutcomeEvent))
    tree = compile_tree(scenario, DryPolicies(profile, outcomes))
    # Made before the backend connects: a missing or mismatched model stops the run before
    # anything is sent.
    source = intention_source(intention, script)
    backend = H1DdsBackend(profile, DdsSettings(domain=domain, iface=iface))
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
