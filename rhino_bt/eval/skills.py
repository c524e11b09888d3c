"""``rhino-bt eval skills``: the learned skills beside the experts, as the paper's manipulation table.

For each manipulation skill, ``layouts`` episodes of :func:`rhino_bt.eval.episode.run_episode`
on held-out seeds: layouts from ``layout_offset`` on (1000 and above by default: never recorded
for training) with the given people in turn (50 and above by default), in or out of
distribution. Each policy kind asked for (``learned``: the skill's ACT; ``experts``: the scripted
expert) runs the same episodes, and the table has per skill and kind:

- the success rate, by the simulation's success check (never the policy's own signal);
- the mean time of the successful episodes (s);
- for learned policies, the early stops: episodes the success head ended while the skill had
  not succeeded.

The JSON (default ``runs/eval_skills_<scenario>[_ood].json``) has ``scenario``, ``policies``
(the first kind) and ``skills`` (``{name: {"success", "mean_s", "early_stop", "n"}}``), and the
same under ``by_policies`` for every kind.
"""

from __future__ import annotations

import functools
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TextIO

from rhino_bt.datasets.format import TRAIN_LAYOUTS_BELOW, TRAIN_PEOPLE_BELOW
from rhino_bt.errors import RhinoError, did_you_mean
from rhino_bt.eval.episode import run_episode
from rhino_bt.eval.experts import EpisodeOutcome, SkillRow, evaluate, manipulation_skills
from rhino_bt.eval.support import progress_bar, require_sim, resolve_scenario

KINDS = ("learned", "experts")
"""The policy kinds a table compares."""


def held_out_seeds(layouts: int, layout_offset: int, people: Sequence[int]) -> list[tuple[int, int]]:
    """The (layout, person) seeds of each skill's episodes: ``layouts`` layouts from the offset,
    the people in turn."""
    return [(layout_offset + i, people[i % len(people)]) for i in range(layouts)]


def _row(row: SkillRow) -> dict[str, float | int | None]:
    return {"success": row.rate, "mean_s": row.mean_time_s, "early_stop": row.early_stop_rate, "n": row.n}


def format_comparison(tables: dict[str, list[SkillRow]], title: str) -> str:
    """skill | per kind: success, mean s (and early stops for learned) | the means over skills."""
    kinds = list(tables)
    names = [r.skill for r in tables[kinds[0]]]
    width = max([len("mean over skills"), *(len(n) for n in names)])
    head = f"{'skill':<{width}}"
    rule = "-" * width
    for kind in kinds:
        head += f" | {kind + ' success':>16} | {'mean s':>6}" + (" | early stop" if kind == "learned" else "")
        rule += "-|-" + "-" * 16 + "-|-" + "-" * 6 + ("-|-----------" if kind == "learned" else "")
    lines = [title, head, rule]

    def cells(row: SkillRow, kind: str) -> str:
        mean = "-" if row.mean_time_s is None or math.isnan(row.mean_time_s) else f"{row.mean_time_s:.1f}"
        out = f" | {100 * row.rate:15.1f}% | {mean:>6}"
        return out + (f" | {100 * row.early_stop_rate:10.1f}%" if kind == "learned" else "")

    for k, name in enumerate(names):
        lines.append(f"{name:<{width}}" + "".join(cells(tables[kind][k], kind) for kind in kinds))
    summary = f"{'mean over skills':<{width}}"
    for kind in kinds:
        rows = tables[kind]
        rate = sum(r.rate for r in rows) / len(rows) if rows else 0.0
        times = [r.mean_time_s for r in rows if r.mean_time_s is not None]
        mean = f"{sum(times) / len(times):.1f}" if times else "-"
        early = sum(r.early_stop_rate for r in rows) / len(rows) if rows else 0.0
        summary += f" | {100 * rate:15.1f}% | {mean:>6}" + (f" | {100 * early:10.1f}%" if kind == "learned" else "")
    lines.append(summary)
    return "\n".join(lines)


def eval_skills_command(
    scenario_name: str,
    *,
    policies: Sequence[str] = KINDS,
    layouts: int = 20,
    layout_offset: int = TRAIN_LAYOUTS_BELOW,
    people: Sequence[int] = tuple(range(TRAIN_PEOPLE_BELOW, TRAIN_PEOPLE_BELOW + 10)),
    ood: bool = False,
    skills: Sequence[str] | None = None,
    perturb: int = 1,
    json_path: str | Path | None = None,
    out: TextIO | None = None,
    err: TextIO | None = None,
    episode: Callable[..., EpisodeOutcome] | None = None,
) -> int:
    """``rhino-bt eval skills``: run, print the table, save the JSON; returns 0.

    Args:
        scenario_name: ``dining``, ``office`` or a scenario file.
        policies: the kinds to compare (:data:`KINDS`), the first one's in the JSON's ``skills``.
        layouts: episodes per skill.
        layout_offset: the first layout seed.
        people: the people's seeds, in turn.
        ood: out-of-distribution scenes.
        skills: only these manipulation skills (default: every one).
        perturb: the perturbation seed of every episode.
        json_path: where to save (default ``runs/eval_skills_<scenario>[_ood].json``).
        out: where the table goes (stdout).
        err: where the progress bar goes (stderr).
        episode: the episode function with a ``policies`` keyword (default :func:`run_episode`).

    Raises:
        RhinoError: for an unknown kind or skill, or no people.
    """
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    scenario = resolve_scenario(scenario_name)
    known = manipulation_skills(scenario)
    for name in skills or ():
        if name not in known:
            raise RhinoError(f"eval skills --skill {name}: not a manipulation skill of {scenario.id}"
                             f"{did_you_mean(name, known)}")
    for kind in policies:
        if kind not in KINDS:
            raise RhinoError(f"eval skills --policies {kind}: expected {' or '.join(KINDS)}")
    if not people:
        raise RhinoError("eval skills --people: give at least one person")
    names = list(skills) if skills else known
    require_sim(scenario, "eval skills", episodes=names)
    seeds = held_out_seeds(layouts, layout_offset, people)
    base: Callable[..., EpisodeOutcome] = episode if episode is not None else run_episode
    tables: dict[str, list[SkillRow]] = {}
    for kind in policies:
        fn = functools.partial(base, policies=kind)
        with progress_bar(len(names) * len(seeds), f"{scenario.id} {kind}", "episode", err) as progress:
            tables[kind] = evaluate(scenario, fn, ood=ood, skills=names, progress=progress, perturb=perturb,
                                    seeds=seeds)
    title = (f"{scenario.id}{' (O.O.D.)' if ood else ''}: {layouts} held-out layouts from {layout_offset}, "
             f"people {', '.join(str(p) for p in people)}, perturbation seed {perturb}")
    print(format_comparison(tables, title), file=out)
    target = Path(json_path) if json_path is not None else (
        Path("runs") / f"eval_skills_{scenario.id}{'_ood' if ood else ''}.json")
    if json_path is None and skills:  # a partial table never overwrites the full one
        target = target.with_name(f"{target.stem}_{'_'.join(skills)}.json")
    target.parent.mkdir(parents=True, exist_ok=True)
    by_kind = {kind: {r.skill: _row(r) for r in rows} for kind, rows in tables.items()}
    payload = {
        "scenario": scenario.id, "policies": policies[0], "skills": by_kind[policies[0]], "by_policies": by_kind,
        "ood": ood, "layouts": [s[0] for s in seeds], "people": list(people), "perturb": perturb,
    }
    target.write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
    print(f"saved: {target}", file=out)
    return 0
