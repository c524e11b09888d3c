"""The scripted experts of the manipulation skills (dining and office).

Each expert is a :class:`~rhino_bt.policies.experts.base.ScriptedExpert` whose plan reads the
simulator's object poses, solves the palm positions with inverse kinematics and moves in joint
space (see :mod:`rhino_bt.policies.experts.base`). Grasps are the physical grasp constraint of
:mod:`rhino_bt.sim.grasp`: the hand closes on the object, the weld engages on contact, and
opening the hand releases it.

:data:`SKILLS` registers each skill's expert with its success check and what the reach
stand-in goes toward (:mod:`rhino_bt.policies.sim_skills`).
"""

from __future__ import annotations

from collections.abc import Iterator
from itertools import pairwise

import mujoco
import numpy as np

from rhino_bt.policies.experts.base import (
    HAND_CLOSED,
    HAND_OPEN,
    TRANSIT_FAR_M,
    UP,
    Phase,
    Reaction,
    ScriptedExpert,
    carry_reach,
    nearest_good,
    seed_poses,
)
from rhino_bt.policies.sim_skills import SimSkill, register_all
from rhino_bt.robots.ik import AxisGoal, solve_pose
from rhino_bt.sim import success
from rhino_bt.sim.perception import HAND_POINT_SITES

_UPRIGHT_OK = 2e-5
"""An upright reach this close (squared residual: ~4 mm, ~2 degrees) is taken."""


class PickExpert(ScriptedExpert):
    """Pick an object from the table with one hand: above, down beside it, close, lift (only the
    lift when the hand already holds it: the reverse of a place interrupted before the release).

    Reaction ``human_took_<object>``: when a human hand holds the object, withdraw to the start
    pose with the hand open; when the object lies free on the table again, pick it again.
    """

    obj_name = "can"
    side = "right"
    grasp_dz = 0.0
    """Palm height over the object's centre at the grasp (m)."""
    lift_m = 0.12
    lift_back_m = 0.05
    """The lift also draws the hand this much toward the body (m): an arm stretched to an object
    far across the table cannot lift it straight up by :attr:`lift_m`."""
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
                trigger=lambda e: e.world.held_by_human(name),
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

    def lift_point(self, grasp: np.ndarray) -> np.ndarray:
        """Where the palm goes to lift from ``grasp`` (world): up and a little back."""
        point: np.ndarray = np.asarray(grasp) + np.array([-self.lift_back_m, 0.0, self.lift_m])
        return point

    def plan(self) -> Iterator[Phase]:
        side, name = self.side, self.obj_name
        if self.holds(side, name):  # a reverse of an interrupted place: the hand never let go
            q = self.reach(self.q(), side, self.lift_point(self.world.palm_pos(side)))
            yield Phase("lift", q, min_s=0.8, speed=0.15, until=self.success, wait_s=1.0)
            return
        g = self.grasp_point()
        # approach from above and from the outside (away from the body's midline)
        out = np.array([-0.04, -0.06 if side == "right" else 0.06, 0.0])
        q = self.look(self.hand(self.q(), side, HAND_OPEN), g)
        for phase in self.raise_phases(q, (side,)):
            q = phase.target
            yield phase
        for phase in self.transit_phases(q, side, g):
            q = phase.target
            yield phase
        # solved from the raise pose, not from where the last skill or motion left the arm:
        # position alone leaves the hand's turn free, and the grasp below needs it as always
        q = self.reach_from_raise(q, side, g + out + UP * self.hover_m)
        yield Phase("above", q, min_s=0.8)
        q = self.reach(q, side, g + out * 0.5 + UP * 0.01)
        yield Phase("down", q, min_s=0.6, speed=0.15)
        q = self.reach(q, side, self.grasp_point())
        yield Phase("in", q, min_s=0.4, speed=0.1)
        q = self.hand(q, side, self.fingers)
        yield Phase("close", q, min_s=0.5, speed=1.0, until=lambda: self.holds(side, name), wait_s=0.5, early=True)
        q = self.reach(q, side, self.lift_point(self.grasp_point()))
        yield Phase("lift", q, min_s=0.8, speed=0.15, until=self.success, wait_s=1.0)


