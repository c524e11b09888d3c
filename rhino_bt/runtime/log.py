"""The tick log: one JSON object per tick, one line each (JSON lines).

Fields of every line:

- ``tick``, ``t``: the tick number and its time on the run's clock (s).
- ``dt_ms``: the tick's work time on the wall clock (the one field that differs between two
  runs of the same script; see :data:`WALL_CLOCK_FIELDS`).
- ``candidate``, ``count``: the debouncer's candidate and its consecutive count.
- ``accepted``: the intention accepted on this tick, or null.
- ``refused``: the intention refused on this tick for lack of a path (or of a matching case),
  or null; ``dropped``: the intention dropped on this tick, or the cancel ignored, because the
  running skill has ``on_interrupt: none``, or null. The summary's ``refusals`` entry of that
  tick has its ``kind`` (refused, dropped, ignored) and why.
- ``request``: the current request (the last accepted intention), or null.
- ``skill``, ``skill_status``: the running skill and its status (``RUNNING`` ...), or null.
- ``progress``, ``phase``: the running skill's policy's last progress (null when it cannot
  tell) and what it is doing in a word (a scripted expert's phase, e.g. ``lift``, or null).
- ``plan``: the skills still to run for the owner.
- ``occupancy``: what each hand holds; ``state``: the world-state values.
- ``unsafe``, ``min_dist_m``, ``nearest_pair``, ``paused``: the safety supervisor's verdict:
  whether the task tree is paused, the minimum robot-human distance (m; null without a human
  observation) and the pair that attains it, ``[robot key point, human hand point]`` by name
  (``right_kp_wrist``, ``left_index_tip``).
- ``command``: what produced the command written (a skill, ``idle``, ``safety``, ``hold`` when
  no node wrote one, ``overrun`` while the loop holds for overruns), ``hold``: whether it is a
  hold of the measured pose.
- ``filter``: what the command filter did: ``passed``, ``limited`` (range, speed,
  acceleration or ramp) or ``rejected`` (non-finite targets replaced by a hold).
- ``overrun``: whether this tick's work ended after the next tick's deadline.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import TracebackType
from typing import IO

WALL_CLOCK_FIELDS: frozenset[str] = frozenset({"dt_ms"})
"""Fields that measure the machine, not the run: excluded when comparing logs."""


class TickLog:
    """Writes tick records to a JSON-lines file, flushed line by line (nothing lost on a fault).

    Args:
        path: the file to write; its folder is created.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[str] = self.path.open("w", encoding="utf-8")

    def write(self, record: dict[str, object]) -> None:
        """Append one record."""
        self._file.write(json.dumps(record, separators=(",", ":")) + "\n")
        self._file.flush()

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    def __enter__(self) -> TickLog:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def read_log(path: str | Path, *, drop_wall_clock: bool = True) -> list[dict[str, object]]:
    """Read a tick log back, optionally without its wall-clock fields.

    Args:
        path: the JSON-lines file.
        drop_wall_clock: leave out :data:`WALL_CLOCK_FIELDS`.
    """
    records = []
    with Path(path).open(encoding="utf-8") as file:
        for line in file:
            record = json.loads(line)
            if drop_wall_clock:
                for name in WALL_CLOCK_FIELDS:
                    record.pop(name, None)
            records.append(record)
    return records
