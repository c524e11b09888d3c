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
- ``rt/rhino/human_hands`` (``HumanHands_``): this project's own topic, the human's 10 hand
  points in the robot's base frame, published by the simulator bridge (its simulated human)
  or, on the real robot, by whatever perception process is used; it is not a Unitree type.

Importing this module needs the ``cyclonedds`` package (``pip install ".[h1]"``).
"""


from dataclasses import dataclass, field

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import array, float32, float64, int16, int32, sequence, uint8, uint16, uint32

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

N_MOTORS = 20
"""Motor slots in the unitree_go LowCmd_/LowState_."""
N_HAND = 12
"""Inspire hand slots: 6 per hand, right first."""
N_HUMAN_POINTS = 10
"""Human hand points: wrist and four finger points per hand, left first."""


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
