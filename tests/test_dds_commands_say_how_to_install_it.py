"""Without Cyclone DDS (the ``[h1]`` extra) the DDS commands say how to install it: exit 2, no traceback."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from rhino_bt.cli import main

DEMO = Path(__file__).resolve().parent.parent / "scenarios" / "scripts" / "dining_demo.yaml"


@pytest.mark.parametrize(
    ("argv", "command"),
    [
        (["tick", str(DEMO), "--robot", "h1", "--iface", "lo"], "tick --robot h1"),
        (["tick", str(DEMO), "--robot", "h1", "--iface", "lo", "--dry-run"], "tick --robot h1"),
        (["sim-bridge", "--seconds", "0"], "sim-bridge"),
        (["bench", "--dds"], "bench --dds"),
    ],
)
def test_a_dds_command_without_cyclonedds_says_how_to_install_it(
    argv: list[str], command: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    for name in [m for m in sys.modules if m == "cyclonedds" or m.startswith("cyclonedds.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "cyclonedds", None)  # import cyclonedds now fails
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"rhino-bt: error: {command} needs Cyclone DDS")
    assert "pip install '.[h1]'" in err
    assert "bash rhino_bt/backends/h1_dds/install.sh" in err
    assert "docs/robot.md" in err
