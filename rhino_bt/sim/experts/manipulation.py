"""The scripted experts of the manipulation skills (dining and office).

Each expert is a :class:`~rhino_bt.sim.experts.base.ScriptedExpert` whose plan reads the
simulator's object poses, solves the palm positions with inverse kinematics and moves in joint
space (see :mod:`rhino_bt.sim.experts.base`). Grasps are the physical grasp constraint of
:mod:`rhino_bt.sim.grasp`: the hand closes on the object, the weld engages on contact, and
opening the hand releases it.

:data:`EXPERTS` maps each skill that has a working expert to its class; the factory falls back
to the reach stand-in for the others.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from rhino_bt.sim.experts.base import HAND_CLOSED, HAND_OPEN, Phase, Reaction, ScriptedExpert

_UP = np.array([0.0, 0.0, 1.0])


class PickExpert(ScriptedExpert):
    """Pick an object from the table with one hand: above, down beside it, close, lift.

    Reaction ``human_took_<object>``: when a human hand holds the object, withdraw to the start
    pose with the hand open; when the object lies free on the table again, pick it again.
    """

    obj_name = "can"
    side = "right"
    grasp_dz = 0.0
    """Palm height over the object's centre at the grasp (m)."""
    lift_m = 0.12
    hover_m = 0.12
    fingers = HAND_CLOSED
    expected_phases = 5

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.arms = (self.side,)
        name = self.obj_name
        self.reactions.append(
            Reaction(
                f"human_took_{name}",
                trigger=lambda e: (e.world.held_by.get(name) or "").startswith("human"),
                resume=lambda e: e.world.held_by.get(name) is None
                and abs(e.obj(name)[2] - e.world.objects[name].base_z) < 0.02
                and float(np.linalg.norm(e.world.data.qvel[e.obj_dof(name)])) < 0.05,
            )
        )

    def grasp_point(self) -> np.ndarray:
        """Where the palm site goes to grasp (world)."""
        p = self.obj(self.obj_name)
        p[2] += self.grasp_dz
        return p

    def plan(self) -> Iterator[Phase]:
        side, name = self.side, self.obj_name
        g = self.grasp_point()
        # approach from above and from the outside (away from the body's midline)
        out = np.array([-0.04, -0.06 if side == "right" else 0.06, 0.0])
        q = self.look(self.hand(self.q(), side, HAND_OPEN), g)
        for phase in self.raise_phases(q, (side,)):
            q = phase.target
            yield phase
        q = self.reach(q, side, g + out + _UP * self.hover_m)
        yield Phase("above", q, min_s=0.8)
        q = self.reach(q, side, g + out * 0.5 + _UP * 0.01)
        yield Phase("down", q, min_s=0.6, speed=0.15)
        q = self.reach(q, side, self.grasp_point())
        yield Phase("in", q, min_s=0.4, speed=0.1)
        q = self.hand(q, side, self.fingers)
        yield Phase("close", q, min_s=0.5, speed=1.0, until=lambda: self.holds(side, name), wait_s=0.5, early=True)
        q = self.reach(q, side, self.grasp_point() + _UP * self.lift_m)
        yield Phase("lift", q, min_s=0.8, speed=0.15, until=self.success, wait_s=1.0)


class PlaceExpert(ScriptedExpert):
    """Put a held object down on the table at its layout place: over it, down, open, up."""

    obj_name = "can"
    side = "right"
    expected_phases = 5

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.arms = (self.side,)

    def spot(self) -> np.ndarray:
        """The object's centre where it will rest (world)."""
        place = self.world.layout[self.obj_name]
        return np.array([place.x, place.y, self.world.objects[self.obj_name].base_z])

    def plan(self) -> Iterator[Phase]:
        side, name = self.side, self.obj_name
        offset = self.world.palm_pos(side) - self.obj(name)  # palm relative to the object
        spot = self.spot()
        q = self.look(self.q(), spot)
        q = self.reach(q, side, spot + offset + _UP * 0.10)
        yield Phase("over", q, min_s=0.8)
        q = self.reach(q, side, spot + offset + _UP * 0.005)
        yield Phase("down", q, min_s=0.8, speed=0.1)
        q = self.hand(q, side, HAND_OPEN)
        yield Phase("open", q, min_s=0.5, speed=1.0, hold_s=0.2)
        q = self.reach(q, side, self.world.palm_pos(side) - _UP * 0.0 + np.array([-0.05, 0.0, 0.10]))
        yield Phase("up", q, min_s=0.6, until=self.success, wait_s=1.5)


class PickCan(PickExpert):
    """pick_can: the can in the right hand (reaction: the human takes it, the robot withdraws)."""

    obj_name, side = "can", "right"


class PlaceCan(PlaceExpert):
    """place_can: the can back on the table."""

    obj_name, side = "can", "right"


class PickSponge(PickExpert):
    """pick_sponge: the sponge in the right hand (reaction: the human snatches it)."""

    obj_name, side = "sponge", "right"
    grasp_dz = 0.0


