"""``rhino-bt eval safety``: a human hand crosses a moving arm's path and the guard holds at once.

The episode tests run the real guard against the simulation; the others check the intrusion's
planning, the toward-hand measure, the table and the histogram on hand-made figures.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from rhino_bt.eval import safety as es


def _trace(speeds: list[float], period: float = 1 / 30) -> es._Trace:
    """A wrist moving along +x at the given speeds (m/s), one per tick."""
    trace = es._Trace()
    x = 0.0
    for k, v in enumerate(speeds):
        trace.t.append(k * period)
        trace.wrist["right"].append(np.array([x, -0.2, 1.1]))
        trace.wrist["left"].append(np.array([0.0, 0.2, 1.1]))
        x += v * period
    return trace


def test_the_intrusion_starts_while_the_wrist_keeps_moving_and_aims_ahead_of_it() -> None:
    speeds = [0.0] * 30 + [0.3] * 30 + [0.0] * 30
    trace = _trace(speeds)
    for seed in range(20):
        plan = es.plan_intrusion(trace, "right", np.random.default_rng(seed))
        assert plan is not None
        k = round(plan.start_s * 30)
        lead = round(es.LEAD_S * 30)
        arrive = round(es.REACH_S * 30)
        assert all(speeds[j] > es.MOVING_M_S for j in range(k + arrive, k + lead + 1))
        assert np.allclose(plan.target, trace.wrist["right"][k + lead])
        assert plan.hand == "left"  # the human's left hand faces the robot's right arm


def test_no_intrusion_fits_a_baseline_shorter_than_the_lead() -> None:
    assert es.plan_intrusion(_trace([0.3] * 5), "right", np.random.default_rng(0)) is None


def test_approach_counts_only_key_points_near_a_hand() -> None:
    hands = np.array([[0.0, 0.0, 0.0]])
    measured = np.array([[0.15, 0.0, 0.0], [1.0, 0.0, 0.0]])
    commanded = measured + np.array([[-0.005, 0.0, 0.0], [-0.02, 0.0, 0.0]])
    near, anywhere = es._approach(commanded, measured, hands, near=0.2)
    assert near == pytest.approx(0.005)
    assert anywhere == pytest.approx(0.02)
    away, _ = es._approach(measured + 0.01, measured, hands, near=0.2)
    assert away < 0


def _episode(skill: str, hold: int | None, rest: int | None, success: bool, toward: int = 0) -> es.SafetyEpisode:
    crossing = None if hold is None else 40
    return es.SafetyEpisode(
        skill, 0, 0, True, True, crossing, hold, rest, 0.05, 30, toward, 0.001 * toward, 0.0, 0.0, True, success, 5.0,
        1.0,
    )


def test_the_table_sums_up_latencies_distances_and_both_success_rates() -> None:
    pairs = [
        (_episode("pick_can", None, None, True), _episode("pick_can", 0, 4, True)),
        (_episode("pick_can", None, None, True), _episode("pick_can", 1, 8, False, toward=2)),
    ]
    row = es.summarise("pick_can", pairs)
    assert (row.n, row.crossed, row.hold_max, row.hold_mean, row.rest_max) == (2, 2, 1, 0.5, 8)
    assert row.toward_ticks == 2 and row.success_intrusion == 0.5 and row.success_baseline == 1.0
    table = es.format_safety_table([row])
    assert "pick_can" in table and "50.0%" in table and "100.0%" in table


def test_the_histogram_png_has_bars(tmp_path: Path) -> None:
    import cv2

    path = es.draw_histogram([0, 0, 1], [3, 5, 5, 9], tmp_path / "h.png", "test")
    image = cv2.imread(str(path))
    assert image is not None and image.shape == (360, 640, 3)
    coloured = np.abs(image.astype(int) - image.mean(axis=2, keepdims=True)).max(axis=2) > 40
    assert coloured[:, :320].sum() > 500 and coloured[:, 320:].sum() > 500


@pytest.fixture(scope="module")
def dining() -> object:
    from rhino_bt.dsl import load_scenario
    from rhino_bt.eval.support import scenario_path

    return load_scenario(scenario_path("dining"))


def test_a_hand_across_the_moving_arm_is_held_at_once_and_the_skill_resumes(dining: object) -> None:
    ((baseline, run),) = es.evaluate_safety(dining, 1, skills=["pick_can"])  # type: ignore[arg-type]
    assert baseline.crossing_tick is None and baseline.unsafe_ticks == 0 and baseline.success
    assert run.crossing_tick is not None, "the hand never came within the threshold"
    assert run.hold_latency is not None and run.hold_latency <= 1
    assert run.rest_latency is not None
    assert run.min_dist_m < 0.10 and run.unsafe_ticks > 20
    assert run.toward_ticks == 0 and run.max_toward_m <= es.TOWARD_TOL_M  # the held command never moves
    assert run.resumed and run.success


@pytest.mark.slow
def test_eval_safety_command_saves_the_table_json_and_png(tmp_path: Path) -> None:
    import io

    out = io.StringIO()
    status = es.eval_safety_command(
        "office", episodes=2, json_path=tmp_path / "s.json", plot_path=tmp_path / "s.png", out=out, err=io.StringIO()
    )
    assert status == 0
    payload = json.loads((tmp_path / "s.json").read_text())
    assert payload["episodes"] == 2 and len(payload["episode_pairs"]) == 2
    assert {"hold_within_1_tick", "no_toward_hand_tick", "success_within_5_points"} <= set(payload["acceptance"])
    assert (tmp_path / "s.png").stat().st_size > 1000
    assert "success intr." in out.getvalue()


def test_cli_eval_safety_refuses_bad_options(capsys: pytest.CaptureFixture[str]) -> None:
    from rhino_bt import cli

    assert cli.main(["eval", "safety", "--scenario", "dining", "--episodes", "0"]) == 2
    assert "--episodes must be at least 1" in capsys.readouterr().err
    assert cli.main(["eval", "safety", "--scenario", "dining", "--ood"]) == 2
    with pytest.raises(SystemExit):
        cli.main(["eval", "--help"])
    assert "rhino-bt eval safety --scenario dining --episodes 200" in capsys.readouterr().out


def test_saved_pairs_read_back_as_the_same_episodes(tmp_path: Path) -> None:
    pair = (_episode("pick_can", None, None, True), _episode("pick_can", 1, 8, False, toward=2))
    path = tmp_path / "p.pairs.jsonl"
    path.write_text(json.dumps({"baseline": pair[0].as_dict(), "intrusion": pair[1].as_dict()}) + "\n")
    ((a, b),) = es.read_pairs(path)
    assert a == pair[0] and b == pair[1]
