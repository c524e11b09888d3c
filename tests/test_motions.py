"""The motion experts: they follow the human, within the joint ranges and speed limits."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import functools
import math

import numpy as np
import pytest

from rhino_bt.policies.base import PolicyInput
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.scenario import IntentionEvent
from rhino_bt.signals import Observation, RobotState

GESTURE = {
    "shake_hands": "shaking_hand",
    "wave": "waving",
    "cheers": "cheers",
    "take_photo": "taking_photo",
    "thumb_up": "thumbup",
    "spread_hands": "spreading_hands",
}
PROFILE = PROFILES["h1"]


def run(skill: str, seed: int, seconds: float = 5.0, root: tuple[float, float] | None = None):  # type: ignore[no-untyped-def]
    import rhino_bt.sim.human as human_module
    from rhino_bt.policies.experts.motions import motion_expert
    from rhino_bt.robots.kinematics import H1Kinematics
    from rhino_bt.sim import gestures as G
    from rhino_bt.sim.human import LeaderHuman, Person
    from rhino_bt.sim.world import build_world

    person = Person.sample(seed)
    original = human_module.add_human
    if root is not None:  # the human standing elsewhere (build_world imports add_human when called)
        human_module.add_human = functools.partial(original, root=G.Root(root[0], root[1], math.pi))  # type: ignore[assignment]
    try:
        world = build_world("dining", seed=0, person=person)
    finally:
        human_module.add_human = original  # type: ignore[assignment]
    q0 = PROFILE.idle_pose({"right": "can"} if skill == "cheers" else {})
    world.set_robot_q(q0)
    human = LeaderHuman(world.model, world.data, person, [IntentionEvent(0.3, GESTURE[skill], seconds)], "dining")
    human.step(0.0)
    policy = motion_expert(skill, world, H1Kinematics(), PROFILE, human)
    policy.reset(None, Observation(0.0, RobotState(world.robot_q(), world.robot_dq()), None), q0)  # type: ignore[arg-type]
    m, d = world.model, world.data
    sites = [
        m.site(f"human_{s}_{k}").id
        for s in ("left", "right")
        for k in ("wrist", "thumb_tip", "index_tip", "middle_tip", "pinky_tip")
    ]
    t, rows, commands = 0.0, [], []
    while t < seconds:
        out = policy.step(PolicyInput(Observation(t, RobotState(world.robot_q(), world.robot_dq()), None), t, {}))
        assert out.progress is None
        commands.append(out.q)
        world.set_ctrl(out.q)
        world.step(17)
        t += 17 * 0.002
        human.step(t)
        rows.append(
            (t, world.palm_pos("right"), d.site_xpos[sites].copy(), d.geom_xpos[m.geom("human_bottle").id].copy())
        )
    return rows, np.array(commands), policy


@pytest.mark.parametrize("skill", list(GESTURE))
def test_commands_within_ranges_and_speed_limits(skill: str) -> None:
    _, q, _ = run(skill, 2, seconds=3.0)
    assert np.all(q >= PROFILE.lower - 1e-9) and np.all(q <= PROFILE.upper + 1e-9)
    speed = np.abs(np.diff(q, axis=0)) * 30.0
    assert np.all(speed <= PROFILE.velocity * 1.0001)


@pytest.mark.parametrize("seed", [0, 1])
def test_wave_follows_the_human_rhythm(seed: int) -> None:
    from rhino_bt.policies.experts.motions import estimate_rhythm

    rows, _, _ = run("wave", seed, seconds=5.0)
    t = np.array([r[0] for r in rows])
    late = t > 2.0
    robot_f, _, robot_amp = estimate_rhythm(t[late], np.array([r[1][1] for r in rows])[late])
    human_f, _, _ = estimate_rhythm(t[late], np.array([r[2][5, 1] for r in rows])[late])
    assert robot_amp > 0.02
    assert abs(robot_f - human_f) <= 0.3 * human_f


def _palm_gaps(rows, bottle: bool, start: float = 2.5, end: float = 4.5) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The robot palm's distance to the human's hand (or bottle) while the human offers it."""
    gaps = []
    for t, palm, points, bottle_pos in rows:
        if not start <= t <= end:
            continue
        if bottle:
            gaps.append(float(np.linalg.norm(palm - bottle_pos)))
        else:
            hand = int(np.argmin([points[0, 0], points[5, 0]]))
            gaps.append(float(np.linalg.norm(palm - 0.5 * (points[5 * hand] + points[5 * hand + 3]))))
    return np.array(gaps)


@pytest.mark.parametrize(("seed", "root"), [(0, (1.0, 0.05)), (1, (1.05, -0.05)), (2, None), (3, None)])
def test_shake_hands_meets_the_human_hand(seed: int, root: tuple[float, float] | None) -> None:
    """The fingers meet the human's hand while the wrist (the last safety key point) stays
    outside the supervisor's 0.10 m of every human hand point: the handshake is never paused."""
    from rhino_bt.robots.kinematics import H1Kinematics

    rows, commands, policy = run("shake_hands", seed, seconds=5.0, root=root)
    gaps = _palm_gaps(rows, bottle=False)
    assert gaps.size > 30 and gaps.max() < 0.16, f"palm to hand {gaps.min():.3f}..{gaps.max():.3f} m"
    kinematics = H1Kinematics()
    pelvis = policy.motion.view.pelvis
    fingers = [f"R_{f}_intermediate" for f in ("index", "middle", "ring", "pinky")]
    for (t, _, points, _), q in zip(rows, commands, strict=True):
        if not 2.5 <= t <= 4.5:
            continue
        human = points - pelvis
        clearance = np.linalg.norm(kinematics.key_points(q)[:, None] - human[None], axis=2).min()
        assert clearance > 0.105, f"a robot key point {clearance:.3f} m from the human's hand at t={t:.2f}"
        frames = kinematics.link_frames(q)
        reach = min(float(np.linalg.norm(human - frames[f][:3, 3], axis=1).min()) for f in fingers)
        assert reach < 0.08, f"the robot's fingers {reach:.3f} m from the human's hand at t={t:.2f}"


