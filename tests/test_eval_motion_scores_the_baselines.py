"""``rhino-bt eval motion``: held-out people are recorded once into a cache and scored; every row
(Real, Zero velocity, Ours, the baselines beside it) gets its FID, JPE, Diversity and MModality
on the same windows, beside the paper's figures, in the JSON; a missing baseline is a row left out
with a note; zero velocity's JPE is that of holding the last frame; a second run reuses the
recording and gives the same figures; a missing encoder says the command that trains it; a
training recording is scored on its validation split, with a note."""

from __future__ import annotations

import contextlib
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from rhino_bt.cli import main
from rhino_bt.eval.motion import MODEL_FILES, PAPER_MOTION_TABLE, parse_models, scored_ends
from rhino_bt.eval.motion_metrics import HandPoints
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.learn.motion_encoder import EncoderTrainingConfig, train_motion_encoder
from rhino_bt.learn.motion_frames import MotionFrames
from rhino_bt.learn.motions import MotionTrainingConfig, train_motions
from rhino_bt.robots.h1 import PROFILES

torch.set_num_threads(1)

DINING = resolve_scenario("dining")
TINY = {"dim_model": 16, "n_heads": 2, "n_layers": 1, "dim_feedforward": 32, "diffusion_steps": 20,
        "sampling_steps": 5}
ONE_EPOCH = MotionTrainingConfig(epochs=1, batch_size=32, stride=8, warmup_steps=2)
SAMPLES = 40


@dataclass(frozen=True)
class Run:
    """The first ``eval motion --people 50-50`` of the module, in its own working directory."""

    root: Path
    models: Path
    training_data: Path
    stdout: str
    document: dict[str, Any]

    @property
    def cache(self) -> Path:
        return self.root / "runs" / "motions_heldout_dining_50"

    def argv(self, *extra: str) -> list[str]:
        return ["eval", "motion", "--scenario", "dining", "--people", "50-50", "--samples", str(SAMPLES),
                "--model", f"full={self.models / MODEL_FILES['full']}", *extra]


