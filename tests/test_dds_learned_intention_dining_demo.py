"""The dining demo over DDS with the learned intention source: the bridge's human, the trained model.

``sim-bridge`` plays the demo's human and publishes what the robot's perception would report
(hand points and features, through the tracker's errors); ``tick --robot h1 --intention
learned`` reads them through the backend's perception adapter, and the scenario's trained
intention model (``models/checkpoints/dining/intention.safetensors``) turns them into
intentions, which go through the same debouncer and planner as the oracle's. The run must pass
``--check``. The oracle run of the same demo over the same path is
tests/test_dds_loopback.py's ``test_dining_demo_passes_check_through_dds``: a learned run that
fails beside a passing oracle one is the model's doing, and the failure message says which
intentions were accepted when, beside the script's.

Slow (the demo takes its 176 s in real time):
``python -m pytest -m slow tests/test_dds_learned_intention_dining_demo.py``.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import DDS_INSTALL, import_or_missing

import_or_missing("cyclonedds", DDS_INSTALL)

from test_dds_loopback import CLI, ROOT, isolated, start_bridge, stop_bridge  # noqa: E402

from rhino_bt.dsl import load_script  # noqa: E402
from rhino_bt.runtime.log import read_log  # noqa: E402
from rhino_bt.scenario import IntentionEvent  # noqa: E402

DEMO = ROOT / "scenarios" / "scripts" / "dining_demo.yaml"
MODEL = ROOT / "models" / "checkpoints" / "dining" / "intention.safetensors"


def comparison(log: Path) -> str:
    """The script's intentions beside what was accepted from each one's start to the next's."""
    shown = [e for e in load_script(DEMO).timeline if isinstance(e, IntentionEvent)]
    accepted = [(float(str(rec["t"])), str(rec["accepted"])) for rec in read_log(log) if rec["accepted"] is not None]
    lines = ["the script's intentions (t, hold) -> accepted in [t, the next one's t):"]
    for i, event in enumerate(shown):
        until = shown[i + 1].t if i + 1 < len(shown) else float("inf")
        got = [f"{a}@{at:.2f}" for at, a in accepted if event.t <= at < until]
        lines.append(f"  {event.t:6.1f} {event.intention:<20} ({event.hold_s} s) -> {', '.join(got) or 'nothing'}")
    early = [f"{a}@{at:.2f}" for at, a in accepted if at < shown[0].t]
    if early:
        lines.append(f"  before the first: {', '.join(early)}")
    return "\n".join(lines)


@pytest.mark.slow
def test_dining_demo_passes_check_over_dds_with_the_learned_intentions(tmp_path: Path) -> None:
    assert MODEL.is_file(), f"{MODEL.relative_to(ROOT)} is shipped with rhino-bt (docs/intention.md)"
    log, summary = tmp_path / "ticks.jsonl", tmp_path / "summary.json"
    result = isolated(
        start_bridge(23, tmp_path / "bridge.log", f"--script {DEMO}")
        + f"{CLI} tick {DEMO} --robot h1 --iface lo --domain 23 --intention learned --check "
        f"--log {log} --json {summary}\nSTATUS=$?\n"
        + stop_bridge()
        + "exit $STATUS\n",
        timeout=420,
    )
    said = result.stdout + result.stderr
    if result.returncode == 1 and log.exists():  # --check failed: say what the model accepted
        said += "\n" + comparison(log)
    assert result.returncode == 0, said
    assert "check: ok" in result.stdout
    # The bridge's hand points reached the safety guard (the demo's hand inside 0.10 m).
    assert json.loads(summary.read_text())["paused_ticks"] > 0
