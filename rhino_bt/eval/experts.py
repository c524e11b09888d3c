"""``rhino-bt eval experts``: the manipulation experts' success rates, as the paper's table.

For each manipulation skill of a scenario, over ``layouts`` table layouts x ``people`` simulated
people, one episode of :func:`rhino_bt.eval.episode.run_episode`; the table has one row per
skill: success rate, mean time of the successful episodes (s) and the number of episodes. The
figures are also saved as JSON (default ``runs/eval_experts_<scenario>[_ood].json``).
"""

from __future__ import annotations

import functools
import json
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, TextIO

from rhino_bt.errors import RhinoError, did_you_mean
from rhino_bt.eval.episode import run_episode
from rhino_bt.eval.support import progress_bar, require_sim, resolve_scenario
from rhino_bt.scenario import Scenario, SkillKind


class EpisodeOutcome(Protocol):
    """What the evaluation needs of an episode's result (one may also say ``signalled``: its
    policy's own success signal ended it, :class:`~rhino_bt.eval.episode.EpisodeResult`)."""

    @property
    def success(self) -> bool: ...

    @property
    def time_s(self) -> float: ...


class EpisodeFn(Protocol):
    """``run_episode(scenario, skill_name, *, layout_seed, person_seed, ood, perturb)``."""

    def __call__(
        self, scenario: Scenario, skill_name: str, *, layout_seed: int, person_seed: int, ood: bool, perturb: int
    ) -> EpisodeOutcome: ...


@dataclass(frozen=True)
class SkillRow:
    """One row of the table."""

    skill: str
    n: int
    successes: int
    mean_time_s: float | None
    early_stops: int = 0
    """Episodes the policy's success signal ended while the skill had not succeeded."""

    @property
    def rate(self) -> float:
        """Success rate in [0, 1]."""
        return self.successes / self.n if self.n else 0.0

    @property
    def early_stop_rate(self) -> float:
        """The share of episodes ended early by the policy's success signal."""
        return self.early_stops / self.n if self.n else 0.0

    def as_dict(self) -> dict[str, object]:
        """JSON form."""
        return {
            "skill": self.skill,
            "n": self.n,
            "successes": self.successes,
            "success_rate": self.rate,
            "mean_time_s": self.mean_time_s,
            "early_stops": self.early_stops,
        }


def manipulation_skills(scenario: Scenario) -> list[str]:
    """The scenario's manipulation skills, in file order."""
    return [name for name, skill in scenario.skills.items() if skill.kind is SkillKind.MANIPULATION]


def evaluate(
    scenario: Scenario,
    episode: EpisodeFn,
    *,
    layouts: int = 40,
    people: int = 1,
    ood: bool = False,
    skills: Sequence[str] | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    perturb: int = 0,
    seeds: Sequence[tuple[int, int]] | None = None,
) -> list[SkillRow]:
    """Run every (skill, layout, person) episode and sum up per skill.

    Args:
        scenario: the scenario.
        episode: the episode function (``run_episode``).
        layouts: layout seeds 0 .. layouts-1.
        people: person seeds 0 .. people-1.
        ood: out-of-distribution scenes.
        skills: the skills to run (default: every manipulation skill).
        progress: called (done, total, label) after each episode.
        perturb: the perturbation seed of every episode (:mod:`rhino_bt.sim.perturb`; 0: none).
        seeds: the (layout, person) seeds of each skill's episodes, in place of every layout
            with every person.

    Returns:
        One row per skill, in order.
    """
    names = list(skills) if skills is not None else manipulation_skills(scenario)
    pairs = list(seeds) if seeds is not None else [(lo, pe) for lo in range(layouts) for pe in range(people)]
    total = len(names) * len(pairs)
    done = 0
    rows = []
    for name in names:
        times: list[float] = []
        ok = early = 0
        for layout, person in pairs:
            result = episode(scenario, name, layout_seed=layout, person_seed=person, ood=ood, perturb=perturb)
            if result.success:
                ok += 1
                times.append(float(result.time_s))
            elif getattr(result, "signalled", False):
                early += 1
            done += 1
            if progress is not None:
                progress(done, total, name)
        mean = sum(times) / len(times) if times else None
        rows.append(SkillRow(name, len(pairs), ok, mean, early))
    return rows


