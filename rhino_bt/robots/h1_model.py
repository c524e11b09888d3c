"""The project's own MJCF model of the Unitree H1 upper body, written from Unitree's published figures.

``python -m rhino_bt.robots.h1_model`` writes ``models/h1/h1_upper.xml``. The model is described
here in Python (bodies, joints, inertias, primitive geometry) from the origins, axes,
ranges and masses of Unitree's H1 URDF and turned into MJCF; a test fails when the committed
file is not what this generator writes.
The same file is the single source of truth for both simulators: MuJoCo loads it directly and
pinocchio loads it with ``pin.buildModelFromMJCF`` (:mod:`rhino_bt.robots.kinematics`).

The model:

- ``pelvis`` is fixed to the world (no freejoint) at ``PELVIS_HEIGHT`` = 1.06 m (the menagerie
  pelvis height, close to the real robot's standing height). ``torso_link`` is welded to it
  (the torso joint is locked: absent).
- Per arm, five hinges with the Unitree names and Unitree's H1 URDF origins, axes, ranges and masses:
  shoulder pitch/roll/yaw, elbow, wrist roll (``*_hand_joint``). The right arm is the mirror
  image of the left in the pelvis xz-plane, with Unitree's convention: the same joint axes, and
  the ranges of the x- and z-axis joints mirrored (so q = 0 is the same pose on both sides).
- Per hand, the Inspire hand: 6 actuated joints and 6 mimic joints (thumb intermediate = 1.6 x
  thumb pitch, thumb distal = 2.4 x thumb pitch, each finger's intermediate = 1 x its proximal),
  coupled by ``<equality joint>`` constraints. The right hand is the exact mirror image of the
  left (the mirrored joint axis is ``-M a`` with ``M = diag(1, -1, 1)``, so a positive angle
  closes both hands); its link frames therefore differ from the Unitree URDF's right hand by a
  half turn about the local x axis, its geometry does not.
- A 2-DoF active head (``head_yaw_joint``, ``head_pitch_joint``) on top of the torso, with the
  RGB-D camera ``head_rgb`` at the D435 mount of Unitree's H1 URDF (torso frame x 0.11, z 0.69). The
  camera looks along +x at q = 0; a positive pitch looks down.
- One position actuator per joint of :data:`rhino_bt.robots.h1.JOINT_NAMES`, in that order,
  named like its joint; gains and force limits from :data:`~rhino_bt.robots.h1.KP`,
  :data:`~rhino_bt.robots.h1.KD` and :data:`~rhino_bt.robots.h1.EFFORT`.
- Robot bodies have ``gravcomp="1"``: the robot's own weight is compensated, as the real arm
  controllers do with a gravity feed-forward; the PD servo only tracks (it would otherwise sag
  about 0.09 rad at the shoulder with kp 120).
- Sites: the 14 safety key points (``left_kp_shoulder_pitch`` ...), ``left_palm`` and
  ``right_palm`` (the grasp point, 4 cm in front of the palm; the palm normal is the site's -x
  axis), and ``head_rgb`` at the camera.
- Collision bits: robot geoms have contype 2, conaffinity 1, so they touch the world (contype
  1) but not each other.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from rhino_bt.robots import h1

PELVIS_HEIGHT = 1.06
"""Height of the fixed pelvis above the floor (m)."""

MODEL_PATH = Path(__file__).resolve().parents[2] / "models" / "h1" / "h1_upper.xml"
"""Where the generated model lives in the repository."""

ROBOT_CONTYPE = 2
ROBOT_CONAFFINITY = 1

Vec3 = tuple[float, float, float]

_DARK = (0.15, 0.15, 0.17, 1.0)
_GREY = (0.55, 0.56, 0.6, 1.0)
_SILVER = (0.78, 0.79, 0.82, 1.0)
_HAND = (0.85, 0.85, 0.82, 1.0)
_CAMERA = (0.1, 0.1, 0.1, 1.0)


@dataclass(frozen=True)
class Joint:
    """A hinge joint of the model.

    Args:
        name: the joint's name.
        axis: the hinge axis in the child body's frame.
        range: (lower, upper) limits in rad; None for an unlimited (mimic) joint.
        armature: rotor inertia added to the joint (kg m^2).
        damping: passive viscous damping (Nm s/rad).
    """

    name: str
    axis: Vec3
    range: tuple[float, float] | None
    armature: float
    damping: float = 0.0


@dataclass(frozen=True)
class Geom:
    """A primitive geom.

    Args:
        type: ``box``, ``capsule``, ``cylinder`` or ``sphere``.
        size: MuJoCo size (half sizes; radius and half length).
        pos: centre in the body frame (ignored when ``fromto`` is given).
        fromto: the two end points of a capsule or cylinder.
        rgba: colour.
        collide: whether the geom takes part in contacts.
        name: an optional geom name.
    """

    type: str
    size: tuple[float, ...]
    pos: Vec3 = (0.0, 0.0, 0.0)
    fromto: tuple[float, float, float, float, float, float] | None = None
    rgba: tuple[float, float, float, float] = _DARK
    collide: bool = True
    name: str | None = None


@dataclass(frozen=True)
class Site:
    """A named point (and frame) on a body."""

    name: str
    pos: Vec3
    size: float = 0.01
    rgba: tuple[float, float, float, float] = (1.0, 0.3, 0.1, 0.0)


@dataclass(frozen=True)
class Camera:
    """A camera on a body (looking along its -z axis, y up), given by its x and y axes."""

    name: str
    pos: Vec3
    xyaxes: tuple[float, float, float, float, float, float]
    fovy: float


@dataclass(frozen=True)
class Body:
    """A body of the kinematic tree.

    Args:
        name: the body's name (the Unitree link name).
        pos: origin in the parent's frame.
        rpy: orientation in the parent's frame (URDF roll-pitch-yaw, rad).
        mass: mass (kg).
        com: centre of mass in the body frame.
        inertia: principal moments about the centre of mass, along the body axes.
        joint: the joint to the parent; None welds the body to it.
        geoms, sites, cameras: what the body carries.
        children: child bodies.
    """

    name: str
    pos: Vec3
    rpy: Vec3
    mass: float
    com: Vec3
    inertia: Vec3
    joint: Joint | None = None
    geoms: tuple[Geom, ...] = ()
    sites: tuple[Site, ...] = ()
    cameras: tuple[Camera, ...] = ()
    children: tuple[Body, ...] = field(default_factory=tuple)


@dataclass(frozen=True)
class Mimic:
    """A coupled joint: ``q[joint] = multiplier * q[source]``."""

    joint: str
    source: str
    multiplier: float


def box_inertia(mass: float, half: Vec3) -> Vec3:
    """Principal moments of a solid box.

    Args:
        mass: the box's mass (kg).
        half: half sizes along x, y, z (m).

    Returns:
        (Ixx, Iyy, Izz) about the centre (kg m^2).
    """
    x, y, z = (2 * h for h in half)
    k = mass / 12.0
    return (k * (y * y + z * z), k * (x * x + z * z), k * (x * x + y * y))


def _scale(v: Sequence[float], s: float) -> Vec3:
    return (v[0] * s, v[1] * s, v[2] * s)


def _link(
    name: str,
    pos: Vec3,
    rpy: Vec3,
    mass: float,
    tip: Vec3,
    radius: float,
    joint: Joint | None,
    *,
    rgba: tuple[float, float, float, float] = _DARK,
    extra_geoms: tuple[Geom, ...] = (),
    sites: tuple[Site, ...] = (),
    children: tuple[Body, ...] = (),
) -> Body:
    """A link drawn as a capsule from its origin to ``tip``, with the inertia of that capsule's box."""
    com = _scale(tip, 0.5)
    half = tuple(abs(c) / 2 + radius for c in tip)
    inertia = box_inertia(mass, (half[0], half[1], half[2]))
    capsule = Geom("capsule", (radius,), fromto=(0.0, 0.0, 0.0, *tip), rgba=rgba)
    return Body(name, pos, rpy, mass, com, inertia, joint, (capsule, *extra_geoms), sites, (), children)


