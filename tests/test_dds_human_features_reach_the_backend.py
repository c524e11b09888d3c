"""The bridge's perceived human reaches ``H1DdsBackend.read`` with its features, paired by stamp.

The bridge plays the dining demo's human and publishes each perceived frame on
``rt/rhino/human_features`` and ``rt/rhino/human_hands``; the backend's default perception
adapter pairs them. The tracker moves a frame's wrist points and its ``hand_xy`` by the same
error, so features paired with the points of their own frame have ``hand_xy`` equal to the
wrists' x, y (to float32), and features of another frame do not. Loopback only, as the other
DDS tests (tests/test_dds_loopback.py).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from conftest import DDS_INSTALL, import_or_missing

import_or_missing("cyclonedds", DDS_INSTALL)

from test_dds_loopback import ROOT, isolated, start_bridge, stop_bridge  # noqa: E402

READER = """
import json, time
import numpy as np
from rhino_bt.signals import Command
from rhino_bt.backends.h1_dds.backend import DdsSettings, H1DdsBackend
from rhino_bt.robots import h1
from rhino_bt.sim.perception import SCENARIO_OBJECTS

backend = H1DdsBackend(h1.H1, DdsSettings(domain=21, iface="lo"))
backend.connect()
pose = backend.read(0.0).robot.q.copy()
ticks = humans = paired = mispaired = 0
names, orthonormal = set(), 0.0
end = time.monotonic() + 4.0
while time.monotonic() < end:
    backend.write(Command(pose))  # commands start the bridge's session: its human plays the script
    human = backend.read(0.0).human
    ticks += 1
    if human is not None:
        humans += 1
        f = human.features
        if f is not None:
            paired += 1
            if np.abs(f.hand_xy - human.hand_points[[0, 5], :2]).max() > 1e-4:
                mispaired += 1
            names.update(n for n in f.nearest_object if n)
            cols = f.rotations_6d.reshape(6, 2, 3)
            gram = np.einsum("sij,skj->sik", cols, cols)
            orthonormal = max(orthonormal, float(np.abs(gram - np.eye(2)).max()))
    time.sleep(1 / 30)
backend.close()
print(json.dumps({
    "ticks": ticks, "humans": humans, "paired": paired, "mispaired": mispaired,
    "names": sorted(names), "known": sorted(SCENARIO_OBJECTS["dining"]), "orthonormal": orthonormal,
    "features_seen": backend.counters.human_features_seen,
    "hands_taken": backend.perception.hands_taken, "features_taken": backend.perception.features_taken,
}))
"""


def test_backend_reads_the_bridges_features_paired_with_their_hand_points(tmp_path: Path) -> None:
    (tmp_path / "reader.py").write_text(READER, encoding="utf-8")
    demo = ROOT / "scenarios" / "scripts" / "dining_demo.yaml"
    result = isolated(
        start_bridge(21, tmp_path / "bridge.log", f"--script {demo}")
        + f"{sys.executable} {tmp_path}/reader.py\nSTATUS=$?\n"
        + stop_bridge()
        + "exit $STATUS\n",
        timeout=90,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    got = json.loads(result.stdout.strip().splitlines()[-1])
    assert got["features_seen"], got
    assert got["ticks"] > 60, got  # about 30 Hz for 4 s, even on a loaded machine
    # Nearly every tick sees the human (the tracker drops a few frames), nearly every one with
    # the features of its own frame, and none with another frame's.
    assert got["humans"] > 0.8 * got["ticks"], got
    assert got["paired"] > 0.9 * got["humans"], got
    assert got["mispaired"] == 0, got
    assert got["features_taken"] > 0.8 * got["hands_taken"], got
    assert set(got["names"]) <= set(got["known"]) and got["names"], got
    assert got["orthonormal"] < 1e-5, got  # the 6D rotations arrive as rotations (float32)
