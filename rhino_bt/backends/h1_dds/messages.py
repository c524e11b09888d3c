"""The DDS message types the H1 speaks, as Cyclone DDS IDL structs (``unitree_go`` layout).

The real H1 (and Unitree's own simulator) speak the ``unitree_go`` IDL. The PyPI
wheel of Unitree's Python SDK does not import here, so the structs are declared here with
``cyclonedds.idl.IdlStruct``. What a robot checks is what is kept exactly:

- the type names: ``unitree_go.msg.dds_.LowCmd_`` becomes ``unitree_go::msg::dds_::LowCmd_`` on
  the wire (Cyclone replaces the dots), the name the robot's readers match;
- the members, their order and their types: ``@final`` structs in XCDR1, so the serialized
  bytes are the C struct's members in order with natural alignment;
- the packed C layout the CRC is computed over (:mod:`rhino_bt.backends.h1_dds.crc`): 812
  bytes for ``LowCmd_``, 1180 for ``LowState_``.

Topics (:data:`TOPIC_LOWCMD` and so on):

- ``rt/lowcmd`` (``LowCmd_``, 20 motor slots) and ``rt/lowstate`` (``LowState_``);
- ``rt/inspire/cmd`` (``MotorCmds_``, 12 commands) and ``rt/inspire/state`` (``MotorStates_``):
  the Inspire hands' DFX service, q in [0, 1], 1 = open;
- ``rt/rhino/human_hands`` (``HumanHands_``) and ``rt/rhino/human_features``
  (``HumanFeatures_``): this project's own topics, not Unitree types. The first carries the
  human's 10 hand points (what the safety guard measures against), the second the rest of what
  perception reports of the human (:class:`~rhino_bt.signals.HumanFeatures`: what the learned
  intention model reads). One perceived frame is one message on each, with the same ``stamp``;
  the simulator bridge publishes both for its simulated human, and on the real robot a
  perception process publishes them (:mod:`rhino_bt.backends.perception`);
- ``rt/rhino/head_camera`` (``CameraView_``): this project's topic too, the head camera's
  views as the learned skill policies look through them (:class:`~rhino_bt.signals.CameraSpec`:
  already cut out of the camera's frame and at the view's size), one message per view and frame,
  keyed by the view's name. ``sim-bridge --camera`` publishes its rendered head view; the
  backend's adapter is :class:`~rhino_bt.backends.camera.DdsCamera`.

The pure functions at the end are the two ends of the rhino topics: :func:`hands_message` and
:func:`features_message` encode a :class:`~rhino_bt.signals.HumanObservation` as the bridge
publishes it, :func:`points_of` and :func:`features_of` decode what a reader took;
:func:`camera_message` and :func:`view_of` do the same for one camera view. So the round trips
are testable without a network.

Importing this module needs the ``cyclonedds`` package (``pip install ".[h1]"``).
"""

# No ``from __future__ import annotations`` here: Cyclone reads the members' IDL types from the
# class annotations at class creation, so they must stay real objects, not strings.
from dataclasses import dataclass, field

import numpy as np
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final, key
from cyclonedds.idl.types import array, float32, float64, int16, int32, sequence, uint8, uint16, uint32

from rhino_bt.signals import HumanFeatures, HumanObservation

TOPIC_LOWCMD = "rt/lowcmd"
"""Arm (and leg) motor commands to the robot."""
TOPIC_LOWSTATE = "rt/lowstate"
"""Motor and IMU state from the robot."""
TOPIC_HAND_CMD = "rt/inspire/cmd"
"""Inspire hand commands (12: right hand first)."""
TOPIC_HAND_STATE = "rt/inspire/state"
"""Inspire hand states (12: right hand first)."""
TOPIC_HUMAN = "rt/rhino/human_hands"
"""This project's topic: the human's hand points for the safety guard."""
TOPIC_HUMAN_FEATURES = "rt/rhino/human_features"
"""This project's topic: the rest of the perceived human (rotations, fingers, nearest objects)."""
TOPIC_CAMERA = "rt/rhino/head_camera"
"""This project's topic: the head camera's views (one ``CameraView_`` per view and frame)."""

