"""``rhino-bt record skills``: expert demonstrations of the manipulation skills, for ACT.

Each episode is one skill from its start state, on its own seeded layout, person and
perturbation, in or out of distribution:

- the world is brought to the skill's start through the physics (its prerequisite skills run
  by their experts, unrecorded: :func:`rhino_bt.eval.episode.prepare_start`);
- the head camera's views switch on, the human plays the skill's part, and the skill runs alone
  in the one tick loop (safety guard, command filter) while :class:`~rhino_bt.record.frames.FrameRecorder`
  keeps every tick;
- a share of the episodes (``interrupt_share``; the paper studies 1, 10 and 20 %) is
  interrupted part-way, at 20 to 80 % of the skill's nominal duration, as when the person
  changes their mind: the forward episode ends there (outcome ``interrupted``), and when the
  skill has a reverse skill, the reverse runs from that very state and is recorded as an episode
  of the reverse (``reverse_of``), the demonstrations that teach a reverse to start from anywhere.

Every episode is written, whatever its outcome: a failed or timed-out demonstration is kept
and marked (``outcome``, ``success``, ``check_held``), never dropped, and so is a start that
could not be reached (``no_start``, no frames).

The success label (``success``) marks what the simulation's success check confirms, never a
count of frames before the end:

- a successful episode goes on for :data:`DONE_FRAMES` ticks after the skill's end (the paper's
  25 last frames), the robot holding its last target: the done state, as the person teaching
  the paper's robot held it before stopping the recording;
- the label is 1 on every frame at which the skill's success check holds (those frames, and any
  before the end where it already held), 0 elsewhere and in every unsuccessful episode. The
  check holds from the tick the skill ends (a pick: the can 3 cm up, at the palm). A label on
  the last 25 frames before the end, as at first, fell on the fingers closing at the can, and
  the learned success head ended pick_can with the open hand at the can, before any grasp.

Episode ``i`` of a recording with seed ``s`` draws its seeds from ``numpy.random.default_rng([s,
skill, i])``: layouts below 1000 and people below 50, the training seeds
(:mod:`rhino_bt.datasets.format`).
"""

from __future__ import annotations

import sys
import zlib
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from rhino_bt.backends.mujoco_sim import objects_in
from rhino_bt.datasets.format import EPISODES, TRAIN_LAYOUTS_BELOW, TRAIN_PEOPLE_BELOW, EpisodeMeta, write_episode
from rhino_bt.errors import RhinoError, did_you_mean
from rhino_bt.eval.episode import prepare_start, run_skill, start_skill
from rhino_bt.eval.rig import SimRig, build_rig
from rhino_bt.eval.support import require_sim, resolve_scenario, scenario_path
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.record.frames import FrameRecorder, occupancy_values
from rhino_bt.record.runner import TaskWorker, new_manifest, record_tasks
from rhino_bt.runtime.loop import TickFrame
from rhino_bt.scenario import Scenario, SkillKind, SkillResult
from rhino_bt.signals import CameraSpec, Command
from rhino_bt.sim.perception import SCENARIO_OBJECTS
from rhino_bt.sim.success import SkillStart

DEFAULT_VIEWS = (CameraSpec(),)
"""The views recorded by default: the head camera's robot-object region at 120 x 160, colour."""
INTERRUPT_AT = (0.2, 0.8)
"""When an interrupted episode is cut: this range of the skill's nominal duration."""
DONE_FRAMES = 25
"""Ticks a successful episode goes on after its end, the robot holding its last target (module docstring)."""


@dataclass(frozen=True)
class SkillTask:
    """One episode of a skill recording (its seeds drawn: :func:`skill_tasks`)."""

    scenario: str
    skill: str
    index: int
    layout: int
    person: int
    ood: bool
    perturb: int
    interrupt_at_s: float
    """When to interrupt the skill (s after its start), or -1 for a whole episode."""
    reverse: str
    """The reverse skill recorded after the interruption, or ""."""
    views: tuple[CameraSpec, ...]

    def paths(self) -> tuple[str, ...]:
        """The episode file, and the reverse's after an interruption."""
        first = f"{EPISODES}/{self.skill}/ep_{self.index:06d}.h5"
        if self.interrupt_at_s >= 0 and self.reverse:
            return first, f"{EPISODES}/{self.reverse}/ep_{self.index:06d}_after_{self.skill}.h5"
        return (first,)


