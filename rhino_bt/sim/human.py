"""The simulated leader human: people, their body in the MuJoCo world, and the scripted leader.

RHINO's robot follows a human *leader* who shows intentions with gestures (paper §III). In the
simulation the leader is a kinematic upper body across the table from the robot:

- A :class:`Person` is a body size (height scale, shoulder width, arm length) and a gesture
  style (speed, amplitude, timing noise) plus clothing and skin colours. ``Person.sample(seed)``
  gives a seeded person; seeds 0-3 are the hand-made presets :data:`PEOPLE`, which span the
  ranges; any other seed is a held-out person drawn from the same ranges.
- :func:`add_human` adds that body to a world's :class:`mujoco.MjSpec`: torso, head, two arms
  (shoulder 3 DoF, elbow, wrist 3 DoF) and hands with the robot hand's 6 finger joints, all of
  primitive geoms, every body named ``human_*``. Each segment is a *mocap* body: the human is
  moved by writing ``data.mocap_pos`` / ``data.mocap_quat`` from this module's own forward
  kinematics (:func:`rhino_bt.sim.gestures.forward`), so the physics never moves it, it adds no
  degrees of freedom to ``qpos``, and its joints are virtual (the :class:`~gestures.Pose`).
  Its geoms have ``contype = conaffinity = 0``: it collides with nothing, robot included (the
  safety supervisor keeps the robot away; ``collide_hands=True`` lets the hands push objects
  and the robot, as kinematic bodies that nothing pushes back).
- :class:`LeaderHuman` plays a script: ``step(t)`` poses the human at time ``t``: idle
  (breathing, sway), the gesture of each intention event during ``[t, t + hold_s)`` with a
  smooth onset and offset inside that window, a hand reaching to a robot point during
  ``hand_near_s`` events; ``observe()`` returns None during ``perception_lost_s`` events and
  otherwise the :class:`~rhino_bt.signals.HumanObservation` of
  :mod:`rhino_bt.sim.perception`.

Objects the human holds (a stand-in for the person's grip; the robot takes an object from the
hand through the grasp constraint of :mod:`rhino_bt.sim.grasp`):
``attach(name, hand)`` makes an object's free joint follow the hand, resting on the palm, its
thinnest axis along the palm normal; its velocity is zeroed and its gravity compensated while
held, and ``release(name)`` hands it back to the physics. A handing gesture (``handing_plate``,
``handing_cap``, ``handing_file``) attaches its object at the gesture's start when the object
is *with the human*: already held, or within the gesture hand's reach; otherwise the hand is
mimed empty. After such a gesture the human keeps offering the object, arm out, until it is
released (the robot took it) or ``offer_timeout_s`` passed since the gesture's end, or since a
robot palm last came within :data:`OFFER_NOTICE_M` of it (a person does not withdraw a plate
from a hand that is coming for it); meanwhile it is in ``offering``, and only an object in
``offering`` passes to a robot hand that closes on it (:mod:`rhino_bt.sim.grasp`).

Call order in a world's tick: physics first (``mj_step``), then ``human.step(t)``, which writes
the poses and runs ``mj_kinematics`` and ``mj_camlight`` so that ``data`` (sites, boxes, the
camera) is current for ``observe()`` and rendering. Calling it before the physics also works:
mocap bodies keep their pose through ``mj_step``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from rhino_bt.scenario import (
    DisturbEvent,
    HandNearEvent,
    IntentionEvent,
    PerceptionLostEvent,
    Script,
    TakeEvent,
    TimelineEvent,
)
from rhino_bt.signals import HumanObservation
from rhino_bt.sim import gestures as G
from rhino_bt.sim.layout import TABLE_CENTRE, TABLE_HALF, TABLE_TOP, sample_layout
from rhino_bt.sim.perception import DEFAULT_IMAGE_SIZE, SCENARIO_OBJECTS, HumanSensor, body_local_box
from rhino_bt.worlds import DISTURB_OBJECTS

if TYPE_CHECKING:
    from rhino_bt.sim.world import World

HUMAN_HOLDERS: tuple[str, ...] = tuple(f"human_{side}" for side in G.SIDES)
"""The human's hands as holders of an object (``World.held_by`` values)."""

Rgba = tuple[float, float, float, float]

CLOTHING: tuple[Rgba, ...] = (
    (0.20, 0.30, 0.55, 1.0),
    (0.25, 0.45, 0.30, 1.0),
    (0.35, 0.35, 0.38, 1.0),
    (0.15, 0.15, 0.20, 1.0),
    (0.55, 0.50, 0.42, 1.0),
    (0.30, 0.50, 0.60, 1.0),
)
"""In-distribution clothing colours (blues, greens, greys, beige)."""

OOD_CLOTHING: tuple[Rgba, ...] = (
    (0.85, 0.15, 0.10, 1.0),
    (0.95, 0.60, 0.05, 1.0),
    (0.90, 0.85, 0.10, 1.0),
    (0.85, 0.30, 0.60, 1.0),
)
"""Out-of-distribution clothing colours (reds, orange, yellow, pink): never in the training set."""

SKIN: tuple[Rgba, ...] = (
    (0.96, 0.80, 0.69, 1.0),
    (0.87, 0.67, 0.52, 1.0),
    (0.68, 0.48, 0.34, 1.0),
    (0.45, 0.31, 0.22, 1.0),
)
"""Skin tones."""

_TROUSERS: Rgba = (0.12, 0.12, 0.14, 1.0)

HUMAN_ROOT = G.Root(1.25, 0.0, math.pi)
"""Where the human stands by default: across the table at x = 1.25, facing the robot (-x)."""

DEFAULT_BASE_POS = (0.0, 0.0, 1.06)
"""The robot's base (pelvis) world position, for observations in the base frame."""

DEFAULT_ROBOT_POINT = (0.40, -0.25, 1.05)
"""Where a ``hand_near`` reach goes when no ``robot_point_fn`` is given (near the right wrist)."""