N_MOTORS = 20
"""Motor slots in the unitree_go LowCmd_/LowState_."""
N_HAND = 12
"""Inspire hand slots: 6 per hand, right first."""
N_HUMAN_POINTS = 10
"""Human hand points: wrist and four finger points per hand, left first."""
N_ROTATION_VALUES = 36
"""6D rotations of the human's shoulders, elbows and wrists: 6 segments x 6 values."""
N_HUMAN_HAND_JOINTS = 12
"""The human's finger joints: 6 per hand, left first."""


def _zeros(n: int) -> list[int]:
    return [0] * n


def _fzeros(n: int) -> list[float]:
    return [0.0] * n


@final
@dataclass
class MotorCmd_(IdlStruct, typename="unitree_go.msg.dds_.MotorCmd_"):
    """One motor's command: mode, position/velocity/torque targets and PD gains."""

    mode: uint8 = 0
    q: float32 = 0.0
    dq: float32 = 0.0
    tau: float32 = 0.0
    kp: float32 = 0.0
    kd: float32 = 0.0
    reserve: array[uint32, 3] = field(default_factory=lambda: _zeros(3))


@final
@dataclass
class BmsCmd_(IdlStruct, typename="unitree_go.msg.dds_.BmsCmd_"):
    """The battery command block of LowCmd_ (unused here, kept for the layout)."""

    off: uint8 = 0
    reserve: array[uint8, 3] = field(default_factory=lambda: _zeros(3))


@final
@dataclass
class LowCmd_(IdlStruct, typename="unitree_go.msg.dds_.LowCmd_"):
    """The low-level command of ``rt/lowcmd``; ``crc`` covers every byte before it."""

    head: array[uint8, 2] = field(default_factory=lambda: [0xFE, 0xEF])
    level_flag: uint8 = 0xFF
    frame_reserve: uint8 = 0
    sn: array[uint32, 2] = field(default_factory=lambda: _zeros(2))
    version: array[uint32, 2] = field(default_factory=lambda: _zeros(2))
    bandwidth: uint16 = 0
    motor_cmd: array[MotorCmd_, 20] = field(default_factory=lambda: [MotorCmd_() for _ in range(N_MOTORS)])
    bms_cmd: BmsCmd_ = field(default_factory=BmsCmd_)
    wireless_remote: array[uint8, 40] = field(default_factory=lambda: _zeros(40))
    led: array[uint8, 12] = field(default_factory=lambda: _zeros(12))
    fan: array[uint8, 2] = field(default_factory=lambda: _zeros(2))
    gpio: uint8 = 0
    reserve: uint32 = 0
    crc: uint32 = 0


@final
@dataclass
class IMUState_(IdlStruct, typename="unitree_go.msg.dds_.IMUState_"):
    """The IMU block of LowState_: quaternion (w, x, y, z), gyro, accelerometer, rpy."""

    quaternion: array[float32, 4] = field(default_factory=lambda: [1.0, 0.0, 0.0, 0.0])
    gyroscope: array[float32, 3] = field(default_factory=lambda: _fzeros(3))
    accelerometer: array[float32, 3] = field(default_factory=lambda: _fzeros(3))
    rpy: array[float32, 3] = field(default_factory=lambda: _fzeros(3))
    temperature: uint8 = 0


@final
@dataclass
class MotorState_(IdlStruct, typename="unitree_go.msg.dds_.MotorState_"):
    """One motor's measured state."""

    mode: uint8 = 0
    q: float32 = 0.0
    dq: float32 = 0.0
    ddq: float32 = 0.0
    tau_est: float32 = 0.0
    q_raw: float32 = 0.0
    dq_raw: float32 = 0.0
    ddq_raw: float32 = 0.0
    temperature: uint8 = 0
    lost: uint32 = 0
    reserve: array[uint32, 2] = field(default_factory=lambda: _zeros(2))


@final
@dataclass
class BmsState_(IdlStruct, typename="unitree_go.msg.dds_.BmsState_"):
    """The battery block of LowState_."""

    version_high: uint8 = 0
    version_low: uint8 = 0
    status: uint8 = 0
    soc: uint8 = 0
    current: int32 = 0
    cycle: uint16 = 0
    bq_ntc: array[uint8, 2] = field(default_factory=lambda: _zeros(2))
    mcu_ntc: array[uint8, 2] = field(default_factory=lambda: _zeros(2))
    cell_vol: array[uint16, 15] = field(default_factory=lambda: _zeros(15))


