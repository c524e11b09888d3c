"""Intention sources: where each tick's intention probabilities come from.

Every tick the loop hands the source what a learned model needs: the tick's time, the
observation (the robot's joints, what perception reports of the human and, where asked, the
head camera's images) and the robot's occupancy (what each hand holds, the world's state). A
source answers one probability per intention class.

- :class:`ScriptIntentionSource` plays a script's timeline: the scripted intention has
  probability 1 during ``[t, t + hold_s)``, idle otherwise. It is the ground truth that the
  ``--dry`` runs use, and the *oracle* source of ``--sim`` runs; it looks at the time alone.
- :class:`rhino_bt.intent.learned.LearnedIntentionSource` runs the scenario's trained intention
  transformer on the perceived human and the occupancy (``--intention learned``).

:func:`intention_source` is the one place a run's ``--intention`` becomes a source.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Protocol

import numpy as np

from rhino_bt.intent.learned import learned_source
from rhino_bt.scenario import IDLE, IntentionEvent, Scenario, Script
from rhino_bt.signals import Observation


class IntentionSource(Protocol):
    """Gives one probability per intention class each tick."""

    classes: tuple[str, ...]

    def probabilities(self, t: float, observation: Observation, occupancy: Mapping[str, str]) -> np.ndarray:
        """This tick's probabilities, in ``classes`` order.

        Args:
            t: the tick's time (s).
            observation: what the backend read this tick.
            occupancy: the robot's state before this tick: each hand's holding and every world
                variable, by name.
        """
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

    def probabilities(
        self, t: float, observation: Observation | None = None, occupancy: Mapping[str, str] | None = None
    ) -> np.ndarray:
        """One-hot probabilities of the intention shown at ``t`` (the script alone decides)."""
        row: np.ndarray = self._onehot[self.intention_at(t)]
        return row


INTENTION_SOURCES = ("oracle", "learned")
"""What ``--intention`` may name: the script's ground truth, or the scenario's learned model."""


def default_intention(scenario: Scenario) -> str:
    """``learned`` when the scenario names an intention model, else ``oracle``."""
    return "learned" if scenario.intention_model is not None else "oracle"


def intention_source(kind: str | None, script: Script) -> IntentionSource:
    """The source a run's ``--intention`` asks for.

    Args:
        kind: ``oracle`` (the script's timeline), ``learned`` (the model the scenario names:
            :func:`rhino_bt.intent.learned.learned_source`), or None for
            :func:`default_intention`.
        script: the script being played.

    Raises:
        ValueError: for another kind.
        rhino_bt.errors.ScenarioError: for ``learned`` without a usable model (at the
            scenario's ``intention_model:`` line).
    """
    kind = kind or default_intention(script.scenario)
    if kind == "oracle":
        return ScriptIntentionSource(script, list(script.scenario.intentions))
    if kind == "learned":
        return learned_source(script.scenario)
    raise ValueError(f"unknown intention source {kind!r}: expected one of {INTENTION_SOURCES}")
