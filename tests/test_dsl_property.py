"""Property: any text is either a valid scenario or a ScenarioError with marked diagnostics."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rhino_bt.dsl import parse_scenario
from rhino_bt.errors import ScenarioError
from rhino_bt.scenario import Scenario

NAMES = st.sampled_from(
    ["pick_can", "place_can", "wave", "idle", "can", "plate", "sponge", "lamp", "on", "off",
     "any", "empty", "-", "x", "Bad", "7", "left", "right", "yes", ""]
)  # fmt: skip
WORDS = st.one_of(NAMES, st.text(alphabet="abcxyz_-:{}[],'\" \t#&*!|>0123456789.", max_size=8))
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def hand_value(draw: st.DrawFn) -> str:
    return draw(st.sampled_from(["any", "empty", "'-'", "can", "plate", "sponge", "cna"]))


@st.composite
def skill_text(draw: st.DrawFn, name: str) -> str:
    parts: list[str] = []
    if draw(st.booleans()):
        parts.append(f"kind: {draw(st.sampled_from(['manipulation', 'motion', 'idle', 'dance']))}")
    if draw(st.booleans()):
        parts.append(f"start: [{hand_value(draw)}, {hand_value(draw)}]")
    if draw(st.booleans()):
        parts.append(f"end: {{right: {hand_value(draw)}}}")
    if draw(st.booleans()):
        parts.append(f"requires: {{lamp: {draw(st.sampled_from(['on', 'off', 'dim']))}}}")
    if draw(st.booleans()):
        parts.append(f"effects: {{lamp: {draw(st.sampled_from(['on', 'off', '-']))}}}")
    if draw(st.booleans()):
        parts.append(f"reverse: {draw(NAMES)}")
    if draw(st.booleans()):
        parts.append(f"on_interrupt: {draw(st.sampled_from(['reverse', 'finish', 'stop']))}")
    if draw(st.booleans()):
        parts.append(f"nominal_s: {draw(st.sampled_from(['1', '0', '-2', '3.5', 'true', 'x']))}")
    if draw(st.booleans()):
        parts.append(f"resolvable: {draw(st.sampled_from(['true', 'false', 'on']))}")
    if draw(st.booleans()):
        parts.append(f"policy: {{type: {draw(st.sampled_from(['act', 'timed', 'ack']))}}}")
    return f"  {name}: {{{', '.join(parts)}}}"


@st.composite
def intention_text(draw: st.DrawFn, name: str) -> str:
    form = draw(st.integers(0, 3))
    if form == 0:
        return f"  {name}: {{skill: {draw(NAMES)}}}"
    if form == 1:
        return f"  {name}: {{cancel: {draw(st.sampled_from(['true', 'false', 'yes']))}}}"
    if form == 2:
        return f"  {name}: {{}}"
    cases = [
        f"    - {{when: {{right: {hand_value(draw)}}}, skill: {draw(NAMES)}}}" for _ in range(draw(st.integers(1, 3)))
    ]
    return f"  {name}:\n" + "\n".join(cases)


@st.composite
def scenario_text(draw: st.DrawFn) -> str:
    lines = [f"scenario: {draw(st.sampled_from(['demo', 'Demo', '1x', 'demo_2']))}"]
    left = draw(st.lists(st.sampled_from(["plate", "can", "empty", "Bad"]), max_size=3))
    right = draw(st.lists(st.sampled_from(["can", "sponge", "plate"]), max_size=3))
    lines.append(f"hands: {{left: [{', '.join(left)}], right: [{', '.join(right)}]}}")
    if draw(st.booleans()):
        lines.append("state: {lamp: [on, off]}")
    if draw(st.booleans()):
        lines.append(f"initial: {{right: {hand_value(draw)}}}")
    if draw(st.booleans()):
        lines.append(f"rate_hz: {draw(st.sampled_from(['30', '0', '2000', 'fast']))}")
    lines.append("skills:")
    skill_names = draw(st.lists(NAMES, max_size=5))
    lines.extend(draw(skill_text(n or "s")) for n in skill_names)
    lines.append("intentions:")
    intention_names = draw(st.lists(NAMES, max_size=4))
    lines.extend(draw(intention_text(n or "i")) for n in intention_names)
    text = "\n".join(lines) + "\n"
    for _ in range(draw(st.integers(0, 2))):  # sometimes break it
        at = draw(st.integers(0, len(text)))
        if draw(st.booleans()):
            text = text[:at] + draw(WORDS) + text[at:]
        else:
            text = text[:at] + text[at + draw(st.integers(1, 5)) :]
    return text


def check(text: str) -> None:
    try:
        scenario = parse_scenario(text, "gen.yaml")
    except ScenarioError as exc:
        assert exc.diagnostics, "a ScenarioError carries its diagnostics"
        for diagnostic in exc.diagnostics:
            assert diagnostic.mark.line >= 1, str(diagnostic)
            assert diagnostic.mark.col >= 1, str(diagnostic)
            assert diagnostic.mark.file == "gen.yaml"
            assert str(diagnostic).startswith("gen.yaml:")
    else:
        assert isinstance(scenario, Scenario)
        assert "idle" in scenario.skills and "idle" in scenario.intentions


@SETTINGS
@given(scenario_text())
def test_generated_scenarios_accept_or_reject_cleanly(text: str) -> None:
    check(text)


@SETTINGS
@given(st.text(max_size=200))
def test_arbitrary_text_accepts_or_rejects_cleanly(text: str) -> None:
    check(text)


@SETTINGS
@given(
    st.lists(
        st.sampled_from(
            [
                "scenario: d",
                "skills:",
                "  a: {}",
                "  - x",
                "k: [",
                "\t",
                ":",
                "&a b",
                "*a",
                "? x",
                "--- ",
                "...",
                "!!str x",
                "%YAML 1.1",
            ]
        ),
        max_size=8,
    )
)
def test_yaml_fragments_accept_or_reject_cleanly(lines: list[str]) -> None:
    check("\n".join(lines))
