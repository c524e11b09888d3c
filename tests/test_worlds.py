"""The MuJoCo worlds: objects, layouts, rest stability, trackers, robot binding, cost."""

from __future__ import annotations

import time

import mujoco
import numpy as np
import pytest

from rhino_bt.robots import h1
from rhino_bt.sim.layout import CLUTTER, REACH_M, SLOTS, TABLE_TOP, footprints_overlap, sample_layout
from rhino_bt.sim.world import SWITCH_TRAVEL_M, World, build_world

DINING = {"can", "plate", "plate_stack", "sponge", "tissue_box", "tissue", "table"}
OFFICE = {"cap", "hat_rack", "shelf", "book", "stamp", "paper", "lamp", "lamp_switch", "table"}
SHOULDER = {"left": np.array([0.0055, 0.15535, 1.06 + 0.42999]), "right": np.array([0.0055, -0.15535, 1.06 + 0.42999])}


@pytest.fixture(scope="module")
def dining() -> World:
    return build_world("dining", seed=0)


@pytest.fixture(scope="module")
def office() -> World:
    return build_world("office", seed=0)


def test_object_names(dining: World, office: World) -> None:
    assert set(dining.objects) == DINING
    assert set(office.objects) == OFFICE
    for world in (dining, office):
        for name, obj in world.objects.items():
            assert world.model.body(name).id == obj.body_id
            assert (obj.qpos_adr is None) == (obj.kind == "fixture")
    assert office.objects["lamp_switch"].kind == "switch"
    assert dining.objects["can"].kind == "free" and dining.objects["table"].kind == "fixture"


def test_cameras_and_palm_sites(dining: World) -> None:
    for cam in ("overview", "head_rgb"):
        assert dining.model.camera(cam).id >= 0
    for site in ("left_palm", "right_palm"):
        assert dining.model.site(site).id >= 0
    assert dining.model.opt.timestep == 0.002


def test_robot_behind_the_table_facing_x(dining: World) -> None:
    pelvis = dining.data.xpos[dining.model.body("pelvis").id]
    assert np.allclose(pelvis, [0.0, 0.0, 1.06])
    table = dining.model.geom("table_top")
    assert dining.data.geom_xpos[table.id][0] - table.size[0] > 0.1  # the table starts in front


def test_robot_touches_nothing_at_idle(dining: World, office: World) -> None:
    for world in (dining, office):
        world.reset(0)
        world.step(20)
        robot = {world.model.body(n).id for n in ("pelvis", "torso_link")} | {
            b for b in range(world.model.nbody) if world.model.body_rootid[b] == world.model.body("pelvis").id
        }
        for c in world.data.contact[: world.data.ncon].geom:
            bodies = {int(world.model.geom_bodyid[g]) for g in c}
            assert not bodies & robot


@pytest.mark.parametrize("name", ["dining", "office"])
@pytest.mark.parametrize("ood", [False, True])
def test_objects_stay_put_for_10_s(name: str, ood: bool) -> None:
    world = build_world(name, seed=4, ood=ood)
    start = {n: world.object_pos(n) for n, o in world.objects.items() if o.kind == "free"}
    world.step(5000)
    for n, p in start.items():
        assert np.linalg.norm(world.object_pos(n) - p) < 0.005, n
    assert world.lamp_on and world.stamp_marks == 0


def test_layouts_are_seeded_and_free_of_overlaps() -> None:
    for world in ("dining", "office"):
        assert sample_layout(world, 3) == sample_layout(world, 3)
        assert sample_layout(world, 3) != sample_layout(world, 4)
        halves = {s.name: s.half_xy for s in SLOTS[world]} | dict(CLUTTER)
        for seed in range(100):
            for ood in (False, True):
                layout = sample_layout(world, seed, ood=ood)
                names = list(layout)
                for i, a in enumerate(names):
                    for b in names[i + 1 :]:
                        assert not footprints_overlap(layout[a], halves[a], layout[b], halves[b], margin=0.0), (a, b)


