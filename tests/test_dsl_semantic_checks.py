"""The checks of docs/dsl.md: names, hand objects, reverse pairs, reachability, intentions."""

from __future__ import annotations

from textwrap import dedent

import pytest

from rhino_bt.dsl import parse_scenario
from rhino_bt.dsl.api import _scenario_from_text
from rhino_bt.errors import Diagnostic, ScenarioError, Severity

HEAD = dedent(
    """\
    scenario: demo
    hands: {left: [plate], right: [can, sponge]}
    state: {lamp: [on, off]}
    """
)


def errors(body: str) -> list[Diagnostic]:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(HEAD + dedent(body), "s.yaml")
    return list(info.value.errors)


def one(body: str) -> Diagnostic:
    found = errors(body)
    assert len(found) == 1, [str(d) for d in found]
    return found[0]


def at(d: Diagnostic) -> tuple[int, int]:
    return d.mark.line, d.mark.col


def test_unknown_case_skill_did_you_mean() -> None:
    d = one("skills:\n  pick_can: {}\nintentions:\n  p: {skill: pick_cna}\n")
    assert at(d) == (7, 14)
    assert str(d) == ("s.yaml:7:14: error: unknown skill 'pick_cna' in intention 'p' (did you mean 'pick_can'?)")


def test_unknown_skill_in_a_case_list() -> None:
    d = one("intentions:\n  p:\n    - {when: {right: can}, skill: plac}\n")
    assert at(d) == (6, 35)
    assert "unknown skill 'plac' in case 1 of intention 'p'" in d.message


def test_unknown_reverse_did_you_mean() -> None:
    d = one("skills:\n  place_can: {}\n  pick_can: {reverse: place_cna}\n")
    assert at(d) == (6, 23)
    assert d.hint == "did you mean 'place_can'?"


def test_unknown_hand_did_you_mean() -> None:
    d = one("skills:\n  s: {start: {rigth: empty}}\n")
    assert at(d) == (5, 15)
    assert d.message == "unknown variable 'rigth' in start of skill 's'"
    assert d.hint == "did you mean 'right'?"


def test_unknown_hand_in_hands() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario("scenario: demo\nhands: {lfet: [plate]}\n")
    (d,) = info.value.errors
    assert at(d) == (2, 9)
    assert d.hint == "did you mean 'left'?"


def test_unknown_state_variable_did_you_mean() -> None:
    d = one("skills:\n  s: {requires: {lmap: on}}\n")
    assert d.message == "unknown variable 'lmap' in requires of skill 's'"
    assert d.hint == "did you mean 'lamp'?"


def test_unknown_state_value_did_you_mean() -> None:
    d = one("skills:\n  s: {effects: {lamp: of}}\n")
    assert at(d) == (5, 23)
    assert d.message == "'of' is not a value of 'lamp'"
    assert d.hint == "did you mean 'off'?"


def test_unknown_object_did_you_mean() -> None:
    d = one("skills:\n  s: {end: ['-', spong]}\n")
    assert at(d) == (5, 18)
    assert d.message == "the right hand may not hold 'spong'"
    assert d.hint == "did you mean 'sponge'?"


@pytest.mark.parametrize(
    ("body", "where"),
    [
        ("skills:\n  s: {start: [can, any]}\n", (5, 15)),
        ("skills:\n  s: {start: {left: sponge}}\n", (5, 21)),
        ("skills:\n  s: {end: [can, '-']}\n", (5, 13)),
        ("skills:\n  s: {end: {right: plate}}\n", (5, 20)),
        ("intentions:\n  i: {when: {left: can}, skill: idle}\n", (5, 20)),
        ("initial: {right: plate}\n", (4, 18)),
    ],
)
def test_objects_a_hand_may_not_hold(body: str, where: tuple[int, int]) -> None:
    d = one(body)
    assert at(d) == where
    assert "hand may not hold" in d.message


