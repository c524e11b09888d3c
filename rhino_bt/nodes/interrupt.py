"""ReverseSkillInterrupt: the multi-tick cancellation of a manipulation skill (rule 6).

py_trees' ``stop(INVALID)`` is instantaneous, and so is BehaviorTree.CPP's ``halt()``; a robot
holding a half-lifted can needs several seconds to put it back. This node wraps a manipulation
skill's leaf together with the leaf that undoes it:

- Children: the forward :class:`~rhino_bt.nodes.skill.SkillLeaf`, then the *undo* leaf (the
  reverse skill, or the return to the pose saved when the forward skill started).
- While no interruption is asked for, it is transparent: it ticks the forward leaf and takes
  its status.
- When the planner marks the running forward skill as interrupted (another intention was
  accepted), it stops the forward leaf (result ``interrupted``) and, on the same tick, starts
  the undo leaf, keeping the branch RUNNING over as many ticks as the undo takes.
- A reverse that succeeds restores the occupancy and state the forward skill started from;
  return-to-start changes no occupancy. Either way, when the undo ends the planner hands the
  robot to the pending request and this node returns FAILURE (its branch did not complete),
  so the parent lets the new branch in on the same tick.
"""

from __future__ import annotations

from collections.abc import Iterator

import py_trees
from py_trees.common import Status

from rhino_bt.nodes import blackboard
from rhino_bt.nodes.planner import PlannerState, Role, UnwindMode
from rhino_bt.nodes.skill import SkillLeaf
from rhino_bt.policies.base import ReturnPolicy


class ReverseSkillInterrupt(py_trees.composites.Composite):
    """A manipulation skill and what undoes it (see the module docstring).

    Args:
        forward: the manipulation skill's leaf.
        undo: the reverse skill's leaf, or the return-to-start leaf.
        label: what DOT shows (``undo: place_can``).
        namespace: the tree's blackboard namespace.
        returns: the return-to-start leaf's policy (it is told the forward run's start pose
            when the undo starts); None when ``undo`` is a reverse skill.
    """

    def __init__(
        self, forward: SkillLeaf, undo: SkillLeaf, label: str, namespace: str, returns: ReturnPolicy | None = None
    ) -> None:
        super().__init__(label, children=[forward, undo])
        self.forward = forward
        self.undo = undo
        self.returns = returns
        self.undoing = False
        self.bb = blackboard.Ports(label, namespace, read=(blackboard.PLANNER,))

    @property
    def skill_name(self) -> str:
        """The forward skill's name (the resolver dispatches on it)."""
        return self.forward.skill.name

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Forward until interrupted, then the undo leaf until it ends."""
        if self.status != Status.RUNNING:
            self.undoing = False
            self.initialise()
        planner: PlannerState = self.bb.planner.get()
        if not self.undoing:
            unwind = planner.unwind
            run = self.forward.run
            if (
                unwind is not None
                and unwind.mode is UnwindMode.UNDO
                and run is not None
                and planner.active is run
            ):
                self._start_undo(planner)
            else:
                yield from self.forward.tick()
                self.status = self.forward.status
                if self.status != Status.RUNNING:
                    self.stop(self.status)
                yield self
                return
        yield from self.undo.tick()
        if self.undo.status == Status.RUNNING:
            self.status = Status.RUNNING
        else:
            planner.hand_over()
            self.stop(Status.FAILURE)
        yield self

    def _start_undo(self, planner: PlannerState) -> None:
        run = self.forward.run
        assert run is not None
        origin, start_pose = run.origin, run.start_pose
        self.forward.stop(Status.INVALID)  # records the forward run as interrupted
        self.undo.restore = origin if self.undo.fixed_role is Role.REVERSE else None
        if self.returns is not None:
            self.returns.set_goal(start_pose)
        self.undoing = True
