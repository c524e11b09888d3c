"""The office experts: each registered one succeeds (by the world's success check) on three
layouts and one out-of-distribution layout; stamp_paper makes exactly one mark, even when the
episode runs on to the skill's timeout; toggle_lamp presses the button through its travel."""

from __future__ import annotations

import pytest
from conftest import EXPERT_PERTURBATION, OnToTheTimeout, sim_rig

from rhino_bt.eval.episode import prepare_start, run_episode, run_skill
from rhino_bt.policies.experts import office
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.sim.success import SkillStart

WORKING = ("stamp_paper", "toggle_lamp")
"""Office skills this file sweeps (the cap hand-overs: tests/test_experts_office_handover.py)."""
CASES = [(skill, seed, False) for skill in WORKING for seed in (0, 1, 2)] + [(skill, 100, True) for skill in WORKING]


def test_office_registry() -> None:
    assert {skill.name for skill in office.SKILLS} <= set(SKILLS)
    assert SKILLS["toggle_lamp"].expert is office.ToggleLamp
    for skill in WORKING:
        assert skill in SKILLS


@pytest.mark.parametrize(("skill", "seed", "ood"), CASES)
def test_office_expert_succeeds(skill: str, seed: int, ood: bool) -> None:
    result = run_episode("office", skill, layout_seed=seed, person_seed=seed % 4, ood=ood, perturb=EXPERT_PERTURBATION)
    assert result.prepared
    assert result.success, result
    assert not result.timed_out
    assert 2.0 <= result.time_s < 10.0


@pytest.mark.parametrize(("seed", "ood"), [(3, False), (103, True)])
def test_stamp_paper_makes_exactly_one_mark(seed: int, ood: bool) -> None:
    rig = sim_rig("office", seed, ood)
    assert prepare_start(rig, "stamp_paper")
    world = rig.world
    start = SkillStart.capture(world)
    expert = rig.policies().policy_for(rig.scenario.skills["stamp_paper"])
    outcome = run_skill(rig, "stamp_paper", policy=OnToTheTimeout(expert))
    assert outcome.timed_out  # it ran on past its success
    assert world.stamp_marks - start.stamp_marks == 1
    assert world.holder_of("stamp") == "robot_right"
    assert SKILLS["stamp_paper"].success(world, start)


def test_toggle_lamp_toggles_once_and_releases_the_button() -> None:
    rig = sim_rig("office", 4)
    world = rig.world
    expert = rig.policies().policy_for(rig.scenario.skills["toggle_lamp"])
    start = SkillStart.capture(world)
    run_skill(rig, "toggle_lamp", policy=OnToTheTimeout(expert))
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
