"""A node's blackboard ports have the access they were registered with, and one client each."""

from __future__ import annotations

import py_trees
import pytest

from rhino_bt.nodes import blackboard
from rhino_bt.nodes.guard import IntentionGuard
from rhino_bt.nodes.skill import SkillLeaf
from rhino_bt.policies.standin import IdlePolicy
from rhino_bt.robots.h1 import H1
from rhino_bt.scenario import Skill, SkillKind


def test_a_key_registered_read_cannot_be_written_on_the_fast_path_either() -> None:
    namespace = blackboard.new_namespace("ports")
    ports = blackboard.Ports("reader", namespace, read=(blackboard.PLANNER,), write=(blackboard.COMMAND,))
    ports.command.set(None)  # WRITE: allowed
    with pytest.raises(blackboard.BlackboardAccessError, match="registered 'planner' READ"):
        ports.planner.set(object())


def test_each_node_registers_one_client_with_its_own_keys() -> None:
    namespace = blackboard.new_namespace("ports")
    before = set(py_trees.blackboard.Blackboard.clients)
    guard = IntentionGuard("waving", 0, "waving", namespace)
    leaf = SkillLeaf(Skill(name="idle", kind=SkillKind.IDLE), IdlePolicy(H1), namespace)
    added = set(py_trees.blackboard.Blackboard.clients) - before
    assert added == {guard.bb.client.id(), leaf.bb.client.id()}  # no orphan client left behind
    assert leaf.bb.command.writable and not leaf.bb.observation.writable
    assert not guard.bb.planner.writable
