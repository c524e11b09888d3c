"""Success checks: each made true and false by setting the simulator state directly."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import rhino_bt.policies.experts  # noqa: F401  (importing it registers the skills)
from rhino_bt.dsl import load_scenario
from rhino_bt.policies.sim_skills import SKILLS, motion_experts
from rhino_bt.robots import h1
from rhino_bt.sim.success import SkillStart
from rhino_bt.sim.world import World, build_world

ROOT = Path(__file__).resolve().parents[1]
Setup = Callable[[World], SkillStart]


@pytest.fixture(scope="module")
def worlds() -> dict[str, World]:
    return {"dining": build_world("dining", seed=0), "office": build_world("office", seed=0)}


def forward(yaw_in: float = 0.0) -> np.ndarray:
    """Both forearms forward (elbow 0: the palms above the table), shoulder yaw turned inward."""
    q = h1.idle_pose({})
    q[h1.JOINT_NAMES.index("left_elbow_joint")] = 0.0
    q[h1.JOINT_NAMES.index("right_elbow_joint")] = 0.0
    q[h1.JOINT_NAMES.index("left_shoulder_yaw_joint")] = -yaw_in
    q[h1.JOINT_NAMES.index("right_shoulder_yaw_joint")] = yaw_in
    return q


def start(world: World) -> SkillStart:
    return SkillStart.capture(world)


def at_palm(world: World, name: str, side: str, offset: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
    world.set_robot_q(forward())
    world.set_object_pose(name, world.palm_pos(side) + np.array(offset))


def held(world: World, name: str, holder: str | None) -> SkillStart:
    s = start(world)
    world.hold(name, holder)
    return s


def picked(name: str, side: str) -> Setup:
    def setup(world: World) -> SkillStart:
        s = start(world)
        at_palm(world, name, side)
        return s

    return setup


def untouched(world: World) -> SkillStart:
    return start(world)


def lifted_held(name: str, side: str) -> Setup:
    def setup(world: World) -> SkillStart:
        s = start(world)
        at_palm(world, name, side)
        world.hold(name, f"robot_{side}")
        return s

    return setup


def holder(name: str, who: str | None, at: str | None = None) -> Setup:
    def setup(world: World) -> SkillStart:
        if at is not None:
            at_palm(world, name, at, (0.0, 0.0, 0.0) if name != "plate" else (0.0, 0.0, -0.05))
        return held(world, name, who)

    return setup


def plate_on_stack(dz: float) -> Setup:
    def setup(world: World) -> SkillStart:
        s = start(world)
        stack = world.object_pos("plate_stack")
        world.set_object_pose("plate", stack + np.array([0.01, 0.0, 0.032 + dz]))
        return s

    return setup


def brushing(sponge_dz: float) -> Setup:
    def setup(world: World) -> SkillStart:
        world.hold("plate", "robot_left")
        world.hold("sponge", "robot_right")
        s = start(world)
        world.set_robot_q(forward(yaw_in=0.5))
        left, right = world.palm_pos("left"), world.palm_pos("right")
        plate = (left + right) / 2 + np.array([0.0, 0.0, -0.04])
        world.set_object_pose("plate", plate)
        world.set_object_pose("sponge", [right[0], right[1], plate[2] + sponge_dz])
        return s

    return setup


def cap_on_rack(dxy: float, who: str | None = None) -> Setup:
    def setup(world: World) -> SkillStart:
        s = start(world)
        rack = world.object_pos("hat_rack")
        world.set_object_pose("cap", rack + np.array([dxy, 0.0, 0.28]))
        world.hold("cap", who)
        return s

    return setup


def marks(n: int) -> Setup:
    def setup(world: World) -> SkillStart:
        s = start(world)
        world.stamp_marks += n
        return s

    return setup


def lamp(toggle: bool) -> Setup:
    def setup(world: World) -> SkillStart:
        s = start(world)
        if toggle:
            world.set_lamp(not world.lamp_on)
        return s

    return setup


def knock(name: str) -> Setup:
    def setup(world: World) -> SkillStart:
        s = start(world)
        world.set_object_pose(name, world.object_pos(name) + np.array([0.0, 0.1, 0.0]))
        return s

    return setup


def cheers_case(keep: bool) -> Setup:
    def setup(world: World) -> SkillStart:
        at_palm(world, "can", "right")
        world.hold("can", "robot_right")
        s = start(world)
        if not keep:
            world.set_object_pose("can", world.palm_pos("right") + np.array([0.0, 0.0, -0.2]))
        return s

    return setup


CASES: dict[str, tuple[str, list[Setup], list[Setup]]] = {
    # skill: (world, setups that make it true, setups that make it false)
    "pick_can": ("dining", [picked("can", "right"), lifted_held("can", "right")],
                 [untouched, picked("can", "left")]),
    "place_can": ("dining", [untouched], [picked("can", "right"), holder("can", "robot_right")]),
    "get_plate_from_human": ("dining", [holder("plate", "robot_left", at="left")],
                             [holder("plate", "human_left", at="left"), holder("plate", "robot_left")]),
    "place_plate_to_stack": ("dining", [plate_on_stack(0.0)], [untouched, plate_on_stack(0.08)]),
    "pick_plate_from_table": ("dining", [picked("plate", "left")], [untouched, picked("plate", "right")]),
    "handover_plate": ("dining", [holder("plate", "human_right"), holder("plate", "human_left")],
                       [untouched, holder("plate", "robot_left")]),
    "pick_sponge": ("dining", [picked("sponge", "right")], [untouched]),
    "brush_with_sponge": ("dining", [brushing(0.03)], [untouched, brushing(0.2)]),
    "place_sponge": ("dining", [untouched], [picked("sponge", "right"), holder("sponge", "robot_right")]),
    "pick_tissue": ("dining", [holder("tissue", "human_left")], [untouched, holder("tissue", "robot_left")]),
    "settle_cap": ("office", [cap_on_rack(0.0)], [untouched, cap_on_rack(0.2), cap_on_rack(0.0, "robot_right")]),
    "handover_cap": ("office", [holder("cap", "human_right")], [untouched, cap_on_rack(0.0)]),
    "pick_book": ("office", [holder("book", "human_left")], [untouched, holder("book", "robot_left")]),
    "pick_stamp": ("office", [picked("stamp", "right")], [untouched]),
    "stamp_paper": ("office", [marks(1)], [marks(0), marks(2)]),
    "place_stamp": ("office", [untouched], [picked("stamp", "right")]),
    "toggle_lamp": ("office", [lamp(True)], [lamp(False)]),
    "cheers": ("dining", [cheers_case(True)], [cheers_case(False)]),
    **{
        m: ("office" if i % 2 else "dining", [untouched], [knock("stamp" if i % 2 else "sponge"),
                                                            holder("paper" if i % 2 else "can", "robot_right")])
        for i, m in enumerate(("wave", "shake_hands", "take_photo", "thumb_up", "spread_hands"))
    },
}


def test_every_skill_of_both_scenarios_has_a_check() -> None:
    for name in ("dining", "office"):
        scenario = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        skills = {s for s in scenario.skills if s != "idle"}
        assert skills <= set(SKILLS), skills - set(SKILLS)
    assert set(motion_experts()) == {"wave", "shake_hands", "take_photo", "thumb_up", "spread_hands", "cheers"}


def test_every_check_has_cases() -> None:
    assert set(CASES) == set(SKILLS)


@pytest.mark.parametrize("skill", sorted(CASES))
def test_check_true_and_false(skill: str, worlds: dict[str, World]) -> None:
    world_name, trues, falses = CASES[skill]
    world = worlds[world_name]
    check = SKILLS[skill].success
    for expected, setups in ((True, trues), (False, falses)):
        for setup in setups:
            world.reset(0)
            s = setup(world)
            assert check(world, s) is expected, f"{skill}: {setup.__qualname__} should give {expected}"


def test_toggle_lamp_is_relative_to_the_start(worlds: dict[str, World]) -> None:
    world = worlds["office"]
    world.reset(0)
    world.set_lamp(False)
    s = SkillStart.capture(world)
    assert not SKILLS["toggle_lamp"].success(world, s)
    world.set_lamp(True)
    assert SKILLS["toggle_lamp"].success(world, s)
