"""``rhino-bt eval demos``: a demo script's ``--check`` over layouts, people and perturbation seeds.

One whole run (:func:`rhino_bt.eval.rig.run_sim`, the scripted experts) per
(layout, person, perturbation seed), each checked against the script's ``expect`` block. A whole
run is where an expert's luck shows: every skill starts from what the ones before left behind,
so a run that passes on one trajectory and fails on a neighbouring one is a fragile expert, and
the pass rate over seeds is the figure that holds on another machine (docs/sim.md,
"Perturbations"). The runs are independent: ``jobs`` worker processes share them out. Each run's
verdict and the checks that failed are printed as it ends and saved as JSON (default
``runs/eval_demos_<script>[_ood].json``).
"""

from __future__ import annotations

import json
import multiprocessing
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TextIO

from tqdm import tqdm

from rhino_bt.dsl import load_script
from rhino_bt.errors import RhinoError
from rhino_bt.eval.rig import SimOptions, run_sim
from rhino_bt.eval.support import progress_bar, require_sim
from rhino_bt.intent.source import default_intention


@dataclass(frozen=True)
class DemoRun:
    """One whole run's verdict.

    Args:
        layout: the table layout's seed.
        person: the simulated person's seed.
        perturb: the perturbation seed.
        ood: whether the scene was out of distribution.
        passed: whether the expect block held.
        problems: what did not hold (the ``--check`` lines).
        wall_s: how long the run took (s, wall clock).
        paused_ticks: ticks the safety guard held the robot (to set the runs with learned
            motions beside the experts').
    """

    layout: int
    person: int
    perturb: int
    ood: bool
    passed: bool
    problems: tuple[str, ...]
    wall_s: float
    paused_ticks: int = 0

    def label(self) -> str:
        """``layout L person P perturb K`` (``ood`` appended)."""
        return f"layout {self.layout} person {self.person} perturb {self.perturb}{' ood' if self.ood else ''}"


def run_demo(
    script_path: str, layout: int, person: int, perturb: int, ood: bool, exact: bool = False,
    intention: str | None = None, motions: str = "experts",
) -> DemoRun:
    """One whole run of the script in the simulation, checked.

    Args:
        script_path: the demo script (it must have an ``expect`` block).
        layout: the table layout's seed.
        person: the simulated person's seed.
        perturb: the perturbation seed (0: none).
        ood: the out-of-distribution scene.
        exact: perceive the person exactly (no tracker errors).
        intention: ``oracle``, ``learned``, or None for the scenario's default
            (:func:`rhino_bt.intent.source.default_intention`).
        motions: the motion skills' policies, ``experts`` or ``learned`` (the motion diffusion
            model).

    Returns:
        The verdict.
    """
    script = load_script(script_path)
    assert script.expect is not None  # eval_demos_command checks it before any run
    start = time.monotonic()
    options = SimOptions(layout=layout, person=person, ood=ood, perturb=perturb, exact_perception=exact,
                         intention=intention, motions=motions)
    summary = run_sim(script, options=options)
    problems = tuple(summary.check(script.expect))
    return DemoRun(layout, person, perturb, ood, not problems, problems, round(time.monotonic() - start, 1),
                   summary.paused_ticks)


def _run(args: tuple[str, int, int, int, bool, bool, str | None, str]) -> DemoRun:
    return run_demo(*args)


def run_grid(
    script_path: str, layouts: Sequence[int], people: Sequence[int], perturbs: Sequence[int], ood: bool, jobs: int,
    exact: bool = False, intention: str | None = None, motions: str = "experts",
) -> Iterator[DemoRun]:
    """Every (layout, person, perturbation seed) run, in ``jobs`` processes, yielded as each ends.

    Args:
        script_path: the demo script.
        layouts: layout seeds.
        people: person seeds.
        perturbs: perturbation seeds.
        ood: the out-of-distribution scene.
        jobs: worker processes (1: in this process).
        exact: perceive the person exactly (no tracker errors).
        intention: where intentions come from (:func:`run_demo`).
        motions: the motion skills' policies (:func:`run_demo`).

    Yields:
        Each run's verdict, in the order they end.
    """
    tasks = [(script_path, lay, per, k, ood, exact, intention, motions)
             for k in perturbs for lay in layouts for per in people]
    if jobs <= 1:
        yield from map(_run, tasks)
        return
    with multiprocessing.get_context("spawn").Pool(jobs) as pool:
        yield from pool.imap_unordered(_run, tasks)


