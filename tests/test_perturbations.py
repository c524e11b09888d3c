"""Perturbation seeds: K = 0 changes nothing, K >= 1 nudges within the documented ranges, reproducibly."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from rhino_bt.cli import build_parser, main
from rhino_bt.eval.demos import eval_demos_command
from rhino_bt.robots import h1
from rhino_bt.scenario import HandNearEvent, IntentionEvent
from rhino_bt.sim.human import Person
from rhino_bt.sim.layout import sample_layout
from rhino_bt.sim.perturb import NO_PERTURBATION, Perturbation, PerturbationRanges
from rhino_bt.sim.world import build_world

RANGES = PerturbationRanges()


def test_seed_0_returns_every_input_unchanged() -> None:
    layout = sample_layout("dining", 3)
    q = h1.idle_pose({})
    events = [IntentionEvent(1.0, "wave", 1.0), HandNearEvent(2.0, 0.5)]
    person = Person.sample(2)
    assert NO_PERTURBATION.layout(layout, 3) is layout
    assert NO_PERTURBATION.robot_q(q, 3) is q
    assert NO_PERTURBATION.timeline(events, 2) == events
    assert NO_PERTURBATION.person(person) is person
    assert not NO_PERTURBATION.active


def test_a_seed_nudges_object_poses_within_a_few_mm_and_a_degree() -> None:
    layout = sample_layout("office", 1)
    nudged = Perturbation(4).layout(layout, 1)
    assert list(nudged) == list(layout)
    moved = 0.0
    for name, p in layout.items():
        n = nudged[name]
        assert abs(n.x - p.x) <= RANGES.object_xy_m and abs(n.y - p.y) <= RANGES.object_xy_m
        assert abs(n.yaw - p.yaw) <= RANGES.object_yaw_rad
        moved = max(moved, abs(n.x - p.x))
    assert moved > 0.0005  # something did move


def test_the_same_seed_gives_the_same_nudges_and_another_seed_others() -> None:
    layout = sample_layout("dining", 0)
    a, b, c = (Perturbation(k).layout(layout, 0) for k in (2, 2, 3))
    assert a == b
    assert a != c


def test_the_human_is_nudged_in_timing_and_style_not_in_body() -> None:
    person = Person.sample(1)
    nudged = Perturbation(1).person(person)
    assert (nudged.height, nudged.shoulder_width, nudged.arm_length) == (
        person.height, person.shoulder_width, person.arm_length
    )
    assert nudged.amplitude == pytest.approx(person.amplitude, rel=RANGES.gesture_scale)
    assert nudged.speed == pytest.approx(person.speed, rel=RANGES.gesture_scale)
    assert nudged.amplitude != person.amplitude
    events = [IntentionEvent(t, "wave", 1.0) for t in (0.0, 5.0, 10.0)]
    shifted = Perturbation(1).timeline(events, person.seed)
    assert [e.t for e in shifted] == sorted(e.t for e in shifted)
    assert all(e.t >= 0.0 for e in shifted)
    assert all(abs(s.t - e.t) <= RANGES.gesture_shift_s for s, e in zip(shifted, events, strict=True))
    assert shifted != events


def test_a_perturbed_world_starts_the_robot_a_few_mrad_off_and_scales_the_contacts() -> None:
    plain = build_world("dining", seed=0)
    nudged = build_world("dining", seed=0, perturbation=Perturbation(1))
    dq = nudged.robot_q() - plain.robot_q()
    assert 0.0 < float(np.abs(dq).max()) <= RANGES.joint_rad + 1e-9
    can = plain.objects["can"].body_id
    friction = nudged.model.geom_friction[nudged.model.geom_bodyid == can, 0]
    base = plain.model.geom_friction[plain.model.geom_bodyid == can, 0]
    ratio = friction / base
    assert np.allclose(ratio, ratio[0]) and abs(ratio[0] - 1.0) <= RANGES.friction_scale
    mass = nudged.model.body_mass[can] / plain.model.body_mass[can]
    assert 0.0 < abs(mass - 1.0) <= RANGES.mass_scale
    assert math.dist(plain.object_pos("can"), nudged.object_pos("can")) <= math.sqrt(2) * RANGES.object_xy_m + 1e-6


def test_a_negative_seed_is_refused() -> None:
    with pytest.raises(ValueError, match="0 \\(none\\) or positive"):
        Perturbation(-1)
    with pytest.raises(SystemExit):
        build_parser().parse_args(["tick", "--sim", "--perturb", "-2"])


def test_perturb_goes_with_sim_only(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tick", "scenarios/scripts/dining_demo.yaml", "--dry", "--perturb", "1"]) == 2
    assert "--perturb go with --sim" in capsys.readouterr().err


def test_eval_takes_a_perturbation_seed_and_demos_a_range() -> None:
    args = build_parser().parse_args(["eval", "experts", "--scenario", "dining", "--perturb", "3"])
    assert args.perturb == [3]
    args = build_parser().parse_args(["eval", "demos", "--scenario", "office", "--perturb", "1-3,5"])
    assert args.perturb == [1, 2, 3, 5]
    with pytest.raises(SystemExit):
        build_parser().parse_args(["eval", "demos", "--scenario", "office", "--perturb", "3-1"])


def test_eval_experts_takes_one_perturbation_seed(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", "experts", "--scenario", "dining", "--perturb", "1-2", "--layouts", "1"]) == 2
    assert "one seed" in capsys.readouterr().err


def test_eval_demos_checks_each_run_and_saves_the_verdicts(tmp_path: Path) -> None:
    # a short script of its own, so that the grid is quick: pick_can alone, checked
    script = tmp_path / "pick.yaml"
    scenario = (Path(__file__).resolve().parent.parent / "scenarios" / "dining.yaml").as_posix()
    script.write_text(
        f"scenario: {scenario}\nduration_s: 10\ntimeline:\n  - {{t: 0.5, intention: pointing_can, hold_s: 1.0}}\n"
        "expect:\n  skills: [pick_can]\n  results: {pick_can: success}\n  final: {left: empty, right: can}\n",
        encoding="utf-8",
    )
    out = io.StringIO()
    target = tmp_path / "grid.json"
    status = eval_demos_command(
        script, layouts=1, people=[0], perturbs=[0, 1], json_path=target, out=out, err=io.StringIO(),
        intention="oracle",  # the grid's mechanics, on the script's intentions
    )
    assert status == 0
    payload = json.loads(target.read_text(encoding="utf-8"))
    assert [(r["perturb"], r["passed"]) for r in payload["runs"]] == [(0, True), (1, True)]
    assert payload["passed"] == 2
    assert "2 of 2 runs pass --check" in out.getvalue()
