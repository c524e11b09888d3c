"""``rhino-bt record motions``: the person's expressive gesture and the expert's reaction, for the
motion diffusion model.

The diffusion model of the paper denoises the robot's coming motion from the last 30 frames of
the person's and the robot's. An episode here is one expressive motion of the scenario (wave,
shake hands, cheers, ...):

- the world is brought to the motion's start (cheers: the can picked first) by the experts;
- the person starts the motion's gesture; for :data:`HISTORY_FRAMES` ticks the robot stays
  where it is (the history before the motion starts), then the motion skill runs alone in the
  one tick loop while the person goes on, for as long as the gesture is held (its seeded
  length) and until the robot's tree ends the motion (``stable_frames`` of another intention);
- every tick is kept (:class:`~rhino_bt.record.frames.FrameRecorder`): the perceived human
  features (their first 48, rotations and hand joints, are the motion features), the robot's
  joints and targets, the occupancy; ``motion_start`` (an attribute) is the first frame of
  the robot's motion.

Episode ``i`` of a recording with seed ``s`` draws its layout, person, perturbation and gesture
length from ``numpy.random.default_rng([s, motion, i])``: training seeds (people below 50, layouts
below 1000), or, for an evaluation set (``--eval``), the given held-out people in turn and
layouts from 1000.
"""

from __future__ import annotations

import sys
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from rhino_bt.backends.mujoco_sim import objects_in
from rhino_bt.datasets.format import EPISODES, TRAIN_LAYOUTS_BELOW, TRAIN_PEOPLE_BELOW, EpisodeMeta, write_episode
from rhino_bt.errors import RhinoError, did_you_mean
from rhino_bt.eval.episode import gesture_shown, prerequisites, run_skill, start_motion
from rhino_bt.eval.rig import build_rig
from rhino_bt.eval.support import require_sim, resolve_scenario, scenario_path
from rhino_bt.occupancy import initial_state
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.record.frames import FrameRecorder, occupancy_values
from rhino_bt.record.runner import TaskWorker, new_manifest, record_tasks
from rhino_bt.scenario import IntentionEvent, Scenario, motion_intentions
from rhino_bt.signals import Command
from rhino_bt.sim.perception import SCENARIO_OBJECTS
from rhino_bt.sim.success import SkillStart

HISTORY_FRAMES = 30
"""Frames of the person's gesture before the robot's motion starts (the model's history)."""
GESTURE_S = (3.0, 7.0)
"""How long the person holds the gesture (s)."""


@dataclass(frozen=True)
class MotionTask:
    """One episode of one motion (its seeds drawn: :func:`motion_tasks`)."""

    scenario: str
    motion: str
    gesture: str
    index: int
    layout: int
    person: int
    perturb: int
    gesture_s: float

    def paths(self) -> tuple[str, ...]:
        """The file it writes."""
        return (f"{EPISODES}/{self.motion}/ep_{self.index:06d}.h5",)


def motion_tasks(scenario: Scenario, shown: str, motions: Sequence[str], episodes: int, seed: int,
                 people: Sequence[int] | None = None) -> list[MotionTask]:
    """``episodes`` of each motion, each with its own seeds (module docstring).

    Args:
        scenario: the scenario.
        shown: its name as the user gave it (the workers load it again).
        motions: the motion skills.
        episodes: episodes per motion.
        seed: the recording's seed.
        people: an evaluation set's people (50 and above), taken in turn; layouts then start at
            1000. None: a training set (people and layouts drawn below the evaluation's).

    Returns:
        The tasks, motion by motion.
    """
    gestures = motion_intentions(scenario)
    tasks = []
    for motion in motions:
        for i in range(episodes):
            rng = np.random.default_rng([seed, zlib.crc32(motion.encode()), i])
            layout = int(rng.integers(0, TRAIN_LAYOUTS_BELOW))
            person = int(rng.integers(0, TRAIN_PEOPLE_BELOW))
            if people:
                layout, person = TRAIN_LAYOUTS_BELOW + layout, int(people[i % len(people)])
            tasks.append(MotionTask(
                shown, motion, gestures[motion], i, layout, person, int(rng.integers(1, 1 << 16)),
                round(float(rng.uniform(*GESTURE_S)), 3),
            ))
    return tasks


