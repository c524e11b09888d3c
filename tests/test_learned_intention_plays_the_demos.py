"""The shipped intention models in the loop: ``tick --sim`` recognises what the simulated person
shows from what perception reports (the tracker's errors included) and the tree reacts as it
does to the script's own intentions.

The fast tests play the start of each demo; the slow grid is the acceptance: layouts 0..2 x
held-out people 50..52 (seeds never used in training), at least 8 of 9 runs of each demo pass
``--check``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from rhino_bt.cli import main
from rhino_bt.dsl import load_script
from rhino_bt.eval.rig import SimOptions, run_sim
from rhino_bt.intent.source import default_intention

SCRIPTS = Path(__file__).resolve().parent.parent / "scenarios" / "scripts"


@pytest.mark.parametrize(("demo", "seconds", "first"), [("dining_demo.yaml", 12.0, ["pick_can", "place_can", "wave"]),
                                                       ("office_demo.yaml", 9.0, ["settle_cap"])])
def test_sim_reads_the_intention_from_the_person_by_default(demo: str, seconds: float, first: list[str]) -> None:
    script = load_script(SCRIPTS / demo)
    assert default_intention(script.scenario) == "learned"  # both scenarios ship a model
    summary = run_sim(script, seconds=seconds, options=SimOptions(person=50))  # a held-out person
    assert summary.skills_started[: len(first)] == first


def test_tick_sim_says_where_its_intentions_came_from(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tick", "--sim", "--seconds", "3"]) == 0
    assert "intention: learned (" in capsys.readouterr().out
    assert main(["tick", "--sim", "--seconds", "1", "--intention", "oracle"]) == 0
    assert "intention: oracle" in capsys.readouterr().out
    assert main(["tick", "--dry", "--seconds", "1", "--intention", "learned"]) == 2  # no perceived person


_GRID = [(layout, person) for layout in (0, 1, 2) for person in (50, 51, 52)]


@pytest.mark.slow
@pytest.mark.parametrize("demo", ["dining_demo.yaml", "office_demo.yaml"])
def test_the_learned_intention_passes_8_of_9_demo_runs(demo: str) -> None:
    failed = []
    for layout, person in _GRID:
        code = main(["tick", str(SCRIPTS / demo), "--sim", "--intention", "learned", "--layout", str(layout),
                     "--person", str(person), "--check", "--quiet"])
        if code != 0:
            failed.append((layout, person))
    assert len(failed) <= 1, f"runs that failed --check (layout, person): {failed}"
