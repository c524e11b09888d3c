"""The packages stack as the data flows: each one imports only packages below it (docs/design.md).

Every ``import rhino_bt...`` and ``from rhino_bt... import ...`` of every module under rhino_bt/
is read from the source with :mod:`ast` (nothing is imported or run), at any depth: function
bodies, class bodies, ``try`` blocks and ``if TYPE_CHECKING:`` blocks included. A type-only
import counts like any other: it does not run, but the module still names the other package's
types, so it depends on that package's design (and mypy follows it, cycle included); a module
that needs an upper type should get it from a lower package instead.

Three rules:

- sim/ is the world alone: it imports no tree, loop, policy or harness (the packages of
  :data:`SIM_MUST_NOT_IMPORT`);
- no rhino_bt import inside a function, but those of the modules that need the optional
  Cyclone DDS extra (:data:`LAZY_DDS_MODULES`), each with a comment saying why on its line or
  the line before;
- no package imports a package above it in :data:`STACK`, nor another package on its own line.

docs/draw_packages.py draws the same import graph (docs/img/packages.svg) from this module's
:data:`STACK` and :func:`scan_package`, so the drawing and the rule cannot disagree. This module
needs nothing beyond the standard library for that reason.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "rhino_bt"

STACK: list[tuple[str, ...]] = [
    # Top to bottom as the data flows (docs/design.md): a package (a folder, or a module directly
    # under rhino_bt/) may import its own modules and the packages on any line below its own;
    # never one above, nor another on its own line. learn/ (training) sits at the top beside
    # bench: it trains what policies/ and intent/ load, and nothing below it may import it.
    # record/ writes datasets from runs through eval/; datasets/ is the format alone. intent/
    # (intention sources, the learned intention model) sits beside policies/: both turn what the
    # robot perceives into what the tree uses, and both may read the simulation's perception
    # vocabulary; checkpoint is the safetensors file every learned part is stored in, and
    # normalisation the per-feature mean and std every learned part reads its inputs through,
    # config_document how a learned part's configuration is stored as a document.
    ("cli",),
    ("bench", "render", "learn", "record"),
    ("baseline", "eval"),
    ("runtime",),
    ("compile",),
    ("nodes",),
    ("policies", "intent"),
    ("backends",),
    ("sim",),
    ("dsl",),
    ("robots", "occupancy", "datasets", "checkpoint"),
    ("scenario",),
    ("signals", "worlds", "errors", "normalisation", "config_document"),
]

SIM_MUST_NOT_IMPORT = frozenset({
    "compile", "nodes", "runtime", "eval", "policies", "bench", "cli",  # a tree, a loop, a policy, a harness
    "render", "baseline", "learn", "record",  # and what sits beside them
})
"""What rhino_bt.sim never imports: the world knows no tree, no loop, no policy."""

LAZY_DDS_MODULES = frozenset({
    "rhino_bt.backends.h1_dds.backend",
    "rhino_bt.backends.h1_dds.dds",
    "rhino_bt.backends.h1_dds.messages",
    "rhino_bt.backends.h1_dds.sim_bridge",
})
"""The modules that import ``cyclonedds`` (the optional h1 extra) when they are imported: the only
rhino_bt modules that may be imported inside a function, so that the commands that do not speak
DDS run without the extra."""

WHY = re.compile(r"cyclonedds|extra", re.IGNORECASE)
"""What the comment beside a lazy import must mention: why it is imported there."""


@dataclass(frozen=True)
class Import:
    """One rhino_bt import statement, as written.

    Args:
        path: the file, relative to the project's root.
        line: the statement's first line.
        end_line: its last line.
        importer: the module it is in (``rhino_bt.sim.human``).
        targets: the rhino_bt modules it imports (``from pkg import mod`` names ``pkg.mod``).
        text: the statement on one line.
        in_function: it is inside a function body.
        type_checking: it is inside an ``if TYPE_CHECKING:`` block.
    """

    path: str
    line: int
    end_line: int
    importer: str
    targets: tuple[str, ...]
    text: str
    in_function: bool
    type_checking: bool

    @property
    def where(self) -> str:
        """``file:line: `statement```, for messages."""
        return f"{self.path}:{self.line}: `{self.text}`"


def package_of(module: str) -> str:
    """The package a rhino_bt module belongs to, as :data:`STACK` names it (``rhino_bt.sim.human`` ->
    ``sim``, ``rhino_bt.compile`` -> ``compile``); ``rhino_bt`` itself is ``""``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def module_name(path: Path, root: Path = ROOT) -> str:
    """The dotted name of a module file (``rhino_bt/sim/__init__.py`` -> ``rhino_bt.sim``)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


class _Scanner(ast.NodeVisitor):
    """Collects the rhino_bt imports of one module, knowing whether each is in a function."""

    def __init__(self, path: str, module: str, is_package: bool, source: str, modules: frozenset[str]) -> None:
        self.path = path
        self.module = module
        self.is_package = is_package
        self.source = source
        self.modules = modules
        self.functions = 0
        self.type_checking = 0
        self.found: list[Import] = []

    def _function(self, node: ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda) -> None:
        self.functions += 1
        self.generic_visit(node)
        self.functions -= 1

    visit_FunctionDef = _function
    visit_AsyncFunctionDef = _function
    visit_Lambda = _function

    def visit_If(self, node: ast.If) -> None:
        if not _is_type_checking(node.test):
            self.generic_visit(node)
            return
        self.type_checking += 1
        for child in node.body:
            self.visit(child)
        self.type_checking -= 1
        for child in node.orelse:
            self.visit(child)

    def visit_Import(self, node: ast.Import) -> None:
        self._add(node, tuple(alias.name for alias in node.names))

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        if node.level:
            here = self.module.split(".") if self.is_package else self.module.split(".")[:-1]
            base = ".".join(here[: len(here) - node.level + 1] + ([node.module] if node.module else []))
        else:
            base = node.module or ""
        # ``from pkg import mod`` imports the module pkg.mod; ``from mod import name`` the module mod
        targets = tuple(
            f"{base}.{alias.name}" if f"{base}.{alias.name}" in self.modules else base for alias in node.names
        )
        self._add(node, tuple(dict.fromkeys(targets)))

    def _add(self, node: ast.Import | ast.ImportFrom, names: tuple[str, ...]) -> None:
        targets = tuple(n for n in names if n == "rhino_bt" or n.startswith("rhino_bt."))
        if not targets:
            return
        text = " ".join((ast.get_source_segment(self.source, node) or ast.unparse(node)).split())
        self.found.append(Import(
            self.path, node.lineno, node.end_lineno or node.lineno, self.module, targets, text,
            self.functions > 0, self.type_checking > 0,
        ))


def all_modules(package: Path = PACKAGE) -> frozenset[str]:
    """Every module's dotted name under ``package``."""
    return frozenset(module_name(p, package.parent) for p in package.rglob("*.py"))


