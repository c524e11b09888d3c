"""``rhino-bt bench``: the compiled tree's tick cost against the plain state machine.

Both are driven by the same tick loop, backend, intention source and clock over the same
script (the dining demo by default); only their ``tick()`` calls are timed, one
``perf_counter_ns`` pair around each, so the backend, the debouncer and the log do not count.
Figures:

- compile: loading ``dining.yaml`` and compiling its tree, median of several runs (ms);
- tree tick and state-machine tick: p50 and p99 over every tick of the run (µs), the lowest
  of each over ``--repeat`` runs (the run least disturbed by the machine);
- their ratio (tree / state machine) at p50 and p99, from those lowest figures;
- whether the two runs did the same thing: every skill run, refusal, final state, paused
  tick and every tick's command. A difference is printed and the exit status is 1.
- the safety supervisor's own cost per tick: pinocchio forward kinematics of both arms (the 14
  key points) and the 14 x 10 robot-hand distances with the hysteresis decision
  (:class:`~rhino_bt.nodes.safety.SafetyMonitor`), on random poses, p50 and p99 (µs), the
  lowest over the repeats.

Targets (printed with PASS/MISS; a MISS does not change the exit status): tree tick p99
≤ 300 µs, ratio ≤ 3, compile ≤ 100 ms, supervisor p99 ≤ 50 µs.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rhino_bt import dsl
from rhino_bt.backends.h1_dds.crc import lowcmd_crc
from rhino_bt.baseline import AlgorithmOneMachine
from rhino_bt.compile import compile_tree
from rhino_bt.datasets.format import TRAIN_LAYOUTS_BELOW, TRAIN_PEOPLE_BELOW
from rhino_bt.eval.episode import prepare_start, run_skill, start_motion, start_skill
from rhino_bt.eval.rig import SimOptions, SimRig, build_rig, run_sim
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.intent.debouncer import IntentReading
from rhino_bt.intent.learned import learned_source
from rhino_bt.nodes.blackboard import TickClock
from rhino_bt.nodes.planner import PlannerState, SkillRun
from rhino_bt.nodes.safety import SafetyMonitor, SafetyReport
from rhino_bt.policies.act.configuration import cpu_config
from rhino_bt.policies.act.modeling import ACTPolicy
from rhino_bt.policies.act.policy import ACTSkillPolicy
from rhino_bt.policies.act.storage import ACTNormalisation, LoadedACT
from rhino_bt.policies.base import Policy, checkpoint_path
from rhino_bt.policies.diffusion import MotionDiffusion
from rhino_bt.policies.diffusion import cpu_config as motion_cpu_config
from rhino_bt.policies.diffusion.policy import DiffusionMotionPolicy
from rhino_bt.policies.diffusion.storage import LoadedMotionModel, human_dim, motion_inputs
from rhino_bt.policies.joints import skill_joints
from rhino_bt.policies.learned import LearnedPolicies
from rhino_bt.policies.standin import DryPolicies
from rhino_bt.robots import h1
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.runtime.clock import WallClock
from rhino_bt.runtime.loop import Tickable
from rhino_bt.runtime.session import run_dry
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import SafetyParams, Scenario, Script, Skill
from rhino_bt.signals import CameraSpec, Command, Observation

TARGET_TREE_P99_US = 300.0
TARGET_RATIO = 3.0
TARGET_COMPILE_MS = 100.0
TARGET_SUPERVISOR_US = 50.0
SUPERVISOR_SAMPLES = 2000
"""Supervisor decisions timed per repeat."""
COMPILE_SAMPLES = 5
"""Compiles timed per repeat; the figure is the median of all of them."""


class TimedTick:
    """Wraps a tree or the state machine: times each ``tick()`` alone and keeps its command.

    Args:
        inner: what is timed.
    """

    def __init__(self, inner: Tickable) -> None:
        self.inner = inner
        self.scenario: Scenario = inner.scenario
        self.planner: PlannerState = inner.planner
        self.ns: list[int] = []
        self.commands: list[Command | None] = []

    @property
    def paused(self) -> bool:
        """The wrapped object's pause flag."""
        return self.inner.paused

    @property
    def safety(self) -> SafetyReport:
        """The wrapped object's safety report."""
        return self.inner.safety

    def tick(self, clock: TickClock, observation: Observation, reading: IntentReading) -> Command | None:
        """Tick the wrapped object, timing only that call.

        Args:
            clock: the tick's clock.
            observation: the backend's reading.
            reading: the debouncer's output.

        Returns:
            The wrapped object's command.
        """
        start = time.perf_counter_ns()
        command = self.inner.tick(clock, observation, reading)
        self.ns.append(time.perf_counter_ns() - start)
        self.commands.append(command)
        return command


