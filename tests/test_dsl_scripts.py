"""Scripts (intention timelines): the docs/dsl.md form, defaults, ordering and every check."""

from __future__ import annotations

import io
from pathlib import Path
from textwrap import dedent

import pytest

from rhino_bt.dsl import check_file, load_script, parse_script, validate_command
from rhino_bt.errors import Diagnostic, ScenarioError
from rhino_bt.scenario import (
    HandNearEvent,
    IntentionEvent,
    OutcomeEvent,
    PeopleSpec,
    PerceptionLostEvent,
    SkillResult,
)

DATA = Path(__file__).parent / "data" / "dsl"
SCRIPT = DATA / "scripts" / "design_script.yaml"
HEAD = "scenario: ../design_example.yaml\nduration_s: 40\n"


def script_errors(body: str, head: str = HEAD) -> list[Diagnostic]:
    with pytest.raises(ScenarioError) as info:
        parse_script(head + dedent(body), "t.yaml", DATA / "scripts")
    return list(info.value.errors)


def one(body: str, head: str = HEAD) -> Diagnostic:
    found = script_errors(body, head)
    assert len(found) == 1, [str(d) for d in found]
    return found[0]


def test_design_script_as_written() -> None:
    script = load_script(SCRIPT)
    assert script.scenario.id == "dining"
    assert script.scenario.source == str(DATA / "design_example.yaml")
    assert script.duration_s == 40.0
    assert script.people == PeopleSpec(seed=3)
    assert script.source == str(SCRIPT)
    assert script.timeline == (
        IntentionEvent(t=1.0, intention="pointing_can", hold_s=1.0),
        IntentionEvent(t=12.0, intention="cheers", hold_s=3.0),
        HandNearEvent(t=20.0, duration_s=1.5),
        PerceptionLostEvent(t=25.0, duration_s=0.5),
        OutcomeEvent(t=30.0, skill="place_can", result=SkillResult.TIMEOUT),
    )
    assert script.timeline[0].mark.line == 6
    expect = script.expect
    assert expect is not None
    assert expect.skills == ("pick_can", "cheers")
    assert dict(expect.results or {}) == {"pick_can": SkillResult.SUCCESS}
    assert dict(expect.final or {}) == {"left": "empty", "right": "can"}
    assert expect.refused == ()


def test_validate_prints_ok_for_a_script() -> None:
    out, err = io.StringIO(), io.StringIO()
    assert validate_command([str(SCRIPT)], out, err) == 0
    assert out.getvalue() == f"{SCRIPT}: ok (script: 5 events over 40 s, scenario dining)\n"


def test_defaults_and_stable_sort() -> None:
    script = parse_script(
        HEAD + "timeline:\n  - {t: 5, intention: cheers}\n  - {t: 1, intention: washing}\n"
        "  - {t: 5, intention: cancel}\n",
        "t.yaml",
        DATA / "scripts",
    )
    assert [e.t for e in script.timeline] == [1.0, 5.0, 5.0]
    assert [e.intention for e in script.timeline if isinstance(e, IntentionEvent)] == [
        "washing", "cheers", "cancel",
    ]  # fmt: skip
    assert all(isinstance(e, IntentionEvent) and e.hold_s == 1.0 for e in script.timeline)
    assert script.expect is None
    assert script.people == PeopleSpec(seed=0)


def test_expect_fields_are_optional() -> None:
    script = parse_script(HEAD + "expect: {refused: [washing]}\n", "t.yaml", DATA / "scripts")
    assert script.expect is not None
    assert script.expect.refused == ("washing",)
    assert script.expect.skills is None and script.expect.final is None


def test_unknown_intention_did_you_mean() -> None:
    d = one("timeline:\n  - {t: 1, intention: pointing_cna}\n")
    assert (d.mark.line, d.mark.col) == (4, 23)
    assert d.hint == "did you mean 'pointing_can'?"


def test_event_needs_exactly_one_kind() -> None:
    d = one("timeline:\n  - {t: 1}\n")
    assert d.message == "timeline event says nothing happens"
    d = one("timeline:\n  - {t: 1, intention: cheers, hand_near_s: 2}\n")
    assert d.message == "timeline event has both 'intention' and 'hand_near_s'"
    assert (d.mark.line, d.mark.col) == (4, 31)


