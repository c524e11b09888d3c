"""The tree's sequences and selectors: py_trees' composites, ticked without per-tick logging.

py_trees' ``Sequence.tick``, ``Selector.tick`` and their ``stop`` format a debug message on every
call, whether or not anything logs it. The react selector asks every branch's guard on every tick, so that
cost would be paid once per branch, 30 times a second, beside a controller. These subclasses
tick with the same algorithm, the same calls in the same order and the same statuses, and stay
py_trees composites (``isinstance``, visitors, ``py_trees.display``). Only the variant without
memory is needed (every tick starts from the first child).

Sequence:

- Ticks its children in order while they succeed; the first that does not decides: RUNNING is
  the sequence's status, FAILURE stops it. Every child after the deciding one that is not
  INVALID is stopped (a runner left over from an earlier tick).
- SUCCESS when every child succeeded.

Selector:

- Ticks its children in order until one is RUNNING or SUCCESS, which is the selector's status.
  When that child is another than the one that decided the previous tick, every child after it
  that is not INVALID is stopped (a priority interrupt).
- FAILURE when every child failed.
"""

from __future__ import annotations

from collections.abc import Iterator

import py_trees
from py_trees.common import Status


class Sequence(py_trees.composites.Sequence):
    """py_trees' ``Sequence`` without memory, ticked without logging (module docstring).

    Args:
        name: the node's name.
        children: the children, in order.
    """

    def __init__(self, name: str, children: list[py_trees.behaviour.Behaviour]) -> None:
        super().__init__(name, memory=False, children=children)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Tick the children in order (module docstring)."""
        children = self.children
        if self.status != Status.RUNNING:
            for child in children:
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self.initialise()
        for index, child in enumerate(children):
            self.current_child = child
            yield from child.tick()
            if child.status == Status.SUCCESS:
                continue
            for later in children[index + 1 :]:
                if later.status != Status.INVALID:
                    later.stop(Status.INVALID)
            if child.status == Status.RUNNING:
                self.status = Status.RUNNING
            else:
                self.stop(child.status)
            yield self
            return
        self.stop(Status.SUCCESS)
        yield self

    def stop(self, new_status: Status = Status.INVALID) -> None:
        """py_trees' composite stop (INVALID stops every child), without the debug message (and
        without renewing ``iterator``, which nothing in py_trees reads)."""
        _stop(self, new_status)


class Selector(py_trees.composites.Selector):
    """py_trees' ``Selector`` without memory, ticked without logging (module docstring).

    Args:
        name: the node's name.
        children: the children, highest priority first.
    """

    def __init__(self, name: str, children: list[py_trees.behaviour.Behaviour]) -> None:
        super().__init__(name, memory=False, children=children)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Tick the children in order until one runs or succeeds (module docstring)."""
        yield from self.select()
        yield self

    def select(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """One pass of the selection: the children's nodes as they tick, not the selector itself."""
        children = self.children
        if self.status != Status.RUNNING:
            self.current_child = children[0] if children else None
            self.initialise()
        previous = self.current_child
        for child in children:
            yield from child.tick()
            if child.status != Status.RUNNING and child.status != Status.SUCCESS:
                continue
            self.current_child = child
            if previous is not child:
                passed = False
                for other in children:
                    if passed and other.status != Status.INVALID:
                        other.stop(Status.INVALID)
                    passed = passed or other is child
            if child.status == Status.SUCCESS:
                self.stop(Status.SUCCESS)
            else:
                self.status = Status.RUNNING
            return
        self.stop(Status.FAILURE)
        self.current_child = children[-1] if children else None

    def stop(self, new_status: Status = Status.INVALID) -> None:
        """py_trees' composite stop (INVALID stops every child), without the debug message (and
        without renewing ``iterator``, which nothing in py_trees reads)."""
        _stop(self, new_status)


def _stop(composite: py_trees.composites.Composite, new_status: Status) -> None:
    if new_status == Status.INVALID:
        composite.current_child = None
        for child in composite.children:
            if child.status != Status.INVALID:
                child.stop(new_status)
    composite.terminate(new_status)
    composite.status = new_status
