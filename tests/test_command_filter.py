"""The command filter between every policy and every backend: ranges, speed, acceleration,
the ramp of the first command, non-finite targets rejected, holds passed through unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from rhino_bt.robots.h1 import GROUPS, H1
from rhino_bt.runtime.command_filter import CommandFilter, FilterAction
from rhino_bt.signals import Command

DT = 1.0 / 30.0
ARMS = np.r_[GROUPS["left_arm"].slice, GROUPS["right_arm"].slice]
ELBOW = GROUPS["right_arm"].start + 3
REST = H1.idle_pose({})


def drive(f: CommandFilter, targets: list[np.ndarray], start: np.ndarray, t0: float = 0.0) -> list[np.ndarray]:
    """Filter a sequence of commands against a robot that follows them exactly (the dry robot)."""
    measured = start.copy()
    out = []
    for k, target in enumerate(targets):
        q = f.apply(Command(target, source="policy"), measured, t0 + k * DT).q
        out.append(q)
        measured = q
    return out


def test_a_far_first_command_starts_at_the_measured_pose_and_ramps_from_1_to_6_rad_s() -> None:
    f = CommandFilter(H1, DT)
    far = REST.copy()
    far[ELBOW] = REST[ELBOW] - 2.5
    out = drive(f, [far] * 150, REST)
    speed = np.abs(np.diff(np.array([REST, *out])[:, ELBOW])) / DT
    assert speed[0] <= 1.0 + 1e-9  # the ramp's start, though the elbow may do 20 rad/s
    assert speed.max() <= 6.0 + 1e-9  # the ramp's end
    # the limit grows with time since the first command: at 1.5 s it is 1 + 5 * 0.5 = 3.5 rad/s
    assert f.velocity_limit(1.5)[ELBOW] == pytest.approx(3.5)
    assert f.velocity_limit(10.0)[ELBOW] == pytest.approx(6.0)
    assert out[-1][ELBOW] == far[ELBOW]  # it gets there, exactly


def test_speeding_up_is_limited_by_the_acceleration_limit_and_never_overshoots() -> None:
    f = CommandFilter(H1, DT)
    target = REST.copy()
    target[ARMS] += 0.8
    target = H1.clamp(target)
    out = drive(f, [target] * 120, REST, t0=5.0)
    q = np.array([REST, *out])[:, ARMS]
    v = np.diff(q, axis=0) / DT
    assert H1.acceleration is not None
    speeding = np.abs(v[1:]) > np.abs(v[:-1])
    dv = np.abs(np.diff(v, axis=0))
    assert np.all(dv[speeding] <= H1.acceleration[ARMS][np.nonzero(speeding)[1]] * DT + 1e-9)
    # the command never passes the target, and ends on it
    assert np.all(q <= target[ARMS] + 1e-12)
    assert np.array_equal(out[-1], target)


def test_a_command_within_the_limits_passes_bit_for_bit() -> None:
    f = CommandFilter(H1, DT)
    t = np.arange(60) * DT
    targets = []
    for tk in t:
        q = REST.copy()
        q[ELBOW] += 0.1 * np.sin(tk)  # 0.1 rad/s at most, well within every limit
        targets.append(q)
    out = drive(f, targets, targets[0])
    for q, target in zip(out, targets, strict=True):
        assert np.array_equal(q, target)
    assert f.action is FilterAction.PASSED and f.limited == 0


def test_targets_outside_the_joint_ranges_are_clamped() -> None:
    f = CommandFilter(H1, DT)
    target = REST.copy()
    target[GROUPS["right_hand"].slice] = 5.0  # fingers: no speed limit in the filter, range yes
    out = f.apply(Command(target), REST, 0.0)
    assert np.array_equal(out.q[GROUPS["right_hand"].slice], H1.upper[GROUPS["right_hand"].slice])
    assert f.action is FilterAction.LIMITED


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_targets_are_rejected_and_become_a_hold_of_the_measured_pose(bad: float) -> None:
    f = CommandFilter(H1, DT)
    measured = REST + 0.01
    target = REST.copy()
    target[ELBOW] = bad
    out = f.apply(Command(target, source="pick_can"), measured, 0.0)
    assert out.hold and out.source == "pick_can"
    assert np.array_equal(out.q, measured)
    assert f.action is FilterAction.REJECTED and f.rejections == 1


def test_a_vector_of_the_wrong_length_is_rejected() -> None:
    f = CommandFilter(H1, DT)
    out = f.apply(Command(np.zeros(5)), REST, 0.0)
    assert out.hold and np.array_equal(out.q, REST) and f.rejections == 1


def test_a_hold_passes_unchanged_and_the_next_command_ramps_again_from_the_measured_pose() -> None:
    f = CommandFilter(H1, DT)
    far = REST.copy()
    far[ELBOW] -= 2.0
    drive(f, [far] * 200, REST)  # the ramp is over: 6 rad/s allowed
    assert f.velocity_limit(200 * DT)[ELBOW] == pytest.approx(6.0)
    # a hold outside the joint range (a measured pose may be, a little) is not even clamped
    onset = REST.copy()
    onset[ELBOW] = H1.upper[ELBOW] + 0.001
    hold = Command(onset, hold=True, source="safety")
    assert f.apply(hold, onset, 7.0) is hold
    assert f.action is FilterAction.PASSED
    # resuming: starts at the (new) measured pose, at the ramp's 1 rad/s
    measured = REST.copy()
    out = f.apply(Command(far, source="pick_can"), measured, 7.1)
    assert abs(out.q[ELBOW] - measured[ELBOW]) <= 1.0 * DT + 1e-9
    assert np.all(np.abs(out.q - measured) <= 1.0 * DT + 1e-9)