def format_table(rows: Sequence[SkillRow], title: str = "") -> str:
    """The table: skill | success rate | mean time s | n."""
    width = max([len("skill"), *(len(r.skill) for r in rows)])
    lines = [title] if title else []
    lines.append(f"{'skill':<{width}} | success rate | mean time s |    n")
    lines.append(f"{'-' * width}-|--------------|-------------|-----")
    for r in rows:
        mean = "-" if r.mean_time_s is None or math.isnan(r.mean_time_s) else f"{r.mean_time_s:.1f}"
        lines.append(f"{r.skill:<{width}} | {100 * r.rate:11.1f}% | {mean:>11} | {r.n:4d}")
    n = sum(r.n for r in rows)
    ok = sum(r.successes for r in rows)
    if rows:
        lines.append(f"{'all':<{width}} | {100 * ok / n if n else 0.0:11.1f}% | {'':>11} | {n:4d}")
    return "\n".join(lines)


def default_json_path(scenario: str, ood: bool, perturb: int = 0) -> Path:
    """``runs/eval_experts_<scenario>[_ood][_pK].json``."""
    return Path("runs") / f"eval_experts_{scenario}{'_ood' if ood else ''}{f'_p{perturb}' if perturb else ''}.json"


def eval_experts_command(
    scenario_name: str,
    *,
    layouts: int = 40,
    people: int = 1,
    ood: bool = False,
    json_path: str | Path | None = None,
    episode: EpisodeFn | None = None,
    out: TextIO | None = None,
    err: TextIO | None = None,
    skills: Sequence[str] | None = None,
    perturb: int = 0,
    exact_perception: bool = False,
) -> int:
    """``rhino-bt eval experts``: run, print the table, save the JSON; returns 0.

    Args:
        scenario_name: ``dining`` or ``office`` (``scenarios/<name>.yaml``), or a YAML path.
        layouts: how many layout seeds.
        people: how many person seeds.
        ood: out-of-distribution scenes.
        json_path: where to save (default :func:`default_json_path`; with ``skills``, their names
            appended to its stem).
        episode: the episode function (default: the experts' ``run_episode``).
        out: where the table goes (stdout).
        err: where the progress bar goes (stderr; tqdm).
        skills: only these manipulation skills (default: all of the scenario's).
        perturb: the perturbation seed of every episode (:mod:`rhino_bt.sim.perturb`; 0: none).
        exact_perception: the experts' episodes perceive the person exactly (default: through
            the tracker's errors, :mod:`rhino_bt.sim.tracking`).

    Raises:
        RhinoError: when ``skills`` names a skill that is not a manipulation skill of the scenario,
            or ``scenario_name`` names no scenario (:func:`rhino_bt.eval.support.resolve_scenario`).
        SimUnsupported: when the simulation lacks the scenario's world, or an expert or a success
            check of a skill to evaluate.
    """
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    scenario = resolve_scenario(scenario_name)
    known = manipulation_skills(scenario)
    for name in skills or ():
        if name not in known:
            raise RhinoError(
                f"{scenario.source}: --skill {name!r} is not a manipulation skill here; {did_you_mean(name, known)}"
            )
    require_sim(scenario, "eval experts", episodes=skills or known)
    fn: EpisodeFn = episode if episode is not None else run_episode
    if exact_perception and episode is None:
        fn = functools.partial(run_episode, tracking=None)
    total = len(skills or known) * layouts * people
    with progress_bar(total, scenario.id, "episode", err) as progress:
        rows = evaluate(
            scenario,
            fn,
            layouts=layouts,
            people=people,
            ood=ood,
            skills=list(skills) if skills else None,
            progress=progress,
            perturb=perturb,
        )
    title = f"{scenario.id}{' (O.O.D.)' if ood else ''}: {layouts} layouts x {people} people"
    if perturb:
        title += f", perturbation seed {perturb}"
    if exact_perception:
        title += ", exact perception"
    print(format_table(rows, title), file=out)
    target = Path(json_path) if json_path is not None else default_json_path(scenario.id, ood, perturb)
    if json_path is None and skills:  # a partial table never overwrites the full one
        target = target.with_name(f"{target.stem}_{'_'.join(skills)}.json")
    target.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "scenario": scenario.id,
        "ood": ood,
        "layouts": layouts,
        "people": people,
        "perturb": perturb,
        "exact_perception": exact_perception,
        "skills": [r.as_dict() for r in rows],
    }
    target.write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
    print(f"saved: {target}", file=out)
    return 0
