"""``robot`` and ``world`` are checked against what is registered, at the key's line, with did-you-mean."""

from __future__ import annotations

from pathlib import Path

import pytest

from rhino_bt.cli import main
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.worlds import WORLD_NAMES


def _write(tmp_path: Path, robot: str, world: str) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(f"scenario: s\nrobot: {robot}\nworld: {world}\n", encoding="utf-8")
    return path


def test_an_unknown_robot_is_an_error_at_its_line_naming_the_profiles(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path, "g1", "dining")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}:2:8: error: unknown robot 'g1' (expected one of: h1;" in err


def test_an_unknown_robot_stops_tick_dry_with_the_diagnostic_not_a_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path, "g1", "dining")
    assert main(["tick", str(path), "--dry", "--seconds", "1"]) == 2
    assert f"{path}:2:8: error: unknown robot 'g1'" in capsys.readouterr().err


def test_a_misspelt_world_is_an_error_with_did_you_mean(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, "h1", "dinning")
    assert main(["validate", str(path)]) == 2
    assert f"{path}:3:8: error: unknown world 'dinning' (did you mean 'dining'?)" in capsys.readouterr().err


def test_a_world_the_simulation_lacks_is_a_warning_only_the_simulation_needs_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path, "h1", "kitchen")
    assert main(["validate", str(path)]) == 0
    err = capsys.readouterr().err
    assert f"{path}:3:8: warning: the simulation has no world 'kitchen'" in err
    assert "dining, office" in err and "--dry" in err
    assert main(["tick", str(path), "--dry", "--seconds", "1", "--quiet"]) == 0


def test_the_world_registry_is_what_the_simulation_builds() -> None:
    from rhino_bt.sim import world
    from rhino_bt.sim.perception import SCENARIO_OBJECTS

    assert world.WORLDS == WORLD_NAMES
    assert set(world._BUILDERS) == set(WORLD_NAMES)
    assert set(SCENARIO_OBJECTS) == set(WORLD_NAMES)
    assert "h1" in PROFILES
