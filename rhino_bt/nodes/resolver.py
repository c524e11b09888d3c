"""OccupancyResolver: expands a target skill into its cheapest prerequisites and runs them.

- On start: asks the occupancy graph for the cheapest series of resolvable skills from the
  current state to one that meets the target's start condition and ``requires`` (rule 7), and
  makes the planner's plan ``[prerequisites..., target]``. No path (the interruption left a
  state from which the target cannot be reached): the request is refused and the node fails.
- Every tick: ticks the child that runs the plan's head. When it succeeds, the next skill
  starts on the same tick; when the plan is done, the request is served (SUCCESS).
- A skill that fails or times out drops the rest of the plan (rule 8): FAILURE.
- When another request has taken the robot meanwhile (an interruption was undone, or a
  ``finish`` skill completed with a request pending), the node fails without touching the plan
  of the new owner, so the parent dispatches to the new branch.
- Children: one per skill that can occur in any plan of this target (computed at compile time
  over every reachable state), the target last; each is a SkillLeaf or a ReverseSkillInterrupt.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import py_trees
from py_trees.common import Status

from rhino_bt.nodes import blackboard
from rhino_bt.nodes.interrupt import ReverseSkillInterrupt
from rhino_bt.nodes.planner import PlannerState, UnwindMode
from rhino_bt.nodes.skill import SkillLeaf
from rhino_bt.scenario import Skill

SkillNode = SkillLeaf | ReverseSkillInterrupt


def skill_of(node: SkillNode) -> str:
    """The name of the skill a resolver child runs."""
    return node.skill_name if isinstance(node, ReverseSkillInterrupt) else node.skill.name


class OccupancyResolver(py_trees.composites.Composite):
    """Prerequisites, then the target (see the module docstring).

    Args:
        target: the target skill.
        intention: the intention whose branch this is.
        case: the case of the intention.
        children: one node per skill that may run, the target's last.
        label: what DOT shows (``pick_can needs [any, empty]``).
        namespace: the tree's blackboard namespace.
    """

    def __init__(
        self,
        target: Skill,
        intention: str,
        case: int,
        children: Sequence[SkillNode],
        label: str,
        namespace: str,
    ) -> None:
        super().__init__(label, children=list(children))
        self.target = target
        self.intention = intention
        self.case = case
        self._by_skill = {skill_of(child): child for child in children}
        self._refused = False
        self.bb = blackboard.Ports(label, namespace, read=(blackboard.PLANNER,))

    def _make_plan(self, planner: PlannerState) -> bool:
        if not planner.make_plan(self.target):
            return False
        missing = [name for name in planner.plan if name not in self._by_skill]
        if missing:
            raise RuntimeError(f"resolver '{self.name}' has no child for prerequisites {missing}")
        return True

    def initialise(self) -> None:
        """Plan from the current state; refuse when no path exists."""
        self._refused = not self._make_plan(self.bb.planner.get())

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Run the plan's head; move on, finish or fail as it ends."""
        if self.status != Status.RUNNING:
            self.initialise()
        planner: PlannerState = self.bb.planner.get()
        status = Status.FAILURE
        while not self._refused and planner.plan:
            owner = planner.owner
            child = self._by_skill[planner.plan[0]]
            yield from child.tick()
            if child.status == Status.RUNNING:
                status = Status.RUNNING
                break
            if planner.owner is not owner:  # handed over (an undo ended), even to an equal request
                break
            if planner.unwind is not None and planner.unwind.mode is UnwindMode.FINISH:
                planner.hand_over()  # the finishing skill is done: the pending request's turn
                break
            if child.status != Status.SUCCESS:
                planner.finish_request()  # a failed step drops the rest of the plan
                break
            head = planner.advance()
            if head is None:
                planner.finish_request()
                status = Status.SUCCESS
                break
            if not planner.occupancy.meets(head.precondition) and not self._make_plan(planner):
                break
        if status == Status.RUNNING:
            self.status = status
        else:
            self.stop(status)
        yield self
