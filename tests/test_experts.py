"""The scripted experts: each working expert succeeds (by the world's success check) on three
layouts and one out-of-distribution layout; the factory's fallbacks; the reaction hook."""

from __future__ import annotations

from dataclasses import replace

import pytest
from conftest import EXPERT_PERTURBATION

from rhino_bt.eval.episode import run_episode
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.policies.experts import ExpertPolicies
from rhino_bt.policies.experts.base import ClearingIdle, ScriptedExpert
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.policies.sim_standin import ReachStandInPolicy
from rhino_bt.policies.standin import ReturnToStartPolicy
from rhino_bt.robots.h1 import H1
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.sim.world import build_world

WORKING = {
    "pick_can": "dining",
    "place_can": "dining",
    "pick_sponge": "dining",
    "place_sponge": "dining",
    "pick_stamp": "office",
    "place_stamp": "office",
}
"""Skills whose expert works here (stamp_paper and toggle_lamp: tests/test_experts_office.py)."""
CASES = [(skill, sc, seed, False) for skill, sc in WORKING.items() for seed in (0, 1, 2)] + [
    (skill, sc, 100, True) for skill, sc in WORKING.items()
]


def test_working_skills_have_experts() -> None:
    assert set(WORKING) <= set(SKILLS)


@pytest.mark.parametrize(("skill", "scenario", "seed", "ood"), CASES)
def test_expert_succeeds(skill: str, scenario: str, seed: int, ood: bool) -> None:
    result = run_episode(scenario, skill, layout_seed=seed, person_seed=seed % 4, ood=ood, perturb=EXPERT_PERTURBATION)
    assert result.prepared
    assert result.success, result
    assert not result.timed_out
    assert 2.0 <= result.time_s < 15.0


@pytest.mark.slow
@pytest.mark.parametrize("skill", sorted(WORKING))
def test_expert_sweep(skill: str) -> None:
    wins = sum(
        run_episode(WORKING[skill], skill, layout_seed=s + (100 if ood else 0), person_seed=s, ood=ood).success
        for ood in (False, True)
        for s in range(10)
    )
    assert wins >= 18


def test_factory_kinds_and_fallback() -> None:
    sc = resolve_scenario("office")
    world = build_world("office", seed=0)
    factory = ExpertPolicies(world, H1Kinematics(), H1)
    assert isinstance(factory.policy_for(sc.skills["pick_stamp"]), ScriptedExpert)
    assert isinstance(factory.policy_for(sc.skills["idle"]), ClearingIdle)  # clears the table, then idles
    assert isinstance(factory.return_policy(sc.skills["pick_stamp"]), ReturnToStartPolicy)
    unregistered = replace(sc.skills["pick_stamp"], name="polish_stamp")  # a skill the simulation cannot do
    assert unregistered.name not in SKILLS
    assert isinstance(factory.policy_for(unregistered), ReachStandInPolicy)  # reaches, grasps nothing


def test_stamp_paper_has_the_hand_over_paper_reaction() -> None:
    sc = resolve_scenario("office")
    world = build_world("office", seed=0)
    expert = ExpertPolicies(world, H1Kinematics(), H1).policy_for(sc.skills["stamp_paper"])
    assert isinstance(expert, ScriptedExpert)
    assert [r.name for r in expert.reactions] == ["hand_over_paper"]
    assert not expert.reactions[0].trigger(expert)  # no human in this world


def test_pick_can_has_the_human_took_can_reaction() -> None:
    sc = resolve_scenario("dining")
    world = build_world("dining", seed=0)
    expert = ExpertPolicies(world, H1Kinematics(), H1).policy_for(sc.skills["pick_can"])
    assert isinstance(expert, ScriptedExpert)
    names = [r.name for r in expert.reactions]
    assert names == ["human_took_can"]
    world.hold("can", "human_left")
    assert expert.reactions[0].trigger(expert)


