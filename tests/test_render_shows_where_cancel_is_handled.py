"""The rendered tree says where cancel is handled: a note on AcceptIntention."""

from __future__ import annotations

from pathlib import Path

from rhino_bt import render
from rhino_bt.dsl import load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parent.parent


def test_the_tree_has_a_cancel_note_on_accept_intention() -> None:
    scenario = load_scenario(ROOT / "scenarios" / "office.yaml")
    text = render.dot_text(render.tree_dot(render.compile_for_render(scenario)))
    assert 'n_1_0 [label="AcceptIntention"' in text
    assert "n_1_0 -> cancel_note" in text
    note = next(line for line in text.splitlines() if line.startswith("cancel_note "))
    assert "intention 'cancel' (cancel: true): no branch of its own (rule 4)" in note
    assert "through its 'undo:' child, and the idle leaf runs" in note
    assert "not stopped, finish first (on_interrupt: finish): pick_book" in note


def test_a_scenario_without_cancel_has_no_note() -> None:
    scenario = parse_scenario("scenario: s\nskills: {wave: {kind: motion}}\nintentions: {waving: {skill: wave}}\n")
    assert render.cancel_lines(scenario) == []
    assert "cancel_note" not in render.dot_text(render.tree_dot(render.compile_for_render(scenario)))