@dataclass
class Timed:
    """One timed run: its summary, per-tick cost and commands."""

    summary: RunSummary
    ns: list[int]
    commands: list[Command | None]

    def percentile_us(self, q: float) -> float:
        """The q-th percentile of the tick cost, in µs."""
        return float(np.percentile(np.asarray(self.ns, dtype=float), q)) / 1000.0


def timed_run(script: Script, which: str) -> Timed:
    """Play ``script`` with the tree (``which="tree"``) or the state machine (``"machine"``).

    Args:
        script: the script.
        which: ``tree`` or ``machine``.

    Returns:
        The run with its tick costs.
    """
    holder: list[TimedTick] = []

    def wrap(inner: Tickable) -> Tickable:
        timer = TimedTick(inner)
        holder.append(timer)
        return timer

    build = compile_tree if which == "tree" else AlgorithmOneMachine
    summary = run_dry(script, build=build, wrap=wrap)
    return Timed(summary, holder[0].ns, holder[0].commands)


def run_row(run: SkillRun) -> tuple[str, str, int, int | None, str | None]:
    """What the comparison looks at in a run: skill, role, start tick, end tick, result."""
    result = None if run.result is None else run.result.value
    return (run.skill, run.role.value, run.start_tick, run.end_tick, result)


def first_difference(
    a: RunSummary,
    b: RunSummary,
    a_commands: Sequence[Command | None] = (),
    b_commands: Sequence[Command | None] = (),
) -> str | None:
    """The first way two runs differ (tree first, machine second), or None when identical.

    Compares the skill runs (skill, role, start and end tick, result), the refusals, the final
    state, the paused ticks and, when given, every tick's command (source, hold, targets).

    Args:
        a: the tree's summary.
        b: the state machine's summary.
        a_commands: the tree's command of each tick.
        b_commands: the state machine's command of each tick.

    Returns:
        A one-line description, or None.
    """
    runs_a = [run_row(r) for r in a.runs]
    runs_b = [run_row(r) for r in b.runs]
    for i, (x, y) in enumerate(zip(runs_a, runs_b, strict=False)):
        if x != y:
            return f"run {i}: tree {x}, state machine {y}"
    if len(runs_a) != len(runs_b):
        return f"runs: tree {len(runs_a)}, state machine {len(runs_b)}"
    refusals_a = [r.as_dict() for r in a.refusals]
    refusals_b = [r.as_dict() for r in b.refusals]
    if refusals_a != refusals_b:
        return f"refusals: tree {refusals_a}, state machine {refusals_b}"
    if dict(a.final) != dict(b.final):
        return f"final: tree {dict(a.final)}, state machine {dict(b.final)}"
    if a.paused_ticks != b.paused_ticks:
        return f"paused ticks: tree {a.paused_ticks}, state machine {b.paused_ticks}"
    if len(a_commands) != len(b_commands):
        return f"commands: tree {len(a_commands)}, state machine {len(b_commands)}"
    for k, (p, q) in enumerate(zip(a_commands, b_commands, strict=True)):
        if p is None or q is None:
            if p is not q:
                return f"tick {k}: command tree {p}, state machine {q}"
            continue
        if p.source != q.source or p.hold != q.hold or not np.array_equal(p.q, q.q):
            return f"tick {k}: command tree {p.source}/{p.hold}, state machine {q.source}/{q.hold}"
    return None


@dataclass
class BenchFigures:
    """What ``rhino-bt bench`` measured (µs, ms), best over the repeats."""

    script: str
    scenario_file: str
    ticks: int
    repeat: int
    compile_ms: float
    tree_p50_us: float
    tree_p99_us: float
    machine_p50_us: float
    machine_p99_us: float
    identical: bool
    difference: str | None = None
    per_repeat: list[dict[str, float]] = field(default_factory=list)
    supervisor_p50_us: float = 0.0
    supervisor_p99_us: float = 0.0

    @property
    def ratio_p50(self) -> float:
        """Tree / state machine at p50."""
        return self.tree_p50_us / self.machine_p50_us

    @property
    def ratio_p99(self) -> float:
        """Tree / state machine at p99."""
        return self.tree_p99_us / self.machine_p99_us

    def as_dict(self) -> dict[str, object]:
        """JSON-ready figures with their targets."""
        return {
            "script": self.script,
            "scenario_file": self.scenario_file,
            "ticks": self.ticks,
            "repeat": self.repeat,
            "statistic": "lowest percentile over repeats; compile: median of all samples",
            "compile_ms": round(self.compile_ms, 3),
            "tree_tick_us": {"p50": round(self.tree_p50_us, 2), "p99": round(self.tree_p99_us, 2)},
            "machine_tick_us": {"p50": round(self.machine_p50_us, 2), "p99": round(self.machine_p99_us, 2)},
            "ratio": {"p50": round(self.ratio_p50, 3), "p99": round(self.ratio_p99, 3)},
            "supervisor_us": {
                "p50": round(self.supervisor_p50_us, 2),
                "p99": round(self.supervisor_p99_us, 2),
                "target_p99": TARGET_SUPERVISOR_US,
                "pass": self.supervisor_p99_us <= TARGET_SUPERVISOR_US,
            },
            "targets": {
                "tree_tick_p99_us": TARGET_TREE_P99_US,
                "ratio": TARGET_RATIO,
                "compile_ms": TARGET_COMPILE_MS,
            },
            "pass": {
                "tree_tick_p99": self.tree_p99_us <= TARGET_TREE_P99_US,
                "ratio_p50": self.ratio_p50 <= TARGET_RATIO,
                "ratio_p99": self.ratio_p99 <= TARGET_RATIO,
                "compile": self.compile_ms <= TARGET_COMPILE_MS,
            },
            "outputs_identical": self.identical,
            "first_difference": self.difference,
            "per_repeat": self.per_repeat,
        }