@dataclass(frozen=True)
class Person:
    """One simulated person: body size, gesture style and looks.

    Args:
        seed: the person's seed (also seeds their idiosyncrasies and per-event timing noise).
        name: a label.
        height: height scale (1.0 = 1.75 m; hip, spine, head scale with it).
        shoulder_width: distance between the shoulder joints (m).
        arm_length: arm length relative to the height (1.0: upper arm 0.30 m, forearm 0.255 m,
            palm 0.085 m at height 1.0).
        speed: gesture speed factor (onsets and oscillation frequencies scale with it).
        amplitude: gesture amplitude factor (oscillations, reach and lean scale with it).
        timing_noise: the largest random delay of a gesture's onset and advance of its offset (s).
        clothing: shirt colour (RGBA).
        skin: skin colour (RGBA).
    """

    seed: int
    name: str = ""
    height: float = 1.0
    shoulder_width: float = 0.40
    arm_length: float = 1.0
    speed: float = 1.0
    amplitude: float = 1.0
    timing_noise: float = 0.05
    clothing: Rgba = CLOTHING[0]
    skin: Rgba = SKIN[0]

    @classmethod
    def sample(cls, seed: int) -> Person:
        """The person of ``seed``: a preset of :data:`PEOPLE` for seeds 0-3, else a seeded draw.

        Args:
            seed: any integer.

        Returns:
            The person (the same seed always gives the same person).
        """
        for p in PEOPLE:
            if p.seed == seed:
                return p
        rng = np.random.default_rng([seed, 20250])
        height = float(rng.uniform(0.92, 1.08))
        return cls(
            seed=seed,
            name=f"person{seed}",
            height=height,
            shoulder_width=float(0.40 * height * rng.uniform(0.93, 1.07)),
            arm_length=float(rng.uniform(0.95, 1.05)),
            speed=float(rng.uniform(0.8, 1.25)),
            amplitude=float(rng.uniform(0.85, 1.15)),
            timing_noise=float(rng.uniform(0.02, 0.10)),
            clothing=CLOTHING[int(rng.integers(len(CLOTHING)))],
            skin=SKIN[int(rng.integers(len(SKIN)))],
        )

    def dims(self) -> G.BodyDims:
        """The person's segment sizes."""
        h, arm = self.height, self.arm_length * self.height
        return G.BodyDims(
            hip_z=0.93 * h,
            spine=0.50 * h,
            neck=0.03 * h,
            head_r=0.095 * h,
            shoulder_half=0.5 * self.shoulder_width,
            upper=0.30 * arm,
            fore=0.255 * arm,
            palm=0.085 * arm,
            finger_scale=arm,
        )

    def ood_clothing(self) -> Rgba:
        """This person's out-of-distribution clothing colour."""
        return OOD_CLOTHING[self.seed % len(OOD_CLOTHING)]


PEOPLE: tuple[Person, ...] = (
    Person(0, "ana", 0.93, 0.37, 0.97, 1.20, 1.10, 0.04, CLOTHING[0], SKIN[1]),
    Person(1, "ben", 1.08, 0.44, 1.03, 0.85, 0.90, 0.08, CLOTHING[1], SKIN[2]),
    Person(2, "chen", 1.00, 0.40, 1.00, 1.00, 1.00, 0.05, CLOTHING[2], SKIN[0]),
    Person(3, "dana", 0.97, 0.39, 1.05, 1.10, 1.15, 0.10, CLOTHING[4], SKIN[3]),
)
"""The preset people (seeds 0-3): small and quick, tall and slow, average, long-armed and lively."""


# --------------------------------------------------------------------------- the model


def _rest_arms(person: Person) -> tuple[G.ArmPose, G.ArmPose, G.ArmPose]:
    """The person's resting arm (left, right) and the arm that carries an object on its palm."""
    rng = np.random.default_rng([person.seed, 1])
    arms = []
    for _ in G.SIDES:
        elbow = float(rng.uniform(0.2, 0.3))
        abd = float(rng.uniform(0.06, 0.1))
        du = G.unit((0.04, math.sin(abd), -1.0))
        df = G.unit((math.sin(elbow + 0.04), 0.5 * math.sin(abd), -math.cos(elbow)))
        arms.append(G.arm_from_dirs(du, df, G.RELAXED, palm=np.array([-0.2, -1.0, 0.0])))
    carry = G.arm_from_dirs(
        G.unit((0.2, 0.12, -1.0)), G.unit((1.0, -0.05, 0.12)), G.HOLD, palm=np.array([0.0, 0.1, 1.0])
    )
    return arms[0], arms[1], carry


def _rest_pose(person: Person) -> G.Pose:
    left, right, _ = _rest_arms(person)
    return G.Pose(0.0, 0.02, 0.0, 0.0, 0.12, 0.0, left, right)


def _mirror(v: Sequence[float], side: str) -> list[float]:
    return [float(v[0]), float(v[1]) * G.SIGN[side], float(v[2])]


def add_human(
    spec: mujoco.MjSpec,
    person: Person,
    *,
    ood: bool = False,
    root: G.Root = HUMAN_ROOT,
    collide_hands: bool = False,
) -> None:
    """Add the kinematic human of ``person`` to a world, standing at ``root`` in its rest pose.

    Bodies (all mocap, children of the world): ``human_pelvis`` (with the legs), ``human_torso``,
    ``human_head``, per side ``human_{side}_upper_arm``, ``_forearm``, ``_hand`` and the finger
    segments ``human_{side}_{thumb,index,middle,ring,pinky}_{1,2}``. Sites: ``human_head`` (the
    head's centre) and per side ``human_{side}_wrist``, ``_thumb_tip``, ``_index_tip``,
    ``_middle_tip``, ``_pinky_tip``. Props (hidden until a gesture shows them): geoms
    ``human_bottle`` and ``human_phone`` on the right hand. Numerics ``human_person`` (seed,
    height, shoulder width, arm length) and ``human_root`` (x, y, yaw) let :class:`LeaderHuman`
    check and find it.

    Args:
        spec: the world being built.
        person: who stands there.
        ood: dress the person in an out-of-distribution clothing colour.
        root: where the human stands and faces.
        collide_hands: let the hands and forearms collide (as kinematic bodies); default off.

    Raises:
        ValueError: when the spec already has a human.
    """
    if any(b.name == "human_pelvis" for b in spec.bodies):
        raise ValueError("this spec already has a human (a body named 'human_pelvis')")
    dims = person.dims()
    cloth = person.ood_clothing() if ood else person.clothing
    skin = person.skin
    h = person.height
    arm_scale = dims.finger_scale
    pos, rot, _ = G.forward(dims, root, _rest_pose(person))
    quats = G.quat_from_mat(rot)
    names = G.body_names()
    bodies = {}
    for i, name in enumerate(names):
        bodies[name] = spec.worldbody.add_body(name=name, mocap=True, pos=pos[i].tolist(), quat=quats[i].tolist())

    def geom(body: str, kind: mujoco.mjtGeom, rgba: Rgba, *, hands: bool = False, **kw: object) -> mujoco.MjsGeom:
        c = 1 if (collide_hands and hands) else 0
        g: mujoco.MjsGeom = bodies[body].add_geom(type=kind, rgba=list(rgba), contype=c, conaffinity=c, group=1, **kw)
        return g

    cap, box, sph, cyl = (
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        mujoco.mjtGeom.mjGEOM_BOX,
        mujoco.mjtGeom.mjGEOM_SPHERE,
        mujoco.mjtGeom.mjGEOM_CYLINDER,
    )
    # pelvis and legs (they never move relative to the pelvis)
    geom("human_pelvis", box, _TROUSERS, size=[0.10 * h, dims.shoulder_half - 0.03, 0.07 * h])
    for y in (-0.09 * h, 0.09 * h):
        geom("human_pelvis", cap, _TROUSERS, fromto=[0, y, -0.06 * h, 0, y, -dims.hip_z + 0.08], size=[0.065 * h, 0, 0])
        geom("human_pelvis", box, (0.1, 0.08, 0.06, 1.0), pos=[0.06, y, -dims.hip_z + 0.035], size=[0.12, 0.05, 0.035])
    # torso: chest box and shoulder bar
    geom(
        "human_torso",
        box,
        cloth,
        pos=[0, 0, 0.5 * dims.spine],
        size=[0.11 * h, dims.shoulder_half - 0.035, 0.5 * dims.spine - 0.02],
    )
    half = dims.shoulder_half
    geom(
        "human_torso",
        cap,
        cloth,
        fromto=[0, -half + 0.03, dims.spine - 0.02, 0, half - 0.03, dims.spine - 0.02],
        size=[0.055 * h, 0, 0],
    )
    # head
    r = dims.head_r
    geom("human_head", cap, skin, fromto=[0, 0, -0.03, 0, 0, 0.8 * r], size=[0.045 * h, 0, 0])
    geom("human_head", sph, skin, pos=[0, 0, 1.5 * r], size=[r, 0, 0])
    geom("human_head", sph, skin, pos=[0.92 * r, 0, 1.4 * r], size=[0.018 * h, 0, 0])
    geom("human_head", sph, (0.15, 0.1, 0.08, 1.0), pos=[-0.15 * r, 0, 1.75 * r], size=[0.95 * r, 0, 0])
    bodies["human_head"].add_site(name="human_head", pos=[0, 0, 1.5 * r], size=[0.01, 0, 0])
    for side in G.SIDES:
        pre = f"human_{side}"
        geom(f"{pre}_upper_arm", cap, cloth, fromto=[0, 0, 0, 0, 0, -dims.upper], size=[0.045 * arm_scale, 0, 0])
        geom(
            f"{pre}_forearm", cap, skin, hands=True, fromto=[0, 0, 0, 0, 0, -dims.fore], size=[0.036 * arm_scale, 0, 0]
        )
        geom(
            f"{pre}_hand",
            box,
            skin,
            hands=True,
            pos=[0, 0, -0.5 * dims.palm],
            size=[0.038 * arm_scale, 0.013 * arm_scale, 0.5 * dims.palm],
        )
        bodies[f"{pre}_hand"].add_site(name=f"{pre}_wrist", size=[0.008, 0, 0])
        for i, finger in enumerate(G.FINGERS):
            l1, l2 = G.FINGER_LENGTHS[i] * arm_scale
            rad = (0.010 if finger == "thumb" else 0.0085) * arm_scale
            geom(f"{pre}_{finger}_1", cap, skin, hands=True, fromto=[0, 0, 0, 0, 0, -l1], size=[rad, 0, 0])
            geom(f"{pre}_{finger}_2", cap, skin, hands=True, fromto=[0, 0, 0, 0, 0, -l2], size=[rad * 0.9, 0, 0])
            if finger != "ring":
                bodies[f"{pre}_{finger}_2"].add_site(name=f"{pre}_{finger}_tip", pos=[0, 0, -l2], size=[0.006, 0, 0])

    def prop(
        gesture: str, kind: mujoco.mjtGeom, rgb: tuple[float, float, float], size: list[float], at: Sequence[float],
        **kw: object,
    ) -> None:
        """The prop of ``gesture`` in the right hand, at ``at`` mirrored to that side (:func:`_mirror`):
        transparent until the gesture shows it."""
        g = geom("human_right_hand", kind, (*rgb, 0.0), hands=False, size=size, pos=_mirror(at, "right"), **kw)
        g.name = G.PROPS[gesture]

    prop("cheers", cyl, (0.2, 0.5, 0.25), [0.032, 0.11, 0], (0.02, -0.035, -0.055), quat=[0.7071068, 0, 0.7071068, 0])
    prop("taking_photo", box, (0.05, 0.05, 0.06), [0.075, 0.005, 0.037], (0.075, -0.025, -0.055))
    spec.add_numeric(
        name="human_person", data=[float(person.seed), person.height, person.shoulder_width, person.arm_length]
    )
    spec.add_numeric(name="human_root", data=[root.x, root.y, root.yaw])


