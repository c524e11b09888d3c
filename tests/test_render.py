"""rhino-bt render: node types drawn distinctly, labels, occupancy graph, formats, determinism."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import pydot
import pytest
from conftest import missing_dependency

from rhino_bt import render
from rhino_bt.compile import case_label
from rhino_bt.dsl import load_scenario
from rhino_bt.occupancy import OccupancyGraph, reachable_states
from rhino_bt.scenario import Scenario

ROOT = Path(__file__).resolve().parent.parent
DINING = ROOT / "scenarios" / "dining.yaml"
OFFICE = ROOT / "scenarios" / "office.yaml"


@pytest.fixture(scope="module")
def dining() -> Scenario:
    return load_scenario(DINING)


@pytest.fixture(scope="module")
def dining_tree_text(dining: Scenario) -> str:
    return render.dot_text(render.tree_dot(render.compile_for_render(dining)))


def _args(**overrides: object) -> argparse.Namespace:
    values: dict[str, object] = {
        "scenario": None,
        "output": "trees",
        "format": "dot",
        "occupancy": False,
        "all": False,
    }
    values.update(overrides)
    return argparse.Namespace(**values)


def _parse(text: str) -> pydot.Dot:
    graphs = pydot.graph_from_dot_data(text)
    assert graphs is not None and len(graphs) == 1
    graph: pydot.Dot = graphs[0]
    return graph


def _labels(graph: pydot.Dot) -> dict[str, str]:
    labels: dict[str, str] = {}
    subgraphs = [graph, *graph.get_subgraphs()]
    for sub in subgraphs:
        for node in sub.get_nodes():
            label = node.get("label")
            if label is not None:
                labels[node.get_name()] = str(label).strip('"')
    return labels


def test_styles_are_distinct() -> None:
    looks = {(s.shape, s.fill, s.style) for s in render.STYLES.values()}
    assert len(looks) == len(render.STYLES)
    assert len({s.fill for s in render.STYLES.values()}) == len(render.STYLES)


def test_every_node_type_is_drawn_with_its_style(dining_tree_text: str) -> None:
    graph = _parse(dining_tree_text)
    drawn = {
        (str(n.get("shape")), str(n.get("fillcolor")).strip('"'), str(n.get("style")).strip('"'))
        for n in graph.get_nodes()
        if n.get("tooltip") is not None
    }
    for key, style in render.STYLES.items():
        assert (style.shape, style.fill, style.style) in drawn, f"{key} not drawn"


def test_node_types_match_the_tree(dining: Scenario, dining_tree_text: str) -> None:
    tree = render.compile_for_render(dining)
    graph = _parse(dining_tree_text)
    by_name = {n.get_name(): n for n in graph.get_nodes()}
    for path, node in render._walk(tree.root):
        key = render.style_key(node)
        assert key is not None, f"{type(node).__name__} has no style"
        drawn = by_name[path]
        assert str(drawn.get("label")).strip('"') == node.name
        assert str(drawn.get("fillcolor")).strip('"') == render.STYLES[key].fill


def test_every_intention_case_is_a_branch(dining: Scenario, dining_tree_text: str) -> None:
    labels = set(_labels(_parse(dining_tree_text)).values())
    count = 0
    for name, intention in dining.intentions.items():
        for case in intention.cases:
            if case.cancel or case.skill in (None, "idle"):
                continue
            label = case_label(name, case.when)
            assert f"{label} -> {case.skill}" in labels
            assert label in labels  # its guard
            count += 1
    assert count == 16  # 15 single-case intentions + pointing_table's two cases
    assert "pointing_table[right: can] -> place_can" in labels
    assert "undo: place_can" in labels
    assert "idle" in labels


def test_dot_parses_and_is_deterministic(dining: Scenario) -> None:
    first = render.scenario_outputs(dining)
    second = render.scenario_outputs(load_scenario(DINING))
    assert first == second
    for text in first.values():
        _parse(text)
    assert "pastafarianism" not in first["dining.dot"]


def test_occupancy_nodes_and_edges(dining: Scenario) -> None:
    graph = _parse(render.dot_text(render.occupancy_dot(dining)))
    states = [n for n in graph.get_nodes() if n.get_name().startswith("s")]
    assert len(states) == len(reachable_states(dining)) == 6
    initial = [n for n in states if n.get("peripheries") is not None]
    assert [str(n.get("label")).strip('"') for n in initial] == ["[empty, empty]\\n(initial)"]
    edges = graph.get_edges()
    dashed = {str(e.get("label")).strip('"').split("\\n")[0] for e in edges if e.get("style") == "dashed"}
    solid = {str(e.get("label")).strip('"').split("\\n")[0] for e in edges if e.get("style") is None}
    assert dashed == {"get_plate_from_human", "handover_plate"}
    assert "pick_can" in solid and "handover_plate" not in solid
    assert any(str(e.get("label")) == '"pick_can\\n5.31 s"' for e in edges)


def test_solid_edges_are_the_resolver_graph(dining: Scenario) -> None:
    graph = _parse(render.dot_text(render.occupancy_dot(dining)))
    names = {
        str(n.get("label")).strip('"').split("\\n")[0]: n.get_name()
        for n in graph.get_nodes()
        if n.get_name().startswith("s")
    }
    solid = sorted(
        (e.get_source(), e.get_destination(), str(e.get("label")).strip('"').split("\\n")[0])
        for e in graph.get_edges()
        if e.get("style") is None
    )
    expected = sorted(
        (names["[" + ", ".join(a.values) + "]"], names["[" + ", ".join(b.values) + "]"], k)
        for a, b, k in OccupancyGraph(dining).graph.edges(keys=True)
    )
    assert solid == expected


def test_occupancy_world_values_on_second_line() -> None:
    office = load_scenario(OFFICE)
    labels = _labels(_parse(render.dot_text(render.occupancy_dot(office))))
    assert "[empty, stamp]\\nlamp=on cap=rack" in labels.values()
    assert len([k for k in labels if k.startswith("s")]) == len(reachable_states(office))


def test_render_command_writes_dot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert render.render_command(_args(scenario=str(DINING), output=str(tmp_path))) == 0
    assert (tmp_path / "dining.dot").read_text(encoding="utf-8").startswith("digraph dining {")
    assert render.render_command(_args(scenario=str(DINING), output=str(tmp_path), occupancy=True)) == 0
    assert (tmp_path / "dining_occupancy.dot").exists()
    out = capsys.readouterr().out
    assert "dining.dot" in out and "dining_occupancy.dot" in out


def test_render_command_all(tmp_path: Path) -> None:
    assert render.render_command(_args(all=True, output=str(tmp_path))) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "dining.dot",
        "dining_occupancy.dot",
        "office.dot",
        "office_occupancy.dot",
    ]


def test_missing_scenario_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert render.render_command(_args()) == 2
    assert "SCENARIO" in capsys.readouterr().err


def test_missing_graphviz(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(shutil, "which", lambda name: None)
    code = render.render_command(_args(scenario=str(DINING), output=str(tmp_path), format="svg"))
    assert code == 2
    assert render.GRAPHVIZ_MISSING in capsys.readouterr().err
    assert "apt-get install graphviz" in render.GRAPHVIZ_MISSING
    assert not list(tmp_path.iterdir())


def test_svg_rendering(tmp_path: Path) -> None:
    if shutil.which("dot") is None:
        missing_dependency("Graphviz's dot is not installed (apt-get install graphviz)")
    assert render.render_command(_args(scenario=str(DINING), output=str(tmp_path), format="svg")) == 0
    svg = (tmp_path / "dining.svg").read_text(encoding="utf-8")
    assert "<svg" in svg
    assert "pointing_can &#45;&gt; pick_can" in svg


def test_cli_render_scenario_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from rhino_bt.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_text("scenario: bad\nskills: {x: {kind: nope}}\n", encoding="utf-8")
    assert main(["render", str(bad), "-o", str(tmp_path)]) == 2
    assert "bad.yaml" in capsys.readouterr().err