# ----------------------------------------------------------------------------------- the hand

_FINGER_TIP: Vec3 = (-0.005, -0.04, -0.004)
"""The fingertip in the intermediate link's frame (TeleVision's L_index_tip)."""
_FINGER_INTERMEDIATE: Vec3 = (-0.0024229, -0.032041, -0.001)
_FINGERS: tuple[tuple[str, Vec3, Vec3], ...] = (
    ("index", (0.00028533, -0.13653, 0.032268), (-0.034907, 0.0, 0.0)),
    ("middle", (0.00028533, -0.1371, 0.01295), (0.0, 0.0, 0.0)),
    ("ring", (0.00028533, -0.13691, -0.0062872), (0.05236, 0.0, 0.0)),
    ("pinky", (0.00028533, -0.13571, -0.025488), (0.10472, 0.0, 0.0)),
)
_FINGER_AXIS: Vec3 = (0.0, 0.0, -1.0)

# Finger link masses (the Inspire hand's: 0.002-0.0066 kg each); the 12 links sum to the hand subtree's
# 0.206 kg minus the 0.15543 kg of hand link and palm.
_M_THUMB = (0.0022, 0.0066, 0.0044, 0.0030)
_M_FINGER = (0.0046, 0.00399)
_M_HAND_LINK = 0.014
_M_PALM = 0.14143
_FINGER_ARMATURE = 0.001
_FINGER_DAMPING = 0.01

