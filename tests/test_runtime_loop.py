"""The tick loop: deadlines, overruns, the tick log's fields, the summary."""

from __future__ import annotations

import time
from pathlib import Path

from rhino_bt.backends.dry import DryBackend
from rhino_bt.compile import compile_tree
from rhino_bt.dsl import load_script
from rhino_bt.intent.source import ScriptIntentionSource
from rhino_bt.occupancy import initial_state
from rhino_bt.policies.standin import DryPolicies
from rhino_bt.robots.h1 import H1
from rhino_bt.runtime.clock import SimClock, WallClock
from rhino_bt.runtime.log import read_log
from rhino_bt.runtime.loop import TickFrame, TickLoop
from rhino_bt.runtime.session import run_dry
from rhino_bt.signals import Observation

ROOT = Path(__file__).resolve().parent.parent
DEMO = ROOT / "scenarios" / "scripts" / "dining_demo.yaml"

LOG_FIELDS = {
    "tick", "t", "dt_ms", "candidate", "accepted", "request", "skill", "skill_status", "progress", "phase", "plan",
    "occupancy", "state", "unsafe", "min_dist_m", "paused",
}


class SlowBackend(DryBackend):
    """A dry backend whose reads take longer than a tick on some ticks."""

    def __init__(self, *args: object, slow_ticks: set[int], **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.slow_ticks = slow_ticks
        self.reads = 0

    def read(self, t: float) -> Observation:
        if self.reads in self.slow_ticks:
            time.sleep(0.05)  # longer than the 33 ms period
        self.reads += 1
        return super().read(t)


def _loop(clock: WallClock | SimClock, slow: set[int]) -> tuple[TickLoop, SlowBackend]:
    script = load_script(DEMO)
    scenario = script.scenario
    tree = compile_tree(scenario, DryPolicies(H1))
    q0 = H1.idle_pose(initial_state(scenario).as_dict())
    backend = SlowBackend(H1, script, q0, scenario.period_s, slow_ticks=slow)
    source = ScriptIntentionSource(script, list(scenario.intentions))
    return TickLoop(tree, backend, source, clock), backend


def test_wall_clock_loop_counts_overruns_and_keeps_its_rate() -> None:
    loop, _ = _loop(WallClock(), slow={3, 7})
    start = time.monotonic()
    summary = loop.run(0.5)  # 16 ticks at 30 Hz
    elapsed = time.monotonic() - start
    assert summary.ticks == 16
    assert 2 <= summary.overruns <= 3  # the two slow ticks (a loaded machine may add one)
    assert 0.45 <= elapsed < 1.0  # it waited for deadlines: no burst, no fixed sleep drift


def test_sim_clock_loop_runs_faster_than_real_time() -> None:
    loop, _ = _loop(SimClock(), slow=set())
    start = time.monotonic()
    summary = loop.run(10.0)
    assert time.monotonic() - start < 5.0
    assert summary.ticks == 301
    assert summary.overruns == 0


def test_tick_log_has_one_object_per_tick_with_the_documented_fields(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    summary = run_dry(load_script(DEMO), seconds=12.0, log_path=log)
    records = read_log(log, drop_wall_clock=False)
    assert len(records) == summary.ticks == 361
    for record in records:
        assert set(record) >= LOG_FIELDS
    assert [r["tick"] for r in records] == list(range(361))
    accepted = [r for r in records if r["accepted"]]
    assert accepted[0]["accepted"] == "pointing_can"  # the demo's first gesture
    assert accepted[0]["skill"] == "pick_can"


def test_summary_reports_runs_refusals_final_state_and_tick_times() -> None:
    summary = run_dry(load_script(DEMO))
    data = summary.as_dict()
    assert data["final"] == {"left": "empty", "right": "empty"}
    assert {"p50", "p99", "max"} <= set(data["tick_ms"])  # type: ignore[arg-type]
    assert all({"skill", "start_t", "end_t", "result"} <= set(run) for run in data["runs"])  # type: ignore[union-attr]
    text = summary.format()
    assert "pick_can" in text and "tick time: p50" in text


def test_refusals_appear_in_the_tick_log_on_their_tick(tmp_path: Path) -> None:
    log = tmp_path / "office.jsonl"
    summary = run_dry(load_script(ROOT / "scenarios" / "scripts" / "office_demo.yaml"), log_path=log)
    refused = [(r["tick"], r["refused"]) for r in read_log(log) if r["refused"]]
    assert refused == [(r.tick, r.intention) for r in summary.refusals]
    assert [name for _, name in refused] == ["pointing_cap", "handing_cap"]  # the demo's two refusals


def test_observers_see_every_tick_before_its_write_and_until_ends_the_run() -> None:
    loop, backend = _loop(SimClock(), slow=set())
    frames: list[TickFrame] = []
    written_before: list[int] = []

    def watch(frame: TickFrame) -> None:
        frames.append(frame)
        written_before.append(backend.reads)  # the tick's read is done, its write not yet

    loop.observers = [watch]
    summary = loop.run(10.0, until=lambda frame: frame.k == 44)
    assert summary.ticks == 45  # ticks 0..44, then it stopped: not the 301 of 10 s
    assert [f.k for f in frames] == list(range(45))
    assert written_before == list(range(1, 46))
    assert all(f.tree is loop.tree and f.observation.t == f.t for f in frames)
    assert frames[30].t == 1.0
    assert frames[33].reading.candidate == "pointing_can"  # shown from 1.0 s: the candidate 2 ticks on
