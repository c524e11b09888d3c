"""The safety supervisor (docs/safety.md): FK key points of the measured joints, the human's hand
points, the minimum distance and its pair, hysteresis, perception timeout, non-finite input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import Harness

from rhino_bt.compile import compile_tree
from rhino_bt.dsl import load_scenario
from rhino_bt.intent.debouncer import IntentReading
from rhino_bt.nodes.blackboard import TickClock
from rhino_bt.nodes.safety import SafetyMonitor, nearest_pair
from rhino_bt.policies.standin import DryPolicies
from rhino_bt.robots.h1 import H1, KEY_POINT_NAMES
from rhino_bt.scenario import SafetyParams
from rhino_bt.signals import HUMAN_POINT_NAMES, HumanObservation, Observation, RobotState

ROOT = Path(__file__).resolve().parent.parent
PARAMS = SafetyParams(threshold_m=0.10, resume_margin_m=0.02, resume_frames=5, perception_timeout_frames=3)
ROBOT = np.zeros((14, 3))


def hands_at(distance: float) -> np.ndarray:
    """Ten hand points, the nearest ``distance`` from robot point 0 (the others far away)."""
    hands = np.full((10, 3), 5.0)
    hands[3] = [distance, 0.0, 0.0]
    return hands


def test_hand_point_names_match_the_simulated_perceptions_sites() -> None:
    from rhino_bt.sim.perception import HAND_POINT_SITES

    assert tuple(f"human_{name}" for name in HUMAN_POINT_NAMES) == HAND_POINT_SITES  # the same order
    assert HUMAN_POINT_NAMES[0] == "left_wrist" and HUMAN_POINT_NAMES[-1] == "right_pinky_tip"
    assert H1.key_point_names == KEY_POINT_NAMES and len(KEY_POINT_NAMES) == 14


def test_nearest_pair_is_the_brute_force_minimum() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        robot, human = rng.normal(size=(14, 3)), rng.normal(size=(10, 3))
        d, (i, j) = nearest_pair(robot, human)
        brute = np.linalg.norm(robot[:, None] - human[None], axis=2)
        assert d == pytest.approx(brute.min()) and brute[i, j] == pytest.approx(d)


def test_unsafe_below_threshold_and_safe_only_after_resume_frames_beyond_the_margin() -> None:
    m = SafetyMonitor(PARAMS)
    assert not m.update(ROBOT, hands_at(0.3)).unsafe
    report = m.update(ROBOT, hands_at(0.09))
    assert report.unsafe and report.pair == (0, 3) and report.min_dist_m == pytest.approx(0.09)
    # between the threshold and threshold + margin: still unsafe, however long
    for _ in range(20):
        assert m.update(ROBOT, hands_at(0.11)).unsafe
    # beyond the margin: unsafe for resume_frames - 1 ticks, safe on the resume_frames-th
    verdicts = [m.update(ROBOT, hands_at(0.13)).unsafe for _ in range(PARAMS.resume_frames)]
    assert verdicts == [True] * (PARAMS.resume_frames - 1) + [False]


def test_a_close_tick_during_the_recovery_starts_the_count_again() -> None:
    m = SafetyMonitor(PARAMS)
    m.update(ROBOT, hands_at(0.05))
    for _ in range(3):
        m.update(ROBOT, hands_at(0.2))
    assert m.update(ROBOT, hands_at(0.05)).unsafe
    verdicts = [m.update(ROBOT, hands_at(0.2)).unsafe for _ in range(PARAMS.resume_frames)]
    assert verdicts[-1] is False and all(verdicts[:-1])


def test_no_observation_for_timeout_frames_is_unsafe() -> None:
    m = SafetyMonitor(PARAMS)
    verdicts = [m.update(None, None) for _ in range(PARAMS.perception_timeout_frames)]
    assert [v.unsafe for v in verdicts] == [False] * (PARAMS.perception_timeout_frames - 1) + [True]
    assert verdicts[-1].missing_frames == PARAMS.perception_timeout_frames and verdicts[-1].min_dist_m is None


def test_non_finite_hand_points_count_as_no_observation() -> None:
    m = SafetyMonitor(PARAMS)
    bad = hands_at(0.5)
    bad[7] = np.nan  # a NaN far from the robot must not hide a hand: fail safe
    verdicts = [m.update(ROBOT, bad).unsafe for _ in range(PARAMS.perception_timeout_frames)]
    assert verdicts[-1] and not verdicts[0]


def test_non_finite_robot_key_points_are_unsafe_at_once() -> None:
    m = SafetyMonitor(PARAMS)
    robot = ROBOT.copy()
    robot[2] = np.inf
    assert m.update(robot, hands_at(0.5)).unsafe


def test_the_guard_uses_forward_kinematics_of_the_measured_joints() -> None:
    from rhino_bt.robots.kinematics import H1Kinematics

    scenario = load_scenario(ROOT / "scenarios" / "dining.yaml")
    kinematics = H1Kinematics()
    tree = compile_tree(scenario, DryPolicies(H1), key_points=kinematics.key_points)
    q = H1.idle_pose({})
    q[H1.arm_group("right").slice] = [-0.6, -0.2, 0.1, 0.8, 0.0]
    points = kinematics.key_points(q)
    hands = np.full((10, 3), 3.0)
    hands[6] = points[9] + [0.0, 0.0, 0.06]  # 6 cm above the right elbow
    # the backend reports no key points: only the kinematics can have found the pair
    observation = Observation(0.0, RobotState(q, np.zeros_like(q), None), HumanObservation(hands))
    tree.tick(TickClock(0, 0.0, 0.0), observation, IntentReading("idle", "idle", 0, -1, 1.0))
    report = tree.safety
    assert report.unsafe and report.pair == (9, 6) and report.min_dist_m == pytest.approx(0.06)
    assert KEY_POINT_NAMES[9] == "right_kp_elbow" and HUMAN_POINT_NAMES[6] == "right_thumb_tip"


def test_the_tick_log_names_the_nearest_pair_and_the_minimum_distance(harness: Harness) -> None:
    from test_rules import BASE

    r = harness.run(BASE, "  - {t: 1.0, hand_near_s: 0.5}\n", duration_s=2)
    near = r.at(40)
    # the dry stand-in human puts its left wrist 5 cm from the robot's last right-arm point
    assert near["unsafe"] and near["min_dist_m"] == pytest.approx(0.05, abs=1e-4)
    assert near["nearest_pair"] == ["right_kp_forearm_third", "left_wrist"]
    assert r.at(10)["nearest_pair"][1].startswith(("left_", "right_"))


def test_bench_times_the_supervisor_alone() -> None:
    from rhino_bt.bench import TARGET_SUPERVISOR_US, supervisor_samples_ns

    samples = supervisor_samples_ns(300)
    assert len(samples) == 300 and min(samples) > 0
    # a sanity bound far above the 50 µs target: the machine may be loaded, the code must not be slow
    assert float(np.median(samples)) / 1000.0 < 20 * TARGET_SUPERVISOR_US