MIMICS: tuple[Mimic, ...] = tuple(
    Mimic(f"{s}_{j}", f"{s}_{src}", k)
    for s in ("L", "R")
    for j, src, k in (
        ("thumb_intermediate_joint", "thumb_proximal_pitch_joint", 1.6),
        ("thumb_distal_joint", "thumb_proximal_pitch_joint", 2.4),
        ("index_intermediate_joint", "index_proximal_joint", 1.0),
        ("middle_intermediate_joint", "middle_proximal_joint", 1.0),
        ("ring_intermediate_joint", "ring_proximal_joint", 1.0),
        ("pinky_intermediate_joint", "pinky_proximal_joint", 1.0),
    )
)
"""The Inspire hands' coupled joints (Unitree's H1 URDF)."""


def _hand_joint(name: str, axis: Vec3, rng: tuple[float, float] | None) -> Joint:
    return Joint(name, axis, rng, _FINGER_ARMATURE, _FINGER_DAMPING)


def _left_hand() -> Body:
    """``L_hand_base_link`` (the palm) with the thumb and four fingers."""
    fingers: list[Body] = []
    for finger, origin, rpy in _FINGERS:
        intermediate = _link(
            f"L_{finger}_intermediate",
            _FINGER_INTERMEDIATE,
            (0.0, 0.0, 0.0),
            _M_FINGER[1],
            _FINGER_TIP,
            0.0075,
            _hand_joint(f"L_{finger}_intermediate_joint", _FINGER_AXIS, None),
            rgba=_HAND,
        )
        proximal = _link(
            f"L_{finger}_proximal",
            origin,
            rpy,
            _M_FINGER[0],
            _FINGER_INTERMEDIATE,
            0.008,
            _hand_joint(f"L_{finger}_proximal_joint", _FINGER_AXIS, (0.0, 1.7)),
            rgba=_HAND,
            children=(intermediate,),
        )
        fingers.append(proximal)
    thumb_distal = _link(
        "L_thumb_distal",
        (0.020248, -0.010156, -0.0012),
        (0.0, 0.0, 0.0),
        _M_THUMB[3],
        (0.018, -0.012, -0.001),
        0.0075,
        _hand_joint("L_thumb_distal_joint", _FINGER_AXIS, None),
        rgba=_HAND,
    )
    thumb_intermediate = _link(
        "L_thumb_intermediate",
        (0.04407, -0.034553, -0.0008),
        (0.0, 0.0, 0.0),
        _M_THUMB[2],
        (0.020248, -0.010156, -0.0012),
        0.008,
        _hand_joint("L_thumb_intermediate_joint", _FINGER_AXIS, None),
        rgba=_HAND,
        children=(thumb_distal,),
    )
    thumb_proximal = _link(
        "L_thumb_proximal",
        (0.0099867, 0.0098242, -0.0089),
        (-1.5708, 0.0, 0.16939),
        _M_THUMB[1],
        (0.04407, -0.034553, -0.0008),
        0.009,
        _hand_joint("L_thumb_proximal_pitch_joint", _FINGER_AXIS, (-0.1, 0.6)),
        rgba=_HAND,
        children=(thumb_intermediate,),
    )
    thumb_base = Body(
        "L_thumb_proximal_base",
        (-0.01696, -0.0691, 0.02045),
        (1.5708, -1.5708, 0.0),
        _M_THUMB[0],
        (0.005, 0.005, -0.004),
        box_inertia(_M_THUMB[0], (0.01, 0.01, 0.01)),
        _hand_joint("L_thumb_proximal_yaw_joint", (0.0, 0.0, 1.0), (-0.1, 1.3)),
        (Geom("box", (0.01, 0.01, 0.01), pos=(0.005, 0.005, -0.004), rgba=_HAND),),
        children=(thumb_proximal,),
    )
    palm_half: Vec3 = (0.012, 0.068, 0.043)
    palm_centre: Vec3 = (0.0, -0.068, 0.003)
    return Body(
        "L_hand_base_link",
        (0.003, 0.0, 0.0),
        (0.0, 0.0, math.pi / 2),
        _M_PALM,
        palm_centre,
        box_inertia(_M_PALM, palm_half),
        None,
        (Geom("box", palm_half, pos=palm_centre, rgba=_HAND, name="L_palm"),),
        (Site("left_palm", (-0.04, -0.09, 0.004), 0.012, (0.2, 0.8, 0.2, 0.0)),),
        children=(thumb_base, *fingers),
    )


