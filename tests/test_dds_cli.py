"""``tick --robot h1`` and ``sim-bridge`` on the command line: what they ask for (no DDS needed)."""

from __future__ import annotations

from pathlib import Path

import pytest

from rhino_bt.cli import main

SCRIPTS = Path(__file__).resolve().parent.parent / "scenarios" / "scripts"


def test_robot_needs_an_interface(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tick", str(SCRIPTS / "dining_demo.yaml"), "--robot", "h1"]) == 2
    assert "--robot h1 needs --iface NAME" in capsys.readouterr().err


def test_dry_run_goes_with_robot(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tick", str(SCRIPTS / "dining_demo.yaml"), "--dry", "--dry-run"]) == 2
    assert "go with --robot h1" in capsys.readouterr().err


def test_sim_bridge_refuses_a_script_of_another_world(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim-bridge", "--world", "office", "--script", str(SCRIPTS / "dining_demo.yaml")]) == 2
    assert "plays the dining world" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["sim-bridge", "bench"])
def test_help_shows_the_dds_examples(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main([command, "--help"])
    out = capsys.readouterr().out
    assert "rhino-bt sim-bridge" in out if command == "sim-bridge" else "bench --dds" in out
