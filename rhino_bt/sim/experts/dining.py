"""Scripted experts for the dining scenario's plate, brush and tissue skills.

Each expert is a :class:`~rhino_bt.sim.experts.base.ScriptedExpert` registered in
:data:`EXPERTS`; skills not registered here run the reach stand-in until their expert works.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from rhino_bt.sim.experts.base import HAND_CLOSED, HAND_OPEN, Phase, ScriptedExpert

_UP = np.array([0.0, 0.0, 1.0])


class PickPlateFromTable(ScriptedExpert):
    """pick_plate_from_table: both hands at the plate's rims, close, lift together, the right lets go."""

    expected_phases = 7
    arms = ("left", "right")
    rim_in = 0.10
    """Palm distance from the plate's centre (y) at the grasp (m)."""

    def plan(self) -> Iterator[Phase]:
        p = self.obj("plate")
        q = self.look(self.hand(self.hand(self.q(), "left", HAND_OPEN), "right", HAND_OPEN), p)
        for phase in self.raise_phases(q, ("left", "right")):
            q = phase.target
            yield phase
        for side, sy in (("left", 1.0), ("right", -1.0)):
            q = self.reach(q, side, p + np.array([0.0, sy * (self.rim_in + 0.06), 0.08]))
        yield Phase("above", q, min_s=0.8)
        for side, sy in (("left", 1.0), ("right", -1.0)):
            q = self.reach(q, side, p + np.array([0.0, sy * (self.rim_in + 0.06), 0.02]))
        yield Phase("down", q, min_s=0.6, speed=0.15)
        for side, sy in (("left", 1.0), ("right", -1.0)):
            q = self.reach(q, side, p + np.array([0.0, sy * self.rim_in, 0.02]))
        yield Phase("in", q, min_s=0.5, speed=0.1)
        q = self.hand(self.hand(q, "left", HAND_CLOSED), "right", HAND_CLOSED)
        yield Phase("close", q, min_s=0.5, speed=1.0, until=lambda: self.holds("left", "plate"), wait_s=0.8)
        for side, sy in (("left", 1.0), ("right", -1.0)):
            q = self.reach(q, side, self.world.palm_pos(side) + _UP * 0.12)
        yield Phase("lift", q, min_s=1.0, speed=0.12)
        q = self.hand(q, "right", HAND_OPEN)
        yield Phase("let_go", q, min_s=0.4, speed=1.0, hold_s=0.2)
        q = self.reach(q, "right", self.world.palm_pos("right") + np.array([-0.05, -0.05, 0.05]))
        yield Phase("right_away", q, min_s=0.6, until=self.success, wait_s=1.0)


EXPERTS: dict[str, type[ScriptedExpert]] = {"pick_plate_from_table": PickPlateFromTable}
"""Skill -> its expert, for the skills of this module whose expert works."""

PREREQUISITES: dict[str, tuple[str, ...]] = {}
"""Skill -> the forward skills an episode runs (in the physics) before it can start."""
