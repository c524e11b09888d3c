"""``rhino-bt eval motion``: the interactive-motion model and the paper's baselines, by FID, JPE,
Diversity and MModality.

**The windows.** The held-out episodes of a motions recording (``rhino-bt record motions --eval``:
people 50 and above, layouts 1000 and above; ``eval motion --people`` records them first), cut
into windows as the model is trained on (:mod:`rhino_bt.learn.motion_frames`): the real 30
frames of the person and of the robot up to a frame, and the robot's real 10 frames after it.
Every row predicts the 10 frames from the same history; ``samples`` windows evenly spaced over
the recording are scored (neighbouring windows are nearly the same), and
:data:`MMODALITY_WINDOWS` of those, evenly spaced, for MModality.

**The rows**, as in the paper's motion table:

- *Real*: the real future clips (Diversity alone: their FID and JPE are 0 by definition);
- *Zero velocity*: the last history frame held
  (:func:`~rhino_bt.policies.diffusion.modeling.zero_velocity`);
- *Ours*: the scenario's motion model (the checkpoint its motion skills' ``diffusion`` policies
  name), one DDIM-30 sample with classifier-free guidance per window, seeded;
- *w/o diffusion*, *w/o human motion*: the baselines beside it (:data:`MODEL_FILES`: trained by
  ``rhino-bt train motions --variant no_diffusion`` and ``--variant no_human``); a file that is
  not there is a row left out, with a note;
- any other model ``--model NAME=FILE`` names (``--model full=FILE`` replaces Ours, and the
  baselines and the encoder are then looked for beside it).

**The metrics** (:mod:`rhino_bt.eval.motion_metrics`): FID between the latents of the real and
the generated clips, JPE of the wrists and fingers through the H1's kinematics, Diversity of the
generated clips, and MModality (:data:`MMODALITY_SAMPLES` samples per window) for the models
that sample (diffusion). The latents are the evaluation's motion encoder's
(:mod:`rhino_bt.eval.motion_encoder`, ``motion_encoder.safetensors`` beside the motion model
or ``--encoder``); the gesture it recognises in each clip gives one more column, the share of
clips recognised as the gesture of their episode (the real clips' is the encoder's own
held-out accuracy).

**Against the paper** (:data:`PAPER_MOTION_TABLE`, printed beside ours): FID and Diversity are
distances in an encoder's latent space, and the paper's encoder is not ours (its training was
not released), so those figures compare only in their order and ratios; JPE is in mm of the
same kind of points on the same robot, but of another recording.

The sampling runs on one torch thread, in batches (:data:`SAMPLE_BATCH`), seeded
(:data:`SAMPLE_SEED`): the same command on the same files gives the same figures.

The windows are read by the caller (``rhino-bt eval motion`` reads them with
:class:`~rhino_bt.learn.motion_frames.MotionFrames`, which sits above this package); what this
module needs of them is :class:`MotionWindows`.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, TextIO

import numpy as np
import torch

from rhino_bt.checkpoint import CheckpointError
from rhino_bt.datasets.format import Manifest
from rhino_bt.errors import RhinoError
from rhino_bt.eval.motion_encoder import LoadedMotionEncoder, encode, load_motion_encoder
from rhino_bt.eval.motion_metrics import (
    MMODALITY_SAMPLES,
    HandPoints,
    diversity,
    frechet_distance,
    multimodality,
)
from rhino_bt.eval.support import progress_bar
from rhino_bt.policies.base import checkpoint_path
from rhino_bt.policies.diffusion.modeling import MotionBatch, MotionNormalisation, zero_velocity
from rhino_bt.policies.diffusion.storage import LoadedMotionModel, MotionInputs, human_dim, load_motion_model
from rhino_bt.scenario import Scenario, SkillKind

PAPER_MOTION_TABLE: Mapping[str, Mapping[str, float | None]] = {
    "Real": {"fid": None, "jpe_mm": None, "diversity": 3.74, "mmodality": None},
    "Zero velocity": {"fid": 43.22, "jpe_mm": 84.82, "diversity": 2.85, "mmodality": None},
    "Ours": {"fid": 10.67, "jpe_mm": 48.79, "diversity": 3.68, "mmodality": 0.02},
    "w/o diffusion": {"fid": 38.50, "jpe_mm": 142.85, "diversity": 2.91, "mmodality": None},
    "w/o human motion": {"fid": 17.34, "jpe_mm": 60.52, "diversity": 3.59, "mmodality": 0.06},
}
"""The RHINO paper's motion table (its rows and figures; None where the paper gives none)."""
MODEL_FILES: Mapping[str, str] = {
    "full": "motion.safetensors",
    "no_diffusion": "motion_no_diffusion.safetensors",
    "no_human": "motion_no_human.safetensors",
}
"""The files of the paper's model and baselines, beside each other (``train motions --variant``)."""
ROW_NAMES: Mapping[str, str] = {"full": "Ours", "no_diffusion": "w/o diffusion", "no_human": "w/o human motion"}
"""The table's row of each ``--variant``."""
REAL, ZERO_VELOCITY = "Real", "Zero velocity"
"""The rows that need no model."""
ENCODER_FILE = "motion_encoder.safetensors"
"""The encoder's file beside the motion model."""
SAMPLES = 500
"""Windows scored by default (evenly spaced over the recording's)."""
MMODALITY_WINDOWS = 30
"""Windows of those MModality samples :data:`MMODALITY_SAMPLES` clips each for."""
SAMPLE_BATCH = 128
"""Generated clips per sampling pass."""
SAMPLE_SEED = 0
"""The seed of the sampling noise and of the metrics' random pairs."""
EPISODES_HINT = "rhino-bt record motions --scenario S --episodes 10 --eval --people 50-59 --out DIR"
"""The command that records a held-out set (for the errors' hints)."""


