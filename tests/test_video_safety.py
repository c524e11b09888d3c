"""The video's safety markers: spheres on the robot's key points and the human's hand points,
green while safe and red while the guard holds, in the third-person view."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from typing import Any

import numpy as np
import pytest
from conftest import missing_dependency

from rhino_bt.robots.h1 import KEY_POINT_NAMES

WIDTH, HEIGHT = 320, 240


@pytest.fixture(scope="module")
def scene() -> tuple[Any, Any]:
    from rhino_bt.sim.human import LeaderHuman, Person
    from rhino_bt.sim.world import build_world

    person = Person.sample(0)
    world = build_world("dining", seed=0, person=person)
    LeaderHuman(world.model, world.data, person, [], "dining").step(0.0)
    return world.model, world.data


def project(model: Any, data: Any, camera: str, point: np.ndarray) -> tuple[int, int]:
    """Pixel (column, row from the top) of a world point in a fixed camera's image."""
    cid = model.camera(camera).id
    pos = data.cam_xpos[cid]
    rot = data.cam_xmat[cid].reshape(3, 3)
    local = rot.T @ (point - pos)
    focal = (HEIGHT / 2) / np.tan(np.radians(model.cam_fovy[cid]) / 2)
    assert local[2] < 0, "the point is behind the camera"
    return round(WIDTH / 2 + focal * local[0] / -local[2]), round(HEIGHT / 2 - focal * local[1] / -local[2])


def redness(image: np.ndarray, col: int, row: int, half: int = 3) -> float:
    """Mean of (red - max(green, blue)) around a pixel."""
    patch = image[max(0, row - half) : row + half + 1, max(0, col - half) : col + half + 1].astype(float)
    return float(np.mean(patch[..., 0] - np.maximum(patch[..., 1], patch[..., 2])))


def greenness(image: np.ndarray, col: int, row: int, half: int = 3) -> float:
    """Mean of (green - max(red, blue)) around a pixel."""
    patch = image[max(0, row - half) : row + half + 1, max(0, col - half) : col + half + 1].astype(float)
    return float(np.mean(patch[..., 1] - np.maximum(patch[..., 0], patch[..., 2])))


def test_markers_turn_red_when_unsafe_at_the_projected_key_point(scene: tuple[Any, Any]) -> None:
    from rhino_bt.sim.video import SideBySideRenderer, VideoError

    model, data = scene
    try:
        renderer = SideBySideRenderer(model, ("overview",), WIDTH, HEIGHT, marker_radius=0.05)
    except VideoError as exc:
        if "no OpenGL context" not in str(exc):
            raise
        missing_dependency(str(exc))
    try:
        safe = renderer.render(data)
        unsafe = renderer.render(data, unsafe=True)
        renderer.marker_radius = 0.0
        bare = renderer.render(data)
    finally:
        renderer.close()
    site = model.site("right_kp_wrist").id
    col, row = project(model, data, "overview", data.site_xpos[site])
    assert 0 <= col < WIDTH and 0 <= row < HEIGHT
    assert redness(unsafe, col, row) > 60, "no red marker on the robot's wrist while unsafe"
    assert greenness(safe, col, row) > 40, "no green marker on the robot's wrist while safe"
    assert redness(bare, col, row) < 30 and greenness(bare, col, row) < 20, "the bare render is already coloured"
    hand = model.site("human_left_wrist").id
    hcol, hrow = project(model, data, "overview", data.site_xpos[hand])
    assert redness(unsafe, hcol, hrow) > 60, "no red marker on the human's hand while unsafe"


def test_marker_sites_are_the_14_key_points_and_10_hand_points(scene: tuple[Any, Any]) -> None:
    from rhino_bt.sim.video import marker_sites

    model, _ = scene
    ids = marker_sites(model)
    assert len(ids) == len(KEY_POINT_NAMES) + 10
    names = [model.site(int(i)).name for i in ids]
    assert names[: len(KEY_POINT_NAMES)] == list(KEY_POINT_NAMES)
    assert all(n.startswith("human_") for n in names[len(KEY_POINT_NAMES) :])
