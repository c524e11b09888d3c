"""The hand-over experts (rhino_bt.sim.experts.dining): get_plate_from_human, handover_plate and
pick_tissue, each run by ``run_episode`` with the human's part from ``setup.HUMAN_SCRIPTS``,
succeed on three layouts and one out-of-distribution layout; get_plate_from_human succeeds only
once the human has let go of the plate."""

from __future__ import annotations

import pytest
from conftest import EXPERT_PERTURBATION

from rhino_bt.scenario import IntentionEvent, TakeEvent
from rhino_bt.sim.experts import EXPERTS
from rhino_bt.sim.experts import dining as D
from rhino_bt.sim.experts.setup import HUMAN_SCRIPTS, _scenario, run_episode
from rhino_bt.sim.human import LeaderHuman, Person
from rhino_bt.sim.success import SUCCESS_CHECKS, SkillStart
from rhino_bt.sim.world import build_world

HANDOVER = ("get_plate_from_human", "handover_plate", "pick_tissue")
"""The hand-over skills whose expert works (with the human of HUMAN_SCRIPTS)."""
CASES = [(skill, seed, False) for skill in HANDOVER for seed in (0, 1, 2)] + [(skill, 100, True) for skill in HANDOVER]


def test_registered() -> None:
    assert D.EXPERTS["get_plate_from_human"] is D.GetPlateFromHuman
    assert D.EXPERTS["handover_plate"] is D.HandoverPlate
    assert D.EXPERTS["pick_tissue"] is D.PickTissue
    assert set(HANDOVER) <= set(EXPERTS)
    assert set(HANDOVER) <= set(HUMAN_SCRIPTS)
    assert D.PREREQUISITES["handover_plate"] == ("pick_plate_from_table",)
    assert "get_plate_from_human" not in D.PREREQUISITES and "pick_tissue" not in D.PREREQUISITES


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
    pelvis = world.data.xpos[world.model.body("pelvis").id].copy()
    human = LeaderHuman(
        world.model,
        world.data,
        person,
        [IntentionEvent(0.0, "handing_plate", 6.0)],
        "dining",
        base_pos=tuple(pelvis),
        holding={"plate": "right"},
        on_hold=world.hold,
    )
    human.step(float(world.data.time))
    world.grasp.human = human
    start = SkillStart.capture(world)
    check = SUCCESS_CHECKS["get_plate_from_human"]
    assert not check(world, start)
    world.hold("plate", "robot_left")
    assert "plate" in human.holding
    assert not check(world, start)


def test_human_scripts_are_valid_for_the_scenario() -> None:
    sc = _scenario("dining")
    for skill in HANDOVER:
        setup = HUMAN_SCRIPTS[skill]
        assert skill in sc.skills
        objects = build_world("dining", seed=0).objects
        assert all(o in objects for o in setup.holding)
        assert all(e.t >= 0.0 for e in setup.timeline())
        assert all(e.obj in objects for e in setup.timeline() if isinstance(e, TakeEvent))