def compile_samples_ms(scenario_path: str | Path, n: int) -> list[float]:
    """Time ``n`` loads and compiles of a scenario file (ms each).

    Args:
        scenario_path: the scenario YAML.
        n: how many samples.

    Returns:
        One duration per sample.
    """
    samples: list[float] = []
    for _ in range(n):
        start = time.perf_counter()
        scenario = dsl.load_scenario(scenario_path)
        compile_tree(scenario, DryPolicies(PROFILES[scenario.robot]))
        samples.append((time.perf_counter() - start) * 1000.0)
    return samples


def supervisor_samples_ns(n: int, seed: int = 0) -> list[int]:
    """Time ``n`` safety-supervisor decisions: FK of the 14 key points and all distances.

    Each sample is one :meth:`H1Kinematics.key_points` of a random pose within the joint
    ranges and one :meth:`SafetyMonitor.update` against 10 random hand points 0.2-0.8 m in front
    of the robot: what the SafetySupervisor does every tick with a human in view.

    Args:
        n: how many decisions.
        seed: the random poses' seed.

    Returns:
        One duration per decision (ns).
    """

    profile = PROFILES["h1"]
    kinematics = H1Kinematics()
    monitor = SafetyMonitor(SafetyParams())
    rng = np.random.default_rng(seed)
    poses = rng.uniform(profile.lower, profile.upper, size=(n, profile.n_joints))
    hands = rng.uniform([0.2, -0.4, -0.3], [0.8, 0.4, 0.4], size=(n, 10, 3))
    samples: list[int] = []
    for q, h in zip(poses, hands, strict=True):
        start = time.perf_counter_ns()
        monitor.update(kinematics.key_points(q), h)
        samples.append(time.perf_counter_ns() - start)
    return samples


