"""Hand occupancy and world state, and the occupancy graph the resolver plans on.

RHINO plans a skill's prerequisites on a graph whose nodes are *occupancy states* (what each
hand holds, and here also the values of the scenario's world variables, such as the lamp) and
whose edges are skills: an edge ``s --pick_can--> s'`` exists when ``pick_can``'s precondition
holds in ``s`` and its transition turns ``s`` into ``s'``. The cheapest path (edge weight
``nominal_s``) from the current state to any state that meets a target's precondition is the
series of prerequisites to run first (rule 7 of docs/semantics.md).

- A :class:`State` is an immutable assignment of one value to every variable of the scenario,
  hands first (``left``, ``right``), then world variables in declaration order.
- Only skills with ``resolvable: true`` become edges; skills that need the human's part
  (``get_plate_from_human``) are never inserted as prerequisites.
- Ties between equally cheap paths are broken deterministically: fewer skills first, then the
  skill names in order, so the same scenario always gives the same plan.

This module knows Scenario types and networkx, nothing of YAML or trees.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from functools import cached_property

import networkx as nx

from rhino_bt.scenario import TOGGLE, Condition, Scenario, Skill, Transition


@dataclass(frozen=True, order=True)
class State:
    """One value per scenario variable: what each hand holds and every world-state value.

    Args:
        variables: the variable names, hands first.
        values: one value per variable, same order.
    """

    variables: tuple[str, ...]
    values: tuple[str, ...]

    @classmethod
    def of(cls, variables: Iterable[str], assignment: Mapping[str, str]) -> State:
        """Build a state from a complete assignment.

        Raises:
            KeyError: when the assignment lacks a variable.
        """
        names = tuple(variables)
        return cls(names, tuple(assignment[name] for name in names))

    def __getitem__(self, variable: str) -> str:
        return self.values[self.variables.index(variable)]

    def as_dict(self) -> dict[str, str]:
        """The state as a plain dict, in variable order (for logs and summaries)."""
        return dict(zip(self.variables, self.values, strict=True))

    def meets(self, condition: Condition) -> bool:
        """True when every variable the condition names has the required value."""
        return all(self[name] == value for name, value in condition.items())

    def apply(self, transition: Transition) -> State:
        """The state after a transition (variables it does not name keep their value)."""
        if not transition:
            return self
        return State(
            self.variables,
            tuple(transition.get(n, v) for n, v in zip(self.variables, self.values, strict=True)),
        )

    def restrict(self, variables: Iterable[str]) -> dict[str, str]:
        """The values of some variables only, e.g. the hands."""
        return {name: self[name] for name in variables}

    def __str__(self) -> str:
        return "[" + ", ".join(self.values) + "]"


def apply_transition(scenario: Scenario, state: State, transition: Transition) -> State:
    """The state after a skill's transition, with ``toggle`` effects resolved.

    Args:
        scenario: the scenario (its domains say what a toggle flips to).
        state: the state before.
        transition: the skill's end and effects.
    """
    if TOGGLE not in transition.values():
        return state.apply(transition)
    concrete = {}
    for name, value in transition.items():
        if value == TOGGLE and value not in scenario.domain(name):
            first, second = scenario.domain(name)
            value = second if state[name] == first else first
        concrete[name] = value
    return state.apply(concrete)


def initial_state(scenario: Scenario) -> State:
    """The scenario's initial state."""
    return State.of(scenario.variables, scenario.initial)


def all_states(scenario: Scenario) -> Iterator[State]:
    """Every combination of values (the graph's potential nodes), in a fixed order."""
    variables = scenario.variables
    domains = [scenario.domain(v) for v in variables]

    def rec(i: int, prefix: tuple[str, ...]) -> Iterator[State]:
        if i == len(domains):
            yield State(variables, prefix)
            return
        for value in domains[i]:
            yield from rec(i + 1, (*prefix, value))

    yield from rec(0, ())


def successors(scenario: Scenario, state: State, *, resolvable_only: bool) -> Iterator[tuple[Skill, State]]:
    """The skills that can start in ``state`` and the state each leaves on success.

    Args:
        scenario: the scenario.
        state: where the robot is.
        resolvable_only: keep only skills the resolver may insert.
    """
    for skill in scenario.skills.values():
        if resolvable_only and not skill.resolvable:
            continue
        if not skill.transition or not state.meets(skill.precondition):
            continue
        after = apply_transition(scenario, state, skill.transition)
        if after != state:
            yield skill, after


