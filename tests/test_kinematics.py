"""Pinocchio kinematics from the MJCF: agreement with MuJoCo, key points, speed."""

from __future__ import annotations

import time

import mujoco
import numpy as np
import pytest

from rhino_bt.robots import h1
from rhino_bt.robots.h1_model import MIMICS, MODEL_PATH
from rhino_bt.robots.kinematics import H1Kinematics


@pytest.fixture(scope="module")
def kin() -> H1Kinematics:
    return H1Kinematics()


@pytest.fixture(scope="module")
def mj() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(MODEL_PATH))
    return model, mujoco.MjData(model)


def mujoco_pose(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray) -> np.ndarray:
    """Set the profile vector (mimic joints coupled) and run kinematics; returns the pelvis pose."""
    data.qpos[:] = 0.0
    for name, value in zip(h1.JOINT_NAMES, q, strict=True):
        data.qpos[model.joint(name).qposadr[0]] = value
    for m in MIMICS:
        data.qpos[model.joint(m.joint).qposadr[0]] = m.multiplier * data.qpos[model.joint(m.source).qposadr[0]]
    mujoco.mj_kinematics(model, data)
    base = np.eye(4)
    pid = model.body("pelvis").id
    base[:3, :3] = data.xmat[pid].reshape(3, 3)
    base[:3, 3] = data.xpos[pid]
    return np.linalg.inv(base)


def test_every_link_frame_agrees_with_mujoco(kin: H1Kinematics, mj: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = mj
    rng = np.random.default_rng(7)
    bodies = [model.body(b).name for b in range(1, model.nbody)]
    sites = [model.site(s).name for s in range(model.nsite)]
    assert set(bodies) | set(sites) <= set(kin.frame_names)
    worst_p = worst_r = 0.0
    for _ in range(200):
        q = rng.uniform(h1.H1.lower, h1.H1.upper)
        inv = mujoco_pose(model, data, q)
        frames = kin.link_frames(q)
        for name in bodies:
            b = model.body(name).id
            T = np.eye(4)
            T[:3, :3] = data.xmat[b].reshape(3, 3)
            T[:3, 3] = data.xpos[b]
            T = inv @ T
            worst_p = max(worst_p, float(np.abs(frames[name][:3, 3] - T[:3, 3]).max()))
            worst_r = max(worst_r, float(np.abs(frames[name][:3, :3] - T[:3, :3]).max()))
        for name in sites:
            s = model.site(name).id
            p = inv[:3, :3] @ data.site_xpos[s] + inv[:3, 3]
            worst_p = max(worst_p, float(np.abs(frames[name][:3, 3] - p).max()))
    assert worst_p < 1e-6
    assert worst_r < 1e-6


def test_key_points_match_the_mujoco_sites(kin: H1Kinematics, mj: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = mj
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.uniform(h1.H1.lower, h1.H1.upper)
        inv = mujoco_pose(model, data, q)
        sites = np.array([inv[:3, :3] @ data.site_xpos[model.site(n).id] + inv[:3, 3] for n in h1.KEY_POINT_NAMES])
        assert np.abs(kin.key_points(q) - sites).max() < 1e-6


def test_key_points_are_the_design_points(kin: H1Kinematics, mj: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = mj
    q = np.random.default_rng(5).uniform(h1.H1.lower, h1.H1.upper)
    inv = mujoco_pose(model, data, q)
    kp = kin.key_points(q)
    assert kp.shape == (14, 3)
    for side, rows in (("left", kp[:7]), ("right", kp[7:])):
        def origin(body: str, side: str = side) -> np.ndarray:
            p: np.ndarray = inv[:3, :3] @ data.xpos[model.body(f"{side}_{body}").id] + inv[:3, 3]
            return p

        sp, sy, el, wr = (origin(b) for b in ("shoulder_pitch_link", "shoulder_yaw_link", "elbow_link", "hand_link"))
        expected = [sp, sy, el, wr, (sy + el) / 2, (el + wr) / 2, el + (wr - el) / 3]
        assert np.allclose(rows, expected, atol=1e-9)
    assert kp[0, 1] > 0 > kp[7, 1]  # left arm first


def test_mimic_joints_follow_their_sources(kin: H1Kinematics) -> None:
    q = np.zeros(len(h1.JOINT_NAMES))
    q[h1.JOINT_NAMES.index("L_thumb_proximal_pitch_joint")] = 0.5
    q[h1.JOINT_NAMES.index("R_index_proximal_joint")] = 1.2
    qp = kin.pin_q(q)
    names = list(kin.model.names)

    def at(joint: str) -> float:
        return float(qp[kin.model.idx_qs[names.index(joint)]])

    assert at("L_thumb_intermediate_joint") == pytest.approx(0.8)
    assert at("L_thumb_distal_joint") == pytest.approx(1.2)
    assert at("R_index_intermediate_joint") == pytest.approx(1.2)
    assert at("R_index_proximal_joint") == pytest.approx(1.2)


def test_key_points_are_fast(kin: H1Kinematics) -> None:
    q = h1.idle_pose({})
    kin.key_points(q)
    n = 2000
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(n):
            kin.key_points(q)
        best = min(best, (time.perf_counter() - t0) / n)
    print(f"key_points: {best * 1e6:.1f} us per call")
    assert best < 100e-6  # target 30 us; loose bound for a loaded CI machine


def test_kinematics_is_a_key_point_function(kin: H1Kinematics) -> None:
    q = h1.idle_pose({})
    assert np.array_equal(kin(q), kin.key_points(q))