# --------------------------------------------------------------------------- the leader


def _smooth(x: float) -> float:
    x = min(1.0, max(0.0, x))
    return x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True)
class _Span:
    """One timeline event as the human performs it."""

    kind: str
    label: str
    start: float
    end: float
    on_s: float
    delay: float
    early: float
    phase: float
    jitter: np.ndarray


@dataclass
class _Held:
    """An object following a hand (the stand-in for a grasp)."""

    name: str
    hand: str
    body: int
    qadr: int
    dadr: int
    centre: np.ndarray
    r_off: np.ndarray
    lift: float
    t0: float
    blend_s: float
    pos0: np.ndarray
    quat0: np.ndarray
    gravcomp: float
    reach_out: float = 0.0
    """How far the object's centre sits beyond the palm centre, along the fingers (m): a wide
    object is held by its edge (:data:`WIDE_M`, :data:`EDGE_GRIP_M`)."""


@dataclass
class _Placing:
    """A held object gliding from the palm down to where it goes (then released)."""

    name: str
    t0: float
    blend_s: float
    pos: np.ndarray
    quat: np.ndarray


WIDE_M = 0.08
"""A flat object (:data:`FLAT_M`) whose longest half-extent passes this (m) is wider than a hand:
the human holds it by its edge, not on the palm (a plate, a sheet of paper)."""

FLAT_M = 0.02
"""An object whose thinnest half-extent is at most this (m) is flat."""

EDGE_GRIP_M = 0.04
"""How far in from its edge the fingers hold a wide object (m): the rest of it is held out
beyond the fingertips, as people hold a plate they hand over."""

HELD_BY_EDGE: frozenset[str] = frozenset({"cap"})
"""Objects people hold by an edge whatever their shape: the cap by its brim (the brim is its
wrist-side end), the crown held out beyond the fingertips, as one hands a cap over. Held on the
palm, the hand was under the crown, within 0.11 m of the robot's wrist as it grasped the crown:
inside the safety distance once the tracker's error was added."""

OFFER_NOTICE_M = 0.35
"""A robot palm this close to what the human holds out (m) is coming for it: the offer's timeout
(``offer_timeout_s``) counts from the last moment one was."""
TAKING_ACTS = ("take_can", "snatch_sponge")
"""Disturbances in which the human takes the object away (and puts it back)."""

ACT_GRASP_S = 0.3
"""How long a disturbing hand rests on its object: the attach glide, the put-down glide."""

ACT_REACH_S = 0.9
"""The reach of a disturbance to its object (and back), at speed 1 (s)."""

ACT_TOUCH_M = 0.05
"""A taking hand must have its index fingertip this close to the object's box to take it."""


@dataclass
class _Act:
    """One ``disturb`` event as the human performs it: reach, act, hold, (put back), retract.

    Times: the reach rises over ``[start, start + reach_s)``; taking acts attach on arrival,
    rest ``grasp_s``, carry until ``back``, reach back over ``[back, back + reach_s)``, glide
    the object down over ``grasp_s`` and retract; the other acts keep the hand on the object
    until ``back`` and retract. ``end`` is when the hand is at rest again.
    """

    kind: str
    obj: str
    start: float
    hold_s: float
    reach_s: float
    hand: str | None = None
    target: np.ndarray | None = None
    home_pos: np.ndarray | None = None
    home_quat: np.ndarray | None = None
    taken: bool = False
    missed: bool = False
    placed: bool = False

    @property
    def taking(self) -> bool:
        return self.kind in TAKING_ACTS

    @property
    def back(self) -> float:
        """When the hand leaves the object (touching acts) or starts the way back (taking acts)."""
        arrive = self.start + self.reach_s
        if self.taking:
            return arrive + max(self.hold_s, ACT_GRASP_S + self.reach_s)
        return arrive + self.hold_s

    @property
    def end(self) -> float:
        """When the act is over (the hand at rest)."""
        if self.taking:
            return self.back + 2 * self.reach_s + ACT_GRASP_S
        return self.back + self.reach_s


