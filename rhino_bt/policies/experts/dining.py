"""Scripted experts for the dining scenario's plate, brush and tissue skills.

Each expert is a :class:`~rhino_bt.policies.experts.base.ScriptedExpert`, registered with its
success check in :data:`SKILLS` (pick_plate_from_table, place_plate_to_stack, brush_with_sponge,
and the hand-overs get_plate_from_human, handover_plate, pick_tissue). The hand-overs need the
human's part, declared in their records and played by the episodes of one skill:

- get_plate_from_human: :class:`GetPlateFromHuman` takes the plate the human holds out
  (``handing_plate``, the human holding the plate from the start);
- handover_plate, pick_tissue: the robot holds the plate / the pulled tissue out over the table
  and waits until a human hand takes it (the human's ``hand_near`` reach goes to the object;
  the grasp rules hand it over when the free palm is within 8 cm).

The H1 hand hangs its fingers about 7 cm below the palm site, so the plate (a 1.6 cm disc) is
grasped from above: the fingertips pressed on its top near the rim, then closed (the grasp weld
engages on that contact). A held object turns with the palm, so
:func:`~rhino_bt.policies.experts.base.carry_reach` solves for the object's centre (and keeps the
plate level) instead of the palm.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator

import numpy as np

from rhino_bt.policies.experts.base import (
    CARRY_TOL_M,
    HAND_CLOSED,
    HAND_OPEN,
    PROGRESS_CAP,
    RAISE_Z,
    UP,
    Phase,
    Reaction,
    ReactionMode,
    ScriptedExpert,
    carried_centre,
    carry_reach,
)
from rhino_bt.policies.experts.manipulation import PlaceExpert, human_hand_points
from rhino_bt.policies.sim_skills import SimSkill, offers, register_all, takes
from rhino_bt.scenario import Skill
from rhino_bt.signals import Observation
from rhino_bt.sim import success
from rhino_bt.sim.success import STACK_TOP_Z

log = logging.getLogger(__name__)


PLATE_RADIUS = 0.11
"""The plate's radius (m; rhino_bt.sim.world)."""
PLATE_HALF_H = 0.008
"""The plate's half thickness (m)."""


class PickPlateFromTable(ScriptedExpert):
    """pick_plate_from_table: both hands over the plate's left and right rims, fingertips pressed on
    it, close, lift together; the right hand lets go and moves away (the plate ends in the left).

    Only the left hand closes and its weld engages (the right hand, open, lifts alongside); the skill
    succeeds during the lift, once the plate is 3 cm up at the left palm.
    """

    expected_phases = 7
    arms = ("left", "right")
    rim_in = 0.08
    """Palm distance from the plate's centre (y) over the plate at the grasp (m)."""
    press_z = 0.06
    """Palm height over the plate's top at the grasp: the fingertips press on the plate (m)."""
    steady_lifts = (0.0, 0.03, 0.06, 0.09)
    """How much higher than ``press_z`` the steadying right hand may stay (m), lowest first."""

    def plan(self) -> Iterator[Phase]:
        p = self.obj("plate")
        top = p[2] + PLATE_HALF_H
        q = self.look(self.hand(self.hand(self.q(), "left", HAND_OPEN), "right", HAND_OPEN), p)
        for phase in self.raise_phases(q, ("left", "right")):
            q = phase.target
            yield phase
        for side, sy in (("left", 1.0), ("right", -1.0)):
            for phase in self.transit_phases(q, side, np.array([p[0], p[1] + sy * self.rim_in, top])):
                q = phase.target
                yield phase
        for side, sy in (("left", 1.0), ("right", -1.0)):
            q = self.reach(q, side, np.array([p[0], p[1] + sy * self.rim_in, top + 0.17]))
        yield Phase("above", q, min_s=0.8)
        q = self.reach(q, "left", np.array([p[0], p[1] + self.rim_in, top + self.press_z]))
        # the right hand only steadies the rim: where its wrist or forearm would come down within
        # a margin of what stands beside the plate (a can 5 cm from the rim), it stays higher
        for dz in self.steady_lifts:
            right = self.reach(q, "right", np.array([p[0], p[1] - self.rim_in, top + self.press_z + dz]))
            if self.clear_of(right, "right", ("plate",)):
                break
        q = right
        yield Phase("down", q, min_s=0.8, speed=0.1)
        # the right hand steadies the rim, open: closed, it would grab whatever else it touches
        # (the can beside the plate, in some layouts)
        q = self.hand(q, "left", HAND_CLOSED)
        yield Phase("close", q, min_s=0.6, speed=1.0, until=lambda: self.holds("left", "plate"), wait_s=0.8, early=True)
        for side in ("left", "right"):
            q = self.reach(q, side, self.world.palm_pos(side) + UP * 0.12)
        yield Phase("lift", q, min_s=1.0, speed=0.12)
        # the right hand lets go, up and back, not sideways: the can may stand beside the plate
        away = np.array([-0.06, 0.0, 0.08])
        yield from self.release_phases(q, "right", away, open_s=0.4, wait_s=1.0, names=("let_go", "right_away"))


