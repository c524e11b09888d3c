"""A YAML syntax error carries its likely cause and the line where it probably is."""

from __future__ import annotations

import pytest

from rhino_bt.dsl import parse_scenario
from rhino_bt.errors import ScenarioError

CASES = {
    "a key indented under a value, after a dedented key": (
        "scenario: s\nskills:\n  pick:\n    arm: right\n    policy: scripted\n  checkpoint: a\n      nominal_s: 5\n",
        7,
        "indentation: line 7 (6 spaces) is deeper than 'checkpoint' on line 6 (2 spaces)",
    ),
    "a key dedented out of its map": (
        "scenario: s\nskills:\n  pick_can:\n    arm: right\n  start: [any, empty]\n    end: ['-', can]\n",
        6,
        "line 6 (4 spaces) is deeper than line 5 (2 spaces)",
    ),
    "a key that lines up with nothing": (
        "scenario: s\nhands:\n  left: [plate]\n right: [can]\n",
        4,
        "line 4 is indented 1 space, which lines up with no key above it (2 spaces on line 3, 0 spaces on line 2)",
    ),
    "a missing colon": (
        "scenario: s\nhands\n  left: [plate]\n",
        3,
        "a missing ':' on line 2: write 'hands:'",
    ),
    "a missing space after the colon": (
        "scenario: s\nrobot:h1\nworld: dining\n",
        3,
        "a missing space on line 2: write 'robot: h1'",
    ),
    "a ': ' in a plain value": (
        "scenario: s\ntitle: dining: the waiter\n",
        2,
        "a second ': ' on line 2: put the value in quotes",
    ),
    "an unclosed bracket": (
        "scenario: s\nhands: {left: [plate, right: [can]}\n",
        2,
        "the '[' at line 2, column 15 is closed by '}' on line 2: write ']'",
    ),
    "an unclosed brace": (
        "scenario: s\nhands: {left: [plate], right: [can]\nskills: {}\n",
        3,
        "the '{' at line 2, column 8 is not closed before line 3: add '}'",
    ),
    "an unclosed quote": (
        'scenario: s\ntitle: "the waiter\nskills: {}\n',
        4,
        "the quote at line 2, column 8 is never closed",
    ),
    "a list item among keys": (
        "scenario: s\nskills:\n  a: {}\n  - b\n",
        4,
        "a list item among the keys of the map at line 3",
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_syntax_error_hint_names_the_likely_cause_and_line(name: str) -> None:
    text, line, hint = CASES[name]
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "s.yaml")
    (diagnostic,) = info.value.diagnostics
    assert diagnostic.mark.line == line  # where the parser noticed; the hint says where it probably is
    assert diagnostic.message.startswith("invalid YAML: ")
    assert hint in diagnostic.hint