def test_event_time_is_checked() -> None:
    d = one("timeline:\n  - {intention: cheers}\n")
    assert d.message.startswith("timeline event without 't'")
    d = one("timeline:\n  - {t: 41, intention: cheers}\n")
    assert d.message == "t = 41 is after the end of the run"
    assert one("timeline:\n  - {t: -1, intention: cheers}\n").message == "t must be >= 0, found -1"
    d = one("timeline:\n  - {t: soon, intention: cheers}\n")
    assert d.message == "expected a number for t, found 'soon'"


@pytest.mark.parametrize(
    ("event", "message"),
    [
        ("{t: 1, intention: cheers, hold_s: 0}", "hold_s must be > 0, found 0"),
        ("{t: 1, hand_near_s: 0}", "hand_near_s must be > 0, found 0"),
        ("{t: 1, perception_lost_s: -2}", "perception_lost_s must be > 0, found -2"),
        ("{t: 1, hand_near_s: 1, hold_s: 1}", "hold_s belongs to intention events only"),
        ("{t: 1, outcome: {skill: pick_can, result: interrupted}}", "outcome result cannot be 'interrupted'"),
        ("{t: 1, outcome: {skill: pick_cam, result: success}}", "unknown skill 'pick_cam'"),
        ("{t: 1, outcome: {result: success}}", "outcome without 'skill'"),
        ("{t: 1, outcome: {skill: pick_can}}", "outcome without 'result'"),
        ("{t: 1, intention: cheers, colour: red}", "unknown key 'colour' in a timeline event"),
    ],
)
def test_event_checks(event: str, message: str) -> None:
    assert one(f"timeline:\n  - {event}\n").message == message


def test_expect_checks() -> None:
    found = script_errors(
        dedent(
            """\
            expect:
              skills: [pick_can, chers]
              results: {pick_can: done, plac_can: success}
              final: {right: plate, lamp: on}
              refused: [wash]
              extra: 1
            """
        )
    )
    assert [(d.mark.line, d.message) for d in found] == [
        (4, "unknown skill 'chers'"),
        (5, "result of 'pick_can' cannot be 'done'"),
        (5, "unknown skill 'plac_can' in expect.results"),
        (6, "the right hand may not hold 'plate'"),
        (6, "unknown variable 'lamp' in expect.final"),
        (7, "unknown intention 'wash'"),
        (8, "unknown key 'extra' in expect"),
    ]
    assert found[0].hint == "did you mean 'cheers'?"


def test_script_keys_checked() -> None:
    d = one("peeple: {seed: 1}\n")
    assert d.hint == "did you mean 'people'?"
    assert one("people: {seed: -1}\n").message == "people.seed must be at least 0, found -1"
    assert one("", head="scenario: ../design_example.yaml\nduration_s: 0\n").message == (
        "duration_s must be > 0, found 0"
    )
    assert "missing key 'duration_s'" in one("timeline: []\n", head="scenario: ../design_example.yaml\n").message


def test_missing_scenario_file_is_marked_in_the_script() -> None:
    d = one("", head="scenario: ../nope.yaml\nduration_s: 4\n")
    assert (d.mark.line, d.mark.col) == (1, 11)
    assert d.message.startswith("no such scenario file: '../nope.yaml'")


def test_scenario_diagnostics_carry_the_scenario_file_name(tmp_path: Path) -> None:
    (tmp_path / "sc.yaml").write_text("scenario: x\nrate_hz: 0\n")
    (tmp_path / "scripts").mkdir()
    script = tmp_path / "scripts" / "s.yaml"
    script.write_text("scenario: ../sc.yaml\nduration_s: 3\ntimeline: [{t: -1, intention: idel}]\n")
    found = check_file(script)
    assert [str(d.mark) for d in found] == [f"{tmp_path / 'sc.yaml'}:2:10", f"{script}:3:16"]
    # the scenario failed, so names cannot be checked; the script's own errors still are
    assert found[1].message == "t must be >= 0, found -1"