ACROSS_M = 0.16
"""A place that crosses the table carries the object at least this high over its spot (m)."""


class PlaceExpert(ScriptedExpert):
    """Put a held object down on the table at its layout place: over it, down, open, up (only
    up and back, the hand open, when the hand holds nothing: the reverse of a pick interrupted
    before the grasp, whose object still stands where it was)."""

    obj_name = "can"
    side = "right"
    expected_phases = 5
    carry_across = True
    """Whether a place that crosses the table carries the object along a line high over its spot
    first (the line's steps are solved for the palm's position only, so the object may turn)."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.arms = (self.side,)

    def spot(self) -> np.ndarray:
        """The object's centre where it will rest (world)."""
        place = self.world.layout[self.obj_name]
        return np.array([place.x, place.y, self.world.objects[self.obj_name].base_z])

    def plan(self) -> Iterator[Phase]:
        side, name = self.side, self.obj_name
        if not self.holds(side, name):  # a reverse of a pick interrupted before the grasp
            q = self.hand(self.q(), side, HAND_OPEN)
            q = self.reach(q, side, self.world.palm_pos(side) + np.array([-0.06, 0.0, 0.10]))
            yield Phase("clear", q, min_s=0.6, until=self.success, wait_s=1.0)
            return
        offset = self.world.palm_pos(side) - self.obj(name)  # palm relative to the object
        spot = self.spot()
        q = self.look(self.q(), spot)
        crossing = float(np.linalg.norm(self.obj(name)[:2] - spot[:2])) > TRANSIT_FAR_M
        for phase in self.transit_phases(q, side, spot + offset):
            q = phase.target
            yield phase
        # the held object turns with the palm (a motion or a brushing may have turned it): solve
        # for the object's own centre, kept upright
        if crossing and self.carry_across:
            # across along a line, high: one joint-space move from the hand's place to the spot
            # sags and brings the held object's underside through the tops of the objects there
            # (unless the line meets something standing high there: the cap on its rack)
            high = max(float(self.palm_of(q, side)[2]), float(spot[2] + offset[2]) + ACROSS_M)
            goal = np.array([spot[0] + offset[0], spot[1] + offset[1], high])
            steps, boxes = list(self.palm_line(q, side, goal, "across", 0.1)), self.object_boxes()
            way = [q, *(step.target for step in steps)]
            clear = not any(self.line_hits(a, b, side, boxes, ends=True) for a, b in pairwise(way))
            for step in steps if clear else ():
                q = step.target
                yield step
        q = carry_reach(self, q, side, name, spot + UP * 0.10, level=0.3)
        yield Phase("over", q, min_s=0.8)
        q = carry_reach(self, q, side, name, spot + UP * 0.005, level=0.3)
        yield Phase("down", q, min_s=0.8, speed=0.1)
        yield from self.release_phases(q, side, np.array([-0.05, 0.0, 0.10]))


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
    """place_stamp: the stamp back on the table, face down (carried straight to its spot: the
    stamp stands 11 cm tall on a 4 x 6 cm face, and turned by the line across it toppled when let
    go)."""

    obj_name, side = "stamp", "right"
    carry_across = False