def _in(root: Path, argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with pytest.MonkeyPatch.context() as patch, contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        patch.chdir(root)
        status = main(argv)
    return status, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """Tiny models trained a step on two waves and two handshakes, the encoder beside them, no
    ``w/o diffusion`` file; then the command on held-out person 50 (one episode of each motion)."""
    root = tmp_path_factory.mktemp("eval_motion")
    data = root / "training"
    assert main(["record", "motions", "--scenario", "dining", "--skill", "wave", "--skill", "shake_hands",
                 "--episodes", "2", "--seed", "0", "--out", str(data)]) == 0
    models = root / "models"
    quiet: dict[str, Any] = {"threads": 1, "stream": io.StringIO()}
    train_motions(DINING, data, models / MODEL_FILES["full"], training=ONE_EPOCH, config_changes=TINY, **quiet)
    train_motions(DINING, data, models / MODEL_FILES["no_human"], variant="no_human", training=ONE_EPOCH,
                  config_changes=TINY, **quiet)
    train_motion_encoder(DINING, data, models / "motion_encoder.safetensors",
                         training=EncoderTrainingConfig(epochs=1, batch_size=64, warmup_steps=2),
                         config_changes={"hidden": 16, "latent_dim": 8}, **quiet)
    partial = Run(root, models, data, "", {})
    status, stdout, _ = _in(root, partial.argv())
    assert status == 0
    document = json.loads((root / "runs" / "eval_motion_dining.json").read_text(encoding="utf-8"))
    return Run(root, models, data, stdout, document)


def test_held_out_people_are_recorded_and_every_row_is_scored_beside_the_papers_figures(run: Run) -> None:
    doc = run.document
    assert doc["scenario"] == "dining" and doc["people"] == [50]
    manifest = json.loads((run.cache / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["command"]["purpose"] == "evaluation" and manifest["command"]["people"] == [50]
    assert {f["split"] for f in manifest["files"]} == {"test"} and len(manifest["files"]) == 6  # one of each motion
    assert list(doc["rows"]) == ["Real", "Zero velocity", "Ours", "w/o human motion"]
    real, held, ours, no_human = (doc["rows"][k] for k in doc["rows"])
    assert real["fid"] is None and real["jpe_mm"] is None and real["mmodality"] is None and real["diversity"] > 0
    for row in (held, ours, no_human):
        assert row["fid"] > 0 and row["jpe_mm"] > 0 and row["diversity"] > 0 and 0 <= row["accuracy"] <= 1
    assert held["mmodality"] is None  # deterministic: one clip per window
    assert ours["mmodality"] > 0 and no_human["mmodality"] > 0  # sampling models: 20 clips a window differ
    assert ours["file"] == str(run.models / "motion.safetensors")
    assert doc["windows"]["scored"] == SAMPLES and doc["windows"]["mmodality"] == 30
    assert doc["paper"]["Ours"] == dict(PAPER_MOTION_TABLE["Ours"])
    table = run.stdout.splitlines()
    ours_line = next(line for line in table if line.startswith("Ours"))
    assert f"{ours['fid']:.2f}" in ours_line and "10.67" in ours_line and "48.79" in ours_line
    assert any(line.startswith("Zero velocity") and "43.22" in line for line in table)


def test_a_missing_baseline_is_a_row_left_out_with_a_note(run: Run) -> None:
    assert "w/o diffusion" not in run.document["rows"]
    notes = [line for line in run.stdout.splitlines() if line.startswith("note: w/o diffusion")]
    assert len(notes) == 1 and "motion_no_diffusion.safetensors is not there" in notes[0]
    assert "--variant no_diffusion" in notes[0]


def test_zero_velocitys_jpe_is_that_of_holding_the_last_frame_on_the_scored_windows(run: Run) -> None:
    frames = MotionFrames.load(run.cache, DINING, PROFILES["h1"], ("test",))
    ends = scored_ends(frames.ends, SAMPLES)
    assert len(ends) == SAMPLES and ends[0] == frames.ends[0] and ends[-1] == frames.ends[-1]
    past, future = frames.window_frames(ends)
    held = np.repeat(frames.robot[past[:, -1]][:, None], 10, axis=1)
    hands = HandPoints(frames.inputs.joints)
    expected = hands.jpe_mm(held, frames.robot[future])
    assert run.document["rows"]["Zero velocity"]["jpe_mm"] == pytest.approx(expected, rel=1e-9)
    assert expected != pytest.approx(hands.jpe_mm(frames.robot[past[:, -10:]], frames.robot[future]))


def test_a_second_run_reuses_the_recording_and_gives_the_same_figures(run: Run) -> None:
    episodes = sorted(run.cache.rglob("*.h5"))
    stamps = [p.stat().st_mtime_ns for p in episodes]
    json_path = run.root / "again.json"
    status, _, _ = _in(run.root, run.argv("--json", str(json_path)))
    assert status == 0
    assert [p.stat().st_mtime_ns for p in sorted(run.cache.rglob("*.h5"))] == stamps  # nothing recorded again
    again = json.loads(json_path.read_text(encoding="utf-8"))

    def figures(doc: dict[str, Any]) -> dict[str, Any]:
        return {name: {k: v for k, v in row.items() if k != "seconds"} for name, row in doc["rows"].items()}

    assert figures(again) == figures(run.document)


def test_a_missing_encoder_says_the_command_that_trains_it(run: Run) -> None:
    status, _, err = _in(run.root, ["eval", "motion", "--scenario", "dining", "--data", str(run.cache),
                                    "--model", f"full={run.models / 'motion.safetensors'}",
                                    "--encoder", str(run.root / "nowhere.safetensors")])
    assert status == 2
    assert "no motion encoder there" in err and "rhino-bt train motion-encoder --scenario dining" in err
    status, _, err = _in(run.root, ["eval", "motion", "--scenario", "dining"])
    assert status == 2 and "give --people LIST" in err
    status, _, err = _in(run.root, ["eval", "motion", "--scenario", "dining", "--people", "50"])  # people 0..49
    assert status == 2 and "held-out people only" in err


def test_a_training_recording_is_scored_on_its_validation_split_with_a_note(run: Run) -> None:
    json_path = run.root / "validation.json"
    status, out, _ = _in(run.root, ["eval", "motion", "--scenario", "dining", "--data", str(run.training_data),
                                    "--model", f"full={run.models / 'motion.safetensors'}", "--samples", "10",
                                    "--json", str(json_path)])
    assert status == 0 and "scoring its validation split" in out
    doc = json.loads(json_path.read_text(encoding="utf-8"))
    assert doc["people"] == [46] and doc["windows"]["episodes"] == 1  # the one validation episode


def test_models_are_named_by_their_option_or_their_file() -> None:
    assert parse_models(["full=a/m.safetensors", "ours=b.safetensors", "x/motion_no_human.safetensors",
                         "exp=c.safetensors", "d/other.safetensors"]) == {
        "full": Path("b.safetensors"), "no_human": Path("x/motion_no_human.safetensors"),
        "exp": Path("c.safetensors"), "other": Path("d/other.safetensors")}
    assert parse_models([Path("runs/a=b/motion.safetensors")]) == {"full": Path("runs/a=b/motion.safetensors")}
