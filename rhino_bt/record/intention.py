"""``rhino-bt record intention``: the simulated people show every intention, labelled per frame.

The intention transformer learns from what the robot perceives of a person (the 67 features of
:mod:`rhino_bt.sim.perception`, through the tracker's errors of :mod:`rhino_bt.sim.tracking`)
and the robot's occupancy. This recorder makes that data:

- each file is one minute of one person (``episodes/person_PP/part_MMM.h5``) at one seeded
  layout, perturbation and in or out of distribution;
- the minute is a chain of *segments*: the person, at rest, shows one to three intentions of
  the scenario (idle included) one after the other, some back to back (transitions), some
  held only 0.3 to 1 s (partial gestures), with idle gaps between; a gesture that hands
  something over (``handing_plate``) is shown with that object in the hand, put back where it
  was at the segment's end;
- a quarter of the segments start with something that is *not* an intention, labelled idle, as the
  person does it in the whole runs: a hand reaching toward the robot (``hand_near``, as when
  taking what the robot holds out), a disturbance of the world's (reaching for the can, a hand
  on the paper), or perception lost for a moment;
- 30 % of the segments are shown holding one or two of the things the robot hands over (the
  tissue, the plate, the cap, the book), as the person does after taking them;
- the robot's occupancy is drawn per segment from the states the scenario can reach, and the
  person holds what it says they have (office: the cap while ``cap: human``, in the left hand,
  as a run starts with it); a handing gesture of such an object is shown empty-handed otherwise;
- the robot's head, whose camera the human details are measured in (the hand-object IoU), looks
  where it looks in runs: at its idle pose in some segments, turned anywhere in its range in
  the others, and turning from one look to the next within a segment. A model that only saw
  the idle look read a person at rest into a handing gesture once the robot's head came up to
  the person's face (take_photo): their hands below the image gave IoUs of 0 it had never seen;
- the label of each frame is the gesture the simulated person shows at that frame (the human
  model's own ``shown_intention``), never anything derived from the perceived features.

No physics runs: the person and the robot's head are posed kinematically, the robot's arms
stand at their idle pose, so a core records well over a thousand frames a second.
"""

from __future__ import annotations

import sys
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from rhino_bt.backends.mujoco_sim import objects_in
from rhino_bt.datasets.format import EPISODES, TRAIN_LAYOUTS_BELOW, TRAIN_PEOPLE_BELOW, EpisodeMeta, write_episode
from rhino_bt.errors import RhinoError
from rhino_bt.eval.rig import SimRig, build_rig
from rhino_bt.eval.support import require_sim, resolve_scenario, scenario_path
from rhino_bt.occupancy import reachable_states
from rhino_bt.policies.experts import grip_offset
from rhino_bt.policies.experts.base import IK_SEEDS, IK_TOL_M
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.record.frames import human_row, occupancy_row, occupancy_values
from rhino_bt.record.runner import TaskWorker, new_manifest, record_tasks
from rhino_bt.robots.ik import solve_reach
from rhino_bt.scenario import (
    IDLE,
    DisturbEvent,
    HandNearEvent,
    IntentionEvent,
    PerceptionLostEvent,
    Scenario,
    TimelineEvent,
)
from rhino_bt.sim.perception import FEATURE_DIM, SCENARIO_OBJECTS
from rhino_bt.worlds import WORLDS

