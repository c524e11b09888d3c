"""``bench --help`` says it ticks the tree of the script's scenario, not always the dining tree."""

from __future__ import annotations

import pytest

from rhino_bt.cli import main


def test_bench_help_names_the_scripts_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["bench", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "Tick the tree of a script's scenario (by default the dining demo's)" in out
    assert "the compile time of that scenario" in out
    assert "its scenario's tree is ticked" in out
    assert "Tick the dining tree" not in out
