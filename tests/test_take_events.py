"""Hand-overs with the script's human (`take` events, the grasp rules): the human takes what the
robot holds out, and only then; the robot takes from the human only what the human holds out."""

from __future__ import annotations

import os

from conftest import world_script, world_script_errors

os.environ.setdefault("MUJOCO_GL", "egl")


from rhino_bt.scenario import TakeEvent


def _leader(world, person, events, scenario: str, **kw):  # type: ignore[no-untyped-def]
    """The script's human in ``world``, wired to its hand-over bookkeeping as in ``run_sim``."""
    from rhino_bt.sim.human import LeaderHuman

    return LeaderHuman(
        world.model,
        world.data,
        person,
        events,
        scenario,
        on_hold=world.hold,
        offered=world.offering,
        holder_of=world.holder_of,
        **kw,
    )


def _close_right_hand(world) -> None:  # type: ignore[no-untyped-def]
    """The robot's right fingers closed, measured and commanded: a closed hand keeps its grasp."""
    from rhino_bt.policies.experts.base import HAND_CLOSED
    from rhino_bt.robots.h1 import H1

    closed = world.robot_q()
    closed[H1.groups["right_hand"].slice] = HAND_CLOSED
    world.set_robot_q(closed)
    world.set_ctrl(closed)


def test_dsl_accepts_take_events_with_a_default_wait() -> None:
    s = world_script("dining", "  - {t: 3.0, take: plate, within_s: 6}\n  - {t: 9.0, take: tissue}\n")
    assert s.timeline == (TakeEvent(3.0, "plate", 6.0), TakeEvent(9.0, "tissue", 10.0))


def test_dsl_rejects_bad_take_events() -> None:
    rejected = world_script_errors("dining", "  - {t: 3.0, take: plat}\n")
    assert "the robot hands over no 'plat' (did you mean 'plate'?)" in rejected
    assert "'cap' is in the office world" in world_script_errors("dining", "  - {t: 3.0, take: cap}\n")
    assert "within_s" in world_script_errors("dining", "  - {t: 3.0, take: plate, within_s: 0}\n")
    assert "within_s belongs to take events only" in world_script_errors(
        "dining", "  - {t: 3.0, intention: palmup, within_s: 2}\n"
    )


def _world_with_plate_in_the_robots_hand():  # type: ignore[no-untyped-def]
    from rhino_bt.sim.human import Person
    from rhino_bt.sim.world import build_world

    person = Person.sample(0)
    world = build_world("dining", seed=0, person=person)
    world.set_object_pose("plate", (0.42, 0.06, 1.16))
    world.hold("plate", "robot_left")
    human = _leader(world, person, [TakeEvent(0.5, "plate", within_s=5.0)], "dining")
    return world, human


def _right_index_tip(world) -> float:  # type: ignore[no-untyped-def]
    import numpy as np

    tip = world.data.site_xpos[world.model.site("human_right_index_tip").id]
    return float(np.linalg.norm(tip - world.object_pos("plate")))


def test_the_human_reaches_only_while_the_robot_offers() -> None:
    world, human = _world_with_plate_in_the_robots_hand()
    far = []
    for k in range(60):  # two seconds, no offer: the hand stays at rest
        t = k / 30
        world.data.time = t
        human.step(t)
        far.append(_right_index_tip(world))
    assert min(far) > 0.3
    near = []
    for k in range(60, 120):  # the robot says it holds the plate out, every tick
        t = k / 30
        world.data.time = t
        world.offer("plate")
        human.step(t)
        near.append(_right_index_tip(world))
    assert min(near) < 0.08  # the fingertip at the plate, 4 cm past its centre


def test_an_offer_lapses_when_no_longer_said() -> None:
    world, _ = _world_with_plate_in_the_robots_hand()
    world.data.time = 1.0
    world.offer("plate")
    assert world.offering("plate")
    world.data.time = 1.2
    assert not world.offering("plate")  # the skill stopped saying it
    world.data.time = 1.0
    world.hold("plate", "human_right")
    assert not world.offering("plate")  # nobody offers what the human already holds


