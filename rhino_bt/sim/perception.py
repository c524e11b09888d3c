"""Simulated perception of the leader human: what the robot's head camera would report.

RHINO's perception (paper §IV-D) gives, every frame, the human's body and hand posture, the
3D hand and head positions, and for each hand the nearest object with its distance and the
overlap (IoU) of the hand's and the object's bounding boxes in the image. In the simulation
all of it is read from MuJoCo's kinematic state, no rendering needed:

- *hand points*: the ``human_{left,right}_{wrist,thumb_tip,index_tip,middle_tip,pinky_tip}``
  sites (10 x 3), left hand first, in the robot's base frame.
- *6D rotations*: for the shoulder, elbow and wrist of each arm, the world rotation of the
  segment the joint drives (upper arm, forearm, hand) expressed in the robot's base frame,
  ``R_base = base_rot.T @ R_world``; its 6D form is the first two columns, stacked column by
  column: ``(R[0,0], R[1,0], R[2,0], R[0,1], R[1,1], R[2,1])``. Order: L shoulder, L elbow,
  L wrist, R shoulder, R elbow, R wrist. These are absolute (base-frame) rotations, not
  rotations relative to the parent segment: a reclining torso shows in all six.
- *hand joints*: the 12 Inspire joints of the human's hands (the human's own state).
- *hand x, y* and *head z*: the wrist sites' x, y and the head centre's z, base frame.
- *nearest object* per hand, among the given object names: the object whose world
  axis-aligned box (from its geoms' boxes) is nearest to the hand's centre (the mean of its 5
  points); the distance is to the box (0 inside it).
- *IoU*: the hand's box (its palm and finger geoms) and the object's box (its geoms), each
  projected into the head camera (pinhole with the camera's pose and ``fovy`` from
  model/data, ``image_size`` pixels) as the 2D box around its projected corners, clipped to the
  image; 0 when either is out of view.

:func:`feature_vector` flattens an observation into the learner's 67 human features; the
learner inserts the 10 occupancy values after the first 48 (36 + 12 + 10 + 19, docs/sim.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from rhino_bt.signals import HUMAN_POINT_NAMES, HumanFeatures, HumanObservation
from rhino_bt.sim.gestures import FINGERS, PROPS, SIDES
from rhino_bt.worlds import WORLDS

SCENARIO_OBJECTS: dict[str, tuple[str, ...]] = {name: world.perceived for name, world in WORLDS.items()}
"""The fixed 5-way object list of each world (the registry's): the order of the nearest-object one-hot."""

HAND_POINT_SITES: tuple[str, ...] = tuple(f"human_{name}" for name in HUMAN_POINT_NAMES)
"""The simulated human's sites of the ten hand points, in the order of ``hand_points``' rows."""

ROTATION_BODIES: tuple[str, ...] = tuple(f"human_{s}_{seg}" for s in SIDES for seg in ("upper_arm", "forearm", "hand"))
"""The segments whose rotations are the shoulder, elbow and wrist features, L then R."""

FEATURE_DIM = 67
"""Length of :func:`feature_vector`."""
ROTATIONS = slice(0, 36)
"""6D rotations: L shoulder, L elbow, L wrist, R shoulder, R elbow, R wrist (6 each)."""
HAND_JOINTS = slice(36, 48)
"""Finger joints, left hand (6) then right (6), Inspire order."""
DETAILS = slice(48, 67)
"""The 19 human details: L x, L y, R x, R y, head z, then per hand (L, R) one-hot(5), distance, IoU."""

DEFAULT_IMAGE_SIZE = (640, 480)
"""Width and height of the simulated head-camera image (pixels)."""

_NEAR_DEPTH = 0.05


def _box_corners(model: mujoco.MjModel, geoms: Sequence[int]) -> np.ndarray:
    """The 8 corners of each geom's own bounding box, in the geom's frame: (len(geoms), 8, 3)."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    out = np.zeros((len(geoms), 8, 3))
    for i, g in enumerate(geoms):
        aabb = model.geom_aabb[g]
        out[i] = aabb[:3] + signs * aabb[3:]
    return out


def body_geoms(model: mujoco.MjModel, body: int) -> list[int]:
    """The geoms of a body, or of its whole subtree when the body itself has none.

    Args:
        model: the model.
        body: the body id.

    Returns:
        Geom ids.
    """
    own = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body]
    if own:
        return own
    sub = [b for b in range(model.nbody) if _descends(model, b, body)]
    return [g for g in range(model.ngeom) if model.geom_bodyid[g] in sub]


def _descends(model: mujoco.MjModel, b: int, root: int) -> bool:
    while b > 0:
        if b == root:
            return True
        b = int(model.body_parentid[b])
    return root == 0


def body_local_box(model: mujoco.MjModel, body: int) -> tuple[np.ndarray, np.ndarray]:
    """A body's box in its own frame, from its geoms (see :func:`body_geoms`).

    Args:
        model: the model.
        body: the body id.

    Returns:
        (centre (3,), half sizes (3,)) in the body frame.

    Raises:
        ValueError: when the body has no geoms.
    """
    geoms = [g for g in body_geoms(model, body) if model.geom_bodyid[g] == body]
    if not geoms:
        raise ValueError(f"body {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body)!r} has no geoms of its own")
    corners = _box_corners(model, geoms)
    pts = []
    for i, g in enumerate(geoms):
        r = np.zeros(9)
        mujoco.mju_quat2Mat(r, model.geom_quat[g])
        pts.append(model.geom_pos[g] + corners[i] @ r.reshape(3, 3).T)
    allp = np.vstack(pts)
    lo, hi = allp.min(0), allp.max(0)
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


def project(
    points: np.ndarray, cam_pos: np.ndarray, cam_mat: np.ndarray, fovy_deg: float, image_size: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray]:
    """Pinhole projection of world points into a MuJoCo camera (looks along its -z, y up).

    Args:
        points: world points (N, 3).
        cam_pos: the camera's world position.
        cam_mat: the camera's world rotation (3, 3).
        fovy_deg: the vertical field of view (degrees).
        image_size: (width, height) in pixels.

    Returns:
        (pixels (N, 2) as (u right, v down), depths (N,) along the viewing axis).
    """
    w, h = image_size
    p = (np.asarray(points, dtype=float) - cam_pos) @ cam_mat
    depth = -p[:, 2]
    z = np.maximum(depth, _NEAR_DEPTH)
    f = 0.5 * h / math.tan(math.radians(fovy_deg) / 2)
    uv = np.stack([0.5 * w + f * p[:, 0] / z, 0.5 * h - f * p[:, 1] / z], -1)
    return uv, depth


def iou(a: np.ndarray | None, b: np.ndarray | None) -> float:
    """Intersection over union of two image boxes (u0, v0, u1, v1); 0 when either is None."""
    if a is None or b is None:
        return 0.0
    iw = min(a[2], b[2]) - max(a[0], b[0])
    ih = min(a[3], b[3]) - max(a[1], b[1])
    if iw <= 0 or ih <= 0:
        return 0.0
    inter = iw * ih
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return float(inter / union) if union > 0 else 0.0


def _name_id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    i = int(mujoco.mj_name2id(model, kind, name))
    if i < 0:
        raise KeyError(f"the model has no {kind.name.removeprefix('mjOBJ_').lower()} named {name!r}")
    return i


class HumanSensor:
    """Reads the human observation of one model (ids and box corners looked up once).

    Args:
        model: a model with a human from :func:`rhino_bt.sim.human.add_human`.
        objects: the object bodies that count for the nearest-object features.
        camera: the robot's head camera.
        image_size: (width, height) of the simulated image.

    Raises:
        KeyError: when the model lacks the camera, a human site or body, or an object.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        objects: Sequence[str],
        camera: str = "head_rgb",
        image_size: tuple[int, int] = DEFAULT_IMAGE_SIZE,
    ) -> None:
        site = mujoco.mjtObj.mjOBJ_SITE
        body = mujoco.mjtObj.mjOBJ_BODY
        self.objects = tuple(objects)
        self.image_size = image_size
        self.camera = _name_id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        self.fovy = float(model.cam_fovy[self.camera])
        self.points = np.array([_name_id(model, site, name) for name in HAND_POINT_SITES])
        self.head = _name_id(model, site, "human_head")
        self.rot_bodies = np.array([_name_id(model, body, n) for n in ROTATION_BODIES])
        props = {int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)) for n in PROPS.values()}
        groups: list[list[int]] = []
        for s in SIDES:
            names = [f"human_{s}_hand"] + [f"human_{s}_{f}_{k}" for f in FINGERS for k in (1, 2)]
            ids = [_name_id(model, body, n) for n in names]
            groups.append([g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in ids and g not in props])
        for name in self.objects:
            groups.append(body_geoms(model, _name_id(model, body, name)))
        self.geoms = np.array([g for grp in groups for g in grp], dtype=int)
        self.starts = np.cumsum([0] + [len(grp) for grp in groups])[:-1]
        self.corners = _box_corners(model, list(self.geoms))

    def boxes(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, list[np.ndarray | None]]:
        """World boxes and image boxes of the two hands and the objects (hands first).

        Args:
            data: the data, kinematics up to date.

        Returns:
            (low corners (2 + n, 3), high corners (2 + n, 3), image boxes or None when out of view).
        """
        xmat = data.geom_xmat[self.geoms].reshape(-1, 3, 3)
        world = data.geom_xpos[self.geoms][:, None, :] + np.einsum("gij,gkj->gki", xmat, self.corners)
        starts8 = self.starts * 8
        flat = world.reshape(-1, 3)
        lo = np.minimum.reduceat(flat, starts8, axis=0)
        hi = np.maximum.reduceat(flat, starts8, axis=0)
        uv, depth = project(
            flat, data.cam_xpos[self.camera], data.cam_xmat[self.camera].reshape(3, 3), self.fovy, self.image_size
        )
        ulo = np.minimum.reduceat(uv, starts8, axis=0)
        uhi = np.maximum.reduceat(uv, starts8, axis=0)
        dmax = np.maximum.reduceat(depth, starts8)
        w, h = self.image_size
        images: list[np.ndarray | None] = []
        for i in range(len(self.starts)):
            box = np.array([max(ulo[i, 0], 0.0), max(ulo[i, 1], 0.0), min(uhi[i, 0], w), min(uhi[i, 1], h)])
            images.append(None if dmax[i] <= _NEAR_DEPTH or box[2] <= box[0] or box[3] <= box[1] else box)
        return lo, hi, images

    def read(
        self,
        data: mujoco.MjData,
        hand_joints: np.ndarray,
        base_pos: np.ndarray,
        base_rot: np.ndarray | None = None,
    ) -> HumanObservation:
        """The observation, from up-to-date kinematics.

        Args:
            data: the data (``mj_kinematics`` and ``mj_camlight`` done, as ``LeaderHuman.step`` does).
            hand_joints: the human's 12 finger joints.
            base_pos: the robot base (pelvis) world position.
            base_rot: the robot base's world rotation (3, 3); None = aligned with the world.

        Returns:
            The observation, everything in the base frame.
        """
        b = np.asarray(base_pos, dtype=float)
        r = np.eye(3) if base_rot is None else np.asarray(base_rot, dtype=float)
        points_w = data.site_xpos[self.points]
        points = (points_w - b) @ r
        mats = r.T @ data.xmat[self.rot_bodies].reshape(-1, 3, 3)
        rot6 = np.concatenate([mats[:, :, 0], mats[:, :, 1]], axis=1)
        head_z = float(((data.site_xpos[self.head] - b) @ r)[2])
        lo, hi, images = self.boxes(data)
        names: list[str | None] = []
        dist = np.zeros(2)
        overlap = np.zeros(2)
        for k in range(2):
            if not self.objects:
                names.append(None)
                continue
            c = points_w[5 * k : 5 * k + 5].mean(0)
            gap = np.maximum(np.maximum(lo[2:] - c, 0.0), c - hi[2:])
            d = np.linalg.norm(gap, axis=1)
            j = int(np.argmin(d))
            names.append(self.objects[j])
            dist[k] = float(d[j])
            overlap[k] = iou(images[k], images[2 + j])
        features = HumanFeatures(
            rotations_6d=rot6,
            hand_joints=np.asarray(hand_joints, dtype=float).copy(),
            hand_xy=points[[0, 5], :2].copy(),
            head_z=head_z,
            nearest_object=(names[0], names[1]),
            nearest_distance=dist,
            nearest_iou=overlap,
        )
        return HumanObservation(points, features)


