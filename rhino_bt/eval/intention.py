"""``rhino-bt eval intention``: how well the learned intention models recognise people's intentions.

The frames come from an intention recording: simulated people the command records first
(``--people``, through ``rhino-bt record intention``: seeds 50 and above are the evaluation's,
never used in training; each shows every intention of the scenario in random chains), or a
recording's split (``--data DIR --split validation``). Every model is scored on every frame:

- the average precision of each class, one against the rest, on the softmax probabilities of
  the window that ends at the frame (the paper's metric), and their mean (mAP);
- the confusion matrix of the arg-max, drawn as a PNG;
- the per-tick cost of the learned source in the loop's own form (one frame in, the cached
  history, the probabilities out; 1 torch thread), median and 99th percentile.

The models are the scenario's (``intention_model:``) and, where they are beside it, the paper's
ablation without the human details (``intention_no_details.safetensors``) and the one-frame MLP
baseline (``intention_last_frame.safetensors``), in one table; ``--model`` names others.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import torch

from rhino_bt.checkpoint import CheckpointError
from rhino_bt.errors import RhinoError
from rhino_bt.eval.metrics import confusion, mean_ap, per_class_ap
from rhino_bt.eval.plots import draw_confusion
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.intent.learned import LearnedIntentionSource
from rhino_bt.intent.model.configuration import InputLayout
from rhino_bt.intent.model.frames import IntentionFrames
from rhino_bt.intent.model.predict import predict_windows
from rhino_bt.intent.model.storage import LoadedModel, load_model
from rhino_bt.scenario import Scenario
from rhino_bt.signals import NO_IMAGES, HumanObservation, Observation, RobotState
from rhino_bt.sim.perception import features_of_vector

VARIANT_FILES = ("intention.safetensors", "intention_no_details.safetensors", "intention_last_frame.safetensors")
"""The files beside the scenario's model that are scored with it, in the table's order."""
LATENCY_FRAMES = 2000
"""Ticks timed per model."""


@dataclass(frozen=True)
class ModelScore:
    """One model's figures.

    Args:
        name: its row name (the variant, or the file's stem).
        path: its file.
        map: the mean of the classes' APs.
        per_class: each class's AP (NaN for a class no frame shows).
        per_person: the mAP of each person's frames.
        confusion: the (C, C) counts.
        latency_ms: the per-tick cost (median, p99).
    """

    name: str
    path: Path
    map: float
    per_class: dict[str, float]
    per_person: dict[int, float]
    confusion: np.ndarray
    latency_ms: dict[str, float]


def default_models(scenario: Scenario) -> list[Path]:
    """The scenario's model and the variants beside it (:data:`VARIANT_FILES`) that exist.

    Raises:
        RhinoError: when the scenario names no intention model.
    """
    if scenario.intention_model is None:
        raise RhinoError(f"{scenario.source}: the scenario names no intention_model; give --model FILE")
    main = scenario.resolve(scenario.intention_model.checkpoint)
    siblings = [main.parent / name for name in VARIANT_FILES[1:]]
    return [main] + [p for p in siblings if p.is_file() and p != main]


def tick_latency(loaded: LoadedModel, frames: IntentionFrames, n: int = LATENCY_FRAMES) -> dict[str, float]:
    """The learned source's per-tick cost (ms) over the first ``n`` frames, played as observations."""
    source = LearnedIntentionSource(loaded, threads=1)
    layout = loaded.config.layout
    robot = RobotState(q=np.zeros(1), dq=np.zeros(1))
    times = []
    for k in range(min(n, len(frames))):
        human = None
        if frames.valid[k]:
            human = HumanObservation(np.zeros((10, 3)), features_of_vector(frames.features[k], layout.objects))
        obs = Observation(t=k / 30.0, robot=robot, human=human, images=NO_IMAGES)
        occupancy = {v: layout.values[j][int(frames.occupancy[k, j])] for j, v in enumerate(layout.variables)}
        start = time.perf_counter()
        source.probabilities(k / 30.0, obs, occupancy)
        times.append(time.perf_counter() - start)
    ms = np.array(times) * 1e3
    return {"median": float(np.median(ms)), "p99": float(np.percentile(ms, 99)), "ticks": len(ms)}


def score_model(name: str, loaded: LoadedModel, frames: IntentionFrames) -> ModelScore:
    """Score one model on every frame of ``frames`` (module docstring)."""
    body, details = (torch.as_tensor(a) for a in frames.inputs(loaded.norm))
    ends = np.arange(len(frames))
    probs = predict_windows(loaded.model, frames, body, details, ends)
    classes = loaded.config.layout.classes
    ap = per_class_ap(probs, frames.label, len(classes))
    per_person = {}
    for person in sorted(set(frames.people.tolist())):
        mine = frames.people == person
        per_person[int(person)] = mean_ap(per_class_ap(probs[mine], frames.label[mine], len(classes)))
    matrix = confusion(probs.argmax(1), frames.label, len(classes))
    return ModelScore(name, loaded.path, mean_ap(ap), {c: float(a) for c, a in zip(classes, ap, strict=True)},
                      per_person, matrix, tick_latency(loaded, frames))


def _row_name(path: Path) -> str:
    stem = path.name.removesuffix(".safetensors")
    return {"intention": "ours", "intention_no_details": "w/o human details",
            "intention_last_frame": "last frame MLP"}.get(stem, stem)


def eval_intention_command(
    scenario_name: str,
    *,
    data: Path,
    splits: Sequence[str] = ("validation",),
    what: str | None = None,
    models: Sequence[Path] | None = None,
    json_path: Path | None = None,
    plot_path: Path | None = None,
    out: TextIO | None = None,
) -> dict[str, Any]:
    """``rhino-bt eval intention`` (module docstring): prints the tables, saves the JSON and the PNG.

    Args:
        scenario_name: the scenario (a name of scenarios/ or a file).
        data: an intention recording (``rhino-bt eval intention --people`` records one first).
        splits: which of its splits are scored.
        what: how the frames are described in the tables (default: the directory and splits).
        models: the model files (default :func:`default_models`).
        json_path: where the JSON goes (default ``runs/eval_intention_<scenario>.json``).
        plot_path: the confusion matrix PNG (default beside the JSON).
        out: where the tables go (stdout).

    Returns:
        The JSON document.

    Raises:
        RhinoError: for a model that cannot be loaded for this scenario, or a recording of
            another scenario layout.
    """
    out = out or sys.stdout
    scenario = resolve_scenario(scenario_name)
    layout = InputLayout.of(scenario)
    paths = list(models) if models else default_models(scenario)
    loaded: list[LoadedModel] = []
    for path in paths:
        try:
            loaded.append(load_model(path, layout))
        except CheckpointError as exc:
            raise RhinoError(str(exc)) from exc
    frames = IntentionFrames.load(data, splits)
    what = what or f"{data} ({'/'.join(splits)})"
    if frames.layout.differences(layout):
        raise RhinoError(f"{data}: recorded for another layout of {scenario.id}: "
                         + "; ".join(frames.layout.differences(layout)))
    scores = [score_model(_row_name(m.path), m, frames) for m in loaded]
    _print_tables(scenario, scores, frames, what, out)
    json_path = json_path or Path("runs") / f"eval_intention_{scenario.id}.json"
    plot_path = plot_path or json_path.with_name(json_path.stem + "_confusion.png")
    json_path.parent.mkdir(parents=True, exist_ok=True)
    plot_path.parent.mkdir(parents=True, exist_ok=True)
    main = scores[0]
    draw_confusion(main.confusion, layout.classes, plot_path,
                   f"{scenario.id}: {main.name} ({main.path.name}) on {what}: mAP {main.map:.3f}")
    document: dict[str, Any] = {
        "scenario": scenario.id,
        "people": sorted(set(int(p) for p in frames.people.tolist())),
        "data": what,
        "frames": len(frames),
        "map": main.map,
        "per_class": main.per_class,
        "latency_ms": main.latency_ms,
        "models": {s.name: {"file": str(s.path), "map": s.map, "per_class": s.per_class,
                            "per_person": {str(k): v for k, v in s.per_person.items()},
                            "latency_ms": s.latency_ms, "confusion": s.confusion.tolist()} for s in scores},
        "classes": list(layout.classes),
        "confusion_png": str(plot_path),
        "threads": 1,
        "torch": torch.__version__,
    }
    json_path.write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")
    print(f"saved: {json_path}, {plot_path}", file=out)
    return document


def span(people: Sequence[int]) -> str:
    """People seeds in short: ``50-59`` for a run of them, else ``50,52``."""
    ordered = sorted(people)
    if ordered == list(range(ordered[0], ordered[-1] + 1)) and len(ordered) > 2:
        return f"{ordered[0]}-{ordered[-1]}"
    return ",".join(map(str, ordered))


def _print_tables(scenario: Scenario, scores: Sequence[ModelScore], frames: IntentionFrames, what: str,
                  out: TextIO) -> None:
    print(f"{scenario.id}: intention recognition on {what}: {len(frames)} frames", file=out)
    print(f"{'model':<20} {'mAP':>6} {'tick median ms':>15} {'tick p99 ms':>12}", file=out)
    for s in scores:
        print(f"{s.name:<20} {s.map:6.3f} {s.latency_ms['median']:15.2f} {s.latency_ms['p99']:12.2f}", file=out)
    counts = np.bincount(frames.label, minlength=len(scenario.intentions))
    header = "".join(f" {s.name[:12]:>12}" for s in scores)
    print(f"\n{'class':<28} {'frames':>7}{header}", file=out)
    for c, name in enumerate(scenario.intentions):
        cells = "".join(f" {s.per_class[name]:12.3f}" for s in scores)
        print(f"{name:<28} {counts[c]:7d}{cells}", file=out)
    people = sorted(scores[0].per_person)
    print(f"\n{'person':<28} {'frames':>7}{header}", file=out)
    for p in people:
        cells = "".join(f" {s.per_person[p]:12.3f}" for s in scores)
        print(f"{p:<28} {int((frames.people == p).sum()):7d}{cells}", file=out)
