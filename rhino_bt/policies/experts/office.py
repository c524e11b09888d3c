"""Scripted experts for the office scenario's cap and lamp skills.

Each expert is a :class:`~rhino_bt.policies.experts.base.ScriptedExpert`, registered with its
success check and the human's part in :data:`SKILLS`.

- ``toggle_lamp``: the left hand, index finger out and the other fingers closed, puts the
  index fingertip over the lamp's push button, pointing down and forward, and presses
  slowly until the lamp toggles (the button's 8 mm travel, toggling past 5 mm), then lifts.
  The palm site is far from the fingertip, so the reach solves for the fingertip (a point of
  the ``L_index_intermediate`` link) and the finger's direction together: a fist over the
  button meets the lamp's base and pole before the button goes down.
- ``settle_cap`` (:class:`SettleCap`): the human holds the cap from the start and offers it
  (``handing_cap``, the human's part in its record) by its brim; the right hand comes from
  above onto the crown, 4 cm off its axis, closes (the grasp engages; the human lets go),
  carries the cap level (:func:`~rhino_bt.policies.experts.base.carry_reach`) over the hat
  rack, down onto its top, opens, and moves away before the skill ends.
- ``handover_cap`` (:class:`HandoverCap`): the same grasp on the cap on the rack, lift, hold
  it out at ``give_at`` until the human's reaching hand takes it, open. Its episodes start
  after settle_cap (the occupancy graph's way to the cap on the rack), played with its human part.
- ``pick_book`` has its own module, :mod:`rhino_bt.policies.experts.book`.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from rhino_bt.policies.experts.base import (
    HAND_OPEN,
    UP,
    Phase,
    ScriptedExpert,
    carry_reach,
    nearest_good,
    seed_poses,
)
from rhino_bt.policies.sim_skills import SimSkill, offers, register_all, takes
from rhino_bt.robots.ik import AxisGoal, solve_pose
from rhino_bt.sim import success
from rhino_bt.sim.success import RACK_TOP_Z

HAND_POINT = np.array([1.1, 0.5, 0.0, 1.6, 1.6, 1.6])
"""Finger targets of a pointing hand: index straight, thumb and the other fingers closed."""
INDEX_TIP = np.array([-0.006, -0.047, -0.005])
"""The index fingertip in the ``*_index_intermediate`` link frame (the end of its capsule, m)."""
BUTTON_TOP = 0.012
"""The lamp button's top above its body origin (m)."""
POINT_DIR = np.array([0.45, 0.0, -0.89])
"""The wanted direction of the pressing finger: down, a little forward (away from the robot)."""
_FIT_OK = 2e-5
"""A reach whose squared residual is below this is taken without trying other seeds."""


def reach_point(
    expert: ScriptedExpert,
    q: np.ndarray,
    side: str,
    frame: str,
    local: np.ndarray,
    point: np.ndarray,
    direction: np.ndarray | None = None,
    weight: float = 0.05,
    iterations: int = 60,
) -> tuple[np.ndarray, float]:
    """``q`` with the ``side`` arm solved to put ``local`` (a point of link ``frame``) at the
    world ``point`` and, with ``direction``, the link-origin-to-point axis along it.

    :func:`~rhino_bt.robots.ik.solve_pose` from ``q`` and, when that stalls, from the base
    class's seed poses; the best fit wins, and among near-equal fits the one nearest ``q``.

    Returns:
        (joints, squared residual).
    """
    sl = expert.profile.arm_group(side).slice
    axes = () if direction is None else (AxisGoal(local, direction, weight),)

    def solve(q0: np.ndarray) -> tuple[np.ndarray, float]:
        return solve_pose(expert.kinematics, expert.profile, q0, side, frame, point - expert.pelvis, local=local,
                          axes=axes, iterations=iterations, tol=1e-7)

    best, cost = solve(q)
    if cost <= _FIT_OK:
        return best, cost
    cands = [(cost, best)]
    for q0 in seed_poses(expert.profile, q, side):
        cands.append(solve(q0)[::-1])
    c, qq = nearest_good(cands, q, sl, max(min(c for c, _ in cands) * 1.5, _FIT_OK))
    return qq, c


class ToggleLamp(ScriptedExpert):
    """toggle_lamp: the left index fingertip over the lamp's button, press until the lamp
    toggles, up (module docstring)."""

    expected_phases = 4
    arms = ("left",)

    def tip_reach(self, q: np.ndarray, point: np.ndarray) -> np.ndarray:
        """``q`` with the left index fingertip at ``point``, the finger along :data:`POINT_DIR`."""
        direction = POINT_DIR / np.linalg.norm(POINT_DIR)
        out, _ = reach_point(self, q, "left", "L_index_intermediate", INDEX_TIP, point, direction)
        return out

    def plan(self) -> Iterator[Phase]:
        lamp0 = self.world.lamp_on
        top = self.obj("lamp_switch") + UP * BUTTON_TOP
        q = self.look(self.hand(self.q(), "left", HAND_POINT), top)
        for phase in self.raise_phases(q, ("left",)):
            q = phase.target
            yield phase
        # solved from the raise pose, not from where the last skill left the arm: from an arm
        # still swinging down after handing the book over, the press pose came out on a branch
        # whose fingertip stopped on the lamp's shade, 4 cm short of the button (office layout 0)
        press = self.arm_from(q, "left", self.tip_reach(self.canonical_raise(q, "left"), top - UP * 0.012))
        over = self.tip_reach(press, top + UP * 0.06)
        yield Phase("over", over, min_s=0.8)
        yield Phase("press", press, min_s=1.2, speed=0.06, until=lambda: self.world.lamp_on != lamp0, early=True)
        up = self.tip_reach(self.q(), top + UP * 0.08)
        yield Phase("up", self.hand(up, "left", HAND_OPEN), min_s=0.6, until=self.success, wait_s=0.5)