def feature_vector(obs: HumanObservation, object_names: Sequence[str]) -> np.ndarray:
    """The 67 human features of one frame (the learner's vector without the occupancy one-hot).

    Layout (float32): ``[0:36]`` 6D rotations (L shoulder, L elbow, L wrist, R shoulder,
    R elbow, R wrist, 6 each, see the module docstring); ``[36:48]`` hand joints (L 6, R 6);
    ``[48:52]`` L wrist x, y, R wrist x, y; ``[52]`` head z; ``[53:60]`` left hand: nearest
    object one-hot over ``object_names`` (5; all zero when the nearest object is not in the
    list), distance (m), IoU; ``[60:67]`` the same for the right hand.

    Args:
        obs: an observation with features.
        object_names: the scenario's fixed 5 objects (:data:`SCENARIO_OBJECTS`).

    Returns:
        The feature vector, shape (67,).

    Raises:
        ValueError: when the observation has no features or the object list is not 5 long.
    """
    f = obs.features
    if f is None:
        raise ValueError("the observation carries no features (a dry stand-in human?)")
    if len(object_names) != 5:
        raise ValueError(f"the object one-hot is 5-way, got {len(object_names)} object names")
    out = np.zeros(FEATURE_DIM, dtype=np.float32)
    out[ROTATIONS] = np.asarray(f.rotations_6d).reshape(-1)
    out[HAND_JOINTS] = f.hand_joints
    out[48:52] = np.asarray(f.hand_xy).reshape(-1)
    out[52] = f.head_z
    for k in range(2):
        base = 53 + 7 * k
        name = f.nearest_object[k]
        if name is not None and name in object_names:
            out[base + list(object_names).index(name)] = 1.0
        out[base + 5] = f.nearest_distance[k]
        out[base + 6] = f.nearest_iou[k]
    return out


