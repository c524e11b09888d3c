"""The hand-over experts (rhino_bt.policies.experts.dining): get_plate_from_human, handover_plate and
pick_tissue, each run by ``run_episode`` with the human's part from its record (``SimSkill.human``),
succeed on three layouts and one out-of-distribution layout; get_plate_from_human succeeds only
once the human has let go of the plate."""

from __future__ import annotations

import pytest
from conftest import EXPERT_PERTURBATION

from rhino_bt.eval.episode import prerequisites, run_episode
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.policies.experts import dining as D
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.scenario import IntentionEvent, TakeEvent
from rhino_bt.sim.human import LeaderHuman, Person
from rhino_bt.sim.success import SkillStart
from rhino_bt.sim.world import build_world

HANDOVER = ("get_plate_from_human", "handover_plate", "pick_tissue")
"""The hand-over skills whose expert works (with the human's part of their records)."""
CASES = [(skill, seed, False) for skill in HANDOVER for seed in (0, 1, 2)] + [(skill, 100, True) for skill in HANDOVER]


def test_registered_with_the_humans_part_and_their_prerequisites_from_the_graph() -> None:
    assert SKILLS["get_plate_from_human"].expert is D.GetPlateFromHuman
    assert SKILLS["handover_plate"].expert is D.HandoverPlate
    assert SKILLS["pick_tissue"].expert is D.PickTissue
    assert all(SKILLS[skill].human is not None for skill in HANDOVER)
    sc = resolve_scenario("dining")
    assert prerequisites(sc, "handover_plate") == ("pick_plate_from_table",)  # the tree's plan, not the human's
    assert prerequisites(sc, "get_plate_from_human") == () and prerequisites(sc, "pick_tissue") == ()


@pytest.mark.parametrize(("skill", "seed", "ood"), CASES)
def test_handover_expert_succeeds(skill: str, seed: int, ood: bool) -> None:
    result = run_episode(
        "dining", skill, layout_seed=seed, person_seed=seed if ood else seed % 4, ood=ood, perturb=EXPERT_PERTURBATION
    )
    assert result.prepared
    assert result.success, result
    assert not result.timed_out
    assert 1.0 <= result.time_s < 15.0


def test_get_plate_check_needs_the_human_to_let_go() -> None:
    """While the human still carries the plate (its attach stand-in), the check fails even with
    the registry naming the robot's left hand."""
    person = Person.sample(0)
    world = build_world("dining", seed=0, person=person)
    offer = [IntentionEvent(0.0, "handing_plate", 6.0)]
    human = LeaderHuman.in_world(world, "dining", offer, holding={"plate": "right"})
    start = SkillStart.capture(world)
    check = SKILLS["get_plate_from_human"].success
    assert not check(world, start)
    world.hold("plate", "robot_left")
    assert "plate" in human.holding
    assert not check(world, start)


def test_human_scripts_are_valid_for_the_scenario() -> None:
    sc = resolve_scenario("dining")
    for skill in HANDOVER:
        setup = SKILLS[skill].human
        assert setup is not None and skill in sc.skills
        objects = build_world("dining", seed=0).objects
        assert all(o in objects for o in setup.holding)
        assert all(e.t >= 0.0 for e in setup.timeline())
        assert all(e.obj in objects for e in setup.timeline() if isinstance(e, TakeEvent))
