"""The occupancy graph: states, transitions, the cheapest plan, ties, refusals."""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import pytest

from rhino_bt.dsl import load_scenario, parse_scenario
from rhino_bt.errors import ScenarioError
from rhino_bt.occupancy import OccupancyGraph, State, initial_state, reachable_states

ROOT = Path(__file__).resolve().parent.parent


def dining_state(left: str, right: str) -> State:
    return State(("left", "right"), (left, right))


def test_state_meets_and_apply() -> None:
    s = dining_state("empty", "can")
    assert s.meets({"right": "can"})
    assert not s.meets({"left": "plate"})
    assert s.apply({"right": "empty"}) == dining_state("empty", "empty")
    assert s.apply({}) is s


def test_graph_has_one_skill_per_edge_weighted_by_nominal_s() -> None:
    scenario = load_scenario(ROOT / "scenarios" / "dining.yaml")
    g = OccupancyGraph(scenario).graph
    assert isinstance(g, nx.DiGraph)
    for _, _, data in g.edges(data=True):
        skill = scenario.skills[data["skill"]]
        assert data["weight"] == skill.nominal_s
        assert skill.resolvable  # skills needing the human's part are never edges
    assert set(g.nodes) == reachable_states(scenario)


def test_washing_plan_inserts_pick_sponge_then_brush() -> None:
    scenario = load_scenario(ROOT / "scenarios" / "dining.yaml")
    graph = OccupancyGraph(scenario)
    brush = scenario.skills["brush_with_sponge"]
    assert graph.plan(dining_state("plate", "empty"), brush.precondition) == ("pick_sponge",)
    # the can must go first: place it, then pick the sponge
    assert graph.plan(dining_state("plate", "can"), brush.precondition) == ("place_can", "pick_sponge")
    assert graph.plan(dining_state("plate", "sponge"), brush.precondition) == ()


def test_no_path_gives_none() -> None:
    scenario = load_scenario(ROOT / "scenarios" / "dining.yaml")
    graph = OccupancyGraph(scenario)
    # nothing the robot can do alone puts a can in the left hand
    assert graph.plan(initial_state(scenario), {"left": "can"}) is None


TIE = """\
scenario: tie
hands: {left: [], right: [a, b, c]}
skills:
  zeta_grab: {start: [any, empty], end: ['-', a], nominal_s: 2}
  alpha_grab: {start: [any, empty], end: ['-', a], nominal_s: 2}
  step_one: {start: [any, empty], end: ['-', b], nominal_s: 1}
  step_two: {start: [any, b], end: ['-', c], nominal_s: 1}
  direct_c: {start: [any, empty], end: ['-', c], nominal_s: 2}
  show: {kind: motion, start: [any, a]}
intentions:
  go: {skill: show}
"""


def test_cost_ties_break_by_fewer_skills_then_names() -> None:
    scenario = parse_scenario(TIE, "tie.yaml")
    holding_nothing = State(("left", "right"), ("empty", "empty"))
    for _ in range(3):  # a fresh graph each time: the choice does not depend on history
        graph = OccupancyGraph(parse_scenario(TIE, "tie.yaml"))
        assert graph.plan(holding_nothing, {"right": "a"}) == ("alpha_grab",)  # equal cost, by name
        assert graph.plan(holding_nothing, {"right": "c"}) == ("direct_c",)  # 2 = 1 + 1, fewer skills
    assert OccupancyGraph(scenario).plan(holding_nothing, {"right": "b"}) == ("step_one",)


def test_plan_through_world_state() -> None:
    text = """\
scenario: lamp
hands: {left: [], right: [tool]}
state: {lamp: [on, off]}
initial: {lamp: on}
skills:
  pick_tool: {start: [any, empty], end: ['-', tool], nominal_s: 2}
  switch_off: {start: [any, tool], requires: {lamp: on}, effects: {lamp: off}, nominal_s: 3}
  read: {kind: motion, start: [any, tool], requires: {lamp: off}}
intentions:
  reading: {skill: read}
"""
    scenario = parse_scenario(text, "lamp.yaml")
    graph = OccupancyGraph(scenario)
    start = initial_state(scenario)
    assert start.as_dict() == {"left": "empty", "right": "empty", "lamp": "on"}
    assert graph.plan(start, scenario.skills["read"].precondition) == ("pick_tool", "switch_off")


LAMP = """\
scenario: lamp_toggle
hands: {left: [], right: []}
state: {lamp: [on, off]}
skills:
  toggle_lamp: {arm: left, start: [empty, any], effects: {lamp: toggle}, nominal_s: 5}
intentions:
  lie_down: [{when: {lamp: on}, skill: toggle_lamp}]
  sit_up: [{when: {lamp: off}, skill: toggle_lamp}]
"""


def test_toggle_effect_flips_a_two_valued_variable_both_ways() -> None:
    scenario = parse_scenario(LAMP, "lamp.yaml")
    start = initial_state(scenario)
    assert start["lamp"] == "on"  # the first listed value by default
    states = reachable_states(scenario)
    assert {s["lamp"] for s in states} == {"on", "off"}
    graph = OccupancyGraph(scenario)
    assert graph.plan(start, {"lamp": "off"}) == ("toggle_lamp",)


def test_toggle_on_a_variable_with_three_values_is_an_error() -> None:
    text = LAMP.replace("[on, off]", "[on, off, dim]")
    with pytest.raises(ScenarioError) as error:
        parse_scenario(text, "lamp.yaml")
    assert any("exactly two values" in d.message and d.mark.line == 5 for d in error.value.errors)