def record_motion_task(task: MotionTask, directory: str) -> tuple[str, ...]:
    """Record one motion episode into ``directory`` (a worker process's work)."""
    scenario = resolve_scenario(task.scenario)
    rig = build_rig(scenario, layout=task.layout, person=task.person, perturb=task.perturb, holding={})
    prepared, _ = start_motion(rig, task.motion, task.gesture_s)
    state = initial_state(scenario)
    for name in prerequisites(scenario, task.motion):
        state = state.apply(scenario.skills[name].transition)
    recorder = FrameRecorder(scenario, objects_in(rig.world, SCENARIO_OBJECTS.get(scenario.world, ())))
    start = SkillStart.capture(rig.world)
    backend = rig.backend
    still = Command(backend.read(backend.t).robot.q.copy(), source="history")
    for _ in range(HISTORY_FRAMES):  # the gesture begins; the robot has not reacted yet
        obs = backend.read(backend.t)
        command = rig.command_filter.apply(still, obs.robot.q, backend.t)
        recorder.add(backend.t, obs, command, state.as_dict())
        backend.write(command)
    # the robot perceives the gesture (the oracle) for as long as the person still shows it
    oracle = gesture_shown(scenario, task.gesture, max(0.5, task.gesture_s - HISTORY_FRAMES * scenario.period_s))
    outcome = run_skill(rig, task.motion, observers=[recorder], source=oracle)
    from_sim = bool(SKILLS[task.motion].success(rig.world, start))
    meta = EpisodeMeta(
        kind="motion", scenario=scenario.id, index=task.index, layout=task.layout, person=task.person, ood=False,
        perturb=task.perturb, fps=float(scenario.rate_hz), frames=len(recorder), skill=task.motion,
        outcome="success" if prepared and from_sim else "failed", success=prepared and from_sim,
        joint_names=tuple(rig.profile.joint_names), occupancy_variables=scenario.variables,
        occupancy_values=occupancy_values(scenario),
        extra={"gesture": task.gesture, "gesture_s": task.gesture_s, "motion_start": HISTORY_FRAMES,
               "prepared": prepared, "time_s": outcome.time_s},
    )
    arrays = recorder.arrays(rig.profile.n_joints)
    rig.backend.close()
    path = task.paths()[0]
    write_episode(Path(directory) / path, meta, arrays)
    return (path,)


def record_motions_command(
    scenario_name: str,
    *,
    motions: Sequence[str] | None,
    episodes: int,
    seed: int,
    out: Path,
    jobs: int = 1,
    people: Sequence[int] | None = None,
    stream: TextIO | None = None,
) -> int:
    """``rhino-bt record motions``: ``episodes`` of every (or each named) motion into ``out``.

    Args:
        people: record an evaluation set of these held-out people (see :func:`motion_tasks`).

    Raises:
        rhino_bt.errors.RhinoError: for a name that is not a motion of the scenario, a
            simulation that lacks one, a training person in an evaluation set, or a directory
            recorded with other arguments.
    """
    scenario = resolve_scenario(scenario_name)
    gestures = motion_intentions(scenario)
    names = list(motions) if motions else list(gestures)
    for name in names:
        if name not in gestures:
            raise RhinoError(f"record motions --skill {name}: not a motion of {scenario.id} "
                             f"({did_you_mean(name, list(gestures))})")
    require_sim(scenario, "record motions", experts=True, timeline=[IntentionEvent(0.0, gestures[n]) for n in names])
    below = [p for p in people or () if p < TRAIN_PEOPLE_BELOW]
    if below:
        raise RhinoError(f"record motions --eval --people: {below[0]} is below {TRAIN_PEOPLE_BELOW}; an evaluation "
                         f"set uses held-out people only (give --people {TRAIN_PEOPLE_BELOW}-{TRAIN_PEOPLE_BELOW + 9})")
    tasks = motion_tasks(scenario, str(scenario_name), names, episodes, seed, people)
    command: dict[str, object] = {"what": "motions", "purpose": "evaluation" if people else "training",
                                  "scenario": str(scenario_name), "motions": names, "episodes": episodes, "seed": seed}
    if people:
        command["people"] = list(people)
    manifest = new_manifest("motions", scenario_path(scenario_name), str(scenario_name), command)
    worker = TaskWorker(record_motion_task, out)
    done = record_tasks(out, manifest, tasks, worker, jobs=jobs, desc=f"{scenario.id} motions", out=stream)
    print(f"{out}: {len(done.files)} episodes, {sum(f.frames for f in done.files)} frames", file=sys.stdout)
    return 0
