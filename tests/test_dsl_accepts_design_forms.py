"""Every form of docs/dsl.md is accepted as written, with the documented defaults."""

from __future__ import annotations

import logging
from pathlib import Path
from textwrap import dedent

import pytest

from rhino_bt.dsl import check_file, is_script, load, load_scenario, parse_scenario
from rhino_bt.errors import Mark, Severity
from rhino_bt.scenario import (
    Arm,
    IntentionCase,
    OnInterrupt,
    PlannerParams,
    PolicySpec,
    SafetyParams,
    Scenario,
    Skill,
    SkillKind,
    SuccessSpec,
)

DATA = Path(__file__).parent / "data" / "dsl"
DESIGN = DATA / "design_example.yaml"


def scenario(body: str) -> Scenario:
    return parse_scenario("scenario: demo\n" + dedent(body), "s.yaml")


@pytest.fixture(scope="module")
def design() -> Scenario:
    return load_scenario(DESIGN)


def test_design_example_is_clean() -> None:
    assert check_file(DESIGN) == []


def test_design_example_top_level(design: Scenario) -> None:
    assert design.id == "dining"
    assert design.title == "Humanoid as a dining waiter"
    assert (design.robot, design.world, design.rate_hz) == ("h1", "dining", 30.0)
    assert dict(design.hands) == {"left": ("plate",), "right": ("can", "sponge")}
    assert dict(design.state) == {}
    assert dict(design.initial) == {"left": "empty", "right": "empty"}
    assert design.planner == PlannerParams(5, 20, 30, 20, 30)
    assert design.safety == SafetyParams(0.10, 0.02, 5, 3)
    assert design.source == str(DESIGN)
    assert design.variables == ("left", "right")


def test_design_example_pick_can(design: Scenario) -> None:
    pick = design.skills["pick_can"]
    assert pick == Skill(
        name="pick_can",
        kind=SkillKind.MANIPULATION,
        arm=Arm.RIGHT,
        start={"right": "empty"},
        end={"right": "can"},
        reverse="place_can",
        on_interrupt=OnInterrupt.REVERSE,
        resolvable=True,
        timeout_s=15.0,
        success=SuccessSpec(0.85, 2.0),
        nominal_s=5.3,
        policy=PolicySpec(type="act", checkpoint="models/checkpoints/dining/pick_can.pt"),
    )
    assert pick.mark == Mark(str(DESIGN), 13, 3)
    assert pick.marks["nominal_s"] == Mark(str(DESIGN), 25, 16)
    assert pick.marks["policy.checkpoint"] == Mark(str(DESIGN), 26, 37)
    assert pick.policy.mark == Mark(str(DESIGN), 26, 13)


def test_design_example_wave_is_a_motion(design: Scenario) -> None:
    wave = design.skills["wave"]
    assert wave.kind is SkillKind.MOTION
    assert wave.arm is Arm.DUAL
    assert dict(wave.start) == {"right": "empty"}
    assert wave.timeout_s is None
    assert wave.policy.type == "diffusion"


def test_design_example_intentions(design: Scenario) -> None:
    assert list(design.intentions) == [
        "idle", "pointing_can", "pointing_table", "washing", "cancel", "cheers",
    ]  # fmt: skip
    table = design.intentions["pointing_table"]
    assert table.cases == (
        IntentionCase(when={"right": "can"}, skill="place_can"),
        IntentionCase(when={"right": "sponge"}, skill="place_sponge"),
    )
    assert table.is_context_dependent
    assert design.intentions["cancel"].is_cancel
    assert design.intentions["cancel"].cases[0].skill is None
    assert design.intentions["idle"].cases == (IntentionCase(skill="idle"),)
    assert design.intentions["pointing_can"].cases[0].mark == Mark(str(DESIGN), 66, 17)


def test_skills_keep_declaration_order_and_idle_is_last(design: Scenario) -> None:
    assert list(design.skills) == [
        "pick_can", "wave", "place_can", "pick_sponge", "place_sponge", "brush_with_sponge",
        "get_plate_from_human", "cheers", "idle",
    ]  # fmt: skip