# ------------------------------------------------------------------------------------ the arm

_ARM_ARMATURE = 0.1


def _kp_sites(side: str, link: str) -> tuple[Site, ...]:
    """The key-point sites a link carries (docs/safety.md), all fixed in that link's frame."""
    elbow_in_yaw: Vec3 = (0.0185, 0.0, -0.198)
    wrist_in_elbow: Vec3 = (0.2605, 0.0, -0.0185)
    points: dict[str, tuple[tuple[str, Vec3], ...]] = {
        "shoulder_pitch": (("shoulder_pitch", (0.0, 0.0, 0.0)),),
        "shoulder_yaw": (("shoulder_yaw", (0.0, 0.0, 0.0)), ("upper_arm_mid", _scale(elbow_in_yaw, 0.5))),
        "elbow": (
            ("elbow", (0.0, 0.0, 0.0)),
            ("forearm_mid", _scale(wrist_in_elbow, 0.5)),
            ("forearm_third", _scale(wrist_in_elbow, 1.0 / 3.0)),
        ),
        "hand": (("wrist", (0.0, 0.0, 0.0)),),
    }
    return tuple(Site(f"{side}_kp_{kind}", pos, 0.015) for kind, pos in points.get(link, ()))


def _left_arm() -> Body:
    """``left_shoulder_pitch_link`` and its subtree, from Unitree's H1 URDF."""
    rng = dict(zip(h1.JOINT_NAMES[:5], h1.H1.lower[:5], strict=True))
    hi = dict(zip(h1.JOINT_NAMES[:5], h1.H1.upper[:5], strict=True))

    def joint(name: str, axis: Vec3) -> Joint:
        full = f"left_{name}"
        return Joint(full, axis, (float(rng[full]), float(hi[full])), _ARM_ARMATURE)

    hand_link = Body(
        "left_hand_link",
        (0.2605, 0.0, -0.0185),
        (0.0, 0.0, 0.0),
        _M_HAND_LINK,
        (0.0, 0.0, 0.0),
        box_inertia(_M_HAND_LINK, (0.01, 0.025, 0.025)),
        joint("hand_joint", (1.0, 0.0, 0.0)),
        (Geom("cylinder", (0.028, 0.006), fromto=(-0.006, 0.0, 0.0, 0.003, 0.0, 0.0), rgba=_SILVER),),
        _kp_sites("left", "hand"),
        children=(_left_hand(),),
    )
    elbow = _link(
        "left_elbow_link",
        (0.0185, 0.0, -0.198),
        (0.0, 0.0, 0.0),
        0.723,
        (0.2605, 0.0, -0.0185),
        0.033,
        joint("elbow_joint", (0.0, 1.0, 0.0)),
        rgba=_DARK,
        extra_geoms=(Geom("cylinder", (0.04, 0.035), fromto=(0.0, -0.035, 0.0, 0.0, 0.035, 0.0), rgba=_GREY),),
        sites=_kp_sites("left", "elbow"),
        children=(hand_link,),
    )
    yaw = _link(
        "left_shoulder_yaw_link",
        (0.0, 0.0, -0.1343),
        (0.0, 0.0, 0.0),
        0.839,
        (0.0185, 0.0, -0.198),
        0.04,
        joint("shoulder_yaw_joint", (0.0, 0.0, 1.0)),
        rgba=_SILVER,
        sites=_kp_sites("left", "shoulder_yaw"),
        children=(elbow,),
    )
    roll = _link(
        "left_shoulder_roll_link",
        (-0.0055, 0.0565, -0.0165),
        (-0.43633, 0.0, 0.0),
        0.793,
        (0.0, 0.0, -0.1343),
        0.042,
        joint("shoulder_roll_joint", (1.0, 0.0, 0.0)),
        rgba=_DARK,
        children=(yaw,),
    )
    return _link(
        "left_shoulder_pitch_link",
        (0.0055, 0.15535, 0.42999),
        (0.43633, 0.0, 0.0),
        1.033,
        (0.0, 0.0565, -0.0165),
        0.048,
        joint("shoulder_pitch_joint", (0.0, 1.0, 0.0)),
        rgba=_GREY,
        sites=_kp_sites("left", "shoulder_pitch"),
        children=(roll,),
    )