def features_of_vector(vector: np.ndarray, object_names: Sequence[str]) -> HumanFeatures:
    """The :class:`HumanFeatures` that :func:`feature_vector` turns into ``vector``: its inverse
    (a recording's rows played back as observations, e.g. to time a learned source).

    Args:
        vector: a (67,) feature vector.
        object_names: the scenario's 5 objects, as given to :func:`feature_vector`.

    Raises:
        ValueError: for a vector that is not 67 long.
    """
    v = np.asarray(vector, dtype=float).reshape(-1)
    if v.shape != (FEATURE_DIM,):
        raise ValueError(f"a feature vector has {FEATURE_DIM} values, got {v.shape[0]}")
    nearest: list[str | None] = []
    for k in range(2):
        onehot = v[53 + 7 * k:58 + 7 * k]
        nearest.append(object_names[int(onehot.argmax())] if onehot.max() > 0.5 else None)
    return HumanFeatures(
        rotations_6d=v[ROTATIONS].reshape(6, 6).copy(),
        hand_joints=v[HAND_JOINTS].copy(),
        hand_xy=v[48:52].reshape(2, 2).copy(),
        head_z=float(v[52]),
        nearest_object=(nearest[0], nearest[1]),
        nearest_distance=np.array([v[58], v[65]]),
        nearest_iou=np.array([v[59], v[66]]),
    )
