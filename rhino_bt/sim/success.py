"""Success checks: did a skill do what it is for, judged from the simulator's state?

Every skill of both scenarios has a check ``check(world, start) -> bool`` here, named after the
skill; each skill's record (:mod:`rhino_bt.policies.sim_skills`) names its check. ``start`` is a
:class:`SkillStart`, the snapshot taken when the skill started (lamp state, stamp marks, who
held what, where each object was, the robot's joints), so a check can judge what changed (the lamp
toggled, exactly one new mark).

The checks read physical state (object poses against the table, the plate stack, the hat
rack and the palm sites) and the world's ``held_by`` registry (who holds what; the grasp and
hand-over code fills it). Thresholds are the module constants below.

Expressive motions (wave, shake_hands, take_photo, thumb_up, spread_hands, cheers) have no goal
in the world: they mirror the human and end when the human stops. Their check says the motion
disturbed nothing: nobody's grip changed and every object not held is within ``DISTURB_M`` of
where it was at the start (cheers: and the can is still in the right hand).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from rhino_bt.sim.layout import TABLE_CENTRE, TABLE_HALF
from rhino_bt.sim.world import World

LIFT_M = 0.03
"""An object is lifted when it is this much above its resting height on the table (m)."""
PALM_REACH_M = 0.08
"""A small object is in a hand when its centre is this close to the palm site (m)."""
PLATE_REACH_M = 0.16
"""The plate (radius 0.11 m, held by its rim) is in a hand within this distance (m)."""
REST_TOL_M = 0.015
"""Resting on a surface: height within this of the resting height (m)."""
UPRIGHT_COS = float(np.cos(np.radians(20.0)))
"""Upright: the object's z axis within 20 degrees of vertical."""
STACK_XY_M = 0.05
"""On the stack / rack: centre within this of the stack's / rack's axis (m)."""
RACK_TOP_Z = 0.28
"""Height of the hat rack's top above its base (the cap's resting height there, m)."""
STACK_TOP_Z = 0.024 + 0.008
"""Height of a plate's centre on the plate stack above the stack's centre (m)."""
DISTURB_M = 0.05
"""A motion disturbed an object that moved more than this (m)."""

HUMAN = ("human_left", "human_right")


@dataclass(frozen=True)
class SkillStart:
    """What a success check needs from the moment the skill started.

    Args:
        t: simulation time (s).
        lamp_on: the lamp's state.
        stamp_marks: marks on the paper so far.
        held_by: object -> holder, copied.
        object_pos: object -> world position of its body.
        robot_q: the robot's joints (profile order).
    """

    t: float
    lamp_on: bool
    stamp_marks: int
    held_by: Mapping[str, str]
    object_pos: Mapping[str, np.ndarray]
    robot_q: np.ndarray

    @classmethod
    def capture(cls, world: World) -> SkillStart:
        """Snapshot a world now.

        Args:
            world: the world.

        Returns:
            The snapshot.
        """
        return cls(
            t=float(world.data.time),
            lamp_on=world.lamp_on,
            stamp_marks=world.stamp_marks,
            held_by=dict(world.held_by),
            object_pos={name: world.object_pos(name) for name in world.objects},
            robot_q=world.robot_q(),
        )


SuccessCheck = Callable[[World, SkillStart], bool]
"""``check(world, start) -> bool``."""


# ------------------------------------------------------------------------------- predicates


def rest_height(world: World, name: str) -> float:
    """The height of an object's body when it rests on the table as laid out."""
    return world.objects[name].base_z


def on_table(world: World, name: str) -> bool:
    """Resting upright on the table top, inside its edges, and held by nobody."""
    p = world.object_pos(name)
    inside = abs(p[0] - TABLE_CENTRE[0]) <= TABLE_HALF[0] and abs(p[1] - TABLE_CENTRE[1]) <= TABLE_HALF[1]
    resting = abs(p[2] - rest_height(world, name)) <= REST_TOL_M
    return bool(inside and resting and upright(world, name) and world.holder_of(name) is None)


def upright(world: World, name: str) -> bool:
    """The object's z axis is within 20 degrees of vertical."""
    return bool(world.data.xmat[world.objects[name].body_id][8] >= UPRIGHT_COS)


def lifted(world: World, name: str) -> bool:
    """At least :data:`LIFT_M` above its resting height on the table."""
    return bool(world.object_pos(name)[2] >= rest_height(world, name) + LIFT_M)


def near_palm(world: World, name: str, side: str, reach: float = PALM_REACH_M) -> bool:
    """The object's centre within ``reach`` of the ``side`` palm site."""
    return bool(np.linalg.norm(world.object_pos(name) - world.palm_pos(side)) <= reach)


def in_robot_hand(world: World, name: str, side: str, reach: float = PALM_REACH_M) -> bool:
    """Lifted off the table, at the palm, and not in anyone else's hand."""
    holder = world.holder_of(name)
    return lifted(world, name) and near_palm(world, name, side, reach) and holder in (None, f"robot_{side}")


def with_human(world: World, name: str) -> bool:
    """A human hand holds the object."""
    return world.holder_of(name) in HUMAN