def test_idle_keeps_a_held_plate_where_the_clearing_left_it() -> None:
    # a hand holding the plate tucked behind the table's edge: the profile's idle pose would
    # hang the arm and bring the plate's rim down onto the table's edge; idle keeps it up
    import numpy as np

    from rhino_bt.backends.mujoco_sim import MujocoSimBackend
    from rhino_bt.policies.base import PolicyInput
    from rhino_bt.signals import Command
    from rhino_bt.sim.layout import TABLE_TOP

    kin = H1Kinematics()
    world = build_world("dining", seed=0)
    sc = resolve_scenario("dining")
    idle = ClearingIdle(world, kin, H1, "idle")
    tucked = idle.reach(H1.idle_pose({"left": "plate"}), "left", np.array([0.05, 0.25, 1.17]))
    world.set_robot_q(tucked)
    world.set_ctrl(tucked)
    world.step()
    palm = world.palm_pos("left")
    world.set_object_pose("plate", (palm[0] + 0.08, palm[1], palm[2] - 0.04))
    assert world.grasp is not None
    world.grasp.engage("robot_left", "plate")
    world.hold("plate", "robot_left")
    backend = MujocoSimBackend(world, H1, None, sc.period_s)
    occupancy = {"left": "plate", "right": "empty"}
    idle.reset(sc.skills["idle"], backend.read(0.0), tucked)
    lowest = np.inf
    for k in range(120):  # 4 s: the clearing moves (none here) and the rest pose
        t = k * sc.period_s
        out = idle.step(PolicyInput(backend.read(t), t, occupancy))
        backend.write(Command(out.q, source="idle"))
        lowest = min(lowest, float(world.object_pos("plate")[2]))
    arm = H1.arm_group("left").slice
    assert np.allclose(out.q[arm], tucked[arm])  # the holding arm stays where it was
    assert world.holder_of("plate") == "robot_left"
    assert lowest > TABLE_TOP + 0.1  # never down on the table


def test_idle_brings_a_tucked_arm_down_behind_the_table_edge() -> None:
    # a tuck left after a handshake on another inverse-kinematics branch than the hanging arm:
    # one joint-space move to the idle pose swung the hand forward onto the table top, where it
    # took the sponge beside it; idle first goes down along a line behind the edge
    import numpy as np

    from rhino_bt.backends.mujoco_sim import MujocoSimBackend
    from rhino_bt.policies.base import PolicyInput
    from rhino_bt.policies.experts.base import TABLE_EDGE_X
    from rhino_bt.signals import Command
    from rhino_bt.sim.layout import TABLE_TOP

    kin = H1Kinematics()
    world = build_world("dining", seed=0)
    sc = resolve_scenario("dining")
    idle = ClearingIdle(world, kin, H1, "idle")
    tucked = H1.idle_pose({})
    arm = H1.arm_group("right").slice
    tucked[arm] = [0.64, -0.88, 0.64, -0.72, -0.64]  # the palm at (0.05, -0.22, 1.17), behind the edge
    world.set_robot_q(tucked)
    backend = MujocoSimBackend(world, H1, None, sc.period_s)
    idle.reset(sc.skills["idle"], backend.read(0.0), tucked)
    bodies = [world.model.body(f"R_{f}").id for f in ("hand_base_link", "index_intermediate", "pinky_intermediate")]
    furthest = -np.inf
    for k in range(150):  # 5 s
        t = k * sc.period_s
        out = idle.step(PolicyInput(backend.read(t), t, {"left": "empty", "right": "empty"}))
        backend.write(Command(out.q, source="idle"))
        hand = world.data.xpos[bodies]
        low = hand[hand[:, 2] < TABLE_TOP + 0.03]
        if len(low):
            furthest = max(furthest, float(low[:, 0].max()))
    assert furthest < TABLE_EDGE_X  # expected: the hand never over the table below its top
    assert np.allclose(out.q[arm], H1.idle_pose({})[arm])  # and then the idle pose
    assert world.palm_pos("right")[2] < TABLE_TOP - 0.05