def measure(script_path: str | Path, repeat: int, *, progress: bool = True) -> BenchFigures:
    """Run the whole bench and return its figures.

    Args:
        script_path: the script both are driven with.
        repeat: how many runs of each.
        progress: print one line per repeat to stderr.

    Returns:
        The figures.
    """
    script = dsl.load_script(script_path)
    repeat = max(1, repeat)
    compile_ms: list[float] = []
    trees: list[Timed] = []
    machines: list[Timed] = []
    difference: str | None = None
    rows: list[dict[str, float]] = []
    supervisor: list[tuple[float, float]] = []
    for i in range(repeat):
        compile_ms.extend(compile_samples_ms(script.scenario.source, COMPILE_SAMPLES))
        cost = np.asarray(supervisor_samples_ns(SUPERVISOR_SAMPLES, seed=i), dtype=float) / 1000.0
        supervisor.append((float(np.percentile(cost, 50)), float(np.percentile(cost, 99))))
        tree = timed_run(script, "tree")
        machine = timed_run(script, "machine")
        trees.append(tree)
        machines.append(machine)
        if difference is None:
            difference = first_difference(tree.summary, machine.summary, tree.commands, machine.commands)
        row = {
            "tree_p50_us": tree.percentile_us(50),
            "tree_p99_us": tree.percentile_us(99),
            "machine_p50_us": machine.percentile_us(50),
            "machine_p99_us": machine.percentile_us(99),
        }
        rows.append({k: round(v, 2) for k, v in row.items()})
        if progress:
            print(
                f"repeat {i + 1}/{repeat}: tree p50 {row['tree_p50_us']:.1f} µs p99 "
                f"{row['tree_p99_us']:.1f} µs; state machine p50 {row['machine_p50_us']:.1f} µs "
                f"p99 {row['machine_p99_us']:.1f} µs",
                file=sys.stderr,
            )
    return BenchFigures(
        script=str(script_path),
        scenario_file=Path(script.scenario.source).name,
        ticks=trees[0].summary.ticks,
        repeat=repeat,
        compile_ms=statistics.median(compile_ms),
        tree_p50_us=min(r["tree_p50_us"] for r in rows),
        tree_p99_us=min(r["tree_p99_us"] for r in rows),
        machine_p50_us=min(r["machine_p50_us"] for r in rows),
        machine_p99_us=min(r["machine_p99_us"] for r in rows),
        identical=difference is None,
        difference=difference,
        per_repeat=rows,
        supervisor_p50_us=min(p50 for p50, _ in supervisor),
        supervisor_p99_us=min(p99 for _, p99 in supervisor),
    )


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def format_table(f: BenchFigures) -> str:
    """The figures as an aligned table with targets and PASS/MISS.

    Args:
        f: the figures.

    Returns:
        The table, several lines.
    """
    rows: list[tuple[str, str, str, str]] = [
        (
            f"compile {f.scenario_file} (load + compile, median)",
            f"{f.compile_ms:.1f} ms",
            f"<= {TARGET_COMPILE_MS:g} ms",
            _verdict(f.compile_ms <= TARGET_COMPILE_MS),
        ),
        ("tree tick p50", f"{f.tree_p50_us:.1f} µs", "", ""),
        (
            "tree tick p99",
            f"{f.tree_p99_us:.1f} µs",
            f"<= {TARGET_TREE_P99_US:g} µs",
            _verdict(f.tree_p99_us <= TARGET_TREE_P99_US),
        ),
        ("state machine tick p50", f"{f.machine_p50_us:.1f} µs", "", ""),
        ("state machine tick p99", f"{f.machine_p99_us:.1f} µs", "", ""),
        (
            "ratio tree / state machine, p50",
            f"{f.ratio_p50:.2f}",
            f"<= {TARGET_RATIO:g}",
            _verdict(f.ratio_p50 <= TARGET_RATIO),
        ),
        (
            "ratio tree / state machine, p99",
            f"{f.ratio_p99:.2f}",
            f"<= {TARGET_RATIO:g}",
            _verdict(f.ratio_p99 <= TARGET_RATIO),
        ),
        ("safety supervisor (FK + distances) p50", f"{f.supervisor_p50_us:.1f} µs", "", ""),
        (
            "safety supervisor (FK + distances) p99",
            f"{f.supervisor_p99_us:.1f} µs",
            f"<= {TARGET_SUPERVISOR_US:g} µs",
            _verdict(f.supervisor_p99_us <= TARGET_SUPERVISOR_US),
        ),
    ]
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = [
        f"rhino-bt bench: {f.script}, {f.ticks} ticks per run; tick figures are the lowest over "
        f"{f.repeat} repeat(s), timing tick() only",
    ]
    for name, value, target, verdict in rows:
        lines.append(f"  {name:<{widths[0]}}  {value:>{widths[1]}}  {target:<{widths[2]}}  {verdict}".rstrip())
    lines.append("outputs identical: " + ("yes" if f.identical else f"NO, first difference: {f.difference}"))
    return "\n".join(lines)


def bench_command(args: argparse.Namespace) -> int:
    """``rhino-bt bench``: time the tree against the state machine (see the module docstring).

    Args:
        args: ``script`` (the script to drive both with), ``repeat`` (runs of each),
            ``json`` (a file to write the figures to, or None).

    Returns:
        0, or 1 when the two runs' outputs differ.
    """
    figures = measure(args.script, args.repeat)
    print(format_table(figures))
    if args.json:
        Path(args.json).write_text(json.dumps(figures.as_dict(), indent=2) + "\n", encoding="utf-8")
    return 0 if figures.identical else 1


@dataclass(frozen=True)
class SimSpeed:
    """How fast ``--sim`` runs against real time.

    Args:
        script: the script run.
        headless_s: simulated seconds of the headless run.
        headless_wall_s: wall-clock seconds it took.
        video_s: simulated seconds of the run with ``--video``.
        video_wall_s: wall-clock seconds it took.
        skills_match: whether the headless run's skills are the script's ``expect.skills``.
    """

    script: str
    headless_s: float
    headless_wall_s: float
    video_s: float
    video_wall_s: float
    skills_match: bool | None

    @property
    def headless_factor(self) -> float:
        """Simulated seconds per wall-clock second, headless."""
        return self.headless_s / self.headless_wall_s

    @property
    def video_factor(self) -> float:
        """Simulated seconds per wall-clock second, writing the video."""
        return self.video_s / self.video_wall_s

    def as_dict(self) -> dict[str, object]:
        """The figures as JSON-ready data."""
        return {
            "script": self.script,
            "headless": {"sim_s": self.headless_s, "wall_s": round(self.headless_wall_s, 3),
                         "x_real_time": round(self.headless_factor, 2)},
            "video": {"sim_s": self.video_s, "wall_s": round(self.video_wall_s, 3),
                      "x_real_time": round(self.video_factor, 2)},
            "skills_match_expect": self.skills_match,
        }


