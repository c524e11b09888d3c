"""``rhino-bt record skills`` and ``rhino-bt dataset check``: the same seeds give the same bytes,
an interrupted recording resumes, and the check finds what is wrong with a dataset."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import require_opengl

from rhino_bt.cli import main
from rhino_bt.datasets.format import MANIFEST, Manifest, open_episode
from rhino_bt.record.skills import DONE_FRAMES

RIGHT_FINGERS = slice(18, 22)
"""The right hand's index, middle, ring and pinky in the recorded state (the profile's order)."""
ARGS = ["record", "skills", "--scenario", "dining", "--skill", "pick_can", "--episodes", "3", "--seed", "4",
        "--interrupt-share", "0.5"]


def _record(out: Path, *extra: str) -> int:
    require_opengl()
    return main([*ARGS, "--out", str(out), *extra])


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("skills") / "a"
    assert _record(out) == 0
    return out


def _copy(recorded: Path, tmp_path: Path) -> Path:
    out = tmp_path / "copy"
    shutil.copytree(recorded, out)
    return out


def test_a_recording_lists_every_episode_with_its_outcome_and_the_interruptions_reverse(recorded: Path) -> None:
    manifest = Manifest.load(recorded)
    paths = [f.path for f in manifest.files]
    forward = [p for p in paths if p.startswith("episodes/pick_can/")]
    assert len(forward) == 3  # one file per episode
    reverses = [f for f in manifest.files if f.skill == "place_can"]
    interrupted = [f for f in manifest.files if f.outcome == "interrupted"]
    assert len(reverses) == len(interrupted) >= 1  # seed 4 interrupts at least one of three
    for f in manifest.files:
        with open_episode(recorded / f.path) as episode:
            meta = episode.meta
            assert meta.frames == f.frames > 0
            assert episode.shape("observation.images.head") == (f.frames, 120, 160, 3)
            label = episode["success"].astype(bool)
            if meta.outcome == "success":
                assert label[-DONE_FRAMES:].all()  # the done state, held after the end: the check holds
            if meta.outcome == "success" and f.skill == "pick_can":
                first = int(np.argmax(label))
                assert first > 0  # not at the start, the can on the table
                fingers = episode["observation.state"][first, RIGHT_FINGERS]
                assert fingers.mean() > 0.8  # closed on the can (open 0, closed 1.6 rad), not arriving
            elif meta.outcome != "success":
                assert not label.any()
            assert meta.person < 50 and meta.layout < 1000  # training seeds only
        if f.skill == "place_can":
            assert meta.reverse_of == "pick_can"
    assert manifest.command["purpose"] == "training"


def test_the_same_recording_twice_gives_the_same_bytes(recorded: Path, tmp_path: Path) -> None:
    again = tmp_path / "b"
    assert _record(again) == 0
    assert (again / MANIFEST).read_bytes() == (recorded / MANIFEST).read_bytes()  # every file's sha256 within


def test_a_recording_resumes_where_it_stopped(recorded: Path, tmp_path: Path) -> None:
    out = _copy(recorded, tmp_path)
    manifest = Manifest.load(out)
    lost = out / manifest.files[-1].path
    lost.unlink()
    assert _record(out) == 0
    assert lost.is_file()
    assert (out / MANIFEST).read_bytes() == (recorded / MANIFEST).read_bytes()


def test_resuming_with_other_arguments_is_refused(
    recorded: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = _copy(recorded, tmp_path)
    assert _record(out, "--depth") == 2
    assert "other arguments (depth: False then, True now)" in capsys.readouterr().err


def test_check_passes_a_sound_dataset_and_its_replays_reproduce_their_outcomes(
    recorded: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["dataset", "check", str(recorded), "--replays", "2"]) == 0
    out = capsys.readouterr().out
    assert "0 problems" in out
    assert "replays: 2 of 2 reproduce their recorded outcome" in out


def test_check_finds_a_changed_a_missing_and_an_unlisted_file(
    recorded: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = _copy(recorded, tmp_path)
    files = Manifest.load(out).files
    with open(out / files[0].path, "r+b") as f:
        f.seek(-10, 2)
        f.write(b"0123456789")
    (out / files[1].path).unlink()
    shutil.copy(out / files[2].path, out / "episodes" / "pick_can" / "stray.h5")
    assert main(["dataset", "check", str(out), "--replays", "0"]) == 1
    report = capsys.readouterr().out
    assert f"{files[0].path}: sha256 differs" in report
    assert f"{files[1].path}: listed but missing" in report
    assert "episodes/pick_can/stray.h5: an episode file the manifest does not list" in report


def test_check_refuses_a_training_set_with_evaluation_seeds(
    recorded: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = _copy(recorded, tmp_path)
    raw = json.loads((out / MANIFEST).read_text())
    raw["files"][0]["person"] = 57  # a held-out person, listed as training data
    raw["files"][0]["split"] = "test"
    (out / MANIFEST).write_text(json.dumps(raw))
    assert main(["dataset", "check", str(out), "--replays", "0"]) == 1
    assert "person 57: evaluation seeds" in capsys.readouterr().out


def test_info_says_what_the_dataset_holds(recorded: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["dataset", "info", str(recorded)]) == 0
    out = capsys.readouterr().out
    assert "skills of dining" in out
    assert "pick_can" in out and "place_can" in out
    assert "observation.images.head (120, 160, 3)" in out
