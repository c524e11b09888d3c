"""The scripted expert's machinery: phases of smooth joint-space moves, IK targets, progress, reactions.

An expert is a :class:`ScriptedExpert` subclass whose :meth:`ScriptedExpert.plan` is a generator of
:class:`Phase` objects. Each phase is made when the previous one ends, so it reads the world as it
is then (object poses from the simulator, inverse kinematics on pinocchio's model through
:func:`rhino_bt.policies.sim_standin.solve_reach`). A phase moves the commanded joints from where the last
one left them to its target along a minimum-jerk curve whose duration keeps every joint within
``speed`` x its velocity limit, then holds the target until its ``until`` condition holds (or
``wait_s`` passed).

Progress is the share of phases done, scaled to :data:`PROGRESS_CAP` (below every success
threshold), and 1.0 once the skill's success check (its record's ``success``, :mod:`rhino_bt.policies.sim_skills`)
holds: the tree's success is the world's success.

**Reactions (the hook for in-skill interruptions).** ``reactions`` is a list of
:class:`Reaction`: each tick, an inactive reaction whose ``trigger(expert)`` is true becomes active
(``expert.reacting`` = its name, logged in ``expert.reaction_log``); ``withdraw`` reactions move
the arm(s) back to the start pose with the hand open, ``freeze`` reactions hold the arms where
they are at the onset (the measured pose). When ``resume(expert)`` is true the reaction ends and
the plan starts over (``withdraw``) or goes on from where it stopped (``freeze``).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from enum import Enum
from typing import Any

import numpy as np

from rhino_bt.policies.base import PolicyInput, PolicyOutput
from rhino_bt.policies.sim_skills import SKILLS
from rhino_bt.robots.h1 import ARM_MIRROR
from rhino_bt.robots.ik import AxisGoal, look_at, solve_pose, solve_reach
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import EMPTY, Skill
from rhino_bt.signals import Observation
from rhino_bt.sim.layout import TABLE_CENTRE, TABLE_HALF, TABLE_TOP
from rhino_bt.sim.success import SkillStart
from rhino_bt.sim.world import World

log = logging.getLogger(__name__)

PROGRESS_CAP = 0.8
"""Progress never passes this until the success check holds (thresholds are 0.85)."""
HAND_CLOSED = np.array([1.1, 0.5, 1.6, 1.6, 1.6, 1.6])
"""Finger targets of a closed hand (profile hand order)."""
HAND_PINCH = np.array([1.1, 0.45, 1.3, 1.3, 0.3, 0.3])
"""Finger targets for a thin object (thumb and two fingers)."""
HAND_OPEN = np.zeros(6)
UP = np.array([0.0, 0.0, 1.0])
"""World up (+z): what the experts lift along and keep held objects level against."""
RAISE_Z = 1.12
"""A hand below this height (m, world) is lifted over the table edge first."""
TRANSIT_Z = 1.24
"""A hand that must cross the table goes up to this height (m, world) first (:meth:`ScriptedExpert.transit_phases`)."""
TRANSIT_FAR_M = 0.12
"""A goal this far away horizontally (m) is a crossing."""
SWEEP_MARGIN_M = 0.03
"""A hand point this close to a free object's bounding box (m) touches it (:meth:`ScriptedExpert.sweeps`)."""
OVER_M = 0.06
"""A move whose palm ends this close to an object's footprint (m, horizontally, margin included)
goes to it on purpose (:meth:`ScriptedExpert.sweeps`): a pick's approach above its object, 7 cm
to the side. Further out, a neighbour of the goal counts: the approach to the plate's rim
beside the tissue box brushed the tissue out of it."""
CLEAR_MARGIN_M = 0.01
"""The clearance a hand going straight up keeps from the objects over it (m, :class:`TableClearance`)."""
SWEEP_SAMPLES = 12
"""Points checked along a joint-space move for :meth:`ScriptedExpert.sweeps`."""
HAND_POINT_FRAMES = ("palm", "index_intermediate", "middle_intermediate", "pinky_intermediate", "thumb_distal")
"""The hand's frames (``{side}_palm``, then ``L_``/``R_`` finger links) whose sweep is checked."""
RETRACT_X = 0.12
"""A low hand further forward than this (m, world x; the table's front edge is at 0.2) is drawn
back behind the edge before it rises (:meth:`ScriptedExpert.raise_phases`)."""
TABLE_EDGE_X = TABLE_CENTRE[0] - TABLE_HALF[0]
"""The table's front edge (m, world x)."""
TORSO_HALF_Y = 0.12
"""Half the width of the torso's front (m, world y): what a held object beside it cannot touch."""
HELD_LEVEL = 0.3
"""The weight (m per unit of tilt) with which :meth:`ScriptedExpert.palm_line` keeps a held object
level (:func:`carry_reach`'s ``level``)."""
HELD_CLEAR_X = 0.14
"""The nearest a held object's edge comes to the robot's body (m, world x; the torso's front is
at about 0.1) when the clearing moves draw the hand back (:meth:`ScriptedExpert.back_x`)."""
CARRY_TOL_M = 0.03
""":func:`carry_reach` tries the seed poses when the held object's centre stays this far from
its target (m)."""
IK_TOL_M = 0.01
"""An IK solution this close to its target (m) is taken without trying other seeds."""
SHOULDER_YAW_WORK_RAD = 2.0
"""How far a shoulder yaw turns outward in the experts' poses (rad; the joint itself: 4.45)."""
BRANCH_STEP_RAD = 0.35
"""A :meth:`ScriptedExpert.palm_line` step that moves an arm joint further than this (rad) changes
the arm's IK branch; it is made in steps of at most this, on the line."""
BRANCH_SAG_M = 0.05
"""How far (m) a branch-changing swing may sag below its kinematic path under gravity and the
servos' tracking lag (the margin its sweep check adds)."""
FOREARM_POINT_FRAMES = ("_kp_forearm_mid", "_kp_forearm_third", "_kp_wrist")
"""The forearm's key points (``{side}`` prefixed) whose sweep is checked with the hand's: a swing
of the arm brings the forearm down onto what stands beside the hand (the tissue box)."""
IK_SEEDS = (
    np.array([-0.8, 0.2, 0.0, 1.2, 0.0]),
    np.array([-1.2, 0.1, 0.0, 1.8, 0.0]),
    np.array([-0.5, 0.3, 0.3, 0.6, 0.0]),
    np.array([-1.6, 0.2, 0.0, 1.0, 0.0]),
    np.array([-0.3, 0.1, 0.0, 0.2, 0.0]),
)