def test_state_variable_in_start_is_misplaced() -> None:
    d = one("skills:\n  s: {start: {lamp: on}}\n")
    assert d.hint == "'lamp' is a world-state variable: put it in requires"


def test_hand_in_requires_is_misplaced() -> None:
    d = one("skills:\n  s: {requires: {right: can}}\n")
    assert d.hint == "'right' is a hand: put it in start"


def test_wildcards_in_the_wrong_place() -> None:
    d = one("skills:\n  s: {start: ['-', any]}\n")
    assert d.message == "'-' (unchanged) is not allowed in start of skill 's'"
    assert d.hint == "write 'any' for no requirement"
    d = one("skills:\n  s: {end: [any, '-']}\n")
    assert d.hint == "write '-' for unchanged"
    d = one("initial: {lamp: any}\n")
    assert "not allowed in initial" in d.message


def test_list_form_needs_two_values() -> None:
    d = one("skills:\n  s: {start: [any]}\n")
    assert "exactly 2 values" in d.message
    assert at(d) == (5, 14)


def test_reverse_must_restore_start() -> None:
    d = one(
        """\
        skills:
          pick_can: {start: [any, empty], end: ['-', can], reverse: place_can}
          place_can: {start: [any, can], end: ['-', sponge]}
        """
    )
    assert at(d) == (5, 61)
    assert d.message == (
        "reverse 'place_can' does not undo 'pick_can': the right hand goes from 'empty' to "
        "'can' and must go back to 'empty'"
    )
    assert d.hint == "'place_can' sets it to 'sponge'"


def test_reverse_that_leaves_a_variable_unchanged() -> None:
    d = one(
        """\
        skills:
          off: {requires: {lamp: on}, effects: {lamp: off}, reverse: noop}
          noop: {}
        """
    )
    assert d.hint == "'noop' leaves it unchanged"


def test_forward_start_must_name_the_changed_variable() -> None:
    d = one(
        """\
        skills:
          pick_can: {end: ['-', can], reverse: place_can}
          place_can: {start: [any, can], end: ['-', empty]}
        """
    )
    assert "does not say what the right hand holds before" in d.message


def test_good_reverse_pairs_are_accepted() -> None:
    s = parse_scenario(
        HEAD
        + dedent(
            """\
            skills:
              pick_can: {start: [any, empty], end: ['-', can], reverse: place_can}
              place_can: {start: [any, can], end: ['-', empty], reverse: pick_can}
              off: {requires: {lamp: on}, effects: {lamp: off}, reverse: on_again}
              on_again: {requires: {lamp: off}, effects: {lamp: on}}
            """
        )
    )
    assert s.skills["pick_can"].reverse == "place_can"


def test_on_interrupt_reverse_without_reverse() -> None:
    d = one("skills:\n  s: {on_interrupt: reverse}\n")
    assert at(d) == (5, 21)
    assert d.message == "on_interrupt: reverse but skill 's' has no reverse"


def test_reverse_naming_a_motion_skill() -> None:
    d = one("skills:\n  s: {reverse: wave}\n  wave: {kind: motion}\n")
    assert at(d) == (5, 16)
    assert d.message == "reverse 'wave' of 's' is a motion skill"


def test_motion_skill_with_a_reverse() -> None:
    d = one("skills:\n  wave: {kind: motion, reverse: s}\n  s: {}\n")
    assert d.message == "'wave' is a motion skill and cannot have a reverse"


def test_unreachable_start_is_a_warning_only() -> None:
    text = HEAD + "skills:\n  brush: {start: [plate, sponge]}\n  lamp: {requires: {lamp: off}}\n"
    scenario, diagnostics = _scenario_from_text(text, "s.yaml")
    assert scenario is not None
    assert [d.severity for d in diagnostics] == [Severity.WARNING, Severity.WARNING]
    assert str(diagnostics[0]) == (
        "s.yaml:5:18: warning: the start condition of 'brush' (left: plate, right: sponge) is "
        "never reached from initial (no sequence of skills leads there: check initial and the "
        "other skills' end)"
    )
    assert at(diagnostics[1]) == (6, 20)
    parse_scenario(text)  # does not raise


