"""The rhino-bt command line: exit codes, --help that teaches, errors without tracebacks."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rhino_bt.cli import main

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = ROOT / "scenarios" / "scripts"


@pytest.mark.parametrize("demo", ["dining_demo.yaml", "office_demo.yaml"])
def test_tick_dry_check_passes_on_the_demos(demo: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tick", str(SCRIPTS / demo), "--dry", "--check"]) == 0
    out = capsys.readouterr().out
    assert "check: ok" in out


def test_tick_check_fails_with_exit_1_when_expect_does_not_hold(tmp_path: Path) -> None:
    script = tmp_path / "wrong.yaml"
    script.write_text(
        f"scenario: {ROOT / 'scenarios' / 'dining.yaml'}\n"
        "duration_s: 10\n"
        "timeline:\n  - {t: 1.0, intention: pointing_can, hold_s: 1.0}\n"
        "expect:\n  skills: [pick_sponge]\n",
        encoding="utf-8",
    )
    assert main(["tick", str(script), "--dry", "--check"]) == 1


def test_tick_writes_log_and_json_summary(tmp_path: Path) -> None:
    log, summary = tmp_path / "run.jsonl", tmp_path / "summary.json"
    argv = ["tick", str(SCRIPTS / "dining_demo.yaml"), "--dry", "--seconds", "5"]
    argv += ["--log", str(log), "--json", str(summary)]
    assert main([*argv, "--quiet"]) == 0
    assert len(log.read_text(encoding="utf-8").splitlines()) == 151
    assert json.loads(summary.read_text(encoding="utf-8"))["ticks"] == 151


def test_invalid_scenario_exits_2_without_traceback(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenario: x\nskills:\n  a: {kind: manipulatoin}\n", encoding="utf-8")
    proc = subprocess.run(
        [sys.executable, "-m", "rhino_bt.cli", "tick", str(bad), "--dry"],
        capture_output=True, text=True, cwd=ROOT, check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert f"{bad}:3:" in proc.stderr


@pytest.mark.parametrize("command", ["validate", "render", "tick", "bench"])
def test_every_command_help_teaches_by_example(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([command, "--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    assert "examples:" in out and "rhino-bt " + command in out


def test_realtime_follows_the_wall_clock(capsys: pytest.CaptureFixture[str]) -> None:
    started = time.monotonic()
    assert main(["tick", str(SCRIPTS / "dining_demo.yaml"), "--dry", "--realtime", "--seconds", "1"]) == 0
    assert 0.9 <= time.monotonic() - started < 3.0  # 31 ticks on 33 ms deadlines
    assert "31 ticks" in capsys.readouterr().out