def working_profile(profile: RobotProfile) -> RobotProfile:
    """``profile`` with each shoulder's yaw range cut to :data:`SHOULDER_YAW_WORK_RAD` outward.

    The H1's shoulder yaw turns 4.45 rad outward, far past any pose a person would use: an IK
    free to go there held the plate out with the arm twisted back over itself (yaw 3.3 rad), and
    the move from there to the hanging idle pose swung the forearm round through the plate
    stack. The experts solve, and command, within the working range.
    """
    lower, upper = profile.lower.copy(), profile.upper.copy()
    for side in ("left", "right"):
        name = f"{side}_shoulder_yaw_joint"
        if name not in profile.joint_names:
            continue
        i = profile.joint_names.index(name)
        if side == "left":
            upper[i] = min(upper[i], SHOULDER_YAW_WORK_RAD)
        else:
            lower[i] = max(lower[i], -SHOULDER_YAW_WORK_RAD)
    return replace(profile, lower=lower, upper=upper)


def seed_poses(profile: RobotProfile, q: np.ndarray, side: str) -> list[np.ndarray]:
    """``q`` with the ``side`` arm at each of the :data:`IK_SEEDS` (mirrored for the right arm):
    where an IK that stalls on the arm's branch from ``q`` starts again."""
    sl = profile.arm_group(side).slice
    out = []
    for seed in IK_SEEDS:
        q0 = q.copy()
        q0[sl] = seed if side == "left" else seed * ARM_MIRROR
        out.append(q0)
    return out


def nearest_good(
    cands: list[tuple[float, np.ndarray]], q: np.ndarray, sl: slice, ok: float
) -> tuple[float, np.ndarray]:
    """Among the (cost, joints) candidates whose cost is at most ``ok``, the one whose ``sl``
    joints are nearest ``q``'s (the first of equals), as (cost, joints)."""
    near = [(float(np.linalg.norm(c[sl] - q[sl])), i) for i, (e, c) in enumerate(cands) if e <= ok]
    return cands[min(near)[1]]


