"""Random small scenarios and scripts: rejected with located diagnostics, or run dry keeping
the invariants of docs/semantics.md (checked on the summary and the tick log):

- at most one skill at a time: idle aside, each run starts no earlier than the previous ended;
- the occupancy and state change only on a tick where a run ended with success (a forward
  success applying ``end``/``effects``, or a reverse restoring the start);
- idle never ends a manipulation: no manipulation run ends ``interrupted`` on a tick where
  idle was accepted.
"""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from rhino_bt.dsl import parse_script
from rhino_bt.errors import ScenarioError
from rhino_bt.runtime.log import read_log
from rhino_bt.runtime.session import run_dry
from rhino_bt.scenario import Script

ON_INTERRUPT = (None, "reverse", "return_to_start", "finish", "none")
DURATION_S = 10.0


def _flow(mapping: dict[str, str]) -> str:
    return "{" + ", ".join(f"{k}: {v}" for k, v in mapping.items()) + "}"


HOLDERS = (("left", "plate"), ("right", "can"), ("right", "cup"))
"""(hand, object) pairs a pick/place skill pair may move."""


def _random_condition(draw: st.DrawFn, lamp: bool) -> tuple[dict[str, str], dict[str, str]]:
    hands: dict[str, str] = {}
    for hand, objects in (("left", ("plate",)), ("right", ("can", "cup"))):
        value = draw(st.sampled_from([None, None, "empty", *objects]))
        if value is not None:
            hands[hand] = value
    world: dict[str, str] = {}
    if lamp and draw(st.booleans()):
        world["lamp"] = draw(st.sampled_from(("on", "off")))
    return hands, world


@st.composite
def scenarios(draw: st.DrawFn) -> tuple[str, list[str], list[str]]:
    """(scenario YAML, intention names, skill names).

    Manipulations come as pick/place pairs of one object (each may name the other as its
    reverse) plus a few skills with random conditions and transitions; motions have random
    start conditions.
    """
    lamp = draw(st.booleans())
    specs: dict[str, dict[str, str]] = {}
    pairs = draw(st.lists(st.sampled_from(HOLDERS), min_size=1, max_size=2, unique=True))
    for hand, obj in pairs:
        pick, place = f"pick_{obj}", f"place_{obj}"
        specs[pick] = {"arm": hand, "start": _flow({hand: "empty"}), "end": _flow({hand: obj})}
        specs[place] = {"arm": hand, "start": _flow({hand: obj}), "end": _flow({hand: "empty"})}
        if draw(st.booleans()):
            specs[pick]["reverse"] = place
        if draw(st.booleans()):
            specs[place]["reverse"] = pick
    for i in range(draw(st.integers(0, 2))):
        start, requires = _random_condition(draw, lamp)
        end, effects = _random_condition(draw, lamp)
        specs[f"act{i}"] = {
            "arm": draw(st.sampled_from(("left", "right", "dual"))),
            "start": _flow(start), "end": _flow(end),
            "requires": _flow(requires), "effects": _flow(effects),
        }
    names = list(specs)
    lines = ["scenario: prop", "robot: h1", "hands: {left: [plate], right: [can, cup]}"]
    if lamp:
        lines.append("state: {lamp: [on, off]}")
        lines.append(f"initial: {{left: empty, right: empty, lamp: {draw(st.sampled_from(('on', 'off')))}}}")
    else:
        lines.append("initial: {left: empty, right: empty}")
    lines.append(
        "planner: {window: 5, stable_frames: 8, interrupt_frames: 12, cancel_frames: 8, "
        "cooldown_frames: 10}"
    )
    lines.append("skills:")
    for name, spec in specs.items():
        fields = ["kind: manipulation", *(f"{k}: {v}" for k, v in spec.items())]
        fields.append(f"resolvable: {str(draw(st.booleans())).lower()}")
        fields.append(f"nominal_s: {draw(st.sampled_from((0.6, 1.0, 1.5, 2.5)))}")
        fields.append(f"timeout_s: {draw(st.sampled_from((1.0, 2.0, 4.0)))}")
        fields.append(f"success: {{threshold: 0.85, warmup_s: {draw(st.sampled_from((0.0, 0.3)))}}}")
        mode = draw(st.sampled_from(ON_INTERRUPT))
        if mode is not None and (mode != "reverse" or "reverse" in spec):
            fields.append(f"on_interrupt: {mode}")
        lines.append(f"  {name}: {{{', '.join(fields)}}}")
    motions = [f"m{i}" for i in range(draw(st.integers(0, 2)))]
    for name in motions:
        start, _ = _random_condition(draw, False)
        timeout = draw(st.sampled_from((None, None, 2.0)))
        extra = f", timeout_s: {timeout}" if timeout is not None else ""
        lines.append(f"  {name}: {{kind: motion, arm: right, start: {_flow(start)}{extra}}}")
    lines.append("intentions:")
    lines.append("  idle: {skill: idle}")
    intentions = []
    for skill in [*names, *motions]:
        lines.append(f"  i_{skill}: {{skill: {skill}}}")
        intentions.append(f"i_{skill}")
    lines.append("  cancel: {cancel: true}")
    intentions.append("cancel")
    # now and then a mistake the DSL must report with its line
    mistake = draw(st.sampled_from((None,) * 6 + ("unknown_skill", "bad_number", "bad_reverse")))
    if mistake == "unknown_skill":
        lines.append("  i_typo: {skill: no_such_skill}")
    elif mistake == "bad_number":
        lines.insert(lines.index("skills:") + 1, "  broken: {kind: manipulation, nominal_s: -1}")
    elif mistake == "bad_reverse":
        first = names[0]
        lines.insert(lines.index("skills:") + 1, f"  wrong_undo: {{kind: manipulation, reverse: {first}}}")
    return "\n".join(lines) + "\n", intentions, [*names, *motions]