class MotionWindows(Protocol):
    """What the evaluation reads of a recording's windows (a
    :class:`~rhino_bt.learn.motion_frames.MotionFrames` is one)."""

    inputs: MotionInputs
    history: int
    horizon: int
    ends: np.ndarray
    paths: tuple[str, ...]

    def window(self, ends: np.ndarray, normalisation: MotionNormalisation) -> MotionBatch:
        """The windows ending at ``ends`` in raw values (the human frames not perceived at the
        normalisation's mean)."""
        ...


@dataclass(frozen=True)
class MotionRow:
    """One row of the table.

    Args:
        name: the row (``Ours``).
        path: the model's file (None for Real and Zero velocity).
        fid: FID against the real clips (None for Real).
        jpe_mm: JPE in mm (None for Real).
        diversity: Diversity of its clips.
        mmodality: MModality (None for a row that does not sample).
        accuracy: the share of its clips the encoder recognises as their episode's gesture.
        seconds: the time its clips took to make and score.
    """

    name: str
    path: Path | None
    fid: float | None
    jpe_mm: float | None
    diversity: float
    mmodality: float | None
    accuracy: float
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (the file as a string)."""
        return {"fid": self.fid, "jpe_mm": self.jpe_mm, "diversity": self.diversity, "mmodality": self.mmodality,
                "accuracy": self.accuracy, "file": None if self.path is None else str(self.path),
                "seconds": self.seconds}


def parse_models(values: Sequence[str | Path]) -> dict[str, Path]:
    """The models ``--model`` names: ``NAME=FILE`` or ``FILE``.

    ``full`` (or ``ours``), ``no_diffusion`` and ``no_human`` replace the default file of that
    row; a FILE alone is named by its file name (``motion_no_human.safetensors`` is
    ``no_human``, another stem names a row of its own).

    Args:
        values: the option's values.

    Returns:
        Name -> file, in the given order.

    Raises:
        rhino_bt.errors.RhinoError: for an empty name or file.
    """
    stems = {name.removesuffix(".safetensors"): key for key, name in MODEL_FILES.items()}
    out: dict[str, Path] = {}
    for value in values:
        text = str(value)
        name, equals, file = text.partition("=")
        if not equals or "/" in name:
            name, equals, file = "", "", text
        if equals and not (name and file):
            raise RhinoError(f"eval motion --model {text}: give NAME=FILE or FILE")
        path = Path(file)
        if not name:
            stem = path.name.removesuffix(".safetensors")
            name = stems.get(stem, stem)
        out["full" if name == "ours" else name] = path
    return out


def scenario_motion_model(scenario: Scenario) -> Path | None:
    """The motion model the scenario's motion skills name (their policies' ``checkpoint``).

    Args:
        scenario: the scenario.

    Returns:
        The first motion skill's checkpoint path (every motion skill shares one model), or None
        when no motion skill names one.
    """
    for skill in scenario.skills.values():
        if skill.kind is SkillKind.MOTION:
            path = checkpoint_path(scenario, skill)
            if path is not None:
                return path
    return None


def model_files(scenario: Scenario, overrides: Mapping[str, Path]) -> tuple[dict[str, Path], list[str]]:
    """The rows' model files that are there, and a note for each that is not.

    Args:
        scenario: the scenario (its motion skills name Ours's file, unless ``full`` is given).
        overrides: :func:`parse_models`' names and files.

    Returns:
        Row name -> file (Ours, w/o diffusion, w/o human motion, then the others given) and
        the notes.

    Raises:
        rhino_bt.errors.RhinoError: when neither the scenario nor ``--model full=FILE`` names a
            motion model.
    """
    main = overrides.get("full") or scenario_motion_model(scenario)
    if main is None:
        raise RhinoError(f"{scenario.source}: no motion skill names a checkpoint; give --model full=FILE")
    beside = main.parent
    wanted = {"full": main, **{k: overrides.get(k, beside / MODEL_FILES[k]) for k in ("no_diffusion", "no_human")},
              **{k: v for k, v in overrides.items() if k not in MODEL_FILES}}
    found: dict[str, Path] = {}
    notes: list[str] = []
    for key, path in wanted.items():
        row = ROW_NAMES.get(key, key)
        if path.is_file():
            found[row] = path
        else:
            variant = f" --variant {key}" if key in ("no_diffusion", "no_human") else ""
            notes.append(f"{row}: {path} is not there, the row is left out (train it: rhino-bt train motions "
                         f"--scenario {scenario.id} --data DIR --out {path}{variant})")
    return found, notes


def encoder_file(scenario: Scenario, overrides: Mapping[str, Path], encoder: Path | None) -> Path:
    """Where the encoder is: ``--encoder``, else :data:`ENCODER_FILE` beside Ours's file.

    Args:
        scenario: the scenario.
        overrides: :func:`parse_models`' names and files.
        encoder: ``--encoder``, or None.

    Returns:
        The path (not checked).

    Raises:
        rhino_bt.errors.RhinoError: when no motion model locates it and none is given.
    """
    if encoder is not None:
        return encoder
    main = overrides.get("full") or scenario_motion_model(scenario)
    if main is None:
        raise RhinoError(f"{scenario.source}: no motion skill names a checkpoint to find the encoder beside; "
                         "give --encoder FILE")
    return main.parent / ENCODER_FILE


def load_encoder(path: Path, scenario: Scenario) -> LoadedMotionEncoder:
    """The evaluation's encoder, or an error that says how to train it.

    Args:
        path: the file.
        scenario: the scenario (for the hint).

    Returns:
        The encoder.

    Raises:
        rhino_bt.errors.RhinoError: for a missing or broken file.
    """
    if not path.is_file():
        raise RhinoError(f"{path}: no motion encoder there (FID, Diversity and MModality are measured on its "
                         f"latents); train it: rhino-bt train motion-encoder --scenario {scenario.id} --data DIR "
                         f"--out {path} (DIR: its motions recording), or give --encoder FILE")
    return load_motion_encoder(path)


def scored_ends(ends: np.ndarray, samples: int) -> np.ndarray:
    """``samples`` of the windows, evenly spaced (all of them when there are fewer).

    Args:
        ends: every window's end.
        samples: how many to keep (at least 1).

    Returns:
        The kept ends, in order.
    """
    ends = np.asarray(ends, np.int64)
    if samples >= len(ends):
        return ends
    kept: np.ndarray = ends[np.unique(np.linspace(0, len(ends) - 1, max(samples, 1)).round().astype(np.int64))]
    return kept


def _fits(inputs: MotionInputs, frames: MotionWindows) -> list[str]:
    out = []
    if inputs.joints != frames.inputs.joints:
        out.append("other joints than the recording's")
    if inputs.classes != frames.inputs.classes:
        out.append(f"other classes than the recording's scenario ({', '.join(frames.inputs.classes)})")
    return out


def generate(loaded: LoadedMotionModel, frames: MotionWindows, ends: np.ndarray, generator: torch.Generator, *,
             repeats: int = 1, progress: Callable[[int], None] | None = None) -> np.ndarray:
    """A model's clips for windows: ``repeats`` samples of each, in batches.

    Args:
        loaded: the model.
        frames: the windows.
        ends: the windows' ends.
        generator: the sampling noise's source (a diffusion model's).
        repeats: samples per window (next to each other in the result).
        progress: called with the number of clips each batch made, after it, or None.

    Returns:
        (len(ends) * repeats, horizon, robot_dim) float32 joints.
    """
    per_batch = max(1, SAMPLE_BATCH // repeats)
    out = []
    for start in range(0, len(ends), per_batch):
        chunk = np.repeat(ends[start:start + per_batch], repeats)
        batch = frames.window(chunk, loaded.normalisation)
        human = batch.human if loaded.config.use_human else None
        out.append(loaded.model.sample(human, batch.robot, batch.occupancy, batch.intention, generator).numpy())
        if progress is not None:
            progress(len(chunk))
    return np.concatenate(out).astype(np.float32)


@dataclass(frozen=True)
class _Real:
    """The real clips of the scored windows, with what every row is compared with."""

    batch: MotionBatch
    latents: np.ndarray
    points: np.ndarray


def _row(name: str, path: Path | None, clips: np.ndarray, real: _Real, encoder: LoadedMotionEncoder,
         hands: HandPoints, started: float, mmodality: float | None = None) -> MotionRow:
    latents, recognised = encode(encoder.model, clips)
    labels = real.batch.intention.numpy()
    return MotionRow(name, path, frechet_distance(real.latents, latents),
                     hands.jpe_of_points(hands.points(clips), real.points),
                     diversity(latents, seed=SAMPLE_SEED), mmodality, float((recognised == labels).mean()),
                     time.monotonic() - started)


def evaluate_motion(frames: MotionWindows, models: Mapping[str, LoadedMotionModel], encoder: LoadedMotionEncoder,
                    *, samples: int = SAMPLES, mmodality_windows: int = MMODALITY_WINDOWS,
                    hands: HandPoints | None = None, stream: TextIO | None = None) -> list[MotionRow]:
    """Score every row on the same windows (module docstring).

    Args:
        frames: the windows.
        models: row name -> model (each fitting the recording's joints, classes and frames).
        encoder: the evaluation's encoder.
        samples: windows scored.
        mmodality_windows: windows of those MModality is measured on.
        hands: the JPE points (default: the H1's, for the recording's joints).
        stream: where the progress bar goes (default stderr).

    Returns:
        Real, Zero velocity, then the models' rows in the given order.

    Raises:
        rhino_bt.errors.RhinoError: for a model or encoder that does not fit the recording, or
            fewer than 2 windows.
    """
    stream = stream or sys.stderr
    misfits = [f"{encoder.path}: {m}" for m in _fits(encoder.inputs, frames)]
    if encoder.config.horizon != frames.horizon:
        misfits.append(f"{encoder.path}: clips of {encoder.config.horizon} frames, the windows' {frames.horizon}")
    for name, loaded in models.items():
        misfits += [f"{name} ({loaded.path}): {m}" for m in _fits(loaded.inputs, frames)]
        if (loaded.config.history, loaded.config.horizon) != (frames.history, frames.horizon):
            misfits.append(f"{name} ({loaded.path}): {loaded.config.history} frames in and {loaded.config.horizon} "
                           f"out, the windows' {frames.history} and {frames.horizon}")
    if misfits:
        raise RhinoError("these do not fit the recording's windows:\n  " + "\n  ".join(misfits))
    ends = scored_ends(frames.ends, samples)
    if len(ends) < 2:
        raise RhinoError(f"{len(ends)} window to score: record more held-out episodes ({EPISODES_HINT})")
    modal = scored_ends(ends, mmodality_windows)
    hands = hands or HandPoints(frames.inputs.joints)
    started = time.monotonic()
    identity = MotionNormalisation.identity(human_dim(frames.inputs.occupancy_dim), len(frames.inputs.joints))
    batch = frames.window(ends, identity)  # the real clips and histories (the human frames are the models')
    future = batch.future.numpy()
    real_latents, real_recognised = encode(encoder.model, future)
    real = _Real(batch, real_latents, hands.points(future))
    rows = [MotionRow(REAL, None, None, None, diversity(real_latents, seed=SAMPLE_SEED), None,
                      float((real_recognised == batch.intention.numpy()).mean()), time.monotonic() - started)]
    started = time.monotonic()
    held = zero_velocity(batch.robot, frames.horizon).numpy()
    rows.append(_row(ZERO_VELOCITY, None, held, real, encoder, hands, started))
    total = sum(len(ends) + (len(modal) * MMODALITY_SAMPLES if m.config.use_diffusion else 0) for m in models.values())
    made = [0]
    with progress_bar(total, "motion eval", "clip", stream) as bar:
        for name, loaded in models.items():
            started = time.monotonic()

            def advance(count: int, label: str = name) -> None:
                made[0] += count
                bar(made[0], total, label)

            generator = torch.Generator().manual_seed(SAMPLE_SEED)
            clips = generate(loaded, frames, ends, generator, progress=advance)
            mmodality = None
            if loaded.config.use_diffusion:
                many = generate(loaded, frames, modal, torch.Generator().manual_seed(SAMPLE_SEED + 1),
                                repeats=MMODALITY_SAMPLES, progress=advance)
                latents = encode(encoder.model, many)[0].reshape(len(modal), MMODALITY_SAMPLES, -1)
                mmodality = multimodality(latents, seed=SAMPLE_SEED)
            rows.append(_row(name, loaded.path, clips, real, encoder, hands, started, mmodality))
    return rows


def _cell(value: float | None, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def print_table(rows: Sequence[MotionRow], out: TextIO) -> None:
    """The rows beside the paper's figures (:data:`PAPER_MOTION_TABLE`).

    Args:
        rows: the rows.
        out: where the table goes.
    """
    print(f"{'':<18} {'FID':>7} {'paper':>7} {'JPE mm':>8} {'paper':>7} {'Div':>6} {'paper':>6} {'MMod':>6} "
          f"{'paper':>6} {'gesture':>8}", file=out)
    for row in rows:
        paper = PAPER_MOTION_TABLE.get(row.name, {})
        print(f"{row.name:<18} {_cell(row.fid):>7} {_cell(paper.get('fid')):>7} {_cell(row.jpe_mm):>8} "
              f"{_cell(paper.get('jpe_mm')):>7} {_cell(row.diversity):>6} {_cell(paper.get('diversity')):>6} "
              f"{_cell(row.mmodality, 3):>6} {_cell(paper.get('mmodality')):>6} {row.accuracy:8.3f}", file=out)


def recording_people(data: Path, frames: MotionWindows) -> list[int]:
    """The people of the episodes the windows come from (their manifest entries').

    Args:
        data: the recording.
        frames: its windows.

    Returns:
        The people's seeds, sorted.
    """
    used = set(frames.paths)
    return sorted({f.person for f in Manifest.load(data).files if f.path in used})


def evaluation_splits(data: Path) -> tuple[tuple[str, ...], str | None]:
    """Which splits of a recording ``eval motion --data`` scores: the held-out ``test`` episodes,
    else (a training recording) its ``validation`` split, with a note saying so.

    Args:
        data: the recording.

    Returns:
        The splits and the note (None for a held-out recording).

    Raises:
        rhino_bt.errors.RhinoError: for a recording with neither.
    """
    splits = {f.split for f in Manifest.load(data).files if f.outcome == "success"}
    if "test" in splits:
        return ("test",), None
    if "validation" in splits:
        return ("validation",), (f"{data}: no held-out episodes (people 50 and above); scoring its validation split "
                                 "(people 45-49, layouts 900-999) instead")
    raise RhinoError(f"{data}: no held-out or validation episode to score; record a held-out set ({EPISODES_HINT})")


def eval_motion_command(
    scenario: Scenario,
    frames: MotionWindows,
    *,
    data: Path,
    what: str,
    models: Sequence[str | Path] = (),
    encoder: Path | None = None,
    samples: int = SAMPLES,
    json_path: Path | None = None,
    notes: Sequence[str] = (),
    out: TextIO | None = None,
    stream: TextIO | None = None,
) -> dict[str, Any]:
    """``rhino-bt eval motion`` (module docstring): prints the table and saves the JSON.

    Args:
        scenario: the scenario.
        frames: the windows of ``data`` to score.
        data: the recording (its manifest names the people).
        what: how the windows are described in the table's title.
        models: ``--model`` values (:func:`parse_models`).
        encoder: ``--encoder``; None: beside Ours's file.
        samples: windows scored.
        json_path: where the JSON goes (default ``runs/eval_motion_<scenario>.json``).
        notes: lines printed under the table and kept in the JSON (the split read, ...).
        out: where the table goes (stdout).
        stream: where the progress bar goes (stderr).

    Returns:
        The JSON document.

    Raises:
        rhino_bt.errors.RhinoError: for a missing encoder (with the command that trains it), a
            broken model file, or a model that does not fit the recording.
    """
    torch.set_num_threads(1)
    out = out or sys.stdout
    overrides = parse_models(models)
    files, missing = model_files(scenario, overrides)
    loaded_encoder = load_encoder(encoder_file(scenario, overrides, encoder), scenario)
    loaded: dict[str, LoadedMotionModel] = {}
    for name, path in files.items():
        try:
            loaded[name] = load_motion_model(path)
        except CheckpointError as exc:
            raise RhinoError(str(exc)) from exc
    rows = evaluate_motion(frames, loaded, loaded_encoder, samples=samples, stream=stream)
    scored = len(scored_ends(frames.ends, samples))
    modal = len(scored_ends(scored_ends(frames.ends, samples), MMODALITY_WINDOWS))
    accuracy = loaded_encoder.training.get("history", [{}])[-1].get("val_accuracy")
    print(f"{scenario.id}: interactive motion on {what}: {scored} of {len(frames.ends)} windows "
          f"({len(frames.paths)} episodes); MModality on {modal} windows x {MMODALITY_SAMPLES} samples", file=out)
    print(f"encoder: {loaded_encoder.path}" + ("" if accuracy is None else
                                               f" (validation gesture accuracy {accuracy:.3f})"), file=out)
    print_table(rows, out)
    every = [*notes, *missing, "FID and Diversity are distances in our encoder's latents, the paper's in its own: "
             "compare their order and ratios, not the figures; gesture = the share of clips the encoder "
             "recognises as their episode's gesture"]
    for note in every:
        print(f"note: {note}", file=out)
    document: dict[str, Any] = {
        "scenario": scenario.id,
        "people": recording_people(data, frames),
        "data": what,
        "windows": {"scored": scored, "of": len(frames.ends), "episodes": len(frames.paths),
                    "mmodality": modal, "mmodality_samples": MMODALITY_SAMPLES},
        "encoder": str(loaded_encoder.path),
        "rows": {r.name: r.to_dict() for r in rows},
        "paper": {k: dict(v) for k, v in PAPER_MOTION_TABLE.items()},
        "notes": every,
        "seed": SAMPLE_SEED,
        "threads": 1,
        "torch": torch.__version__,
    }
    json_path = json_path or Path("runs") / f"eval_motion_{scenario.id}.json"
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")
    print(f"saved: {json_path}", file=out)
    return document