def brief(problems: Sequence[str], most: int = 2, width: int = 100) -> str:
    """The first ``most`` failed checks, each cut to ``width`` characters: a skill's result or
    the final state first, the skills list (long, and a consequence of the others) last."""
    ordered = sorted(problems, key=lambda p: p.startswith("skills:"))
    return "; ".join(p if len(p) <= width else p[: width - 3] + "..." for p in ordered[:most])


def default_json_path(script_path: str | Path, ood: bool) -> Path:
    """``runs/eval_demos_<script>[_ood].json``."""
    return Path("runs") / f"eval_demos_{Path(script_path).stem}{'_ood' if ood else ''}.json"


def eval_demos_command(
    script_path: str | Path,
    *,
    layouts: int = 3,
    people: Sequence[int] = (0, 1, 2),
    perturbs: Sequence[int] = (1, 2, 3, 4, 5),
    ood: bool = False,
    jobs: int = 1,
    json_path: str | Path | None = None,
    out: TextIO | None = None,
    err: TextIO | None = None,
    exact_perception: bool = False,
    intention: str | None = None,
    motions: str = "experts",
) -> int:
    """``rhino-bt eval demos``: run the grid, print each verdict and the pass rate, save the JSON; returns 0.

    Args:
        script_path: the demo script.
        layouts: layout seeds 0 .. layouts-1.
        people: the person seeds.
        perturbs: the perturbation seeds.
        ood: the out-of-distribution scene.
        jobs: worker processes.
        json_path: where to save (default :func:`default_json_path`).
        out: where the verdicts go (stdout).
        err: where the progress bar goes (stderr).
        exact_perception: perceive the person exactly (default: through the tracker's errors).
        intention: ``oracle``, ``learned``, or None for the scenario's default.
        motions: the motion skills' policies: ``experts`` or ``learned``.

    Raises:
        RhinoError: when the script has no ``expect`` block to check.
    """
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    script = load_script(str(script_path))
    if script.expect is None:
        raise RhinoError(f"{script_path}: eval demos checks the script's expect block, and it has none")
    require_sim(script.scenario, "eval demos", source=str(script_path), timeline=script.timeline, experts=True)
    kind = intention or default_intention(script.scenario)
    total = layouts * len(people) * len(perturbs)
    runs: list[DemoRun] = []
    with progress_bar(total, script.scenario.id, "run", err) as progress:
        grid = run_grid(str(script_path), range(layouts), list(people), list(perturbs), ood, jobs, exact_perception,
                        kind, motions)
        for run in grid:
            runs.append(run)
            verdict = "pass" if run.passed else "FAIL: " + brief(run.problems)
            held = f"  held {run.paused_ticks} ticks" if run.paused_ticks else ""
            tqdm.write(f"{run.label():<36} {run.wall_s:6.1f} s  {verdict}{held}", file=out)
            progress(len(runs), total, f"{sum(r.passed for r in runs)} passed")
    runs.sort(key=lambda r: (r.perturb, r.layout, r.person))
    passed = sum(r.passed for r in runs)
    how = (" (O.O.D.)" if ood else "") + (", exact perception" if exact_perception else "") + f", {kind} intention"
    how += ", learned motions" if motions == "learned" else ""
    print(f"{script.scenario.id}{how}: {passed} of {total} runs pass --check", file=out)
    target = Path(json_path) if json_path is not None else default_json_path(script_path, ood)
    target.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "script": str(script_path),
        "ood": ood,
        "layouts": layouts,
        "people": list(people),
        "intention": kind,
        "motions": motions,
        "perturbs": list(perturbs),
        "exact_perception": exact_perception,
        "passed": passed,
        "runs": [asdict(r) for r in runs],
    }
    target.write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
    print(f"saved: {target}", file=out)
    return 0