TAKE_LEAD_M = 0.04
"""A taking hand's fingertip goes this far past the object's origin, toward the robot, so that
the palm comes over the object (the grasp rules take it within ``HUMAN_TAKE_M`` of the palm)."""


@dataclass
class _Take:
    """One ``take`` event as the human performs it: wait for the offer, reach, take, carry.

    ``level`` rises from 0 to 1 over ``reach_s`` while the robot offers the object and the
    human has not got it yet, and falls back to 0 otherwise (the object taken, or the offer
    withdrawn); the reach's weight is ``_smooth(level)``.
    """

    obj: str
    start: float
    end: float
    reach_s: float
    hand: str | None = None
    level: float = 0.0
    taken: bool = False
    target: np.ndarray | None = None
    """Where the fingertip goes: it follows the offered object, frozen once taken (the hand
    that carries it away must not chase it)."""

    def over(self, t: float) -> bool:
        """Whether the act is done: taken or too late, and the hand back."""
        return (self.taken or t >= self.end) and self.level <= 0.0


class LeaderHuman:
    """The scripted leader human of one world (see the module docstring).

    Args:
        model: the compiled world, with a human from :func:`add_human`.
        data: its data.
        person: the person :func:`add_human` was given.
        script: a script, or just its timeline (events in any order).
        scenario_id: the scenario (for the default object list); default: the script's.
        robot_point_fn: returns the world point a ``hand_near`` reach goes to (e.g. the
            robot's right wrist); default: :data:`DEFAULT_ROBOT_POINT`.
        near_hand: the hand that reaches during ``hand_near`` events (the human's left faces
            the robot's right arm).
        holding: objects the human holds from the start, object -> hand.
        base_pos: the robot base's world position (observations are in its frame).
        base_rot: the robot base's world rotation; None = aligned with the world.
        offer_timeout_s: how long the human keeps offering a handed object that nobody takes.
        image_size: the head camera's image size for the IoU features.
        update: run ``mj_kinematics`` and ``mj_camlight`` at the end of ``step``.
        on_hold: called ``(object, holder)`` when the human takes an object (holder
            ``human_left`` / ``human_right``) or lets it go (None): e.g. ``world.hold``, so that
            ``world.held_by`` knows.
        offered: ``offered(object)``: whether the robot holds it out to the human now
            (``world.offering``); ``take`` events wait for it. None: nothing is ever offered.
        holder_of: ``holder_of(object)``: who holds it (``world.holder_of``); a ``take`` ends
            when the grasp rules hand the object to a human hand.

    Raises:
        ValueError: when the model's human is another person, or the timeline names an
            intention that has no gesture.
        KeyError: when the model has no human.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        person: Person,
        script: Script | Iterable[TimelineEvent],
        scenario_id: str | None = None,
        *,
        robot_point_fn: Callable[[], np.ndarray] | None = None,
        near_hand: str = "left",
        holding: Mapping[str, str] | None = None,
        base_pos: Sequence[float] = DEFAULT_BASE_POS,
        base_rot: np.ndarray | None = None,
        offer_timeout_s: float = 10.0,
        image_size: tuple[int, int] = DEFAULT_IMAGE_SIZE,
        update: bool = True,
        on_hold: Callable[[str, str | None], None] | None = None,
        offered: Callable[[str], bool] | None = None,
        holder_of: Callable[[str], str | None] | None = None,
    ) -> None:
        self.model = model
        self.on_hold = on_hold
        self.offered = offered
        self.holder_of = holder_of
        self.data = data
        self.person = person
        self.dims = person.dims()
        if isinstance(script, Script):
            events: Sequence[TimelineEvent] = script.timeline
            scenario_id = scenario_id or script.scenario.id
        else:
            events = sorted(script, key=lambda e: e.t)
        self.scenario_id = scenario_id or ""
        try:
            saved = model.numeric("human_person").data
            rd = model.numeric("human_root").data
        except KeyError as exc:
            raise KeyError("the model has no human: build it with rhino_bt.sim.human.add_human") from exc
        mine = [float(person.seed), person.height, person.shoulder_width, person.arm_length]
        if not np.allclose(saved, mine):
            raise ValueError(f"the model's human is person {saved.tolist()}, not {mine}")
        self.root = G.Root(float(rd[0]), float(rd[1]), float(rd[2]))
        self.robot_point_fn = robot_point_fn
        if near_hand not in G.SIDES:
            raise ValueError(f"near_hand must be 'left' or 'right', not {near_hand!r}")
        self.near_hand = near_hand
        self.base_pos = np.asarray(base_pos, dtype=float)
        self.base_rot = base_rot
        self.offer_timeout_s = offer_timeout_s
        self.image_size = image_size
        self.update = update
        body = mujoco.mjtObj.mjOBJ_BODY
        ids = [mujoco.mj_name2id(model, body, n) for n in G.body_names()]
        self._mocap = np.array([model.body_mocapid[i] for i in ids])
        self._hand_index = {s: G.arm_base(s) + 2 for s in G.SIDES}
        self._props = {k: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, v) for k, v in G.PROPS.items()}
        self._rest_left, self._rest_right, self._carry = _rest_arms(person)
        rng = np.random.default_rng([person.seed, 2])
        self._head_pitch = float(rng.uniform(0.05, 0.2))
        self._breath_phase, self._sway_phase = (float(x) for x in rng.uniform(0, 2 * math.pi, 2))
        self._spans = self._make_spans(events)
        self._acts = [
            _Act(e.kind, DISTURB_OBJECTS[e.kind][0], e.t, e.hold_s, ACT_REACH_S / person.speed)
            for e in events
            if isinstance(e, DisturbEvent)
        ]
        self._takes = [
            _Take(e.obj, e.t, e.t + e.within_s, ACT_REACH_S / person.speed) for e in events if isinstance(e, TakeEvent)
        ]
        self._placing: dict[str, _Placing] = {}
        self._begun: set[int] = set()
        self._offered: dict[int, str] = {}
        self._released_at: dict[str, float] = {}
        self._reached_for: dict[str, float] = {}
        self._bodies: dict[str, int | None] = {}
        palms = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{s}_palm") for s in G.SIDES]
        self._robot_palms = [i for i in palms if i >= 0]
        self._held: dict[str, _Held] = {}
        self._sensors: dict[tuple[int, tuple[str, ...], str], HumanSensor] = {}
        self._boxes: dict[str, tuple[int, np.ndarray, np.ndarray] | None] = {}
        self._t = 0.0
        self._shown = "idle"
        self._props_shown: set[str] = set()
        self._reaching_in = False
        self._offering: set[str] = set()
        self._pose = self._rest(0.0)
        for name, hand in (holding or {}).items():
            self.attach(name, hand)

    # ---------------------------------------------------------------- timeline


    @classmethod
    def in_world(
        cls,
        world: World,
        scenario_id: str,
        timeline: Iterable[TimelineEvent] = (),
        *,
        now: float = 0.0,
        holding: Mapping[str, str] | None = None,
        robot_point_fn: Callable[[], np.ndarray] | None = None,
    ) -> LeaderHuman:
        """The world's person, playing ``timeline`` from ``now`` on: the one way a run gets its human.

        - Times are the run's clock (the backend's tick time, 0 when the run started); the
          events' times count from ``now`` (a run's start, or a skill's after its
          prerequisites), and the world's perturbation shifts them as this performance plays
          them. Pose the human with ``step`` at the run's clock.
        - Observations are in the frame of the robot's pelvis.
        - ``hand_near`` reaches go to the robot's right wrist unless ``robot_point_fn`` says
          otherwise.
        - Wired to the world: what the human takes or lets go is the world's ``held_by``; ``take``
          events wait for the robot's offer; the grasp rules know this human from now on.
        - Posed for ``now``.

        Args:
            world: a world built with a person.
            scenario_id: the scenario (the objects the human looks at).
            timeline: the events the human plays, in seconds from ``now``.
            now: the run's clock now.
            holding: what the human holds from the start, object -> hand.
            robot_point_fn: where a ``hand_near`` reach goes (a world point), or None.

        Returns:
            The human.

        Raises:
            ValueError: when the world was built without a person.
        """
        if world.person is None:
            raise ValueError(f"the {world.name} world was built without a person: build_world(..., person=...)")
        person = world.person
        events = world.perturbation.timeline((replace(e, t=e.t + now) for e in timeline), person.seed)
        wrist = world.model.site("right_kp_wrist").id
        pelvis = world.data.xpos[world.model.body("pelvis").id].copy()
        human = cls(
            world.model,
            world.data,
            person,
            events,
            scenario_id,
            robot_point_fn=robot_point_fn or (lambda: world.data.site_xpos[wrist].copy()),
            base_pos=tuple(pelvis),
            holding=dict(holding or {}),
            on_hold=world.hold,
            offered=world.offering,
            holder_of=world.holder_of,
        )
        human.step(now)
        if world.grasp is not None:
            world.grasp.human = human
        return human
    def _make_spans(self, events: Sequence[TimelineEvent]) -> list[_Span]:
        p = self.person
        rng = np.random.default_rng([p.seed, 7919])
        spans = []
        for e in events:
            if isinstance(e, IntentionEvent):
                if e.intention not in G.GESTURES:
                    raise ValueError(
                        f"no gesture for intention {e.intention!r} (known: {', '.join(sorted(G.GESTURES))})"
                    )
                hold = max(e.hold_s, 1e-3)
                on = min(0.35 / p.speed, 0.3 * hold)
                cap = min(p.timing_noise, 0.1 * hold)
                delay, early = (float(x) for x in rng.uniform(0.0, cap, 2))
                phase = float(rng.uniform(0, 2 * math.pi))
                jitter = rng.uniform(-1.0, 1.0, 8)
                spans.append(_Span("intention", e.intention, e.t, e.t + hold, on, delay, early, phase, jitter))
            elif isinstance(e, HandNearEvent):
                on = min(0.3, 0.25 * e.duration_s)
                spans.append(_Span("near", "hand_near", e.t, e.t + e.duration_s, on, 0.0, 0.0, 0.0, np.zeros(8)))
            elif isinstance(e, PerceptionLostEvent):
                spans.append(_Span("lost", "perception_lost", e.t, e.t + e.duration_s, 0.0, 0.0, 0.0, 0.0, np.zeros(8)))
        return spans

    def _weight(self, i: int, span: _Span, t: float) -> float:
        a = span.start + span.delay
        if t < a:
            return 0.0
        rise = _smooth((t - a) / span.on_s) if span.on_s > 0 else 1.0
        b = span.end - span.early
        obj = self._offered.get(i)
        if obj is not None:
            waited = max(span.end, self._reached_for.get(obj, -math.inf))
            until = min(self._released_at.get(obj, math.inf), waited + self.offer_timeout_s)
            if until > b:
                return rise * _smooth((until + span.on_s - t) / span.on_s)
        return rise * _smooth((b - t) / span.on_s)

    def _rest(self, t: float) -> G.Pose:
        sp = self.person.speed
        breath = math.sin(2 * math.pi * 0.25 * sp * t + self._breath_phase)
        sway = math.sin(2 * math.pi * 0.11 * t + self._sway_phase)
        held = {h.hand for h in self._held.values()}
        left = self._carry if "left" in held else self._rest_left
        right = self._carry if "right" in held else self._rest_right
        return G.Pose(
            0.0,
            0.02 + 0.012 * self.person.amplitude * breath,
            0.01 * sway,
            0.025 * sway,
            self._head_pitch + 0.02 * math.sin(2 * math.pi * 0.07 * t + self._sway_phase),
            0.03 * sway,
            left,
            right,
        )

    def _box(self, name: str) -> G.Box | None:
        if name not in self._boxes:
            b = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
            if b < 0:
                self._boxes[name] = None
            else:
                centre, half = body_local_box(self.model, b)
                self._boxes[name] = (b, centre, half)
        entry = self._boxes[name]
        if entry is None:
            return None
        b, centre, half = entry
        r = self.data.xmat[b].reshape(3, 3)
        c = self.data.xpos[b] + r @ centre
        ext = np.abs(r) @ half
        return c - ext, c + ext

    def _context(self, span: _Span, rest: G.Pose) -> G.GestureContext:
        return G.GestureContext(
            dims=self.dims,
            root=self.root,
            speed=self.person.speed,
            amplitude=self.person.amplitude,
            phase=span.phase,
            jitter=span.jitter,
            hold_s=span.end - span.start,
            rest=rest,
            box=self._box,
            holding={n: h.hand for n, h in self._held.items()},
            robot_base=(float(self.base_pos[0]), float(self.base_pos[1]), float(self.base_pos[2])),
        )

    def _begin(self, i: int, span: _Span) -> None:
        """A gesture starts: a handing gesture takes its object when it is with the human."""
        self._begun.add(i)
        if span.label not in G.HANDED_OBJECTS:
            return
        name, hand = G.HANDED_OBJECTS[span.label]
        if name in self._held:
            self.attach(name, hand, blend_s=span.on_s)
            self._offered[i] = name
            return
        box = self._box(name)
        if box is None:
            return
        pos, _, _ = G.forward(self.dims, self.root, self._pose)
        shoulder = pos[G.arm_base(hand)]
        reach = self.dims.upper + self.dims.fore + self.dims.palm + 0.05
        if float(np.linalg.norm(0.5 * (box[0] + box[1]) - shoulder)) <= reach:
            self.attach(name, hand, blend_s=span.on_s)
            self._offered[i] = name

    # ---------------------------------------------------------------- stepping

    @property
    def pose(self) -> G.Pose:
        """The pose of the last ``step``."""
        return self._pose

    @property
    def shown_intention(self) -> str:
        """The intention the human shows at the last ``step`` (weight >= 0.5), else ``idle``.

        It counts the offering after a handing gesture as that gesture: a clean label for
        learning, where the script's own labels say ``idle`` after ``hold_s``.
        """
        return self._shown

    @property
    def now(self) -> float:
        """The time the human was last posed for (the run's clock)."""
        return self._t

    @property
    def holding(self) -> dict[str, str]:
        """What the human holds: object -> hand."""
        return {n: h.hand for n, h in self._held.items()}

    @property
    def busy_hands(self) -> set[str]:
        """The hands that hold something at the last ``step``: a carried object or a shown prop
        (the bottle or the phone, in the right hand), and the hand that reaches in during a
        ``hand_near`` event (an intrusion, not a hand-over). A busy hand takes nothing from the
        robot."""
        busy = {h.hand for h in self._held.values()}
        if self._props_shown:
            busy.add("right")
        if self._reaching_in:
            busy.add(self.near_hand)
        return busy

    @property
    def offering(self) -> set[str]:
        """The objects the human holds out to the robot at the last ``step``: a handing
        gesture's object from the gesture's start until the robot took it or the offer timed
        out. Only these may pass from the human's hand to a robot hand that closes on them; a
        robot hand closing on anything else the human holds (the book in the hand held out for
        a handshake) takes nothing: the human does not let go of what it does not give."""
        return self._offering

    def step(self, t: float) -> None:
        """Pose the human at time ``t`` (s) and update the held objects.

        Args:
            t: the simulation time.
        """
        dt = max(0.0, t - self._t)
        self._t = t
        rest = self._rest(t)
        pose = rest
        shown, best = "idle", 0.5
        props = dict.fromkeys(self._props, 0.0)
        offering: set[str] = set()
        self._note_reaching()
        for i, span in enumerate(self._spans):
            if span.kind != "intention" or t < span.start:
                continue
            if i not in self._begun:
                self._begin(i, span)
            w = self._weight(i, span, t)
            if w <= 0.0:
                continue
            if i in self._offered:
                offering.add(self._offered[i])
            target = G.GESTURES[span.label](self._context(span, rest), t - span.start)
            pose = G.blend(pose, target, w)
            if w >= best:
                shown, best = span.label, w
            if span.label in props:
                props[span.label] = max(props[span.label], w)
        self._reaching_in = False
        for i, span in enumerate(self._spans):
            if span.kind == "near" and span.start <= t < span.end:
                self._reaching_in = True
                w = self._weight(i, span, t)
                if w > 0.0:
                    point = DEFAULT_ROBOT_POINT if self.robot_point_fn is None else self.robot_point_fn()
                    ctx = self._context(span, rest)
                    pose = G.blend(pose, G.reach_tip(ctx, pose, self.near_hand, np.asarray(point, dtype=float)), w)
        for act in self._acts:
            pose = self._act(act, t, pose, rest)
        for take in self._takes:
            pose = self._take(take, t, dt, pose, rest)
        self._pose, self._shown, self._offering = pose, shown, offering
        pos, rot, _ = G.forward(self.dims, self.root, pose)
        self.data.mocap_pos[self._mocap] = pos
        self.data.mocap_quat[self._mocap] = G.quat_from_mat(rot)
        for held in self._held.values():
            self._follow(held, pos, rot, t)
        for name in list(self._placing):
            self._place(self._placing[name], t)
        self._props_shown = {label for label, w in props.items() if w >= 0.5}
        for label, geom in self._props.items():
            if geom >= 0:
                self.model.geom_rgba[geom][3] = 1.0 if label in self._props_shown else 0.0
        if self.update:
            mujoco.mj_kinematics(self.model, self.data)
            mujoco.mj_camlight(self.model, self.data)

    def _note_reaching(self) -> None:
        # a person holding a plate out keeps holding it while the robot's hand comes for it: the
        # offer's timeout counts from the last moment a robot palm was near what is offered
        for name in self._offering:
            body = self._object_body(name)
            if body is None:
                continue
            where = self.data.xpos[body]
            if any(float(np.linalg.norm(self.data.site_xpos[s] - where)) <= OFFER_NOTICE_M for s in self._robot_palms):
                self._reached_for[name] = self._t

    def _object_body(self, name: str) -> int | None:
        if name not in self._bodies:  # looked up once: this runs every tick of an offer
            i = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
            self._bodies[name] = i if i >= 0 else None
        return self._bodies[name]

    # ---------------------------------------------------------------- disturbances

    @property
    def disturbing(self) -> str | None:
        """The disturbance under way at the last ``step`` (its kind), or None."""
        for act in self._acts:
            if act.start <= self._t < act.end and not act.missed:
                return act.kind
        return None

    def _act_target(self, act: _Act) -> np.ndarray | None:
        """Where the act's index fingertip goes: on top of the object (its home when putting back)."""
        box = self._box(act.obj)
        if box is None:
            return None
        top = 0.5 * (box[0] + box[1])
        top[2] = box[1][2] + (0.004 if act.kind == "cover_paper" else 0.008)
        return top

    def _act(self, act: _Act, t: float, pose: G.Pose, rest: G.Pose) -> G.Pose:
        """``pose`` with ``act``'s hand where the act has it at ``t``; takes and puts back objects."""
        if t < act.start or t >= act.end or act.missed:
            return pose
        arrive = act.start + act.reach_s
        if act.hand is None:
            target = self._act_target(act)
            if target is None:
                act.missed = True
                return pose
            act.target = target
            act.hand = self._hand_toward(target)
            b = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, act.obj)
            act.home_pos = self.data.xpos[b].copy()
            act.home_quat = self.data.xquat[b].copy()
        elif not act.taking:
            # a touching hand follows what it touches (the plate moves on until the robot stops)
            moved = self._act_target(act)
            act.target = moved if moved is not None else act.target
        assert act.target is not None and act.hand is not None
        if act.taking and not act.taken and t >= arrive:
            if self._touching(act):
                act.taken = True
                self.attach(act.obj, act.hand, blend_s=ACT_GRASP_S)
            else:
                act.missed = True
                return pose
        r = act.reach_s
        if act.taking:
            put = act.back + r
            if t < arrive + ACT_GRASP_S:
                w = _smooth((t - act.start) / r)
            elif t < act.back:
                w = _smooth((arrive + ACT_GRASP_S + r - t) / r)
            elif t < put + ACT_GRASP_S:
                w = _smooth((t - act.back) / r)
                if t >= put and not act.placed and act.obj in self._held:
                    act.placed = True
                    assert act.home_pos is not None and act.home_quat is not None
                    self._placing[act.obj] = _Placing(act.obj, t, ACT_GRASP_S, act.home_pos, act.home_quat)
            else:
                w = _smooth((act.end - t) / r)
        else:
            w = _smooth((t - act.start) / r) if t < act.back else _smooth((act.end - t) / r)
        if w <= 0.0:
            return pose
        span = _Span("disturb", act.kind, act.start, act.end, r, 0.0, 0.0, 0.0, np.zeros(8))
        ctx = self._context(span, rest)
        return G.blend(pose, G.reach_tip(ctx, pose, act.hand, act.target, max_step=0.3), w)

    def _take(self, take: _Take, t: float, dt: float, pose: G.Pose, rest: G.Pose) -> G.Pose:
        """``pose`` with the taking hand reaching for the offered object (:class:`_Take`)."""
        if t < take.start or take.over(t):
            return pose
        holder = self.holder_of(take.obj) if self.holder_of is not None else None
        if not take.taken and holder in HUMAN_HOLDERS:
            take.taken = True
            if take.obj not in self._held:  # the grasp rules' weld hands it to the carry
                self.attach(take.obj, holder.removeprefix("human_"), blend_s=ACT_GRASP_S)
        offered = not take.taken and t < take.end and self.offered is not None and self.offered(take.obj)
        step = dt / take.reach_s if take.reach_s > 0 else 1.0
        take.level = min(1.0, take.level + step) if offered else max(0.0, take.level - step)
        body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, take.obj)
        if body >= 0 and not take.taken:
            target = self.data.xpos[body].copy()  # the grasp rules measure the take from here
            toward = self.base_pos[:2] - np.array([self.root.x, self.root.y])
            target[:2] += TAKE_LEAD_M * toward / max(float(np.linalg.norm(toward)), 1e-9)
            take.target = target
        target = take.target
        if take.level <= 0.0 or target is None:
            return pose
        if take.hand is None:
            take.hand = self._hand_toward(target)
            if take.hand in self.busy_hands:
                take.hand = "left" if take.hand == "right" else "right"
        span = _Span("take", take.obj, take.start, take.end, take.reach_s, 0.0, 0.0, 0.0, np.zeros(8))
        reach = G.reach_tip(self._context(span, rest), pose, take.hand, target, max_step=0.3)
        return G.blend(pose, reach, _smooth(take.level))

    def _hand_toward(self, target: np.ndarray) -> str:
        """The hand on the target's side of the human (the human's left is the world's -y here)."""
        local = G.rot_z(self.root.yaw).T @ (np.asarray(target, dtype=float) - np.array([self.root.x, self.root.y, 0.0]))
        return "left" if float(local[1]) > 0.0 else "right"

    def _touching(self, act: _Act) -> bool:
        """Whether the act's index fingertip is within :data:`ACT_TOUCH_M` of its object's box."""
        box = self._box(act.obj)
        if box is None or act.hand is None:
            return False
        _, _, points = G.forward(self.dims, self.root, self._pose)
        tip = points[5 * G.SIDES.index(act.hand) + 2]
        gap = np.maximum(np.maximum(box[0] - tip, tip - box[1]), 0.0)
        return float(np.linalg.norm(gap)) <= ACT_TOUCH_M

    def _place(self, placing: _Placing, t: float) -> None:
        """Glide a held object from the palm to its spot; release it there at the end."""
        held = self._held.get(placing.name)
        if held is None:
            del self._placing[placing.name]
            return
        w = _smooth((t - placing.t0) / placing.blend_s) if placing.blend_s > 0 else 1.0
        q = self.data.qpos[held.qadr : held.qadr + 7]
        p = q[:3] + w * (placing.pos - q[:3])
        quat = G.slerp(q[3:7].copy(), placing.quat, w)
        self.data.qpos[held.qadr : held.qadr + 3] = p
        self.data.qpos[held.qadr + 3 : held.qadr + 7] = quat
        if w >= 1.0:
            del self._placing[placing.name]
            self.release(placing.name, pos=placing.pos.tolist(), quat=placing.quat.tolist())

    # ---------------------------------------------------------------- objects

    def attach(self, name: str, hand: str, *, blend_s: float = 0.0) -> None:
        """Make an object follow a hand, resting on its palm (stand-in for a grasp).

        Args:
            name: the object's body (it must have a free joint).
            hand: ``left`` or ``right``.
            blend_s: glide from where the object is to the palm over this long (0: at once).

        Raises:
            KeyError: when the model has no such body.
            ValueError: for an unknown hand or a body without a free joint.
        """
        if hand not in G.SIDES:
            raise ValueError(f"hand must be 'left' or 'right', not {hand!r}")
        m = self.model
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        if b < 0:
            raise KeyError(f"the model has no body named {name!r}")
        j = int(m.body_jntadr[b])
        if m.body_jntnum[b] < 1 or m.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError(f"body {name!r} has no free joint: the human cannot carry it")
        centre, half = body_local_box(m, b)
        order = np.argsort(half)
        thin, long_ = int(order[0]), int(order[2])
        normal = np.array([0.0, -G.SIGN[hand], 0.0])
        r_off = np.zeros((3, 3))
        r_off[:, thin] = normal
        r_off[:, long_] = (0.0, 0.0, 1.0)
        mid = 3 - thin - long_
        r_off[:, mid] = np.cross(r_off[:, (mid + 1) % 3], r_off[:, (mid + 2) % 3])
        old = self._held.pop(name, None)
        self._held[name] = _Held(
            name=name,
            hand=hand,
            body=b,
            qadr=int(m.jnt_qposadr[j]),
            dadr=int(m.jnt_dofadr[j]),
            centre=centre,
            r_off=r_off,
            lift=float(half[thin]) + 0.013 * self.dims.finger_scale + 0.004,
            t0=self._t,
            blend_s=blend_s,
            pos0=self.data.xpos[b].copy(),
            quat0=self.data.xquat[b].copy(),
            gravcomp=float(m.body_gravcomp[b]) if old is None else old.gravcomp,
            reach_out=self._reach_out(float(half[thin]), float(half[long_]), edge=name in HELD_BY_EDGE),
        )
        m.body_gravcomp[b] = 1.0
        self._released_at.pop(name, None)
        if self.on_hold is not None:
            self.on_hold(name, f"human_{hand}")

    def _reach_out(self, half_thin: float, half_long: float, *, edge: bool = False) -> float:
        """How far beyond the palm centre a held object's centre sits (:data:`WIDE_M`,
        :data:`HELD_BY_EDGE`)."""
        if not edge and (half_thin > FLAT_M or half_long <= WIDE_M):
            return 0.0
        tip = self.dims.index_reach - 0.55 * self.dims.palm  # palm centre to the index fingertip
        return tip - EDGE_GRIP_M + half_long

    def release(self, name: str, pos: Sequence[float] | None = None, quat: Sequence[float] | None = None) -> None:
        """Stop carrying an object; the physics has it again, at rest.

        Args:
            name: the object.
            pos: put it here (world) first, e.g. back on the table; default: where it is.
            quat: and in this orientation (w, x, y, z); default: as it is.

        Raises:
            KeyError: when the human does not hold it.
        """
        held = self._held.pop(name)
        self.model.body_gravcomp[held.body] = held.gravcomp
        q = self.data.qpos
        if pos is not None:
            q[held.qadr : held.qadr + 3] = pos
        if quat is not None:
            q[held.qadr + 3 : held.qadr + 7] = quat
        self.data.qvel[held.dadr : held.dadr + 6] = 0.0
        self._released_at[name] = self._t
        self._placing.pop(name, None)
        if self.on_hold is not None:
            self.on_hold(name, None)

    def _follow(self, held: _Held, pos: np.ndarray, rot: np.ndarray, t: float) -> None:
        k = self._hand_index[held.hand]
        r_hand = rot[k]
        normal = np.array([0.0, -G.SIGN[held.hand], 0.0])
        palm = np.array([0.0, 0.0, -0.55 * self.dims.palm - held.reach_out]) + normal * held.lift
        r_obj = r_hand @ held.r_off
        p = pos[k] + r_hand @ palm - r_obj @ held.centre
        quat = G.quat_from_mat(r_obj)
        if held.blend_s > 0 and t - held.t0 < held.blend_s:
            w = _smooth((t - held.t0) / held.blend_s)
            p = held.pos0 + w * (p - held.pos0)
            quat = G.slerp(held.quat0, quat, w)
        self.data.qpos[held.qadr : held.qadr + 3] = p
        self.data.qpos[held.qadr + 3 : held.qadr + 7] = quat
        self.data.qvel[held.dadr : held.dadr + 6] = 0.0

    # ---------------------------------------------------------------- perception

    def perception_lost(self, t: float | None = None) -> bool:
        """Whether a ``perception_lost_s`` event covers ``t`` (default: the last step's time)."""
        t = self._t if t is None else t
        return any(s.kind == "lost" and s.start - 1e-9 <= t < s.end - 1e-9 for s in self._spans)

    def observe(
        self,
        model: mujoco.MjModel | None = None,
        data: mujoco.MjData | None = None,
        *,
        camera: str = "head_rgb",
        objects: Sequence[str] | None = None,
        base_pos: Sequence[float] | None = None,
        base_rot: np.ndarray | None = None,
    ) -> HumanObservation | None:
        """What perception sees of the human now, in the robot's base frame; None when lost.

        Args:
            model: the model (default: the one given at construction).
            data: the data (default: the one given at construction), kinematics current.
            camera: the robot's head camera, for the IoU features.
            objects: the object bodies for the nearest-object features; default: the
                scenario's :data:`~rhino_bt.sim.perception.SCENARIO_OBJECTS` that the model has.
            base_pos: the robot base's world position (default: the constructor's).
            base_rot: the robot base's world rotation (default: the constructor's).

        Returns:
            The observation, or None during a ``perception_lost_s`` event.

        Raises:
            KeyError: when the camera or a named object is missing.
        """
        if self.perception_lost():
            return None
        m = self.model if model is None else model
        d = self.data if data is None else data
        if objects is None:
            names = tuple(
                n
                for n in SCENARIO_OBJECTS.get(self.scenario_id, ())
                if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) >= 0
            )
        else:
            names = tuple(objects)
        key = (id(m), names, camera)
        sensor = self._sensors.get(key)
        if sensor is None:
            sensor = self._sensors[key] = HumanSensor(m, names, camera, self.image_size)
        pos = self.base_pos if base_pos is None else np.asarray(base_pos, dtype=float)
        return sensor.read(d, self._pose.hand_joints, pos, self.base_rot if base_rot is None else base_rot)