# --------------------------------------------------------------------------------- mirroring


def _mirror_name(name: str) -> str:
    if name.startswith("left_"):
        return "right_" + name[5:]
    if name.startswith("L_"):
        return "R_" + name[2:]
    return name


def _m(v: Vec3) -> Vec3:
    return (v[0], -v[1], v[2])


def _mirror_joint(joint: Joint) -> Joint:
    """The mirrored joint: arms keep Unitree's axes (mirrored ranges), hands take ``-M a``."""
    name = _mirror_name(joint.name)
    ax = joint.axis
    if joint.name.startswith("left_"):
        if ax[1] != 0.0 or joint.range is None:
            return replace(joint, name=name)
        lo, hi = joint.range
        return replace(joint, name=name, range=(-hi, -lo))
    return replace(joint, name=name, axis=(-ax[0] + 0.0, ax[1], -ax[2] + 0.0))


def mirror(body: Body) -> Body:
    """The mirror image of a left-side subtree in the pelvis xz-plane (left -> right names).

    Args:
        body: a left-side body (its own frame's y is mirrored with the pelvis's).

    Returns:
        The right-side subtree: positions (x, -y, z), orientations ``M R M`` (rpy (-r, p, -y)).
    """
    geoms = tuple(
        replace(
            g,
            pos=_m(g.pos),
            fromto=None if g.fromto is None else (*_m(g.fromto[:3]), *_m(g.fromto[3:])),
            name=None if g.name is None else _mirror_name(g.name),
        )
        for g in body.geoms
    )
    sites = tuple(replace(s, name=_mirror_name(s.name), pos=_m(s.pos)) for s in body.sites)
    r, p, y = body.rpy
    return Body(
        _mirror_name(body.name),
        _m(body.pos),
        (-r + 0.0, p, -y + 0.0),
        body.mass,
        _m(body.com),
        body.inertia,
        None if body.joint is None else _mirror_joint(body.joint),
        geoms,
        sites,
        body.cameras,
        tuple(mirror(c) for c in body.children),
    )


# ---------------------------------------------------------------------------- torso and head

HEAD_YAW_ORIGIN: Vec3 = (0.04, 0.0, 0.60)
"""The head yaw joint in the torso frame."""
HEAD_PITCH_ORIGIN: Vec3 = (0.0, 0.0, 0.05)
"""The head pitch joint in the head yaw link's frame."""
CAMERA_POS: Vec3 = (0.07, 0.0, 0.043)
"""The camera in the head pitch link's frame: torso frame (0.11, 0, 0.693) at q = 0, the D435 mount."""
CAMERA_FOVY = 58.0
"""Vertical field of view of ``head_rgb`` (deg; the D435 depth stream's)."""


