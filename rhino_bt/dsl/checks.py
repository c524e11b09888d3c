"""Checks across skills: reverse pairs that must undo each other, reachable start conditions."""

from __future__ import annotations

from collections.abc import Set

from rhino_bt.dsl.reader import Reader
from rhino_bt.occupancy import StateSpaceTooLarge, reachable_states
from rhino_bt.scenario import HANDS, TOGGLE, Scenario, Skill

MAX_STATES = 200_000
"""The reachability warning is skipped for scenarios with more reachable states than this."""


def check_scenario(r: Reader, scenario: Scenario, conditions_ok: Set[str]) -> None:
    """Run the cross-skill checks, reporting to ``r``.

    Args:
        r: the reader (its errors so far decide whether reachability is checked).
        scenario: the scenario as read.
        conditions_ok: the skills whose start, end, requires and effects read without error.
    """
    for skill in scenario.skills.values():
        reverse = scenario.skills.get(skill.reverse) if skill.reverse else None
        if reverse is None or not skill.is_manipulation or not reverse.is_manipulation:
            continue
        if skill.name in conditions_ok and reverse.name in conditions_ok:
            _check_undo(r, skill, reverse)
    if r.error_count == 0:
        _check_reachable(r, scenario)


def _label(variable: str) -> str:
    return f"the {variable} hand" if variable in HANDS else f"'{variable}'"


def _check_undo(r: Reader, forward: Skill, reverse: Skill) -> None:
    """For each variable the forward skill changes, the reverse must restore its start value."""
    where = forward.marks.get("reverse", forward.mark)
    pre = forward.precondition
    undo = reverse.transition
    for variable, after in forward.transition.items():
        before = pre.get(variable)
        if before == after or (after == TOGGLE and undo.get(variable) == TOGGLE):
            continue  # a toggle is undone by a toggle
        if before is None:
            key = "start" if variable in HANDS else "requires"
            r.error(
                where,
                f"'{reverse.name}' cannot undo '{forward.name}': the {key} of "
                f"'{forward.name}' does not say what {_label(variable)} holds before",
                f"give {_label(variable)} a value in the {key} of '{forward.name}'",
            )
        elif undo.get(variable) != before:
            got = undo.get(variable)
            does = f"sets it to '{got}'" if got is not None else "leaves it unchanged"
            r.error(
                where,
                f"reverse '{reverse.name}' does not undo '{forward.name}': "
                f"{_label(variable)} goes from '{before}' to '{after}' and must go back to "
                f"'{before}'",
                f"'{reverse.name}' {does}",
            )


def _check_reachable(r: Reader, scenario: Scenario) -> None:
    try:
        reachable = reachable_states(scenario, limit=MAX_STATES)
    except StateSpaceTooLarge:
        return  # too many states to enumerate at load time: the warning is skipped
    for skill in scenario.skills.values():
        condition = skill.precondition
        if not condition or any(state.meets(condition) for state in reachable):
            continue
        key = "start" if "start" in skill.marks else "requires"
        where = skill.marks.get(key, skill.mark)
        shown = ", ".join(f"{k}: {v}" for k, v in condition.items())
        r.warn(
            where,
            f"the start condition of '{skill.name}' ({shown}) is never reached from initial",
            "no sequence of skills leads there: check initial and the other skills' end",
        )
