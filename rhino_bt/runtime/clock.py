"""Clocks for the tick loop: the wall clock, and a simulated clock for ``--dry`` runs.

The loop never sleeps a fixed period: it asks its clock to wait until the next deadline.

- :class:`WallClock` sleeps until the deadline (a real robot, ``--realtime``).
- :class:`SimClock` jumps to the deadline at once, so a dry run goes as fast as the machine
  does and gives the same times every run.
"""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    """What the tick loop needs of a clock."""

    def now(self) -> float:
        """Seconds since the clock started."""
        ...

    def wait_until(self, deadline: float) -> None:
        """Return at ``deadline`` (at once when it has passed)."""
        ...


class SimClock:
    """Simulated time: waiting jumps to the deadline, deterministic and instant."""

    def __init__(self) -> None:
        self._now = 0.0

    def now(self) -> float:
        """The simulated time."""
        return self._now

    def wait_until(self, deadline: float) -> None:
        """Jump to the deadline (time never runs backwards)."""
        self._now = max(self._now, deadline)


class WallClock:
    """The monotonic wall clock, counted from construction."""

    def __init__(self) -> None:
        self._origin = time.monotonic()

    def now(self) -> float:
        """Seconds since construction."""
        return time.monotonic() - self._origin

    def wait_until(self, deadline: float) -> None:
        """Sleep until the deadline; the last half-millisecond is spun for precision."""
        while True:
            remaining = deadline - self.now()
            if remaining <= 0:
                return
            if remaining > 0.0005:
                time.sleep(remaining - 0.0005)