class PlaceSponge(PlaceExpert):
    """place_sponge: the sponge back on the table."""

    obj_name, side = "sponge", "right"


class PickStamp(PickExpert):
    """pick_stamp: the stamp by its handle in the right hand."""

    obj_name, side = "stamp", "right"
    grasp_dz = 0.035


class PlaceStamp(PlaceExpert):
    """place_stamp: the stamp back on the table, face down."""

    obj_name, side = "stamp", "right"


_HUMAN_POINTS = ("wrist", "thumb_tip", "index_tip", "middle_tip", "pinky_tip")


def human_hand_points(expert: ScriptedExpert) -> np.ndarray:
    """World positions of the human's hand sites (``human_{side}_{wrist,..._tip}``); (0, 3) without a human."""
    m, d = expert.world.model, expert.world.data
    import mujoco

    ids = [
        mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"human_{side}_{p}")
        for side in ("left", "right")
        for p in _HUMAN_POINTS
    ]
    ids = [i for i in ids if i >= 0]
    pts: np.ndarray = d.site_xpos[ids].copy() if ids else np.zeros((0, 3))
    return pts


def hand_over_paper(expert: ScriptedExpert, margin: float = 0.03, height: float = 0.15) -> bool:
    """A human hand point is over the paper (its rectangle plus ``margin``, less than ``height`` above it)."""
    pts = human_hand_points(expert)
    if pts.shape[0] == 0:
        return False
    w = expert.world
    c = w.object_pos("paper")
    rot = w.data.xmat[w.objects["paper"].body_id].reshape(3, 3)
    local = (pts - c) @ rot
    half = w.objects["paper"].half_size
    inside = (np.abs(local[:, 0]) <= half[0] + margin) & (np.abs(local[:, 1]) <= half[1] + margin)
    return bool(np.any(inside & (local[:, 2] >= -0.02) & (local[:, 2] <= height)))


class StampPaper(ScriptedExpert):
    """stamp_paper: over the paper's centre, down until the face marks it once, up.

    PARTIAL: about 70 % of layouts; in the others the stamp, tilted in the hand, stops a few
    millimetres above the paper (the hand meets the table first) and makes no mark.

    Reaction ``hand_over_paper``: a human hand over the paper withdraws the stamp (kept in the
    hand) to the start pose; the plan starts over when the paper is clear.
    """

    expected_phases = 4

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.arms = ("right",)
        self.reactions.append(
            Reaction("hand_over_paper", trigger=hand_over_paper, resume=lambda e: not hand_over_paper(e, 0.06, 0.25),
                     open_hand=False)
        )

    def plan(self) -> Iterator[Phase]:
        assert self.start is not None
        marks0 = self.world.stamp_marks
        offset = self.world.palm_pos("right") - self.obj("stamp")
        paper = self.obj("paper")
        face_z = paper[2] + 0.001
        spot = np.array([paper[0], paper[1], face_z]) + offset
        q = self.look(self.q(), paper)
        q = self.reach(q, "right", spot + _UP * 0.10)
        yield Phase("over", q, min_s=0.8)
        q = self.reach(q, "right", spot - _UP * 0.01)
        yield Phase("press", q, min_s=1.0, speed=0.08, until=lambda: self.world.stamp_marks > marks0, early=True)
        q = self.reach(self.q(), "right", spot + _UP * 0.10)
        yield Phase("up", q, min_s=0.6)


class ToggleLamp(ScriptedExpert):
    """toggle_lamp: the left hand over the lamp's button, press until the lamp toggles, up.

    NOT WORKING YET (the press does not push the button past its toggle depth), so it is not in
    :data:`EXPERTS` and toggle_lamp runs the reach stand-in.
    """

    expected_phases = 4
    arms = ("left",)

    def plan(self) -> Iterator[Phase]:
        lamp0 = self.world.lamp_on
        button = self.obj("lamp_switch") + _UP * 0.012
        q = self.look(self.hand(self.q(), "left", HAND_CLOSED), button)
        for phase in self.raise_phases(q, ("left",)):
            q = phase.target
            yield phase
        q = self.reach(q, "left", button + _UP * 0.08)
        yield Phase("over", q, min_s=0.8)
        q = self.reach(q, "left", button - _UP * 0.035)
        yield Phase("press", q, min_s=0.8, speed=0.08, until=lambda: self.world.lamp_on != lamp0, early=True)
        q = self.reach(self.q(), "left", button + _UP * 0.10)
        yield Phase("up", q, min_s=0.6)


EXPERTS: dict[str, type[ScriptedExpert]] = {
    "stamp_paper": StampPaper,
    "pick_can": PickCan,
    "place_can": PlaceCan,
    "pick_sponge": PickSponge,
    "place_sponge": PlaceSponge,
    "pick_stamp": PickStamp,
    "place_stamp": PlaceStamp,
}
"""Skill -> its expert, for the skills whose expert works."""
