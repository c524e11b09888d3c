"""AcceptIntention: the first node of the task tree, where rules 1-5 of docs/semantics.md happen.

- Every task tick: starts the planner's tick (clock), then lets the planner consider the
  debouncer's reading (:meth:`~rhino_bt.nodes.planner.PlannerState.consider`).
- Always SUCCESS: it decides who owns the robot, the branches below carry it out.
- Not ticked while the safety guard pauses the task tree, so cooldowns do not run out and a
  candidate that reached its threshold during the pause is accepted on the first safe tick.
"""

from __future__ import annotations

from py_trees.common import Status

from rhino_bt.nodes import blackboard
from rhino_bt.nodes.base import RhinoBehaviour


class AcceptIntention(RhinoBehaviour):
    """Rules 1-5: acceptance, cooldown, the request (see the module docstring).

    Args:
        namespace: the tree's blackboard namespace.
    """

    def __init__(self, namespace: str) -> None:
        super().__init__(
            "AcceptIntention", namespace, read=(blackboard.PLANNER, blackboard.INTENT, blackboard.CLOCK)
        )

    def update(self) -> Status:
        """Feed the reading to the planner; SUCCESS."""
        planner = self.bb.planner.get()
        clock = self.bb.clock.get()
        planner.begin_tick(clock.tick, clock.t, clock.dt)
        planner.consider(self.bb.intent.get())
        return Status.SUCCESS
