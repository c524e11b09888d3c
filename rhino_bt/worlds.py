"""The simulated worlds by name, and what a script's human can do in each: a light registry.

A scenario's ``world:`` names the simulated world it plays in. The scenario language checks
that name, and a script's ``disturb:`` and ``take:`` events, against this module, and the
simulation's world builder (:func:`rhino_bt.sim.world.build_world`) builds exactly these worlds
(``WORLDS`` there is this module's :data:`WORLD_NAMES`). Nothing here imports MuJoCo or any
other simulation module, so the scenario language can read it.

To add a world: add its :class:`WorldInfo` to :data:`WORLDS`, its builder to
``rhino_bt/sim/world.py`` (``_BUILDERS``) and its objects to the human's perception
(``rhino_bt/sim/perception.py``, ``SCENARIO_OBJECTS``); see docs/sim.md.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType


@dataclass(frozen=True)
class WorldInfo:
    """What one simulated world offers a script.

    Args:
        name: the world's name (``world: NAME`` in a scenario).
        disturbances: each ``disturb:`` kind the human can make there -> the object it acts on.
        takes: the objects the robot can hand to the human there (``take:`` events).
    """

    name: str
    disturbances: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    takes: tuple[str, ...] = ()


WORLDS: Mapping[str, WorldInfo] = MappingProxyType(
    {
        "dining": WorldInfo(
            "dining",
            MappingProxyType({"take_can": "can", "snatch_sponge": "sponge", "touch_plate": "plate"}),
            ("plate", "tissue"),
        ),
        "office": WorldInfo("office", MappingProxyType({"cover_paper": "paper"}), ("cap", "book")),
    }
)
"""Every simulated world, by name."""

WORLD_NAMES: tuple[str, ...] = tuple(WORLDS)
"""The names of the simulated worlds, in order."""