def scan_source(
    path: str, module: str, source: str, modules: frozenset[str], *, is_package: bool = False
) -> list[Import]:
    """The rhino_bt imports of one module's source, in the order they are written."""
    scanner = _Scanner(path, module, is_package, source, modules)
    scanner.visit(ast.parse(source, filename=path))
    return sorted(scanner.found, key=lambda i: i.line)


def scan_package(package: Path = PACKAGE) -> list[Import]:
    """The rhino_bt imports of every module under ``package``, file by file."""
    modules = all_modules(package)
    found: list[Import] = []
    for file in sorted(package.rglob("*.py")):
        rel = file.relative_to(package.parent).as_posix()
        found += scan_source(
            rel, module_name(file, package.parent), file.read_text(encoding="utf-8"), modules,
            is_package=file.name == "__init__.py",
        )
    return found


def comments(source: str) -> tuple[dict[int, str], set[int]]:
    """Each line's comment text, and the lines that hold nothing but a comment."""
    text: dict[int, str] = {}
    alone: set[int] = set()
    lines = source.splitlines()
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.COMMENT:
            line = token.start[0]
            text[line] = token.string
            if lines[line - 1].lstrip().startswith("#"):
                alone.add(line)
    return text, alone


def layer_of() -> dict[str, int]:
    """Each package's line in :data:`STACK` (0 is the top)."""
    return {name: i for i, layer in enumerate(STACK) for name in layer}


def stack_violation(imp: Import, target: str, layers: dict[str, int]) -> str | None:
    """Why ``imp`` importing ``target`` breaks the stack, or None when it goes down (or stays home)."""
    source, dest = package_of(imp.importer), package_of(target)
    if not dest or dest == source or source not in layers or dest not in layers:
        return None  # rhino_bt itself, its own package, or a package STACK lacks (its own test says so)
    if layers[dest] < layers[source]:
        return f"{source} imports {dest}, which is above it in STACK"
    if layers[dest] == layers[source]:
        return f"{source} imports {dest}, which is beside it on its line of STACK"
    return None


def _report(violations: list[str]) -> str:
    return f"{len(violations)} import(s) against the layering (docs/design.md):\n" + "\n".join(violations)


# ----------------------------------------------------------------------------------------- tests


