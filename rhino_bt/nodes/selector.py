"""IntentionSelector: the "react" selector, one guarded branch per intention case, idle last.

A priority selector (:class:`rhino_bt.nodes.composites.Selector`, without memory) over branches whose
guards decide:

- Children: one ``Sequence [IntentionGuard, OccupancyResolver]`` per intention case, then
  ``Sequence [IdleGuard, SkillLeaf idle]``. Each tick the guards are asked in order; the first
  branch whose guard holds (its intention case owns the robot, or nobody does) runs. The guards
  are mutually exclusive, so exactly one branch runs on a tick, whatever the order.
- A branch that stops holding its guard is stopped by its own sequence (``stop(INVALID)``),
  which ends its running skill.
- A branch that ends after handing the robot to another owner (an undone interruption, a
  served plan, a refusal) is followed by the new owner's branch on the same tick: the selector
  asks its guards again while the owner changed and no branch is running.
- Status: the status of the branch that ran (FAILURE only when no guard held).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import py_trees
from py_trees.common import Status

from rhino_bt.nodes import blackboard
from rhino_bt.nodes.composites import Selector
from rhino_bt.nodes.planner import PlannerState

MAX_HANDOVERS = 4
"""How many times one tick follows the robot from owner to owner (a bound, never reached)."""


class IntentionSelector(Selector):
    """The branch whose guard holds runs (see the module docstring).

    Args:
        branches: (intention, case) -> its guarded branch.
        idle: the guarded idle branch, last.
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
        super().__init__(label, children=[*branches.values(), idle])
        self.bb = blackboard.Ports(label, namespace, read=(blackboard.PLANNER,))

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """py_trees' selector tick, asked again on the same tick when the robot changed owner."""
        planner: PlannerState = self.bb.planner.get()
        for _ in range(MAX_HANDOVERS):
            owner = planner.owner
            yield from self.select()  # a parent stops listening once a node yields itself: that comes last
            if self.status == Status.RUNNING or planner.owner is owner:
                break
        yield self
