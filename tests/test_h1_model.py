"""The project's H1 upper-body model: generated file up to date, facts, actuators, mimics, camera."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before MuJoCo is imported: headless rendering

import mujoco
import numpy as np
import pytest
from conftest import missing_dependency

from rhino_bt.robots import h1
from rhino_bt.robots.h1_model import MIMICS, MODEL_PATH, PELVIS_HEIGHT, model_xml


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(MODEL_PATH))


def test_committed_model_is_what_the_generator_writes() -> None:
    assert MODEL_PATH.read_text(encoding="utf-8") == model_xml(), (
        "models/h1/h1_upper.xml is stale: run `python -m rhino_bt.robots.h1_model`"
    )


def test_fixed_pelvis_and_locked_torso(model: mujoco.MjModel) -> None:
    assert all(model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE for j in range(model.njnt))
    names = {model.joint(j).name for j in range(model.njnt)}
    assert "torso_joint" not in names
    assert model.body("pelvis").parentid == 0
    assert np.allclose(model.body("pelvis").pos, [0.0, 0.0, PELVIS_HEIGHT])
    assert model.body("torso_link").jntnum == 0


def test_actuators_follow_the_profile_order(model: mujoco.MjModel) -> None:
    assert model.nu == len(h1.JOINT_NAMES) == 24
    for i, name in enumerate(h1.JOINT_NAMES):
        assert model.actuator(i).name == name
        assert model.joint(int(model.actuator_trnid[i, 0])).name == name
        assert model.actuator_gainprm[i, 0] == pytest.approx(h1.KP[i])
        assert model.actuator_biasprm[i, 2] == pytest.approx(-h1.KD[i])
        assert np.allclose(model.actuator_forcerange[i], [-h1.EFFORT[i], h1.EFFORT[i]])
    assert np.allclose(h1.KP[:10], 120.0) and np.allclose(h1.KD[:10], 6.0)


def test_ranges_are_the_profile_ranges(model: mujoco.MjModel) -> None:
    for i, name in enumerate(h1.JOINT_NAMES):
        assert np.allclose(model.joint(name).range, [h1.H1.lower[i], h1.H1.upper[i]]), name
        assert np.allclose(model.actuator_ctrlrange[i], [h1.H1.lower[i], h1.H1.upper[i]])
    # Unitree's H1 URDF: left ranges, the right ones mirrored
    assert np.allclose(model.joint("left_shoulder_roll_joint").range, [-0.34, 3.11])
    assert np.allclose(model.joint("right_shoulder_roll_joint").range, [-3.11, 0.34])
    assert np.allclose(model.joint("left_shoulder_yaw_joint").range, [-1.3, 4.45])
    assert np.allclose(model.joint("right_shoulder_yaw_joint").range, [-4.45, 1.3])
    assert np.allclose(model.joint("left_elbow_joint").range, [-1.25, 2.61])


FACTS_ARM = [
    # child body, joint axis, origin xyz, child mass (Unitree's H1 URDF, left side)
    ("left_shoulder_pitch_link", (0, 1, 0), (0.0055, 0.15535, 0.42999), 1.033),
    ("left_shoulder_roll_link", (1, 0, 0), (-0.0055, 0.0565, -0.0165), 0.793),
    ("left_shoulder_yaw_link", (0, 0, 1), (0.0, 0.0, -0.1343), 0.839),
    ("left_elbow_link", (0, 1, 0), (0.0185, 0.0, -0.198), 0.723),
    ("left_hand_link", (1, 0, 0), (0.2605, 0.0, -0.0185), 0.014),
]


@pytest.mark.parametrize("body, axis, origin, mass", FACTS_ARM)
def test_arm_origins_axes_masses(model: mujoco.MjModel, body: str, axis: tuple[float, ...],
                                 origin: tuple[float, ...], mass: float) -> None:
    for side, flip in (("left", 1.0), ("right", -1.0)):
        name = body.replace("left", side)
        b = model.body(name)
        assert np.allclose(b.pos, [origin[0], flip * origin[1], origin[2]])
        assert model.body_mass[b.id] == pytest.approx(mass)
        assert np.allclose(model.jnt_axis[b.jntadr[0]], axis)


def test_arm_and_hand_masses(model: mujoco.MjModel) -> None:
    for side, hand in (("left", "L"), ("right", "R")):
        assert model.body_subtreemass[model.body(f"{side}_shoulder_pitch_link").id] == pytest.approx(3.594, abs=1e-3)
        assert model.body_subtreemass[model.body(f"{side}_hand_link").id] == pytest.approx(0.206, abs=1e-3)
        assert model.body_mass[model.body(f"{hand}_hand_base_link").id] == pytest.approx(0.14143)
        for b in range(model.nbody):
            if model.body(b).name.startswith(f"{hand}_") and model.body(b).name != f"{hand}_hand_base_link":
                assert 0.002 <= model.body_mass[b] <= 0.0066


def test_hand_base_at_q0_as_facts_say(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    pelvis = data.xpos[model.body("pelvis").id]
    assert np.allclose(data.xpos[model.body("L_hand_base_link").id] - pelvis, [0.282, 0.2135, 0.0881], atol=2e-4)
    assert np.allclose(data.xpos[model.body("R_hand_base_link").id] - pelvis, [0.282, -0.2135, 0.0881], atol=2e-4)


def test_mimic_joints_and_couplings(model: mujoco.MjModel) -> None:
    assert model.neq == 12 == len(MIMICS)
    data = mujoco.MjData(model)
    q = h1.idle_pose({"left": "plate", "right": "can"})
    q[h1.GROUPS["left_hand"].slice] = [0.8, 0.5, 1.2, 1.0, 0.8, 0.6]
    q[h1.GROUPS["right_hand"].slice] = [0.2, 0.3, 0.4, 1.6, 0.9, 1.4]
    data.ctrl[:] = q
    for _ in range(500):
        mujoco.mj_step(model, data)
    for m in MIMICS:
        a = data.qpos[model.joint(m.joint).qposadr[0]]
        b = data.qpos[model.joint(m.source).qposadr[0]]
        assert a == pytest.approx(m.multiplier * b, abs=2e-3), m.joint
    adr = [model.joint(j).qposadr[0] for j in h1.JOINT_NAMES]
    assert np.abs(data.qpos[adr] - q).max() < 0.02


def test_head_camera_looks_forward_and_pitches_down(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    cam = model.camera("head_rgb").id
    mujoco.mj_forward(model, data)
    view = -data.cam_xmat[cam].reshape(3, 3)[:, 2]
    assert np.allclose(view, [1.0, 0.0, 0.0], atol=1e-9)
    assert model.cam_bodyid[cam] == model.body("head_pitch_link").id
    pelvis = data.xpos[model.body("pelvis").id]
    # Unitree's H1 URDF: the D435 mount on torso_link at x 0.108, z 0.693
    assert np.allclose(data.cam_xpos[cam] - pelvis, [0.11, 0.0, 0.693], atol=0.01)
    data.qpos[model.joint("head_pitch_joint").qposadr[0]] = 0.9
    mujoco.mj_forward(model, data)
    view = -data.cam_xmat[cam].reshape(3, 3)[:, 2]
    assert view[2] == pytest.approx(-np.sin(0.9)) and view[0] > 0


def test_key_point_and_palm_sites_exist(model: mujoco.MjModel) -> None:
    for name in (*h1.KEY_POINT_NAMES, "left_palm", "right_palm"):
        assert model.site(name).id >= 0


def test_head_camera_renders_rgb_and_depth(model: mujoco.MjModel) -> None:
    try:
        renderer = mujoco.Renderer(model, 120, 160)
    except Exception as exc:  # no GL on this machine
        missing_dependency(f"no offscreen GL (MUJOCO_GL={os.environ.get('MUJOCO_GL')}): {exc}")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    renderer.update_scene(data, camera="head_rgb")
    rgb = renderer.render()
    renderer.enable_depth_rendering()
    renderer.update_scene(data, camera="head_rgb")
    depth = renderer.render()
    renderer.close()
    assert rgb.shape == (120, 160, 3)
    assert depth.shape == (120, 160) and np.isfinite(depth).all()
