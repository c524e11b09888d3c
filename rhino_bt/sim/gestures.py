"""The simulated human's body, its poses, and one gesture per intention.

The leader human of the simulation is an upper body driven kinematically: nothing here knows
MuJoCo. A :class:`Pose` is a point in the human's joint space:

- the pelvis may step forward (toward the robot) and the torso leans (pitch about the hip),
  bends sideways and twists; the head pitches and turns;
- per arm: the shoulder's 3-DoF rotation (the upper-arm frame, a quaternion), the elbow's
  flexion, the wrist's 3-DoF rotation (the hand frame in the forearm frame, a quaternion), and
  the six finger joints of the robot's Inspire hand, in the robot's order: thumb yaw (rotation
  toward the palm, -0.1..1.3), thumb pitch (bend, -0.1..0.6), index, middle, ring, pinky
  (flexion, 0 open .. 1.7 closed). The same 12 hand-joint features the robot reports.

Arms are written in a *side frame*, the same for both arms: origin at the shoulder joint, x
forward (where the human faces), y outward (the human's left for the left arm, the human's
right for the right arm), z up, all relative to the torso. The right arm is the mirror image
(y -> -y) of the left: a gesture written once works for either hand, and
``kinematics.forward`` mirrors it. Segment frames: an arm segment's local -z runs along it
(shoulder to elbow, elbow to wrist); the elbow bends the forearm toward the upper arm's local
+x; the hand's local -z runs along the fingers, its -y is the palm normal and +x the thumb side.

A gesture is a function ``(ctx, tau) -> Pose``: ``tau`` is the time since the gesture started
and :class:`GestureContext` gives the body's sizes, the person's style (speed, amplitude), a
per-event phase and jitter, the idle pose it starts from, and where the scene's objects are.
The leader human blends the idle pose into the gesture and back (smooth on/offset), so a
gesture returns its fully shown pose. :data:`GESTURES` maps every intention of both scenarios to
its gesture; :func:`reach_tip` is the target-driven reach of the ``hand_near`` safety events.

To add a gesture: write a function returning a Pose (start from ``ctx.rest`` with
:func:`dataclasses.replace`; place a wrist with :func:`arm_ik` or an index fingertip with
:func:`tip_ik`, orient the hand with a finger direction and a palm normal), add it to
:data:`GESTURES` under the intention's name, and run ``tests/test_gestures_separable.py``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

SIDES: tuple[str, str] = ("left", "right")
"""The human's arms, left first (the order of every per-hand output)."""

SIGN: Mapping[str, float] = {"left": 1.0, "right": -1.0}
"""The sign of a side's outward direction along the torso's y axis (the human's left is +y)."""


# --------------------------------------------------------------------------- rotations


def rot_x(a: float) -> np.ndarray:
    """Rotation matrix about x by ``a`` rad."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Rotation matrix about y by ``a`` rad."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Rotation matrix about z by ``a`` rad."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def quat_from_mat(m: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z; w >= 0) of rotation matrices.

    Args:
        m: rotation matrices, shape (..., 3, 3).

    Returns:
        Quaternions, shape (..., 4).
    """
    m = np.asarray(m, dtype=float)
    if m.ndim == 2:
        one = np.zeros(4)
        mujoco.mju_mat2Quat(one, m.reshape(-1))
        return one if one[0] >= 0 else -one
    shape = m.shape[:-2]
    r = m.reshape(-1, 3, 3)
    tr = r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    cand = np.stack(
        [
            np.stack([1 + tr, r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], -1),
            np.stack(
                [r[:, 2, 1] - r[:, 1, 2], 1 + 2 * r[:, 0, 0] - tr, r[:, 0, 1] + r[:, 1, 0], r[:, 0, 2] + r[:, 2, 0]], -1
            ),
            np.stack(
                [r[:, 0, 2] - r[:, 2, 0], r[:, 0, 1] + r[:, 1, 0], 1 + 2 * r[:, 1, 1] - tr, r[:, 1, 2] + r[:, 2, 1]], -1
            ),
            np.stack(
                [r[:, 1, 0] - r[:, 0, 1], r[:, 0, 2] + r[:, 2, 0], r[:, 1, 2] + r[:, 2, 1], 1 + 2 * r[:, 2, 2] - tr], -1
            ),
        ],
        1,
    )
    pick = np.argmax(np.stack([tr, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], -1), -1)
    q = cand[np.arange(len(r)), pick]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)
    out: np.ndarray = q.reshape(*shape, 4)
    return out