PART_S = 60.0
"""The length of one file (s)."""
HOLD_S = (1.5, 4.0)
"""How long a whole gesture is held (s)."""
PARTIAL_S = (0.3, 1.0)
"""How long a partial gesture is held (s)."""
PARTIAL_SHARE = 0.25
"""The share of gestures shown only partly."""
GAP_S = (0.2, 1.5)
"""An idle gap between two gestures (s)."""
DIRECT_SHARE = 0.3
"""The share of gestures that follow the previous one with no idle between (transitions)."""
LEAD_S = 0.5
"""Idle at the start and the end of each segment (s)."""
ACTIVITY_SHARE = 0.25
"""The share of segments that start with an activity that is not an intention (labelled idle)."""
ACTIVITY_S = (0.5, 2.5)
"""How long such an activity lasts (s); a disturbance's reach comes on top."""
HOLDING_SHARE = 0.3
"""The share of segments shown with one or two handed-over objects in hand."""
IDLE_LOOK_SHARE = 0.4
"""The share of segments whose robot head ends at its idle look (the others: a random look)."""
HEAD_TURN_S = (0.3, 1.0)
"""How long the robot's head takes to turn from one look to the next (s)."""
CARRIED_SHARE = 0.5
"""The share of segments in which a robot arm that holds something is over the table, not at rest."""
CARRY_TRIES = 5
"""Draws of :data:`CARRY_BOX` before a holding arm stays at rest (a point the arm cannot reach)."""
CARRY_BOX = ((0.1, 0.45), (-0.1, 0.15), (0.0, 0.2))
"""Where a skill leaves the holding palm, pelvis frame (m): x forward, y toward the body's middle
from the rest palm's, z up (a stamp held after stamping, over the table at about (0.38, 0.17 up))."""


@dataclass(frozen=True)
class HeadLooks:
    """The robot head's path through one segment: from ``start`` to ``end`` (yaw, pitch; rad),
    turning smoothly over ``turn_s`` from ``at_s`` on (seconds from the segment's start)."""

    start: np.ndarray
    end: np.ndarray
    at_s: float
    turn_s: float

    @classmethod
    def draw(
        cls, rng: np.random.Generator, start: np.ndarray, idle: np.ndarray, lower: np.ndarray,
        upper: np.ndarray, length: float,
    ) -> HeadLooks:
        """The next segment's looks, from where the head is (``start``).

        Args:
            rng: the recording's generator.
            start: the head now.
            idle: the head of the robot's idle pose.
            lower, upper: the head joints' range.
            length: the segment's length (s).
        """
        end = idle if rng.random() < IDLE_LOOK_SHARE else rng.uniform(lower, upper)
        return cls(start, np.asarray(end, float), float(rng.uniform(0.0, length)), float(rng.uniform(*HEAD_TURN_S)))

    def at(self, t: float) -> np.ndarray:
        """The head ``t`` s into the segment."""
        w = float(np.clip((t - self.at_s) / self.turn_s, 0.0, 1.0))
        w = w * w * (3.0 - 2.0 * w)
        out: np.ndarray = self.start + w * (self.end - self.start)
        return out


def offered_objects(scenario: Scenario) -> dict[str, dict[str, str]]:
    """The intentions shown with an object in hand, and what is held (object -> hand): from the
    human parts of the skills the simulation registers (``handing_plate``: the plate, left)."""
    out: dict[str, dict[str, str]] = {}
    for record in SKILLS.values():
        part = record.human
        if part is None or not part.holding:
            continue
        for event in part.timeline():
            if isinstance(event, IntentionEvent) and event.intention in scenario.intentions:
                out[event.intention] = dict(part.holding)
    return out


@dataclass(frozen=True)
class IntentionTask:
    """One minute of one person (its seeds drawn from the recording's seed)."""

    scenario: str
    person: int
    part: int
    seed: int
    ood_share: float
    evaluation: bool

    def paths(self) -> tuple[str, ...]:
        """The file it writes."""
        return (f"{EPISODES}/person_{self.person:02d}/part_{self.part:03d}.h5",)


@dataclass(frozen=True)
class Activities:
    """What a scenario's person does besides intentions (module docstring).

    Args:
        takes: the objects the robot hands over (the person may hold one).
        disturbances: the world's disturbance kinds.
    """

    takes: tuple[str, ...]
    disturbances: tuple[str, ...]

    @classmethod
    def of(cls, scenario: Scenario) -> Activities:
        """The activities of the scenario's world."""
        world = WORLDS.get(scenario.world)
        return cls(tuple(world.takes) if world else (), tuple(world.disturbances) if world else ())