def test_on_and_off_are_words() -> None:
    s = scenario(
        """\
        state: {lamp: [on, off], fan: [yes, no]}
        skills:
          lamp_off: {requires: {lamp: on}, effects: {lamp: off}}
          lamp_on: {requires: {lamp: off}, effects: {lamp: on}}
        intentions:
          lie_down:
            - {when: {lamp: on}, skill: lamp_off}
          sit_up: {when: {lamp: off}, skill: lamp_on}
        """
    )
    assert s.state["lamp"] == ("on", "off")
    assert s.state["fan"] == ("yes", "no")
    assert s.initial["lamp"] == "on"
    assert s.initial["fan"] == "yes"
    assert dict(s.skills["lamp_off"].requires) == {"lamp": "on"}
    assert dict(s.skills["lamp_off"].effects) == {"lamp": "off"}
    assert dict(s.intentions["lie_down"].cases[0].when) == {"lamp": "on"}
    assert dict(s.intentions["sit_up"].cases[0].when) == {"lamp": "off"}


def test_list_and_map_forms_are_equal() -> None:
    listed = scenario(
        """\
        hands: {left: [plate], right: [can]}
        skills:
          s: {start: [plate, any], end: ['-', can]}
          t: {start: [any, any], end: ['-', '-']}
        intentions:
          i: {when: [plate, any], skill: s}
        """
    )
    mapped = scenario(
        """\
        hands: {left: [plate], right: [can]}
        skills:
          s: {start: {left: plate}, end: {right: can}}
          t: {start: {left: any, right: any}, end: {left: '-'}}
        intentions:
          i: {when: {left: plate}, skill: s}
        """
    )
    assert listed.skills == mapped.skills
    assert listed.intentions == mapped.intentions
    assert dict(listed.skills["t"].start) == {}
    assert dict(listed.skills["t"].end) == {}


def test_plain_dash_in_flow_list_means_unchanged() -> None:
    s = scenario("hands: {right: [can]}\nskills:\n  s: {end: [-, can]}\n")
    assert dict(s.skills["s"].end) == {"right": "can"}


def test_skill_defaults() -> None:
    s = scenario("skills:\n  s: {}\n  m: {kind: motion}\n  r: {reverse: s}\n")
    skill = s.skills["s"]
    assert skill == Skill(name="s")
    assert skill.kind is SkillKind.MANIPULATION
    assert skill.arm is Arm.RIGHT
    assert dict(skill.start) == {} and dict(skill.end) == {}
    assert dict(skill.requires) == {} and dict(skill.effects) == {}
    assert skill.on_interrupt is OnInterrupt.RETURN_TO_START
    assert skill.resolvable is True
    assert skill.timeout_s == 15.0
    assert skill.success == SuccessSpec(0.85, 2.0)
    assert skill.nominal_s == 5.0
    assert skill.policy == PolicySpec(type="scripted", checkpoint=None)
    assert s.skills["m"].timeout_s is None
    assert s.skills["m"].arm is Arm.RIGHT
    assert s.skills["r"].on_interrupt is OnInterrupt.REVERSE


def test_motion_timeout_when_written() -> None:
    s = scenario("skills:\n  m: {kind: motion, timeout_s: 8}\n  n: {timeout_s: null}\n")
    assert s.skills["m"].timeout_s == 8.0
    assert s.skills["n"].timeout_s is None


def test_explicit_on_interrupt_wins() -> None:
    s = scenario("skills:\n  s: {reverse: t, on_interrupt: finish}\n  t: {on_interrupt: none}\n")
    assert s.skills["s"].on_interrupt is OnInterrupt.FINISH
    assert s.skills["t"].on_interrupt is OnInterrupt.NONE


def test_success_partial_map_merges_defaults() -> None:
    s = scenario("skills:\n  a: {success: {threshold: 0.9}}\n  b: {success: {warmup_s: 0}}\n")
    assert s.skills["a"].success == SuccessSpec(0.9, 2.0)
    assert s.skills["b"].success == SuccessSpec(0.85, 0.0)


def test_policy_params_and_shorthand() -> None:
    s = scenario(
        """\
        skills:
          a: {policy: {type: replay, checkpoint: x.npz, speed: 1.5, loop: true, n: 3, tag: on}}
          b: {policy: timed}
          c: {policy: {checkpoint: null}}
        """
    )
    a = s.skills["a"].policy
    assert (a.type, a.checkpoint) == ("replay", "x.npz")
    assert dict(a.params) == {"speed": 1.5, "loop": True, "n": 3, "tag": "on"}
    assert s.skills["b"].policy.type == "timed"
    assert s.skills["c"].policy == PolicySpec()


