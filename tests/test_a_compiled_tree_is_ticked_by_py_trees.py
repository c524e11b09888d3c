"""A compiled tree is ticked by py_trees' own BehaviourTree, so py_trees' tools attach to it.

A SnapshotVisitor sees every node each tick visits, py_trees.display draws the tree with those
statuses, and what it shows is what decided: the react selector asks the guards in order, the
guards of the intentions that do not own the robot say FAILURE, the owner's guard SUCCESS.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import py_trees
from py_trees.common import Status

from rhino_bt import dsl
from rhino_bt.compile import CompiledTree
from rhino_bt.nodes.guard import IdleGuard, IntentionGuard
from rhino_bt.nodes.selector import IntentionSelector
from rhino_bt.nodes.skill import SkillLeaf
from rhino_bt.runtime.loop import Tickable
from rhino_bt.runtime.session import run_dry

DEMO = Path(__file__).resolve().parent.parent / "scenarios" / "scripts" / "dining_demo.yaml"


def _watched_run(seconds: float) -> tuple[CompiledTree, list[dict[Any, Status]]]:
    """The dining demo, dry, for ``seconds``, with a snapshot of every tick's visited nodes."""
    snapshot = py_trees.visitors.SnapshotVisitor()
    ticks: list[dict[Any, Status]] = []
    held: list[CompiledTree] = []

    def watch(tree: Tickable) -> Tickable:
        assert isinstance(tree, CompiledTree)
        tree.tree.visitors.append(snapshot)
        tree.tree.add_post_tick_handler(lambda _: ticks.append(dict(snapshot.visited)))
        held.append(tree)
        return tree

    run_dry(dsl.load_script(DEMO), seconds=seconds, wrap=watch)
    return held[0], ticks


def _nodes(tree: CompiledTree, kind: type) -> list[Any]:
    return [node for node in tree.root.iterate() if isinstance(node, kind)]


def test_the_tree_counts_its_ticks_and_every_tick_visits_the_root() -> None:
    tree, ticks = _watched_run(3.0)
    assert tree.tree.count == len(ticks) == 91  # 3 s at 30 Hz, tick 0 included
    assert all(tick[tree.root.id] == Status.RUNNING for tick in ticks)  # the guard root is always RUNNING


def test_while_nobody_owns_the_robot_every_intention_guard_fails_and_idle_runs() -> None:
    tree, ticks = _watched_run(1.0)  # pointing_can starts at 1.0 s: not accepted yet
    guards = _nodes(tree, IntentionGuard)
    assert len(guards) >= 10
    idle_guard = _nodes(tree, IdleGuard)[0]
    idle = next(leaf for leaf in _nodes(tree, SkillLeaf) if leaf.skill.name == "idle")
    last = ticks[-1]
    assert all(last[guard.id] == Status.FAILURE for guard in guards)  # each asked, each FAILURE
    assert last[idle_guard.id] == Status.SUCCESS
    assert last[idle.id] == Status.RUNNING


def test_the_owners_guard_succeeds_and_the_guards_after_it_are_not_asked() -> None:
    tree, ticks = _watched_run(3.0)  # pick_can runs from about 1.7 s
    react = _nodes(tree, IntentionSelector)[0]
    guards = _nodes(tree, IntentionGuard)
    owner = next(g for g in guards if g.intention == "pointing_can")
    last = ticks[-1]
    assert last[owner.id] == Status.SUCCESS
    index = guards.index(owner)
    assert all(last[g.id] == Status.FAILURE for g in guards[:index])  # asked before it, in order
    assert all(g.id not in last for g in guards[index + 1 :])  # the selector stopped at the owner
    assert last[react.id] == Status.RUNNING
    branch = owner.parent
    assert branch is not None
    pick = next(n for n in branch.iterate() if isinstance(n, SkillLeaf) and n.name == "pick_can")
    assert last[pick.id] == Status.RUNNING  # the owner's branch runs its target


def test_py_trees_display_draws_the_visited_statuses() -> None:
    tree, ticks = _watched_run(3.0)
    text = py_trees.display.unicode_tree(tree.root, show_status=True, visited=ticks[-1], previously_visited=ticks[-2])
    assert "react" in text and "pointing_can -> pick_can" in text
    drawn = py_trees.display.ascii_tree(tree.root, show_status=True, visited=ticks[-1])
    assert "--> pointing_can [o]" in drawn  # the owner's guard: SUCCESS
    assert "[x]" in drawn  # the guards asked before it: FAILURE
    assert "--> no intention owns the robot [-]" in drawn  # not asked this tick
