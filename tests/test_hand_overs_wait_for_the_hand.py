"""A hand-over waits for the robot's hand, not for a time: the simulated person keeps holding out
what they hand over while a robot palm is near it."""

from __future__ import annotations

import numpy as np

from rhino_bt.policies.experts.base import TableClearance
from rhino_bt.robots.h1 import H1
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.scenario import IntentionEvent
from rhino_bt.sim.human import LeaderHuman, Person
from rhino_bt.sim.world import build_world


def _offering_after(seconds: float, robot_near: bool) -> set[str]:
    person = Person.sample(2)
    world = build_world("office", seed=0, person=person)
    pelvis = world.data.xpos[world.model.body("pelvis").id].copy()
    human = LeaderHuman(
        world.model, world.data, person, [IntentionEvent(0.5, "handing_cap", 1.0)], "office",
        holding={"cap": "left"}, base_pos=tuple(pelvis), offer_timeout_s=2.0,
    )
    reach = TableClearance(world, H1Kinematics(), H1, "idle")
    for t in np.arange(0.0, seconds, 1 / 30):
        human.step(float(t))
        if robot_near and t > 1.0:  # a robot palm a few cm from the cap held out, as a hand-over's approach
            near = world.object_pos("cap") + np.array([-0.1, 0.0, 0.05])
            world.set_robot_q(reach.reach(world.robot_q(), "left", near))
    return human.offering


def test_an_offer_nobody_comes_for_lapses_after_its_timeout() -> None:
    assert _offering_after(3.0, robot_near=False) == {"cap"}
    assert _offering_after(5.0, robot_near=False) == set()  # 1.5 s gesture end + 2 s timeout passed


def test_the_human_keeps_offering_while_a_robot_palm_is_near() -> None:
    assert _offering_after(5.0, robot_near=True) == {"cap"}  # the timeout counts from the robot's last approach


def test_a_safety_hold_keeps_what_the_robot_holds_out_held_out() -> None:
    # the person's hand that comes to take the tissue is inside the safety distance: the guard
    # holds the arm, the hand-over expert is not stepped, and the offer must not lapse
    from rhino_bt.backends.mujoco_sim import MujocoSimBackend
    from rhino_bt.signals import Command

    for hold, offered in ((True, True), (False, False)):
        world = build_world("dining", seed=0)
        world.hold("tissue", "robot_left")
        world.offer("tissue")
        backend = MujocoSimBackend(world, H1, None, 1 / 30)
        for _ in range(15):  # half a second of held (or plain) commands, nobody saying the offer
            backend.write(Command(world.robot_q(), hold=hold))
        assert world.offering("tissue") is offered