def test_stack_names_every_package_once() -> None:
    named = [name for layer in STACK for name in layer]
    assert len(named) == len(set(named)), f"STACK names a package twice: {sorted(named)}"
    present = {
        p.stem if p.is_file() else p.name
        for p in PACKAGE.iterdir()
        if (p.is_file() and p.suffix == ".py" and p.name != "__init__.py") or (p / "__init__.py").is_file()
    }
    missing = sorted(present - set(named))
    assert not missing, f"packages missing from STACK (put each on the line where it belongs): {missing}"
    assert not set(named) - present, f"STACK names packages that do not exist: {sorted(set(named) - present)}"
    gone = sorted(m for m in LAZY_DDS_MODULES if m not in all_modules())
    assert not gone, f"LAZY_DDS_MODULES names modules that do not exist: {gone}"


def test_sim_knows_no_tree_loop_or_policy() -> None:
    violations = [
        f"{imp.where}: sim/ is the world alone and imports no {package_of(target)}"
        for imp in scan_package()
        if package_of(imp.importer) == "sim"
        for target in imp.targets
        if package_of(target) in SIM_MUST_NOT_IMPORT
    ]
    assert not violations, _report(violations)


def test_no_imports_inside_functions_but_the_dds_extra() -> None:
    violations: list[str] = []
    notes: dict[str, tuple[dict[int, str], set[int]]] = {}
    for imp in scan_package():
        if not imp.in_function:
            continue
        lazy = [t for t in imp.targets if t not in LAZY_DDS_MODULES]
        if lazy:
            violations.append(
                f"{imp.where}: import inside a function; move it to the top of the module (only the "
                f"modules that need the cyclonedds extra may be imported there: {', '.join(sorted(LAZY_DDS_MODULES))})"
            )
            continue
        if imp.path not in notes:
            notes[imp.path] = comments((ROOT / imp.path).read_text(encoding="utf-8"))
        text, alone = notes[imp.path]
        said = [text[n] for n in range(imp.line, imp.end_line + 1) if n in text]
        if imp.line - 1 in alone:
            said.append(text[imp.line - 1])
        if not any(WHY.search(c) for c in said):
            violations.append(
                f"{imp.where}: a lazy import of the DDS extra needs a comment saying why (that it needs "
                "cyclonedds, the h1 extra) on its own line or the line before"
            )
    assert not violations, _report(violations)


def test_every_package_imports_only_packages_below_it() -> None:
    layers = layer_of()
    violations = [
        f"{imp.where}: {why}"
        for imp in scan_package()
        for target in imp.targets
        if (why := stack_violation(imp, target, layers)) is not None
    ]
    assert not violations, _report(violations)


def test_the_scanner_sees_every_kind_of_import() -> None:
    """The rules above are only as good as the scanner: it finds imports at every depth."""
    source = (
        "from __future__ import annotations\n"
        "from typing import TYPE_CHECKING\n"
        "import numpy\n"
        "from rhino_bt.scenario import Scenario\n"
        "if TYPE_CHECKING:\n"
        "    from rhino_bt.nodes.planner import PlannerState\n"
        "class A:\n"
        "    def f(self) -> None:\n"
        "        def g() -> None:\n"
        "            import rhino_bt.runtime.loop as loop  # a comment\n"
        "        try:\n"
        "            from rhino_bt.backends.h1_dds import backend\n"
        "        except ImportError:\n"
        "            pass\n"
        "from . import layout\n"
        "from .. import worlds\n"
    )
    modules = frozenset({"rhino_bt.backends.h1_dds.backend", "rhino_bt.sim.layout", "rhino_bt.worlds"})
    found = {i.line: i for i in scan_source("rhino_bt/sim/x.py", "rhino_bt.sim.x", source, modules)}
    assert sorted(found) == [4, 6, 10, 12, 15, 16]
    assert found[6].type_checking and not found[6].in_function
    assert found[10].in_function and found[10].targets == ("rhino_bt.runtime.loop",)
    assert found[12].in_function and found[12].targets == ("rhino_bt.backends.h1_dds.backend",)
    assert found[15].targets == ("rhino_bt.sim.layout",)
    assert found[16].targets == ("rhino_bt.worlds",)
    assert found[10].where == "rhino_bt/sim/x.py:10: `import rhino_bt.runtime.loop as loop`"
    layers = layer_of()
    upward = stack_violation(found[6], "rhino_bt.nodes.planner", layers)
    assert upward == "sim imports nodes, which is above it in STACK"
    assert stack_violation(found[4], "rhino_bt.scenario", layers) is None
    text, alone = comments(source)
    assert text[10] == "# a comment" and 10 not in alone