def _head() -> Body:
    lower = dict(zip(h1.JOINT_NAMES, h1.H1.lower, strict=True))
    upper = dict(zip(h1.JOINT_NAMES, h1.H1.upper, strict=True))
    yaw_range = (float(lower["head_yaw_joint"]), float(upper["head_yaw_joint"]))
    pitch_range = (float(lower["head_pitch_joint"]), float(upper["head_pitch_joint"]))
    pitch = Body(
        "head_pitch_link",
        HEAD_PITCH_ORIGIN,
        (0.0, 0.0, 0.0),
        0.3,
        (0.04, 0.0, 0.03),
        box_inertia(0.3, (0.05, 0.07, 0.04)),
        Joint("head_pitch_joint", (0.0, 1.0, 0.0), pitch_range, 0.01, 0.05),
        (
            Geom("box", (0.05, 0.07, 0.045), pos=(0.02, 0.0, 0.035), rgba=_DARK),
            Geom("box", (0.0125, 0.045, 0.0125), pos=(0.0575, 0.0, 0.043), rgba=_CAMERA, collide=False),
            Geom("cylinder", (0.007, 0.002), pos=(0.07, 0.0, 0.043), rgba=(0.2, 0.3, 0.5, 1.0), collide=False),
        ),
        (Site("head_rgb", CAMERA_POS, 0.008),),
        (Camera("head_rgb", CAMERA_POS, (0.0, -1.0, 0.0, 0.0, 0.0, 1.0), CAMERA_FOVY),),
    )
    return Body(
        "head_yaw_link",
        HEAD_YAW_ORIGIN,
        (0.0, 0.0, 0.0),
        0.1,
        (0.0, 0.0, 0.025),
        box_inertia(0.1, (0.025, 0.025, 0.025)),
        Joint("head_yaw_joint", (0.0, 0.0, 1.0), yaw_range, 0.01, 0.05),
        (Geom("cylinder", (0.022, 0.025), pos=(0.0, 0.0, 0.025), rgba=_GREY),),
        children=(pitch,),
    )


def robot_tree() -> Body:
    """The whole robot: the fixed pelvis, the welded torso, both arms and hands, the head.

    Returns:
        The root body (``pelvis``), positioned in the world.
    """
    left = _left_arm()
    torso_half: Vec3 = (0.085, 0.13, 0.2)
    torso = Body(
        "torso_link",
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0),
        17.789,
        (0.0, 0.0, 0.3),
        box_inertia(17.789, torso_half),
        None,
        (
            Geom("box", torso_half, pos=(0.0, 0.0, 0.3), rgba=_DARK, name="torso"),
            Geom("box", (0.07, 0.1, 0.06), pos=(0.0, 0.0, 0.08), rgba=_GREY),
            Geom("cylinder", (0.03, 0.03), pos=(0.04, 0.0, 0.53), rgba=_GREY),
        ),
        children=(left, mirror(left), _head()),
    )
    pelvis_half: Vec3 = (0.06, 0.12, 0.05)
    return Body(
        "pelvis",
        (0.0, 0.0, PELVIS_HEIGHT),
        (0.0, 0.0, 0.0),
        5.39,
        (0.0, 0.0, 0.0),
        box_inertia(5.39, pelvis_half),
        None,
        (Geom("box", pelvis_half, rgba=_GREY, name="pelvis"),),
        children=(torso,),
    )


# ------------------------------------------------------------------------------- MJCF writer


