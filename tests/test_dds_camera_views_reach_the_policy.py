"""The head camera's views cross DDS as they were rendered, and the adapter passes on only fresh ones.

``CameraView_`` (``rt/rhino/head_camera``) carries one view of one frame: the bytes go through
Cyclone's serializer as raw octets, so what a reader decodes is the image that was sent, bit for
bit, and a reader in C sees an ordinary ``sequence<octet>``. The adapter (``DdsCamera``, the
backend's camera for ``tick --robot h1 --policies learned``) keeps the newest frame of each
view and leaves out a view whose newest frame is older than its timeout, or that never came:
the ACT policy then fails its skill and the robot holds. The loopback part runs in a private
network namespace when the machine allows it, as the other DDS tests (tests/test_dds_loopback.py).
The whole path through sim-bridge and ``tick`` is the slow
tests/test_dds_learned_skill_runs_from_the_bridges_camera.py.
"""

from __future__ import annotations

import json
import re
import shutil
import struct
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import DDS_INSTALL, import_or_missing

from rhino_bt.backends.camera import NewestViews, ReceivedView
from rhino_bt.cli import main
from rhino_bt.signals import CameraSpec

import_or_missing("cyclonedds", DDS_INSTALL)

from test_dds_loopback import ROOT, isolated  # noqa: E402

from rhino_bt.backends.h1_dds import messages as M  # noqa: E402

HEAD = CameraSpec()
HEAD_DEPTH = CameraSpec(name="head_depth", depth=True)


def image(seed: int, spec: CameraSpec = HEAD) -> np.ndarray:
    """A view-sized colour image, every byte seeded noise (nothing a codec could round)."""
    return np.random.default_rng(seed).integers(0, 256, (spec.height, spec.width, 3), dtype=np.uint8)


def test_wire_name_members_and_topic() -> None:
    assert M.CameraView_.__idl_typename__.replace(".", "::") == "rhino_bt::msg::dds_::CameraView_"
    assert list(M.CameraView_.__dataclass_fields__) == ["stamp", "view", "height", "width", "rgb", "depth_mm"]
    assert M.TOPIC_CAMERA == "rt/rhino/head_camera"
    M.CameraView_.__idl__.populate()
    assert M.CameraView_.__idl__.keyless is False  # keyed by the view: one newest frame per view


def test_a_view_crosses_the_serializer_bit_for_bit() -> None:
    rgb = image(1)
    wire = M.camera_message(12.25, "head", rgb).serialize()
    # XCDR1, little endian, natural alignment: the stamp, the name (length with its NUL), the
    # sizes, then the pixels as one run of octets (length first) and the empty depth.
    expected = (
        b"\x00\x01\x00\x00" + struct.pack("<dI", 12.25, 5) + b"head\x00" + b"\x00" + struct.pack("<HH", 120, 160)
        + b"\x00\x00" + struct.pack("<I", rgb.size) + rgb.tobytes() + struct.pack("<I", 0)
    )
    assert wire == expected
    back, depth = M.view_of(M.CameraView_.deserialize(wire))
    assert back.dtype == np.uint8 and back.shape == (120, 160, 3) and depth is None
    assert np.array_equal(back, rgb)
    assert back.flags.writeable  # the policy's torch.from_numpy takes it without a copy or a warning


def test_depth_crosses_with_its_view() -> None:
    rgb = image(2, HEAD_DEPTH)
    mm = np.random.default_rng(3).integers(0, 6000, (HEAD_DEPTH.height, HEAD_DEPTH.width), dtype=np.uint16)
    msg = M.CameraView_.deserialize(M.camera_message(1.0, "head_depth", rgb, mm).serialize())
    assert msg.view == "head_depth" and msg.stamp == 1.0
    back, depth = M.view_of(msg)
    assert np.array_equal(back, rgb)
    assert depth is not None and depth.dtype == np.uint16 and np.array_equal(depth, mm)


