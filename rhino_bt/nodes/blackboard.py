"""The tree's blackboard: one namespace per compiled tree, and the keys its nodes share.

py_trees keeps one process-wide blackboard; a compiled tree claims a namespace of its own
(``/rhino/<scenario>_<n>``), so two trees in one process never see each other's keys. The
runtime writes the inputs of a tick, the nodes write the outputs.

Keys, relative to the tree's namespace:

- ``observation`` (runtime -> nodes): the backend's :class:`~rhino_bt.signals.Observation`.
- ``intent`` (runtime -> nodes): the debouncer's :class:`~rhino_bt.intent.debouncer.IntentReading`.
- ``clock`` (runtime -> nodes): :class:`TickClock`, this tick's number, time and period.
- ``planner`` (compile -> nodes): the shared :class:`~rhino_bt.nodes.planner.PlannerState`.
- ``safety`` (SafetySupervisor -> everyone): the :class:`~rhino_bt.nodes.safety.SafetyReport`.
- ``command`` (nodes -> runtime): this tick's :class:`~rhino_bt.signals.Command`.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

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


class BlackboardAccessError(AttributeError):
    """A node wrote a key it registered for reading only (a bug in the node, not in the input)."""


class Port:
    """One key of a node's blackboard client, fast enough for the 30 Hz path.

    - The key is registered with the node's py_trees client, READ or WRITE, so py_trees'
      blackboard views show who reads and writes what.
    - ``get`` and ``set`` go straight to the blackboard's storage unless py_trees' activity
      stream is on (for debugging), in which case they go through the client and are recorded
      as usual.
    - ``set`` on a key registered READ raises, on the fast path too: the access a node declares
      is the access it has.

    Args:
        bb: the node's client, with ``key`` registered.
        key: the key, relative to the client's namespace.
        writable: whether the key was registered WRITE.
    """

    __slots__ = ("_bb", "key", "path", "writable")

    def __init__(self, bb: py_trees.blackboard.Client, key: str, writable: bool = False) -> None:
        self._bb = bb
        self.key = key
        self.path = bb.namespace.rstrip("/") + "/" + key
        self.writable = writable

    def get(self) -> Any:
        """The key's value."""
        if py_trees.blackboard.Blackboard.activity_stream is None:
            return py_trees.blackboard.Blackboard.storage[self.path]
        return getattr(self._bb, self.key)

    def set(self, value: object) -> None:
        """Write the key.

        Raises:
            BlackboardAccessError: when the key is registered for reading only.
        """
        if not self.writable:
            raise BlackboardAccessError(f"'{self._bb.name}' registered '{self.key}' READ and cannot write it")
        if py_trees.blackboard.Blackboard.activity_stream is None:
            py_trees.blackboard.Blackboard.storage[self.path] = value
        else:
            setattr(self._bb, self.key, value)


class Ports:
    """A node's blackboard client and one :class:`Port` attribute per registered key.

    ``ports.planner.get()`` reads the ``planner`` key, ``ports.command.set(c)`` writes ``command``.

    Args:
        name: the owner's name.
        namespace: the tree's namespace.
        read: keys the owner reads.
        write: keys the owner writes (and may read).
    """

    def __init__(self, name: str, namespace: str, *, read: Iterable[str] = (), write: Iterable[str] = ()) -> None:
        writes = tuple(write)
        self.client = client(name, namespace, read=read, write=writes)
        for key in read:
            setattr(self, key, Port(self.client, key))
        for key in writes:
            setattr(self, key, Port(self.client, key, writable=True))

    def __getattr__(self, key: str) -> Port:
        raise AttributeError(f"key '{key}' is not registered with this node's blackboard client")
