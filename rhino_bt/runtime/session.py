"""Putting a dry run together: script, the dry backend, the timed stand-ins, clock, log.

``rhino-bt tick --dry`` and the tests go through :func:`run_dry` (no physics); a simulated run
is built on the simulation rig (:func:`rhino_bt.eval.rig.run_sim`), the real robot's in
:mod:`rhino_bt.runtime.robot_session`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from rhino_bt.backends.dry import DryBackend
from rhino_bt.compile import compile_tree
from rhino_bt.intent.source import ScriptIntentionSource
from rhino_bt.occupancy import initial_state
from rhino_bt.policies.base import PolicyFactory
from rhino_bt.policies.standin import DryPolicies, ForcedOutcomes
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.runtime.clock import SimClock, WallClock
from rhino_bt.runtime.log import TickLog
from rhino_bt.runtime.loop import Tickable, TickLoop
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import OutcomeEvent, Scenario, Script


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
