"""The unitree_go message types: wire type names, member layout, sizes, hand units."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import DDS_INSTALL, import_or_missing

from rhino_bt.robots import h1

cyclonedds = import_or_missing("cyclonedds", DDS_INSTALL)

from rhino_bt.backends.h1_dds import messages as M  # noqa: E402
from rhino_bt.backends.h1_dds.crc import LOWCMD_LAYOUT, lowcmd_crc, pack_lowcmd, pack_lowstate  # noqa: E402


@pytest.mark.parametrize(
    ("cls", "name"),
    [
        (M.LowCmd_, "unitree_go::msg::dds_::LowCmd_"),
        (M.LowState_, "unitree_go::msg::dds_::LowState_"),
        (M.MotorCmd_, "unitree_go::msg::dds_::MotorCmd_"),
        (M.MotorState_, "unitree_go::msg::dds_::MotorState_"),
        (M.MotorCmds_, "unitree_go::msg::dds_::MotorCmds_"),
        (M.MotorStates_, "unitree_go::msg::dds_::MotorStates_"),
        (M.IMUState_, "unitree_go::msg::dds_::IMUState_"),
    ],
)
def test_wire_type_names_are_unitree_gos(cls: type, name: str) -> None:
    assert cls.__idl_typename__.replace(".", "::") == name  # type: ignore[attr-defined]


def test_members_are_in_the_robots_order() -> None:
    assert list(M.LowCmd_.__dataclass_fields__) == [
        "head", "level_flag", "frame_reserve", "sn", "version", "bandwidth", "motor_cmd", "bms_cmd",
        "wireless_remote", "led", "fan", "gpio", "reserve", "crc",
    ]
    assert list(M.MotorCmd_.__dataclass_fields__) == ["mode", "q", "dq", "tau", "kp", "kd", "reserve"]
    assert list(M.MotorState_.__dataclass_fields__)[:5] == ["mode", "q", "dq", "ddq", "tau_est"]


def test_serialized_sizes() -> None:
    # XCDR1: a 4-byte encapsulation header, then the members with natural alignment.
    assert len(M.LowCmd_().serialize()) == 812
    assert len(M.LowState_().serialize()) == 1180
    assert len(M.MotorCmds_(cmds=[M.MotorCmd_() for _ in range(12)]).serialize()) == 440


def test_packed_layouts_of_real_messages() -> None:
    assert len(pack_lowcmd(M.LowCmd_())) == LOWCMD_LAYOUT.size == 812
    assert len(pack_lowstate(M.LowState_())) == 1180


def test_lowcmd_survives_the_wire_with_its_crc() -> None:
    cmd = M.LowCmd_()
    cmd.motor_cmd[15].q, cmd.motor_cmd[15].kp = 1.25, 120.0
    cmd.crc = lowcmd_crc(cmd)
    back = M.LowCmd_.deserialize(cmd.serialize())
    assert back.crc == cmd.crc == lowcmd_crc(back)
    assert back.motor_cmd[15].q == pytest.approx(1.25)
    assert list(back.head) == [0xFE, 0xEF]


def test_inspire_units_round_trip_and_open_is_one() -> None:
    rad = h1.INSPIRE_LOWER + np.linspace(0.1, 0.9, 12) * (h1.INSPIRE_UPPER - h1.INSPIRE_LOWER)
    assert np.allclose(h1.rad_from_inspire(h1.inspire_from_rad(rad)), rad)
    assert np.allclose(h1.inspire_from_rad(h1.INSPIRE_LOWER), 1.0)  # fingers straight = open
    assert h1.INSPIRE_ORDER[0] == "R_pinky_proximal_joint"
    assert h1.INSPIRE_ORDER[5] == "R_thumb_proximal_yaw_joint"
    assert h1.INSPIRE_ORDER[6] == "L_pinky_proximal_joint"


def test_arm_motor_slots() -> None:
    assert sorted(h1.DDS_ARM_MOTORS.values()) == list(range(12, 20))
    assert h1.DDS_ARM_MOTORS["right_shoulder_pitch_joint"] == 12
    assert h1.DDS_ARM_MOTORS["left_elbow_joint"] == 19
    assert 9 not in h1.DDS_LOCKED_MOTORS
