"""The simulation's registry of worlds: their names, what perception reports there, what a
script's human can do there.

A scenario's ``world:`` names the simulated world it plays in. The scenario language checks
that name, and a script's ``disturb:`` and ``take:`` events, against this registry; the
simulation builds exactly these worlds (:func:`rhino_bt.sim.world.build_world`, a test keeps
its builders and this list the same) and its perception reports each world's objects in the
order given here. The scenario types (:mod:`rhino_bt.scenario`) know no world. Nothing here
imports MuJoCo or any other simulation module, so the scenario language can read it without
the simulation installed or imported.

To add a world: add its :class:`WorldInfo` to :data:`WORLDS` and its builder to
``rhino_bt/sim/world.py`` (``_BUILDERS``); see docs/sim.md.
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
        perceived: the objects perception reports there (the nearest-object one-hot's order:
            five, as the paper's features have).
        disturbances: each ``disturb:`` kind the human can make there -> the object it acts on.
        takes: the objects the robot can hand to the human there (``take:`` events).
    """

    name: str
    perceived: tuple[str, ...] = ()
    disturbances: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    takes: tuple[str, ...] = ()


WORLDS: Mapping[str, WorldInfo] = MappingProxyType(
    {
        "dining": WorldInfo(
            "dining",
            ("can", "plate", "plate_stack", "sponge", "tissue_box"),
            MappingProxyType({"take_can": "can", "snatch_sponge": "sponge", "touch_plate": "plate"}),
            ("plate", "tissue"),
        ),
        "office": WorldInfo(
            "office",
            ("cap", "hat_rack", "book", "paper", "stamp"),
            MappingProxyType({"cover_paper": "paper"}),
            ("cap", "book"),
        ),
    }
)
"""Every simulated world, by name."""

WORLD_NAMES: tuple[str, ...] = tuple(WORLDS)
"""The names of the simulated worlds, in order."""

DISTURB_OBJECTS: Mapping[str, tuple[str, str]] = MappingProxyType(
    {kind: (obj, world.name) for world in WORLDS.values() for kind, obj in world.disturbances.items()}
)
"""Disturbance -> (the object it acts on, the world that has it), from :data:`WORLDS`."""

DISTURB_KINDS: tuple[str, ...] = tuple(DISTURB_OBJECTS)
"""The disturbances a script's human can make (``disturb:`` events), in every world."""

TAKE_OBJECTS: Mapping[str, str] = MappingProxyType(
    {obj: world.name for world in WORLDS.values() for obj in world.takes}
)
"""What the robot hands to the human, so what a script's human can take (``take:`` events) ->
the world that has it (from :data:`WORLDS`)."""