def measure_sim(script_path: str, video_seconds: float = 20.0) -> SimSpeed:
    """Time the simulation headless over the whole script, and with a video over its start.

    Args:
        script_path: the script.
        video_seconds: how much of the script to run with ``--video``.

    Returns:
        The figures.
    """
    script = dsl.load_script(script_path)
    print("sim: headless run ...", file=sys.stderr, flush=True)
    start = time.perf_counter()
    summary = run_sim(script)
    headless_wall = time.perf_counter() - start
    expect = script.expect
    match = None if expect is None or expect.skills is None else list(expect.skills) == summary.skills_started
    print("sim: run with --video ...", file=sys.stderr, flush=True)
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        shown = run_sim(script, seconds=video_seconds, options=SimOptions(video=Path(folder) / "bench.mp4"))
        video_wall = time.perf_counter() - start
    return SimSpeed(script_path, summary.duration_s, headless_wall, shown.duration_s, video_wall, match)


def format_sim(speed: SimSpeed) -> str:
    """The simulation figures as a table with the targets."""

    def verdict(ok: bool) -> str:
        return "PASS" if ok else "MISS"

    rows = [
        f"rhino-bt bench --sim: {speed.script}",
        f"  headless   {speed.headless_s:7.1f} sim s in {speed.headless_wall_s:6.1f} s   "
        f"{speed.headless_factor:5.1f}x real time  >= 5x  {verdict(speed.headless_factor >= 5)}",
        f"  --video    {speed.video_s:7.1f} sim s in {speed.video_wall_s:6.1f} s   "
        f"{speed.video_factor:5.1f}x real time  >= 1x  {verdict(speed.video_factor >= 1)}",
    ]
    if speed.skills_match is not None:
        rows.append(f"skills match the script's expect: {'yes' if speed.skills_match else 'no'}")
    return "\n".join(rows)


def bench_sim_command(args: argparse.Namespace) -> int:
    """``rhino-bt bench --sim``: how fast the simulation runs, headless and with a video.

    Args:
        args: ``script``, ``json``.

    Returns:
        0, or 1 when the headless run's skills differ from the script's expectation.
    """
    speed = measure_sim(args.script)
    print(format_sim(speed))
    if args.json:
        Path(args.json).write_text(json.dumps(speed.as_dict(), indent=2) + "\n", encoding="utf-8")
    return 1 if speed.skills_match is False else 0


# ----------------------------------------------------------------------------- --dds

TARGET_DDS_P99_MS = 5.0
DDS_BENCH_DOMAIN = 61
"""The DDS domain ``bench --dds`` serves its own bridge on (loopback only), away from 0 and 1."""


@dataclass(frozen=True)
class DdsRoundTrip:
    """The LowCmd -> LowState round trip through the simulator bridge on loopback.

    Args:
        samples_ms: one round trip per command sent (ms): from ``write()`` of a ``LowCmd_``
            until the first ``LowState_`` whose echo field says the bridge applied it.
        lost: commands no LowState reflected within the timeout.
    """

    samples_ms: list[float]
    lost: int

    def percentile_ms(self, q: float) -> float:
        """The q-th percentile (ms)."""
        return float(np.percentile(np.asarray(self.samples_ms), q))

    def as_dict(self) -> dict[str, object]:
        """JSON-ready figures."""
        return {
            "samples": len(self.samples_ms),
            "lost": self.lost,
            "round_trip_ms": {"p50": round(self.percentile_ms(50), 3), "p99": round(self.percentile_ms(99), 3),
                              "max": round(max(self.samples_ms), 3)},
            "target_p99_ms": TARGET_DDS_P99_MS,
            "pass": self.percentile_ms(99) <= TARGET_DDS_P99_MS,
        }