def test_idle_exists_without_being_declared() -> None:
    s = parse_scenario("scenario: demo\n")
    idle = s.skills["idle"]
    assert idle == Skill(
        name="idle", kind=SkillKind.IDLE, arm=Arm.NONE, policy=PolicySpec(type="idle"),
        timeout_s=None, resolvable=False,
    )  # fmt: skip
    assert s.intentions["idle"].cases == (IntentionCase(skill="idle"),)
    assert dict(s.hands) == {"left": (), "right": ()}
    assert dict(s.initial) == {"left": "empty", "right": "empty"}


def test_declared_idle_is_used() -> None:
    s = scenario(
        "skills:\n  idle: {kind: idle, policy: scripted}\n  wave: {kind: motion}\nintentions:\n  idle: {skill: wave}\n"
    )
    assert list(s.skills) == ["idle", "wave"]
    assert s.skills["idle"].policy.type == "scripted"
    assert s.skills["idle"].arm is Arm.NONE
    assert s.skills["idle"].resolvable is False
    assert s.intentions["idle"].cases[0].skill == "wave"


def test_initial_defaults_and_partial() -> None:
    s = scenario(
        "hands: {left: [plate]}\nstate: {lamp: [off, on], cap: [rack, human]}\ninitial: {left: plate, cap: human}\n"
    )
    assert dict(s.initial) == {"left": "plate", "right": "empty", "lamp": "off", "cap": "human"}
    assert s.variables == ("left", "right", "lamp", "cap")
    assert s.domain("left") == ("empty", "plate")


def test_planner_and_safety_partial_maps() -> None:
    s = scenario("planner: {window: 7}\nsafety: {threshold_m: 0.2}\n")
    assert s.planner == PlannerParams(window=7)
    assert s.safety == SafetyParams(threshold_m=0.2)


def test_numbers_from_text() -> None:
    s = scenario("rate_hz: 50\nskills:\n  a: {nominal_s: 1e1, timeout_s: 3}\n")
    assert s.rate_hz == 50.0
    assert s.skills["a"].nominal_s == 10.0
    assert isinstance(s.planner.window, int)


def test_empty_listed_in_hands_is_ignored_with_a_warning() -> None:
    s = scenario("hands: {right: [empty, can]}\n")
    assert s.hands["right"] == ("can",)


def test_null_sections_are_empty() -> None:
    s = scenario("hands:\nstate:\nskills:\nintentions:\ntitle:\n")
    assert list(s.skills) == ["idle"]
    assert s.title == ""


def test_cancel_intention_form() -> None:
    s = scenario("intentions:\n  stop: {cancel: true}\n  x: [{cancel: true}]\n")
    assert s.intentions["stop"].is_cancel and s.intentions["x"].is_cancel


def test_warning_does_not_fail(caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.WARNING, logger="rhino_bt.dsl"):
        s = scenario("hands: {right: [can]}\nskills:\n  cheers: {kind: motion, start: [any, can]}")
    assert "never reached" in caplog.text
    assert "cheers" in s.skills


def test_load_decides_by_content(tmp_path: Path) -> None:
    assert isinstance(load(DESIGN), Scenario)
    script = load(DATA / "scripts" / "design_script.yaml")
    assert not isinstance(script, Scenario)
    assert script.scenario.id == "dining"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("scenario: dining\n", False),
        ("scenario: ../d.yaml\n", True),
        ("scenario: ../d.yml\n", True),
        ("scenario: d\nduration_s: 3\n", True),
        ("timeline: []\n", True),
        ("- a\n", False),
    ],
)
def test_is_script(text: str, expected: bool) -> None:
    import yaml

    assert is_script(yaml.compose(text)) is expected


def test_check_file_returns_warnings(tmp_path: Path) -> None:
    path = tmp_path / "w.yaml"
    path.write_text("scenario: w\nhands: {right: [can]}\nskills:\n  c: {start: [any, can]}\n")
    (warning,) = check_file(path)
    assert warning.severity is Severity.WARNING
    assert (warning.mark.line, warning.mark.col) == (4, 14)
