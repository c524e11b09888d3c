"""The tick loop: read, debounce, tick, write, log, on deadlines at ``rate_hz`` (DESIGN §2).

One tick:

1. ``backend.read(t)``: the robot's joints and the human observation.
2. The intention source gives class probabilities; the debouncer gives the candidate.
3. ``tree.tick()``: safety first, then the task tree (acceptance, the owner's branch, its skill).
4. ``backend.write(command)``: the tree's command, or a hold of the measured pose when no node
   wrote one.
5. A tick-log line.

The loop never sleeps a fixed period: it waits for tick ``k``'s deadline ``k / rate_hz``. A tick
whose work ends after the next deadline is an *overrun*; the loop counts it and re-anchors its
deadlines rather than firing a burst of late ticks.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from rhino_bt.backends.base import Backend, Command, Observation
from rhino_bt.intent.debouncer import Debouncer, IntentReading
from rhino_bt.intent.source import IntentionSource
from rhino_bt.nodes.blackboard import TickClock
from rhino_bt.nodes.planner import PlannerState
from rhino_bt.nodes.safety import SafetyReport
from rhino_bt.runtime.clock import Clock
from rhino_bt.runtime.log import TickLog
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import Scenario


class Tickable(Protocol):
    """What the tick loop drives: a compiled tree (or the benchmark's plain state machine)."""

    scenario: Scenario
    planner: PlannerState

    @property
    def paused(self) -> bool:
        """Whether the task was paused by safety on the last tick."""
        ...

    @property
    def safety(self) -> SafetyReport:
        """The latest safety report."""
        ...

    def tick(self, clock: TickClock, observation: Observation, reading: IntentReading) -> Command | None:
        """One tick; the command, or None when nothing wrote one."""
        ...


@dataclass
class TickLoop:
    """Drives a compiled tree against a backend.

    Args:
        tree: the compiled tree.
        backend: the robot (dry, simulated or real).
        source: the intention source.
        clock: the wall clock or the simulated clock.
        log: where tick records go, or None.
        on_tick: called after each tick with the record (progress bars, videos).
    """

    tree: Tickable
    backend: Backend
    source: IntentionSource
    clock: Clock
    log: TickLog | None = None
    on_tick: Callable[[dict[str, object]], None] | None = None

    def run(self, seconds: float) -> RunSummary:
        """Tick for ``seconds`` (inclusive of tick 0) and summarise.

        Args:
            seconds: how long to run, on the clock's time.

        Returns:
            The run's summary.
        """
        scenario = self.tree.scenario
        period = 1.0 / scenario.rate_hz
        debouncer = Debouncer(self.source.classes, scenario.planner.window)
        ticks = round(seconds * scenario.rate_hz) + 1
        tick_ms: list[float] = []
        overruns = paused = 0
        anchor, anchor_tick = 0.0, 0
        last: Command | None = None
        previous_t = 0.0
        for k in range(ticks):
            deadline = anchor + (k - anchor_tick) * period
            self.clock.wait_until(deadline)
            t = deadline
            work_start = time.perf_counter()
            observation = self.backend.read(t)
            reading = debouncer.update(self.source.probabilities(t))
            command = self.tree.tick(TickClock(k, t, t - previous_t if k else 0.0), observation, reading)
            if command is None:
                command = last or Command(observation.robot.q.copy(), hold=True, source="hold")
            self.backend.write(command)
            last = command
            work_ms = (time.perf_counter() - work_start) * 1000.0
            tick_ms.append(work_ms)
            previous_t = t
            if self.tree.paused:
                paused += 1
            if self.clock.now() > deadline + period:
                overruns += 1
                anchor, anchor_tick = self.clock.now(), k + 1
            if self.log is not None or self.on_tick is not None:
                record = self.record(k, t, work_ms, reading.candidate, reading.count, command)
                if self.log is not None:
                    self.log.write(record)
                if self.on_tick is not None:
                    self.on_tick(record)
        planner = self.tree.planner
        return RunSummary(
            scenario=scenario.id,
            ticks=ticks,
            duration_s=(ticks - 1) * period,
            runs=list(planner.runs),
            refusals=list(planner.refusals),
            final=planner.occupancy.as_dict(),
            tick_ms=tick_ms,
            overruns=overruns,
            paused_ticks=paused,
        )

    def record(
        self, k: int, t: float, work_ms: float, candidate: str, count: int, command: Command
    ) -> dict[str, object]:
        """The tick-log record of tick ``k`` (fields: see :mod:`rhino_bt.runtime.log`)."""
        planner = self.tree.planner
        scenario = self.tree.scenario
        state = planner.occupancy.as_dict()
        safety = self.tree.safety
        active = planner.active
        return {
            "tick": k,
            "t": round(t, 6),
            "dt_ms": round(work_ms, 4),
            "candidate": candidate,
            "count": count,
            "accepted": planner.accepted if planner.tick == k else None,
            "refused": next((r.intention for r in reversed(planner.refusals) if r.tick == k), None),
            "request": planner.request.intention if planner.request else None,
            "skill": active.skill if active else None,
            "skill_status": "RUNNING" if active else None,
            "role": active.role.value if active else None,
            "plan": list(planner.plan),
            "occupancy": {h: state[h] for h in scenario.hands},
            "state": {v: state[v] for v in scenario.state},
            "unsafe": safety.unsafe,
            "min_dist_m": None if safety.min_dist_m is None else round(safety.min_dist_m, 4),
            "nearest_pair": list(safety.pair) if safety.pair else None,
            "paused": self.tree.paused,
            "command": command.source,
            "hold": command.hold,
        }