@final
@dataclass
class LowState_(IdlStruct, typename="unitree_go.msg.dds_.LowState_"):
    """The low-level state of ``rt/lowstate``."""

    head: array[uint8, 2] = field(default_factory=lambda: [0xFE, 0xEF])
    level_flag: uint8 = 0xFF
    frame_reserve: uint8 = 0
    sn: array[uint32, 2] = field(default_factory=lambda: _zeros(2))
    version: array[uint32, 2] = field(default_factory=lambda: _zeros(2))
    bandwidth: uint16 = 0
    imu_state: IMUState_ = field(default_factory=IMUState_)
    motor_state: array[MotorState_, 20] = field(default_factory=lambda: [MotorState_() for _ in range(N_MOTORS)])
    bms_state: BmsState_ = field(default_factory=BmsState_)
    foot_force: array[int16, 4] = field(default_factory=lambda: _zeros(4))
    foot_force_est: array[int16, 4] = field(default_factory=lambda: _zeros(4))
    tick: uint32 = 0
    wireless_remote: array[uint8, 40] = field(default_factory=lambda: _zeros(40))
    bit_flag: uint8 = 0
    adc_reel: float32 = 0.0
    temperature_ntc1: uint8 = 0
    temperature_ntc2: uint8 = 0
    power_v: float32 = 0.0
    power_a: float32 = 0.0
    fan_frequency: array[uint16, 4] = field(default_factory=lambda: _zeros(4))
    reserve: uint32 = 0
    crc: uint32 = 0


@final
@dataclass
class MotorCmds_(IdlStruct, typename="unitree_go.msg.dds_.MotorCmds_"):
    """A list of motor commands (the Inspire hands' ``rt/inspire/cmd``)."""

    cmds: sequence[MotorCmd_] = field(default_factory=list)


@final
@dataclass
class MotorStates_(IdlStruct, typename="unitree_go.msg.dds_.MotorStates_"):
    """A list of motor states (the Inspire hands' ``rt/inspire/state``)."""

    states: sequence[MotorState_] = field(default_factory=list)


@final
@dataclass
class HumanHands_(IdlStruct, typename="rhino_bt.msg.dds_.HumanHands_"):
    """This project's human observation: 10 hand points (x, y, z each), robot base frame.

    ``valid`` is 0 while perception sees no human (the safety guard's fail-safe case);
    ``stamp`` is the publisher's time (s).
    """

    stamp: float64 = 0.0
    valid: uint8 = 0
    points: array[float32, 30] = field(default_factory=lambda: _fzeros(3 * N_HUMAN_POINTS))


@final
@dataclass
class HumanFeatures_(IdlStruct, typename="rhino_bt.msg.dds_.HumanFeatures_"):
    """This project's perceived human beyond the hand points: :class:`~rhino_bt.signals.HumanFeatures`.

    One message per perceived frame, beside that frame's ``HumanHands_`` with the same
    ``stamp`` (the reader pairs them by it). Positions are metres in the robot's base frame (the
    pelvis: x forward, y left, z up), angles radians.

    Members:

    - ``stamp`` (float64): the publisher's time of the frame (s), equal to its ``HumanHands_``'s.
    - ``valid`` (uint8): 0 while perception sees no human (then the rest means nothing).
    - ``rotations_6d`` (float32[36]): the base-frame rotations of the upper arm, forearm and
      hand (the segments the shoulder, elbow and wrist drive), in the order L shoulder, L elbow,
      L wrist, R shoulder, R elbow, R wrist; each as its rotation matrix's first two columns,
      column by column: ``R00, R10, R20, R01, R11, R21``.
    - ``hand_joints`` (float32[12]): the human's finger joint angles, left hand then right, per
      hand thumb rotation, thumb bend, index, middle, ring, pinky (rad, 0 = open).
    - ``hand_xy`` (float32[4]): the left wrist's x, y, then the right wrist's (m).
    - ``head_z`` (float32): the height of the human's head centre (m).
    - ``nearest_object`` (string[2]): per hand (left, right) the name of the nearest scene
      object (the world's object names, e.g. ``plate``); an empty string when there is none.
    - ``nearest_distance`` (float32[2]): per hand, the distance from the hand's centre to that
      object's box (m, 0 inside it).
    - ``nearest_iou`` (float32[2]): per hand, the intersection over union of the hand's and the
      object's boxes in the robot's head-camera image, in [0, 1].
    """

    stamp: float64 = 0.0
    valid: uint8 = 0
    rotations_6d: array[float32, 36] = field(default_factory=lambda: _fzeros(N_ROTATION_VALUES))
    hand_joints: array[float32, 12] = field(default_factory=lambda: _fzeros(N_HUMAN_HAND_JOINTS))
    hand_xy: array[float32, 4] = field(default_factory=lambda: _fzeros(4))
    head_z: float32 = 0.0
    nearest_object: array[str, 2] = field(default_factory=lambda: ["", ""])
    nearest_distance: array[float32, 2] = field(default_factory=lambda: _fzeros(2))
    nearest_iou: array[float32, 2] = field(default_factory=lambda: _fzeros(2))


