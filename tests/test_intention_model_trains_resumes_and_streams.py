"""The intention model end to end on a small recording: ``rhino-bt train intention`` writes a
checkpoint that says what it is, goes on from its last epoch, refuses another configuration in the
same place; the learned source in the loop's streaming form gives the probabilities of the
training windows; the checkpoint's layout is checked against the scenario."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from rhino_bt import dsl
from rhino_bt.checkpoint import CheckpointError, load_checkpoint
from rhino_bt.cli import main
from rhino_bt.intent.learned import LearnedIntentionSource
from rhino_bt.intent.model.configuration import InputLayout
from rhino_bt.intent.model.frames import IntentionFrames
from rhino_bt.intent.model.predict import predict_windows
from rhino_bt.intent.model.storage import load_model
from rhino_bt.learn.run import curve_path, resume_path
from rhino_bt.signals import NO_IMAGES, HumanObservation, Observation, RobotState
from rhino_bt.sim.perception import features_of_vector

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One minute of two training people (3, 4) and of a validation person (45)."""
    out = tmp_path_factory.mktemp("intention") / "data"
    assert main(["record", "intention", "--scenario", "dining", "--people", "3,4,45", "--minutes", "1",
                 "--out", str(out)]) == 0
    return out


def _train(recording: Path, out: Path, *extra: str) -> int:
    return main(["train", "intention", "--data", str(recording), "--out", str(out), "--stride", "40",
                 "--batch-size", "64", "--threads", "1", *extra])


def test_training_writes_a_checkpoint_its_curve_and_goes_on_after_a_stop(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "m.safetensors"
    assert _train(recording, out, "--epochs", "2", "--max-minutes", "0") == 0  # stops after epoch 1
    first = load_checkpoint(resume_path(out), "intention-training").document("history")
    assert [h["epoch"] for h in first] == [1]
    assert out.is_file() and curve_path(out).is_file()
    assert _train(recording, out, "--epochs", "2") == 0  # goes on: epoch 2 only
    history = load_checkpoint(resume_path(out), "intention-training").document("history")
    assert [h["epoch"] for h in history] == [1, 2]
    assert history[0] == first[0]
    loaded = load_model(out)
    assert loaded.training["variant"] == "full"
    assert loaded.config.layout.classes[0] == "idle"
    assert 0.0 <= max(h["val_map"] for h in history) <= 1.0
    # another configuration into the same file is refused, naming what differs
    assert _train(recording, out, "--epochs", "3") == 2
    assert "another training" in capsys.readouterr().err
    # and so is another recording: a finished run is not taken for a run on new data
    other = tmp_path / "other"
    assert main(["record", "intention", "--scenario", "dining", "--people", "3,45", "--minutes", "1", "--seed", "9",
                 "--out", str(other)]) == 0
    assert _train(other, out, "--epochs", "2") == 2
    assert "another data" in capsys.readouterr().err


def test_the_streaming_source_gives_the_windows_probabilities(recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "m.safetensors"
    assert _train(recording, out, "--epochs", "1") == 0
    loaded = load_model(out)
    frames = IntentionFrames.load(recording, ("train",))
    n = 80  # more than the 30-frame history, from the file's first frame
    body, details = (torch.as_tensor(a) for a in frames.inputs(loaded.norm))
    windows = predict_windows(loaded.model, frames, body, details, np.arange(n))
    source = LearnedIntentionSource(loaded, threads=1)
    layout = loaded.config.layout
    robot = RobotState(q=np.zeros(1), dq=np.zeros(1))
    for k in range(n):
        human = (HumanObservation(np.zeros((10, 3)), features_of_vector(frames.features[k], layout.objects))
                 if frames.valid[k] else None)
        occupancy = {v: layout.values[j][int(frames.occupancy[k, j])] for j, v in enumerate(layout.variables)}
        streamed = source.probabilities(k / 30, Observation(k / 30, robot, human, NO_IMAGES), occupancy)
        np.testing.assert_allclose(streamed, windows[k], atol=2e-5)


def test_a_model_of_another_scenario_layout_is_refused(recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "m.safetensors"
    assert _train(recording, out, "--variant", "last_frame", "--epochs", "1") == 0
    office = InputLayout.of(dsl.load(str(SCENARIOS / "office.yaml")))
    with pytest.raises(CheckpointError, match="another scenario layout"):
        load_model(out, office)


def test_a_missing_or_broken_intention_model_is_an_error_at_its_scenario_line(tmp_path: Path) -> None:
    text = (SCENARIOS / "dining.yaml").read_text()
    for name, body in (("missing", None), ("broken", b"not a checkpoint at all")):
        scenario_file = tmp_path / f"{name}.yaml"
        model = tmp_path / f"{name}.safetensors"
        if body is not None:
            model.write_bytes(body)
        lines = [f"intention_model: {{checkpoint: {model.name}}}" if line.startswith("intention_model:") else line
                 for line in text.splitlines()]
        scenario_file.write_text("\n".join(lines) + "\n")
        script = tmp_path / f"{name}_script.yaml"
        script.write_text(f"scenario: {scenario_file.name}\nduration_s: 1\ntimeline: []\n")
        line = next(i for i, text_line in enumerate(lines, 1) if text_line.startswith("intention_model:"))
        code = main(["tick", str(script), "--sim", "--intention", "learned", "--quiet"])
        assert code == 2
        from rhino_bt.intent.source import intention_source

        with pytest.raises(Exception) as caught:
            intention_source("learned", dsl.load_script(str(script)))
        assert f"{scenario_file}:{line}:" in str(caught.value)


def test_the_dsl_names_the_intention_model_and_checks_its_keys(tmp_path: Path) -> None:
    scenario = dsl.load(str(SCENARIOS / "dining.yaml"))
    assert scenario.intention_model is not None
    assert scenario.resolve(scenario.intention_model.checkpoint).name == "intention.safetensors"
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenario: bad\nintention_model: {chekpoint: m.safetensors}\n")
    with pytest.raises(Exception) as caught:
        dsl.load(str(bad))
    assert "chekpoint" in str(caught.value) and "bad.yaml:2:" in str(caught.value)


def test_the_training_record_says_how_it_was_made(recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "m.safetensors"
    assert _train(recording, out, "--epochs", "1", "--variant", "no_details") == 0
    training = load_model(out).training
    assert training["variant"] == "no_details"
    assert training["data_command"]["what"] == "intention"
    assert json.dumps(training)  # plain JSON, no pickle anywhere