def skill_tasks(
    scenario: Scenario,
    shown: str,
    skills: Sequence[str],
    episodes: int,
    seed: int,
    *,
    ood_share: float,
    interrupt_share: float,
    perturb: bool,
    views: Sequence[CameraSpec],
) -> list[SkillTask]:
    """The tasks of a recording: ``episodes`` per skill, each with its own seeds (module docstring)."""
    tasks = []
    for skill in skills:
        spec = scenario.skills[skill]
        reverse = spec.reverse if spec.reverse is not None and spec.reverse in SKILLS else ""
        for i in range(episodes):
            rng = np.random.default_rng([seed, zlib.crc32(skill.encode()), i])
            layout = int(rng.integers(0, TRAIN_LAYOUTS_BELOW))
            person = int(rng.integers(0, TRAIN_PEOPLE_BELOW))
            ood = bool(rng.random() < ood_share)
            perturbation = int(rng.integers(1, 1 << 16)) if perturb else 0
            cut = rng.random() < interrupt_share
            at = float(rng.uniform(*INTERRUPT_AT)) * (spec.nominal_s or 5.0)
            tasks.append(SkillTask(shown, skill, i, layout, person, ood, perturbation, at if cut else -1.0,
                                   reverse if cut else "", tuple(views)))
    return tasks


def _meta(task: SkillTask, rig: SimRig, skill: str, frames: int, **kw: object) -> EpisodeMeta:
    sc = rig.scenario
    return EpisodeMeta(
        kind="skill", scenario=sc.id, index=task.index, layout=task.layout, person=task.person, ood=task.ood,
        perturb=task.perturb, fps=float(sc.rate_hz), frames=frames, skill=skill,
        joint_names=tuple(rig.profile.joint_names), occupancy_variables=sc.variables,
        occupancy_values=occupancy_values(sc), views={v.name: asdict(v) for v in task.views}, **kw,  # type: ignore[arg-type]
    )


def _run_and_write(
    rig: SimRig, task: SkillTask, skill: str, path: Path, *, max_s: float | None, reverse_of: str = ""
) -> None:
    """Run ``skill`` on ``rig`` from here, record it, write it to ``path``."""
    objects = objects_in(rig.world, SCENARIO_OBJECTS.get(rig.scenario.world, ()))
    recorder = FrameRecorder(rig.scenario, objects)
    offerable = sorted(rig.world.objects)
    offers: list[int] = []
    checks: list[bool] = []
    record = SKILLS[skill]
    last: list[TickFrame] = []

    def note(frame: TickFrame | None) -> None:
        # the expert's "held out" signal to the simulated person (World.offer): a replay says it again
        offers.append(next((i for i, name in enumerate(offerable) if rig.world.offered_now(name)), -1))
        checks.append(bool(record.success(rig.world, start)))
        if frame is not None:
            last[:] = [frame]

    start_skill(rig, skill)
    start = SkillStart.capture(rig.world)
    outcome = run_skill(rig, skill, max_s=max_s, observers=[recorder, note])
    check_held = bool(record.success(rig.world, start))
    result = outcome.run.result if outcome.run is not None else None
    if max_s is not None and result is None:
        word = "interrupted"
    elif outcome.success:
        word = "success"
    elif result is SkillResult.TIMEOUT or result is None:
        word = "timeout"
    else:
        word = "failed"
    if word == "success" and last:
        backend = rig.backend
        done = Command(np.asarray(last[0].command.q).copy(), source=skill)
        occupancy = last[0].tree.planner.occupancy.as_dict()
        for _ in range(DONE_FRAMES):  # the done state, held (module docstring)
            obs = backend.read(backend.t)
            command = rig.command_filter.apply(done, obs.robot.q, backend.t)
            recorder.add(backend.t, obs, command, occupancy)
            note(None)
            backend.write(command)
    arrays = recorder.arrays(rig.profile.n_joints)
    label = np.array(checks, np.uint8) if word == "success" else np.zeros(len(recorder), np.uint8)
    arrays["success"] = label
    arrays["offer"] = np.array(offers, np.int8)
    meta = _meta(
        task, rig, skill, len(recorder), outcome=word, success=word == "success",
        interrupted_at_s=task.interrupt_at_s if word == "interrupted" else -1.0, reverse_of=reverse_of,
        extra={"check_held": check_held, "time_s": outcome.time_s, "progress": round(outcome.progress, 4),
               "offer_objects": offerable},
    )
    write_episode(path, meta, arrays)


