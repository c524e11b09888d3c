"""The dining scenario's scripted experts (rhino_bt.policies.experts.dining): each registered expert
succeeds on three layouts and one out-of-distribution layout; place_plate_to_stack freezes while a
human hand touches the plate."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import EXPERT_PERTURBATION, sim_rig

from rhino_bt.eval.episode import prepare_start, prerequisites, run_episode, run_skill
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.policies.base import PolicyInput
from rhino_bt.policies.experts import dining as D
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.robots.h1 import H1
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.scenario import DisturbEvent, IntentionEvent
from rhino_bt.signals import Observation, RobotState
from rhino_bt.sim.human import LeaderHuman, Person
from rhino_bt.sim.success import SkillStart
from rhino_bt.sim.world import World, build_world

WORKING = ("pick_plate_from_table", "place_plate_to_stack", "brush_with_sponge")
"""The dining skills whose expert this file sweeps; the hand-over skills (get_plate_from_human,
handover_plate, pick_tissue) are tested in tests/test_experts_handover.py."""
CASES = [(skill, seed, False) for skill in WORKING for seed in (0, 1, 2)] + [(skill, 100, True) for skill in WORKING]


def test_registered_and_prerequisites_come_from_the_occupancy_graph() -> None:
    assert set(WORKING) <= {skill.name for skill in D.SKILLS}
    assert set(WORKING) <= set(SKILLS)
    sc = resolve_scenario("dining")
    assert prerequisites(sc, "place_plate_to_stack") == ("pick_plate_from_table",)
    assert prerequisites(sc, "brush_with_sponge") == ("pick_plate_from_table", "pick_sponge")


@pytest.mark.parametrize(("skill", "seed", "ood"), CASES)
def test_expert_succeeds(skill: str, seed: int, ood: bool) -> None:
    result = run_episode("dining", skill, layout_seed=seed, person_seed=seed % 4, ood=ood, perturb=EXPERT_PERTURBATION)
    assert result.prepared
    assert result.success, result
    assert not result.timed_out
    assert 2.0 <= result.time_s < 15.0
    if skill == "brush_with_sponge":  # periodic: success only after 10 s of unbroken brushing
        assert result.time_s >= 10.0


def test_pick_plate_from_table_leaves_the_tissue_in_its_box() -> None:
    # out-of-distribution layout 0 puts the plate's rim grasp 14 cm from the tissue box: the
    # approach above the rim brushed the tissue out of the box (a neighbour of the goal is no
    # part of the move's goal, ScriptedExpert.sweeps) before the detour over it
    tilt = [0.0]

    def on_step(world: World, human: object, policy: object) -> None:
        z = world.data.xmat[world.objects["tissue"].body_id].reshape(3, 3)[2, 2]
        tilt[0] = max(tilt[0], float(np.degrees(np.arccos(np.clip(z, -1.0, 1.0)))))

    result = run_episode("dining", "pick_plate_from_table", layout_seed=0, person_seed=0, ood=True, on_step=on_step)
    assert result.success
    assert tilt[0] < 10.0  # it was 90: the tissue lay on its side


@pytest.mark.slow
@pytest.mark.parametrize("skill", WORKING)
def test_expert_sweep(skill: str) -> None:
    wins = sum(
        run_episode("dining", skill, layout_seed=s + (100 if ood else 0), person_seed=s, ood=ood).success
        for ood in (False, True)
        for s in range(10)
    )
    assert wins >= 18


def _world_with_human(seed: int = 0) -> tuple[World, LeaderHuman]:
    world = build_world("dining", seed=seed, person=Person.sample(0))
    return world, LeaderHuman.in_world(world, "dining")


def _site(world: World, name: str) -> int:
    return int(mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_SITE, name))


def _move_human(world: World, human: LeaderHuman, site: str, point: np.ndarray) -> None:
    """Shift the whole (kinematic) human rigidly so that ``site`` is at ``point``."""
    offset = point - world.data.site_xpos[_site(world, site)]
    world.data.mocap_pos[human._mocap] += offset
    mujoco.mj_kinematics(world.model, world.data)


def test_touch_trigger_unit() -> None:
    world, human = _world_with_human()
    expert = D.PlacePlateToStack(world, H1Kinematics(), H1, "place_plate_to_stack", human)
    assert not D.human_near_plate(expert)  # the idle human is far away
    top = world.object_pos("plate") + np.array([0.0, 0.0, D.PLATE_HALF_H])
    tip = _site(world, "human_right_index_tip")
    for offset, near, clear in (
        ((0.0, 0.0, 0.02), True, False),  # on the plate
        ((0.12, 0.0, 0.01), True, False),  # just past the rim
        ((0.0, 0.0, 0.055), False, False),  # over it: not touching, not clear yet (hysteresis)
        ((0.0, 0.0, 0.12), False, True),
    ):
        world.data.site_xpos[tip] = top + np.array(offset)
        assert D.human_near_plate(expert) is near, offset
        assert (not D.human_near_plate(expert, D.CLEAR_M)) is clear, offset


def _input(world: World, elapsed: float) -> PolicyInput:
    obs = Observation(t=float(world.data.time), robot=RobotState(q=world.robot_q(), dq=world.robot_dq()), human=None)
    return PolicyInput(obs, elapsed, {})


def test_place_plate_freezes_while_touched() -> None:
    rig = sim_rig("dining", 1, person=0)
    assert prepare_start(rig, "place_plate_to_stack")
    world, human, kin = rig.world, rig.human, rig.kinematics
    expert = D.PlacePlateToStack(world, kin, H1, "place_plate_to_stack", human)
    skill = resolve_scenario("dining").skills["place_plate_to_stack"]
    expert.reset(skill, _input(world, 0.0).observation, world.robot_q())
    away = world.data.mocap_pos[human._mocap].copy()
    elapsed, dt = 0.0, 1.0 / 30.0

    def tick() -> np.ndarray:
        nonlocal elapsed
        out = expert.step(_input(world, elapsed))
        world.set_ctrl(out.q)
        world.step(16)
        elapsed += dt
        return out.q

    for _ in range(30):  # 1 s into the lift
        tick()
    assert expert.reacting is None
    plate = world.object_pos("plate")
    # a fingertip on the rim on the human's side (over the centre, the palm would be close
    # enough to the plate to take it: a free hand there is a hand-over, not a touch)
    _move_human(world, human, "human_right_index_tip", plate + np.array([0.07, 0.0, 0.02]))
    held, where = [], []
    for _ in range(30):
        held.append(tick())
        where.append(world.object_pos("plate").copy())
    assert expert.reacting == "human_touches_plate"
    assert np.allclose(held[0], held[-1])  # frozen: the command does not change
    # the arm catches up with the frozen command within a few ticks, then the plate stays put
    assert np.linalg.norm(where[-1] - where[10]) < 0.01
    world.data.mocap_pos[human._mocap] = away
    mujoco.mj_kinematics(world.model, world.data)
    for _ in range(int(12 / dt)):
        if expert.success():
            break
        tick()
    assert [e[2] for e in expert.reaction_log] == ["start", "end"]
    assert expert.success()


def test_place_plate_freezes_on_touch_plate_disturbance() -> None:
    result = run_episode(
        "dining",
        "place_plate_to_stack",
        layout_seed=0,
        person_seed=0,
        ood=False,
        timeline=[DisturbEvent(0.0, "touch_plate", 2.0)],
    )
    assert [(name, what) for _, name, what in result.reactions] == [
        ("human_touches_plate", "start"),
        ("human_touches_plate", "end"),
    ]
    assert result.success, result


@pytest.mark.parametrize(("seed", "ood"), [(0, False), (101, True)])
def test_get_plate_from_offering_human(seed: int, ood: bool) -> None:
    """The expert takes the plate a human holds out (handing_plate), with a human built here."""
    rig = sim_rig("dining", seed, ood, person=seed % 4 if not ood else seed)
    human = rig.play([IntentionEvent(0.0, "handing_plate", 4.0)], {"plate": "right"})
    world = rig.world
    start = SkillStart.capture(world)
    expert = D.GetPlateFromHuman(world, H1Kinematics(), H1, "get_plate_from_human", human)
    outcome = run_skill(rig, "get_plate_from_human", policy=expert)
    assert not outcome.timed_out and outcome.time_s < 10.0
    assert SKILLS["get_plate_from_human"].success(world, start)
    for _ in range(30):  # the human lets go once the robot has held the plate a while
        world.step(16)
        human.step(float(world.data.time))
    assert SKILLS["get_plate_from_human"].success(world, start)
    assert world.holder_of("plate") == "robot_left" and not human.holding


def test_place_plate_slides_out_from_under_a_released_plate_before_rising() -> None:
    # fingers that reach under the released plate (a plate taken turned from the human sat on
    # them) lifted it off the stack again on the way up: the hand first slides out level
    world = build_world("dining", seed=0)
    expert = D.PlacePlateToStack(world, H1Kinematics(), H1, "place_plate_to_stack")
    plate = world.object_pos("plate")
    q = world.robot_q()
    inside = expert.reach(q, "left", plate + np.array([-D.PLATE_RADIUS + 0.04, 0.0, 0.03]))
    fingers = expert.hand_points(inside, "left")[1:]
    assert np.any(np.linalg.norm(fingers[:, :2] - plate[:2], axis=1) < D.PLATE_RADIUS)
    assert np.any(fingers[:, 2] < plate[2])  # fingers hang below the plate's centre, inside its rim
    phases = list(expert.slide_out_phases(inside))
    assert phases and all(p.name.startswith("slide_out_") for p in phases)
    end = phases[-1].target
    out = expert.hand_points(end, "left")[1:]
    assert np.all(np.linalg.norm(out[:, :2] - plate[:2], axis=1) > D.PLATE_RADIUS + D.SLIDE_CLEAR_M - 0.01)
    assert abs(expert.palm_of(end, "left")[2] - expert.palm_of(inside, "left")[2]) < 0.01  # level
    # a hand above the plate: nothing to slide out of
    above = expert.reach(q, "left", plate + np.array([0.0, 0.0, 0.15]))
    assert list(expert.slide_out_phases(above)) == []