class GetPlateFromHuman(ScriptedExpert):
    """get_plate_from_human: the left hand over the rim of the plate the human offers, fingertips
    on it, close (the grasp engages; the human lets go), draw the plate back over the table."""

    expected_phases = 7
    arms = ("left",)
    rim_in = 0.08
    press_z = 0.02

    def plan(self) -> Iterator[Phase]:
        for phase in self.wait_offer_phases("left", "plate"):  # until the handing gesture brings it
            q = phase.target
            yield phase
        if not self.offered_by_human("plate"):
            return  # nobody offers the plate: never take it from the table instead
        p = self.obj("plate")
        top = p[2] + PLATE_HALF_H
        q = self.look(q, p)
        # the rim on the left hand's own side, as pick_plate_from_table holds it, so that
        # place_plate_to_stack finds the hand where it expects it (a hand on the midline side
        # comes down on the tissue box beside the stack); the human holds the plate by its far
        # rim, and this side keeps the robot 0.18 m from the human's hand points (0.155 m on the
        # midline side), outside the safety distance
        grip = np.array([p[0], p[1] + self.rim_in, top + self.press_z])
        # from the raise pose, not from where idle or the last skill left the arm (a tuck on
        # another branch): a hand turned otherwise closed its fingers through the plate
        q = self.reach_from_raise(q, "left", grip + np.array([-0.05, 0.04, 0.10]))
        yield Phase("above", q, min_s=0.8)
        for phase in self.rim_grasp_phases(q, "left", "plate", grip, wait_s=1.0):
            q = phase.target
            yield phase
        yield Phase(
            "wait_release", q, min_s=0.1, until=lambda: self.world.holder_of("plate") == "robot_left", wait_s=1.5
        )
        # back over the plate's own place in front of the robot, clear of the tissue box beside it
        q = carry_reach(self, q, "left", "plate", np.array([0.32, 0.02, p[2] + 0.02]), level=0.3)
        yield Phase("back", q, min_s=1.0, speed=0.12, until=self.success, wait_s=1.0)


class HandoverPlate(ScriptedExpert):
    """handover_plate: the plate in the left hand held out level over the table toward the human
    (``give_at``), still until a human hand takes it (the grasp rules: a free human palm
    within 8 cm of the plate), then the hand opens and draws back."""

    expected_phases = 4
    arms = ("left",)
    give_at = np.array([0.42, 0.06, 1.16])
    """Where the plate's centre is held out (world, m): near the handing gesture's meeting point."""

    handed = "plate"

    def plan(self) -> Iterator[Phase]:
        plate = self.obj("plate")
        q = self.look(self.q(), self.give_at)
        q = carry_reach(self, q, "left", "plate", np.array([plate[0], plate[1], self.give_at[2] + 0.04]), level=0.3)
        yield Phase("lift", q, min_s=0.6, speed=0.15)
        q = carry_reach(self, q, "left", "plate", self.give_at, level=0.3)
        yield from self.handover_phases(q, "left", np.array([-0.10, 0.03, 0.05]))