def test_views_that_do_not_make_an_image_are_refused() -> None:
    with pytest.raises(ValueError, match="H x W x 3 uint8"):
        M.camera_message(0.0, "head", image(4).astype(np.float32))
    with pytest.raises(ValueError, match="needs a name"):
        M.camera_message(0.0, "", image(4))
    with pytest.raises(ValueError, match="uint16"):
        M.camera_message(0.0, "head", image(4), np.zeros((120, 160), np.float32))
    short = M.camera_message(0.0, "head", image(4))
    short.rgb = short.rgb[:-3]
    with pytest.raises(ValueError, match="do not make 120 x 160 x 3"):
        M.view_of(M.CameraView_.deserialize(short.serialize()))


def frame(rgb: np.ndarray, received_at: float, stamp: float = 0.0, depth: np.ndarray | None = None) -> ReceivedView:
    return ReceivedView(rgb, depth, stamp, received_at)


def test_the_newest_frame_of_each_view_is_passed_while_fresh() -> None:
    views = NewestViews([HEAD, HEAD_DEPTH], timeout_s=0.2)
    assert views.images(now=10.0).rgb == {}  # nothing came yet: every view absent
    first, second = image(5), image(6)
    assert views.put("head", frame(first, received_at=10.0, stamp=3.0))
    assert views.put("head", frame(second, received_at=10.03, stamp=0.1))  # a restarted clock is still newer
    assert not views.put("overview", frame(image(7), received_at=10.03))  # not asked for: ignored
    now = views.images(now=10.1)
    assert list(now.rgb) == ["head"] and now.rgb["head"] is second and now.depth == {}
    assert views.images(now=10.22).rgb["head"] is second  # 0.19 s old: still current
    assert views.images(now=10.24).rgb == {}  # 0.21 s: left out, so the policy fails safely
    newest = views.newest("head")
    assert newest is not None and newest.stamp == 0.1  # kept, however old, for diagnostics
    mm = np.ones((120, 160), np.uint16)
    views.put("head_depth", frame(image(8), received_at=11.0, depth=mm))
    now = views.images(now=11.0)
    assert list(now.rgb) == ["head_depth"] and now.depth["head_depth"] is mm


def test_frames_that_do_not_fit_their_view_are_refused() -> None:
    views = NewestViews([HEAD, HEAD_DEPTH], timeout_s=0.2)
    views.put("head", frame(image(9), received_at=1.0))
    with pytest.raises(ValueError, match="came 60 x 80, the policy asks for 120 x 160"):
        views.put("head", frame(image(9)[::2, ::2], received_at=1.05))
    assert views.images(now=1.1).rgb["head"].shape == (120, 160, 3)  # the previous frame stays, and ages
    with pytest.raises(ValueError, match="without the depth"):
        views.put("head_depth", frame(image(10), received_at=1.1))
    with pytest.raises(ValueError, match="distinct names"):
        NewestViews([HEAD, HEAD])


ADAPTER = """
import json, time
import numpy as np
from rhino_bt.backends.camera import DdsCamera
from rhino_bt.backends.h1_dds import messages as M
from rhino_bt.backends.h1_dds.dds import DdsNode
from rhino_bt.signals import CameraSpec

camera = DdsCamera(DdsNode(24, "lo"), [CameraSpec()], timeout_s=0.2)
writer = DdsNode(24, "lo").writer(M.TOPIC_CAMERA, M.CameraView_)
rng = np.random.default_rng(0)
images = [rng.integers(0, 256, (120, 160, 3), dtype=np.uint8) for _ in range(3)]
for _ in range(100):  # until the reader matched the writer
    writer.write(M.camera_message(0.0, "head", images[0]))
    time.sleep(0.02)
    if "head" in camera.capture(0.0).rgb:
        break
matched = "head" in camera.capture(0.0).rgb
writer.write(M.camera_message(1.0, "head", images[1]))
writer.write(M.camera_message(1.0, "overview", images[2]))  # another view on the same topic
writer.write(M.camera_message(2.0, "head", images[2]))
time.sleep(0.05)
got = camera.capture(0.0)
newest = got.rgb.get("head")
held = camera.newest("head")
time.sleep(0.3)  # no frame for longer than the timeout
stale = camera.capture(0.0)
writer.write(M.camera_message(3.0, "head", images[1][::2, ::2]))  # the wrong size for the view
time.sleep(0.05)
wrong = camera.capture(0.0)
writer.write(M.camera_message(4.0, "head", images[1]))
time.sleep(0.05)
fresh = camera.capture(0.0)
camera.close()
print(json.dumps({
    "matched": matched, "views": sorted(got.rgb), "newest_is_last": bool(np.array_equal(newest, images[2])),
    "newest_stamp": held.stamp, "stale_views": sorted(stale.rgb), "stale_captures": camera.stale_captures,
    "wrong_views": sorted(wrong.rgb), "notes": camera.notes, "fresh_again": "head" in fresh.rgb,
    "after_close": sorted(camera.capture(0.0).rgb),
}))
"""