def _activity(rng: np.random.Generator, activities: Activities, t: float) -> tuple[TimelineEvent, float]:
    """One activity that is not an intention, at ``t``: (its event, when it is over)."""
    length = float(rng.uniform(*ACTIVITY_S))
    kinds = ["near", "lost"] + (["disturb"] if activities.disturbances else [])
    kind = kinds[int(rng.integers(len(kinds)))]
    if kind == "near":
        return HandNearEvent(t, length), t + length + 0.6
    if kind == "lost":
        return PerceptionLostEvent(t, min(length, 1.0)), t + min(length, 1.0)
    disturbance = activities.disturbances[int(rng.integers(len(activities.disturbances)))]
    return DisturbEvent(t, disturbance, hold_s=length), t + length + 2.5


def segment(
    rng: np.random.Generator, intentions: Sequence[str], offered: Mapping[str, Mapping[str, str]],
    activities: Activities = Activities((), ()), held: Mapping[str, str] | None = None,
    bound: frozenset[str] = frozenset(),
) -> tuple[list[TimelineEvent], dict[str, str], float]:
    """One segment: (its events from its start, what the person holds, its length in s).

    Args:
        rng: the recording's generator.
        intentions: the scenario's intentions.
        offered: the gestures shown with an object in hand (:func:`offered_objects`).
        activities: what else the person does.
        held: what the occupancy says the person holds (``cap: human``): held all segment.
        bound: the objects whose whereabouts the occupancy tracks: in hand only while the
            occupancy says the person has them; their handing gestures are shown empty-handed
            otherwise (a request the planner refuses, as a person may still make it).
    """
    holding = dict(held or {})
    takes = [name for name in activities.takes if name not in bound]  # the occupancy says where those are
    if takes and rng.random() < HOLDING_SHARE:
        # one or two handed-over objects in hand, as after taking them from the robot
        for name in rng.permutation(takes)[: int(rng.integers(1, 3))]:
            free = [h for h in ("left", "right") if h not in holding.values()]
            if free and str(name) not in holding:
                holding[str(name)] = str(rng.choice(free))
    if holding:
        # the gestures that hand nothing over, or hand over what is held
        allowed = [i for i in intentions if i not in offered or set(offered[i]) <= set(holding)]
        first = str(rng.choice(allowed))
    else:
        def in_hand(intention: str) -> dict[str, str]:
            # a handing gesture of an object the occupancy places elsewhere is shown empty-handed
            return {k: v for k, v in offered.get(intention, {}).items() if k not in bound}

        first = str(rng.choice(list(intentions)))
        holding = in_hand(first)
        # with an object to hand over only that object's gestures (and idle) are shown
        allowed = [i for i in intentions if in_hand(i) == holding or (holding and i == IDLE)]
    events: list[TimelineEvent] = []
    t = LEAD_S
    if not holding and rng.random() < ACTIVITY_SHARE:
        event, t = _activity(rng, activities, t)
        events.append(event)
        t += float(rng.uniform(*GAP_S))
    for k in range(int(rng.integers(1, 4))):
        name = first if k == 0 else str(rng.choice(allowed))
        if k and rng.random() >= DIRECT_SHARE:
            t += float(rng.uniform(*GAP_S))
        hold = float(rng.uniform(*(PARTIAL_S if rng.random() < PARTIAL_SHARE else HOLD_S)))
        if name != IDLE:
            events.append(IntentionEvent(t, name, hold_s=hold))
        t += hold
    return events, holding, t + LEAD_S


