"""The tree's blackboard: one namespace per compiled tree, and the keys its nodes share.

py_trees keeps one process-wide blackboard; a compiled tree claims a namespace of its own
(``/rhino/<scenario>_<n>``), so two trees in one process never see each other's keys. The
runtime writes the inputs of a tick, the nodes write the outputs.

Keys, relative to the tree's namespace:

- ``observation`` (runtime -> nodes): the backend's :class:`~rhino_bt.backends.base.Observation`.
- ``intent`` (runtime -> nodes): the debouncer's :class:`~rhino_bt.intent.debouncer.IntentReading`.
- ``clock`` (runtime -> nodes): :class:`TickClock`, this tick's number, time and period.
- ``planner`` (compile -> nodes): the shared :class:`~rhino_bt.nodes.planner.PlannerState`.
- ``safety`` (SafetySupervisor -> everyone): the :class:`~rhino_bt.nodes.safety.SafetyReport`.
- ``command`` (nodes -> runtime): this tick's :class:`~rhino_bt.backends.base.Command`.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from dataclasses import dataclass

import py_trees

OBSERVATION = "observation"
INTENT = "intent"
CLOCK = "clock"
PLANNER = "planner"
SAFETY = "safety"
COMMAND = "command"

_serial = itertools.count(1)


@dataclass(frozen=True)
class TickClock:
    """This tick's clock as the runtime saw it.

    Args:
        tick: the tick number, from 0.
        t: the tick's time (s).
        dt: time since the previous tick (s); what the tick adds to running timers.
    """

    tick: int
    t: float
    dt: float


def new_namespace(scenario_id: str) -> str:
    """A blackboard namespace no other tree in this process uses."""
    return f"/rhino/{scenario_id}_{next(_serial)}"


def client(
    name: str, namespace: str, *, read: Iterable[str] = (), write: Iterable[str] = ()
) -> py_trees.blackboard.Client:
    """A blackboard client in ``namespace`` with the given keys registered.

    Args:
        name: the owner's name (shown in py_trees' blackboard views).
        namespace: the tree's namespace.
        read: keys the owner reads.
        write: keys the owner writes (and may read).
    """
    bb = py_trees.blackboard.Client(name=name, namespace=namespace)
    for key in read:
        bb.register_key(key, access=py_trees.common.Access.READ)
    for key in write:
        bb.register_key(key, access=py_trees.common.Access.WRITE)
    return bb
