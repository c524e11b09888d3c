"""Intention sources: where each tick's intention probabilities come from.

- :class:`ScriptIntentionSource` plays a script's timeline: the scripted intention has
  probability 1 during ``[t, t + hold_s)``, idle otherwise. It is the ground truth that the
  ``--dry`` runs use, and the *oracle* source of ``--sim`` runs.
- The learned transformer (a later stage) implements the same protocol on the human
  observation.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from rhino_bt.scenario import IDLE, IntentionEvent, Script


class IntentionSource(Protocol):
    """Gives one probability per intention class for the time ``t``."""

    classes: tuple[str, ...]

    def probabilities(self, t: float) -> np.ndarray:
        """The probabilities at time ``t``, in ``classes`` order."""
        ...


class ScriptIntentionSource:
    """Plays a script's intention events as one-hot probabilities.

    Overlapping events: the one that started last wins.

    Args:
        script: the script to play.
        classes: the intention classes, in declaration order.
    """

    def __init__(self, script: Script, classes: Sequence[str]) -> None:
        self.classes = tuple(classes)
        index = {name: i for i, name in enumerate(self.classes)}
        self._idle = index.get(IDLE, 0)
        self._events = [
            (e.t, e.t + e.hold_s, index[e.intention])
            for e in script.timeline
            if isinstance(e, IntentionEvent)
        ]
        self._onehot = np.eye(len(self.classes))

    def intention_at(self, t: float) -> int:
        """The class index the human shows at time ``t``."""
        shown = self._idle
        eps = 1e-9
        for start, end, index in self._events:
            if start - eps <= t < end - eps:
                shown = index
        return shown

    def probabilities(self, t: float) -> np.ndarray:
        """One-hot probabilities of the intention shown at ``t``."""
        row: np.ndarray = self._onehot[self.intention_at(t)]
        return row