@st.composite
def cases(draw: st.DrawFn) -> tuple[str, str]:
    """(scenario text, script text)."""
    scenario, intentions, skills = draw(scenarios())
    times = st.integers(0, int(DURATION_S * 10) - 10).map(lambda x: x / 10)
    events = []
    for _ in range(draw(st.integers(2, 8))):
        kind = draw(st.sampled_from(("intention", "intention", "intention", "near", "lost", "outcome")))
        t = draw(times)
        if kind == "intention":
            hold = draw(st.sampled_from((0.3, 0.6, 1.0, 1.5, 3.0)))
            events.append(f"  - {{t: {t}, intention: {draw(st.sampled_from(intentions))}, hold_s: {hold}}}")
        elif kind == "near":
            events.append(f"  - {{t: {t}, hand_near_s: {draw(st.sampled_from((0.1, 0.5, 1.2)))}}}")
        elif kind == "lost":
            events.append(f"  - {{t: {t}, perception_lost_s: {draw(st.sampled_from((0.05, 0.2, 0.6)))}}}")
        else:
            result = draw(st.sampled_from(("timeout", "failed", "success")))
            events.append(f"  - {{t: {t}, outcome: {{skill: {draw(st.sampled_from(skills))}, result: {result}}}}}")
    script = f"scenario: scenario.yaml\nduration_s: {DURATION_S}\ntimeline:\n" + "\n".join(events) + "\n"
    return scenario, script


def check_invariants(script: Script, summary: Any, log: list[dict[str, Any]]) -> None:
    skills = script.scenario.skills
    runs = [r for r in summary.runs if r.role.value != "idle"]
    # 1. at most one skill at a time
    for before, after in pairwise(runs):
        assert before.end_tick is not None, f"{before.skill} never ended but {after.skill} started"
        assert after.start_tick >= before.end_tick, (before.as_dict(), after.as_dict())
    # 2. occupancy changes only where a run ended with success
    success_ticks = {
        r.end_tick for r in runs
        if r.result is not None and r.result.value == "success" and r.role.value != "return_to_start"
    }
    previous = None
    for rec in log:
        now = (rec["occupancy"], rec["state"])
        if previous is not None and now != previous:
            assert rec["tick"] in success_ticks, f"occupancy changed on tick {rec['tick']} without a success"
        previous = now
    assert {**log[-1]["occupancy"], **log[-1]["state"]} == dict(summary.final)
    # 3. idle never ends a manipulation
    idle_ticks = {rec["tick"] for rec in log if rec["accepted"] == "idle"}
    for r in runs:
        if skills[r.skill].is_manipulation and r.result is not None and r.result.value == "interrupted":
            assert r.end_tick not in idle_ticks, f"idle ended {r.skill} on tick {r.end_tick}"


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=cases())
def test_random_scenarios_are_rejected_with_lines_or_keep_the_invariants(
    tmp_path: Path, case: tuple[str, str]
) -> None:
    scenario_text, script_text = case
    (tmp_path / "scenario.yaml").write_text(scenario_text, encoding="utf-8")
    try:
        script = parse_script(script_text, str(tmp_path / "script.yaml"), tmp_path)
    except ScenarioError as error:
        assert error.errors, "a ScenarioError without diagnostics"
        for diagnostic in error.errors:
            assert diagnostic.mark.line >= 1, str(diagnostic)
        event("rejected by the DSL")
        return
    log_path = tmp_path / "log.jsonl"
    summary = run_dry(script, log_path=log_path)
    check_invariants(script, summary, read_log(log_path))
    started = len(summary.skills_started)
    event(f"ran: {'no skill' if not started else 'one skill' if started == 1 else 'several skills'}")
