"""The debouncer: turns per-tick intention probabilities into a stable candidate.

The intention recogniser (a script, the simulation's ground truth, or the learned
transformer) gives one probability per intention class every tick. Single frames flicker, so
RHINO averages the last ``window`` frames and calls the arg-max of that average the
*candidate*; its *count* is how many consecutive ticks it has been the candidate. Acceptance
(rule 1 of docs/semantics.md) compares the count with a threshold that depends on what the robot does,
which is the planner's business, not the debouncer's.

- Ties in the average keep the previous candidate, else the class declared first wins, so the
  same input always gives the same candidate.
- Every unbroken run of one candidate has its own ``run_id``, so the planner can accept a run
  at most once.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class IntentReading:
    """The debouncer's output for one tick.

    Args:
        raw: the arg-max of this tick's probabilities alone.
        candidate: the arg-max of the probabilities averaged over the window.
        count: consecutive ticks ``candidate`` has been the candidate (1 on its first).
        run_id: identifies the unbroken run of this candidate.
        confidence: the candidate's averaged probability.
    """

    raw: str
    candidate: str
    count: int
    run_id: int
    confidence: float


class Debouncer:
    """Window average, arg-max and consecutive count over a fixed set of intention classes.

    Args:
        classes: the intention names, in declaration order (the tie-break order).
        window: how many ticks to average over (``planner.window``).

    Raises:
        ValueError: for an empty class list or a window below 1.
    """

    def __init__(self, classes: Sequence[str], window: int) -> None:
        if not classes:
            raise ValueError("the debouncer needs at least one intention class")
        if window < 1:
            raise ValueError(f"window must be at least 1, got {window}")
        self.classes: tuple[str, ...] = tuple(classes)
        self.window = window
        self._index = {name: i for i, name in enumerate(self.classes)}
        self._frames = np.zeros((window, len(self.classes)))
        self._sum = np.zeros(len(self.classes))
        self._filled = 0
        self._next = 0
        self._candidate = -1
        self._count = 0
        self._run_id = 0

    def index(self, name: str) -> int:
        """The column of an intention class.

        Raises:
            KeyError: for a class the debouncer does not know.
        """
        return self._index[name]

    def update(self, probabilities: np.ndarray) -> IntentReading:
        """Add one tick's probabilities and return the reading.

        Args:
            probabilities: one value per class, in ``classes`` order.

        Returns:
            The reading for this tick.

        Raises:
            ValueError: when the vector has the wrong length or holds NaN.
        """
        p = np.asarray(probabilities, dtype=float)
        if p.shape != (len(self.classes),):
            raise ValueError(f"expected {len(self.classes)} probabilities, got shape {p.shape}")
        if not np.isfinite(p.sum()):
            raise ValueError("intention probabilities hold NaN or inf")
        self._sum += p - self._frames[self._next]
        self._frames[self._next] = p
        self._next = (self._next + 1) % self.window
        self._filled = min(self._filled + 1, self.window)
        total = self._sum
        best = int(total.argmax())  # the first maximum: declaration order breaks ties
        # float sums drift: a previous candidate within 1e-9 of the best counts as tied, and stays
        chosen = self._candidate if self._candidate >= 0 and total[self._candidate] >= total[best] - 1e-9 else best
        if chosen == self._candidate:
            self._count += 1
        else:
            self._candidate, self._count = chosen, 1
            self._run_id += 1
        return IntentReading(
            raw=self.classes[int(p.argmax())],
            candidate=self.classes[chosen],
            count=self._count,
            run_id=self._run_id,
            confidence=float(total[chosen]) / self._filled,
        )
