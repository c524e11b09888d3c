"""IntentionSwitch: the "react" selector, one branch per intention case and idle last.

Its guards are mutually exclusive (exactly one intention case owns the robot, or none), so a
priority selector would tick every guard before the owner's. This node is the selector of
that special case, like BehaviorTree.CPP's ``Switch``: it dispatches straight to the owner's
branch.

- Children: one ``Sequence [IntentionGuard, OccupancyResolver]`` per intention case, then the
  idle SkillLeaf, which runs whenever no intention owns the robot.
- Switching branches stops the previous one (``stop(INVALID)``), which ends its running skill.
- A branch that ends after handing the robot to another owner (an undone interruption, a
  served plan, a refusal) is followed by the new owner's branch on the same tick.
- Status: the status of the last branch it ticked.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

import py_trees
from py_trees.common import Status

from rhino_bt.nodes import blackboard
from rhino_bt.nodes.planner import PlannerState, Request

_MAX_HANDOVERS = 4


class IntentionSwitch(py_trees.composites.Composite):
    """Dispatch to the branch of the intention case that owns the robot.

    Args:
        branches: (intention, case) -> branch.
        idle: the idle leaf, ticked when no intention owns the robot.
        label: what DOT shows.
        namespace: the tree's blackboard namespace.
    """

    def __init__(
        self,
        branches: Mapping[tuple[str, int], py_trees.behaviour.Behaviour],
        idle: py_trees.behaviour.Behaviour,
        label: str,
        namespace: str,
    ) -> None:
        children: Sequence[py_trees.behaviour.Behaviour] = [*branches.values(), idle]
        super().__init__(label, children=list(children))
        self._branches = dict(branches)
        self._idle = idle
        self.bb = blackboard.Ports(label, namespace, read=(blackboard.PLANNER,))

    def branch_for(self, owner: Request | None) -> py_trees.behaviour.Behaviour:
        """The branch of an owner (idle for None)."""
        if owner is None:
            return self._idle
        return self._branches[(owner.intention, owner.case)]

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Tick the owner's branch, following hand-overs within the tick."""
        if self.status != Status.RUNNING:
            self.initialise()
        planner: PlannerState = self.bb.planner.get()
        child = self._idle
        for _ in range(_MAX_HANDOVERS):
            owner = planner.owner
            child = self.branch_for(owner)
            previous = self.current_child
            if previous is not None and previous is not child and previous.status == Status.RUNNING:
                previous.stop(Status.INVALID)
            self.current_child = child
            yield from child.tick()
            if child.status == Status.RUNNING or planner.owner is owner:
                break  # else the branch handed the robot over: follow on this tick
        self.status = child.status
        yield self
