"""The grasp constraint (rhino_bt.sim.grasp): engages only with closed fingers in contact,
releases when the fingers open, and never teleports the object."""

from __future__ import annotations

import numpy as np
import pytest

from rhino_bt.eval.support import resolve_scenario
from rhino_bt.policies.base import PolicyInput
from rhino_bt.policies.experts import ExpertPolicies
from rhino_bt.policies.experts.base import HAND_CLOSED, HAND_OPEN
from rhino_bt.robots.h1 import H1
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.signals import Observation, RobotState
from rhino_bt.sim.grasp import CLOSE_CMD, CLOSE_MEAS, OPEN_CMD
from rhino_bt.sim.world import TIMESTEP, World, build_world


def _observation(world: World) -> Observation:
    return Observation(t=float(world.data.time), robot=RobotState(q=world.robot_q(), dq=world.robot_dq()), human=None)

SUBSTEPS = 17
MAX_JUMP_M = 0.02
TICK_S = SUBSTEPS * TIMESTEP
GRAVITY = 9.81
"""The most an object may move in one 30 Hz tick (it is carried at well under 0.6 m/s)."""


@pytest.fixture(scope="module")
def kinematics() -> H1Kinematics:
    return H1Kinematics()


def test_welds_exist_and_start_inactive() -> None:
    world = build_world("dining", seed=0)
    assert world.grasp is not None
    assert ("robot_right", "can") in world.grasp.eq
    assert not any(world.data.eq_active[i] for i in world.grasp.eq.values())


def test_closed_fingers_in_the_air_grasp_nothing() -> None:
    world = build_world("dining", seed=0)
    q = world.robot_q()
    q[H1.groups["right_hand"].slice] = HAND_CLOSED
    q[H1.groups["left_hand"].slice] = HAND_CLOSED
    world.set_ctrl(q)
    world.step(600)
    assert world.grasp.closure("robot_right")[1] > 1.0
    assert world.grasp.engaged == {}
    assert world.held_by == {}


def test_pick_engages_on_contact_releases_on_open_and_never_teleports(kinematics: H1Kinematics) -> None:
    sc = resolve_scenario("dining")
    skill = sc.skills["pick_can"]
    world = build_world("dining", seed=1)
    policy = ExpertPolicies(world, kinematics, H1).policy_for(skill)
    policy.reset(skill, _observation(world), world.robot_q())
    last = world.object_pos("can")
    engaged_at: int | None = None
    elapsed = 0.0
    for tick in range(300):
        out = policy.step(PolicyInput(_observation(world), elapsed, {}))
        world.set_ctrl(out.q)
        for _ in range(SUBSTEPS):
            before = world.grasp.holding("robot_right")
            world.step()
            now = world.grasp.holding("robot_right")
            if before is None and now == "can":
                cmd, meas = world.grasp.closure("robot_right")
                assert cmd > CLOSE_CMD and meas > 0.0
                assert world.grasp.touching("robot_right", "can")
                engaged_at = tick
        pos = world.object_pos("can")
        assert np.linalg.norm(pos - last) < MAX_JUMP_M, f"the can jumped at tick {tick}"
        last = pos
        elapsed += 1 / 30
        if out.progress is not None and out.progress >= 1.0:
            break
    assert engaged_at is not None
    assert world.held_by.get("can") == "robot_right"
    lifted = world.object_pos("can")[2]
    assert lifted > world.objects["can"].base_z + 0.03
    # open the hand: the weld releases, the can falls under gravity (no jump)
    q = world.data.ctrl[world.robot.actuator_ids].copy()
    q[H1.groups["right_hand"].slice] = HAND_OPEN
    world.set_ctrl(q)
    released = False
    falling_s = 0.0  # a released can falls freely: per tick it may move g * t * dt more
    for _ in range(60):
        for _ in range(SUBSTEPS):
            world.step()
            if world.grasp.holding("robot_right") is None:
                released = True
                assert world.grasp.closure("robot_right")[0] < OPEN_CMD
        if released:
            falling_s += TICK_S
        pos = world.object_pos("can")
        assert np.linalg.norm(pos - last) < MAX_JUMP_M + GRAVITY * falling_s * TICK_S
        last = pos
    assert released
    assert "can" not in world.held_by
    assert world.object_pos("can")[2] < lifted - 0.02


def test_extended_fingers_push_what_they_touch_and_grasp_nothing() -> None:
    # a V-sign (index and middle extended, ring and pinky curled) brushing the sponge took it
    # and carried it through three motions; a finger that is straight holds nothing
    world = build_world("dining", seed=0)
    hand = H1.groups["right_hand"].slice
    v_sign = np.array([1.0, 0.5, 0.0, 0.0, 1.6, 1.6])
    q = world.robot_q()
    q[hand] = v_sign
    world.set_robot_q(q)
    index = world.data.xpos[world.model.body("R_index_intermediate").id]
    ring = world.data.xpos[world.model.body("R_ring_proximal").id]
    away = (index - ring) / np.linalg.norm(index - ring)
    world.set_object_pose("sponge", index + 0.015 * away)  # on the index, clear of the curled ring
    touching = {
        world.model.body(int(world.model.geom_bodyid[g])).name
        for c in world.data.contact[: world.data.ncon]
        for g in (c.geom1, c.geom2)
    }
    assert {"R_index_intermediate", "sponge"} <= touching
    assert not touching & {"R_hand_base_link", "R_thumb_distal", "R_ring_intermediate", "R_pinky_intermediate"}
    cmd, meas = world.grasp.closure("robot_right")
    assert cmd > CLOSE_CMD and meas > CLOSE_MEAS  # the hand counts as closed
    assert not world.grasp.touching("robot_right", "sponge")
    world.grasp.update()
    assert world.grasp.holding("robot_right") is None  # expected: nothing held
    # the same contact with the index curling onto the sponge: the weld engages
    curled = q.copy()
    curled[hand] = HAND_CLOSED
    world.set_ctrl(curled)
    assert world.grasp.touching("robot_right", "sponge")
    world.grasp.update()
    assert world.grasp.holding("robot_right") == "sponge"  # expected: held
