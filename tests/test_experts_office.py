"""The office experts: each registered one succeeds (by the world's success check) on three
layouts and one out-of-distribution layout; stamp_paper makes exactly one mark, even when the
episode runs on to the skill's timeout; toggle_lamp presses the button through its travel."""

from __future__ import annotations

import pytest
from conftest import EXPERT_PERTURBATION

from rhino_bt.robots.h1 import H1
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.sim.experts import EXPERTS, ExpertPolicies, office
from rhino_bt.sim.experts.setup import _scenario, drive, prepare_start, run_episode
from rhino_bt.sim.human import LeaderHuman, Person
from rhino_bt.sim.success import SUCCESS_CHECKS, SkillStart
from rhino_bt.sim.world import World, build_world

WORKING = ("stamp_paper", "toggle_lamp")
"""Office skills this file sweeps (the cap hand-overs: tests/test_experts_office_handover.py)."""
CASES = [(skill, seed, False) for skill in WORKING for seed in (0, 1, 2)] + [(skill, 100, True) for skill in WORKING]


def _world(seed: int, ood: bool) -> tuple[World, LeaderHuman]:
    """An office world with an idle human, as run_episode builds it."""
    person = Person.sample(seed % 4)
    world = build_world("office", seed=seed, ood=ood, person=person)
    pelvis = world.data.xpos[world.model.body("pelvis").id].copy()
    human = LeaderHuman(world.model, world.data, person, [], "office", base_pos=tuple(pelvis))
    human.step(float(world.data.time))
    world.grasp.human = human
    return world, human


def test_office_registry() -> None:
    assert set(office.EXPERTS) <= set(EXPERTS)
    assert EXPERTS["toggle_lamp"] is office.ToggleLamp
    for skill in WORKING:
        assert skill in EXPERTS


@pytest.mark.parametrize(("skill", "seed", "ood"), CASES)
def test_office_expert_succeeds(skill: str, seed: int, ood: bool) -> None:
    result = run_episode("office", skill, layout_seed=seed, person_seed=seed % 4, ood=ood, perturb=EXPERT_PERTURBATION)
    assert result.prepared
    assert result.success, result
    assert not result.timed_out
    assert 2.0 <= result.time_s < 10.0


@pytest.mark.parametrize(("seed", "ood"), [(3, False), (103, True)])
def test_stamp_paper_makes_exactly_one_mark(seed: int, ood: bool) -> None:
    sc = _scenario("office")
    world, human = _world(seed, ood)
    kinematics = H1Kinematics()
    assert prepare_start(world, "stamp_paper", kinematics, human, sc)
    start = SkillStart.capture(world)
    skill = sc.skills["stamp_paper"]
    policy = ExpertPolicies(world, kinematics, H1, human=human).policy_for(skill)
    drive(world, policy, skill, rate_hz=sc.rate_hz, human=human, stop_on_success=False)  # on to the timeout
    assert world.stamp_marks - start.stamp_marks == 1
    assert world.holder_of("stamp") == "robot_right"
    assert SUCCESS_CHECKS["stamp_paper"](world, start)


def test_toggle_lamp_toggles_once_and_releases_the_button() -> None:
    sc = _scenario("office")
    world, human = _world(4, False)
    skill = sc.skills["toggle_lamp"]
    policy = ExpertPolicies(world, H1Kinematics(), H1, human=human).policy_for(skill)
    start = SkillStart.capture(world)
    drive(world, policy, skill, rate_hz=sc.rate_hz, human=human, stop_on_success=False)
    assert world.lamp_on != start.lamp_on
    assert world.switch_depth() < 0.002  # the finger came off: the button is back up (re-armed)


@pytest.mark.slow
@pytest.mark.parametrize("skill", WORKING)
def test_office_expert_sweep(skill: str) -> None:
    wins = sum(
        run_episode("office", skill, layout_seed=s + (100 if ood else 0), person_seed=s, ood=ood).success
        for ood in (False, True)
        for s in range(10)
    )
    assert wins >= 19
