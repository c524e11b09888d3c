"""A skill of one's own, written here in tests/, joins the simulation through one record.

``hover_over_can`` is not a skill of rhino-bt: its expert, its success check and what the
stand-in reaches for are declared below, registered with ``register(SimSkill(...))``, and the
episode of ``rhino-bt eval experts`` runs it (its prerequisite, pick_can, from the scenario's
occupancy graph) without a line of rhino_bt/ changed.
"""

from __future__ import annotations

from collections.abc import Iterator
from textwrap import dedent

import numpy as np
import pytest
from conftest import sim_rig

from rhino_bt.dsl import parse_scenario
from rhino_bt.eval.episode import prerequisites, run_episode
from rhino_bt.eval.support import missing_for
from rhino_bt.policies.experts.base import Phase, ScriptedExpert
from rhino_bt.policies.sim_skills import SKILLS, SimSkill, register, unregister
from rhino_bt.sim.success import SkillStart
from rhino_bt.sim.world import World

HOVER_M = 0.15
"""How high over the can's centre the toy skill holds the left palm (m)."""

TOY = dedent(
    """\
    scenario: toy
    world: dining
    hands: {left: [], right: [can]}
    skills:
      pick_can:
        kind: manipulation
        arm: right
        start: {right: empty}
        end: {right: can}
      hover_over_can:
        kind: manipulation
        arm: left
        start: {right: can}
        end: {}
        nominal_s: 4
        timeout_s: 12
    intentions:
      pointing_can: {skill: pick_can}
      waving: {skill: hover_over_can}
    """
)


def hovers_over_the_can(world: World, start: SkillStart) -> bool:
    """The left palm is within 4 cm of the point ``HOVER_M`` over the can, and the right hand still holds it."""
    goal = world.object_pos("can") + np.array([0.0, 0.0, HOVER_M])
    return bool(np.linalg.norm(world.palm_pos("left") - goal) < 0.04) and world.holder_of("can") == "robot_right"


class HoverOverCan(ScriptedExpert):
    """The left palm over the can the right hand holds, held there."""

    expected_phases = 2
    arms = ("left",)

    def plan(self) -> Iterator[Phase]:
        q = self.look(self.q(), self.obj("can"))
        for phase in self.raise_phases(q, ("left",)):
            q = phase.target
            yield phase
        over = self.reach(q, "left", self.obj("can") + np.array([0.0, 0.0, HOVER_M]))
        yield Phase("over", over, min_s=1.5)
        yield Phase("hold", over, min_s=0.5, until=self.success, wait_s=2.0)


@pytest.fixture
def toy_skill() -> Iterator[SimSkill]:
    record = register(SimSkill("hover_over_can", HoverOverCan, hovers_over_the_can, reach="can"))
    yield record
    unregister("hover_over_can")


def test_an_unregistered_skill_is_what_the_simulation_lacks() -> None:
    scenario = parse_scenario(TOY, "toy.yaml")
    assert "hover_over_can" not in SKILLS
    missing = missing_for(scenario, episodes=["hover_over_can"])
    assert len(missing) == 1 and "skill 'hover_over_can': no simulated skill registered" in missing[0]


def test_a_registered_toy_skill_runs_as_an_episode_after_its_prerequisite(toy_skill: SimSkill) -> None:
    scenario = parse_scenario(TOY, "toy.yaml")
    assert missing_for(scenario, episodes=["hover_over_can"]) == []
    assert prerequisites(scenario, "hover_over_can") == ("pick_can",)  # from the occupancy graph
    result = run_episode(scenario, "hover_over_can", layout_seed=0, person_seed=0, ood=False)
    assert result.prepared  # pick_can ran first, through the physics
    assert result.success, result  # SUCCESS by the toy's own check
    assert not result.timed_out


def test_the_toy_skills_check_is_what_ends_it(toy_skill: SimSkill) -> None:
    rig = sim_rig("dining", 0)
    start = SkillStart.capture(rig.world)
    assert not toy_skill.success(rig.world, start)  # nothing in the right hand, no palm over the can
