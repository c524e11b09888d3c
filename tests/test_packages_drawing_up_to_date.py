"""docs/img/packages.dot is what `python docs/draw_packages.py` writes today, and the SVG draws it."""

from __future__ import annotations

import html
import importlib.util
import re
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parent.parent
STALE = "docs/img/packages.* are stale: run `python docs/draw_packages.py` (needs Graphviz)"


def _generator() -> ModuleType:
    spec = importlib.util.spec_from_file_location("draw_packages", ROOT / "docs" / "draw_packages.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("draw_packages", module)
    spec.loader.exec_module(module)
    return module


def _dot_graph(text: str) -> tuple[set[str], set[tuple[str, str]]]:
    """The nodes and the drawn (visible) edges of the generator's DOT."""
    nodes = set(re.findall(r'"(\w+)" \[label=', text))
    arrows = re.findall(r'^\s*"(\w+)" -> "(\w+)"(.*);$', text, re.MULTILINE)
    edges = {(a, b) for a, b, rest in arrows if "invis" not in rest}
    return nodes, edges


def test_committed_dot_is_what_the_generator_writes() -> None:
    path = ROOT / "docs" / "img" / "packages.dot"
    assert path.exists(), f"{STALE} (packages.dot is missing)"
    assert path.read_text(encoding="utf-8") == _generator().dot_source(), f"{STALE} (packages.dot differs)"


def test_committed_svg_draws_the_dot() -> None:
    """Graphviz's SVG differs between versions, so it is compared by what it draws: every package
    and every visible arrow of the DOT, nothing more (Graphviz writes no group for an invisible one)."""
    dot = (ROOT / "docs" / "img" / "packages.dot").read_text(encoding="utf-8")
    svg_path = ROOT / "docs" / "img" / "packages.svg"
    assert svg_path.exists(), f"{STALE} (packages.svg is missing)"
    svg = svg_path.read_text(encoding="utf-8")
    groups = re.findall(r'<g id="(?:node|edge)\d+" class="(?:node|edge)">\s*<title>(.*?)</title>', svg)
    titles = [html.unescape(t) for t in groups]
    drawn_nodes = {t for t in titles if "->" not in t}
    drawn_edges = {tuple(t.split("->")) for t in titles if "->" in t}
    nodes, edges = _dot_graph(dot)
    assert drawn_nodes == nodes, f"{STALE} (the SVG's packages differ from the DOT's)"
    assert drawn_edges == edges, f"{STALE} (the SVG's arrows differ from the DOT's)"
