"""``hands: {left: cloth}`` is one mistake: one error saying ``write [cloth]``, and no knock-on errors."""

from __future__ import annotations

import pytest

from rhino_bt.dsl import parse_scenario
from rhino_bt.errors import ScenarioError

SCENARIO = """\
scenario: s
hands: {left: cloth}
initial: {left: cloth}
skills:
  pick_cloth: {arm: left, start: [empty, any], end: [cloth, '-']}
  place_cloth: {arm: left, start: [cloth, any], end: [empty, '-']}
intentions:
  pointing_cloth: {when: {left: empty}, skill: pick_cloth}
"""


def test_a_hand_with_one_object_unbracketed_is_one_error_with_the_fix() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(SCENARIO, "s.yaml")
    assert [str(d) for d in info.value.diagnostics] == [
        "s.yaml:2:15: error: expected a list for hands.left, found 'cloth' "
        "(write [cloth]: hands.left lists the objects the left hand may hold)"
    ]


def test_a_state_variable_with_one_value_unbracketed_is_one_error() -> None:
    text = "scenario: s\nstate:\n  lamp: on, off\ninitial: {lamp: off}\n"
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "s.yaml")
    assert [d.hint for d in info.value.diagnostics] == ["write [on, off]: state.lamp lists every value 'lamp' may take"]
