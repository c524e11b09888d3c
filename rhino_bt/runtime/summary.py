"""The end-of-run summary and the ``--check`` of a script's ``expect`` block.

The summary says what happened: each skill run with its start, end and result; the accepted
intentions not served as asked, each under its kind (refused for lack of a path, dropped by a
running ``on_interrupt: none`` skill, or a cancel that skill ignored); the final occupancy and
world state; the tick-time percentiles and the overruns; the commands the filter rejected and
every fault, one line each.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from rhino_bt.nodes.planner import Refusal, SkillRun, Unserved
from rhino_bt.scenario import Expectation, SkillResult

_UNSERVED_HEADINGS = {
    Unserved.REFUSED: "refused (no path; expect.refused lists these)",
    Unserved.DROPPED: "dropped (the running skill has on_interrupt: none)",
    Unserved.IGNORED: "cancel ignored (the running skill has on_interrupt: none)",
}
"""The summary's heading of each kind of unserved intention, in printed order."""


@dataclass
class RunSummary:
    """What a run did.

    Args:
        scenario: the scenario's id.
        ticks: how many ticks ran.
        duration_s: the run's length on its clock.
        runs: every skill run, idle and return-to-start included.
        refusals: every accepted intention not served as asked: refused, dropped or an ignored
            cancel (:class:`~rhino_bt.nodes.planner.Unserved`).
        final: the final value of every hand and state variable.
        tick_ms: each tick's work time (wall clock), for the percentiles.
        backend_ms: the part of each tick's work spent in the backend (its read, which renders
            the cameras and perceives the person, and its write, which runs the physics in the
            simulation): ``tick_ms`` less these is the robot's own thinking.
        overruns: ticks that missed their deadline.
        paused_ticks: ticks the safety guard paused the task tree.
        rejected_commands: commands the command filter rejected (non-finite targets).
        faults: what went wrong (a policy fault, rejected commands, overrun holds), one line each.
    """

    scenario: str
    ticks: int
    duration_s: float
    runs: Sequence[SkillRun]
    refusals: Sequence[Refusal]
    final: Mapping[str, str]
    tick_ms: Sequence[float] = field(default_factory=list)
    backend_ms: Sequence[float] = field(default_factory=list)
    overruns: int = 0
    paused_ticks: int = 0
    rejected_commands: int = 0
    faults: Sequence[str] = field(default_factory=list)

    @property
    def skills_started(self) -> list[str]:
        """The skills started, in order, as ``expect.skills`` lists them."""
        return [run.skill for run in self.runs if run.role.counts_as_skill]

    @property
    def results(self) -> dict[str, list[str]]:
        """Each skill's results of its ended runs, in the order they ran (runs still going are left out)."""
        results: dict[str, list[str]] = {}
        for run in self.runs:
            if run.role.counts_as_skill and run.result is not None:
                results.setdefault(run.skill, []).append(run.result.value)
        return results

    @property
    def last_results(self) -> dict[str, str]:
        """Each skill's result of its last ended run."""
        return {skill: results[-1] for skill, results in self.results.items()}

    @property
    def refused(self) -> list[str]:
        """The intentions refused for lack of a path (rule 7), in order: drops and ignored
        cancels are not refusals."""
        return [r.intention for r in self.refusals if r.kind is Unserved.REFUSED]

    def percentile_ms(self, q: float) -> float:
        """The q-th percentile of the tick work time (0 when nothing ran)."""
        return float(np.percentile(self.tick_ms, q)) if len(self.tick_ms) else 0.0

    @property
    def decide_ms(self) -> np.ndarray:
        """Each tick's work without the backend's part (:attr:`backend_ms`): perception's
        intention, the tree and its policies, the command filter."""
        out: np.ndarray = np.asarray(self.tick_ms, float)
        if len(self.backend_ms) == len(self.tick_ms):
            out = out - np.asarray(self.backend_ms, float)
        return out

    def check(self, expect: Expectation) -> list[str]:
        """Every way the run differs from ``expect``; empty when it holds.

        Args:
            expect: the script's expectation.
        """
        problems: list[str] = []
        if expect.skills is not None and list(expect.skills) != self.skills_started:
            problems.append(f"skills: expected {list(expect.skills)}, got {self.skills_started}")
        if expect.results is not None:
            got = self.results
            for skill, expected in expect.results.items():
                runs = got.get(skill, [])
                if isinstance(expected, SkillResult):
                    last = runs[-1] if runs else None
                    if last != expected.value:
                        problems.append(f"result of {skill} (its last run): expected {expected.value}, got {last}")
                elif [r.value for r in expected] != runs:
                    wanted = [r.value for r in expected]
                    problems.append(f"results of {skill} (every run): expected {wanted}, got {runs}")
        if expect.final is not None:
            for name, value in expect.final.items():
                if self.final.get(name) != value:
                    problems.append(f"final {name}: expected {value}, got {self.final.get(name)}")
        if expect.refused is not None and list(expect.refused) != self.refused:
            problems.append(f"refused: expected {list(expect.refused)}, got {self.refused}")
        return problems

    def as_dict(self) -> dict[str, object]:
        """The summary as JSON-ready data."""
        return {
            "scenario": self.scenario,
            "ticks": self.ticks,
            "duration_s": round(self.duration_s, 6),
            "runs": [r.as_dict() for r in self.runs if r.role.value != "idle"],
            "refusals": [r.as_dict() for r in self.refusals],
            "final": dict(self.final),
            "tick_ms": {
                "p50": round(self.percentile_ms(50), 4),
                "p99": round(self.percentile_ms(99), 4),
                "max": round(max(self.tick_ms, default=0.0), 4),
            },
            "overruns": self.overruns,
            "paused_ticks": self.paused_ticks,
            "rejected_commands": self.rejected_commands,
            "faults": list(self.faults),
        }

    def format(self) -> str:
        """The summary as a person reads it at the end of ``rhino-bt tick``."""
        lines = [f"scenario {self.scenario}: {self.ticks} ticks, {self.duration_s:.1f} s"]
        lines.append(f"  {'skill':<24} {'role':<16} {'start':>8} {'end':>8}  result")
        for run in self.runs:
            if run.role.value == "idle":
                continue
            end = "-" if run.end_t is None else f"{run.end_t:8.2f}"
            result = "running" if run.result is None else run.result.value
            lines.append(f"  {run.skill:<24} {run.role.value:<16} {run.start_t:8.2f} {end:>8}  {result}")
        for kind, heading in _UNSERVED_HEADINGS.items():
            shown = [r for r in self.refusals if r.kind is kind]
            if shown:
                lines.append(f"  {heading}:")
                lines.extend(f"    {r.t:8.2f}  {r.intention}: {r.reason}" for r in shown)
        lines.append("  final: " + ", ".join(f"{k}={v}" for k, v in self.final.items()))
        lines.append(
            f"  tick time: p50 {self.percentile_ms(50):.3f} ms, p99 {self.percentile_ms(99):.3f} ms, "
            f"max {max(self.tick_ms, default=0.0):.3f} ms; overruns {self.overruns}; "
            f"paused {self.paused_ticks} ticks"
        )
        if self.faults:
            lines.append("  faults:")
            lines.extend(f"    {fault}" for fault in self.faults)
        return "\n".join(lines)