class StateSpaceTooLarge(ValueError):
    """A scenario has more reachable states than a caller is willing to enumerate."""


def reachable_states(
    scenario: Scenario, start: State | None = None, *, resolvable_only: bool = False, limit: int | None = None
) -> set[State]:
    """Every state some sequence of successful skills can lead to from ``start``.

    Args:
        scenario: the scenario.
        start: the starting state; the scenario's initial state when None.
        resolvable_only: follow only the skills the resolver may insert.
        limit: give up once more states than this are found.

    Raises:
        StateSpaceTooLarge: past ``limit``.
    """
    origin = start if start is not None else initial_state(scenario)
    seen = {origin}
    frontier = [origin]
    while frontier:
        state = frontier.pop()
        for _, after in successors(scenario, state, resolvable_only=resolvable_only):
            if after not in seen:
                seen.add(after)
                if limit is not None and len(seen) > limit:
                    raise StateSpaceTooLarge(f"more than {limit} reachable states")
                frontier.append(after)
    return seen


class OccupancyGraph:
    """The occupancy graph of a scenario and the cheapest-path queries on it.

    Nodes are :class:`State` values reachable from the initial state through any skill (so the
    graph also holds states only the human's help reaches); edges carry one resolvable skill each,
    with attributes ``skill`` and ``weight`` (``nominal_s``). Plans are cached: the graph is
    built once per compiled tree and queried on every accepted intention.

    Args:
        scenario: the scenario to build the graph of.
        resolvable_only: edges only for the skills the resolver may insert (the tree's graph);
            False adds the skills that need the human's part too: how an episode of one skill
            reaches the skill's start from the initial state.
    """

    def __init__(self, scenario: Scenario, *, resolvable_only: bool = True) -> None:
        self.scenario = scenario
        self.resolvable_only = resolvable_only
        self._plans: dict[tuple[State, tuple[tuple[str, str], ...]], tuple[str, ...] | None] = {}

    @cached_property
    def graph(self) -> nx.MultiDiGraph:
        """The networkx graph: one node per reachable state, one edge per (state, skill)."""
        g = nx.MultiDiGraph()
        for state in sorted(reachable_states(self.scenario)):
            g.add_node(state)
        for state in list(g.nodes):
            for skill, after in successors(self.scenario, state, resolvable_only=self.resolvable_only):
                g.add_edge(state, after, key=skill.name, skill=skill.name, weight=skill.nominal_s)
        return g

    def _extend(self, states: Iterable[State]) -> None:
        g = self.graph
        for state in sorted(states):
            if state in g:
                continue
            g.add_node(state)
        for state in list(g.nodes):
            if g.out_degree(state) == 0:
                for skill, after in successors(self.scenario, state, resolvable_only=self.resolvable_only):
                    g.add_edge(state, after, key=skill.name, skill=skill.name, weight=skill.nominal_s)

    def plan(self, start: State, goal: Condition) -> tuple[str, ...] | None:
        """The cheapest series of skills (resolvable ones, unless told) that leads from ``start`` to ``goal``.

        Args:
            start: the current state.
            goal: the condition to meet (a target skill's precondition).

        Returns:
            The skill names in order (empty when ``start`` already meets ``goal``), or None
            when no path exists. Equal costs are broken by fewer skills, then by names.
        """
        key = (start, tuple(sorted(goal.items())))
        if key not in self._plans:
            self._plans[key] = self._search(start, goal)
        return self._plans[key]

    def _search(self, start: State, goal: Condition) -> tuple[str, ...] | None:
        # Dijkstra over (cost, length, names) so ties resolve the same way every run.
        if start.meets(goal):
            return ()
        g = self.graph
        if start not in g:
            self._extend(reachable_states(self.scenario, start))
        queue: list[tuple[float, int, tuple[str, ...], State]] = [(0.0, 0, (), start)]
        settled: set[State] = set()
        while queue:
            cost, length, names, state = heapq.heappop(queue)
            if state in settled:
                continue
            settled.add(state)
            if state.meets(goal):
                return names
            for _, after, data in g.out_edges(state, data=True):
                if after not in settled:
                    heapq.heappush(
                        queue,
                        (round(cost + data["weight"], 9), length + 1, (*names, data["skill"]), after),
                    )
        return None