def human_hand_points(expert: ScriptedExpert) -> np.ndarray:
    """World positions of the human's hand sites (``human_{side}_{wrist,..._tip}``); (0, 3) without a human."""
    m, d = expert.world.model, expert.world.data
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name) for name in HAND_POINT_SITES]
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
    """stamp_paper: lift the stamp, over the paper's centre, press down until the face marks the
    paper once, straight up.

    The stamp sits in the hand at whatever tilt the grasp left it; with a position-only reach it
    reached the paper tilted by up to ~27 degrees and the hand met the table first (no mark in
    ~30 % of layouts). So the press pose also sets the stamp's axis vertical: damped
    Gauss-Newton on the arm's five joints for the stamp's origin (its face) and its z axis, with
    the stamp's pose in the palm frame measured when the skill starts, the goal moved in 2 cm
    steps from where the stamp is (continuation keeps the arm on one IK branch), seed poses only
    when that stalls. The pose over the paper is solved from the press pose upwards on the same
    branch (less upright where the joint ranges demand it), so the press is a short, slow,
    near-vertical move; a via pose is added when the joint-space move from the lift to there
    would take the stamp within 5 cm of the table. The press aims 2 cm below the paper's top and
    ends the moment the mark is made (a compliant descent); then the hand goes straight up.

    Reaction ``hand_over_paper``: a human hand over the paper withdraws the stamp (kept in the
    hand) to the start pose; the plan starts over when the paper is clear.
    """

    expected_phases = 4
    tilt_weight = 0.15
    """Weight of the stamp axis' horizontal components against the face position (m per unit)."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.arms = ("right",)
        self.reactions.append(
            Reaction("hand_over_paper", trigger=hand_over_paper, resume=lambda e: not hand_over_paper(e, 0.06, 0.25),
                     open_hand=False)
        )

    def _stamp_in_palm(self) -> np.ndarray:
        """The stamp's pose in the right palm frame now (4 x 4), from the measured joints."""
        palm = self.kinematics.link_frames(self.world.robot_q())["right_palm"]
        stamp = np.eye(4)
        stamp[:3, :3] = self.world.data.xmat[self.world.objects["stamp"].body_id].reshape(3, 3)
        stamp[:3, 3] = self.obj("stamp") - self.pelvis
        rel: np.ndarray = np.linalg.solve(palm, stamp)
        return rel

    def _stamp_pose(self, q: np.ndarray, rel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(world origin, z axis) of the held stamp at joints ``q``."""
        t = self.kinematics.link_frames(q)["right_palm"] @ rel
        return t[:3, 3] + self.pelvis, t[:3, 2]

    def _solve_upright(
        self, q: np.ndarray, rel: np.ndarray, point: np.ndarray, iterations: int, tilt: float | None = None
    ) -> tuple[np.ndarray, float]:
        """:func:`~rhino_bt.robots.ik.solve_pose` from ``q`` for the stamp's origin at ``point``
        (world), its axis up with weight ``tilt`` (default :attr:`tilt_weight`): (joints, cost)."""
        w = self.tilt_weight if tilt is None else tilt
        return solve_pose(self.kinematics, self.profile, q, "right", "right_palm", point - self.pelvis,
                          local=rel[:3, 3], axes=(AxisGoal(rel[:3, 2], UP, w),), iterations=iterations, tol=1e-6)

    def reach_upright(
        self, q: np.ndarray, rel: np.ndarray, point: np.ndarray, iterations: int = 60, *, seeds: bool = True,
        tilt: float | None = None,
    ) -> np.ndarray:
        """``q`` with the right arm solved to put the stamp's origin at ``point`` (world), axis up.

        From ``q`` first; when that stalls (a local minimum), from the base class's seed poses
        too: the closest to the goal wins, and among near-equals the one nearest ``q``.
        """
        sl = self.profile.arm_group("right").slice
        here = self._stamp_pose(q, rel)[0]
        n = max(1, int(np.ceil(float(np.linalg.norm(point - here)) / 0.02)))
        best, cost = q, np.inf
        for k in range(1, n + 1):  # continuation: the goal moved in 2 cm steps keeps the arm's branch
            goal = here + (point - here) * k / n
            best, cost = self._solve_upright(best, rel, goal, 30 if k < n else iterations, tilt)
        if cost <= _UPRIGHT_OK or not seeds:
            return best
        cands = [(cost, best)]
        for q0 in seed_poses(self.profile, q, "right"):
            q0 = self.reach(q0, "right", point + (self.palm_of(q0, "right") - self._stamp_pose(q0, rel)[0]))
            cand, c = self._solve_upright(q0, rel, point, iterations)
            cands.append((c, cand))
        _, chosen = nearest_good(cands, q, sl, max(min(c for c, _ in cands), _UPRIGHT_OK))
        return chosen

    def _clearance(self, qa: np.ndarray, qb: np.ndarray, rel: np.ndarray) -> float:
        """The lowest height (world z) of the stamp's origin on the joint-space line ``qa`` -> ``qb``."""
        return min(float(self._stamp_pose(qa + (qb - qa) * s, rel)[0][2]) for s in np.linspace(0.0, 1.0, 21))

    def _via(self, qa: np.ndarray, qb: np.ndarray, rel: np.ndarray, floor: float) -> np.ndarray | None:
        """A pose to pass through when the joint-space move ``qa`` -> ``qb`` would take the stamp
        below ``floor`` (world z): the move's middle pose, raised; None when no via is needed."""
        if self._clearance(qa, qb, rel) >= floor:
            return None
        mid: np.ndarray = 0.5 * (qa + qb)
        best, best_clear = mid, -np.inf
        for rise in (0.05, 0.10, 0.15, 0.20):
            p = self._stamp_pose(mid, rel)[0]
            cand = self.reach(mid, "right", self.palm_of(mid, "right") + UP * (max(p[2], floor) - p[2] + rise))
            clear = min(self._clearance(qa, cand, rel), self._clearance(cand, qb, rel))
            if clear > best_clear:
                best, best_clear = cand, clear
            if clear >= floor:
                break
        return best

    def plan(self) -> Iterator[Phase]:
        assert self.start is not None
        marks0 = self.world.stamp_marks
        rel = self._stamp_in_palm()
        paper = self.obj("paper")
        top = np.array([paper[0], paper[1], paper[2] + self.world.objects["paper"].half_size[2]])
        q0 = self.look(self.q(), paper)
        here = self.obj("stamp")
        lift = self.reach(q0, "right", self.palm_of(q0, "right") + UP * max(0.0, top[2] + 0.12 - here[2]))
        yield Phase("lift", lift, min_s=0.6)
        q = self.reach_upright(lift, rel, top - UP * 0.02)
        # straight up from the press pose on the same IK branch (the stamp need not be quite
        # upright there), so the press itself is a short move
        goal = top + UP * 0.06
        for tilt in (self.tilt_weight, 0.05, 0.0):  # less upright rather than off the press's IK branch
            over = self.reach_upright(q, rel, goal, seeds=False, tilt=tilt)
            if float(np.linalg.norm(self._stamp_pose(over, rel)[0] - goal)) <= 0.01:
                break
        via = self._via(lift, over, rel, top[2] + 0.05)
        if via is not None:
            yield Phase("via", via, min_s=0.5)
        yield Phase("over", over, min_s=0.8)
        yield Phase("press", q, min_s=2.0, speed=0.06, until=lambda: self.world.stamp_marks > marks0, early=True)
        q = self.q()
        q = self.reach(q, "right", self.palm_of(q, "right") + UP * 0.08)
        yield Phase("up", q, min_s=0.5)  # straight up from where the press stopped: no second touch


SKILLS = register_all(
    SimSkill("stamp_paper", StampPaper, success.stamp_paper, reach="paper"),
    SimSkill("pick_can", PickCan, success.pick_can, reach="can"),
    SimSkill("place_can", PlaceCan, success.place_can, reach="table"),
    SimSkill("pick_sponge", PickSponge, success.pick_sponge, reach="sponge"),
    SimSkill("place_sponge", PlaceSponge, success.place_sponge, reach="table"),
    SimSkill("pick_stamp", PickStamp, success.pick_stamp, reach="stamp"),
    SimSkill("place_stamp", PlaceStamp, success.place_stamp, reach="table"),
)
"""This module's skills: expert, success check, the human's part, what the stand-in reaches for."""
