"""The office hand-over expert settle_cap (rhino_bt.sim.experts.office: the human offers the cap
with ``handing_cap``; the right hand takes it and puts it on the hat rack), run by
``run_episode`` with the human's part from ``setup.HUMAN_SCRIPTS``, succeeds on three layouts
and one out-of-distribution layout (pick_book has no expert yet)."""

from __future__ import annotations

import pytest
from conftest import EXPERT_PERTURBATION

from rhino_bt.scenario import TakeEvent
from rhino_bt.sim.experts import EXPERTS
from rhino_bt.sim.experts import office as O
from rhino_bt.sim.experts.setup import HUMAN_SCRIPTS, PREREQUISITES, _scenario, run_episode
from rhino_bt.sim.world import build_world

HANDOVER = ("settle_cap", "handover_cap")
"""The office hand-over skills whose expert works (with the human of HUMAN_SCRIPTS)."""
CASES = [(skill, seed, False) for skill in HANDOVER for seed in (0, 1, 2)] + [(skill, 100, True) for skill in HANDOVER]


def test_registered() -> None:
    assert O.EXPERTS["settle_cap"] is O.SettleCap
    assert "pick_book" not in O.EXPERTS
    assert set(HANDOVER) <= set(EXPERTS)
    assert set(HANDOVER) <= set(HUMAN_SCRIPTS)
    assert PREREQUISITES["handover_cap"] == ("settle_cap",)
    assert "settle_cap" not in PREREQUISITES
    assert "pick_book" not in O.EXPERTS


def test_human_scripts_are_valid_for_the_scenario() -> None:
    sc = _scenario("office")
    objects = build_world("office", seed=0).objects
    for skill in ("settle_cap", "handover_cap"):
        setup = HUMAN_SCRIPTS[skill]
        assert skill in sc.skills
        assert all(e.obj in objects for e in setup.timeline() if isinstance(e, TakeEvent))
        assert all(e.t >= 0.0 for e in setup.timeline())
        assert set(setup.holding) <= set(objects)


@pytest.mark.parametrize(("skill", "seed", "ood"), CASES)
def test_office_handover_expert_succeeds(skill: str, seed: int, ood: bool) -> None:
    result = run_episode(
        "office", skill, layout_seed=seed, person_seed=seed if ood else seed % 4, ood=ood, perturb=EXPERT_PERTURBATION
    )
    assert result.prepared
    assert result.success, result
    assert not result.timed_out
    assert 1.0 <= result.time_s < 15.0