def robot_held(
    rig: SimRig, state: Mapping[str, str], holding: Mapping[str, str], rng: np.random.Generator, rest: np.ndarray,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The robot's pose this segment, and where the objects the occupancy puts in its hands are.

    Between skills a robot hand holds what its last pick grasped, where the grasp holds it
    (:func:`rhino_bt.policies.experts.grip_offset` from the palm site). The hand is not always at
    rest: a skill ends with it over the table, and the idle brings it back over seconds, while
    the person may already gesture. So in :data:`CARRIED_SHARE` of the segments a holding arm
    is posed where a skill leaves it instead (:func:`carried_palm`).

    Args:
        rig: the rig; its robot is put at the returned pose (kinematics up to date).
        state: the segment's occupancy (hand -> label, variables).
        holding: what the person holds this segment (never in a robot hand as well).
        rng: the recording's generator.
        rest: the robot's rest pose (profile order).

    Returns:
        (the pose, object -> world position of its origin).
    """
    world = rig.world
    q = rest.copy()
    sides = [side for side in ("left", "right")
             if state.get(side) in world.objects and state.get(side) not in holding]
    pelvis = world.data.xpos[world.model.body("pelvis").id]
    for side in sides:
        if rng.random() < CARRIED_SHARE:
            world.set_robot_q(rest)
            rest_palm = world.palm_pos(side) - pelvis
            for _ in range(CARRY_TRIES):  # a point the arm reaches, as every skill's end is
                target = carried_palm(rng, rest_palm, side)
                reached = solve_reach(rig.kinematics, rig.profile, q, side, target, iterations=120, seeds=IK_SEEDS,
                                      retry_m=IK_TOL_M)
                world.set_robot_q(reached)
                if np.linalg.norm(world.palm_pos(side) - pelvis - target) <= IK_TOL_M:
                    q = reached
                    break
    world.set_robot_q(q)
    return q, {str(state[side]): world.palm_pos(side) + grip_offset(str(state[side])) for side in sides}


def carried_palm(rng: np.random.Generator, rest_palm: np.ndarray, side: str) -> np.ndarray:
    """A palm position where a skill may leave a holding hand, over the table (pelvis frame).

    Args:
        rng: the recording's generator.
        rest_palm: the palm at the rest pose (pelvis frame), whose side the point keeps.
        side: the arm.

    Returns:
        A point drawn uniformly in :data:`CARRY_BOX`.
    """
    inward = 1.0 if side == "right" else -1.0  # toward the body's middle
    (x0, x1), (y0, y1), (z0, z1) = CARRY_BOX
    return np.array([rng.uniform(x0, x1), rest_palm[1] + inward * rng.uniform(y0, y1), rng.uniform(z0, z1)])


def record_intention_task(task: IntentionTask, directory: str) -> tuple[str, ...]:
    """Record one minute of one person into ``directory`` (a worker process's work)."""
    scenario = resolve_scenario(task.scenario)
    rng = np.random.default_rng([task.seed, task.person, task.part, zlib.crc32(b"intention")])
    low = TRAIN_LAYOUTS_BELOW if task.evaluation else 0
    layout = low + int(rng.integers(0, TRAIN_LAYOUTS_BELOW))
    ood = bool(rng.random() < task.ood_share)
    perturb = int(rng.integers(1, 1 << 16))
    rig = build_rig(scenario, layout=layout, person=task.person, ood=ood, perturb=perturb, holding={})
    objects = objects_in(rig.world, SCENARIO_OBJECTS.get(scenario.world, ()))
    classes = tuple(scenario.intentions)
    offered = offered_objects(scenario)
    activities = Activities.of(scenario)
    states = sorted(reachable_states(scenario))
    values = occupancy_values(scenario)
    period = scenario.period_s
    n = round(PART_S / period)
    features = np.zeros((n, FEATURE_DIM), np.float32)
    points = np.zeros((n, 10, 3), np.float32)
    valid = np.zeros(n, bool)
    label = np.zeros(n, np.int16)
    occupancy = np.zeros((n, len(values)), np.int8)
    bound = frozenset(v for v in scenario.state if v in rig.world.objects)
    pose = rig.world.robot_q().astype(np.float32)
    head = rig.profile.groups["head"].slice
    head_adr = rig.world.robot.qpos_adr[head]
    lower, upper = rig.profile.lower[head], rig.profile.upper[head]
    # runs look up from the table as low as the person's face: the top of the pitch range is
    # not needed, the bottom (looking over the person) never happens
    lower = np.maximum(lower, (lower[0], 0.0))
    look = pose[head].astype(float)
    state_rows = np.zeros((n, len(pose)), np.float32)
    k = 0
    while k < n:
        state = states[int(rng.integers(0, len(states)))].as_dict()
        # an object the occupancy gives the person is in their left hand, as a run starts with it
        held = {v: "left" for v in bound if state[v] == "human"}
        events, holding, length = segment(rng, classes, offered, activities, held, bound)
        looks = HeadLooks.draw(rng, look, pose[head], lower, upper, length)
        start_k = k
        home = {name: (rig.world.object_pos(name), rig.world.object_quat(name)) for name in rig.world.objects
                if name in holding or name in state.values()}
        seg_pose, in_robot = robot_held(rig, state, holding, rng, pose)
        for name, pos in in_robot.items():
            rig.world.set_object_pose(name, pos, home[name][1])
        human = rig.play(events, holding, now=k * period)
        row = occupancy_row(scenario, values, state)
        while k < n and (k - start_k) * period < length:
            t = k * period
            look = looks.at((k - start_k) * period)
            rig.world.data.qpos[head_adr] = look  # the human's step does the kinematics
            rig.perceived.step(t)
            state_rows[k] = seg_pose
            state_rows[k, head] = look
            features[k], points[k], valid[k] = human_row(rig.perceived.observe(t), objects)
            label[k] = classes.index(human.shown_intention)
            occupancy[k] = row
            k += 1
        for name in holding:  # put what was offered back, for the next segment
            pos, quat = home[name]
            human.release(name, tuple(pos), tuple(quat))
        for name in in_robot:
            rig.world.set_object_pose(name, *home[name])
        rig.world.set_robot_q(pose)
    meta = EpisodeMeta(
        kind="intention", scenario=scenario.id, index=task.person * 1000 + task.part, layout=layout,
        person=task.person, ood=ood, perturb=perturb, fps=float(scenario.rate_hz), frames=n,
        joint_names=tuple(rig.profile.joint_names), occupancy_variables=scenario.variables,
        occupancy_values=values, classes=classes,
        extra={"objects": list(objects)},
    )
    arrays = {
        "timestamp": (np.arange(n) * period).astype(np.float32),
        "frame_index": np.arange(n, dtype=np.int32),
        "observation.state": state_rows,
        "observation.human.features": features,
        "observation.human.hand_points": points,
        "observation.human.valid": valid,
        "observation.occupancy": occupancy,
        "label": label,
    }
    path = task.paths()[0]
    write_episode(Path(directory) / path, meta, arrays)
    return (path,)


def record_intention_command(
    scenario_name: str,
    *,
    people: Sequence[int],
    minutes: int,
    seed: int,
    out: Path,
    jobs: int = 1,
    ood_share: float = 0.2,
    evaluation: bool = False,
    stream: TextIO | None = None,
) -> int:
    """``rhino-bt record intention``: ``minutes`` of each of ``people`` into ``out``.

    Raises:
        rhino_bt.errors.RhinoError: for people seeds on the wrong side of the line (training
            below :data:`~rhino_bt.datasets.format.TRAIN_PEOPLE_BELOW`, ``evaluation`` at or
            above it), a scenario the simulation cannot show, or a directory recorded with
            other arguments.
    """
    scenario = resolve_scenario(scenario_name)
    crossing = [p for p in people if (p >= TRAIN_PEOPLE_BELOW) != evaluation]
    if crossing:
        side = "below" if evaluation else "at or above"
        raise RhinoError(
            f"record intention --people: {crossing[0]} is {side} {TRAIN_PEOPLE_BELOW}; people below "
            f"{TRAIN_PEOPLE_BELOW} are for training, the others for evaluation only (record those with --eval, "
            "into a directory of their own)"
        )
    require_sim(scenario, "record intention",
                timeline=[IntentionEvent(0.0, i) for i in scenario.intentions if i != IDLE])
    tasks = [IntentionTask(str(scenario_name), p, m, seed, ood_share, evaluation) for p in people
             for m in range(minutes)]
    command = {
        "what": "intention", "purpose": "evaluation" if evaluation else "training", "scenario": str(scenario_name),
        "people": list(people), "minutes": minutes, "seed": seed, "ood_share": ood_share,
    }
    manifest = new_manifest("intention", scenario_path(scenario_name), str(scenario_name), command)
    worker = TaskWorker(record_intention_task, out)
    done = record_tasks(out, manifest, tasks, worker, jobs=jobs, desc=f"{scenario.id} intention", unit="min",
                        out=stream, summary=lambda _: "recorded")
    frames = sum(f.frames for f in done.files)
    print(f"{out}: {len(done.files)} files, {frames} labelled frames of {len(people)} people", file=sys.stdout)
    return 0