@final
@dataclass
class CameraView_(IdlStruct, typename="rhino_bt.msg.dds_.CameraView_"):
    """This project's camera view: one view of one frame of the head camera, ``rt/rhino/head_camera``.

    A view is what a learned policy looks through (:class:`~rhino_bt.signals.CameraSpec`): a
    region of the camera's image at a fixed size. The publisher cuts it and sizes it
    (:func:`rhino_bt.backends.camera.views_of_frame` from a real camera's frame; the simulator
    renders it at that size), so the reader passes the pixels on as they came. The topic is keyed
    by ``view``: each view is an instance of its own, and a keep-last-one reader holds the newest
    frame of every view.

    Members:

    - ``stamp`` (float64): the publisher's time of the frame (s); every view of one frame has the
      same stamp. ``sim-bridge`` stamps it as its human topics (the session time), so a view and
      the perceived human of the same physics step carry the same stamp.
    - ``view`` (string, the key): the view's name (``CameraSpec.name``, e.g. ``head``): its key
      in :attr:`~rhino_bt.signals.CameraImages.rgb`.
    - ``height``, ``width`` (uint16): the view's size in pixels.
    - ``rgb`` (sequence of uint8, IDL ``sequence<octet>``): ``height * width * 3`` bytes, rows
      top to bottom, each pixel's red, green, blue.
    - ``depth_mm`` (sequence of uint16): ``height * width`` depths in millimetres (0 = no
      reading), in the same order, for a view with depth; empty for a colour-only view.
    """

    stamp: float64 = 0.0
    view: str = ""
    key("view")
    height: uint16 = 0
    width: uint16 = 0
    rgb: sequence[uint8] = field(default_factory=list)
    depth_mm: sequence[uint16] = field(default_factory=list)


def _floats(values: object, n: int) -> list[float]:
    """``values`` flattened to ``n`` Python floats (what an IDL array member takes)."""
    flat = np.asarray(values, dtype=float).reshape(-1)
    if flat.shape != (n,):
        raise ValueError(f"expected {n} values, got {flat.shape[0]}")
    return [float(v) for v in flat]


def hands_message(stamp: float, observation: HumanObservation | None) -> HumanHands_:
    """The ``HumanHands_`` of one perceived frame.

    Args:
        stamp: the publisher's time of the frame (s).
        observation: what perception reports, or None when it sees no human (``valid`` 0).

    Returns:
        The message.

    Raises:
        ValueError: when the hand points are not 10 x 3.
    """
    msg = HumanHands_(stamp=float(stamp))
    if observation is not None:
        msg.valid = 1
        msg.points = _floats(observation.hand_points, 3 * N_HUMAN_POINTS)
    return msg


def features_message(stamp: float, observation: HumanObservation | None) -> HumanFeatures_:
    """The ``HumanFeatures_`` of one perceived frame.

    Args:
        stamp: the publisher's time of the frame (s), the same as its ``HumanHands_``'s.
        observation: what perception reports; None, or one without features (``valid`` 0).

    Returns:
        The message.

    Raises:
        ValueError: when a feature array has the wrong number of values.
    """
    msg = HumanFeatures_(stamp=float(stamp))
    f = None if observation is None else observation.features
    if f is None:
        return msg
    msg.valid = 1
    msg.rotations_6d = _floats(f.rotations_6d, N_ROTATION_VALUES)
    msg.hand_joints = _floats(f.hand_joints, N_HUMAN_HAND_JOINTS)
    msg.hand_xy = _floats(f.hand_xy, 4)
    msg.head_z = float(f.head_z)
    msg.nearest_object = [name or "" for name in f.nearest_object]
    msg.nearest_distance = _floats(f.nearest_distance, 2)
    msg.nearest_iou = _floats(f.nearest_iou, 2)
    return msg


