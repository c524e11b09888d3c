"""``rhino-bt record intention`` shows the person as the whole runs do: the cap in hand while the
occupancy says the person has it (office: ``cap: human``), the handing gesture in either state
(empty-handed while the cap is on the rack: a request the planner refuses), and besides the
gestures, idle activities (moments without perception among them)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rhino_bt.cli import main
from rhino_bt.intent.model.frames import IntentionFrames


def test_office_shows_the_handing_gesture_with_and_without_the_cap(tmp_path: Path) -> None:
    out = tmp_path / "office"
    assert main(["record", "intention", "--scenario", "office", "--people", "0-5", "--minutes", "2", "--jobs", "2",
                 "--out", str(out)]) == 0
    frames = IntentionFrames.load(out, ("train", "validation"))
    layout = frames.layout
    cap = layout.variables.index("cap")
    human = layout.values[cap].index("human")
    handing = frames.label == layout.classes.index("handing_cap")
    with_cap = frames.occupancy[:, cap] == human
    assert (handing & with_cap).any() and (handing & ~with_cap).any()
    assert (frames.label[with_cap] != layout.classes.index("handing_cap")).any()  # other gestures, cap in hand
    # perception lost for whole moments, not only the tracker's one- or two-frame dropouts
    gaps = np.diff(np.flatnonzero(np.diff(np.r_[1, frames.valid.astype(int), 1]) != 0))[::2]
    assert gaps.size and gaps.max() >= 10
