"""Draw a compiled tree, or a scenario's occupancy graph, as DOT (and SVG/PNG through Graphviz).

``rhino-bt render`` writes what ``trees/`` holds (a test keeps those files up to date):

- :func:`tree_dot` starts from py_trees' own :func:`py_trees.display.dot_tree` and redraws each
  rhino-bt node type in a shape and colour of its own (SkillLeaf by what it runs: manipulation,
  motion, idle, reverse, return to start), with a legend. Node labels are the ones
  :mod:`rhino_bt.compile` gives (``pointing_can -> pick_can``, ``undo: place_can``). Cancel has
  no branch of its own, so a note on AcceptIntention says where it is handled.
- :func:`occupancy_dot` draws the occupancy graph the resolver plans on (the paper's occupancy
  figure): one node per reachable state, one edge per skill that changes the state, solid for
  the skills the resolver may insert and dashed for the ones that need the human's part.

Both are deterministic: node names are derived from positions (``n_1_0_3``: the path of child
indices from the root; ``s4``: the state's rank in sorted order), never from ids, and
everything is emitted in a fixed order, so rendering twice gives byte-identical files.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import py_trees
import pydot

from rhino_bt.compile import CompiledTree, compile_tree
from rhino_bt.dsl import load_scenario
from rhino_bt.errors import RhinoError
from rhino_bt.nodes.accept import AcceptIntention
from rhino_bt.nodes.guard import IdleGuard, IntentionGuard
from rhino_bt.nodes.interrupt import ReverseSkillInterrupt
from rhino_bt.nodes.planner import Role
from rhino_bt.nodes.resolver import OccupancyResolver
from rhino_bt.nodes.safety import SafetyGuard, SafetySupervisor
from rhino_bt.nodes.selector import IntentionSelector
from rhino_bt.nodes.skill import SkillLeaf
from rhino_bt.occupancy import OccupancyGraph, State, initial_state, successors
from rhino_bt.policies.standin import DryPolicies
from rhino_bt.robots.h1 import H1, PROFILES
from rhino_bt.scenario import OnInterrupt, Scenario, SkillKind

PROJECT_ROOT = Path(__file__).resolve().parent.parent
"""The project folder (the one holding ``scenarios/`` and ``trees/``)."""

GRAPHVIZ_MISSING = "Graphviz's 'dot' is not installed: apt-get install graphviz (or use --format dot)"

FONT = "Helvetica"


@dataclass(frozen=True)
class NodeStyle:
    """How one kind of node is drawn.

    Args:
        title: the name the legend shows (the node type, as docs/semantics.md names it).
        shape: the Graphviz shape.
        fill: the fill colour.
        style: the Graphviz style (``filled``, ``rounded,filled``).
    """

    title: str
    shape: str
    fill: str
    style: str = "filled"

    def attributes(self) -> dict[str, str]:
        """The Graphviz node attributes of this style."""
        return {"shape": self.shape, "style": self.style, "fillcolor": self.fill}


STYLES: dict[str, NodeStyle] = {
    "SafetyGuard": NodeStyle("SafetyGuard\nparallel root", "parallelogram", "#ffd43b"),
    "SafetySupervisor": NodeStyle("SafetySupervisor\nevery tick", "octagon", "#ff6b6b"),
    "Sequence": NodeStyle("Sequence", "box", "#ffc078"),
    "AcceptIntention": NodeStyle("AcceptIntention\nrules 1-5", "cds", "#a5d8ff"),
    "IntentionSelector": NodeStyle("IntentionSelector\nthe branch whose guard holds", "doubleoctagon", "#66d9e8"),
    "IntentionGuard": NodeStyle("IntentionGuard\ncondition", "ellipse", "#d0bfff"),
    "IdleGuard": NodeStyle("IdleGuard\ncondition: no owner", "ellipse", "#dee2e6"),
    "OccupancyResolver": NodeStyle("OccupancyResolver\nprerequisites, target", "hexagon", "#8ce99a"),
    "ReverseSkillInterrupt": NodeStyle("ReverseSkillInterrupt\nmulti-tick undo", "trapezium", "#ffa8a8"),
    "SkillLeaf.manipulation": NodeStyle("SkillLeaf\nmanipulation", "box", "#74c0fc", "rounded,filled"),
    "SkillLeaf.motion": NodeStyle("SkillLeaf\nmotion", "box", "#ffec99", "rounded,filled"),
    "SkillLeaf.idle": NodeStyle("SkillLeaf\nidle", "box", "#e9ecef", "rounded,filled"),
    "SkillLeaf.reverse": NodeStyle("SkillLeaf\nreverse skill", "box", "#ff8787", "rounded,filled,dashed"),
    "SkillLeaf.return_to_start": NodeStyle("SkillLeaf\nreturn to start", "box", "#e599f7", "rounded,filled,dashed"),
}
"""One style per node type (SkillLeaf per what it runs), in legend order."""

_EDGE_UNDO = {"style": "dashed", "color": "#c92a2a", "label": "on interrupt", "fontcolor": "#c92a2a"}
_EDGE_PREREQUISITE = {"color": "#868e96", "style": "dotted"}
_EDGE_CANCEL = {"style": "dotted", "color": "#e67700", "arrowhead": "none"}


def style_key(node: py_trees.behaviour.Behaviour) -> str | None:
    """The key in :data:`STYLES` of a node, or None for a type rhino-bt does not draw itself.

    Args:
        node: a node of a compiled tree.

    Returns:
        ``"SafetyGuard"``, ``"SkillLeaf.reverse"``, ... or None.
    """
    if isinstance(node, SkillLeaf):
        if node.fixed_role is Role.REVERSE:
            return "SkillLeaf.reverse"
        if node.fixed_role is Role.RETURN_TO_START:
            return "SkillLeaf.return_to_start"
        if node.fixed_role is Role.IDLE or node.skill.kind is SkillKind.IDLE:
            return "SkillLeaf.idle"
        if node.skill.kind is SkillKind.MOTION:
            return "SkillLeaf.motion"
        return "SkillLeaf.manipulation"
    for cls in (
        SafetyGuard,
        SafetySupervisor,
        AcceptIntention,
        IntentionSelector,
        IntentionGuard,
        IdleGuard,
        OccupancyResolver,
        ReverseSkillInterrupt,
        py_trees.composites.Sequence,
    ):
        if isinstance(node, cls):
            return cls.__name__
    return None


def _walk(node: py_trees.behaviour.Behaviour, path: str = "n") -> Iterator[tuple[str, py_trees.behaviour.Behaviour]]:
    """Every node with its path name, depth first, children in order (dot_tree's order)."""
    yield path, node
    for index, child in enumerate(node.children):
        yield from _walk(child, f"{path}_{index}")


def _quote(text: str) -> str:
    """A DOT string literal (pydot writes attribute values as given)."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _node(name: str, attributes: Mapping[str, str]) -> pydot.Node:
    """A pydot node with attributes in the given order."""
    node = pydot.Node(name)
    for key, value in attributes.items():
        node.set(key, value)
    return node


def _edge(source: str, target: str, attributes: Mapping[str, str]) -> pydot.Edge:
    """A pydot edge with attributes in the given order."""
    edge = pydot.Edge(source, target)
    for key, value in attributes.items():
        edge.set(key, value)
    return edge


def _title(text: str) -> dict[str, str]:
    """A graph's title attributes: ``text`` over the graph, in :data:`FONT` (the rendered graphs
    keep their attributes in the order given, so the caller places these)."""
    return {"label": _quote(text), "labelloc": "t", "fontname": FONT, "fontsize": "14"}


def _quote_lines(lines: list[str]) -> str:
    """A DOT string literal of left-justified lines (for the legends)."""
    return '"' + "".join(line.replace("\\", "\\\\").replace('"', '\\"') + "\\l" for line in lines) + '"'


def _base_dot(root: py_trees.behaviour.Behaviour) -> tuple[pydot.Dot, dict[str, py_trees.behaviour.Behaviour]]:
    """py_trees' drawing of the tree, with every node named by its path instead of its label.

    dot_tree names nodes by ``behaviour.name``, which is neither unique nor DOT-safe (``undo:
    place_can`` reads as a port); the names are swapped for path names while it draws, then
    restored.
    """
    nodes = dict(_walk(root))
    labels = {path: node.name for path, node in nodes.items()}
    try:
        for path, node in nodes.items():
            node.name = path
        base = py_trees.display.dot_tree(root)
    finally:
        for path, node in nodes.items():
            node.name = labels[path]
    return base, nodes


def _legend_tree(graph: pydot.Dot) -> None:
    legend = pydot.Subgraph(
        "cluster_legend",
        label=_quote("node types"),
        fontname=FONT,
        fontsize="11",
        style="rounded",
        color="#adb5bd",
    )
    # No edges: every legend node has rank 0, so they stack in one column (rankdir LR).
    for key, node_style in STYLES.items():
        name = "legend_" + key.replace(".", "_")
        legend.add_node(_node(name, {"label": _quote(node_style.title), "fontsize": "9", **node_style.attributes()}))
    legend.add_node(
        pydot.Node(
            "legend_edges",
            label=_quote_lines(
                [
                    "edges: parent -> child, children in tick order",
                    "dotted: a prerequisite the resolver may insert",
                    "dashed red: what undoes an interrupted skill",
                    "note on AcceptIntention: where cancel is handled",
                ]
            ),
            shape="note",
            fontsize="9",
            fontname=FONT,
            style="filled",
            fillcolor="white",
        )
    )
    graph.add_subgraph(legend)


def tree_dot(tree: CompiledTree) -> pydot.Dot:
    """The compiled tree as a styled, deterministic DOT graph.

    Starts from :func:`py_trees.display.dot_tree`; each node keeps its label (the one
    :mod:`rhino_bt.compile` gives) and gets its type's shape and colour (:data:`STYLES`), and a
    legend is added. Node names are path names (``n_1_0``), so the output does not depend on
    ids and is byte-identical across runs.

    Args:
        tree: a compiled tree.

    Returns:
        The graph (``to_string()`` gives the DOT text).
    """
    base, nodes = _base_dot(tree.root)
    title = _title(f"{tree.scenario.id}: compiled behaviour tree (rhino-bt render)")
    graph = pydot.Dot(
        tree.scenario.id, graph_type="digraph", ordering="out", rankdir="LR", nodesep="0.08", ranksep="0.35", **title
    )
    graph.set_node_defaults(fontname=FONT, fontsize="10", height="0.3", margin="0.08,0.03")
    graph.set_edge_defaults(fontname=FONT, fontsize="8", arrowsize="0.6")
    for base_node in base.get_nodes():
        name = base_node.get_name().strip('"')
        if name not in nodes:
            continue  # pydot's default-attribute pseudo nodes
        behaviour = nodes[name]
        # py_trees' own look for a type rhino-bt does not style (none today).
        look = {
            "shape": str(base_node.get("shape")),
            "style": "filled",
            "fillcolor": str(base_node.get("fillcolor")),
        }
        key = style_key(behaviour)
        if key is not None:
            look = STYLES[key].attributes()
        type_name = type(behaviour).__name__
        graph.add_node(_node(name, {"label": _quote(behaviour.name), "tooltip": _quote(type_name), **look}))
    for base_edge in base.get_edges():
        source = str(base_edge.get_source()).strip('"')
        target = str(base_edge.get_destination()).strip('"')
        parent, child = nodes[source], nodes[target]
        attributes: dict[str, str] = {}
        if isinstance(parent, ReverseSkillInterrupt) and child is parent.undo:
            attributes = {k: _quote(v) if k == "label" else v for k, v in _EDGE_UNDO.items()}
        elif isinstance(parent, OccupancyResolver) and child is not parent.children[-1]:
            attributes = dict(_EDGE_PREREQUISITE)
        graph.add_edge(_edge(source, target, attributes))
    _cancel_note(graph, tree, nodes)
    _legend_tree(graph)
    return graph


def cancel_lines(scenario: Scenario) -> list[str]:
    """What a cancel does in this scenario, as the tree's cancel note says it; [] without one.

    A cancel intention has no branch of its own (:mod:`rhino_bt.compile`): AcceptIntention
    accepts it and clears the owner, the running branch stops (a manipulation through its undo
    child) and the idle leaf runs. Manipulations with ``on_interrupt: finish`` or ``none`` have
    no undo child: a cancel lets them finish.

    Args:
        scenario: a validated scenario.

    Returns:
        The note's lines.
    """
    cancels = [name for name, intention in scenario.intentions.items() if intention.is_cancel]
    if not cancels:
        return []
    lines = [
        ("intention " if len(cancels) == 1 else "intentions ")
        + ", ".join(f"'{name}'" for name in cancels)
        + " (cancel: true): no branch of its own (rule 4);",
        f"AcceptIntention accepts it ({scenario.planner.cancel_frames} frames while a manipulation runs)",
        "and clears the owner: the running branch stops, a manipulation",
        "through its 'undo:' child, and the idle leaf runs",
    ]
    for mode in (OnInterrupt.FINISH, OnInterrupt.NONE):
        kept = [s.name for s in scenario.skills.values() if s.is_manipulation and s.on_interrupt is mode]
        if kept:
            lines.append(f"not stopped, finish first (on_interrupt: {mode.value}): {', '.join(kept)}")
    return lines


def _cancel_note(graph: pydot.Dot, tree: CompiledTree, nodes: Mapping[str, py_trees.behaviour.Behaviour]) -> None:
    """A note on AcceptIntention saying where cancel is handled (:func:`cancel_lines`)."""
    lines = cancel_lines(tree.scenario)
    accept = next((path for path, node in nodes.items() if isinstance(node, AcceptIntention)), None)
    if not lines or accept is None:
        return
    graph.add_node(
        _node(
            "cancel_note",
            {"label": _quote_lines(lines), "shape": "note", "style": "filled", "fillcolor": "#fff3bf", "fontsize": "9"},
        )
    )
    graph.add_edge(_edge(accept, "cancel_note", _EDGE_CANCEL))


def _state_label(scenario: Scenario, state: State) -> str:
    hands = "[" + ", ".join(state[hand] for hand in scenario.hands) + "]"
    world = " ".join(f"{name}={state[name]}" for name in scenario.state)
    return hands + ("\n" + world if world else "")


def occupancy_dot(scenario: Scenario) -> pydot.Dot:
    """The occupancy graph of a scenario (the paper's occupancy figure) as DOT.

    Nodes: every state reachable from the initial one through any skill, in sorted order,
    labelled with what each hand holds (``[plate, sponge]``) and, on a second line, the world
    values (``lamp=on``); the initial state is highlighted. Edges: one per (state, skill) whose
    success changes the state, labelled with the skill and its ``nominal_s``: solid for the
    resolvable skills (the graph the resolver plans on), dashed for the skills that need the
    human's part, which the resolver never inserts.

    Args:
        scenario: a validated scenario.

    Returns:
        The graph (``to_string()`` gives the DOT text).
    """
    occupancy = OccupancyGraph(scenario)
    states: list[State] = sorted(occupancy.graph.nodes)
    start = initial_state(scenario)
    for state in list(states):
        for _, after in successors(scenario, state, resolvable_only=False):
            if after not in states:
                states.append(after)
    names = {state: f"s{index}" for index, state in enumerate(states)}
    title = _title(f"{scenario.id}: occupancy graph [{', '.join(scenario.hands)}] (edge: skill, nominal_s)")
    graph = pydot.Dot(
        f"{scenario.id}_occupancy", graph_type="digraph", rankdir="LR", **title, nodesep="0.4", ranksep="1.0"
    )
    graph.set_node_defaults(fontname=FONT, fontsize="11", shape="box", style="rounded,filled", fillcolor="#e7f5ff")
    graph.set_edge_defaults(fontname=FONT, fontsize="9", arrowsize="0.7")
    for state in states:
        label = _state_label(scenario, state)
        attributes = {"label": _quote(label)}
        if state == start:
            attributes.update(label=_quote(label + "\n(initial)"), fillcolor="#ffd43b", penwidth="2.5", peripheries="2")
        graph.add_node(_node(names[state], attributes))
    drawn: set[str] = set()
    for state in states:
        for skill, after in successors(scenario, state, resolvable_only=False):
            drawn.add(skill.name)
            label = _quote(f"{skill.name}\n{skill.nominal_s:g} s")
            if skill.resolvable:  # the same edges as OccupancyGraph's (a test checks it)
                graph.add_edge(pydot.Edge(names[state], names[after], label=label))
            else:
                graph.add_edge(
                    pydot.Edge(
                        names[state],
                        names[after],
                        label=label,
                        style="dashed",
                        color="#e8590c",
                        fontcolor="#e8590c",
                    )
                )
    legend = pydot.Subgraph(
        "cluster_legend", label=_quote("legend"), fontname=FONT, fontsize="10", style="rounded", color="#adb5bd"
    )
    unchanged = [
        skill.name for skill in scenario.skills.values() if skill.name not in drawn and skill.kind is not SkillKind.IDLE
    ]
    lines = [
        "solid: a skill the resolver may insert (weight: nominal_s)",
        "dashed: needs the human's part (resolvable: false), never inserted",
        "double border: the initial state",
        "no edge (the skill changes no state):",
    ]
    rows = [unchanged[i : i + 4] for i in range(0, len(unchanged), 4)]
    lines += ["    " + ", ".join(row) + ("," if i < len(rows) - 1 else "") for i, row in enumerate(rows)]
    legend.add_node(
        pydot.Node(
            "legend_text", shape="note", style="filled", fillcolor="white", fontsize="9", label=_quote_lines(lines)
        )
    )
    graph.add_subgraph(legend)
    return graph


def dot_text(graph: pydot.Dot) -> str:
    """The DOT text of a graph, as written to ``trees/`` (ends with a newline)."""
    text = str(graph.to_string())
    return text if text.endswith("\n") else text + "\n"


def compile_for_render(scenario: Scenario) -> CompiledTree:
    """Compile a scenario with the dry stand-in policies (drawing needs no models)."""
    return compile_tree(scenario, DryPolicies(PROFILES.get(scenario.robot, H1)))


def scenario_outputs(scenario: Scenario, *, tree: bool = True, occupancy: bool = True) -> dict[str, str]:
    """The DOT files of one scenario, by file name.

    Args:
        scenario: a validated scenario.
        tree: include ``<id>.dot`` (the compiled tree).
        occupancy: include ``<id>_occupancy.dot`` (the occupancy graph).

    Returns:
        File name -> DOT text, tree first.
    """
    outputs: dict[str, str] = {}
    if tree:
        outputs[f"{scenario.id}.dot"] = dot_text(tree_dot(compile_for_render(scenario)))
    if occupancy:
        outputs[f"{scenario.id}_occupancy.dot"] = dot_text(occupancy_dot(scenario))
    return outputs


def project_scenarios() -> list[Path]:
    """The scenario files ``--all`` renders: ``scenarios/*.yaml`` of the project, sorted."""
    return sorted((PROJECT_ROOT / "scenarios").glob("*.yaml"))


class GraphvizError(RhinoError):
    """Graphviz could not draw a graph (the CLI prints the message, exit status 2)."""


def _run_dot(text: str, fmt: str, path: Path) -> None:
    """Run Graphviz ``dot`` on DOT text, writing ``path``.

    Raises:
        GraphvizError: when ``dot`` fails.
    """
    done = subprocess.run(
        ["dot", f"-T{fmt}", "-o", str(path)], input=text.encode("utf-8"), capture_output=True, check=False
    )
    if done.returncode != 0:
        raise GraphvizError(f"dot -T{fmt} failed: {done.stderr.decode('utf-8', 'replace').strip()}")


def write_outputs(outputs: dict[str, str], directory: Path, fmt: str) -> list[Path]:
    """Write DOT texts into a folder, as DOT or converted by Graphviz.

    Args:
        outputs: file name (``dining.dot``) -> DOT text.
        directory: the output folder (created when missing).
        fmt: ``dot``, ``svg`` or ``png``.

    Returns:
        The files written, in order.

    Raises:
        GraphvizError: when Graphviz fails on a graph.
    """
    directory.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for name, text in outputs.items():
        path = directory / (name if fmt == "dot" else name[: -len(".dot")] + "." + fmt)
        if fmt == "dot":
            path.write_text(text, encoding="utf-8")
        else:
            _run_dot(text, fmt, path)
        written.append(path)
    return written


def render_command(args: argparse.Namespace) -> int:
    """``rhino-bt render``: write a scenario's tree or occupancy graph, or everything (``--all``).

    Args:
        args: ``scenario`` (a path or None), ``output`` (a folder; with ``--all`` the default
            ``trees`` means the project's ``trees/``), ``format`` (dot, svg, png),
            ``occupancy`` (draw the occupancy graph instead of the tree), ``all``.

    Returns:
        0 on success; 2 for a usage error or when Graphviz is needed and missing.

    Raises:
        ScenarioError: when a scenario file is invalid (the CLI prints its diagnostics).
    """
    fmt: str = args.format
    if args.all and args.scenario:
        print("rhino-bt render: error: give a SCENARIO or --all, not both", file=sys.stderr)
        return 2
    if not args.all and not args.scenario:
        print(
            "rhino-bt render: error: give a SCENARIO file (rhino-bt render scenarios/dining.yaml) or --all",
            file=sys.stderr,
        )
        return 2
    if fmt != "dot" and shutil.which("dot") is None:
        print(f"rhino-bt render: error: {GRAPHVIZ_MISSING}", file=sys.stderr)
        return 2
    output = Path(args.output)
    if args.all:
        if args.output == "trees":
            output = PROJECT_ROOT / "trees"
        outputs: dict[str, str] = {}
        for path in project_scenarios():
            outputs.update(scenario_outputs(load_scenario(path)))
    else:
        scenario = load_scenario(args.scenario)
        outputs = scenario_outputs(scenario, tree=not args.occupancy, occupancy=bool(args.occupancy))
    for path in write_outputs(outputs, output, fmt):
        print(f"wrote {path}")
    return 0