def test_the_adapter_gives_the_newest_view_and_drops_stale_ones(tmp_path: Path) -> None:
    (tmp_path / "adapter.py").write_text(ADAPTER, encoding="utf-8")
    result = isolated(f"{sys.executable} {tmp_path}/adapter.py\n", timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
    got = json.loads(result.stdout.strip().splitlines()[-1])
    assert got["matched"], got
    assert got["views"] == ["head"] and got["newest_is_last"] and got["newest_stamp"] == 2.0, got
    assert got["stale_views"] == [] and got["stale_captures"] >= 1, got
    assert got["wrong_views"] == [] and len(got["notes"]) == 1 and "came 60 x 80" in got["notes"][0], got
    assert "came 60 x 80" in result.stderr  # said once, where the run's user sees it
    assert got["fresh_again"] and got["after_close"] == [], got


def act_scenario(tmp_path: Path) -> Path:
    """dining.yaml with pick_can's ACT (no checkpoint written) and every other skill scripted."""
    text = (ROOT / "scenarios" / "dining.yaml").read_text()
    others = r"policy: \{type: act, checkpoint: \.\./models/checkpoints/dining/(?!pick_can\.)[a-z_]+\.safetensors\}"
    folder = tmp_path / "scenarios"
    folder.mkdir()
    (folder / "dining.yaml").write_text(re.sub(others, "policy: {type: scripted}", text))
    models = tmp_path / "models" / "checkpoints" / "dining"
    models.mkdir(parents=True)
    shutil.copy(ROOT / "models" / "checkpoints" / "dining" / "intention.safetensors", models / "intention.safetensors")
    return folder / "dining.yaml"


def test_learned_policies_on_the_robot_need_their_checkpoints_before_connecting(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = act_scenario(tmp_path)
    script = scenario.parent / "pick.yaml"
    script.write_text("scenario: dining.yaml\nduration_s: 2\ntimeline: []\n")
    # domain 13 has no robot in any test: a run that tried to connect would say "no LowState"
    argv = ["tick", str(script), "--robot", "h1", "--iface", "lo", "--domain", "13", "--intention", "oracle"]
    assert main([*argv, "--policies", "learned"]) == 2
    err = capsys.readouterr().err
    line = next(n for n, text in enumerate(scenario.read_text().splitlines(), 1) if "pick_can.safetensors" in text)
    assert f"dining.yaml:{line}" in err and "does not exist" in err
    assert "LowState" not in err


def test_the_experts_are_refused_on_the_robot(capsys: pytest.CaptureFixture[str]) -> None:
    demo = ROOT / "scenarios" / "scripts" / "dining_demo.yaml"
    assert main(["tick", str(demo), "--robot", "h1", "--iface", "lo", "--domain", "13", "--policies", "experts"]) == 2
    err = capsys.readouterr().err
    assert "--policies experts needs --sim" in err and "standin (the default) or learned" in err
    assert "LowState" not in err
