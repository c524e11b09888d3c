"""IntentionGuard: "intention X (this case of it) owns the robot".

- SUCCESS when the planner's owner is this guard's intention and case; FAILURE otherwise.
- The owner is the latched request (rule 2: the human may stop the gesture), except while an
  interrupted manipulation is being undone, when the old branch keeps the robot (rule 6).
- For a context-dependent intention there is one guard per case; the case was chosen when the
  intention was accepted, from the state the interruption leaves.
"""

from __future__ import annotations

from py_trees.common import Status

from rhino_bt.nodes.base import RhinoBehaviour


class IntentionGuard(RhinoBehaviour):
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
