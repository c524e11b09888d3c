"""`rhino-bt tick --sim`: both demos end to end in MuJoCo with the leader human, and videos."""

from __future__ import annotations

from pathlib import Path

import pytest

from rhino_bt.cli import main
from rhino_bt.dsl import load_script
from rhino_bt.eval.rig import SimOptions, run_sim

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = ROOT / "scenarios" / "scripts"


@pytest.mark.parametrize("demo", ["dining_demo.yaml", "office_demo.yaml"])
def test_sim_demo_runs_end_to_end_and_its_skills_match_expect(demo: str) -> None:
    # the scripted experts, every skill done through the physics, on the script's intentions (the
    # learned intention model is --sim's default; its demos: tests/test_learned_intention_plays_the_demos.py)
    script = load_script(SCRIPTS / demo)
    summary = run_sim(script, options=SimOptions(intention="oracle"))
    assert script.expect is not None and script.expect.skills is not None
    assert summary.skills_started == list(script.expect.skills)
    assert summary.check(script.expect) == []  # results, final state and refusals too
    assert summary.paused_ticks > 0  # the scripted hand really came inside the safety distance


def test_sim_demo_passes_with_the_reach_stand_ins() -> None:
    script = load_script(SCRIPTS / "dining_demo.yaml")
    summary = run_sim(script, options=SimOptions(policies="standin", intention="oracle"))
    assert script.expect is not None
    assert summary.check(script.expect) == []  # the same skills on the clock, nothing grasped


def test_tick_sim_without_arguments_runs_the_dining_demo(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tick", "--sim", "--seconds", "8", "--quiet"]) == 0
    assert main(["tick", "--sim", "--seconds", "8"]) == 0
    out = capsys.readouterr().out
    assert "scenario dining" in out and "pick_can" in out


def test_sim_video_is_an_mp4_with_one_frame_per_tick(tmp_path: Path) -> None:
    import cv2

    video = tmp_path / "run.mp4"
    script = load_script(SCRIPTS / "dining_demo.yaml")
    summary = run_sim(script, seconds=3.0, options=SimOptions(video=video))
    capture = cv2.VideoCapture(str(video))
    assert capture.isOpened()
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == summary.ticks == 91
    assert capture.get(cv2.CAP_PROP_FPS) == pytest.approx(30.0)
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(frame)
    assert len(frames) == 91
    for frame in frames:
        assert frame.shape == (284, 640, 3)  # two 320 x 240 views side by side, a 44 px text band
    assert frames[-1][:240].std() > 10  # a rendered scene, not a blank frame


def test_sim_options_go_with_sim_only(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tick", str(SCRIPTS / "dining_demo.yaml"), "--dry", "--video", "x.mp4"]) == 2
    assert "go with --sim" in capsys.readouterr().err


def test_viewer_without_a_display_is_a_clear_error(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["tick", "--sim", "--viewer", "--seconds", "1"]) == 2
    assert "needs a display" in capsys.readouterr().err


def test_sim_with_experts_runs_the_tree_on_the_scripted_experts() -> None:
    script = load_script(SCRIPTS / "dining_demo.yaml")
    summary = run_sim(script, seconds=39.0, options=SimOptions(policies="experts", intention="oracle"))
    # pick_can (an expert) is interrupted by waving and undone by place_can (an expert); then the
    # plate goes round: picked from the table, handed to the human (its `take`), handed back
    assert summary.skills_started[:6] == [
        "pick_can",
        "place_can",
        "wave",
        "pick_plate_from_table",
        "handover_plate",
        "get_plate_from_human",
    ]
    pick, undo = [run for run in summary.runs if run.role.counts_as_skill][:2]
    assert (pick.skill, pick.result and pick.result.value) == ("pick_can", "interrupted")
    assert (undo.skill, undo.role.value) == ("place_can", "reverse")
    results = {run.skill: run.result and run.result.value for run in summary.runs}
    assert results["handover_plate"] == "success"  # the human took the plate held out
    assert results["get_plate_from_human"] == "success"  # and handed it back, held by the rim
    assert summary.final["left"] == "plate"


def _demo_check(demo: str, layout: int, person: int, perturb: int = 0) -> int:
    return main(
        [
            "tick", str(SCRIPTS / demo), "--sim", "--layout", str(layout), "--person", str(person),
            "--perturb", str(perturb), "--intention", "oracle", "--check", "--quiet",
        ]
    )


@pytest.mark.parametrize(
    ("demo", "layout", "person", "perturb"),
    [
        ("dining_demo.yaml", 1, 2, 1),
        ("office_demo.yaml", 1, 2, 1),
        ("dining_demo.yaml", 2, 1, 2),
        ("office_demo.yaml", 2, 1, 2),
    ],
)
def test_demo_passes_its_check_under_perturbations(demo: str, layout: int, person: int, perturb: int) -> None:
    # the whole demo, every skill done by the scripted experts through the physics, under a
    # perturbation seed (object and robot start poses, the human's timing and style, contacts):
    # a machine whose rounding happens to suit one trajectory cannot pass these by luck. Office
    # (1, 2) is the run whose human shakes hands with the hand that holds the book.
    assert _demo_check(demo, layout, person, perturb) == 0  # 1: the expect block failed


_GRID = [
    (demo, layout, person)
    for demo in ("dining_demo.yaml", "office_demo.yaml")
    for layout in (0, 1, 2)
    for person in (0, 1, 2)
]


@pytest.mark.slow
@pytest.mark.parametrize(("demo", "layout", "person"), _GRID)
def test_demo_passes_its_check_for_3_layouts_and_3_people(demo: str, layout: int, person: int) -> None:
    # the acceptance grid of the experts (about 20 s a run on 2 cores; -m slow)
    assert _demo_check(demo, layout, person) == 0


def test_the_tick_log_says_each_experts_phase_and_progress(tmp_path: Path) -> None:
    log_path = tmp_path / "run.jsonl"
    script = load_script(SCRIPTS / "dining_demo.yaml")
    run_sim(script, seconds=5.0, log_path=log_path, options=SimOptions(policies="experts", intention="oracle"))
    from rhino_bt.runtime.log import read_log

    records = read_log(log_path)
    picking = [r for r in records if r["skill"] == "pick_can"]
    phases = [r["phase"] for r in picking]
    # pick_can raises the right hand (straight up first when the swing would pass the can),
    # rises over the table, goes above the can, then waving interrupts it: place_can, its
    # reverse, takes over
    assert phases[0] in ("raise_right", "raise_behind_right", "detour_up_right") and "above" in phases
    assert all(0.0 <= r["progress"] <= 1.0 for r in picking)
    assert [r["progress"] for r in picking] == sorted(r["progress"] for r in picking)  # never goes back
    idle = [r for r in records if r["skill"] == "idle"]
    assert idle and all(r["progress"] is None for r in idle)  # idle never ends: no progress
    assert idle[0]["phase"] == "rest"