def inside(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether any of ``points`` (n x 3) lies in the box ``lo``..``hi``."""
    return bool(np.any(np.all((points >= lo) & (points <= hi), axis=1)))


@dataclass
class Phase:
    """One smooth move of the commanded joints (module docstring).

    Args:
        name: for logs.
        target: the full joint target (profile order).
        min_s: the shortest duration of the move.
        speed: the share of the velocity limits the move may use.
        until: after the move, wait until this holds (None: go on at once).
        wait_s: the longest wait for ``until`` after the move.
        hold_s: always hold the target this long after the move.
    """

    name: str
    target: np.ndarray
    min_s: float = 0.4
    speed: float = 0.25
    until: Callable[[], bool] | None = None
    wait_s: float = 2.0
    hold_s: float = 0.0
    early: bool = False
    """End the phase as soon as ``until`` holds, even mid-move."""
    offer: str | None = None
    """Once the move is done, the robot holds this object out to the human
    (:meth:`rhino_bt.sim.world.World.offer`, every tick until the phase ends)."""


class ReactionMode(Enum):
    """What an expert does while a reaction holds."""

    WITHDRAW = "withdraw"
    """Back to the skill's start pose (hand open unless told), then the plan starts over."""
    FREEZE = "freeze"
    """Hold where the arms are, then go on with the phase it stopped."""


@dataclass
class Reaction:
    """An in-skill reaction (module docstring).

    Args:
        name: what it reacts to (e.g. ``human_took_can``).
        trigger: ``trigger(expert)`` starts it.
        resume: ``resume(expert)`` ends it.
        mode: withdraw or freeze (:class:`ReactionMode`).
    """

    name: str
    trigger: Callable[[ScriptedExpert], bool]
    resume: Callable[[ScriptedExpert], bool]
    mode: ReactionMode = ReactionMode.WITHDRAW
    open_hand: bool = True
    """A withdrawal opens the skill's hand(s) (False: keeps holding, e.g. the stamp)."""


@dataclass
class _Run:
    phase: Phase
    start_q: np.ndarray
    t0: float
    duration: float


class ScriptedExpert:
    """A scripted expert skill (module docstring): a Policy.

    Args:
        world: the simulated world (read for object poses and the grasp registry).
        kinematics: the robot's pinocchio model.
        profile: the robot profile.
        skill_name: the skill it runs (its success check).
        human: the ``LeaderHuman`` across the table, or None.
    """

    expected_phases = 6
    """How many phases the plan has (the progress scale)."""
    arms: tuple[str, ...] = ("right",)
    handed: str = ""
    """The object this skill hands to the human (hand-overs; empty otherwise)."""
    head_speed = 0.5
    """The share of its velocity limit the head may always use, whatever a phase's ``speed``
    (0: the phase's): a slow carry's ``speed`` would stretch a long look (a 1.7 rad turn from the
    human to the plate stack took 3.9 s at the carry's 0.15 and the place missed its slot in the
    demo). A skill whose look comes with a fast raise sets 0 (pick_tissue)."""

    def __init__(
        self, world: World, kinematics: H1Kinematics, profile: RobotProfile, skill_name: str, human: Any = None
    ) -> None:
        self.world = world
        self.kinematics = kinematics
        self.profile = working_profile(profile)
        self.skill_name = skill_name
        self.human = human
        record = SKILLS.get(skill_name)
        self.check = record.success if record is not None else None
        self.pelvis = np.asarray(world.data.xpos[world.model.body("pelvis").id]).copy()
        self.reactions: list[Reaction] = []
        self.reacting: str | None = None
        """The name of the active reaction, or None."""
        self.reaction_log: list[tuple[float, str, str]] = []
        """(sim time, reaction name, ``start`` / ``end``)."""
        self.start_pose = np.zeros(profile.n_joints)
        self.start: SkillStart | None = None
        self.done_phases = 0
        self._letting_go = False
        self._plan: Iterator[Phase] | None = None
        self._run: _Run | None = None
        self._cmd = np.zeros(profile.n_joints)
        self._finished = False
        self._reaction: Reaction | None = None
        self._withdrawing: list[Phase] = []
        """The rest of a withdrawal's phases (:meth:`withdraw_phases`)."""
        self._t = 0.0

    # ------------------------------------------------------------------ helpers

    def now(self) -> float:
        """Simulation time (s)."""
        return float(self.world.data.time)

    def q(self) -> np.ndarray:
        """The last commanded joint vector (a copy): where the next phase starts."""
        out: np.ndarray = self._cmd.copy()
        return out

    def palm_of(self, q: np.ndarray, side: str) -> np.ndarray:
        """World position of the ``side`` palm site at joints ``q`` (forward kinematics)."""
        p: np.ndarray = self.kinematics.link_frames(q)[f"{side}_palm"][:3, 3] + self.pelvis
        return p

    def reach(self, q: np.ndarray, side: str, point: np.ndarray, iterations: int = 120) -> np.ndarray:
        """``q`` with the ``side`` arm solved to put its palm site at the world ``point``.

        :func:`~rhino_bt.robots.ik.solve_reach` from ``q`` first, then from the :data:`IK_SEEDS`
        when that stalls more than :data:`IK_TOL_M` away; the closest wins.
        """
        target = np.asarray(point, dtype=float) - self.pelvis
        return solve_reach(self.kinematics, self.profile, q, side, target, iterations=iterations, seeds=IK_SEEDS,
                           retry_m=IK_TOL_M)

    def hand(self, q: np.ndarray, side: str, fingers: np.ndarray) -> np.ndarray:
        """``q`` with the ``side`` hand's six joints set."""
        out: np.ndarray = q.copy()
        out[self.profile.groups[f"{side}_hand"].slice] = fingers
        return out

    def look(self, q: np.ndarray, point: np.ndarray) -> np.ndarray:
        """``q`` with the head turned to the world ``point``."""
        out: np.ndarray = look_at(self.profile, q, np.asarray(point) - self.pelvis)
        return out

    def arm_from(self, q: np.ndarray, side: str, source: np.ndarray) -> np.ndarray:
        """``q`` with the ``side`` arm's joints copied from ``source``."""
        out: np.ndarray = q.copy()
        sl = self.profile.arm_group(side).slice
        out[sl] = source[sl]
        return out

    def obj(self, name: str) -> np.ndarray:
        """An object's world position."""
        return self.world.object_pos(name)

    def holds(self, side: str, name: str) -> bool:
        """Whether the ``side`` robot hand's grasp holds ``name``."""
        return self.held_in(side) == name

    def success(self) -> bool:
        """The skill's success check now."""
        return self.start is not None and self.check is not None and bool(self.check(self.world, self.start))

    def raise_phases(self, q: np.ndarray, sides: tuple[str, ...]) -> Iterator[Phase]:
        """Lift each hand that hangs below the table level over the table edge first
        (a joint-space line from the hanging arm to the table would go under the table)."""
        for side in sides:
            palm = self.palm_of(q, side)
            if palm[2] < RAISE_Z and palm[0] > RETRACT_X:
                # a hand stopped half-way at the table's edge (an interrupted move) would rise
                # through the objects standing there
                q = self.reach(q, side, np.array([RETRACT_X - 0.07, palm[1], palm[2]]))
                yield Phase(f"retract_{side}", q, min_s=0.4, speed=0.3)
            if palm[2] < RAISE_Z:
                raised = self.reach(q, side, self.raise_point(side))
                # the object's own box: with a margin, the usual raise past the can counts too
                hit = self.line_hits(q, raised, side, self.object_boxes(0.0), ends=True)
                if hit:
                    # an object right behind the table's edge: the hanging arm's swing up would
                    # sweep the fingers through it, so the hand rises behind the edge first
                    log.info(
                        "%s: raise_%s would sweep %s: up behind the edge first", self.skill_name, side, ", ".join(hit)
                    )
                    behind = self.raise_point(side) - np.array([0.13, 0.0, 0.0])
                    q = self.reach(q, side, behind)
                    yield Phase(f"raise_behind_{side}", q, min_s=0.6)
                q = raised
                yield Phase(f"raise_{side}", q, min_s=0.6)

    def raise_point(self, side: str) -> np.ndarray:
        """Where :meth:`raise_phases` lifts the ``side`` palm to (world): over the table's edge."""
        return np.array([0.18, 0.25 if side == "left" else -0.25, RAISE_Z + 0.05])

    def canonical_raise(self, q: np.ndarray, side: str) -> np.ndarray:
        """``q`` with the ``side`` arm at the raise pose as solved from the hanging arm: a seed
        for a grasp pose that comes out the same whatever pose the arm starts from."""
        hanging = self.arm_from(q, side, self.profile.idle_pose({}))
        return self.reach(hanging, side, self.raise_point(side))

    def reach_from_raise(self, q: np.ndarray, side: str, point: np.ndarray) -> np.ndarray:
        """``q`` with the ``side`` arm solved toward the world ``point`` from :meth:`canonical_raise`,
        not from ``q``: position alone leaves the hand's turn free, so a grasp approached from
        where the last skill left the arm comes out turned otherwise."""
        return self.arm_from(q, side, self.reach(self.canonical_raise(q, side), side, point))

    def transit_phases(self, q: np.ndarray, side: str, goal: np.ndarray) -> Iterator[Phase]:
        """Go straight up to :data:`TRANSIT_Z` before a crossing of the table to the world ``goal``:
        a joint-space move between two low points sags through whatever stands between them (a
        skill may start where the last one left the hand, next to another object)."""
        palm = self.palm_of(q, side)
        far = float(np.linalg.norm(palm[:2] - np.asarray(goal)[:2])) > TRANSIT_FAR_M
        if far and palm[2] < TRANSIT_Z - 0.02:
            q = self.reach(q, side, np.array([palm[0] - 0.03, palm[1], TRANSIT_Z]))
            yield Phase(f"rise_{side}", q, min_s=0.5, speed=0.2)

    def palm_line(self, q: np.ndarray, side: str, goal: np.ndarray, name: str, step_m: float = 0.06) -> Iterator[Phase]:
        """Phases that take the ``side`` palm along the straight line to the world ``goal``, in
        steps of about ``step_m`` (each solved from the last, so the arm follows the line where
        one joint-space move would swing out; the move's first and last steps are slower)."""
        start = self.palm_of(q, side)
        steps = max(1, math.ceil(float(np.linalg.norm(np.asarray(goal) - start)) / step_m))
        sl = self.profile.arm_group(side).slice
        held = self.held_in(side)
        for i in range(1, steps + 1):
            point = start + (np.asarray(goal) - start) * i / steps
            if held is None:
                nxt = self.reach_on_branch(q, side, point)
            else:
                # what the hand holds goes along the line kept level: a palm-only solve turns the
                # palm, and a held plate came to the stack 30 degrees tilted after a few of them
                offset = carried_centre(self, q, side, held) - self.palm_of(q, side)
                nxt = carry_reach(self, q, side, held, point + offset, level=HELD_LEVEL)
                if float(np.abs(nxt[sl] - q[sl]).max()) > BRANCH_STEP_RAD:  # not on this branch
                    nxt = self.reach_on_branch(q, side, point)
            q = nxt
            yield Phase(f"{name}_{i}", q, min_s=0.15, speed=0.3)

    def reach_on_branch(self, q: np.ndarray, side: str, point: np.ndarray) -> np.ndarray:
        """:meth:`reach` for a short move: when the arm cannot get there on its branch from ``q``
        (a joint at its limit) and the solution found changes branch (an arm joint moves more
        than :data:`BRANCH_STEP_RAD`), one joint-space move between the two swings the hand far
        off the short way (from a held-out plate it knocked the tissue box over). Of the
        solutions from the seed poses that get there, the nearest whose swing clears every free
        object (:meth:`line_hits`, the end pose included) is taken; the plain :meth:`reach` when none does."""
        sl = self.profile.arm_group(side).slice
        best = self.reach(q, side, point)
        if float(np.abs(best[sl] - q[sl]).max()) <= BRANCH_STEP_RAD:
            return best
        target = np.asarray(point, dtype=float) - self.pelvis
        cands = [
            best,
            *(
                solve_reach(self.kinematics, self.profile, q0, side, target, iterations=120)
                for q0 in seed_poses(self.profile, q, side)
            ),
        ]
        good = [c for c in cands if float(np.linalg.norm(self.palm_of(c, side) - point)) <= 2 * IK_TOL_M]
        good.sort(key=lambda c: float(np.linalg.norm(c[sl] - q[sl])))
        boxes = self.object_boxes(SWEEP_MARGIN_M + BRANCH_SAG_M)
        for cand in good:
            if not self.line_hits(q, cand, side, boxes, ends=True, forearm=True):
                if cand is not best:
                    log.info("%s: a branch change that clears the table", self.skill_name)
                return cand
        return best

    def obj_dof(self, name: str) -> slice:
        """The ``qvel`` slice of a free object's joint."""
        m = self.world.model
        dof = int(m.jnt_dofadr[m.body_jntadr[self.world.objects[name].body_id]])
        return slice(dof, dof + 6)

    def offered_by_human(self, name: str) -> bool:
        """A human hand holds ``name`` up (8 cm over its resting height) and still: it is offered."""
        lifted = self.obj(name)[2] > self.world.objects[name].base_z + 0.08
        still = float(np.linalg.norm(self.world.data.qvel[self.obj_dof(name)][:3])) < 0.02
        return bool(self.world.held_by_human(name) and lifted and still)

    def taken(self) -> bool:
        """A human hand holds the object this skill hands over (:attr:`handed`)."""
        return bool(self.handed) and self.world.held_by_human(self.handed)

    def rim_grasp_phases(self, q: np.ndarray, side: str, name: str, grip: np.ndarray, wait_s: float) -> Iterator[Phase]:
        """The end of a grasp from above onto a rim (the plate a human offers, the cap): ``over``
        (3 cm above the palm's ``grip``), ``down`` onto it, slowly, and ``close`` until the
        ``side`` hand holds ``name`` (the grasp engages; at most ``wait_s`` more)."""
        q = self.reach(q, side, grip + UP * 0.03)
        yield Phase("over", q, min_s=0.6, speed=0.12)
        q = self.reach(q, side, grip)
        yield Phase("down", q, min_s=0.5, speed=0.08)
        q = self.hand(q, side, HAND_CLOSED)
        yield Phase("close", q, min_s=0.6, speed=1.0, until=lambda: self.holds(side, name), wait_s=wait_s, early=True)

    def wait_offer_phases(self, side: str, name: str) -> Iterator[Phase]:
        """The start of every take from a human: the ``side`` hand open and raised, the head on
        ``name``, then a wait of up to 14 s for a human hand to offer it (:meth:`offered_by_human`).
        Whether it came, the caller asks :meth:`offered_by_human` again."""
        q = self.look(self.hand(self.q(), side, HAND_OPEN), self.obj(name))
        for phase in self.raise_phases(q, (side,)):
            q = phase.target
            yield phase
        yield Phase("wait_offer", q, min_s=0.1, until=lambda: self.offered_by_human(name), wait_s=14.0)

    def handover_phases(self, q: np.ndarray, side: str, back: np.ndarray, offer_speed: float = 0.15) -> Iterator[Phase]:
        """The end of every hand-over: the ``side`` hand holds :attr:`handed` out at ``q`` until a
        human hand takes it, then opens and draws back.

        The phases: ``offer`` (the move to ``q``), ``wait_take`` (the robot offers the object, up
        to 10 s), ``open``, ``back`` (``back`` from where the palm is once the hand is open, until
        the success check holds). When nobody takes the object the plan ends there, holding it.

        Args:
            q: the held-out pose (solved for the held object, :func:`carry_reach`).
            side: the hand that holds the object.
            back: the palm's way back after the release (world, m; :meth:`release_phases`).
            offer_speed: the offer move's ``speed`` (share of the velocity limits).
        """
        yield Phase("offer", q, min_s=1.0, speed=offer_speed)
        yield Phase("wait_take", q, min_s=0.1, until=self.taken, wait_s=10.0, offer=self.handed)
        if not self.taken():
            return  # nobody takes it: keep holding it
        yield from self.release_phases(q, side, back, open_s=0.4, wait_s=1.0, names=("open", "back"))

    def release_phases(
        self,
        q: np.ndarray,
        side: str,
        away: np.ndarray,
        *,
        open_s: float = 0.5,
        wait_s: float = 1.5,
        names: tuple[str, str] = ("open", "up"),
        withdraw_first: bool = False,
    ) -> Iterator[Phase]:
        """The end of a skill that lets go: the ``side`` hand opens at ``q`` (held 0.2 s more, so
        the object settles free), then its palm moves ``away`` from where it is once open, and the
        phase waits for the success check.

        Args:
            q: the pose where the hand lets go.
            side: the hand.
            away: the palm's move after the release (world, m).
            open_s: the shortest opening.
            wait_s: the longest wait for the success check after the move away.
            names: the two phases' names (the opening, the move away).
            withdraw_first: the hand moves away as soon as its grasp lets go, and the skill
                succeeds only once it has, not as soon as the check holds: the cap on the hat
                rack, whose crown the half-open fingers still hooked when the idle's first move
                drew the hand back and pulled the cap off.
        """
        self._letting_go = withdraw_first
        q = self.hand(q, side, HAND_OPEN)
        if withdraw_first:  # away as soon as the grasp lets go: the fingers open on the way
            yield Phase(names[0], q, min_s=open_s, speed=1.0, until=lambda: self.held_in(side) is None, early=True)
        else:
            yield Phase(names[0], q, min_s=open_s, speed=1.0, hold_s=0.2)
        q = self.reach(q, side, self.world.palm_pos(side) + away)
        yield Phase(names[1], q, min_s=0.6, until=self.success, wait_s=wait_s)
        self._letting_go = False

    def plan(self) -> Iterator[Phase]:
        """The skill's phases (overridden by each expert)."""
        yield Phase("hold", self.q(), min_s=1.0)

    # ------------------------------------------------------------------ Policy

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """The skill starts: snapshot the world, start the plan from the measured pose."""
        self.start_pose = np.asarray(start_pose, dtype=float).copy()
        self._cmd = self.start_pose.copy()
        self.start = SkillStart.capture(self.world)
        self.done_phases = 0
        self._letting_go = False
        self._plan = self._detoured(self.plan())
        self._run = None
        self._finished = False
        self._reaction = None
        self._withdrawing = []
        self.reacting = None

    def _detoured(self, phases: Iterator[Phase]) -> Iterator[Phase]:
        # phases are drawn one at a time as the last one ends: self._cmd is where the next starts
        for phase in phases:
            yield from self.detour_phases(self._cmd, phase)
            yield phase

    def hand_points(self, q: np.ndarray, side: str, *, forearm: bool = False) -> np.ndarray:
        """World positions of the ``side`` hand's palm and finger links at joints ``q`` (5 x 3),
        with ``forearm`` its forearm's key points too (:data:`FOREARM_POINT_FRAMES`, 8 x 3)."""
        frames = self.kinematics.link_frames(q)
        prefix = "L_" if side == "left" else "R_"
        names = [f"{side}_palm", *(prefix + f for f in HAND_POINT_FRAMES[1:])]
        if forearm:
            names += [side + f for f in FOREARM_POINT_FRAMES]
        points: np.ndarray = np.array([frames[n][:3, 3] for n in names]) + self.pelvis
        return points

    def object_boxes(self, margin: float = SWEEP_MARGIN_M) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """Each free object no hand holds, with the corners of its bounding box grown by
        ``margin`` (world; the footprint is its larger half-extent, any turn)."""
        boxes = []
        for name, obj in self.world.objects.items():
            if obj.kind != "free" or name in self.world.held_by:
                continue
            centre = self.world.object_pos(name)
            half = float(max(obj.half_size[0], obj.half_size[1])) + margin
            grow = np.array([half, half, obj.half_size[2] + margin])
            boxes.append((name, centre - grow, centre + grow))
        return boxes

    def clear_of(self, q: np.ndarray, side: str, allowed: tuple[str, ...] = (), margin: float = SWEEP_MARGIN_M) -> bool:
        """Whether the ``side`` hand and forearm at joints ``q`` keep ``margin`` from every free
        object no hand holds, apart from the ``allowed`` ones (what the hand goes to)."""
        points = self.hand_points(q, side, forearm=True)
        return not any(inside(points, lo, hi) for name, lo, hi in self.object_boxes(margin) if name not in allowed)

    def table_slab(self, margin: float = SWEEP_MARGIN_M) -> tuple[str, np.ndarray, np.ndarray]:
        """The table top as a box (world, :meth:`object_boxes`' form) grown by ``margin``."""
        lo = np.array([TABLE_EDGE_X, TABLE_CENTRE[1] - TABLE_HALF[1], TABLE_TOP - 2 * TABLE_HALF[2]]) - margin
        hi = np.array([TABLE_CENTRE[0] + TABLE_HALF[0], TABLE_CENTRE[1] + TABLE_HALF[1], TABLE_TOP]) + margin
        return "table", lo, hi

    def line_hits(
        self,
        q0: np.ndarray,
        q1: np.ndarray,
        side: str,
        boxes: list[tuple[str, np.ndarray, np.ndarray]],
        ends: bool = False,
        forearm: bool = False,
    ) -> list[str]:
        """The ``boxes`` (:meth:`object_boxes`) a ``side`` hand point (with ``forearm``, a forearm
        point too) passes through on the minimum-jerk joint-space move ``q0`` -> ``q1``
        (:data:`SWEEP_SAMPLES` points; the end pose counts too when ``ends``)."""
        hit: list[str] = []
        samples = np.linspace(0.0, 1.0, SWEEP_SAMPLES)[1:] if ends else np.linspace(0.0, 1.0, SWEEP_SAMPLES)[1:-1]
        for s in samples:
            w = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
            pts = self.hand_points(q0 + w * (q1 - q0), side, forearm=forearm)
            for name, lo, hi in boxes:
                if name not in hit and inside(pts, lo, hi):
                    hit.append(name)
        return hit

    def sweeps(self, q0: np.ndarray, q1: np.ndarray, side: str) -> list[str]:
        """The free objects the ``side`` hand would touch on the joint-space move ``q0`` -> ``q1``.

        An object is left out when the move goes to it on purpose (the hand ends the move
        touching it, or over it: within :data:`OVER_M` of its footprint), when the move
        leaves it (the hand touches it where the move starts: it has just let go of it) or when
        a hand holds it.
        """
        boxes = []
        start, end = self.hand_points(q0, side), self.hand_points(q1, side)
        goal = self.palm_of(q1, side)[:2]
        for name, lo, hi in self.object_boxes():
            centre, half = (lo + hi) / 2.0, float(hi[0] - lo[0]) / 2.0
            over = float(np.linalg.norm(goal - centre[:2])) <= half + OVER_M
            if over or inside(end, lo, hi) or inside(start, lo, hi):  # touched at the end, or left
                continue
            boxes.append((name, lo, hi))
        return self.line_hits(q0, q1, side, boxes)

    def detour_phases(self, q: np.ndarray, phase: Phase) -> Iterator[Phase]:
        """Before a move across the table that would sweep a hand through an object: that hand
        up to :data:`TRANSIT_Z` where it is, then along a line at that height over the move's
        goal (``detour_up_<side>``, ``detour_over_<side>_<i>``); the phase then comes straight down."""
        for side in self.arms:
            palm0, palm1 = self.palm_of(q, side), self.palm_of(phase.target, side)
            if float(np.linalg.norm(palm1[:2] - palm0[:2])) <= TRANSIT_FAR_M:
                continue
            hit = self.sweeps(q, phase.target, side)
            if not hit:
                continue
            log.info("%s: %s would sweep %s: detour over it", self.skill_name, phase.name, ", ".join(hit))
            high = max(TRANSIT_Z, float(palm0[2]), float(palm1[2]))
            if palm0[2] < high - 0.02:
                q = self.reach(q, side, np.array([palm0[0], palm0[1], high]))
                yield Phase(f"detour_up_{side}", q, min_s=0.4, speed=0.3)
            # along a line at that height: one joint-space move sags in the middle, and what
            # the hand holds hangs below it
            for step in self.palm_line(q, side, np.array([palm1[0], palm1[1], high]), f"detour_over_{side}", 0.1):
                q = step.target
                yield step

    def _next(self, t: float) -> None:
        assert self._plan is not None
        try:
            phase = next(self._plan)
        except StopIteration:
            self._run = None
            self._finished = True
            return
        self._run = _Run(phase, self._cmd.copy(), t, self._duration(phase))

    def _duration(self, phase: Phase) -> float:
        """The move's duration: every arm joint within ``speed`` x its limit, the head within
        :attr:`head_speed` x its limit at least, fingers within their (low) limit."""
        speed = np.full(self.profile.n_joints, phase.speed)
        for side in ("left", "right"):
            speed[self.profile.groups[f"{side}_hand"].slice] = 1.0
        head = self.profile.groups["head"].slice
        speed[head] = np.maximum(speed[head], self.head_speed)
        span = np.abs(phase.target - self._cmd) / (self.profile.velocity * speed)
        return max(phase.min_s, float(span.max()) if span.size else 0.0)

    def _react(self, t: float) -> None:
        if self._reaction is not None:
            if self._reaction.resume(self):
                self.reaction_log.append((self.now(), self._reaction.name, "end"))
                mode = self._reaction.mode
                self._reaction, self.reacting = None, None
                self._withdrawing = []
                if mode is ReactionMode.WITHDRAW:
                    self._plan = self._detoured(self.plan())
                    self.done_phases = 0
                    self._finished = False
                    self._next(t)
                elif self._run is not None:
                    r = self._run
                    self._run = _Run(r.phase, self._cmd.copy(), t, r.duration)
            return
        for reaction in self.reactions:
            if reaction.trigger(self):
                self._reaction, self.reacting = reaction, reaction.name
                self.reaction_log.append((self.now(), reaction.name, "start"))
                log.info("%s: reaction %s", self.skill_name, reaction.name)
                if reaction.mode is ReactionMode.WITHDRAW:
                    first, *self._withdrawing = self.withdraw_phases(reaction)
                    self._run = _Run(first, self._cmd.copy(), t, self._duration(first))
                else:
                    # stop where the arms are: held at the commanded pose, an arm on a fast move
                    # would go on by its tracking lag (several cm) after the freeze
                    measured = self.world.robot_q()
                    for side in self.arms:
                        sl = self.profile.arm_group(side).slice
                        self._cmd[sl] = measured[sl]
                return

    def held_in(self, side: str) -> str | None:
        """The object the ``side`` robot hand's grasp holds, or None."""
        g = self.world.grasp
        held: str | None = g.holding(f"robot_{side}") if g is not None else None
        return held

    def back_x(self, side: str, palm_x: float) -> float:
        """How far back (m, world x) the ``side`` palm may come toward the body: ``palm_x``, or
        less far while the hand holds an object in front of the torso (within
        :data:`TORSO_HALF_Y`) that reaches behind the palm, so that the object's near edge stays
        :data:`HELD_CLEAR_X` in front (a held plate's rim pressed on the torso and tilted the
        plate in the hand)."""
        held = self.held_in(side)
        if held is None:
            return palm_x
        obj = self.world.objects[held]
        centre, half = self.obj(held), float(max(obj.half_size[0], obj.half_size[1]))
        if abs(float(centre[1])) - half > TORSO_HALF_Y:  # beside the torso, not in front of it
            return palm_x
        behind = float(self.world.palm_pos(side)[0]) - (float(centre[0]) - half)
        return max(palm_x, HELD_CLEAR_X + behind)

    def clearance_phases(
        self, q: np.ndarray, sides: tuple[str, ...], over_table_x: float = 0.15, tuck: bool = True
    ) -> Iterator[Phase]:
        """The hands off the table from joints ``q`` without sweeping it (:class:`TableClearance`):
        a hand over the table (palm past ``over_table_x``) straight up, then back toward the body;
        with ``tuck``, a hand still high or forward then down and back along a line to behind the
        table's edge."""
        for side in sides:
            palm = self.palm_of(q, side)
            over = palm[0] > over_table_x and palm[2] > RAISE_Z - 0.2
            if over:
                # straight up first: a held plate's rim reaches past the palm, and a move up and
                # back at once drags it through what stands beside it
                if palm[2] < TRANSIT_Z - 0.02:
                    up = self.reach(q, side, np.array([palm[0], palm[1], TRANSIT_Z]))
                    here = self.hand_points(q, side)
                    above = [  # what stands over the palm, not what the hand is on or beside
                        (n, lo, hi)
                        for n, lo, hi in self.object_boxes(CLEAR_MARGIN_M)
                        if lo[2] > palm[2] and not inside(here, lo, hi)
                    ]
                    hit = self.line_hits(q, up, side, above, ends=True)
                    if hit:
                        # something stands over the hand (the cap on its rack): back out under it
                        log.info("%s: up_%s would hit %s: back first", self.skill_name, side, ", ".join(hit))
                        q = self.reach(q, side, np.array([0.08, palm[1], palm[2]]))
                        yield Phase(f"back_{side}", q, min_s=0.5, speed=0.3)
                        palm = self.palm_of(q, side)
                        up = self.reach(q, side, np.array([palm[0], palm[1], TRANSIT_Z]))
                    q = up
                    yield Phase(f"up_{side}", q, min_s=0.4, speed=0.3)
                # back along a line at that height: one joint-space move sags over the table
                # (from a handshake it swept the stamp off the table)
                back = np.array([self.back_x(side, 0.08), palm[1], max(float(palm[2]), TRANSIT_Z)])
                for phase in self.palm_line(q, side, back, f"clear_{side}", 0.1):
                    q = phase.target
                    yield phase
                palm = self.palm_of(q, side)
            if tuck and (palm[0] > RETRACT_X or palm[2] > RAISE_Z + 0.1):
                # a raised hand (after a motion, or cleared high) swings out over the table's
                # front on one joint-space move down: it comes down and back along a line instead
                point = np.array([self.back_x(side, RETRACT_X - 0.07), palm[1], RAISE_Z + 0.05])
                for phase in self.palm_line(q, side, point, f"tuck_{side}"):
                    q = phase.target
                    yield phase

    def lower_phases(self, q: np.ndarray, target: np.ndarray, sides: tuple[str, ...], name: str) -> Iterator[Phase]:
        """Before the joint-space move from ``q`` down to the hanging ``target`` (idle's rest, a
        withdraw's start pose): a ``side`` hand whose move would pass through the table top's front
        (the hand or forearm inside :meth:`table_slab`) first goes down along a line behind the
        edge to the target's palm (``<name>_<side>_<i>``). A tucked arm on another inverse
        kinematics branch than the hanging one swings its hand forward on that move, onto the
        table top and into what stands at its edge."""
        slab = [self.table_slab()]
        for side in sides:
            if not self.line_hits(q, self.arm_from(q, side, target), side, slab, ends=True, forearm=True):
                continue
            log.info(
                "%s: the way down to the %s arm's hanging pose would cross the table's edge: down behind it",
                self.skill_name,
                side,
            )
            palm = self.palm_of(target, side)
            point = np.array([min(float(palm[0]), RETRACT_X - 0.07), palm[1], palm[2]])
            for phase in self.palm_line(q, side, point, f"{name}_{side}"):
                q = phase.target
                yield phase

    def withdraw_phases(self, reaction: Reaction) -> list[Phase]:
        """A ``withdraw`` reaction's way back to the start pose, the hand(s) open (or as they are,
        without ``open_hand``): first the :meth:`clearance_phases` (one joint-space move from a
        grasp or from over the table to the hanging start pose swings the hand forward into the
        table top), then the start pose."""
        hands = self._cmd.copy()
        for side in self.arms:
            sl = self.profile.groups[f"{side}_hand"].slice
            hands[sl] = HAND_OPEN if reaction.open_hand else self._cmd[sl]
        phases = list(self.clearance_phases(hands, self.arms))
        target = self.start_pose.copy()
        for side in self.arms:
            sl = self.profile.groups[f"{side}_hand"].slice
            target[sl] = hands[sl]
        phases += self.lower_phases(phases[-1].target if phases else hands, target, self.arms, "lower")
        for phase in phases:
            phase.name = f"withdraw_{phase.name}"
        phases.append(Phase(f"withdraw:{reaction.name}", target, min_s=0.6, speed=0.3))
        return phases

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """Joint targets along the current phase; progress as in the module docstring."""
        t = inputs.elapsed_s
        if self._plan is None:
            raise RuntimeError("step() before reset()")
        self._react(t)
        if self._reaction is not None and self._reaction.mode is ReactionMode.FREEZE:
            return PolicyOutput(self._cmd.copy(), self._progress(), self.phase_name)
        run = self._run
        if self._reaction is not None and self._withdrawing and run is not None and t >= run.t0 + run.duration:
            step = self._withdrawing.pop(0)
            self._run = _Run(step, self._cmd.copy(), t, self._duration(step))
        if self._run is None and not self._finished and self._reaction is None:
            self._next(t)
        run = self._run
        if run is not None:
            s = 1.0 if run.duration <= 0 else min(1.0, (t - run.t0) / run.duration)
            w = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
            self._cmd = run.start_q + w * (run.phase.target - run.start_q)
            if run.phase.offer is not None and s >= 1.0 and self._reaction is None:
                self.world.offer(run.phase.offer)
            after = t - run.t0 - run.duration
            early = run.phase.early and run.phase.until is not None and run.phase.until()
            if early and self._reaction is None:
                self.done_phases += 1
                self._run = None
            elif s >= 1.0 and after >= run.phase.hold_s and self._reaction is None:
                until = run.phase.until
                if until is None or until() or after >= run.phase.wait_s + run.phase.hold_s:
                    self.done_phases += 1
                    self._run = None
        return PolicyOutput(self.profile.clamp(self._cmd), self._progress(), self.phase_name)

    @property
    def phase_name(self) -> str | None:
        """The phase running now (a reaction's while it reacts), or None when the plan is done."""
        if self.reacting is not None and (self._run is None or not self._run.phase.name.startswith("withdraw")):
            return f"reaction:{self.reacting}"
        return self._run.phase.name if self._run is not None else None

    def _progress(self) -> float:
        if self.success() and not self._letting_go:
            return 1.0
        return min(PROGRESS_CAP, PROGRESS_CAP * self.done_phases / max(1, self.expected_phases))


class TableClearance(ScriptedExpert):
    """The hands off the table without sweeping it: what idle and the motions do first.

    A skill or motion starts where the last one (or an interruption) left the arms, often with a
    hand over the table beside other objects, and a straight joint-space move from there to a
    pose near the body swings the fingers through whatever stands at the table's front edge. So:

    - each hand over the table goes straight up to :data:`TRANSIT_Z` (``up_<side>``), then back
      toward the body (``clear_<side>``);
    - with :attr:`tuck_raised`, a hand still high or forward (a motion raises it over the
      shoulder) then comes down and back along a line to behind the table's edge
      (``tuck_<side>_<i>``, :meth:`palm_line`).

    The plan ends there; no progress.
    """

    arms = ("left", "right")
    expected_phases = 1
    over_table_x = 0.15
    """A palm further forward than this (m, world x) is over the table."""
    tuck_raised = True
    """Bring raised hands down behind the table's edge too (idle: yes; before a motion: no)."""

    def plan(self) -> Iterator[Phase]:
        yield from self.clear_phases()

    def clear_phases(self) -> Iterator[Phase]:
        """The clearing moves (class docstring) from the current command."""
        yield from self.clearance_phases(self.q(), self.arms, self.over_table_x, self.tuck_raised)

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """The clearing moves; no progress."""
        out = super().step(inputs)
        return PolicyOutput(out.q, None, out.phase)

    @property
    def finished(self) -> bool:
        """The clearing moves are done."""
        return self._finished


class ClearingIdle(TableClearance):
    """Idle in the simulation (rule 9), reached without sweeping the table: the
    :class:`TableClearance` moves, then the joints go to the profile's idle pose for what the
    hands hold, and stay there. No progress: idle never ends.

    A hand that holds an object stays where the clearing moves left it, fingers as they are:
    the profile's hanging arm would bring a held plate's rim down onto the table's edge and drag
    it there.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._occupancy: dict[str, str] = {}

    def plan(self) -> Iterator[Phase]:
        yield from self.clear_phases()
        rest = self.profile.idle_pose(self._occupancy)
        for side in self.arms:
            if self._occupancy.get(side, EMPTY) != EMPTY:
                for group in (f"{side}_arm", f"{side}_hand"):
                    sl = self.profile.groups[group].slice
                    rest[sl] = self._cmd[sl]
        yield from self.lower_phases(self._cmd.copy(), rest, self.arms, "lower")
        yield Phase("rest", rest, min_s=0.6, speed=0.3, until=lambda: False, wait_s=math.inf)

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """The phases; the idle pose follows what the hands hold."""
        self._occupancy = dict(inputs.occupancy)
        out = super().step(inputs)
        return PolicyOutput(out.q, None, out.phase)


def _held_in_palm(expert: ScriptedExpert, side: str, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(palm rotation now, the held object ``name``'s centre and its z axis in the ``side`` palm's
    frame), as the grasp weld holds it now (world state)."""
    w = expert.world
    rot = w.data.site_xmat[w.model.site(f"{side}_palm").id].reshape(3, 3)
    rel = rot.T @ (expert.obj(name) - w.palm_pos(side))
    zrel = rot.T @ w.data.xmat[w.objects[name].body_id].reshape(3, 3)[:, 2]
    return rot, rel, zrel


def carried_centre(expert: ScriptedExpert, q: np.ndarray, side: str, name: str) -> np.ndarray:
    """Where the held object ``name``'s centre would be with the joints at ``q`` (world)."""
    _, rel, _ = _held_in_palm(expert, side, name)
    f = expert.kinematics.link_frames(q)[f"{side}_palm"]
    out: np.ndarray = f[:3, 3] + expert.pelvis + f[:3, :3] @ rel
    return out


def carry_reach(
    expert: ScriptedExpert,
    q: np.ndarray,
    side: str,
    name: str,
    target: np.ndarray,
    *,
    level: float = 0.0,
    iterations: int = 60,
) -> np.ndarray:
    """``q`` with the ``side`` arm solved to bring the held object ``name``'s centre to the world ``target``.

    The object keeps its pose in the palm's frame (the grasp weld) and turns with the palm, so
    this solves for the object's point itself: position-only inverse kinematics on the palm
    first (:meth:`ScriptedExpert.reach`), then :func:`~rhino_bt.robots.ik.solve_pose` for the
    object's centre and, with ``level`` > 0, its z axis up (weight ``level`` m per unit of the
    axis' error). When the centre stays more than :data:`CARRY_TOL_M` off, from the seed poses
    too: the closest wins, and among near-equals the one nearest ``q``.
    """
    prof = expert.profile
    rot, rel, zrel = _held_in_palm(expert, side, name)
    goal = np.asarray(target, dtype=float)
    sl = prof.arm_group(side).slice
    axes = (AxisGoal(zrel, UP, level),) if level > 0.0 else ()

    def solve(q: np.ndarray) -> tuple[float, np.ndarray]:
        q = expert.reach(q, side, goal - rot @ rel)
        out, cost = solve_pose(expert.kinematics, prof, q, side, f"{side}_palm", goal - expert.pelvis, local=rel,
                               axes=axes, iterations=iterations, tol=4e-6)
        return float(np.sqrt(cost)), out

    def miss(qq: np.ndarray) -> float:
        return float(np.linalg.norm(carried_centre(expert, qq, side, name) - goal))

    best_e, best = solve(q)
    if miss(best) > CARRY_TOL_M:
        # stuck on the arm's branch from q (a held plate far out at the stack): the seed poses
        # too; the closest to the goal wins, and among near-equals the one nearest q
        cands = [(best_e, best), *(solve(q0) for q0 in seed_poses(prof, q, side))]
        _, best = nearest_good(cands, q, sl, max(min(e for e, _ in cands), CARRY_TOL_M))
    out: np.ndarray = best
    return out