def measure_dds(samples: int = 500, rate_hz: float = 100.0, timeout_s: float = 0.05) -> DdsRoundTrip:
    """Start ``rhino-bt sim-bridge`` on loopback, send LowCmds, time until a LowState reflects each.

    Each command holds the arms where they are (the profile's kp/kd) and carries its number in
    ``reserve``; the bridge echoes the applied command's ``reserve`` in ``LowState_.reserve``
    (its convention, :mod:`rhino_bt.backends.h1_dds.sim_bridge`).

    Args:
        samples: how many commands to time.
        rate_hz: how often one is sent.
        timeout_s: a command not reflected within this is counted lost.

    Returns:
        The round trips.

    Raises:
        RuntimeError: when the bridge sends no LowState.
    """
    # cyclonedds is an optional extra (h1): imported only when bench --dds runs
    from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet

    from rhino_bt.backends.h1_dds.dds import DdsNode, latest  # needs cyclonedds (the h1 extra)
    from rhino_bt.backends.h1_dds.messages import TOPIC_LOWCMD, TOPIC_LOWSTATE, LowCmd_, LowState_  # cyclonedds

    bridge = subprocess.Popen(
        [sys.executable, "-m", "rhino_bt.cli", "sim-bridge", "--world", "dining", "--domain",
         str(DDS_BENCH_DOMAIN), "--iface", "lo"],
        stdout=subprocess.DEVNULL,
    )
    try:
        node = DdsNode(DDS_BENCH_DOMAIN, "lo")
        reader = node.reader(TOPIC_LOWSTATE, LowState_)
        writer = node.writer(TOPIC_LOWCMD, LowCmd_)
        deadline = time.monotonic() + 30.0
        state = None
        while state is None and time.monotonic() < deadline and bridge.poll() is None:
            state = latest(reader)
            time.sleep(0.01)
        if state is None:
            raise RuntimeError("bench --dds: the simulator bridge sent no LowState within 30 s")
        time.sleep(0.5)  # let discovery settle both ways
        msg = LowCmd_()
        for name, slot in h1.DDS_ARM_MOTORS.items():
            i = h1.JOINT_NAMES.index(name)
            mc = msg.motor_cmd[slot]
            mc.mode, mc.q, mc.kp, mc.kd = 0x01, float(state.motor_state[slot].q), float(h1.KP[i]), float(h1.KD[i])
        # Block on a wait set (woken by each LowState) rather than poll: polling would eat the
        # CPU the bridge needs, and the bench would time its own load.
        waitset = WaitSet(node.participant)
        waitset.attach(ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Any))
        times: list[float] = []
        lost = 0
        for k in range(1, samples + 1):
            msg.reserve = k
            msg.crc = lowcmd_crc(msg)
            start = time.perf_counter()
            writer.write(msg)
            seen = False
            while not seen and (left := timeout_s - (time.perf_counter() - start)) > 0:
                waitset.wait(int(left * 1e9))
                got = latest(reader)
                if got is not None and got.reserve == k:
                    times.append((time.perf_counter() - start) * 1000.0)
                    seen = True
            lost += 0 if seen else 1
            time.sleep(max(0.0, 1.0 / rate_hz - (time.perf_counter() - start)))
        if not times:
            raise RuntimeError("bench --dds: no LowState reflected any command")
        return DdsRoundTrip(times, lost)
    finally:
        bridge.terminate()
        bridge.wait(timeout=10)


def bench_dds_command(args: argparse.Namespace) -> int:
    """``rhino-bt bench --dds``: the LowCmd -> LowState round trip on loopback.

    Args:
        args: ``json`` (a file for the figures, or None).

    Returns:
        0 (a MISS of the target does not change the exit status).
    """
    trip = measure_dds()
    p50, p99 = trip.percentile_ms(50), trip.percentile_ms(99)
    verdict = "PASS" if p99 <= TARGET_DDS_P99_MS else "MISS"
    print(
        f"rhino-bt bench --dds: LowCmd sent -> LowState reflecting it, through sim-bridge on lo "
        f"(domain {DDS_BENCH_DOMAIN}), {len(trip.samples_ms)} commands, {trip.lost} lost\n"
        f"  round trip p50 {p50:.2f} ms  p99 {p99:.2f} ms  (max {max(trip.samples_ms):.2f} ms)  "
        f"target p99 <= {TARGET_DDS_P99_MS:g} ms  {verdict}"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(trip.as_dict(), indent=2) + "\n", encoding="utf-8")
    return 0


# ----------------------------------------------------------------------------- --learned

TARGET_LEARNED_P99_MS = 16.0
"""The learned loop's target: p99 of one tick's thinking, half the 30 Hz deadline."""
DEADLINE_MS = 1000.0 / 30.0


@dataclass(frozen=True)
class LearnedLoop:
    """One 30 Hz tick with the learned intention and an ACT leaf active.

    Args:
        scenario: the scenario.
        skill: the ACT skill that ran.
        trained: whether its checkpoint was the scenario's (else untrained weights of the CPU
            size: the same cost).
        decide_ms: each tick's work without the backend's (the intention model, the tree with
            the ACT policy, the command filter).
        tick_ms: each tick's whole work, rendering the head camera and the physics included.
    """

    scenario: str
    skill: str
    trained: bool
    decide_ms: list[float]
    tick_ms: list[float]

    def as_dict(self) -> dict[str, object]:
        """JSON form: the percentiles."""
        def stats(values: list[float]) -> dict[str, float]:
            return {"p50": float(np.percentile(values, 50)), "p99": float(np.percentile(values, 99)),
                    "max": float(max(values))}
        return {"scenario": self.scenario, "skill": self.skill, "trained": self.trained, "ticks": len(self.decide_ms),
                "decide_ms": stats(self.decide_ms), "tick_ms": stats(self.tick_ms),
                "target_p99_ms": TARGET_LEARNED_P99_MS, "deadline_ms": DEADLINE_MS}


