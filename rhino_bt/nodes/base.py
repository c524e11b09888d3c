"""The lifecycle shared by rhino-bt's nodes: py_trees' behaviour lifecycle, kept lean.

Every node is a :class:`py_trees.behaviour.Behaviour` with the usual template methods
(``initialise`` when it starts, ``update`` every tick, ``terminate`` when it stops). The tree is
ticked at 30 Hz beside a real-time controller, so :meth:`RhinoBehaviour.tick` is py_trees'
own tick algorithm without the per-tick debug string formatting: the same calls, in the same
order, with the same statuses.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import py_trees
from py_trees.common import Status

from rhino_bt.nodes import blackboard


class RhinoBehaviour(py_trees.behaviour.Behaviour):
    """A py_trees behaviour bound to one tree's blackboard namespace.

    Args:
        name: the node's name, as DOT and logs show it.
        namespace: the tree's blackboard namespace.
        read: the blackboard keys the node reads (its ports).
        write: the keys it writes.
    """

    def __init__(
        self,
        name: str,
        namespace: str,
        *,
        read: Iterable[str] = (blackboard.PLANNER,),
        write: Iterable[str] = (),
    ) -> None:
        super().__init__(name)
        self.namespace = namespace
        self.bb = blackboard.Ports(name, namespace, read=read, write=write)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """py_trees' tick: initialise if not running, update, stop when done, yield self."""
        if self.status != Status.RUNNING:
            self.initialise()
        new_status = self.update()
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def stop(self, new_status: Status = Status.INVALID) -> None:
        """py_trees' stop: terminate, take the new status.

        py_trees also renews ``self.iterator`` here; nothing in py_trees reads it any more (its
        ``tick_once`` ticks afresh), and a guard that fails is stopped on every tick.
        """
        self.terminate(new_status)
        self.status = new_status