def rpy_to_quat(rpy: Sequence[float]) -> np.ndarray:
    """URDF roll-pitch-yaw (R = Rz(y) Ry(p) Rx(r)) to a unit quaternion.

    Args:
        rpy: roll, pitch, yaw (rad).

    Returns:
        (w, x, y, z).
    """
    r, p, y = (0.5 * a for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def _f(values: Sequence[float] | float) -> str:
    if isinstance(values, float | int):
        values = [values]
    out = []
    for v in values:
        text = format(float(v) + 0.0, ".10g")
        out.append("0" if text == "-0" else text)
    return " ".join(out)


def _rgba(c: Sequence[float]) -> str:
    return _f(c)


def _write_body(parent: ET.Element, body: Body) -> None:
    attrs = {"name": body.name, "pos": _f(body.pos)}
    if any(body.rpy):
        attrs["quat"] = _f(rpy_to_quat(body.rpy).tolist())
    attrs["gravcomp"] = "1"
    el = ET.SubElement(parent, "body", attrs)
    ET.SubElement(el, "inertial", {"pos": _f(body.com), "mass": _f(body.mass), "diaginertia": _f(body.inertia)})
    if body.joint is not None:
        j = body.joint
        jattrs = {"name": j.name, "type": "hinge", "axis": _f(j.axis)}
        if j.range is None:
            jattrs["limited"] = "false"
        else:
            jattrs["limited"] = "true"
            jattrs["range"] = _f(j.range)
        jattrs["armature"] = _f(j.armature)
        jattrs["damping"] = _f(j.damping)
        ET.SubElement(el, "joint", jattrs)
    for g in body.geoms:
        gattrs: dict[str, str] = {}
        if g.name is not None:
            gattrs["name"] = g.name
        gattrs["type"] = g.type
        gattrs["size"] = _f(g.size)
        if g.fromto is not None:
            gattrs["fromto"] = _f(g.fromto)
        else:
            gattrs["pos"] = _f(g.pos)
        gattrs["rgba"] = _rgba(g.rgba)
        if g.collide:
            gattrs["contype"] = str(ROBOT_CONTYPE)
            gattrs["conaffinity"] = str(ROBOT_CONAFFINITY)
        else:
            gattrs["contype"] = "0"
            gattrs["conaffinity"] = "0"
        gattrs["group"] = "1" if g.collide else "2"
        ET.SubElement(el, "geom", gattrs)
    for s in body.sites:
        ET.SubElement(el, "site", {"name": s.name, "pos": _f(s.pos), "size": _f(s.size), "rgba": _rgba(s.rgba)})
    for c in body.cameras:
        ET.SubElement(el, "camera", {"name": c.name, "pos": _f(c.pos), "xyaxes": _f(c.xyaxes), "fovy": _f(c.fovy)})
    for child in body.children:
        _write_body(el, child)


def model_xml() -> str:
    """The MJCF text of the H1 upper body (what ``models/h1/h1_upper.xml`` must contain).

    Returns:
        The XML document, deterministic (same text on every call).
    """
    root = ET.Element("mujoco", {"model": "h1_upper"})
    root.append(ET.Comment(" Generated by `python -m rhino_bt.robots.h1_model` from Unitree's H1 URDF. "))
    ET.SubElement(root, "compiler", {"angle": "radian", "autolimits": "true"})
    ET.SubElement(root, "option", {"timestep": "0.002", "integrator": "implicitfast"})
    world = ET.SubElement(root, "worldbody")
    _write_body(world, robot_tree())
    eq = ET.SubElement(root, "equality")
    for m in MIMICS:
        ET.SubElement(
            eq,
            "joint",
            {
                "name": f"mimic_{m.joint}",
                "joint1": m.joint,
                "joint2": m.source,
                "polycoef": _f((0.0, m.multiplier, 0.0, 0.0, 0.0)),
                "solref": "0.005 1",
            },
        )
    act = ET.SubElement(root, "actuator")
    for i, name in enumerate(h1.JOINT_NAMES):
        ET.SubElement(
            act,
            "position",
            {
                "name": name,
                "joint": name,
                "kp": _f(h1.KP[i]),
                "kv": _f(h1.KD[i]),
                "ctrlrange": _f((h1.H1.lower[i], h1.H1.upper[i])),
                "forcerange": _f((-h1.EFFORT[i], h1.EFFORT[i])),
            },
        )
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def write_model(path: Path = MODEL_PATH) -> Path:
    """Write the model file.

    Args:
        path: where to write it (default: ``models/h1/h1_upper.xml`` of the repository).

    Returns:
        The path written.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(model_xml(), encoding="utf-8")
    return path


def main() -> None:
    """Regenerate ``models/h1/h1_upper.xml``."""
    print(write_model())


if __name__ == "__main__":
    main()
