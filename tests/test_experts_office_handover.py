"""The office hand-over expert settle_cap (rhino_bt.policies.experts.office: the human offers the cap
with ``handing_cap``; the right hand takes it and puts it on the hat rack), run by
``run_episode`` with the human's part from its record (``SimSkill.human``), succeeds on three
layouts and one out-of-distribution layout."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import EXPERT_PERTURBATION

from rhino_bt.eval.episode import prerequisites, run_episode
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.policies.base import Policy
from rhino_bt.policies.experts import office as O
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.robots.h1 import KEY_POINT_NAMES
from rhino_bt.scenario import TakeEvent
from rhino_bt.sim.human import LeaderHuman
from rhino_bt.sim.perception import HAND_POINT_SITES
from rhino_bt.sim.world import World, build_world

HANDOVER = ("settle_cap", "handover_cap")
"""The office hand-over skills whose expert works (with the human's part of their records)."""
CASES = [(skill, seed, False) for skill in HANDOVER for seed in (0, 1, 2)] + [(skill, 100, True) for skill in HANDOVER]


def test_registered_and_handover_cap_starts_after_the_humans_settle_cap() -> None:
    assert SKILLS["settle_cap"].expert is O.SettleCap
    assert SKILLS["handover_cap"].expert is O.HandoverCap
    assert all(SKILLS[skill].human is not None for skill in HANDOVER)
    sc = resolve_scenario("office")
    # settle_cap is not resolvable (the human must hand the cap over): the tree never plans it,
    # but an episode of handover_cap reaches its start through it
    assert prerequisites(sc, "handover_cap") == ("settle_cap",)
    assert prerequisites(sc, "settle_cap") == ()


def test_human_scripts_are_valid_for_the_scenario() -> None:
    sc = resolve_scenario("office")
    objects = build_world("office", seed=0).objects
    for skill in ("settle_cap", "handover_cap"):
        setup = SKILLS[skill].human
        assert setup is not None and skill in sc.skills
        assert all(e.obj in objects for e in setup.timeline() if isinstance(e, TakeEvent))
        assert all(e.t >= 0.0 for e in setup.timeline())
        assert set(setup.holding) <= set(objects)


@pytest.mark.parametrize(("skill", "seed", "ood"), CASES)
def test_office_handover_expert_succeeds_through_the_tracker_with_room(skill: str, seed: int, ood: bool) -> None:
    # the person holds the cap by its brim, the crown held out: the robot's arm stays well
    # outside the guard's 0.10 m of the person's hand (held on the palm, it came within 0.105 m,
    # and the tracker's centimetres of error paused the take for seconds)
    closest = [np.inf]

    def measure(world: World, human: LeaderHuman, policy: Policy) -> None:
        d = world.data
        robot = np.array([d.site(name).xpos for name in KEY_POINT_NAMES])
        hand = np.array([d.site(name).xpos for name in HAND_POINT_SITES])
        closest[0] = min(closest[0], float(np.linalg.norm(robot[:, None] - hand[None], axis=-1).min()))

    result = run_episode(
        "office", skill, layout_seed=seed, person_seed=seed if ood else seed % 4, ood=ood, perturb=EXPERT_PERTURBATION,
        on_step=measure,
    )
    assert result.prepared
    assert result.success, result
    assert not result.timed_out
    assert 1.0 <= result.time_s < 15.0
    assert closest[0] > 0.13  # the true distance, 3 cm and more beyond the guard's: room for the tracker