def mat_from_quat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = (float(v) for v in q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def slerp(q0: np.ndarray, q1: np.ndarray, w: float) -> np.ndarray:
    """Spherical interpolation between unit quaternions (shortest arc).

    Args:
        q0: the quaternion at ``w = 0``.
        q1: the quaternion at ``w = 1``.
        w: the interpolation weight.

    Returns:
        A unit quaternion.
    """
    d = float(np.dot(q0, q1))
    if d < 0.0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + w * (q1 - q0)
    else:
        th = math.acos(d)
        q = (math.sin((1 - w) * th) * q0 + math.sin(w * th) * q1) / math.sin(th)
    out: np.ndarray = q / np.linalg.norm(q)
    return out


def unit(v: np.ndarray | tuple[float, ...] | list[float]) -> np.ndarray:
    """``v`` scaled to length 1 (``v`` itself when it is almost zero)."""
    a = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(a))
    return a / n if n > 1e-12 else a


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (cheaper than ``np.cross`` for one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def hand_frame(fingers: np.ndarray, palm: np.ndarray) -> np.ndarray:
    """The hand frame (side frame) whose fingers run along ``fingers`` and whose palm faces ``palm``.

    Args:
        fingers: where the straight fingers point (any length).
        palm: the palm normal; only its part perpendicular to ``fingers`` counts.

    Returns:
        3x3 rotation: columns are the hand's x (thumb side), y (back of the hand), z (wrist side).
    """
    f = unit(fingers)
    p = np.asarray(palm, dtype=float)
    p = p - np.dot(p, f) * f
    if np.linalg.norm(p) < 1e-6:
        p = np.array([0.0, -1.0, 0.0]) - f[1] * f
    z = -f
    y = -unit(p)
    x = cross(y, z)
    return np.column_stack([x, y, z])


# --------------------------------------------------------------------------- body and pose


@dataclass(frozen=True)
class BodyDims:
    """Segment sizes of one simulated person (m); see :meth:`rhino_bt.sim.human.Person.dims`.

    Args:
        hip_z: height of the hip joint (the torso's pivot) above the floor.
        spine: hip joint to the line between the shoulder joints.
        neck: shoulder line to the head's pivot.
        head_r: the head's radius (its centre is ``1.5 * head_r`` above the pivot).
        shoulder_half: half the distance between the shoulder joints.
        upper: shoulder to elbow.
        fore: elbow to wrist.
        palm: wrist to the middle knuckle.
        finger_scale: scale of the finger segments (1.0 = an adult's).
    """

    hip_z: float = 0.93
    spine: float = 0.50
    neck: float = 0.03
    head_r: float = 0.095
    shoulder_half: float = 0.20
    upper: float = 0.30
    fore: float = 0.255
    palm: float = 0.085
    finger_scale: float = 1.0

    @property
    def index_reach(self) -> float:
        """Wrist to the straight index fingertip."""
        return self.palm + float(FINGER_LENGTHS[1].sum()) * self.finger_scale


FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")
"""The finger chains of each hand (two segments each)."""

FINGER_LENGTHS = np.array([[0.036, 0.032], [0.042, 0.040], [0.046, 0.044], [0.043, 0.040], [0.034, 0.030]])
"""Proximal and distal segment lengths per finger, at ``finger_scale`` 1 (m)."""

KNUCKLES = np.array(
    [[0.030, -0.012, -0.022], [0.026, 0.0, -1.0], [0.009, 0.0, -1.0], [-0.009, 0.0, -0.97], [-0.025, 0.0, -0.91]]
)
"""Finger bases in the hand frame, left convention; a z of -1 means ``-palm`` times that."""

THUMB_BASE = rot_y(-0.93)
"""The thumb's rest direction in the hand frame: out of the thumb side and down."""


@dataclass(frozen=True)
class ArmPose:
    """One arm's joints.

    Args:
        upper: the upper-arm frame in the side frame (shoulder rotation), quaternion (w, x, y, z).
        elbow: elbow flexion (rad; 0 = straight).
        wrist: the hand frame in the forearm frame (wrist rotation), quaternion.
        fingers: the six Inspire finger joints (thumb yaw, thumb pitch, index, middle, ring, pinky).
    """

    upper: np.ndarray
    elbow: float
    wrist: np.ndarray
    fingers: np.ndarray


@dataclass(frozen=True)
class Pose:
    """The whole human's joints.

    Args:
        step: how far the pelvis has stepped toward the robot (m).
        lean: torso pitch about the hip (rad; + leans forward, - reclines).
        roll: torso side bend (rad; + toward the human's left).
        twist: torso yaw (rad; + turns toward the human's left).
        head_pitch: head pitch relative to the torso (rad; + looks down).
        head_yaw: head yaw relative to the torso (rad; + looks to the human's left).
        left: the left arm.
        right: the right arm.
    """

    step: float
    lean: float
    roll: float
    twist: float
    head_pitch: float
    head_yaw: float
    left: ArmPose
    right: ArmPose

    def arm(self, side: str) -> ArmPose:
        """The arm of ``side`` (``left`` or ``right``)."""
        return self.left if side == "left" else self.right

    def with_arm(self, side: str, arm: ArmPose) -> Pose:
        """This pose with the arm of ``side`` replaced."""
        return replace(self, left=arm) if side == "left" else replace(self, right=arm)

    @property
    def hand_joints(self) -> np.ndarray:
        """The 12 finger joints, left hand then right."""
        return np.concatenate([self.left.fingers, self.right.fingers])


def blend_arm(a: ArmPose, b: ArmPose, w: float) -> ArmPose:
    """The arm pose ``w`` of the way from ``a`` to ``b`` (slerp for rotations, lerp otherwise)."""
    if w <= 0.0:
        return a
    if w >= 1.0:
        return b
    return ArmPose(
        slerp(a.upper, b.upper, w),
        a.elbow + w * (b.elbow - a.elbow),
        slerp(a.wrist, b.wrist, w),
        a.fingers + w * (b.fingers - a.fingers),
    )


def blend(a: Pose, b: Pose, w: float) -> Pose:
    """The pose ``w`` of the way from ``a`` to ``b``.

    Args:
        a: the pose at ``w = 0``.
        b: the pose at ``w = 1``.
        w: the weight, clipped to [0, 1].

    Returns:
        The blended pose.
    """
    if w <= 0.0:
        return a
    if w >= 1.0:
        return b

    def mix(x: float, y: float) -> float:
        return x + w * (y - x)

    return Pose(
        mix(a.step, b.step),
        mix(a.lean, b.lean),
        mix(a.roll, b.roll),
        mix(a.twist, b.twist),
        mix(a.head_pitch, b.head_pitch),
        mix(a.head_yaw, b.head_yaw),
        blend_arm(a.left, b.left, w),
        blend_arm(a.right, b.right, w),
    )


# --------------------------------------------------------------------------- kinematics

N_BODIES = 3 + 2 * (3 + 2 * len(FINGERS))
"""Segment bodies: pelvis, torso, head, then per side upper arm, forearm, hand, 10 finger segments."""


def body_names() -> list[str]:
    """The segment body names in kinematics order (``human_`` prefixed, as in the model)."""
    names = ["human_pelvis", "human_torso", "human_head"]
    for side in SIDES:
        names += [f"human_{side}_upper_arm", f"human_{side}_forearm", f"human_{side}_hand"]
        for finger in FINGERS:
            names += [f"human_{side}_{finger}_1", f"human_{side}_{finger}_2"]
    return names


def arm_base(side: str) -> int:
    """Index of a side's upper-arm body in :func:`body_names` (forearm +1, hand +2, fingers +3..)."""
    return 3 if side == "left" else 3 + 3 + 2 * len(FINGERS)


@dataclass(frozen=True)
class Root:
    """Where the human stands: the pelvis's floor point and heading.

    Args:
        x: world x of the pelvis when not stepping.
        y: world y.
        yaw: heading (rad); pi faces world -x, toward the robot.
    """

    x: float = 1.25
    y: float = 0.0
    yaw: float = math.pi


def torso_frame(dims: BodyDims, root: Root, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    """The torso's world frame: hip joint position and rotation.

    Args:
        dims: body sizes.
        root: where the human stands.
        pose: the pose (its step, lean, roll and twist count).

    Returns:
        (position (3,), rotation (3, 3)); the torso's x is forward, y the human's left, z up.
    """
    r_root = rot_z(root.yaw)
    hip = np.array([root.x, root.y, dims.hip_z]) + r_root @ np.array([pose.step, 0.0, 0.0])
    r_torso = r_root @ rot_z(pose.twist) @ rot_y(pose.lean) @ rot_x(-pose.roll)
    return hip, r_torso


def shoulder(dims: BodyDims, side: str) -> np.ndarray:
    """A side's shoulder joint in the torso frame."""
    return np.array([0.0, SIGN[side] * dims.shoulder_half, dims.spine])


def torso_to_side(p: np.ndarray, side: str, dims: BodyDims) -> np.ndarray:
    """A torso-frame point in the side frame of ``side``."""
    q = np.asarray(p, dtype=float) - shoulder(dims, side)
    return np.array([q[0], SIGN[side] * q[1], q[2]])


def side_to_torso(p: np.ndarray, side: str, dims: BodyDims) -> np.ndarray:
    """A side-frame point of ``side`` in the torso frame."""
    out: np.ndarray = np.array([p[0], SIGN[side] * p[1], p[2]]) + shoulder(dims, side)
    return out


def world_to_side(p: np.ndarray, side: str, dims: BodyDims, root: Root, pose: Pose) -> np.ndarray:
    """A world point in the side frame of ``side``, for the torso of ``pose``."""
    hip, r = torso_frame(dims, root, pose)
    return torso_to_side(r.T @ (np.asarray(p, dtype=float) - hip), side, dims)


_FINGER_CACHE: dict[tuple[BodyDims, bytes], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _finger_frames(dims: BodyDims, fingers: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Finger segment frames in the hand frame (left convention), cached per hand shape.

    Returns:
        (positions (10, 3), rotations (10, 3, 3), tip positions (5, 3)), proximal then distal
        segment of each finger, in :data:`FINGERS` order.
    """
    key = (dims, np.asarray(fingers, dtype=float).tobytes())
    hit = _FINGER_CACHE.get(key)
    if hit is None:
        if len(_FINGER_CACHE) > 4096:
            _FINGER_CACHE.clear()
        hit = _FINGER_CACHE[key] = _finger_frames_uncached(dims, fingers)
    return hit


def _finger_frames_uncached(dims: BodyDims, fingers: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    fs = dims.finger_scale
    pos = np.zeros((10, 3))
    rot = np.zeros((10, 3, 3))
    tips = np.zeros((5, 3))
    yaw, pitch = float(fingers[0]), float(fingers[1])
    curls = [(1.5 * pitch, 1.8 * pitch)] + [(0.9 * float(q), 0.9 * float(q)) for q in fingers[2:]]
    for i in range(5):
        base = KNUCKLES[i].copy() * fs
        if i > 0:
            base[2] = KNUCKLES[i, 2] * dims.palm
            r1 = rot_x(-curls[i][0])
        else:
            r1 = rot_z(-yaw) @ THUMB_BASE @ rot_x(-curls[0][0])
        r2 = r1 @ rot_x(-curls[i][1])
        l1, l2 = FINGER_LENGTHS[i] * fs
        p2 = base + r1 @ np.array([0.0, 0.0, -l1])
        pos[2 * i], rot[2 * i] = base, r1
        pos[2 * i + 1], rot[2 * i + 1] = p2, r2
        tips[i] = p2 + r2 @ np.array([0.0, 0.0, -l2])
    return pos, rot, tips


def arm_chain(dims: BodyDims, arm: ArmPose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An arm's segment frames in its side frame (left convention).

    Returns:
        (positions (13, 3), rotations (13, 3, 3), hand points (5, 3)): upper arm, forearm, hand,
        then the 10 finger segments; hand points are the wrist and the thumb, index, middle
        and pinky tips.
    """
    u = mat_from_quat(arm.upper)
    f = u @ rot_y(-arm.elbow)
    h = f @ mat_from_quat(arm.wrist)
    elbow = u @ np.array([0.0, 0.0, -dims.upper])
    wrist = elbow + f @ np.array([0.0, 0.0, -dims.fore])
    fp, fr, tips = _finger_frames(dims, arm.fingers)
    pos = np.vstack([np.zeros(3), elbow, wrist, wrist + fp @ h.T])
    rot = np.concatenate([np.stack([u, f, h]), h @ fr])
    points = np.vstack([wrist, wrist + tips[[0, 1, 2, 4]] @ h.T])
    return pos, rot, points


def forward(dims: BodyDims, root: Root, pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World frames of every segment body, and the 10 hand points.

    Args:
        dims: body sizes.
        root: where the human stands.
        pose: the joints.

    Returns:
        (positions (N_BODIES, 3), rotations (N_BODIES, 3, 3), hand points (10, 3), left hand
        first: wrist, thumb, index, middle, pinky tips), in :func:`body_names` order.
    """
    hip, r_t = torso_frame(dims, root, pose)
    pos = np.zeros((N_BODIES, 3))
    rot = np.zeros((N_BODIES, 3, 3))
    pos[0], rot[0] = np.array([hip[0], hip[1], dims.hip_z]), rot_z(root.yaw) @ rot_z(0.5 * pose.twist)
    pos[1], rot[1] = hip, r_t
    pos[2] = hip + r_t @ np.array([0.0, 0.0, dims.spine + dims.neck])
    rot[2] = r_t @ rot_z(pose.head_yaw) @ rot_y(pose.head_pitch)
    points = np.zeros((10, 3))
    for k, side in enumerate(SIDES):
        m = np.diag([1.0, SIGN[side], 1.0])
        rm = r_t @ m
        p, r, hp = arm_chain(dims, pose.arm(side))
        s = hip + r_t @ shoulder(dims, side)
        i = arm_base(side)
        pos[i : i + 13] = s + p @ rm.T
        rot[i : i + 13] = rm @ r @ m
        points[5 * k : 5 * k + 5] = s + hp @ rm.T
    return pos, rot, points


# --------------------------------------------------------------------------- arm builders


def arm_from_dirs(
    d_upper: np.ndarray,
    d_fore: np.ndarray,
    fingers: np.ndarray,
    finger_dir: np.ndarray | None = None,
    palm: np.ndarray | None = None,
    bend_hint: np.ndarray | None = None,
) -> ArmPose:
    """An arm pose from segment directions in the side frame.

    Args:
        d_upper: shoulder-to-elbow direction.
        d_fore: elbow-to-wrist direction.
        fingers: the six finger joints.
        finger_dir: where the straight fingers point (default: along the forearm).
        palm: the palm normal (default: inward, -y).
        bend_hint: the upper arm's x axis when the elbow is straight (default: forward or up).

    Returns:
        The arm pose.
    """
    du, df = unit(d_upper), unit(d_fore)
    x = df - np.dot(df, du) * du
    if np.linalg.norm(x) < 1e-3:
        hint = np.asarray(bend_hint if bend_hint is not None else (1.0, 0.0, 0.0), dtype=float)
        if abs(float(np.dot(unit(hint), du))) > 0.95:
            hint = np.array([0.0, 0.0, 1.0])
        x = hint - np.dot(hint, du) * du
    x = unit(x)
    z = -du
    u = np.column_stack([x, cross(z, x), z])
    e = math.acos(float(np.clip(np.dot(du, df), -1.0, 1.0)))
    f = u @ rot_y(-e)
    h = hand_frame(df if finger_dir is None else finger_dir, np.array([0.0, -1.0, 0.0]) if palm is None else palm)
    return ArmPose(quat_from_mat(u), e, quat_from_mat(f.T @ h), np.asarray(fingers, dtype=float))


def arm_ik(
    dims: BodyDims,
    wrist: np.ndarray,
    fingers: np.ndarray,
    finger_dir: np.ndarray | None = None,
    palm: np.ndarray | None = None,
    elbow_hint: tuple[float, float, float] = (0.0, 0.6, -1.0),
) -> ArmPose:
    """An arm pose whose wrist is at ``wrist`` (side frame), elbow toward ``elbow_hint``.

    Out-of-reach targets are pulled in to 99.5 % of the arm's length along the same line.

    Args:
        dims: body sizes.
        wrist: wrist position relative to the shoulder (side frame).
        fingers: the six finger joints.
        finger_dir: where the straight fingers point (default: along the forearm).
        palm: the palm normal (default: inward).
        elbow_hint: the direction the elbow is pushed toward.

    Returns:
        The arm pose.
    """
    a, b = dims.upper, dims.fore
    w = np.asarray(wrist, dtype=float)
    d = float(np.linalg.norm(w))
    u = w / d if d > 1e-9 else np.array([0.0, 0.0, -1.0])
    d = float(np.clip(d, abs(a - b) + 0.02, 0.995 * (a + b)))
    cos_al = (a * a + d * d - b * b) / (2 * a * d)
    sin_al = math.sqrt(max(0.0, 1.0 - cos_al * cos_al))
    h = np.asarray(elbow_hint, dtype=float)
    perp = h - np.dot(h, u) * u
    if np.linalg.norm(perp) < 1e-6:
        perp = np.array([0.0, 0.0, -1.0]) - u[2] * u
    perp = unit(perp)
    elbow = a * (cos_al * u + sin_al * perp)
    return arm_from_dirs(elbow / a, u * d - elbow, fingers, finger_dir, palm, bend_hint=-perp)


def tip_ik(
    dims: BodyDims,
    tip: np.ndarray,
    fingers: np.ndarray,
    palm: np.ndarray,
    elbow_hint: tuple[float, float, float] = (0.0, 0.6, -1.0),
    finger_dir: np.ndarray | None = None,
) -> ArmPose:
    """An arm pose whose index fingertip is at ``tip`` (side frame).

    The hand continues the forearm (or points along ``finger_dir``); three corrections of the
    wrist target remove the fingertip's offset from the hand's axis.

    Args:
        dims: body sizes.
        tip: index fingertip target relative to the shoulder (side frame).
        fingers: the six finger joints (the index should be straight).
        palm: the palm normal.
        elbow_hint: the direction the elbow is pushed toward.
        finger_dir: a fixed finger direction (default: the shoulder-to-tip direction).

    Returns:
        The arm pose.
    """
    t = np.asarray(tip, dtype=float)
    f = unit(t) if finger_dir is None else unit(finger_dir)
    wrist = t - f * dims.index_reach
    arm = arm_ik(dims, wrist, fingers, f, palm, elbow_hint)
    for _ in range(3):
        _, _, pts = arm_chain(dims, arm)
        wrist = wrist + (t - pts[2])
        arm = arm_ik(dims, wrist, fingers, f, palm, elbow_hint)
    return arm


# --------------------------------------------------------------------------- hand shapes

RELAXED = np.array([0.25, 0.1, 0.35, 0.4, 0.45, 0.5])
OPEN = np.array([0.05, 0.0, 0.05, 0.05, 0.05, 0.05])
SPREAD = np.array([-0.1, -0.1, 0.0, 0.0, 0.0, 0.0])
FIST = np.array([0.8, 0.45, 1.6, 1.6, 1.65, 1.7])
THUMB_UP = np.array([0.0, -0.05, 1.6, 1.6, 1.65, 1.7])
POINT = np.array([1.0, 0.5, 0.0, 1.55, 1.6, 1.65])
HOLD = np.array([0.3, 0.15, 0.3, 0.3, 0.35, 0.35])
BOTTLE = np.array([1.0, 0.35, 1.15, 1.2, 1.25, 1.3])
PHONE = np.array([0.6, 0.3, 0.7, 0.75, 0.8, 0.85])
SPONGE = np.array([0.8, 0.3, 0.9, 0.95, 1.0, 1.0])
PINCH = np.array([0.9, 0.45, 0.9, 0.95, 1.2, 1.3])
SHAKE = np.array([0.3, 0.05, 0.15, 0.2, 0.25, 0.3])
CLASP = np.array([0.4, 0.2, 0.7, 0.7, 0.75, 0.8])


# --------------------------------------------------------------------------- context

Box = tuple[np.ndarray, np.ndarray]
"""A world axis-aligned box: (low corner, high corner)."""


ROBOT_BASE: tuple[float, float, float] = (0.0, 0.0, 1.06)
"""The robot base's default world position (the worlds' pelvis), facing +x toward the human."""

MEET: Mapping[str, tuple[float, float, float]] = {
    "shaking_hand": (0.45, -0.10, 0.16),
    "cheers": (0.45, -0.08, 0.30),
    "handing_plate": (0.45, 0.0, 0.10),
    "handing_cap": (0.45, -0.08, 0.10),
    "handing_file": (0.47, 0.0, 0.20),
}
"""Where the offering gestures bring the offered hand or object, relative to the robot base
(x toward the human, y the robot's left, z up, m): 0.45-0.55 m in front of the nearer robot
shoulder (about (0, +-0.155, 0.43)), over the table, where the robot's arm reaches. The human
steps in and leans over the table to get there (:func:`lean_in`)."""

MAX_STEP = 0.2
"""The longest step an offering gesture takes toward the table (m; the table's edge permitting)."""
MAX_LEAN = 0.6
"""The most an offering gesture leans forward (rad)."""


@dataclass(frozen=True)
class GestureContext:
    """What a gesture may know.

    Args:
        dims: body sizes.
        root: where the human stands.
        speed: the person's speed factor (1 = nominal; frequencies scale by it).
        amplitude: the person's amplitude factor (1 = nominal; oscillations and extents scale).
        phase: this event's random phase (rad) for periodic parts.
        jitter: this event's random numbers in [-1, 1] (8), for small pose variations.
        hold_s: how long this event lasts.
        rest: the idle pose at this time (the gesture's starting point).
        box: object name -> its world box, or None when the scene has no such object.
        holding: object -> hand, what the human holds now.
    """

    dims: BodyDims
    root: Root
    speed: float
    amplitude: float
    phase: float
    jitter: np.ndarray
    hold_s: float
    rest: Pose
    box: Callable[[str], Box | None]
    holding: Mapping[str, str] = field(default_factory=dict)
    robot_base: tuple[float, float, float] = ROBOT_BASE
    """The robot base's (pelvis's) world position: the offering gestures reach toward it."""

    def meet(self, offset: tuple[float, float, float]) -> np.ndarray:
        """The world point at ``offset`` from the robot base (x forward, y left, z up)."""
        out: np.ndarray = np.asarray(self.robot_base, dtype=float) + np.asarray(offset, dtype=float)
        return out

    def locate(self, *names: str) -> np.ndarray | None:
        """The box centre of the first of ``names`` the scene has, or None."""
        for name in names:
            b = self.box(name)
            if b is not None:
                out: np.ndarray = 0.5 * (b[0] + b[1])
                return out
        return None

    def side_point(self, p: np.ndarray, side: str, pose: Pose) -> np.ndarray:
        """A world point in the side frame of ``side`` with the torso of ``pose``."""
        return world_to_side(p, side, self.dims, self.root, pose)

    def torso_point(self, p: np.ndarray) -> np.ndarray:
        """A world point in the upright, unstepped torso frame (hip origin, x forward, y left)."""
        upright = replace(self.rest, step=0.0, lean=0.0, twist=0.0, roll=0.0)
        hip, r = torso_frame(self.dims, self.root, upright)
        out: np.ndarray = r.T @ (np.asarray(p, dtype=float) - hip)
        return out

    def rest_world_dir(self) -> np.ndarray:
        """The horizontal world direction from the robot toward the human (the human's back)."""
        return np.array([-math.cos(self.root.yaw), -math.sin(self.root.yaw), 0.0])

    def osc(self, freq_hz: float, tau: float, extra_phase: float = 0.0) -> float:
        """``sin`` of this event's oscillation at ``freq_hz`` (scaled by the person's speed)."""
        return math.sin(2 * math.pi * freq_hz * self.speed * tau + self.phase + extra_phase)

    def j(self, k: int, scale: float) -> float:
        """This event's k-th jitter number times ``scale``."""
        return float(self.jitter[k % len(self.jitter)]) * scale


Gesture = Callable[[GestureContext, float], Pose]
"""A gesture: (context, seconds since it started) -> the fully shown pose."""


def _look_at(ctx: GestureContext, pose: Pose, p: np.ndarray) -> Pose:
    """``pose`` with the head turned toward the world point ``p``."""
    hip, r = torso_frame(ctx.dims, ctx.root, pose)
    q = r.T @ (p - hip) - np.array([0.0, 0.0, ctx.dims.spine + ctx.dims.neck + 1.5 * ctx.dims.head_r])
    yaw = math.atan2(q[1], q[0])
    pitch = math.atan2(-q[2], math.hypot(q[0], q[1]))
    return replace(pose, head_yaw=float(np.clip(yaw, -1.0, 1.0)), head_pitch=float(np.clip(pitch, -0.6, 0.8)))


def _other(side: str) -> str:
    return "right" if side == "left" else "left"


def _free_hand(ctx: GestureContext, preferred: str) -> str:
    """``preferred``, unless that hand holds something and the other does not."""
    busy = set(ctx.holding.values())
    if preferred in busy and _other(preferred) not in busy:
        return _other(preferred)
    return preferred


def _step_room(ctx: GestureContext) -> float:
    """How far the human may step forward before the pelvis meets the table's edge (m)."""
    b = ctx.box("table")
    if b is None:
        return MAX_STEP
    fwd = -ctx.rest_world_dir()
    corners = np.array([[x, y] for x in (b[0][0], b[1][0]) for y in (b[0][1], b[1][1])])
    ahead = float(np.min((corners - np.array([ctx.root.x, ctx.root.y])) @ fwd[:2]))
    pelvis_half = 0.10 * ctx.dims.hip_z / 0.93
    return float(np.clip(ahead - pelvis_half - 0.01, 0.0, MAX_STEP))


def unlean(v: np.ndarray | tuple[float, ...], pose: Pose) -> np.ndarray:
    """A side-frame direction of the upright torso, expressed in the side frame of ``pose``'s leaning torso."""
    out: np.ndarray = rot_y(-pose.lean) @ np.asarray(v, dtype=float)
    return out


def lean_in(ctx: GestureContext, pose: Pose, side: str, wrist: np.ndarray, share: float = 0.9) -> Pose:
    """``pose`` stepped toward the table and leaned forward just enough for ``side`` to reach.

    The candidates (step up to :data:`MAX_STEP`, the table's edge permitting; lean up to
    :data:`MAX_LEAN`) are tried cheapest first (a step counts 2 rad per m); the first that puts
    the world point ``wrist`` within ``share`` of the arm's length wins, else the farthest.
    """
    reach = share * (ctx.dims.upper + ctx.dims.fore)
    room = _step_room(ctx)
    cands = sorted(
        ((float(st), float(le)) for st in np.linspace(0.0, room, 6) for le in np.linspace(0.0, MAX_LEAN, 13)),
        key=lambda c: 2.0 * c[0] + c[1],
    )
    for st, le in cands:
        cand = replace(pose, step=st, lean=le)
        if float(np.linalg.norm(ctx.side_point(wrist, side, cand))) <= reach:
            return cand
    return replace(pose, step=room, lean=MAX_LEAN)


def _offer_arm(
    ctx: GestureContext,
    pose: Pose,
    side: str,
    wrist: np.ndarray,
    fingers: np.ndarray,
    finger_dir: tuple[float, float, float],
    palm: tuple[float, float, float],
    elbow_hint: tuple[float, float, float],
) -> ArmPose:
    """The ``side`` arm with its wrist at the world point ``wrist``; directions as if upright."""
    hint = unlean(elbow_hint, pose)
    return arm_ik(
        ctx.dims,
        ctx.side_point(wrist, side, pose),
        fingers,
        unit(unlean(finger_dir, pose)),
        unlean(palm, pose),
        (float(hint[0]), float(hint[1]), float(hint[2])),
    )


# --------------------------------------------------------------------------- the gestures


def idle(ctx: GestureContext, tau: float) -> Pose:
    """Idle: the rest pose (breathing and sway are in ``ctx.rest``)."""
    return ctx.rest


_POINT_GAP = 0.18
"""How far short of its target (toward the human) a pointing fingertip stops (m), reach permitting."""
_POINT_RISE = 0.08
"""How far above the target's centre the pointing fingertip stops (m)."""


_POINT_CACHE: dict[tuple[object, ...], tuple[float, ArmPose]] = {}


def _solve_pointing(ctx: GestureContext, p: np.ndarray, side: str, twist: float) -> tuple[float, ArmPose]:
    """The lean and the arm that point ``side``'s index at the world point ``p`` (cached by the caller)."""
    # the fingertip stops _POINT_GAP short of the object, in line with it as seen from the
    # human's side of the table (same y), _POINT_RISE above it
    back = ctx.rest_world_dir()
    tip_w = p + _POINT_GAP * back + np.array([0.0, 0.0, _POINT_RISE])
    reach = 0.96 * (ctx.dims.upper + ctx.dims.fore + ctx.dims.index_reach)
    pose = replace(ctx.rest, lean=0.6, twist=twist, roll=0.0)
    for lean in np.linspace(0.05, 0.6, 12):
        cand = replace(ctx.rest, lean=float(lean) + ctx.j(0, 0.03), twist=twist, roll=0.0)
        if float(np.linalg.norm(ctx.side_point(tip_w, side, cand))) <= reach:
            pose = cand
            break
    tip = ctx.side_point(tip_w, side, pose)
    if float(np.linalg.norm(tip)) > reach:
        tip = unit(tip) * reach
    aim = ctx.side_point(p, side, pose) - tip
    arm = tip_ik(ctx.dims, tip, POINT, np.array([0.0, -0.4, -1.0]), (0.0, 0.5, -1.0), finger_dir=unit(aim))
    return pose.lean, arm


def _pointing(*targets: str) -> Gesture:
    """Point the index finger of the nearer hand at the first of ``targets`` the scene has."""

    def gesture(ctx: GestureContext, tau: float) -> Pose:
        p = ctx.locate(*targets)
        if p is None:
            p = np.array([ctx.root.x - 0.8, ctx.root.y, ctx.dims.hip_z])
        rel = ctx.torso_point(p)
        side = _free_hand(ctx, "left" if rel[1] > 0.12 else "right")
        twist = float(np.clip(0.6 * math.atan2(rel[1], rel[0]), -0.5, 0.5))
        key = (ctx.dims, ctx.root, side, np.round(p, 3).tobytes(), round(ctx.j(0, 0.03), 6))
        solved = _POINT_CACHE.get(key)
        if solved is None:
            if len(_POINT_CACHE) > 4096:
                _POINT_CACHE.clear()
            solved = _POINT_CACHE[key] = _solve_pointing(ctx, p, side, twist)
        lean, arm = solved
        pose = replace(ctx.rest, lean=lean, twist=twist, roll=0.0)
        return _look_at(ctx, pose.with_arm(side, arm), p)

    return gesture


def pointing_table(ctx: GestureContext, tau: float) -> Pose:
    """Point at the table: the right index taps the table top just in front of the human."""
    b = ctx.box("table")
    top = 0.95 if b is None else float(b[1][2])
    edge = ctx.root.x - 0.3 if b is None else float(b[1][0])
    right = rot_z(ctx.root.yaw) @ np.array([0.0, -1.0, 0.0])
    spot = np.array([edge - 0.20, ctx.root.y, top]) + 0.12 * right
    side = _free_hand(ctx, "right")
    pose = replace(ctx.rest, lean=0.30 + ctx.j(0, 0.04), twist=0.0)
    tap = 0.03 + 0.025 * ctx.amplitude * (0.5 + 0.5 * ctx.osc(2.0, tau))
    tip = ctx.side_point(spot + np.array([0.0, 0.0, tap]), side, pose)
    down = ctx.side_point(spot, side, pose) - ctx.side_point(spot + np.array([0.0, 0.0, 0.1]), side, pose)
    arm = tip_ik(
        ctx.dims,
        tip,
        POINT,
        np.array([-1.0, 0.0, 0.0]),
        (0.0, 1.0, -0.3),
        finger_dir=unit(down + np.array([0.03, 0, 0])),
    )
    return _look_at(ctx, pose.with_arm(side, arm), spot)


def waving(ctx: GestureContext, tau: float) -> Pose:
    """Waving: the right hand up beside the head, palm to the robot, the forearm swaying sideways."""
    sway = (0.35 + ctx.j(1, 0.05)) * ctx.amplitude * ctx.osc(1.6, tau)
    du = unit((0.3, 0.8, -0.35 + ctx.j(0, 0.1)))
    df = unit((0.15, math.sin(sway), math.cos(sway)))
    arm = arm_from_dirs(du, df, OPEN, palm=np.array([1.0, 0.0, 0.0]))
    return replace(ctx.rest, head_pitch=0.0, head_yaw=0.0).with_arm("right", arm)


def spreading_hands(ctx: GestureContext, tau: float) -> Pose:
    """Spreading hands: both arms out to the sides and forward, palms up, fingers spread."""
    pose = replace(ctx.rest, head_pitch=0.05)
    open_ = 0.08 * ctx.amplitude * ctx.osc(0.7, tau)
    for k, side in enumerate(SIDES):
        du = unit((0.45, 0.6 + open_, -0.75))
        df = unit((0.75, 0.55 + open_ + ctx.j(k, 0.05), 0.1))
        pose = pose.with_arm(side, arm_from_dirs(du, df, SPREAD, palm=np.array([0.0, 0.2, 1.0])))
    return pose


def thumbup(ctx: GestureContext, tau: float) -> Pose:
    """Thumbs up: both forearms forward, fists, thumbs up, a small pump."""
    pose = replace(ctx.rest, head_pitch=0.05)
    pump = 0.08 * ctx.amplitude * ctx.osc(1.0, tau)
    for k, side in enumerate(SIDES):
        du = unit((0.35, 0.12, -0.93))
        df = unit((0.95, -0.1 + ctx.j(k, 0.05), 0.3 + pump))
        pose = pose.with_arm(side, arm_from_dirs(du, df, THUMB_UP, palm=np.array([0.0, -1.0, 0.0])))
    return pose


def shaking_hand(ctx: GestureContext, tau: float) -> Pose:
    """Offering a handshake: stepping in and leaning over the table, the right hand out to the
    robot's right hand (:data:`MEET`), palm vertical."""
    bob = 0.012 * ctx.amplitude * ctx.osc(1.2, tau)
    back = ctx.rest_world_dir()
    palm_c = ctx.meet(MEET["shaking_hand"]) + np.array([0.0, ctx.j(0, 0.02), bob])
    wrist = palm_c + 0.085 * back + np.array([0.0, 0.0, 0.02])
    pose = lean_in(ctx, replace(ctx.rest, head_pitch=0.15), "right", wrist)
    arm = _offer_arm(ctx, pose, "right", wrist, SHAKE, (1.0, -0.15, -0.15), (0.0, -1.0, 0.0), (0.0, 0.8, -1.0))
    return pose.with_arm("right", arm)


def taking_photo(ctx: GestureContext, tau: float) -> Pose:
    """Taking a photo: both hands raise a phone in front of the face, palms to the robot."""
    pose = replace(ctx.rest, head_pitch=0.05, head_yaw=0.0)
    d = ctx.dims.upper + ctx.dims.fore
    for side in SIDES:
        wrist = np.array([0.55 * d, -(ctx.dims.shoulder_half - 0.075), 0.08 + ctx.j(0, 0.02)])
        arm = arm_ik(ctx.dims, wrist, PHONE, unit((0.15, -0.25, 1.0)), np.array([1.0, -0.3, 0.0]), (0.0, 1.0, -0.6))
        pose = pose.with_arm(side, arm)
    return pose


def cheers(ctx: GestureContext, tau: float) -> Pose:
    """Cheers: leaning in, the right fist raises a bottle toward the robot (:data:`MEET`) and
    clinks it forward."""
    clink = 0.04 * ctx.amplitude * max(0.0, ctx.osc(0.8, tau))
    back = ctx.rest_world_dir()
    bottle = ctx.meet(MEET["cheers"]) + np.array([0.0, 0.0, ctx.j(0, 0.02)]) - clink * back
    wrist = bottle + 0.05 * back + np.array([0.0, 0.0, -0.04])
    pose = lean_in(ctx, replace(ctx.rest, head_pitch=0.0), "right", wrist)
    arm = _offer_arm(ctx, pose, "right", wrist, BOTTLE, (1.0, -0.25, 0.2), (0.0, -1.0, 0.0), (0.0, 0.7, -1.0))
    return pose.with_arm("right", arm)


def cancel(ctx: GestureContext, tau: float) -> Pose:
    """Cancel: both forearms crossed in an X in front of the chest, palms to the robot."""
    pose = replace(ctx.rest, head_pitch=0.1)
    d = ctx.dims.upper + ctx.dims.fore
    for side in SIDES:
        fwd = 0.42 * d + (0.03 if side == "right" else 0.0)
        wrist = np.array([fwd, -(ctx.dims.shoulder_half + 0.07), -0.08 + ctx.j(0, 0.02)])
        arm = arm_ik(ctx.dims, wrist, OPEN, None, np.array([1.0, 0.0, 0.0]), (0.0, 1.0, -1.2))
        pose = pose.with_arm(side, arm)
    return pose


def palmup(ctx: GestureContext, tau: float) -> Pose:
    """Palm up: the right forearm forward at waist height, the open palm up ("give it to me")."""
    d = ctx.dims.upper + ctx.dims.fore
    wrist = np.array([0.5 * d, 0.0 + ctx.j(0, 0.02), -0.55 * d])
    arm = arm_ik(ctx.dims, wrist, OPEN, unit((1.0, -0.1, 0.0)), np.array([0.0, 0.0, 1.0]), (0.0, 0.3, -1.0))
    return replace(ctx.rest, head_pitch=0.3).with_arm(_free_hand(ctx, "right"), arm)


def _side_y(ctx: GestureContext, side: str) -> np.ndarray:
    """The world direction of ``side`` (outward) for the upright, unturned human."""
    out: np.ndarray = rot_z(ctx.root.yaw) @ np.array([0.0, SIGN[side], 0.0])
    return out


def _offer(ctx: GestureContext, side: str, fingers: np.ndarray, meet: str) -> Pose:
    """One arm extended over the table toward the robot (:data:`MEET`), palm up, an object on it."""
    back = ctx.rest_world_dir()
    wrist = ctx.meet(MEET[meet]) + 0.05 * back + np.array([0.0, ctx.j(0, 0.02), -0.02])
    pose = lean_in(ctx, replace(ctx.rest, head_pitch=0.2), side, wrist)
    arm = _offer_arm(ctx, pose, side, wrist, fingers, (1.0, -0.2, 0.0), (0.0, 0.1, 1.0), (0.0, 0.5, -1.0))
    return pose.with_arm(side, arm)


def handing_plate(ctx: GestureContext, tau: float) -> Pose:
    """Handing a plate: leaning in, both arms extended toward the robot (:data:`MEET`), palms up
    side by side, the plate on the right palm."""
    back = ctx.rest_world_dir()
    centre = ctx.meet(MEET["handing_plate"]) + np.array([0.0, 0.0, ctx.j(0, 0.02)])
    wrists = {s: centre + 0.05 * back + 0.09 * _side_y(ctx, s) - np.array([0.0, 0.0, 0.02]) for s in SIDES}
    pose = lean_in(ctx, replace(ctx.rest, head_pitch=0.3), "right", wrists["right"])
    for side in SIDES:
        arm = _offer_arm(ctx, pose, side, wrists[side], HOLD, (1.0, -0.15, 0.0), (0.0, 0.0, 1.0), (0.0, 0.4, -1.0))
        pose = pose.with_arm(side, arm)
    return pose


def handing_cap(ctx: GestureContext, tau: float) -> Pose:
    """Handing the cap: leaning in, the left arm extended toward the robot, the cap on the palm."""
    return _offer(ctx, "left", HOLD, "handing_cap")


def handing_file(ctx: GestureContext, tau: float) -> Pose:
    """Handing a file: leaning in, both hands hold the paper out toward the robot (:data:`MEET`),
    pinched at its sides."""
    back = ctx.rest_world_dir()
    centre = ctx.meet(MEET["handing_file"]) + np.array([0.0, 0.0, ctx.j(0, 0.02)])
    wrists = {s: centre + 0.06 * back + 0.11 * _side_y(ctx, s) for s in SIDES}
    pose = lean_in(ctx, replace(ctx.rest, head_pitch=0.2), "right", wrists["right"])
    for side in SIDES:
        arm = _offer_arm(ctx, pose, side, wrists[side], PINCH, (1.0, -0.4, 0.1), (0.0, -0.6, 1.0), (0.0, 0.6, -1.0))
        pose = pose.with_arm(side, arm)
    return pose


def retrieve_file(ctx: GestureContext, tau: float) -> Pose:
    """Retrieve the file: the right hand close to the chest, palm up, fingers beckoning."""
    d = ctx.dims.upper + ctx.dims.fore
    curl = 0.2 + 0.9 * (0.5 + 0.5 * ctx.osc(1.5, tau))
    fingers = np.array([0.3, 0.1, curl, curl, curl, curl])
    wrist = np.array([0.45 * d, -0.3 * d + ctx.j(0, 0.02), -0.2 * d])
    arm = arm_ik(ctx.dims, wrist, fingers, unit((1.0, -0.3, 0.2)), np.array([0.0, 0.0, 1.0]), (0.0, 0.3, -1.0))
    return replace(ctx.rest, head_pitch=0.1).with_arm("right", arm)


def washing(ctx: GestureContext, tau: float) -> Pose:
    """Washing: the left palm holds an imagined plate low in front, the right hand scrubs circles."""
    d = ctx.dims.upper + ctx.dims.fore
    pose = replace(ctx.rest, lean=0.15, head_pitch=0.55)
    plate = np.array([0.55 * d, -(ctx.dims.shoulder_half - 0.04), -0.62 * d])
    left = arm_ik(ctx.dims, plate, OPEN, unit((1.0, -0.3, 0.0)), np.array([0.0, 0.0, 1.0]), (0.0, 0.4, -1.0))
    centre = side_to_torso(plate, "left", ctx.dims) + np.array([0.0, -0.02, 0.08])
    rad = 0.05 * ctx.amplitude
    c = centre + rad * np.array([ctx.osc(1.3, tau, math.pi / 2), ctx.osc(1.3, tau), 0.0])
    right = arm_ik(
        ctx.dims, torso_to_side(c, "right", ctx.dims), SPONGE, unit((1.0, -0.5, -0.2)), np.array([0.0, 0.0, -1.0])
    )
    return pose.with_arm("left", left).with_arm("right", right)


def lie_down(ctx: GestureContext, tau: float) -> Pose:
    """Lying down: the torso reclines far back, both hands clasped behind the head."""
    pose = replace(ctx.rest, lean=-0.75 + ctx.j(0, 0.05), head_pitch=-0.25, head_yaw=0.0)
    for side in SIDES:
        wrist = np.array([-0.08, -(ctx.dims.shoulder_half - 0.07), ctx.dims.neck + 2.0 * ctx.dims.head_r])
        arm = arm_ik(ctx.dims, wrist, CLASP, np.array([0.0, -1.0, 0.1]), np.array([1.0, 0.0, 0.0]), (0.3, 1.0, 0.4))
        pose = pose.with_arm(side, arm)
    return pose


def sit_up(ctx: GestureContext, tau: float) -> Pose:
    """Sitting up: the torso straightens from reclined to upright, both arms stretched overhead."""
    k = min(1.0, tau / max(0.5, 0.8 * ctx.hold_s))
    pose = replace(ctx.rest, lean=-0.4 + 0.5 * k, head_pitch=-0.1, head_yaw=0.0)
    for k2, side in enumerate(SIDES):
        du = unit((0.15, 0.3 + ctx.j(k2, 0.05), 1.0))
        df = unit((0.05, 0.1, 1.0))
        pose = pose.with_arm(side, arm_from_dirs(du, df, OPEN, palm=np.array([0.3, -1.0, 0.0])))
    return pose


GESTURES: dict[str, Gesture] = {
    "idle": idle,
    "pointing_can": _pointing("can"),
    "pointing_table": pointing_table,
    "pointing_tissuebox": _pointing("tissue_box"),
    "pointing_plate": _pointing("plate"),
    "pointing_plates": _pointing("plate_stack"),
    "pointing_sponge": _pointing("sponge"),
    "pointing_book": _pointing("book", "shelf"),
    "pointing_cap": _pointing("hat_rack"),
    "pointing_file": _pointing("paper"),
    "waving": waving,
    "handing_plate": handing_plate,
    "handing_cap": handing_cap,
    "handing_file": handing_file,
    "palmup": palmup,
    "washing": washing,
    "cancel": cancel,
    "thumbup": thumbup,
    "taking_photo": taking_photo,
    "spreading_hands": spreading_hands,
    "lie_down": lie_down,
    "sit_up": sit_up,
    "shaking_hand": shaking_hand,
    "cheers": cheers,
    "retrieve_file": retrieve_file,
}
"""Every intention of both scenarios -> its gesture."""

HANDED_OBJECTS: dict[str, tuple[str, str]] = {
    "handing_plate": ("plate", "right"),
    "handing_cap": ("cap", "left"),
    "handing_file": ("paper", "right"),
}
"""Handing gestures -> (the object handed, the hand it rests in)."""

PROPS: dict[str, str] = {"cheers": "human_bottle", "taking_photo": "human_phone"}
"""Gestures that show a prop of the human's own (a geom in the right hand, hidden otherwise)."""


def reach_tip(ctx: GestureContext, pose: Pose, side: str, target: np.ndarray, max_step: float = 0.15) -> Pose:
    """``pose`` with the index fingertip of ``side`` on the world point ``target``.

    The human steps up to ``max_step`` toward the robot and leans forward as little as needed
    to bring the target within 95 % of the arm's reach; an unreachable target is approached
    as far as the arm goes, along the line to it.

    Args:
        ctx: the gesture context.
        pose: the pose to start from (its head and other arm are kept).
        side: the reaching hand.
        target: the world point.
        max_step: the longest step toward the robot (m).

    Returns:
        The reaching pose.
    """
    dims = ctx.dims
    reach = 0.95 * (dims.upper + dims.fore + dims.index_reach)
    best = replace(pose, step=max_step, lean=0.8, twist=0.0, roll=0.0)
    for lean in np.linspace(0.0, 0.8, 17):
        cand = replace(pose, step=max_step, lean=float(lean), twist=0.0, roll=0.0)
        if float(np.linalg.norm(ctx.side_point(target, side, cand))) <= reach:
            best = cand
            break
    t = ctx.side_point(target, side, best)
    d = float(np.linalg.norm(t))
    if d > reach / 0.95 * 0.99:
        t = t / d * reach / 0.95 * 0.99
    arm = tip_ik(dims, t, OPEN * np.array([1, 1, 0, 1, 1, 1]), np.array([0.0, -0.3, -1.0]), (0.0, 0.8, -1.0))
    return _look_at(ctx, best.with_arm(side, arm), np.asarray(target, dtype=float))
