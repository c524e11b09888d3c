"""The simulated leader human: people, the model, timing, reaches, objects, perception."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from rhino_bt.dsl import load_scenario
from rhino_bt.scenario import HandNearEvent, IntentionEvent, PerceptionLostEvent, TimelineEvent
from rhino_bt.sim import gestures as G
from rhino_bt.sim.human import PEOPLE, LeaderHuman, Person, add_human, stand_in_scene
from rhino_bt.sim.perception import FEATURE_DIM, SCENARIO_OBJECTS, feature_vector, project

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def world(
    scenario: str = "dining", person: Person | None = None, ood: bool = False
) -> tuple[mujoco.MjModel, mujoco.MjData, Person]:
    """The stand-in scene with a human, compiled and forwarded."""
    person = person or Person.sample(2)
    spec = stand_in_scene(scenario)
    add_human(spec, person, ood=ood)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, person


def leader(events: list[TimelineEvent], scenario: str = "dining", **kw: object) -> LeaderHuman:
    model, data, person = world(scenario)
    return LeaderHuman(model, data, person, events, scenario, **kw)  # type: ignore[arg-type]


def hand_points(h: LeaderHuman) -> np.ndarray:
    ids = [
        mujoco.mj_name2id(h.model, mujoco.mjtObj.mjOBJ_SITE, f"human_{s}_{p}")
        for s in G.SIDES
        for p in ("wrist", "thumb_tip", "index_tip", "middle_tip", "pinky_tip")
    ]
    out: np.ndarray = h.data.site_xpos[ids].copy()
    return out


# --------------------------------------------------------------------------- people and model


def test_people_are_seeded_and_presets_span_the_ranges() -> None:
    assert Person.sample(3) is PEOPLE[3]
    assert Person.sample(100) == Person.sample(100)
    assert Person.sample(100) != Person.sample(101)
    heights = [p.height for p in PEOPLE]
    assert min(heights) < 0.95 < 1.05 < max(heights)
    assert len({p.seed for p in PEOPLE}) == len(PEOPLE)


def test_add_human_adds_mocap_bodies_and_sites_but_no_dofs() -> None:
    spec = stand_in_scene("dining")
    bare = spec.compile()
    model, _, _ = world("dining")
    assert model.nq == bare.nq and model.nv == bare.nv
    human_bodies = [model.body(i).name for i in range(model.nbody) if model.body(i).name.startswith("human_")]
    assert set(human_bodies) == set(G.body_names())
    assert all(model.body_mocapid[model.body(n).id] >= 0 for n in human_bodies)
    human_geoms = [g for g in range(model.ngeom) if model.body(model.geom_bodyid[g]).name.startswith("human_")]
    assert all(model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0 for g in human_geoms)
    for side in G.SIDES:
        for point in ("wrist", "thumb_tip", "index_tip", "middle_tip", "pinky_tip"):
            assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"human_{side}_{point}") >= 0
    with pytest.raises(ValueError, match="already has a human"):
        add_human(stand_in_scene_with_human(), Person.sample(0))


def stand_in_scene_with_human() -> mujoco.MjSpec:
    spec = stand_in_scene("office")
    add_human(spec, Person.sample(0))
    return spec


def test_ood_changes_the_clothing_colour_only() -> None:
    a, _, p = world("dining", Person.sample(1))
    b, _, _ = world("dining", Person.sample(1), ood=True)
    torso = next(g for g in range(a.ngeom) if a.body(a.geom_bodyid[g]).name == "human_torso")
    assert np.allclose(a.geom_rgba[torso], p.clothing)
    assert not np.allclose(a.geom_rgba[torso], b.geom_rgba[torso])
    assert np.allclose(a.geom_size, b.geom_size)


def test_the_human_must_be_the_model_s_person() -> None:
    model, data, _ = world("dining", Person.sample(1))
    with pytest.raises(ValueError, match="person"):
        LeaderHuman(model, data, Person.sample(2), [], "dining")


def test_every_intention_of_both_scenarios_has_a_gesture() -> None:
    for scenario in ("dining", "office"):
        names = set(load_scenario(SCENARIOS / f"{scenario}.yaml").intentions)
        assert names <= set(G.GESTURES), names - set(G.GESTURES)
    with pytest.raises(ValueError, match="no gesture"):
        leader([IntentionEvent(1.0, "juggling", 1.0)])


# --------------------------------------------------------------------------- timing


def run(h: LeaderHuman, times: np.ndarray) -> np.ndarray:
    out = []
    for t in times:
        h.step(float(t))
        out.append(h.data.mocap_pos.copy())
    return np.array(out)


def test_gestures_are_deterministic_for_a_seed() -> None:
    events: list[TimelineEvent] = [IntentionEvent(0.5, "waving", 2.0), IntentionEvent(3.0, "washing", 2.0)]
    times = np.arange(0.0, 5.5, 1 / 30)
    a = run(leader(events), times)
    b = run(leader(events), times)
    assert np.array_equal(a, b)
    model, data, _ = world("dining", Person.sample(7))
    c = run(LeaderHuman(model, data, Person.sample(7), events, "dining"), times)
    assert a.shape == c.shape and not np.allclose(a, c)


@pytest.mark.parametrize("intention", ["waving", "pointing_can", "cancel", "lie_down", "handing_plate"])
def test_the_gesture_shows_during_its_hold_only(intention: str) -> None:
    t0, hold = 2.0, 2.0
    h = leader([IntentionEvent(t0, intention, hold)])
    idle = leader([])
    for t, showing in [
        (1.0, False),
        (t0 - 0.01, False),
        (t0 + 0.5, True),
        (t0 + 1.5, True),
        (t0 + hold + 0.01, False),
        (6.0, False),
    ]:
        h.step(t)
        idle.step(t)
        gap = float(np.abs(h.data.mocap_pos - idle.data.mocap_pos).max())
        if showing:
            assert gap > 0.1, (t, gap)
            assert h.shown_intention == intention
        else:
            assert gap < 1e-9, (t, gap)
            assert h.shown_intention == "idle"


def test_style_changes_timing_and_size() -> None:
    slow, fast = Person.sample(1), Person.sample(0)
    assert slow.speed < fast.speed and slow.height > fast.height
    pts = {}
    for p in (slow, fast):
        model, data, _ = world("dining", p)
        h = LeaderHuman(model, data, p, [IntentionEvent(1.0, "sit_up", 3.0)], "dining")
        h.step(2.5)
        pts[p.seed] = hand_points(h)
    assert pts[slow.seed][:, 2].max() > pts[fast.seed][:, 2].max() + 0.1


# --------------------------------------------------------------------------- safety events


@pytest.mark.parametrize("point", [(0.40, -0.25, 1.05), (0.30, -0.30, 0.98), (0.45, -0.15, 1.15)])
def test_hand_near_brings_a_hand_within_5_cm_of_the_robot_point(point: tuple[float, float, float]) -> None:
    target = np.array(point)
    h = leader([HandNearEvent(1.0, 1.5)], robot_point_fn=lambda: target)
    h.step(0.5)
    assert np.linalg.norm(hand_points(h) - target, axis=1).min() > 0.3
    h.step(1.75)
    assert np.linalg.norm(hand_points(h) - target, axis=1).min() < 0.05
    h.step(2.6)
    assert np.linalg.norm(hand_points(h) - target, axis=1).min() > 0.3


def test_perception_lost_gives_no_observation() -> None:
    h = leader([PerceptionLostEvent(1.0, 0.5)])
    for t, lost in [(0.9, False), (1.0, True), (1.4, True), (1.5, False)]:
        h.step(t)
        assert (h.observe() is None) == lost, t


# --------------------------------------------------------------------------- objects


def test_attach_moves_an_object_with_the_hand_and_release_lets_go() -> None:
    h = leader([IntentionEvent(0.5, "waving", 3.0)])
    can = h.model.body("can").id
    h.step(0.0)
    h.attach("can", "right")
    offsets = []
    for t in np.arange(0.0, 3.0, 0.1):
        h.step(float(t))
        offsets.append(h.data.xpos[can] - h.data.site_xpos[h.model.site("human_right_wrist").id])
    moved = np.linalg.norm(h.data.xpos[can] - h.model.body_pos[can])
    assert moved > 0.3
    spread = np.linalg.norm(np.array(offsets) - offsets[0], axis=1)
    assert spread.max() < 0.2
    assert h.holding == {"can": "right"}
    h.release("can")
    assert h.holding == {}
    before = h.data.xpos[can].copy()
    h.step(3.2)
    assert np.allclose(h.data.xpos[can], before)
    with pytest.raises(ValueError, match="free joint"):
        h.attach("plate_stack", "left")


def test_a_handing_gesture_takes_its_object_when_it_is_with_the_human() -> None:
    office = leader([IntentionEvent(1.0, "handing_cap", 1.0)], "office")
    office.step(1.5)
    assert office.holding == {"cap": "left"}
    office.step(3.0)
    assert office.shown_intention == "handing_cap"  # offering it until it is taken
    office.release("cap")
    office.step(3.5)
    assert office.shown_intention == "idle"
    dining = leader([IntentionEvent(1.0, "handing_plate", 1.0)])
    dining.step(1.5)
    assert dining.holding == {}  # the plate is on the robot's side: mimed
    held = leader([IntentionEvent(1.0, "handing_plate", 1.0)], holding={"plate": "left"})
    held.step(1.5)
    assert held.holding == {"plate": "right"}


# --------------------------------------------------------------------------- perception


def test_observation_shapes_and_frames() -> None:
    base = np.array([0.0, 0.0, 1.06])
    h = leader([IntentionEvent(0.5, "spreading_hands", 2.0)], base_pos=base)
    h.step(1.5)
    obs = h.observe()
    assert obs is not None and obs.features is not None
    f = obs.features
    assert obs.hand_points.shape == (10, 3)
    assert np.allclose(obs.hand_points, hand_points(h) - base)
    assert f.rotations_6d.shape == (6, 6)
    for r6 in f.rotations_6d:
        a, b = r6[:3], r6[3:]
        assert np.isclose(np.linalg.norm(a), 1) and np.isclose(np.linalg.norm(b), 1) and abs(a @ b) < 1e-9
    assert f.hand_joints.shape == (12,) and f.hand_xy.shape == (2, 2)
    assert np.allclose(f.hand_xy, obs.hand_points[[0, 5], :2])
    assert 0.3 < f.head_z < 0.8  # a head at ~1.6 m, seen from a base at 1.06 m
    # the human stands across the table: hands at positive x, left hand (human's) at -y
    assert obs.hand_points[:, 0].min() > 0.5
    assert obs.hand_points[:5, 1].mean() < obs.hand_points[5:, 1].mean()
    assert set(f.nearest_object) <= set(SCENARIO_OBJECTS["dining"])
    assert f.nearest_distance.shape == (2,) and f.nearest_iou.shape == (2,)
    assert np.all((f.nearest_iou >= 0) & (f.nearest_iou <= 1))
    vec = feature_vector(obs, SCENARIO_OBJECTS["dining"])
    assert vec.shape == (FEATURE_DIM,) == (67,)
    assert np.allclose(vec[:36], f.rotations_6d.reshape(-1))
    assert np.allclose(vec[36:48], f.hand_joints)
    assert np.isclose(vec[52], f.head_z)
    assert vec[53:58].sum() == 1 and vec[60:65].sum() == 1
    assert np.isclose(vec[58], f.nearest_distance[0]) and np.isclose(vec[66], f.nearest_iou[1])
    with pytest.raises(ValueError, match="5-way"):
        feature_vector(obs, ["can"])


def test_iou_is_positive_when_a_hand_holds_an_object_in_view() -> None:
    h = leader([IntentionEvent(0.5, "palmup", 3.0)])
    h.step(0.0)
    h.attach("can", "right")
    h.step(2.0)
    obs = h.observe()
    assert obs is not None and obs.features is not None
    f = obs.features
    assert f.nearest_object[1] == "can"
    assert f.nearest_distance[1] < 0.01
    assert 0.0 < f.nearest_iou[1] <= 1.0
    assert 0.0 <= f.nearest_iou[0] <= 1.0


def test_projection_puts_the_optical_axis_at_the_image_centre() -> None:
    cam_mat = np.eye(3)
    uv, depth = project(np.array([[0.0, 0.0, -2.0], [0.0, 1.0, -2.0]]), np.zeros(3), cam_mat, 90.0, (640, 480))
    assert np.allclose(uv[0], (320, 240)) and np.allclose(depth, 2.0)
    assert np.isclose(uv[1, 1], 240 - 240 * 0.5 / math.tan(math.radians(45)))


def test_cost_of_a_tick_is_small() -> None:
    import time

    h = leader([IntentionEvent(0.0, "washing", 5.0)])
    times = np.arange(0.0, 2.0, 1 / 30)
    start = time.perf_counter()
    for t in times:
        h.step(float(t))
        h.observe()
    per_tick = (time.perf_counter() - start) / len(times)
    assert per_tick < 0.01  # generous: about 0.5-1 ms measured