def test_a_hand_reaching_in_for_the_safety_distance_takes_nothing() -> None:
    # a hand_near event brings the human's hand right to the robot's: an intrusion, not a
    # hand-over; the robot keeps the sponge it holds, even while it holds it out
    import numpy as np

    from rhino_bt.scenario import HandNearEvent
    from rhino_bt.sim.grasp import HUMAN_TAKE_M
    from rhino_bt.sim.human import Person
    from rhino_bt.sim.world import build_world

    person = Person.sample(0)
    world = build_world("dining", seed=0, person=person)
    _close_right_hand(world)
    world.set_object_pose("sponge", (0.42, -0.1, 1.16))
    assert world.grasp is not None
    world.grasp.engage("robot_right", "sponge")
    world.hold("sponge", "robot_right")
    human = _leader(
        world, person, [HandNearEvent(0.2, 2.0)], "dining", robot_point_fn=lambda: world.object_pos("sponge")
    )
    world.grasp.human = human
    nearest, busy = np.inf, set()
    for k in range(75):
        t = k / 30
        world.offer("sponge")  # even held out, it is not taken by an intruding hand
        human.step(t)
        world.step(round((1 / 30) / float(world.model.opt.timestep)))
        palm = world.grasp.human_palm("human_left")
        assert palm is not None
        nearest = min(nearest, float(np.linalg.norm(palm - world.object_pos("sponge"))))
        busy |= human.busy_hands
    assert nearest < HUMAN_TAKE_M  # a free hand this close would have taken it
    assert world.holder_of("sponge") == "robot_right"
    assert "left" in busy  # the reaching hand counts as busy


def test_a_handshake_with_the_hand_that_carries_the_book_takes_nothing() -> None:
    # the human shakes hands with the hand that holds the book it was given: the robot's
    # fingers close on the book as well, but the human does not let go of what it does not
    # hold out (only a handing gesture's object passes to a closing robot hand)
    from rhino_bt.policies.base import PolicyInput
    from rhino_bt.policies.experts.motions import motion_expert
    from rhino_bt.robots.h1 import H1
    from rhino_bt.robots.kinematics import H1Kinematics
    from rhino_bt.scenario import IntentionEvent
    from rhino_bt.signals import Observation, RobotState
    from rhino_bt.sim.human import Person
    from rhino_bt.sim.world import build_world

    person = Person.sample(2)
    world = build_world("office", seed=1, person=person)
    q0 = H1.idle_pose({})
    world.set_robot_q(q0)
    human = _leader(world, person, [IntentionEvent(0.3, "shaking_hand", 4.0)], "office", holding={"book": "right"})
    assert world.grasp is not None
    world.grasp.human = human
    human.step(0.0)
    policy = motion_expert("shake_hands", world, H1Kinematics(), H1, human)
    policy.reset(None, Observation(0.0, RobotState(world.robot_q(), world.robot_dq()), None), q0)  # type: ignore[arg-type]
    t, closed_on_book, holders = 0.0, 0, set()
    while t < 5.0:
        out = policy.step(PolicyInput(Observation(t, RobotState(world.robot_q(), world.robot_dq()), None), t, {}))
        world.set_ctrl(out.q)
        world.step(17)
        t += 17 * 0.002
        human.step(t)
        cmd, _ = world.grasp.closure("robot_right")
        closed_on_book += int(cmd > 0.5 and world.grasp.touching("robot_right", "book"))
        holders.add(world.holder_of("book"))
    assert human.offering == set()
    assert closed_on_book > 0  # the robot's closing fingers did touch the book
    assert holders == {"human_right"}  # and the human kept it throughout


def test_a_free_human_hand_takes_only_what_the_robot_holds_out() -> None:
    # the left hand mimes handing the cap (it is on its rack) right where the robot holds the
    # stamp: the human takes nothing until the robot says it holds the stamp out
    import numpy as np

    from rhino_bt.scenario import IntentionEvent
    from rhino_bt.sim.grasp import HUMAN_TAKE_M
    from rhino_bt.sim.human import Person
    from rhino_bt.sim.world import build_world

    person = Person.sample(0)
    world = build_world("office", seed=0, person=person)
    human = _leader(world, person, [IntentionEvent(0.2, "handing_cap", 3.0)], "office")
    assert world.grasp is not None
    world.grasp.human = human
    tick = round((1 / 30) / float(world.model.opt.timestep))
    t = 0.0
    while t < 1.2:  # the hand out, empty
        t += 1 / 30
        human.step(t)
    palm = world.grasp.human_palm("human_left")
    assert palm is not None
    _close_right_hand(world)
    world.set_object_pose("stamp", tuple(palm))
    world.grasp.engage("robot_right", "stamp")  # held by the robot, in the human's open hand
    nearest, holders = np.inf, set()
    for _ in range(20):
        t += 1 / 30
        world.data.time = t
        human.step(t)
        world.step(tick)
        here = world.grasp.human_palm("human_left")
        assert here is not None
        nearest = min(nearest, float(np.linalg.norm(here - world.object_pos("stamp"))))
        holders.add(world.holder_of("stamp"))
    assert nearest < HUMAN_TAKE_M  # a hand this close takes what is held out to it
    assert holders == {"robot_right"}  # but nothing was
    for _ in range(5):
        t += 1 / 30
        world.data.time = t
        world.offer("stamp")
        human.step(t)
        world.step(tick)
    assert world.holder_of("stamp") == "human_left"  # held out: taken