def undisturbed(world: World, start: SkillStart) -> bool:
    """Nobody's grip changed and no free object that nobody holds moved more than :data:`DISTURB_M`."""
    if dict(world.held_by) != dict(start.held_by):
        return False
    for name, obj in world.objects.items():
        if obj.kind != "free" or name in world.held_by:
            continue
        if np.linalg.norm(world.object_pos(name) - start.object_pos[name]) > DISTURB_M:
            return False
    return True


# ----------------------------------------------------------------------------------- checks


def pick_can(world: World, start: SkillStart) -> bool:
    """The can is lifted off the table, at the right palm."""
    return in_robot_hand(world, "can", "right")


def place_can(world: World, start: SkillStart) -> bool:
    """The can stands upright on the table, released."""
    return on_table(world, "can")


def human_carries(world: World, name: str) -> bool:
    """The world's ``LeaderHuman`` (``world.grasp.human``) still carries the object, or a human
    hand holds it (registry)."""
    human = getattr(world.grasp, "human", None)
    held = getattr(human, "holding", None) if human is not None else None
    return with_human(world, name) or bool(held and name in held)


def get_plate_from_human(world: World, start: SkillStart) -> bool:
    """The robot's left hand holds the plate (registry), the plate is at the left palm, and the
    human has let go of it."""
    return (
        world.holder_of("plate") == "robot_left"
        and near_palm(world, "plate", "left", PLATE_REACH_M)
        and not human_carries(world, "plate")
    )


def place_plate_to_stack(world: World, start: SkillStart) -> bool:
    """The plate lies on the plate stack, centred within :data:`STACK_XY_M`, released."""
    plate, stack = world.object_pos("plate"), world.object_pos("plate_stack")
    centred = np.linalg.norm(plate[:2] - stack[:2]) <= STACK_XY_M
    resting = abs(plate[2] - (stack[2] + STACK_TOP_Z)) <= REST_TOL_M
    return bool(centred and resting and upright(world, "plate") and world.holder_of("plate") is None)


def pick_plate_from_table(world: World, start: SkillStart) -> bool:
    """The plate is lifted off the table, at the left palm."""
    return in_robot_hand(world, "plate", "left", PLATE_REACH_M)


def handover_plate(world: World, start: SkillStart) -> bool:
    """The human holds the plate."""
    return with_human(world, "plate")


def pick_sponge(world: World, start: SkillStart) -> bool:
    """The sponge is lifted off the table, at the right palm."""
    return in_robot_hand(world, "sponge", "right")


def brush_with_sponge(world: World, start: SkillStart) -> bool:
    """Still brushing: the sponge (right hand) over the plate (left hand), within 8 cm above it."""
    sponge, plate = world.object_pos("sponge"), world.object_pos("plate")
    over = np.linalg.norm(sponge[:2] - plate[:2]) <= 0.11 and 0.0 <= sponge[2] - plate[2] <= 0.08
    return bool(
        over and near_palm(world, "sponge", "right") and near_palm(world, "plate", "left", PLATE_REACH_M)
    )


def place_sponge(world: World, start: SkillStart) -> bool:
    """The sponge lies on the table, released."""
    return on_table(world, "sponge")


def pick_tissue(world: World, start: SkillStart) -> bool:
    """The tissue was pulled from the box and the human holds it."""
    return with_human(world, "tissue")


def settle_cap(world: World, start: SkillStart) -> bool:
    """The cap sits on the hat rack's top, released."""
    cap, rack = world.object_pos("cap"), world.object_pos("hat_rack")
    centred = np.linalg.norm(cap[:2] - rack[:2]) <= STACK_XY_M
    resting = abs(cap[2] - (rack[2] + RACK_TOP_Z)) <= 0.03
    return bool(centred and resting and world.holder_of("cap") is None)


def handover_cap(world: World, start: SkillStart) -> bool:
    """The human holds the cap."""
    return with_human(world, "cap")


def pick_book(world: World, start: SkillStart) -> bool:
    """The book was taken from the shelf and the human holds it."""
    return with_human(world, "book")


def pick_stamp(world: World, start: SkillStart) -> bool:
    """The stamp is lifted off the table, at the right palm."""
    return in_robot_hand(world, "stamp", "right")


def stamp_paper(world: World, start: SkillStart) -> bool:
    """Exactly one new mark on the paper, and the stamp is still in the right hand."""
    return world.stamp_marks - start.stamp_marks == 1 and world.holder_of("stamp") in (None, "robot_right")


def place_stamp(world: World, start: SkillStart) -> bool:
    """The stamp stands face down on the table (or the paper), released."""
    return on_table(world, "stamp")


def toggle_lamp(world: World, start: SkillStart) -> bool:
    """The lamp is in the other state than at the start."""
    return world.lamp_on != start.lamp_on


def motion(world: World, start: SkillStart) -> bool:
    """An expressive motion disturbed nothing (see the module docstring)."""
    return undisturbed(world, start)


def cheers(world: World, start: SkillStart) -> bool:
    """Cheers disturbed nothing, and the can is still in the right hand."""
    return undisturbed(world, start) and near_palm(world, "can", "right")
