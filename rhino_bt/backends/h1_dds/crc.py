"""The CRC the H1 checks on every ``LowCmd_``: CRC-32/MPEG-2 over the packed C struct.

What the robot computes (the unitree_go IDL), stated as an algorithm:

1. Lay the message out as the C struct: members in order, natural alignment, little-endian
   (812 bytes for ``LowCmd_``, 1180 for ``LowState_``; :data:`LOWCMD_LAYOUT`,
   :data:`LOWSTATE_LAYOUT`).
2. Read it as 32-bit little-endian words and drop the last word (the ``crc`` member itself).
3. Run CRC-32/MPEG-2 over those words, most significant bit of each word first: polynomial
   0x04C11DB7, initial value 0xFFFFFFFF, no reflection, no final xor.

Two implementations of step 3, one definition: :func:`crc32_mpeg2_reference` is the bitwise
loop (the definition, for tests), :func:`crc32_mpeg2` the fast route through :func:`zlib.crc32`:
CRC-32/MPEG-2 is zlib's reflected CRC-32 with every input byte bit-reversed, the result
bit-reversed, and zlib's final xor undone. Both give 0x0376E6E7 for ``b"123456789"`` (the
catalogue's check value).

This module needs no DDS: it works on anything with the message's members.
"""

from __future__ import annotations

import struct
import zlib
from typing import Any

import numpy as np

LOWCMD_LAYOUT = struct.Struct("<4B4IH2x" + "B3x5f3I" * 20 + "4B" + "55Bx2I")
"""The C layout of ``unitree_go::msg::dds_::LowCmd_`` (812 bytes)."""
LOWSTATE_LAYOUT = struct.Struct("<4B4IH2x" + "13fB3x" + "B3x7fB3x3I" * 20 + "4BiH4B15H" + "8hI41B3xf2B2x2f4H2I")
"""The C layout of ``unitree_go::msg::dds_::LowState_`` (1180 bytes)."""

_POLY = 0x04C11DB7
_REVERSE_BITS = bytes(int(f"{b:08b}"[::-1], 2) for b in range(256))


def crc32_mpeg2_reference(data: bytes) -> int:
    """CRC-32/MPEG-2 of ``data``, bit by bit (the definition).

    Args:
        data: the bytes, each taken most significant bit first.

    Returns:
        The 32-bit CRC.
    """
    crc = 0xFFFFFFFF
    for byte in data:
        crc ^= byte << 24
        for _ in range(8):
            crc = ((crc << 1) ^ _POLY) & 0xFFFFFFFF if crc & 0x80000000 else (crc << 1) & 0xFFFFFFFF
    return crc


def _reflect32(value: int) -> int:
    return int(f"{value:032b}"[::-1], 2)


def crc32_mpeg2(data: bytes) -> int:
    """CRC-32/MPEG-2 of ``data`` (fast: zlib's reflected CRC on bit-reversed bytes).

    Args:
        data: the bytes.

    Returns:
        The 32-bit CRC, equal to :func:`crc32_mpeg2_reference`.
    """
    return _reflect32(zlib.crc32(data.translate(_REVERSE_BITS)) ^ 0xFFFFFFFF)


def words_crc(packed: bytes) -> int:
    """The robot's CRC of a packed struct: its little-endian words, the last one left out.

    Args:
        packed: the C layout of the message (a multiple of 4 bytes).

    Returns:
        The CRC to put in (or compare with) the message's ``crc`` member.
    """
    words = np.frombuffer(packed, dtype="<u4")[:-1]
    return crc32_mpeg2(words.astype(">u4").tobytes())


def pack_lowcmd(cmd: Any) -> bytes:
    """A ``LowCmd_`` (or anything with its members) in its 812-byte C layout."""
    values: list[Any] = [*cmd.head, cmd.level_flag, cmd.frame_reserve, *cmd.sn, *cmd.version, cmd.bandwidth]
    for m in cmd.motor_cmd:
        values += [m.mode, m.q, m.dq, m.tau, m.kp, m.kd, *m.reserve]
    values += [cmd.bms_cmd.off, *cmd.bms_cmd.reserve, *cmd.wireless_remote, *cmd.led, *cmd.fan, cmd.gpio]
    values += [cmd.reserve, cmd.crc]
    return LOWCMD_LAYOUT.pack(*values)


def pack_lowstate(state: Any) -> bytes:
    """A ``LowState_`` (or anything with its members) in its 1180-byte C layout."""
    imu = state.imu_state
    values: list[Any] = [*state.head, state.level_flag, state.frame_reserve, *state.sn, *state.version]
    values += [state.bandwidth, *imu.quaternion, *imu.gyroscope, *imu.accelerometer, *imu.rpy, imu.temperature]
    for m in state.motor_state:
        values += [m.mode, m.q, m.dq, m.ddq, m.tau_est, m.q_raw, m.dq_raw, m.ddq_raw, m.temperature, m.lost]
        values += list(m.reserve)
    b = state.bms_state
    values += [b.version_high, b.version_low, b.status, b.soc, b.current, b.cycle, *b.bq_ntc, *b.mcu_ntc]
    values += [*b.cell_vol, *state.foot_force, *state.foot_force_est, state.tick, *state.wireless_remote]
    values += [state.bit_flag, state.adc_reel, state.temperature_ntc1, state.temperature_ntc2, state.power_v]
    values += [state.power_a, *state.fan_frequency, state.reserve, state.crc]
    return LOWSTATE_LAYOUT.pack(*values)


def lowcmd_crc(cmd: Any) -> int:
    """The CRC the robot expects in ``cmd.crc``."""
    return words_crc(pack_lowcmd(cmd))


def lowstate_crc(state: Any) -> int:
    """The CRC of a ``LowState_`` as the robot fills it."""
    return words_crc(pack_lowstate(state))