def points_of(msg: HumanHands_) -> np.ndarray | None:
    """The hand points a ``HumanHands_`` carries.

    Args:
        msg: the message as taken from the topic.

    Returns:
        The 10 x 3 points (m, robot base frame), or None when ``valid`` is 0.
    """
    if not msg.valid:
        return None
    return np.asarray(msg.points, dtype=float).reshape(N_HUMAN_POINTS, 3)


def features_of(msg: HumanFeatures_) -> HumanFeatures | None:
    """The :class:`~rhino_bt.signals.HumanFeatures` a ``HumanFeatures_`` carries.

    Args:
        msg: the message as taken from the topic.

    Returns:
        The features (the shapes of :class:`~rhino_bt.signals.HumanFeatures`, float64 of the
        float32 values sent), or None when ``valid`` is 0.
    """
    if not msg.valid:
        return None
    left, right = msg.nearest_object
    return HumanFeatures(
        rotations_6d=np.asarray(msg.rotations_6d, dtype=float).reshape(6, 6),
        hand_joints=np.asarray(msg.hand_joints, dtype=float),
        hand_xy=np.asarray(msg.hand_xy, dtype=float).reshape(2, 2),
        head_z=float(msg.head_z),
        nearest_object=(left or None, right or None),
        nearest_distance=np.asarray(msg.nearest_distance, dtype=float),
        nearest_iou=np.asarray(msg.nearest_iou, dtype=float),
    )


def camera_message(stamp: float, view: str, rgb: np.ndarray, depth_mm: np.ndarray | None = None) -> CameraView_:
    """The ``CameraView_`` of one view of one frame.

    Args:
        stamp: the publisher's time of the frame (s).
        view: the view's name (``CameraSpec.name``).
        rgb: the view's colour image, ``height x width x 3`` ``uint8``.
        depth_mm: its depth, ``height x width`` ``uint16`` millimetres, or None for a colour-only
            view.

    Returns:
        The message.

    Raises:
        ValueError: for an image that is not ``H x W x 3`` ``uint8``, a depth that is not
            ``uint16`` of the image's size, an empty view name or a side above 65535 pixels.
    """
    image = np.asarray(rgb)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"view {view!r}: a colour view is H x W x 3 uint8, got {image.shape} {image.dtype}")
    height, width = image.shape[:2]
    if not view or max(height, width) > 0xFFFF:
        raise ValueError(f"view {view!r}: a view needs a name and sides of at most 65535 pixels, "
                         f"got {height} x {width}")
    msg = CameraView_(stamp=float(stamp), view=view, height=height, width=width, rgb=image.reshape(-1).tolist())
    if depth_mm is not None:
        depth = np.asarray(depth_mm)
        if depth.shape != (height, width) or depth.dtype != np.uint16:
            raise ValueError(f"view {view!r}: its depth is {height} x {width} uint16, got {depth.shape} {depth.dtype}")
        msg.depth_mm = depth.reshape(-1).tolist()
    return msg


def view_of(msg: CameraView_) -> tuple[np.ndarray, np.ndarray | None]:
    """The images a ``CameraView_`` carries.

    Args:
        msg: the message as taken from the topic.

    Returns:
        The colour image (``height x width x 3`` ``uint8``, a writable array of its own) and the
        depth (``height x width`` ``uint16``), or None when the message has none.

    Raises:
        ValueError: when the pixel counts do not fit ``height`` and ``width``.
    """
    height, width = int(msg.height), int(msg.width)
    if height == 0 or width == 0 or len(msg.rgb) != height * width * 3:
        raise ValueError(f"view {msg.view!r}: {len(msg.rgb)} colour bytes do not make {height} x {width} x 3")
    # bytearray of the member's ints is the fastest copy into an array numpy can own (0.2 ms here)
    rgb = np.frombuffer(bytearray(msg.rgb), dtype=np.uint8).reshape(height, width, 3)
    if not msg.depth_mm:
        return rgb, None
    if len(msg.depth_mm) != height * width:
        raise ValueError(f"view {msg.view!r}: {len(msg.depth_mm)} depths do not make {height} x {width}")
    return rgb, np.asarray(msg.depth_mm, dtype=np.uint16).reshape(height, width)