CAP_TOP = 0.08
"""The cap's crown above its body origin (the origin is at its bottom, m)."""


class _CapExpert(ScriptedExpert):
    """The right hand's cap grasp: up to the approach height where the hand is, from above onto
    the crown's rim (``rim_in`` off its axis, toward the robot's right), fingertips on it, close
    until the grasp engages."""

    arms = ("right",)
    rim_in = 0.07
    """Palm distance from the cap's axis (-y) at the grasp (m)."""
    press_z = 0.02
    """Palm height over the cap's crown at the grasp (m)."""

    def grasp_phases(self, q: np.ndarray) -> Iterator[Phase]:
        """Above, over, down onto the cap, close; the last phase's target is the grasp pose."""
        p = self.obj("cap")
        grip = np.array([p[0], p[1] - self.rim_in, p[2] + CAP_TOP + self.press_z])
        q = self.look(q, p)
        above = grip + np.array([-0.05, -0.04, 0.10])
        palm = self.palm_of(q, "right")
        if palm[2] < above[2] - 0.03:
            # up first, where the hand is: a cap on the rack stands higher than the hand, and a
            # move up and forward at once brings the fingers into its side
            q = self.reach(q, "right", np.array([palm[0], palm[1], above[2]]))
            yield Phase("rise", q, min_s=0.5, speed=0.2)
        q = self.reach(q, "right", above)
        yield Phase("above", q, min_s=0.8)
        yield from self.rim_grasp_phases(q, "right", "cap", grip, wait_s=2.0)


class SettleCap(_CapExpert):
    """settle_cap: wait until the human offers the cap (``handing_cap``), take it with the right
    hand from above, carry it over the hat rack, down onto its top, open, up.

    As the reverse of an interrupted handover_cap: when the right hand already holds the cap, it
    only carries it back to the rack (:meth:`rack_phases`); when the cap is still on the rack,
    the success check holds at once.
    """

    expected_phases = 10
    rim_in = 0.04
    """Nearer the crown's axis than the rack's grasp: the cap held by its brim hangs from the palm,
    and one taken by its rim tilted as it came down on the rack and slid off when let go."""

    def plan(self) -> Iterator[Phase]:
        if self.holds("right", "cap"):
            yield from self.rack_phases(self.q())
            return
        for phase in self.wait_offer_phases("right", "cap"):
            q = phase.target
            yield phase
        if not self.offered_by_human("cap"):
            return  # nobody offers the cap
        for phase in self.grasp_phases(q):
            q = phase.target
            yield phase
        if not self.holds("right", "cap"):
            return
        yield Phase(
            "wait_release", q, min_s=0.1, until=lambda: self.world.holder_of("cap") == "robot_right", wait_s=1.5
        )
        yield from self.rack_phases(q)

    def rack_phases(self, q: np.ndarray) -> Iterator[Phase]:
        """The held cap lifted, over the hat rack, down onto its top, released, the hand up."""
        r = self.obj("hat_rack")
        spot = np.array([r[0], r[1], r[2] + RACK_TOP_Z])
        q = self.look(q, spot)
        q = carry_reach(self, q, "right", "cap", np.array([*self.obj("cap")[:2], spot[2] + 0.14]), level=0.3)
        yield Phase("lift", q, min_s=0.6, speed=0.15)
        q = carry_reach(self, q, "right", "cap", spot + UP * 0.10, level=0.3)
        yield Phase("over_rack", q, min_s=1.0, speed=0.15)
        q = carry_reach(self, q, "right", "cap", spot + UP * 0.01, level=0.3)
        yield Phase("down_rack", q, min_s=0.8, speed=0.08)
        yield from self.release_phases(q, "right", np.array([-0.05, 0.0, 0.10]), withdraw_first=True)


class HandoverCap(_CapExpert):
    """handover_cap: the right hand takes the cap off the hat rack from above, lifts it, holds it
    out toward the human (``give_at``) until a human hand takes it, opens and draws back."""

    expected_phases = 10
    give_at = np.array([0.48, -0.10, 1.20])
    """Where the cap's origin (its bottom centre) is held out (world, m)."""

    handed = "cap"

    def plan(self) -> Iterator[Phase]:
        q = self.look(self.hand(self.q(), "right", HAND_OPEN), self.obj("cap"))
        for phase in self.raise_phases(q, ("right",)):
            q = phase.target
            yield phase
        for phase in self.grasp_phases(q):
            q = phase.target
            yield phase
        if not self.holds("right", "cap"):
            return
        q = carry_reach(self, q, "right", "cap", self.obj("cap") + UP * 0.08, level=0.3)
        yield Phase("lift", q, min_s=0.6, speed=0.12)
        q = self.look(q, self.give_at)
        q = carry_reach(self, q, "right", "cap", self.give_at, level=0.3)
        yield from self.handover_phases(q, "right", np.array([-0.10, -0.03, 0.05]))


SKILLS = register_all(
    SimSkill("toggle_lamp", ToggleLamp, success.toggle_lamp, reach="lamp_switch"),
    SimSkill("settle_cap", SettleCap, success.settle_cap, human=offers("handing_cap", "cap", "left"), reach="hat_rack"),
    SimSkill("handover_cap", HandoverCap, success.handover_cap, human=takes("cap"), reach="hat_rack"),
)
"""This module's skills: expert, success check, the human's part, what the stand-in reaches for."""

