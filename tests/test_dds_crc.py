"""The CRC the H1 checks on LowCmd_: catalogue check value, the robot's word loop, layouts.

These need no DDS: the CRC works on anything with the message's members.
"""

from __future__ import annotations

import os
from types import SimpleNamespace

import numpy as np

from rhino_bt.backends.h1_dds.crc import (
    LOWCMD_LAYOUT,
    LOWSTATE_LAYOUT,
    crc32_mpeg2,
    crc32_mpeg2_reference,
    lowcmd_crc,
    pack_lowcmd,
    words_crc,
)


def unitree_word_loop(words: list[int]) -> int:
    """The robot's loop as the unitree_go IDL describes it: each 32-bit word MSB first, poly 0x04C11DB7."""
    crc = 0xFFFFFFFF
    for word in words:
        bit = 1 << 31
        for _ in range(32):
            shifted = (crc << 1) & 0xFFFFFFFF
            crc = shifted ^ 0x04C11DB7 if crc & 0x80000000 else shifted
            if word & bit:
                crc ^= 0x04C11DB7
            bit >>= 1
    return crc


def a_lowcmd(seed: int) -> SimpleNamespace:
    rng = np.random.default_rng(seed)
    motors = [
        SimpleNamespace(
            mode=int(rng.integers(0, 11)),
            q=float(np.float32(rng.normal())),
            dq=0.0,
            tau=float(np.float32(rng.normal())),
            kp=120.0,
            kd=6.0,
            reserve=[0, 0, 0],
        )
        for _ in range(20)
    ]
    return SimpleNamespace(
        head=[0xFE, 0xEF], level_flag=0xFF, frame_reserve=0, sn=[0, 0], version=[0, 0], bandwidth=0,
        motor_cmd=motors, bms_cmd=SimpleNamespace(off=0, reserve=[0, 0, 0]), wireless_remote=[0] * 40,
        led=[0] * 12, fan=[0, 0], gpio=0, reserve=int(rng.integers(0, 2**32)), crc=0,
    )


def test_layouts_have_the_robots_sizes() -> None:
    assert LOWCMD_LAYOUT.size == 812
    assert LOWSTATE_LAYOUT.size == 1180


def test_crc_has_the_catalogue_check_value() -> None:
    assert crc32_mpeg2_reference(b"123456789") == 0x0376E6E7
    assert crc32_mpeg2(b"123456789") == 0x0376E6E7


def test_fast_crc_equals_the_bitwise_definition() -> None:
    for n in (0, 1, 3, 4, 97, 808):
        data = os.urandom(n)
        assert crc32_mpeg2(data) == crc32_mpeg2_reference(data)


def test_lowcmd_crc_is_the_robots_word_loop() -> None:
    for seed in range(3):
        cmd = a_lowcmd(seed)
        packed = pack_lowcmd(cmd)
        words = list(np.frombuffer(packed, dtype="<u4")[:-1])
        assert lowcmd_crc(cmd) == unitree_word_loop([int(w) for w in words])


def test_crc_covers_every_member_but_itself() -> None:
    cmd = a_lowcmd(0)
    before = lowcmd_crc(cmd)
    cmd.crc = 12345
    assert lowcmd_crc(cmd) == before
    cmd.motor_cmd[15].q += 0.01
    assert lowcmd_crc(cmd) != before


def test_default_lowcmd_crc_vector() -> None:
    # Regression vector: head FE EF, level_flag FF, everything else zero.
    cmd = a_lowcmd(0)
    for m in cmd.motor_cmd:
        m.mode, m.q, m.tau, m.kp, m.kd = 0, 0.0, 0.0, 0.0, 0.0
    cmd.reserve = 0
    assert lowcmd_crc(cmd) == 0x322AC991
    assert words_crc(pack_lowcmd(cmd)) == unitree_word_loop(
        [int(w) for w in np.frombuffer(pack_lowcmd(cmd), dtype="<u4")[:-1]]
    )