def test_layouts_keep_objects_within_reach() -> None:
    for world in ("dining", "office"):
        for seed in range(50):
            layout = sample_layout(world, seed)
            for slot in SLOTS[world]:
                if slot.arm not in ("left", "right"):
                    continue
                p = layout[slot.name]
                centre = np.array([p.x, p.y, TABLE_TOP + slot.reach_z])
                assert np.linalg.norm(centre - SHOULDER[slot.arm]) <= REACH_M, (world, seed, slot.name)


def test_reset_relays_the_objects(dining: World) -> None:
    dining.reset(1)
    first = dining.object_pos("can")
    dining.set_object_pose("can", [0.5, 0.0, 1.5])
    dining.reset(2)
    second = dining.object_pos("can")
    dining.reset(1)
    assert np.allclose(dining.object_pos("can"), first)
    assert not np.allclose(first, second)
    assert np.allclose(dining.robot_q(), h1.idle_pose({}))


def test_ood_variant_has_clutter_and_other_colours() -> None:
    plain, ood = build_world("dining", seed=1), build_world("dining", seed=1, ood=True)
    assert {n for n, _ in CLUTTER} <= set(ood.objects)
    assert not {n for n, _ in CLUTTER} & set(plain.objects)
    assert not np.allclose(plain.model.geom("can").rgba, ood.model.geom("can").rgba)


def test_robot_binding_round_trip_and_tracking(dining: World) -> None:
    dining.reset(0)
    q = h1.idle_pose({"right": "can"})
    q[0], q[3], q[8] = -0.6, 0.2, 0.4
    dining.set_robot_q(q)
    assert np.allclose(dining.robot_q(), q)
    assert np.allclose(dining.robot_dq(), 0.0)
    target = q.copy()
    target[0] = -0.3
    dining.set_ctrl(target)
    dining.step(500)
    assert abs(dining.robot_q()[0] - target[0]) < 0.01


def press(world: World, force: float, steps: int) -> None:
    bid = world.objects["lamp_switch"].body_id
    world.data.xfrc_applied[bid, 2] = -force
    world.step(steps)
    world.data.xfrc_applied[bid, 2] = 0.0


def test_lamp_button_toggles_once_per_press(office: World) -> None:
    office.reset(0)
    light = office.model.light("lamp_light").id
    assert office.lamp_on and office.model.light_active[light]
    press(office, 0.2, 200)  # a light touch: not past the threshold
    assert office.lamp_on
    press(office, 3.0, 300)  # pressed and held: one toggle
    assert office.switch_depth() > 0.5 * SWITCH_TRAVEL_M
    assert not office.lamp_on and not office.model.light_active[light]
    office.step(300)  # released
    assert office.switch_depth() < 0.002 and not office.lamp_on
    press(office, 3.0, 300)
    office.step(300)
    assert office.lamp_on and office.model.light_active[light]


def test_stamp_marks_count_separate_contacts(office: World) -> None:
    office.reset(0)
    paper = office.object_pos("paper")
    above = [paper[0], paper[1], paper[2] + 0.004]
    assert office.stamp_marks == 0
    office.set_object_pose("stamp", above)
    office.step(200)
    assert office.stamp_marks == 1  # resting on the paper: still one mark
    office.set_object_pose("stamp", [paper[0], paper[1], paper[2] + 0.1])
    office.step(3)
    office.set_object_pose("stamp", above)  # a bounce, not a new mark
    office.step(50)
    assert office.stamp_marks == 1
    office.set_object_pose("stamp", [0.35, -0.45, 1.2])
    office.step(100)
    office.set_object_pose("stamp", above)
    office.step(100)
    assert office.stamp_marks == 2


def test_unknown_world() -> None:
    with pytest.raises(KeyError):
        build_world("kitchen")


def test_build_and_step_cost() -> None:
    t0 = time.perf_counter()
    world = build_world("office", seed=2)
    build = time.perf_counter() - t0
    world.step(50)
    ticks = []
    for _ in range(20):
        t0 = time.perf_counter()
        world.step(17)
        ticks.append(time.perf_counter() - t0)
    print(f"build {build * 1e3:.1f} ms, 30 Hz tick (17 steps) {min(ticks) * 1e3:.2f} ms")
    assert build < 1.0
    assert min(ticks) < 6e-3  # target 2 ms; loose for a loaded machine


def test_mujoco_version_has_mjspec() -> None:
    assert hasattr(mujoco, "MjSpec")
