"""The tick loop: read, debounce, tick, filter, write, log, on deadlines at ``rate_hz`` (docs/semantics.md).

One tick:

1. ``backend.read(t)``: the robot's joints and the human observation.
2. The intention source gives class probabilities from the observation and the occupancy;
   the debouncer gives the candidate.
3. ``tree.tick()``: safety first, then the task tree (acceptance, the owner's branch, its skill).
4. The command filter (:mod:`rhino_bt.runtime.command_filter`): joint ranges, speed and
   acceleration limits, the start-up ramp, non-finite targets rejected; holds pass unchanged.
5. ``backend.write(command)``: the filtered command; a hold of the measured pose when no node
   wrote one.
6. A tick-log line.

The loop never sleeps a fixed period: it waits for tick ``k``'s deadline ``k / rate_hz``. A tick
whose work ends after the next deadline is an *overrun*; the loop counts it, logs it and
re-anchors its deadlines rather than firing a burst of late ticks. After ``max_overruns``
overruns in a row the loop holds: the tree is not ticked (nothing advances, as in a safety
pause) and the command is the measured pose at the onset of the hold, until a tick makes its
deadline again.

On a tick where a skill fails (a policy fault: an exception, NaN targets), the command is a hold
of the measured pose, whatever else the tree wrote on that tick; the run goes on (idle, or the
next request), and the filter starts that from the measured pose at its ramp's speed. Each
fault is a line in the summary's ``faults`` and a logging warning.

Observers see every tick as it was decided (:class:`TickFrame`): after the command filter and
before the write, so that a simulated world is still as the tick read it. Metrics, traces and
recorders are observers; ``run(..., until=...)`` ends a run early (an episode of one skill ends
with the skill).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Protocol

import numpy as np

from rhino_bt.backends.base import Backend
from rhino_bt.intent.debouncer import Debouncer, IntentReading
from rhino_bt.intent.source import IntentionSource
from rhino_bt.nodes.blackboard import TickClock
from rhino_bt.nodes.planner import PlannerState, Refusal, Unserved
from rhino_bt.nodes.safety import SafetyReport
from rhino_bt.runtime.clock import Clock
from rhino_bt.runtime.command_filter import CommandFilter, FilterAction
from rhino_bt.runtime.log import TickLog
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import Scenario, SkillResult
from rhino_bt.signals import HUMAN_POINT_NAMES, Command, Observation

log = logging.getLogger(__name__)

MAX_CONSECUTIVE_OVERRUNS = 3
"""Overruns in a row after which the loop holds the robot (the default of ``max_overruns``)."""


def _unserved(refusals: Sequence[Refusal], tick: int, kinds: tuple[Unserved, ...]) -> str | None:
    """The intention of the last refusal of one of ``kinds`` decided on ``tick``, or None."""
    return next((r.intention for r in reversed(refusals) if r.tick == tick and r.kind in kinds), None)


@dataclass(frozen=True)
class TickFrame:
    """One tick as the loop decided it, for observers.

    Args:
        k: the tick number.
        t: the tick's time on the clock (s).
        observation: what the backend read.
        reading: the debouncer's output.
        command: the filtered command about to be written.
        tree: what the loop ticks (its planner, safety report and pause).
    """

    k: int
    t: float
    observation: Observation
    reading: IntentReading
    command: Command
    tree: Tickable


TickObserver = Callable[[TickFrame], None]
"""Called with every tick's frame, before the command is written."""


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
        command_filter: the filter between the tree and the backend; one built from the
            backend's profile when None.
        max_overruns: overruns in a row after which the loop holds.
        observers: called with every tick's :class:`TickFrame` (metrics, traces, recorders).
    """

    tree: Tickable
    backend: Backend
    source: IntentionSource
    clock: Clock
    log: TickLog | None = None
    on_tick: Callable[[dict[str, object]], None] | None = None
    command_filter: CommandFilter | None = None
    max_overruns: int = MAX_CONSECUTIVE_OVERRUNS
    observers: Sequence[TickObserver] = ()
    faults: list[str] = field(default_factory=list, init=False)
    """What went wrong during the run, one line each (also in the summary)."""

    def run(self, seconds: float, *, until: Callable[[TickFrame], bool] | None = None) -> RunSummary:
        """Tick for ``seconds`` (inclusive of tick 0) and summarise.

        Args:
            seconds: how long to run, on the clock's time.
            until: ends the run after the tick whose frame it holds for (its command written).

        Returns:
            The run's summary.
        """
        scenario = self.tree.scenario
        period = 1.0 / scenario.rate_hz
        debouncer = Debouncer(self.source.classes, scenario.planner.window)
        ticks = round(seconds * scenario.rate_hz) + 1
        if self.command_filter is None:
            self.command_filter = CommandFilter(self.backend.profile, period)
        command_filter = self.command_filter
        self.faults = []
        tick_ms: list[float] = []
        backend_ms: list[float] = []
        overruns = paused = streak = 0
        anchor, anchor_tick = 0.0, 0
        last: Command | None = None
        overrun_hold: np.ndarray | None = None
        previous_t = 0.0
        watched = bool(self.observers) or until is not None
        occupancy_of: object = None
        occupancy: Mapping[str, str] = MappingProxyType({})
        for k in range(ticks):
            deadline = anchor + (k - anchor_tick) * period
            self.clock.wait_until(deadline)
            t = deadline
            work_start = time.perf_counter()
            observation = self.backend.read(t)
            read_s = time.perf_counter() - work_start
            if self.tree.planner.occupancy is not occupancy_of:  # a new state only when a skill ends
                occupancy_of = self.tree.planner.occupancy
                occupancy = MappingProxyType(occupancy_of.as_dict())
            reading = debouncer.update(self.source.probabilities(t, observation, occupancy))
            if streak >= self.max_overruns:
                # too late too often: hold the onset pose, and tick nothing (the tree's work
                # may be what is late)
                if overrun_hold is None:
                    overrun_hold = observation.robot.q.copy()
                    self._fault(k, t, f"{streak} tick overruns in a row: holding until a tick is on time")
                command = Command(overrun_hold, hold=True, source="overrun")
            else:
                overrun_hold = None
                runs_before = len(self.tree.planner.runs)
                tree_command = self.tree.tick(TickClock(k, t, t - previous_t if k else 0.0), observation, reading)
                command = tree_command or last or Command(observation.robot.q.copy(), hold=True, source="hold")
                last = command
                failed = self._failures(k, t, runs_before)
                if failed:
                    # a policy fault: the robot holds on this tick whatever took over in the tree;
                    # the filter restarts the next command from the measured pose, ramped
                    command = Command(observation.robot.q.copy(), hold=True, source=failed)
            written = command_filter.apply(command, observation.robot.q, t)
            if command_filter.action is FilterAction.REJECTED:
                self._fault(k, t, f"command from {command.source or '?'} not finite: rejected, holding")
            if watched:  # a frame only when something looks at it: this is inside the tick's timing
                frame = TickFrame(k, t, observation, reading, written, self.tree)
                for observer in self.observers:
                    observer(frame)
            write_start = time.perf_counter()
            self.backend.write(written)
            end = time.perf_counter()
            work_ms = (end - work_start) * 1000.0
            tick_ms.append(work_ms)
            backend_ms.append((read_s + end - write_start) * 1000.0)
            previous_t = t
            if self.tree.paused:
                paused += 1
            overrun = self.clock.now() > deadline + period
            if overrun:
                overruns += 1
                streak += 1
                anchor, anchor_tick = self.clock.now(), k + 1
            else:
                streak = 0
            if self.log is not None or self.on_tick is not None:
                record = self.record(k, t, work_ms, reading.candidate, reading.count, written)
                record["filter"] = command_filter.action.value
                record["overrun"] = overrun
                if self.log is not None:
                    self.log.write(record)
                if self.on_tick is not None:
                    self.on_tick(record)
            if until is not None and until(frame):  # watched: the frame exists
                ticks = k + 1
                break
        planner = self.tree.planner
        return RunSummary(
            scenario=scenario.id,
            ticks=ticks,
            duration_s=(ticks - 1) * period,
            runs=list(planner.runs),
            refusals=list(planner.refusals),
            final=planner.occupancy.as_dict(),
            tick_ms=tick_ms,
            backend_ms=backend_ms,
            overruns=overruns,
            paused_ticks=paused,
            rejected_commands=command_filter.rejections,
            faults=list(self.faults),
        )

    def _fault(self, k: int, t: float, what: str) -> None:
        line = f"tick {k} (t {t:.2f} s): {what}"
        self.faults.append(line)
        log.warning("%s", line)

    def _failures(self, k: int, t: float, runs_before: int) -> str | None:
        """The skill whose run failed on this tick (a policy fault), with a fault line, or None."""
        failed = None
        for run in self.tree.planner.runs[max(0, runs_before - 1):]:
            if run.result is SkillResult.FAILED and run.end_tick == k:
                failed = run.skill
                self._fault(k, t, f"skill {run.skill} failed (policy fault): the robot holds, the run goes on")
        return failed

    def pair_names(self, pair: tuple[int, int] | None) -> list[str] | None:
        """The nearest pair as names: [robot key point, human hand point], or None.

        Args:
            pair: (robot key point index, human point index) from the safety report.

        Returns:
            The names (an index stands in for a name the profile lacks).
        """
        if pair is None:
            return None
        robot = self.backend.profile.key_point_names
        i, j = pair
        return [
            robot[i] if i < len(robot) else f"robot_{i}",
            HUMAN_POINT_NAMES[j] if j < len(HUMAN_POINT_NAMES) else f"human_{j}",
        ]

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
            "refused": _unserved(planner.refusals, k, (Unserved.REFUSED,)),
            "dropped": _unserved(planner.refusals, k, (Unserved.DROPPED, Unserved.IGNORED)),
            "request": planner.request.intention if planner.request else None,
            "skill": active.skill if active else None,
            "skill_status": "RUNNING" if active else None,
            "role": active.role.value if active else None,
            "progress": None if active is None or active.progress is None else round(active.progress, 4),
            "phase": active.phase if active else None,
            "plan": list(planner.plan),
            "occupancy": {h: state[h] for h in scenario.hands},
            "state": {v: state[v] for v in scenario.state},
            "unsafe": safety.unsafe,
            "min_dist_m": None if safety.min_dist_m is None else round(safety.min_dist_m, 4),
            "nearest_pair": self.pair_names(safety.pair),
            "paused": self.tree.paused,
            "command": command.source,
            "hold": command.hold,
        }