def record_skill_task(task: SkillTask, directory: str) -> tuple[str, ...]:
    """Record one task's episodes into ``directory`` (a worker process's work).

    Returns:
        The paths written, relative to ``directory``.
    """
    out = Path(directory)
    scenario = resolve_scenario(task.scenario)
    rig = build_rig(scenario, layout=task.layout, person=task.person, ood=task.ood, perturb=task.perturb,
                    holding={})
    paths = task.paths()
    try:
        if not prepare_start(rig, task.skill):
            arrays = FrameRecorder(scenario, ()).arrays(rig.profile.n_joints)
            arrays["success"] = np.zeros(0, np.uint8)
            arrays["offer"] = np.zeros(0, np.int8)
            write_episode(out / paths[0], _meta(task, rig, task.skill, 0, outcome="no_start"), arrays)
            # the reverse never runs: an empty episode keeps the task's files complete
            for p in paths[1:]:
                write_episode(out / p, _meta(task, rig, task.reverse, 0, outcome="no_start",
                                             reverse_of=task.skill), arrays)
            return paths
        rig.backend.set_cameras(task.views)
        cut = task.interrupt_at_s if task.interrupt_at_s >= 0 else None
        _run_and_write(rig, task, task.skill, out / paths[0], max_s=cut)
        if len(paths) > 1:
            rig.play()  # the skill's human part is over; the reverse brings its own
            _run_and_write(rig, task, task.reverse, out / paths[1], max_s=None, reverse_of=task.skill)
    finally:
        rig.backend.close()
    return paths


def manipulation_skills(scenario: Scenario) -> list[str]:
    """The scenario's manipulation skills the simulation can demonstrate, in declaration order."""
    return [n for n, s in scenario.skills.items() if s.kind is SkillKind.MANIPULATION and n in SKILLS]


def record_skills_command(
    scenario_name: str,
    *,
    skills: Sequence[str] | None,
    episodes: int,
    seed: int,
    out: Path,
    jobs: int = 1,
    ood_share: float = 0.2,
    interrupt_share: float = 0.1,
    perturb: bool = True,
    depth: bool = False,
    stream: TextIO | None = None,
) -> int:
    """``rhino-bt record skills``: the episodes of every (or each named) skill into ``out``.

    Returns:
        0 (a failed demonstration is data, not an error).

    Raises:
        rhino_bt.errors.RhinoError: for an unknown skill or scenario, a simulation that lacks
            the skill, or a directory recorded with other arguments.
    """
    scenario = resolve_scenario(scenario_name)
    names = list(skills) if skills else manipulation_skills(scenario)
    unknown = [n for n in names if n not in scenario.skills or scenario.skills[n].kind is not SkillKind.MANIPULATION]
    if unknown:
        raise RhinoError(
            f"record skills --skill {unknown[0]}: not a manipulation skill of {scenario.id} "
            f"({did_you_mean(unknown[0], manipulation_skills(scenario))})"
        )
    require_sim(scenario, "record skills", experts=True, episodes=names)
    views = (CameraSpec(depth=depth),)
    tasks = skill_tasks(scenario, str(scenario_name), names, episodes, seed, ood_share=ood_share,
                        interrupt_share=interrupt_share, perturb=perturb, views=views)
    command = {
        "what": "skills", "purpose": "training", "scenario": str(scenario_name), "skills": names,
        "episodes": episodes, "seed": seed,
        "ood_share": ood_share, "interrupt_share": interrupt_share, "perturb": perturb, "depth": depth,
    }
    manifest = new_manifest("skills", scenario_path(scenario_name), str(scenario_name), command)
    worker = TaskWorker(record_skill_task, out)
    done = record_tasks(out, manifest, tasks, worker, jobs=jobs, desc=f"{scenario.id} skills", out=stream)
    outcomes: dict[str, int] = {}
    for f in done.files:
        outcomes[f.outcome] = outcomes.get(f.outcome, 0) + 1
    print(f"{out}: {len(done.files)} episodes ({', '.join(f'{n} {w}' for w, n in sorted(outcomes.items()))}); "
          f"{sum(f.frames for f in done.files)} frames", file=sys.stdout)
    return 0