def test_reachable_through_non_resolvable_skills_is_no_warning() -> None:
    text = HEAD + dedent(
        """\
        skills:
          get_plate: {start: [empty, any], end: [plate, '-'], resolvable: false}
          pick_sponge: {start: [any, empty], end: ['-', sponge]}
          brush: {start: [plate, sponge]}
        """
    )
    assert _scenario_from_text(text, "s.yaml")[1] == []


def test_intention_with_no_skill() -> None:
    d = one("intentions:\n  waving: {}\n")
    assert at(d) == (5, 11)
    assert d.message == "intention 'waving' has no skill"
    d = one("intentions:\n  waving:\n")
    assert d.message == "intention 'waving' has no skill"
    d = one("intentions:\n  waving: {when: {right: can}}\n")
    assert d.message == "intention 'waving' has no skill"
    d = one("intentions:\n  waving: {cancel: false}\n")
    assert d.message == "intention 'waving' has no skill (cancel is false)"
    d = one("intentions:\n  waving: []\n")
    assert d.message == "intention 'waving' has no cases"


def test_case_with_skill_and_cancel() -> None:
    d = one("intentions:\n  x: {skill: idle, cancel: true}\n")
    assert "both a skill and cancel" in d.message


def test_unknown_case_key_did_you_mean() -> None:
    d = one("intentions:\n  x: {skil: idle}\n")
    assert d.message == "unknown key 'skil' in intention 'x'"
    assert d.hint == "did you mean 'skill'?"


def test_scalar_intention_gets_a_hint() -> None:
    d = one("intentions:\n  x: idle\n")
    assert d.hint == "write {skill: idle}"


def test_initial_must_give_valid_values() -> None:
    d = one("initial: {lamp: dim}\n")
    assert at(d) == (4, 17)
    assert d.message == "'dim' is not a value of 'lamp'"


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("skills:\n  s: {kind: gesture}\n", "kind of skill 's' cannot be 'gesture'"),
        ("skills:\n  s: {arm: both}\n", "arm of skill 's' cannot be 'both'"),
        ("skills:\n  s: {on_interrupt: stop}\n", "on_interrupt of skill 's' cannot be 'stop'"),
        ("skills:\n  s: {policy: {type: ack}}\n", "policy type of skill 's' cannot be 'ack'"),
    ],
)
def test_enumerations_with_hints(body: str, message: str) -> None:
    d = one(body)
    assert d.message == message
    assert d.hint


def test_policy_type_did_you_mean() -> None:
    assert one("skills:\n  s: {policy: {type: difusion}}\n").hint == "did you mean 'diffusion'?"


def test_state_declaration_errors() -> None:
    text = "scenario: d\nstate: {left: [a], door: [], fan: [on, on], Bad: [x], mode: [any, 'a b']}"
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text)
    messages = [d.message for d in info.value.errors]
    assert "'left' is a hand, not a state variable" in messages
    assert "state variable 'door' needs at least one value" in messages
    assert "value 'on' listed twice for 'fan'" in messages
    assert "invalid state variable 'Bad'" in messages
    assert "'any' cannot be a state value" in messages
    assert "invalid value 'a b' of 'mode'" in messages


def test_hands_declaration_errors() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario("scenario: d\nhands: {left: [plate, plate, any, Big]}\n")
    messages = [d.message for d in info.value.errors]
    assert messages == [
        "object 'plate' listed twice for the left hand",
        "'any' cannot be an object",
        "invalid object of the left hand 'Big'",
    ]


def test_a_script_is_not_a_scenario() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario("scenario: ../dining.yaml\n")
    assert "this file is a script" in info.value.errors[0].message


def test_on_interrupt_reverse_with_null_reverse() -> None:
    d = one("skills:\n  s: {reverse: null, on_interrupt: reverse}\n")
    assert d.message == "on_interrupt: reverse but skill 's' has no reverse"
