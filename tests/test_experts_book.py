"""pick_book (rhino_bt.policies.experts.book): the left hand's side press takes the book out of the
shelf through its open front and holds it out until the human (``its record's ``human````: a
``take`` of the book) takes it; on three layouts and one out-of-distribution layout, the book
moving only with the hand, never jumping; and ``rhino-bt eval experts --skill`` running that
skill alone."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import EXPERT_PERTURBATION

from rhino_bt import cli
from rhino_bt.eval import experts as E
from rhino_bt.eval.episode import run_episode
from rhino_bt.policies.experts import book as B
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.robots.h1 import H1
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.scenario import Scenario, TakeEvent
from rhino_bt.sim.world import build_world

JUMP_M = 0.04
"""The most the book may move in one 30 Hz tick (1.2 m/s): more would be a teleport."""


def test_registered_with_the_humans_take() -> None:
    record = SKILLS["pick_book"]
    assert record.expert is B.PickBook and record.human is not None
    events = record.human.timeline()
    assert [e.obj for e in events if isinstance(e, TakeEvent)] == ["book"]


def test_reach_pose_solves_the_in_shelf_pose() -> None:
    world = build_world("office", seed=0)
    expert = B.PickBook(world, H1Kinematics(), H1, "pick_book")
    target = world.object_pos("book") + np.array([-0.045, -0.042, 0.05])
    left, forward = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    q, cost = B.reach_pose(expert, world.robot_q(), "left", target, left, forward)
    frame = expert.kinematics.link_frames(q)["left_palm"]
    assert np.linalg.norm(frame[:3, 3] + expert.pelvis - target) < 0.005
    assert -frame[1, 0] > np.cos(np.radians(5.0))  # the palm faces the book (+y)
    assert -frame[0, 1] > np.cos(np.radians(15.0))  # the fingers point into the shelf (+x)
    assert cost < 5e-4


@pytest.mark.parametrize(("seed", "ood"), [(0, False), (1, False), (2, False), (100, True)])
def test_pick_book_hands_the_book_to_the_human(seed: int, ood: bool) -> None:
    track: dict[str, Any] = {"pos": [], "holders": []}

    def watch(world: Any, human: Any, policy: Any) -> None:
        track["pos"].append(world.object_pos("book"))
        holder = world.holder_of("book")
        if not track["holders"] or track["holders"][-1] != holder:
            track["holders"].append(holder)
        track.setdefault("shelf", world.layout["shelf"])

    result = run_episode(
        "office", "pick_book", layout_seed=seed, person_seed=seed % 4, ood=ood, on_step=watch,
        perturb=EXPERT_PERTURBATION,
    )
    assert result.success, result
    assert not result.timed_out
    assert 3.0 <= result.time_s < 15.0
    # nobody, then the robot's left hand (the press), then a human hand: no other holder between
    assert track["holders"][0] is None
    assert track["holders"][1] == "robot_left"
    assert track["holders"][-1].startswith("human")
    pos = np.array(track["pos"])
    assert float(np.max(np.linalg.norm(np.diff(pos, axis=0), axis=1))) < JUMP_M
    # it left through the open front: while its centre was over the shelf's footprint and below
    # the top board, it stayed between the side walls
    shelf = track["shelf"]
    inside = (np.abs(pos[:, 0] - shelf.x) < 0.09) & (pos[:, 2] < 1.25)
    assert np.all(np.abs(pos[inside, 1] - shelf.y) < 0.09)


def test_eval_experts_skill_option_runs_only_that_skill(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    ran: list[str] = []

    def episode(
        scenario: Scenario, skill_name: str, *, layout_seed: int, person_seed: int, ood: bool, perturb: int = 0
    ) -> Any:
        ran.append(skill_name)
        return type("R", (), {"success": True, "time_s": 1.0})()

    out = io.StringIO()
    E.eval_experts_command(
        "office",
        layouts=2,
        episode=episode,
        out=out,
        err=io.StringIO(),
        skills=["pick_book"],
        json_path=tmp_path / "b.json",
    )
    assert ran == ["pick_book", "pick_book"]
    assert [r["skill"] for r in json.loads((tmp_path / "b.json").read_text())["skills"]] == ["pick_book"]
    # without --json, a partial table goes to its own file, never over the full one
    monkeypatch.chdir(tmp_path)
    E.eval_experts_command("office", layouts=1, episode=episode, out=out, err=io.StringIO(), skills=["pick_book"])
    assert (tmp_path / "runs" / "eval_experts_office_pick_book.json").exists()
    assert not (tmp_path / "runs" / "eval_experts_office.json").exists()


def test_eval_experts_unknown_skill_is_a_user_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["eval", "experts", "--scenario", "office", "--skill", "pick_bok", "--layouts", "1"]) == 2
    assert "did you mean 'pick_book'?" in capsys.readouterr().err