class PickTissue(ScriptedExpert):
    """pick_tissue: the left hand from above onto the tissue on the tissue box, fingertips on it,
    close (the grasp engages), pull it up out of the box, hold it out toward the human
    (``give_at``) until a human hand takes it, open and draw back."""

    expected_phases = 9
    arms = ("left",)
    press_z = 0.03
    """Palm height over the tissue's top at the grasp (m)."""
    give_at = np.array([0.40, 0.10, 1.20])
    """Where the tissue is held out (world, m)."""

    handed = "tissue"
    head_speed = 0.0
    """The head at the phases' speed: a faster look shortens the raise that comes with it, and an
    arm raised in 0.6 s lags behind its command and knocked the tissue off the box (4 of 40
    layouts)."""

    def plan(self) -> Iterator[Phase]:
        p = self.obj("tissue")
        top = p[2] + self.world.objects["tissue"].half_size[2]
        q = self.look(self.hand(self.q(), "left", HAND_OPEN), p)
        if self.palm_of(q, "left")[2] < RAISE_Z:  # up over the table edge, well clear of the box
            q = self.reach(q, "left", np.array([0.10, 0.32, RAISE_Z + 0.12]))
            yield Phase("raise_left", q, min_s=0.6)
        grip = np.array([p[0], p[1], top + self.press_z])
        q = self.reach(q, "left", grip + np.array([-0.04, 0.04, 0.12]))
        yield Phase("above", q, min_s=0.8)
        q = self.reach(q, "left", grip)
        yield Phase("down", q, min_s=0.6, speed=0.1)
        q = self.hand(q, "left", HAND_CLOSED)
        yield Phase(
            "close", q, min_s=0.6, speed=1.0, until=lambda: self.holds("left", "tissue"), wait_s=0.8, early=True
        )
        if not self.holds("left", "tissue"):
            return
        q = self.reach(q, "left", self.world.palm_pos("left") + UP * 0.12)
        yield Phase("pull", q, min_s=0.8, speed=0.12)
        q = self.look(q, self.give_at)
        q = carry_reach(self, q, "left", "tissue", self.give_at)
        yield from self.handover_phases(q, "left", np.array([-0.10, 0.03, 0.05]))


SLIDE_CLEAR_M = 0.02
"""How far outside the plate's rim the fingers slide before the hand rises (m)."""
TOUCH_M = 0.04
"""A human hand site this close to the plate's top face touches the plate (m)."""
CLEAR_M = 0.07
"""The plate is clear again when every human hand site is this far from its top face (m)."""


def human_near_plate(expert: ScriptedExpert, dist: float = TOUCH_M) -> bool:
    """A human hand site (wrist or a fingertip) lies within ``dist`` of the plate's top face (a disc)."""
    pts = human_hand_points(expert)
    if pts.shape[0] == 0:
        return False
    w = expert.world
    rot = w.data.xmat[w.objects["plate"].body_id].reshape(3, 3)
    top = w.object_pos("plate") + rot[:, 2] * PLATE_HALF_H
    local = (pts - top) @ rot
    radial = np.linalg.norm(local[:, :2], axis=1)
    d = np.hypot(np.maximum(radial - PLATE_RADIUS, 0.0), local[:, 2])
    return bool(np.any(d <= dist))


def _rect_dist(expert: ScriptedExpert, name: str, point: np.ndarray) -> float:
    """Horizontal distance from a world ``point`` (x, y) to the footprint of a box object."""
    w = expert.world
    rot = w.data.xmat[w.objects[name].body_id].reshape(3, 3)
    local = rot[:2, :2].T @ (np.asarray(point[:2]) - expert.obj(name)[:2])
    out = np.maximum(np.abs(local) - w.objects[name].half_size[:2], 0.0)
    return float(np.linalg.norm(out))


