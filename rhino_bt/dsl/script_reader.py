"""Building a :class:`~rhino_bt.scenario.Script` (an intention timeline) from YAML nodes."""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType

from yaml.nodes import MappingNode, Node, SequenceNode

from rhino_bt.dsl.reader import Entry, Reader, describe
from rhino_bt.dsl.scenario_reader import Domains, read_assignment
from rhino_bt.errors import Diagnostic, Mark, did_you_mean
from rhino_bt.scenario import (
    TAKE_WITHIN_S,
    DisturbEvent,
    Expectation,
    ExpectedResult,
    HandNearEvent,
    IntentionEvent,
    OutcomeEvent,
    PeopleSpec,
    PerceptionLostEvent,
    Scenario,
    Script,
    SkillResult,
    TakeEvent,
    TimelineEvent,
)
from rhino_bt.worlds import DISTURB_OBJECTS, TAKE_OBJECTS

SCRIPT_KEYS = ("scenario", "duration_s", "people", "timeline", "expect")
EVENT_KINDS = ("intention", "hand_near_s", "perception_lost_s", "outcome", "disturb", "take")
HOLD_KINDS = ("intention", "disturb")
DISTURB_HOLD_S = 2.0
EVENT_KEYS = ("t", *EVENT_KINDS, "hold_s", "within_s")
EXPECT_KEYS = ("skills", "results", "final", "refused")
OUTCOME_RESULTS = ("success", "timeout", "failed")
EXPECT_RESULTS = tuple(r.value for r in SkillResult)

OpenScenario = Callable[[Path, str], tuple[Scenario | None, list[Diagnostic]]]
"""Loads a scenario file: (path to open, name to show) -> (scenario or None, diagnostics)."""


def scenario_path(base_dir: Path, written: str) -> tuple[Path, str]:
    """Where a script's ``scenario:`` points: the path to open and the name to show."""
    joined = os.path.normpath(os.path.join(str(base_dir), written))
    return Path(joined), joined


def read_script(
    r: Reader, root: Node, base_dir: Path, open_scenario: OpenScenario
) -> tuple[Script | None, list[Diagnostic]]:
    """Build a script, loading its scenario relative to ``base_dir``.

    Returns:
        The script (None when it or its scenario is unusable) and the scenario file's own
        diagnostics (the script's go to ``r``).
    """
    if not isinstance(root, MappingNode):
        r.error(
            root,
            f"expected a map at the top of the script, found {describe(root)}",
            "a script starts with 'scenario: PATH.yaml'",
        )
        return None, []
    top = r.mapping(root, "the script")
    if top is None:  # pragma: no cover - root is a map
        return None, []
    r.known_keys(top, SCRIPT_KEYS, "the script")

    scenario: Scenario | None = None
    scenario_diags: list[Diagnostic] = []
    if "scenario" not in top:
        r.error(
            root,
            "missing key 'scenario' (the scenario file, relative to this script)",
            "add e.g. 'scenario: ../dining.yaml'",
        )
    else:
        node = top["scenario"].value
        written = r.string(node, "scenario")
        if written is not None:
            path, shown = scenario_path(base_dir, written)
            if not path.is_file():
                what = "is a directory" if path.is_dir() else "no such scenario file"
                r.error(
                    node,
                    f"{what}: '{written}' ({shown})",
                    "the path is relative to the script's folder",
                )
            else:
                scenario, scenario_diags = open_scenario(path, shown)

    duration_s: float | None = None
    if "duration_s" not in top:
        r.error(root, "missing key 'duration_s' (how long the run lasts)", "add e.g. 'duration_s: 40'")
    else:
        duration_s = r.number(top["duration_s"].value, "duration_s", low=0.0, low_open=True)

    people = PeopleSpec()
    if "people" in top:
        people = _read_people(r, top["people"])

    timeline: list[TimelineEvent] = []
    if "timeline" in top:
        items = r.sequence(top["timeline"].value, "timeline")
        for item in items or []:
            event = _read_event(r, item, duration_s, scenario)
            if event is not None:
                timeline.append(event)
    timeline.sort(key=lambda e: e.t)

    expect: Expectation | None = None
    if "expect" in top:
        expect = _read_expect(r, top["expect"].value, scenario)

    if scenario is None or duration_s is None:
        return None, scenario_diags
    script = Script(
        scenario=scenario,
        duration_s=duration_s,
        timeline=tuple(timeline),
        expect=expect,
        people=people,
        source=r.file,
        mark=r.mark(root),
    )
    return script, scenario_diags


def _read_people(r: Reader, entry: Entry) -> PeopleSpec:
    entries = r.mapping(entry.value, "people")
    if entries is None:
        return PeopleSpec()
    r.known_keys(entries, ("seed",), "people")
    if "seed" in entries:
        seed = r.integer(entries["seed"].value, "people.seed", minimum=0)
        if seed is not None:
            return PeopleSpec(seed=seed)
    return PeopleSpec()