def measure_learned(scenario_name: str = "dining", skill: str = "pick_can", episodes: int = 3) -> LearnedLoop:
    """Run ``skill`` by its ACT with the learned intention on held-out episodes, timing each tick.

    The scenario's checkpoint is used when it exists; otherwise an untrained policy of the CPU
    size (:func:`~rhino_bt.policies.act.configuration.cpu_config`), whose cost is the same.
    """
    scenario = resolve_scenario(scenario_name)
    spec = scenario.skills[skill]
    path = checkpoint_path(scenario, spec)
    trained = path is not None and path.is_file()
    decide: list[float] = []
    whole: list[float] = []
    for i in range(episodes):
        rig = build_rig(scenario, layout=TRAIN_LAYOUTS_BELOW + i, person=TRAIN_PEOPLE_BELOW + i, perturb=1,
                        holding={})
        if not prepare_start(rig, skill):
            continue
        start_skill(rig, skill)
        policy: Policy
        if trained:
            policy = rig.policies("learned", learned=(skill,)).policy_for(spec)
        else:
            joints = skill_joints(rig.profile, spec)
            view = CameraSpec()
            n = len(joints)
            norm = ACTNormalisation.identity(n, n)
            config = cpu_config(n, n)
            loaded = LoadedACT(ACTPolicy(config).eval(), config, norm, skill, joints, joints, {}, Path("untrained"),
                               (view,))
            rig.backend.set_cameras((view,))
            policy = ACTSkillPolicy(loaded, rig.profile)
        outcome = run_skill(rig, skill, policy=policy, source=learned_source(scenario))
        if outcome.summary is not None:
            decide.extend(outcome.summary.decide_ms.tolist())
            whole.extend(outcome.summary.tick_ms)
    if not decide:
        raise RuntimeError(f"bench --learned: no episode of {skill} could start")
    return LearnedLoop(scenario.id, skill, trained, decide, whole)


TARGET_MOTION_GROWTH_MS = 2.0
"""While a generated motion plays, the tick's p99 may grow by at most this over the expert's."""
TARGET_GENERATION_MS = 250.0
"""One guided DDIM generation's median, within the 333 ms between two at 3 Hz."""


@dataclass(frozen=True)
class MotionLoop:
    """30 Hz ticks on the wall clock with the learned intention and a motion playing, by its expert
    and by the motion diffusion model (generating on its worker thread meanwhile).

    Args:
        scenario: the scenario.
        motion: the motion skill.
        trained: whether the model was the scenario's checkpoint (else untrained weights of
            the CPU size: the same cost).
        expert_ms: each tick's thinking (intention model, tree, policy, filter) with the expert.
        learned_ms: the same with the diffusion policy.
        generation_ms: each generation's time on the worker.
        held_ticks: ticks the playback held the last target for a late generation.
        sampling_steps: the model's DDIM steps.
    """

    scenario: str
    motion: str
    trained: bool
    sampling_steps: int
    expert_ms: list[float]
    learned_ms: list[float]
    generation_ms: list[float]
    held_ticks: int

    def as_dict(self) -> dict[str, object]:
        """JSON form: the percentiles."""
        def stats(values: list[float]) -> dict[str, float]:
            return {"p50": float(np.percentile(values, 50)), "p99": float(np.percentile(values, 99)),
                    "max": float(max(values)), "n": len(values)}
        return {"scenario": self.scenario, "motion": self.motion, "trained": self.trained,
                "sampling_steps": self.sampling_steps, "expert_ms": stats(self.expert_ms),
                "learned_ms": stats(self.learned_ms),
                "generation_ms": stats(self.generation_ms), "held_ticks": self.held_ticks,
                "target_growth_ms": TARGET_MOTION_GROWTH_MS, "target_generation_ms": TARGET_GENERATION_MS}