class PlacePlateToStack(PlaceExpert):
    """place_plate_to_stack: the plate in the left hand over the plate stack, down, open, up.

    Reaction ``human_touches_plate`` (freeze): while a human hand site is within
    :data:`TOUCH_M` of the plate's top, the arm holds still; it goes on once every site is
    :data:`CLEAR_M` away.
    """

    obj_name, side = "plate", "left"
    expected_phases = 5

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)
        self.reactions.append(
            Reaction(
                "human_touches_plate",
                trigger=human_near_plate,
                resume=lambda e: not human_near_plate(e, CLEAR_M),
                mode=ReactionMode.FREEZE,
            )
        )

    def spot(self) -> np.ndarray:
        """The plate's centre resting on the stack (world), moved up to 4.5 cm off the stack's
        axis, away from the tissue box, when a centred plate would overlap the box (the plate is
        wider than the gap between them in some layouts)."""
        s = self.obj("plate_stack")
        spot = np.array([s[0], s[1], s[2] + STACK_TOP_Z])
        if "tissue_box" not in self.world.objects:
            return spot
        box = self.obj("tissue_box")
        away = spot[:2] - box[:2]
        away /= max(1e-9, float(np.linalg.norm(away)))
        for d in np.arange(0.0, 0.046, 0.005):
            c = spot[:2] + d * away
            if _rect_dist(self, "tissue_box", c) >= PLATE_RADIUS + 0.01:
                break
        spot[:2] = c
        return spot

    def plan(self) -> Iterator[Phase]:
        side = self.side
        plate, spot = self.obj("plate"), self.spot()
        q = self.look(self.q(), spot)
        q = carry_reach(self, q, side, "plate", np.array([plate[0], plate[1], spot[2] + 0.22]), level=0.3)
        yield Phase("lift", q, min_s=0.6, speed=0.15)
        over_at, down_at = spot + UP * 0.22, spot + UP * 0.01
        over = carry_reach(self, q, side, "plate", over_at, level=0.3)
        down = carry_reach(self, over, side, "plate", down_at, level=0.3)
        miss = float(np.linalg.norm(carried_centre(self, down, side, "plate") - down_at))
        for start, level in ((q, 0.3), (over, 0.1), (q, 0.1)):
            if miss <= CARRY_TOL_M:
                break
            # the pose over the stack lies on a branch of the arm that does not reach down to
            # it, or the grasp leaves the stack at the edge of the arm's reach: the pose on the
            # stack from the lift, then less level (the check allows 20 degrees of tilt)
            d = carry_reach(self, start, side, "plate", down_at, level=level)
            m = float(np.linalg.norm(carried_centre(self, d, side, "plate") - down_at))
            if m < miss:
                down, miss = d, m
                over = carry_reach(self, d, side, "plate", over_at, level=level)
        yield Phase("over", over, min_s=1.0, speed=0.15)
        q = down
        yield Phase("down", q, min_s=0.8, speed=0.08)
        q = self.hand(q, side, HAND_OPEN)
        yield Phase("open", q, min_s=0.5, speed=1.0, hold_s=0.2)
        for phase in self.slide_out_phases(q):
            q = phase.target
            yield phase
        q = self.reach(q, side, self.world.palm_pos(side) + np.array([-0.05, 0.0, 0.10]))
        yield Phase("up", q, min_s=0.6, until=self.success, wait_s=1.5)

    def slide_out_phases(self, q: np.ndarray) -> Iterator[Phase]:
        """After the release: fingers that reach under the plate (a plate held turned in the hand
        came to rest on them) would lift it off the stack again on the way up, so the hand first
        slides out level, away from the plate's centre, until every finger is
        :data:`SLIDE_CLEAR_M` outside its rim (``slide_out_<i>``); no phases otherwise."""
        side, plate = self.side, self.obj("plate")
        fingers = self.hand_points(q, side)[1:]
        rel = fingers[:, :2] - plate[:2]
        under = (np.linalg.norm(rel, axis=1) < PLATE_RADIUS) & (fingers[:, 2] < plate[2])
        if not np.any(under):
            return
        palm = self.palm_of(q, side)
        out = palm[:2] - plate[:2]
        out /= max(float(np.linalg.norm(out)), 1e-6)
        shift = PLATE_RADIUS + SLIDE_CLEAR_M - float(np.min(rel[under] @ out))
        log.info(
            "%s: %d fingers under the plate after the release: slide out %.0f mm",
            self.skill_name,
            int(under.sum()),
            1000 * shift,
        )
        goal = palm + np.array([out[0], out[1], 0.0]) * shift
        yield from self.palm_line(q, side, goal, "slide_out", 0.03)