@pytest.mark.parametrize(("seed", "root"), [(0, (1.0, 0.05)), (1, (1.05, -0.05)), (2, None), (3, None)])
def test_cheers_meets_the_bottle(seed: int, root: tuple[float, float] | None) -> None:
    rows, _, _ = run("cheers", seed, seconds=5.0, root=root)
    gaps = _palm_gaps(rows, bottle=True)
    assert gaps.size > 30 and gaps.max() < 0.12, f"can hand to bottle {gaps.min():.3f}..{gaps.max():.3f} m"


def test_a_motion_started_over_the_table_first_lifts_the_hand_then_draws_it_back() -> None:
    # wave right after a pick: the right hand low over the table beside the objects; one
    # joint-space move to the wave pose would sweep them, so the hand goes up, then back
    from rhino_bt.policies.experts.base import TRANSIT_Z, ScriptedExpert
    from rhino_bt.policies.experts.motions import motion_expert
    from rhino_bt.robots.kinematics import H1Kinematics
    from rhino_bt.sim.world import build_world

    world = build_world("dining", seed=0)
    kinematics = H1Kinematics()
    helper = ScriptedExpert(world, kinematics, PROFILE, "idle")
    low = helper.reach(PROFILE.idle_pose({}), "right", np.array([0.36, -0.12, 1.06]))
    world.set_robot_q(low)
    policy = motion_expert("wave", world, kinematics, PROFILE, None)
    policy.reset(None, Observation(0.0, RobotState(low, world.robot_dq()), None), low)  # type: ignore[arg-type]
    palms, t = [], 0.0
    while t < 3.0:
        out = policy.step(PolicyInput(Observation(t, RobotState(world.robot_q(), world.robot_dq()), None), t, {}))
        world.set_ctrl(out.q)
        world.step(17)
        t += 17 * 0.002
        palms.append(world.palm_pos("right").copy())
    palm = np.array(palms)
    back = int(np.argmax(palm[:, 0] < 0.15))  # the first tick the hand is off the table
    assert back > 0, "the hand never left the table"
    assert palm[:back, 2].max() >= TRANSIT_Z - 0.03  # it rose before it came back
    assert palm[: max(1, back // 3), 0].min() > 0.3  # and rose where it was, not swinging back


def _tilt_deg(quat: np.ndarray) -> float:
    """How far an object's z axis is turned from up (degrees)."""
    x, y = quat[1], quat[2]
    return float(np.degrees(np.arccos(np.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0))))


@pytest.mark.parametrize("seed", [0, 1])
def test_cheers_brings_the_held_can_to_the_bottle_upright(seed: int) -> None:
    # a palm-only solve leaves the hand's turn free: reaching for a bottle still far away (the
    # person raises it at 9 s), the can turned 116 degrees, and was put down lying
    from rhino_bt.eval.support import resolve_scenario
    from rhino_bt.policies.experts import ExpertPolicies
    from rhino_bt.policies.experts.motions import motion_expert
    from rhino_bt.robots.kinematics import H1Kinematics
    from rhino_bt.sim.human import LeaderHuman, Person
    from rhino_bt.sim.world import build_world

    person = Person.sample(seed)
    world = build_world("dining", seed=seed, person=person)
    kinematics = H1Kinematics()
    human = LeaderHuman(world.model, world.data, person, [IntentionEvent(9.0, "cheers", 6.0)], "dining")
    human.step(0.0)

    def observe(t: float) -> PolicyInput:
        return PolicyInput(Observation(t, RobotState(world.robot_q(), world.robot_dq()), None), t, {})

    def run(policy: object, t: float, until: float, after=None) -> float:  # type: ignore[no-untyped-def]
        while t < until:
            out = policy.step(observe(t))  # type: ignore[attr-defined]
            world.set_ctrl(out.q)
            world.step(17)
            t += 17 * 0.002
            human.step(t)
            if after is not None:
                after(t)
            if out.progress is not None and out.progress >= 1.0:
                break
        return t

    pick = ExpertPolicies(world, kinematics, PROFILE).policy_for(resolve_scenario("dining").skills["pick_can"])
    pick.reset(None, observe(0.0).observation, world.robot_q())  # type: ignore[arg-type]
    t = run(pick, 0.0, 9.0)
    assert world.held_by.get("can") == "robot_right"
    start_tilt = _tilt_deg(world.object_quat("can"))
    cheers = motion_expert("cheers", world, kinematics, PROFILE, human)
    cheers.reset(None, observe(t).observation, world.robot_q())  # type: ignore[arg-type]
    bottle = world.model.geom("human_bottle").id
    tilts: list[float] = []
    gaps: list[float] = []

    def record(now: float) -> None:
        tilts.append(_tilt_deg(world.object_quat("can")))
        if now > 12.0:
            gaps.append(float(np.linalg.norm(world.palm_pos("right") - world.data.geom_xpos[bottle])))

    run(cheers, t, 14.0, record)
    assert world.grasp is not None and world.grasp.holding("robot_right") == "can"
    # the hand's 5 joints cannot keep it quite upright at the bottle (about 45 degrees at most);
    # past 90 it is put down lying
    assert max(tilts) < 60.0, f"the can turned to {max(tilts):.0f} degrees (from {start_tilt:.0f})"
    assert gaps and max(gaps) < 0.15, f"can hand to bottle up to {max(gaps):.3f} m"