class HeadCameraHuman:
    """The leader human as the MuJoCo backend drives it: posed at the backend's tick time (the
    run's clock, :meth:`LeaderHuman.in_world`), observed through the robot's head camera
    (``rhino_bt.backends.mujoco_sim.SimulatedHuman``).

    Args:
        human: the leader human (``human`` may be replaced when another part begins).
        objects: the scene objects the observation reports.
    """

    def __init__(self, human: LeaderHuman, objects: Sequence[str]) -> None:
        self.human = human
        self.objects = list(objects)

    def step(self, t: float) -> None:
        """Pose the human for the tick time ``t``."""
        self.human.step(t)

    def observe(self, t: float) -> HumanObservation | None:
        """What the head camera's perception reports now."""
        return self.human.observe(camera="head_rgb", objects=self.objects, base_pos=tuple(self.human.base_pos))


# --------------------------------------------------------------------------- a stand-in scene


def stand_in_scene(scenario: str, seed: int = 0) -> mujoco.MjSpec:
    """A small world for tests and demos without the real ones: table, objects, head camera.

    The table top and the objects' spots come from :mod:`rhino_bt.sim.layout`; the objects are
    primitive stand-ins with free joints (plate stack, shelf, hat rack, lamp are fixed). A body
    ``pelvis`` at :data:`DEFAULT_BASE_POS` marks the robot's base, and ``head_rgb`` is a pinhole
    camera at (0.1, 0, 1.75) looking forward and 35 degrees down. No human yet: call
    :func:`add_human`.

    Args:
        scenario: ``dining`` or ``office``.
        seed: the layout's seed.

    Returns:
        The spec.

    Raises:
        KeyError: for an unknown scenario.
    """
    layout = sample_layout(scenario, seed)
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.005
    wb = spec.worldbody
    wb.add_light(pos=[0.5, 0, 3.0], dir=[0, 0, -1])
    wb.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.1], rgba=[0.5, 0.5, 0.5, 1])
    table = wb.add_body(name="table", pos=[TABLE_CENTRE[0], TABLE_CENTRE[1], TABLE_TOP - TABLE_HALF[2]])
    table.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=list(TABLE_HALF), rgba=[0.6, 0.45, 0.3, 1])
    pelvis = wb.add_body(name="pelvis", pos=list(DEFAULT_BASE_POS))
    pelvis.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.08, 0.15, 0.08], rgba=[0.2, 0.2, 0.2, 1], contype=0, conaffinity=0
    )
    s, c = math.sin(math.radians(35)), math.cos(math.radians(35))
    wb.add_camera(name="head_rgb", pos=[0.1, 0, 1.75], xyaxes=[0, -1, 0, s, 0, c], fovy=70)
    box, cyl, cap = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_CAPSULE
    shapes: dict[str, tuple[mujoco.mjtGeom, list[float], float, bool]] = {
        "can": (cyl, [0.033, 0.06, 0], 0.06, True),
        "plate": (cyl, [0.11, 0.008, 0], 0.008, True),
        "plate_stack": (cyl, [0.11, 0.03, 0], 0.03, False),
        "sponge": (box, [0.045, 0.03, 0.02], 0.02, True),
        "tissue_box": (box, [0.06, 0.06, 0.05], 0.05, False),
        "paper": (box, [0.105, 0.1485, 0.0005], 0.0005, True),
        "stamp": (box, [0.03, 0.02, 0.04], 0.04, True),
        "cap": (cyl, [0.085, 0.04, 0], 0.04, True),
        "hat_rack": (cap, [0.015, 0.22, 0], 0.24, False),
        "lamp": (cyl, [0.05, 0.15, 0], 0.15, False),
        "shelf": (box, [0.09, 0.12, 0.1], 0.1, False),
    }
    for name, place in layout.items():
        if name not in shapes:
            continue
        kind, size, hz, free = shapes[name]
        quat = [math.cos(place.yaw / 2), 0, 0, math.sin(place.yaw / 2)]
        bod = wb.add_body(name=name, pos=[place.x, place.y, TABLE_TOP + hz + 0.001], quat=quat)
        if free:
            bod.add_freejoint()
        bod.add_geom(type=kind, size=size, rgba=[0.3, 0.6, 0.8, 1])
        if name == "tissue_box":
            tissue = wb.add_body(name="tissue", pos=[place.x, place.y, TABLE_TOP + 2 * hz + 0.006])
            tissue.add_freejoint()
            tissue.add_geom(type=box, size=[0.05, 0.04, 0.004], rgba=[1, 1, 1, 1])
        if name == "shelf":
            book = wb.add_body(name="book", pos=[place.x, place.y, TABLE_TOP + 2 * hz + 0.12], quat=quat)
            book.add_freejoint()
            book.add_geom(type=box, size=[0.07, 0.02, 0.1], rgba=[0.7, 0.2, 0.2, 1])
        if name == "lamp":
            sw = bod.add_body(name="lamp_switch", pos=[0, 0.06, -hz + 0.01])
            sw.add_geom(type=box, size=[0.015, 0.015, 0.01], rgba=[0.9, 0.9, 0.9, 1])
    return spec