class BrushWithSponge(ScriptedExpert):
    """brush_with_sponge: the left hand holds the plate up in front, the right hand circles the
    sponge over it. The paper's success condition is to keep brushing for 10 s: progress is 1.0
    once the success check (the sponge on the plate, both in hand) has held through
    :attr:`brush_s` of strokes without a break; a sponge that slips off starts the count again,
    and one that never comes back lets the skill time out, a failure the run reports."""

    expected_phases = 4
    brush_s = 10.0
    """How long the brushing must go on, unbroken (s)."""
    arms = ("left", "right")
    plate_at = np.array([0.30, 0.06, 1.10])
    """Where the plate's centre is held while brushing (world, m)."""
    circle_m = 0.035
    sponge_dz = 0.035
    """Sponge centre height over the plate's centre while brushing (m)."""
    stroke_s = 0.6

    def plan(self) -> Iterator[Phase]:
        plate_at = self.plate_at.copy()
        q = self.look(self.q(), plate_at)
        q = carry_reach(self, q, "left", "plate", plate_at)
        sponge_start = self.obj("sponge")
        q = carry_reach(self, q, "right", "sponge", np.array([*sponge_start[:2], plate_at[2] + 0.15]))
        yield Phase("present", q, min_s=1.0, speed=0.15)
        q = carry_reach(self, q, "right", "sponge", plate_at + UP * 0.12)
        yield Phase("over", q, min_s=0.8, speed=0.15)
        k = 0
        while True:
            a = 0.5 * np.pi * k
            point = plate_at + np.array([self.circle_m * np.cos(a), self.circle_m * np.sin(a), self.sponge_dz])
            q = carry_reach(self, q, "right", "sponge", point)
            yield Phase(f"stroke_{k % 4}", q, min_s=self.stroke_s, speed=0.3)
            k += 1

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """The skill starts: no brushing yet."""
        super().reset(skill, observation, start_pose)
        self._brushing_since: float | None = None

    def _progress(self) -> float:
        stroking = self.done_phases >= 2 and self.reacting is None  # present and over are done
        if not (stroking and self.success()):
            self._brushing_since = None
            return min(PROGRESS_CAP, PROGRESS_CAP * self.done_phases / self.expected_phases)
        if self._brushing_since is None:
            self._brushing_since = self.now()
        held = self.now() - self._brushing_since
        return 1.0 if held >= self.brush_s else PROGRESS_CAP * min(1.0, 0.5 + 0.5 * held / self.brush_s)


SKILLS = register_all(
    SimSkill("pick_plate_from_table", PickPlateFromTable, success.pick_plate_from_table, reach="plate"),
    SimSkill("place_plate_to_stack", PlacePlateToStack, success.place_plate_to_stack, reach="plate_stack"),
    SimSkill("brush_with_sponge", BrushWithSponge, success.brush_with_sponge, reach="plate"),
    SimSkill(
        "get_plate_from_human",
        GetPlateFromHuman,
        success.get_plate_from_human,
        human=offers("handing_plate", "plate", "right"),
        reach="human",
    ),
    SimSkill("handover_plate", HandoverPlate, success.handover_plate, human=takes("plate"), reach="human"),
    SimSkill("pick_tissue", PickTissue, success.pick_tissue, human=takes("tissue"), reach="tissue_box"),
)
"""This module's skills: expert, success check, the human's part, what the stand-in reaches for."""

