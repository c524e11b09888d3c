"""Videos of the interactive motions: the person, the expert's reaction and the generated one, side by side.

For each motion of a scenario, one held-out episode (a layout from 1000, a person from 50) is
played twice from the same seeds: once with the scripted expert, once with the motion diffusion
model (in lockstep with the simulated clock, as in any simulated run). The person's gesture is the
same in both, so one MP4 per motion shows, left to right:

- the person as the robot's head camera sees them (in the expert's run);
- the expert's reaction, from the room's overview camera;
- the generated reaction, from the same camera.

A caption band says the motion, the time and what each column is. The shorter run's last frame
is held until the longer one ends. Rendering needs OpenGL (``MUJOCO_GL=egl`` headless).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

import cv2
import numpy as np

from rhino_bt.datasets.format import TRAIN_LAYOUTS_BELOW, TRAIN_PEOPLE_BELOW
from rhino_bt.errors import RhinoError
from rhino_bt.eval.episode import gesture_shown, run_skill, start_motion
from rhino_bt.eval.rig import build_rig
from rhino_bt.eval.support import resolve_scenario
from rhino_bt.policies.base import Policy
from rhino_bt.runtime.loop import TickFrame
from rhino_bt.scenario import Scenario, motion_intentions
from rhino_bt.sim.video import SideBySideRenderer

GESTURE_S = 5.0
"""How long the person shows the gesture in a video (s)."""
VIEW = (320, 240)
"""Each column's size (pixels)."""
ZOOM = 1.6
"""The overview columns show the middle 1/ZOOM of the overview camera (robot, table and person),
rendered at ZOOM times the column's size."""
_BAND_PX = 30
COLUMNS = ("the person (head camera)", "expert", "generated")
"""The columns' captions, left to right."""


def _play(scenario: Scenario, motion: str, layout: int, person: int, kind: str) -> tuple[list[np.ndarray], bool]:
    """One run of ``motion`` (``experts`` or ``learned``), rendered every tick (head | overview).

    Returns:
        The frames (RGB, head camera then overview) and whether the world could be brought to
        the motion's start.
    """
    rig = build_rig(scenario, layout=layout, person=person, perturb=1, holding={})
    try:
        prepared, gesture = start_motion(rig, motion, GESTURE_S)
        if not prepared:
            return [], False
        policy: Policy = rig.policies("experts", motions=kind).policy_for(scenario.skills[motion])
        source = gesture_shown(scenario, gesture, GESTURE_S)
        w, h = VIEW
        big = (round(w * ZOOM), round(h * ZOOM))
        renderer = SideBySideRenderer(rig.world.model, ("head_rgb", "overview"), *big)
        frames: list[np.ndarray] = []
        x0, y0 = (big[0] - w) // 2, (big[1] - h) // 2

        def render(frame: TickFrame) -> None:
            image = renderer.render(rig.world.data)
            head = cv2.resize(image[:, :big[0]], VIEW, interpolation=cv2.INTER_AREA)
            room = image[y0:y0 + h, big[0] + x0:big[0] + x0 + w]
            frames.append(np.concatenate([head, room], axis=1))

        try:
            run_skill(rig, motion, policy=policy, source=source, observers=[render])
        finally:
            renderer.close()
        return frames, True
    finally:
        rig.backend.close()


def _caption(width: int, text: str) -> np.ndarray:
    band = np.full((_BAND_PX, width, 3), 32, np.uint8)
    cv2.putText(band, text, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (235, 235, 235), 1, cv2.LINE_AA)
    return band


def compose(expert: Sequence[np.ndarray], generated: Sequence[np.ndarray], motion: str, fps: float) -> list[np.ndarray]:
    """The side-by-side frames (BGR) of two runs rendered as ``head | overview`` (module docstring).

    Args:
        expert: the expert's run's frames (RGB).
        generated: the generated run's frames (RGB).
        motion: the motion's name (the caption).
        fps: frames per second (the caption's clock).

    Returns:
        One frame per tick of the longer run.

    Raises:
        ValueError: for a run without frames.
    """
    if not expert or not generated:
        raise ValueError("both runs need frames")
    w = VIEW[0]
    out = []
    for k in range(max(len(expert), len(generated))):
        e = expert[min(k, len(expert) - 1)]
        g = generated[min(k, len(generated) - 1)]
        image = np.concatenate([e[:, :w], e[:, w:2 * w], g[:, w:2 * w]], axis=1)[:, :, ::-1]
        heads = np.concatenate([_caption(w, c) for c in COLUMNS], axis=1)
        foot = _caption(image.shape[1], f"{motion}  t {k / fps:5.2f} s")
        out.append(np.ascontiguousarray(np.concatenate([heads, image, foot], axis=0)))
    return out


def motion_videos(
    scenario_name: str,
    out_dir: Path,
    *,
    people: Sequence[int] = (TRAIN_PEOPLE_BELOW,),
    motions: Sequence[str] | None = None,
    stream: TextIO | None = None,
) -> list[Path]:
    """One side-by-side MP4 per motion of the scenario (module docstring).

    Args:
        scenario_name: the scenario (a name of scenarios/ or a file); its motion skills'
            checkpoint is the generated column's model.
        out_dir: where the videos go (``<motion>.mp4``).
        people: held-out people seeds, taken in turn by the motions.
        motions: these motions only (default: every motion an intention asks for).
        stream: where each saved file is said (stdout).

    Returns:
        The files written.

    Raises:
        rhino_bt.errors.RhinoError: for a name that is not a motion of the scenario.
        rhino_bt.errors.ScenarioError: for a motion checkpoint that cannot be used.
    """
    stream = stream or sys.stdout
    scenario = resolve_scenario(scenario_name)
    known = motion_intentions(scenario)
    names = list(motions) if motions else list(known)
    for name in names:
        if name not in known:
            raise RhinoError(f"eval motion --video: {name!r} is not a motion of {scenario.id} ({', '.join(known)})")
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for i, motion in enumerate(names):
        layout, person = TRAIN_LAYOUTS_BELOW + i, int(people[i % len(people)])
        expert, ok = _play(scenario, motion, layout, person, "experts")
        generated, _ = _play(scenario, motion, layout, person, "learned")
        if not ok or not expert or not generated:
            print(f"{motion}: layout {layout} could not be brought to its start; no video", file=stream)
            continue
        frames = compose(expert, generated, motion, scenario.rate_hz)
        path = out_dir / f"{motion}.mp4"
        height, width = frames[0].shape[:2]
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"mp4v"), scenario.rate_hz, (width, height))
        try:
            for frame in frames:
                writer.write(frame)
        finally:
            writer.release()
        written.append(path)
        print(f"saved: {path} (layout {layout}, person {person}, {len(frames)} frames)", file=stream)
    return written
