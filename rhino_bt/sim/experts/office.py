"""Scripted experts for the office scenario's cap, book, lamp skills.

Each expert is a :class:`~rhino_bt.sim.experts.base.ScriptedExpert` registered in
:data:`EXPERTS`; skills not registered here run the reach stand-in until their expert works.
"""

from __future__ import annotations

from rhino_bt.sim.experts.base import ScriptedExpert

EXPERTS: dict[str, type[ScriptedExpert]] = {}
"""Skill -> its expert, for the skills of this module whose expert works."""

PREREQUISITES: dict[str, tuple[str, ...]] = {}
"""Skill -> the forward skills an episode runs (in the physics) before it can start."""
