"""Human perception of a real robot: the adapter a backend reads the perceived human from.

In simulation the world itself reports the human (:mod:`rhino_bt.sim.perception`, through the
tracker's errors of :mod:`rhino_bt.sim.tracking`). A real robot sees its human through a camera
and a body and hand tracker, a process of its own that runs beside the tree at its own rate.
Each tick the backend puts the newest of its reports into the
:class:`~rhino_bt.signals.Observation`, as a :class:`~rhino_bt.signals.HumanObservation`: the 10
hand points (what the safety guard measures the arms against) and, where perception reports
them, the :class:`~rhino_bt.signals.HumanFeatures` (what ``--intention learned`` reads).

- :class:`HumanPerception` is the protocol: ``poll()`` gives the newest report
  (:class:`PerceivedHuman`: the observation, or None while no human is seen; the publisher's
  stamp; when it arrived here), ``close()`` stops it. The backend judges freshness itself: a
  report older than its ``human_timeout_s`` counts as no observation, and the safety guard
  holds the robot after its own timeout (fail-safe). The H1 over DDS takes one as
  ``H1DdsBackend(perception=...)``; a tracker with an API of its own (a library in this
  process, a socket) gets an adapter written against this protocol.
- :class:`DdsHumanPerception`, the default, reads this project's two DDS topics
  (:mod:`rhino_bt.backends.h1_dds.messages`) and pairs them by stamp (:class:`StampPairing`).

What a perception process must publish for the DDS adapter, per frame, at 30 Hz or more, on
the robot's domain and interface (positions in metres in the robot's base frame, the pelvis):

- on ``rt/rhino/human_hands`` a ``rhino_bt::msg::dds_::HumanHands_``: ``stamp`` (its own
  time, s), ``valid`` (0 while no human is seen), the 10 hand points (left wrist, thumb, index,
  middle and pinky tips, then the right hand's);
- on ``rt/rhino/human_features`` a ``rhino_bt::msg::dds_::HumanFeatures_`` of the same frame
  with the same ``stamp`` (the members are documented on the struct): best written just
  *before* the frame's hand points, so that a reader holding the points already has them.

Hand points alone are enough for the safety guard and for the oracle intentions; a frame whose
features are missing, or carry another stamp, is reported with ``features=None``, which the
learned intention source takes as a frame where the human was not perceived.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from rhino_bt.signals import HumanFeatures, HumanObservation

if TYPE_CHECKING:
    from rhino_bt.backends.h1_dds.dds import DdsNode

PAIRING_DEPTH = 8
"""How many recent frames' features :class:`StampPairing` keeps to match hand points against
(a quarter of a second at 30 Hz: a frame's features may arrive a poll before or after its points)."""


@dataclass(frozen=True)
class PerceivedHuman:
    """The newest report of perception.

    Args:
        observation: the human as perceived in that frame, or None when perception reported
            that it sees no human.
        stamp: the publisher's time of the frame (s, its own clock: only compared with other
            stamps of the same publisher).
        received_at: when the report arrived here (``time.monotonic()``, s): its age is measured
            from it.
    """

    observation: HumanObservation | None
    stamp: float
    received_at: float

    def age_s(self, now: float | None = None) -> float:
        """Seconds since the report arrived.

        Args:
            now: the ``time.monotonic()`` to measure at; the current one when None.

        Returns:
            The age (s).
        """
        return (time.monotonic() if now is None else now) - self.received_at


class HumanPerception(Protocol):
    """The perceived human as a backend reads it (module docstring)."""

    def poll(self) -> PerceivedHuman | None:
        """Take in what arrived and give the newest report.

        The backend calls it often (each read and write, and from its watchdog thread, never
        two at once), so it must not block: it returns what has arrived.

        Returns:
            The newest report, or None when none has arrived yet.
        """
        ...

    def close(self) -> None:
        """Stop reading (the backend closes it when it closes)."""
        ...


class StampPairing:
    """Pairs a perceived human's hand points with the features of the same frame, by stamp.

    The two arrive on separate streams; the hand points decide what the newest frame is (the
    safety guard must see the newest points without waiting for anything else), and that
    frame gets the features of its stamp when they have come, before or after the points.

    Args:
        depth: how many recent frames' features are kept to match against.
    """

    def __init__(self, depth: int = PAIRING_DEPTH) -> None:
        self.depth = depth
        self._features: OrderedDict[float, HumanFeatures | None] = OrderedDict()
        self._points: np.ndarray | None = None
        self._stamp = 0.0
        self._received_at = -1.0
        self._current: PerceivedHuman | None = None
        self._stale = False

    def hands(self, stamp: float, points: np.ndarray | None, received_at: float) -> None:
        """A frame's hand points arrived.

        Args:
            stamp: the frame's stamp.
            points: the 10 x 3 hand points, or None when the frame has no human.
            received_at: when they arrived (``time.monotonic()``).
        """
        self._points, self._stamp, self._received_at = points, stamp, received_at
        self._stale = True

    def features(self, stamp: float, features: HumanFeatures | None) -> None:
        """A frame's features arrived.

        Args:
            stamp: the frame's stamp.
            features: its features, or None when the frame has none.
        """
        self._features[stamp] = features
        self._features.move_to_end(stamp)
        while len(self._features) > self.depth:
            self._features.popitem(last=False)
        if stamp == self._stamp:
            self._stale = True

    def current(self) -> PerceivedHuman | None:
        """The newest frame, with its features when they have come.

        Returns:
            The report, or None before the first hand points.
        """
        if self._received_at < 0:
            return None
        if self._stale or self._current is None:
            observation = None
            if self._points is not None:
                observation = HumanObservation(self._points, self._features.get(self._stamp))
            self._current = PerceivedHuman(observation, self._stamp, self._received_at)
            self._stale = False
        return self._current


class DdsHumanPerception:
    """The perceived human from this project's DDS topics (module docstring).

    Args:
        node: the participant to read on (the backend's own).
        depth: how many recent frames' features are kept to pair with hand points.
    """

    def __init__(self, node: DdsNode, depth: int = PAIRING_DEPTH) -> None:
        # the message types need cyclonedds (the h1 extra): imported when a DDS adapter is made
        from rhino_bt.backends.h1_dds.messages import (
            TOPIC_HUMAN,
            TOPIC_HUMAN_FEATURES,
            HumanFeatures_,
            HumanHands_,
        )

        self._hands_reader = node.reader(TOPIC_HUMAN, HumanHands_)
        self._features_reader = node.reader(TOPIC_HUMAN_FEATURES, HumanFeatures_)
        self._pairing = StampPairing(depth)
        self.hands_taken = 0
        """How many hand-point messages were taken."""
        self.features_taken = 0
        """How many feature messages were taken."""

    def poll(self) -> PerceivedHuman | None:
        """Take the newest message of each topic and give the newest frame (:class:`HumanPerception`)."""
        from rhino_bt.backends.h1_dds.dds import latest  # needs cyclonedds (the h1 extra)
        from rhino_bt.backends.h1_dds.messages import features_of, points_of  # needs cyclonedds too

        now = time.monotonic()
        # The hand points first: a publisher that writes a frame's features before its points
        # has then sent the features of the points taken here already (taken now or earlier).
        hands = latest(self._hands_reader)
        if hands is not None:
            self._pairing.hands(float(hands.stamp), points_of(hands), now)
            self.hands_taken += 1
        features = latest(self._features_reader)
        if features is not None:
            self._pairing.features(float(features.stamp), features_of(features))
            self.features_taken += 1
        return self._pairing.current()

    def close(self) -> None:
        """Nothing to stop: the readers belong to the node's participant and end with it."""
