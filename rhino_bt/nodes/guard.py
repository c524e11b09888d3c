"""IntentionGuard: "intention X (this case of it) owns the robot"; IdleGuard: "nobody does".

- SUCCESS when the planner's owner is this guard's intention and case; FAILURE otherwise.
- The owner is the latched request (rule 2: the human may stop the gesture), except while an
  interrupted manipulation is being undone, when the old branch keeps the robot (rule 6).
- For a context-dependent intention there is one guard per case; the case was chosen when the
  intention was accepted, from the state the interruption leaves.
"""

from __future__ import annotations

from collections.abc import Iterator

import py_trees
from py_trees.common import Status

from rhino_bt.nodes.base import RhinoBehaviour


class Condition(RhinoBehaviour):
    """A condition: SUCCESS or FAILURE within the tick, never RUNNING.

    Its tick is py_trees' tick for a behaviour whose ``initialise`` and ``terminate`` do
    nothing: the status, then the node itself yielded. The react selector asks every guard on
    every tick, so the calls that do nothing are left out.
    """

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """The condition's status this tick."""
        self.status = self.update()
        yield self


class IntentionGuard(Condition):
    """Condition: this intention case owns the robot.

    Args:
        intention: the intention's name.
        case: the index of the case among the intention's cases.
        label: what DOT shows (``pointing_table[right: can]``).
        namespace: the tree's blackboard namespace.
    """

    def __init__(self, intention: str, case: int, label: str, namespace: str) -> None:
        super().__init__(label, namespace)
        self.intention = intention
        self.case = case

    def update(self) -> Status:
        """SUCCESS when the owner is this case, FAILURE otherwise."""
        owner = self.bb.planner.get().owner
        if owner is not None and owner.intention == self.intention and owner.case == self.case:
            return Status.SUCCESS
        return Status.FAILURE


class IdleGuard(Condition):
    """Condition: no intention owns the robot (idle's branch).

    - SUCCESS when the planner has no owner; FAILURE otherwise.

    Args:
        namespace: the tree's blackboard namespace.
    """

    def __init__(self, namespace: str) -> None:
        super().__init__("no intention owns the robot", namespace)

    def update(self) -> Status:
        """SUCCESS when nobody owns the robot, FAILURE otherwise."""
        return Status.SUCCESS if self.bb.planner.get().owner is None else Status.FAILURE
