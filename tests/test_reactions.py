"""In-skill reactions end to end: the disturbance happens, the robot withdraws or stops, then
completes once the disturbance ends.

Each test runs one skill's expert with a script timeline (``run_episode(..., timeline=...)``:
the ``LeaderHuman`` plays a ``DisturbEvent``, its time counted from the skill's start) and
checks the expert's reaction log, the robot's behaviour during the reaction and the skill's
success afterwards.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from rhino_bt.eval.episode import EpisodeResult, run_episode
from rhino_bt.scenario import DisturbEvent


@dataclass
class Tick:
    t: float
    disturbing: str | None
    reacting: str | None
    held_by: dict[str, str]
    engaged: dict[str, str]
    command: np.ndarray
    palm: np.ndarray
    marks: int


@dataclass
class Recorder:
    obj: str
    side: str = "right"
    ticks: list[Tick] = field(default_factory=list)
    start_pose: np.ndarray | None = None
    arm: slice = field(default_factory=lambda: slice(0))

    def __call__(self, world: Any, human: Any, policy: Any) -> None:
        if self.start_pose is None:
            self.start_pose = np.asarray(policy.start_pose, dtype=float).copy()
            self.arm = policy.profile.arm_group(self.side).slice
        self.ticks.append(
            Tick(
                float(world.data.time),
                human.disturbing,
                policy.reacting,
                dict(world.held_by),
                dict(world.grasp.engaged),
                policy.q(),
                world.palm_pos(self.side).copy(),
                int(world.stamp_marks) if hasattr(world, "stamp_marks") else 0,
            )
        )

    def during(self, start: float, end: float) -> list[Tick]:
        return [k for k in self.ticks if start <= k.t <= end]

    def withdrawn(self, tick: Tick) -> float:
        """How far (rad, largest joint) the arm's command is from the skill's start pose."""
        assert self.start_pose is not None
        return float(np.abs(tick.command[self.arm] - self.start_pose[self.arm]).max())


def episode(scenario: str, skill: str, event: DisturbEvent, obj: str, seed: int = 0, side: str = "right"):  # type: ignore[no-untyped-def]
    rec = Recorder(obj, side)
    result = run_episode(scenario, skill, layout_seed=seed, person_seed=seed, ood=False, timeline=[event], on_step=rec)
    return result, rec


def one_reaction(result: EpisodeResult, name: str) -> tuple[float, float]:
    """The (start, end) sim times of the only reaction of the log, which must be ``name``."""
    assert [(r[1], r[2]) for r in result.reactions] == [(name, "start"), (name, "end")], result.reactions
    return result.reactions[0][0], result.reactions[1][0]


@pytest.mark.parametrize(("seed", "t"), [(0, 0.5), (1, 1.0)])
def test_pick_can_withdraws_when_the_human_takes_the_can_and_picks_it_again(seed: int, t: float) -> None:
    result, rec = episode("dining", "pick_can", DisturbEvent(t, "take_can", 2.0), "can", seed)
    start, end = one_reaction(result, "human_took_can")
    taken = next(k.t for k in rec.ticks if (k.held_by.get("can") or "").startswith("human"))
    assert taken >= result.t0 + t and start - taken <= 0.1  # the robot reacts at once
    during = rec.during(start + 0.05, end)
    assert during and all((k.held_by.get("can") or "").startswith("human") or k.disturbing for k in during)
    assert all("robot_right" not in k.engaged for k in during)
    # it withdraws: the arm's command goes back to the start pose
    assert rec.withdrawn(during[0]) > 0.2 and rec.withdrawn(during[-1]) < 1e-6
    # once the can is back on the table it picks it again, and succeeds
    assert any(k.engaged.get("robot_right") == "can" for k in rec.ticks if k.t > end)
    assert result.success and not result.timed_out


def test_pick_sponge_withdraws_when_the_human_snatches_the_sponge_then_succeeds() -> None:
    result, rec = episode("dining", "pick_sponge", DisturbEvent(0.5, "snatch_sponge", 2.0), "sponge")
    start, end = one_reaction(result, "human_took_sponge")
    during = rec.during(start + 0.05, end)
    assert during and all("robot_right" not in k.engaged for k in during)
    assert rec.withdrawn(during[0]) > 0.2 and rec.withdrawn(during[-1]) < 1e-6
    assert any(k.engaged.get("robot_right") == "sponge" for k in rec.ticks if k.t > end)
    assert result.success and not result.timed_out


def test_stamp_paper_withdraws_while_a_hand_covers_the_paper_then_marks_it_once() -> None:
    result, rec = episode("office", "stamp_paper", DisturbEvent(0.5, "cover_paper", 2.0), "stamp")
    start, end = one_reaction(result, "hand_over_paper")
    cover = [k.t for k in rec.ticks if k.disturbing == "cover_paper"]
    assert cover[0] <= start <= cover[-1]
    during = rec.during(start, end)
    assert all(k.marks == 0 for k in during)  # no mark under the human's hand
    assert all(k.engaged.get("robot_right") == "stamp" for k in rec.ticks)  # the stamp stays in the hand
    assert rec.withdrawn(during[-1]) < 1e-6  # it withdraws to the start pose (stamp in hand)
    assert result.success and not result.timed_out
    assert rec.ticks[-1].marks == 1


def test_place_plate_to_stack_stops_while_the_human_touches_the_plate() -> None:
    result, rec = episode("dining", "place_plate_to_stack", DisturbEvent(0.3, "touch_plate", 2.0), "plate", side="left")
    # one freeze per touch; a hand that lifts off the plate for a moment (past CLEAR_M) and
    # comes back makes a second one, inside the same disturbance
    log = [(r[1], r[2]) for r in result.reactions]
    assert log and log == [("human_touches_plate", edge) for _ in log[::2] for edge in ("start", "end")], log
    touch = [k.t for k in rec.ticks if k.disturbing == "touch_plate"]
    spans = list(zip(result.reactions[::2], result.reactions[1::2], strict=True))
    longest = max(b[0] - a[0] for a, b in spans)
    for (start, _, _), (end, _, _) in spans:
        assert touch[0] <= start and end <= touch[-1] + 0.1
        during = rec.during(start + 0.05, end - 0.05)
        if end - start < 0.2:
            continue
        moved = max(float(np.abs(k.command - during[0].command).max()) for k in during)
        assert moved < 1e-9  # frozen: the command does not change
        assert all(k.held_by.get("plate") == "robot_left" for k in during)
    assert longest > 1.0  # it held still for most of the touch
    assert result.success and not result.timed_out


def test_the_human_takes_a_held_can_without_fighting_the_robots_grasp() -> None:
    """place_can starts with the can in the right hand: the human takes it from the hand."""
    result, rec = episode("dining", "place_can", DisturbEvent(0.2, "take_can", 2.0), "can")
    taken = [k for k in rec.ticks if (k.held_by.get("can") or "").startswith("human")]
    assert taken, "the human never took the can"
    # from the take on, the robot's weld is off: only the human holds the can
    assert all("robot_right" not in k.engaged for k in taken)
    assert result.prepared