def measure_motion(scenario_name: str = "dining", motion: str = "wave", episodes: int = 3,
                   hold_s: float = 5.0) -> MotionLoop:
    """Play ``motion`` for a person showing its gesture, by the expert and by the diffusion model,
    on the wall clock, on held-out layouts and people, timing each tick.

    The scenario's motion checkpoint is used when it exists; otherwise an untrained model of the
    CPU size (:func:`~rhino_bt.policies.diffusion.cpu_config`), whose cost is the same.
    """
    scenario = resolve_scenario(scenario_name)
    spec = scenario.skills[motion]
    path = checkpoint_path(scenario, spec)
    trained = path is not None and path.is_file()
    runs: dict[str, list[float]] = {"experts": [], "learned": []}
    generation: list[float] = []
    held, steps = 0, 0
    for i in range(episodes):
        for kind in runs:
            rig = build_rig(scenario, layout=TRAIN_LAYOUTS_BELOW + i, person=TRAIN_PEOPLE_BELOW + i, perturb=1,
                            holding={})
            prepared, gesture = start_motion(rig, motion, hold_s)
            if not prepared:
                continue
            policy: Policy
            if kind == "experts":
                policy = rig.policies("experts").policy_for(spec)
            else:
                policy = _motion_policy(rig, spec, gesture, trained)
            outcome = run_skill(rig, motion, policy=policy, source=learned_source(scenario), clock=WallClock())
            if outcome.summary is not None:
                runs[kind].extend(outcome.summary.decide_ms.tolist())
            if isinstance(policy, DiffusionMotionPolicy):
                generation.extend(policy.generation_ms)
                held += policy.waited
                steps = policy.loaded.config.sampling_steps
    if not runs["learned"] or not generation:
        raise RuntimeError(f"bench --learned: no episode of {motion} could start")
    return MotionLoop(scenario.id, motion, trained, steps, runs["experts"], runs["learned"], generation, held)


def _motion_policy(rig: SimRig, spec: Skill, gesture: str, trained: bool) -> DiffusionMotionPolicy:
    """The robot's form of the motion policy (a late generation held through, never awaited)."""
    if trained:
        factory = LearnedPolicies(rig.scenario, rig.profile, rig.policies("experts"), only=(spec.name,))
        policy = factory.policy_for(spec)
        assert isinstance(policy, DiffusionMotionPolicy)
        return policy
    inputs = motion_inputs(rig.scenario, rig.profile)
    config = motion_cpu_config(human_dim(inputs.occupancy_dim), len(inputs.joints), inputs.occupancy_dim,
                               len(inputs.classes))
    model = MotionDiffusion(config).eval()
    loaded = LoadedMotionModel(model, config, model.normalisation, inputs, {}, Path("untrained"))
    return DiffusionMotionPolicy(loaded, rig.profile, spec, gesture, lockstep=False)


def bench_learned_command(args: argparse.Namespace) -> int:
    """``rhino-bt bench --learned``: one 30 Hz tick with the intention model and an ACT leaf active.

    Args:
        args: ``json`` (a file for the figures, or None).

    Returns:
        0 (a MISS of the target does not change the exit status).
    """
    loop = measure_learned()
    figures = loop.as_dict()
    d, w = figures["decide_ms"], figures["tick_ms"]
    assert isinstance(d, dict) and isinstance(w, dict)
    verdict = "PASS" if d["p99"] <= TARGET_LEARNED_P99_MS else "MISS"
    weights = "its trained checkpoint" if loop.trained else "untrained weights of the CPU size (the same cost)"
    print(
        f"rhino-bt bench --learned: {loop.scenario} {loop.skill} by ACT ({weights}) with the learned intention, "
        f"{len(loop.decide_ms)} ticks\n"
        f"  thinking (intention model + tree + ACT + filter): p50 {d['p50']:.2f} ms  p99 {d['p99']:.2f} ms  "
        f"max {d['max']:.2f} ms  target p99 <= {TARGET_LEARNED_P99_MS:g} ms  {verdict}\n"
        f"  whole tick (+ head camera rendering and physics): p50 {w['p50']:.2f} ms  p99 {w['p99']:.2f} ms  "
        f"(the 30 Hz deadline: {DEADLINE_MS:.1f} ms)"
    )
    motion = measure_motion()
    m = motion.as_dict()
    e, learned, g = m["expert_ms"], m["learned_ms"], m["generation_ms"]
    assert isinstance(e, dict) and isinstance(learned, dict) and isinstance(g, dict)
    growth = learned["p99"] - e["p99"]
    weights = "its trained checkpoint" if motion.trained else "untrained weights of the CPU size (the same cost)"
    print(
        f"  {motion.motion} on the wall clock, by its expert and by the motion diffusion model ({weights}):\n"
        f"    thinking with the expert: p50 {e['p50']:.2f} ms  p99 {e['p99']:.2f} ms ({e['n']} ticks)\n"
        f"    thinking with the generated motion: p50 {learned['p50']:.2f} ms  p99 {learned['p99']:.2f} ms "
        f"({learned['n']} ticks): p99 {growth:+.2f} ms, target <= +{TARGET_MOTION_GROWTH_MS:g} ms  "
        f"{'PASS' if growth <= TARGET_MOTION_GROWTH_MS else 'MISS'}\n"
        f"    one generation (DDIM {motion.sampling_steps} steps with guidance, on its worker thread): "
        f"p50 {g['p50']:.1f} ms  p99 {g['p99']:.1f} ms  target p50 <= {TARGET_GENERATION_MS:g} ms  "
        f"{'PASS' if g['p50'] <= TARGET_GENERATION_MS else 'MISS'}; the playback held {motion.held_ticks} ticks"
    )
    figures["motion"] = m
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
    return 0