def _check_name(r: Reader, node: Node, what: str, kind: str, names: tuple[str, ...] | None) -> str | None:
    name = r.name(node, what)
    if name is not None and names is not None and name not in names:
        r.error(node, f"unknown {kind} '{name}'", did_you_mean(name, names))
        return None
    return name


def _read_event(r: Reader, node: Node, duration_s: float | None, scenario: Scenario | None) -> TimelineEvent | None:
    entries = r.mapping(node, "a timeline event")
    if entries is None:
        return None
    mark = r.mark(node)
    r.known_keys(entries, EVENT_KEYS, "a timeline event")
    t: float | None = None
    if "t" not in entries:
        r.error(node, "timeline event without 't' (its time in seconds)")
    else:
        t = r.number(entries["t"].value, "t", low=0.0)
        if t is not None and duration_s is not None and t > duration_s:
            r.error(
                entries["t"].value,
                f"t = {t:g} is after the end of the run",
                f"duration_s is {duration_s:g}",
            )
            t = None
    kinds = [k for k in entries if k in EVENT_KINDS]
    if not kinds:
        r.error(node, "timeline event says nothing happens", "give one of: " + ", ".join(EVENT_KINDS))
        return None
    for extra in kinds[1:]:
        r.error(
            entries[extra].key_node,
            f"timeline event has both '{kinds[0]}' and '{extra}'",
            "write one event per line",
        )
    kind = kinds[0]
    if "hold_s" in entries and kind not in HOLD_KINDS:
        r.error(
            entries["hold_s"].key_node,
            "hold_s belongs to intention events only",
            "and to disturb events",
        )
    if "within_s" in entries and kind != "take":
        r.error(entries["within_s"].key_node, "within_s belongs to take events only")
    skills = tuple(scenario.skills) if scenario is not None else None
    intentions = tuple(scenario.intentions) if scenario is not None else None
    value = entries[kind].value
    event: TimelineEvent | None = None
    if kind == "intention":
        name = _check_name(r, value, "intention", "intention", intentions)
        hold_s = _optional_s(r, entries, "hold_s", 1.0)
        if name is not None and hold_s is not None and t is not None:
            event = IntentionEvent(t=t, intention=name, hold_s=hold_s, mark=mark)
    elif kind in ("disturb", "take"):
        event = _read_offered(r, kind, entries, value, t, scenario, mark)
    elif kind in ("hand_near_s", "perception_lost_s"):
        seconds = r.number(value, kind, low=0.0, low_open=True)
        if seconds is not None and t is not None:
            cls = HandNearEvent if kind == "hand_near_s" else PerceptionLostEvent
            event = cls(t=t, duration_s=seconds, mark=mark)
    else:
        fields = r.mapping(value, "outcome")
        if fields is None:
            return None
        r.known_keys(fields, ("skill", "result"), "outcome")
        skill: str | None = None
        result: str | None = None
        if "skill" not in fields:
            r.error(value, "outcome without 'skill'")
        else:
            skill = _check_name(r, fields["skill"].value, "skill", "skill", skills)
        if "result" not in fields:
            r.error(value, "outcome without 'result'", "one of: " + ", ".join(OUTCOME_RESULTS))
        else:
            result = r.choice(fields["result"].value, "outcome result", OUTCOME_RESULTS)
        if skill is not None and result is not None and t is not None:
            event = OutcomeEvent(t=t, skill=skill, result=SkillResult(result), mark=mark)
    return event


def _offered(scenario: Scenario | None, worlds_of: Mapping[str, str]) -> tuple[str, ...]:
    """The names of ``worlds_of`` (name -> its world) that the scenario's world has; every name
    when the scenario could not be read."""
    if scenario is None:
        return tuple(worlds_of)
    return tuple(name for name, world in worlds_of.items() if world == scenario.world)


def _suggest(name: str, worlds_of: Mapping[str, str], what: str, scenario: Scenario | None) -> str:
    """A did-you-mean among what the scenario's world offers, else what it offers, else what
    each world offers.

    Args:
        name: what the script wrote.
        worlds_of: every valid name -> the world that has it.
        what: what the names are, plural (``disturbances``).
        scenario: the script's scenario (None when it could not be read).
    """
    offered = _offered(scenario, worlds_of)
    if offered:
        close = did_you_mean(name, offered)
        return close if close.startswith("did you mean") else f"{what} in this world: {', '.join(offered)}"
    by_world: dict[str, list[str]] = {}
    for valid, world in worlds_of.items():
        by_world.setdefault(world, []).append(valid)
    everywhere = "; ".join(f"{world}: {', '.join(names)}" for world, names in by_world.items())
    here = f"the {scenario.world} world has" if scenario is not None and scenario.world else "without a world there are"
    return f"{here} no {what}; the simulated worlds have {everywhere}"


def _this_world(scenario: Scenario) -> str:
    """``this scenario's world is 'office'``, or that it names none, for messages."""
    return f"this scenario's world is '{scenario.world}'" if scenario.world else "this scenario names no world"


