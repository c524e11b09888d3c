"""The summary names refusals (no path), drops and ignored cancels apart; the tick log agrees."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rhino_bt.cli import main
from rhino_bt.nodes.planner import Unserved
from rhino_bt.runtime.log import read_log

SCENARIO = """\
scenario: toy
hands: {right: [can, plate]}
skills:
  pick_can: {start: {right: empty}, end: {right: can}, reverse: place_can, nominal_s: 3}
  place_can: {start: {right: can}, end: {right: empty}, reverse: pick_can, nominal_s: 3}
  stamp: {start: {right: empty}, on_interrupt: none, nominal_s: 3}
  serve: {start: {right: plate}, nominal_s: 3}
  get_plate: {start: {right: empty}, end: {right: plate}, resolvable: false, nominal_s: 3}
intentions:
  pointing_can: {skill: pick_can}
  stamping: {skill: stamp}
  serving: {skill: serve}
  cancel: {cancel: true}
"""

SCRIPT = """\
scenario: toy.yaml
duration_s: 12
timeline:
  - {t: 1.0, intention: stamping, hold_s: 1.0}
  - {t: 2.0, intention: pointing_can, hold_s: 2.0}   # dropped: stamp finishes
  - {t: 6.0, intention: stamping, hold_s: 1.0}
  - {t: 7.0, intention: cancel, hold_s: 1.0}         # ignored: stamp finishes
  - {t: 10.0, intention: serving, hold_s: 1.0}       # refused: no path to a plate
expect:
  refused: [serving]
"""


Run = tuple[str, dict[str, object], list[dict[str, object]]]
"""The printed summary, the JSON summary and the tick log of one run."""


@pytest.fixture
def run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Run:
    (tmp_path / "toy.yaml").write_text(SCENARIO, encoding="utf-8")
    (tmp_path / "s.yaml").write_text(SCRIPT, encoding="utf-8")
    log, summary = tmp_path / "run.jsonl", tmp_path / "run.json"
    argv = ["tick", str(tmp_path / "s.yaml"), "--dry", "--check", "--log", str(log), "--json", str(summary)]
    assert main(argv) == 0
    return capsys.readouterr().out, json.loads(summary.read_text(encoding="utf-8")), read_log(log)


def test_the_printed_summary_has_a_section_per_kind(run: Run) -> None:
    out, _, _ = run
    refused = out.index("  refused (no path; expect.refused lists these):\n")
    dropped = out.index("  dropped (the running skill has on_interrupt: none):\n")
    ignored = out.index("  cancel ignored (the running skill has on_interrupt: none):\n")
    assert refused < dropped < ignored  # a section per kind, each in time order
    assert "serving: no path from" in out[refused:dropped]
    assert "pointing_can: 'stamp' has on_interrupt: none: it finishes\n" in out[dropped:ignored]
    assert "cancel: 'stamp' has on_interrupt: none: it finishes, then the robot idles\n" in out[ignored:]


def test_the_json_summary_and_the_tick_log_say_the_same(run: Run) -> None:
    _, summary, records = run
    refusals = summary["refusals"]
    assert isinstance(refusals, list)
    assert [(r["intention"], r["kind"]) for r in refusals] == [
        ("pointing_can", Unserved.DROPPED.value),
        ("cancel", Unserved.IGNORED.value),
        ("serving", Unserved.REFUSED.value),
    ]
    logged = [(r["tick"], r["refused"] or r["dropped"]) for r in records if r["refused"] or r["dropped"]]
    assert logged == [(r["tick"], r["intention"]) for r in refusals]
    assert [r["refused"] for r in records if r["refused"]] == ["serving"]
    assert [r["dropped"] for r in records if r["dropped"]] == ["pointing_can", "cancel"]