def _optional_s(r: Reader, entries: dict[str, Entry], key: str, default: float) -> float | None:
    """An event's optional duration ``key`` (``hold_s``, ``within_s``): positive seconds,
    ``default`` when not given, None when unusable (reported)."""
    if key not in entries:
        return default
    return r.number(entries[key].value, key, low=0.0, low_open=True)


def _read_offered(
    r: Reader, kind: str, entries: dict[str, Entry], value: Node, t: float | None, scenario: Scenario | None, mark: Mark
) -> DisturbEvent | TakeEvent | None:
    """A ``disturb`` or ``take`` event: it names what the scenario's world offers (a disturbance,
    an object the robot hands over) and may say for how long (``hold_s``, ``within_s``)."""
    worlds_of: Mapping[str, str]
    if kind == "disturb":
        worlds_of = {name: world for name, (_, world) in DISTURB_OBJECTS.items()}
        plural, duration, default_s = "disturbances", "hold_s", DISTURB_HOLD_S
    else:
        worlds_of, plural, duration, default_s = TAKE_OBJECTS, "objects to take", "within_s", TAKE_WITHIN_S
    name = r.name(value, kind)
    if name is not None and name not in _offered(scenario, worlds_of):
        hint = _suggest(name, worlds_of, plural, scenario)
        if name not in worlds_of or scenario is None:
            message = f"unknown disturbance '{name}'" if kind == "disturb" else f"the robot hands over no '{name}'"
        elif kind == "disturb":
            obj, world = DISTURB_OBJECTS[name]
            message = f"disturbance '{name}' acts on the {world} world's {obj}; {_this_world(scenario)}"
        else:
            message = f"'{name}' is in the {worlds_of[name]} world; {_this_world(scenario)}"
        r.error(value, message, hint)
        name = None
    seconds = _optional_s(r, entries, duration, default_s)
    if name is None or seconds is None or t is None:
        return None
    if kind == "disturb":
        return DisturbEvent(t=t, kind=name, hold_s=seconds, mark=mark)
    return TakeEvent(t=t, obj=name, within_s=seconds, mark=mark)


def _names(r: Reader, node: Node, what: str, kind: str, names: tuple[str, ...] | None) -> tuple[str, ...] | None:
    items = r.sequence(node, what)
    if items is None:
        return None
    found = [_check_name(r, item, kind, kind, names) for item in items]
    return tuple(n for n in found if n is not None)


def _read_result(r: Reader, entry: Entry) -> ExpectedResult | None:
    """One skill's expected result: a word (its last run) or a list of words (every run, in order)."""
    what = f"result of '{entry.key}'"
    if not isinstance(entry.value, SequenceNode):
        result = r.choice(entry.value, what, EXPECT_RESULTS)
        return None if result is None else SkillResult(result)
    words = [r.choice(item, what, EXPECT_RESULTS) for item in entry.value.value]
    if not words:
        r.error(
            entry.value,
            f"no results listed for '{entry.key}'",
            "list its runs' results in order, e.g. [interrupted, success]",
        )
        return None
    if any(word is None for word in words):
        return None
    return tuple(SkillResult(word) for word in words if word is not None)


def _read_expect(r: Reader, node: Node, scenario: Scenario | None) -> Expectation | None:
    entries = r.mapping(node, "expect")
    if entries is None:
        return None
    r.known_keys(entries, EXPECT_KEYS, "expect")
    skills = tuple(scenario.skills) if scenario is not None else None
    intentions = tuple(scenario.intentions) if scenario is not None else None
    started: tuple[str, ...] | None = None
    if "skills" in entries:
        started = _names(r, entries["skills"].value, "expect.skills", "skill", skills)
    results: dict[str, ExpectedResult] | None = None
    if "results" in entries:
        fields = r.mapping(entries["results"].value, "expect.results")
        if fields is not None:
            results = {}
            for entry in fields.values():
                if skills is not None and entry.key not in skills:
                    r.error(
                        entry.key_node,
                        f"unknown skill '{entry.key}' in expect.results",
                        did_you_mean(entry.key, skills),
                    )
                    continue
                expected = _read_result(r, entry)
                if expected is not None:
                    results[entry.key] = expected
    final: dict[str, str] | None = None
    if "final" in entries and scenario is not None:
        domains = Domains(dict(scenario.hands), dict(scenario.state))
        final, _ = read_assignment(
            r,
            entries["final"].value,
            "expect.final",
            domains,
            domains.variables,
            wildcard=None,
            list_form=False,
        )
    refused: tuple[str, ...] | None = None
    if "refused" in entries:
        refused = _names(r, entries["refused"].value, "expect.refused", "intention", intentions)
    return Expectation(
        skills=started,
        results=None if results is None else MappingProxyType(results),
        final=None if final is None else MappingProxyType(final),
        refused=refused,
        mark=r.mark(node),
    )
