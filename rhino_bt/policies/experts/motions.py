"""Scripted experts of the interactive motions: they react to the simulated human.

RHINO's motions (wave, shake hands, take a photo, thumbs up, spread hands, cheers) have no goal
in the world: they answer the human, and end when the human stops (the skill leaf ends them;
their progress is None). These experts stand in for the paper's diffusion model and give the
demonstrations it is trained on:

- ``shake_hands``: the right hand goes to the human's extended hand *where it is*: every tick a
  damped-least-squares IK (:func:`rhino_bt.policies.sim_standin.solve_reach`) toward the palm centre of
  the human hand nearest the robot (mean of its wrist and middle fingertip), held back along the
  line from the robot's shoulder so that the robot's wrist (its last safety key point) stays
  :data:`SHAKE_CLEAR_M` from every point of the human's hands: the safety supervisor stays on
  during a handshake (paper: its aid matters most in close-contact skills) and never pauses it,
  while the robot's fingers, which reach 0.15-0.2 m beyond the wrist and are no key points,
  close around the human's fingers as the hands meet.
- ``wave``: the right hand up beside the head, swinging sideways in the human's rhythm: the
  human's waving wrist (the one that moves most) over the last second is fitted by a sinusoid
  (frequency grid 0.6-3 Hz, least squares), and the robot's oscillator runs at that frequency,
  phase-locked loosely (a gain of 0.15 per tick) to the human's phase.
- ``cheers``: the can hand reaches toward the human's bottle (the prop in the human's right
  hand) and stops a few centimetres short, so the two clink; the fingers keep the can.
- ``take_photo`` (a V-sign beside the face), ``thumb_up`` (both forearms forward, thumbs up,
  a small pump), ``spread_hands`` (both arms out, palms up): poses in joint space with a small
  motion, the head following the human's head.

Every command is the previous one moved toward the wanted pose through a first-order filter
(time constant :data:`SMOOTH_S`) and clipped to :data:`SPEED_MARGIN` times the profile's joint
speed limits and to the joint ranges. The head looks at the human (hand, bottle or head).

The experts read the human from the simulation (the sites of :mod:`rhino_bt.sim.human`) when
given the :class:`~rhino_bt.sim.human.LeaderHuman`, else from the observation's hand points.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterator

import mujoco
import numpy as np

from rhino_bt.policies.base import Policy, PolicyInput, PolicyOutput
from rhino_bt.policies.experts.base import (
    HELD_LEVEL,
    Phase,
    ScriptedExpert,
    TableClearance,
    carried_centre,
    carry_reach,
)
from rhino_bt.policies.sim_skills import SimSkill, register_all
from rhino_bt.robots.h1 import ARM_MIRROR, KEY_POINT_NAMES
from rhino_bt.robots.ik import look_at, solve_reach
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import DEFAULT_RATE_HZ, Skill
from rhino_bt.signals import Observation
from rhino_bt.sim import success
from rhino_bt.sim.layout import TABLE_TOP
from rhino_bt.sim.perception import HAND_POINT_SITES
from rhino_bt.sim.world import World

SMOOTH_S = 0.15
"""Time constant of the command filter (s)."""

SPEED_MARGIN = 0.9
"""Commands move at most this fraction of the profile's joint speed limits."""

WAVE_WINDOW_S = 1.0
"""How much of the human's wrist history the wave's rhythm estimate uses (s)."""

WAVE_FREQS = np.arange(0.6, 3.0001, 0.02)
"""The frequencies (Hz) the wave's sinusoid fit tries."""

WAVE_LOCK = 0.15
"""Per-tick gain pulling the robot's wave phase toward the human's."""

WAVE_DEFAULT_HZ = 1.5
"""The robot's wave frequency before the human's rhythm is known."""

CLEAR_M = 0.15
"""A reaching palm first rises (to the ready pose) to this far above the table top (m)."""

IK_RETRY_M = 0.02
"""A warm-started IK solution farther than this from its target (m) tries the seed poses too."""

_IK_SEEDS = (
    np.array([-0.6, 0.3, 0.0, -0.3, 0.0]),
    np.array([-0.8, 0.2, 0.0, 1.2, 0.0]),
    np.array([-0.5, 0.3, 0.3, 0.6, 0.0]),
    np.array([-0.3, 0.1, 0.0, 0.2, 0.0]),
    np.array([-1.0, 0.0, 0.0, 0.5, 0.0]),
)
"""Left-arm seed poses of the multi-seed IK (mirrored for the right arm)."""

SHAKE_CLEAR_M = 0.13
"""The handshake keeps the robot's wrist key point this far from every human hand point (m): the
scenarios' safety ``threshold_m`` (0.10) with room for the human's shaking and the arm's lag."""

SHAKE_PASSES = 3
"""Corrections of the handshake's hold-back per tick (the IK's wrist is checked after each)."""

CHEERS_CARRY_REACH_M = 0.45
"""With the can in hand, cheers holds the palm at most this far from the shoulder (m): an arm
stretched further to the bottle has no turn left to keep the can upright."""
CHEERS_SHORT_M = 0.06
"""The can hand stops this far short of the bottle (toward the robot)."""

# arm poses for the left arm (mirrored for the right): shoulder pitch, roll, yaw, elbow, wrist roll
_WAVE_ARM = np.array([-0.3, 1.3, 0.0, -1.0, 1.2])
_PHOTO_ARM = np.array([-0.5, 1.0, 0.3, -0.8, 0.6])
_THUMB_ARM = np.array([-0.6, 0.3, 0.0, -0.3, 1.5])
_SPREAD_ARM = np.array([-0.4, 0.8, 0.0, 0.0, -1.4])
_REACH_ARM = np.array([-0.6, 0.3, 0.0, -0.3, 0.0])
_READY_ARM = np.array([0.9, 0.2, 0.0, -0.6, 0.0])
# hands: thumb yaw, thumb pitch, index, middle, ring, pinky
_OPEN = np.array([0.1, 0.0, 0.05, 0.05, 0.05, 0.05])
_SPREAD = np.zeros(6)
_V_SIGN = np.array([1.0, 0.5, 0.0, 0.0, 1.6, 1.6])
_THUMB_UP = np.array([0.0, 0.0, 1.6, 1.6, 1.6, 1.6])
_GRIP = np.array([0.6, 0.3, 0.8, 0.8, 0.8, 0.8])

_RIGHT_SHOULDER = KEY_POINT_NAMES.index("right_kp_shoulder_pitch")
_RIGHT_WRIST = KEY_POINT_NAMES.index("right_kp_wrist")

_DEFAULT_LOOK = np.array([1.0, 0.0, 0.45])
"""Where the head looks without a human (pelvis frame): across the table at face height."""


def arm_pose(side: str, left_pose: np.ndarray) -> np.ndarray:
    """A left-arm pose for ``side`` (mirrored for the right arm)."""
    out: np.ndarray = left_pose * ARM_MIRROR if side == "right" else left_pose.copy()
    return out


class HumanView:
    """Where the human's hands, head and bottle are, in the robot's pelvis frame.

    Args:
        world: the simulated world (for the pelvis and the human's sites).
        human: the leader human, or None: then the observation's hand points are used.
    """

    def __init__(self, world: World, human: object | None) -> None:
        self.world = world
        m = world.model
        self.pelvis = np.asarray(world.data.xpos[m.body("pelvis").id], dtype=float).copy()
        self.live = human is not None and mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "human_head") >= 0
        self._sites = [m.site(name).id for name in HAND_POINT_SITES] if self.live else []
        self._head = m.site("human_head").id if self.live else -1
        self._bottle = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "human_bottle") if self.live else -1

    def hand_points(self, observation: Observation) -> np.ndarray | None:
        """10 x 3: left hand (wrist, thumb, index, middle, pinky tips), then right; None if unseen."""
        if self.live:
            pts: np.ndarray = self.world.data.site_xpos[self._sites] - self.pelvis
            return pts
        if observation.human is None:
            return None
        return np.asarray(observation.human.hand_points, dtype=float)

    def head(self) -> np.ndarray | None:
        """The human head's centre, or None without a live human."""
        if not self.live:
            return None
        out: np.ndarray = self.world.data.site_xpos[self._head] - self.pelvis
        return out

    def bottle(self, points: np.ndarray | None) -> np.ndarray | None:
        """The human's bottle (its geom's centre), else the right hand's centre."""
        if self._bottle >= 0:
            out: np.ndarray = self.world.data.geom_xpos[self._bottle] - self.pelvis
            return out
        if points is None:
            return None
        centre: np.ndarray = points[5:].mean(axis=0)
        return centre


def palm_centre(points: np.ndarray, hand: int) -> np.ndarray:
    """The centre of one human hand's palm: the mean of its wrist and middle fingertip."""
    out: np.ndarray = 0.5 * (points[5 * hand] + points[5 * hand + 3])
    return out


def estimate_rhythm(times: np.ndarray, signal: np.ndarray) -> tuple[float, float, float]:
    """Fit ``a sin(2 pi f t) + b cos(2 pi f t) + c`` over a frequency grid.

    Args:
        times: sample times (s).
        signal: the samples.

    Returns:
        (frequency Hz, phase at the last sample (rad), amplitude) of the best fit.
    """
    best = (WAVE_DEFAULT_HZ, 0.0, 0.0)
    best_res = math.inf
    t = times - times[-1]
    y = signal - signal.mean()
    for f in WAVE_FREQS:
        w = 2 * math.pi * f
        a = np.stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)], axis=1)
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        res = float(np.sum((a @ coef - y) ** 2))
        if res < best_res:
            best_res = res
            # a sin(wt) + b cos(wt) = A sin(wt + phi); at t = 0 (the last sample) the phase is phi
            best = (float(f), float(math.atan2(coef[1], coef[0])), float(math.hypot(coef[0], coef[1])))
    return best


class MotionExpert:
    """The scripted expert of one motion skill (see the module docstring).

    Args:
        skill: the motion's name (one of :data:`MOTIONS`).
        world: the simulated world.
        kinematics: the robot's pinocchio model.
        profile: the robot profile.
        human: the leader human, or None.
        carrier: an expert on the same world whose carrying solve (``carry_reach``) keeps what a
            moving hand holds upright (cheers with the can); None: the palm alone is solved.

    Raises:
        KeyError: for a skill that is not a motion.
    """

    def __init__(
        self,
        skill: str,
        world: World,
        kinematics: H1Kinematics,
        profile: RobotProfile,
        human: object | None = None,
        carrier: ScriptedExpert | None = None,
    ) -> None:
        if skill not in _WANTED:
            raise KeyError(f"no motion expert for {skill!r}; motions: {', '.join(MOTIONS)}")
        wanted = _WANTED[skill]
        self.skill = skill
        self.world = world
        self.kinematics = kinematics
        self.profile = profile
        self.view = HumanView(world, human)
        self._table_z = TABLE_TOP - float(self.view.pelvis[2])
        self._wanted: Callable[[np.ndarray | None, float, float], np.ndarray] = (
            lambda points, tau, dt: wanted(self, points, tau, dt)
        )
        self._q = profile.idle_pose({})
        self._start = self._q.copy()
        self._smooth = self._q.copy()
        self._offset = np.zeros_like(self._q)
        self._t0 = 0.0
        self._t_last: float | None = None
        self._history: deque[tuple[float, float, float, float, float]] = deque()
        self._ready = False
        self._phase = 0.0
        self._freq = WAVE_DEFAULT_HZ
        self.human_freq: float | None = None
        """The wave's latest estimate of the human's frequency (Hz), for logs and tests."""
        self.carrier = carrier

    # ------------------------------------------------------------------ protocol

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """The motion starts from ``start_pose`` (the hands keep it unless the motion moves them)."""
        self._q = np.asarray(start_pose, dtype=float).copy()
        self._start = self._q.copy()
        self._smooth = self._q.copy()
        self._offset = np.zeros_like(self._q)
        self._t0 = observation.t
        self._t_last = None
        self._history.clear()
        self._ready = False
        self._phase = 0.0
        self._freq = WAVE_DEFAULT_HZ
        self.human_freq = None

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """Smoothed, speed-limited targets toward the motion's pose; progress None."""
        t = inputs.observation.t
        # the first step has no previous one: it takes a tick of the default rate
        dt = 1.0 / DEFAULT_RATE_HZ if self._t_last is None else float(np.clip(t - self._t_last, 1e-3, 0.1))
        self._t_last = t
        points = self.view.hand_points(inputs.observation)
        self._offset = np.zeros_like(self._q)
        wanted = self._wanted(points, t - self._t0, dt)
        alpha = 1.0 - math.exp(-dt / SMOOTH_S)
        self._smooth = self._smooth + alpha * (wanted - self._smooth)
        limit = SPEED_MARGIN * self.profile.velocity * dt
        move = np.clip(self._smooth + self._offset - self._q, -limit, limit)
        self._q = self.profile.clamp(self._q + move)
        return PolicyOutput(q=self._q.copy(), progress=None, phase=self.skill)

    # ------------------------------------------------------------------ helpers

    def _base(self) -> np.ndarray:
        out: np.ndarray = np.array(self._start, dtype=float)
        return out

    def _set_arm(self, q: np.ndarray, side: str, left_pose: np.ndarray) -> None:
        q[self.profile.arm_group(side).slice] = arm_pose(side, left_pose)

    def _set_hand(self, q: np.ndarray, side: str, hand: np.ndarray) -> None:
        q[self.profile.groups[f"{side}_hand"].slice] = hand

    def _look(self, q: np.ndarray, target: np.ndarray | None) -> np.ndarray:
        return look_at(self.profile, q, _DEFAULT_LOOK if target is None else target)

    def _solve(self, q: np.ndarray, side: str, target: np.ndarray, iterations: int) -> np.ndarray:
        """:func:`~rhino_bt.robots.ik.solve_reach` from ``q``; from the :data:`_IK_SEEDS` too when
        that stalls more than :data:`IK_RETRY_M` away (the closest wins; a seed must beat ``q``'s
        solution by :data:`IK_RETRY_M`, so that the arm does not hop between near-equal solutions)."""
        return solve_reach(self.kinematics, self.profile, q, side, target, iterations=iterations, seeds=_IK_SEEDS,
                           retry_m=IK_RETRY_M, margin_m=IK_RETRY_M, seed_iterations=2 * iterations)

    def _reach(self, q: np.ndarray, side: str, target: np.ndarray) -> np.ndarray:
        """``q`` with the ``side`` arm solved toward ``target``, warm-started from the command.

        While the palm is still low (below the table top + :data:`CLEAR_M`), the arm first
        goes to a ready pose in joint space (upper arm back, forearm up: the palm rises in
        front of the chest, behind the table's edge, so that the fingers and forearm do not
        catch under it; from there to any reach over the table the palm stays above it); then
        the IK follows the target, warm-started from the last command, with a multi-seed retry
        when it stalls.
        """
        palm = self.world.palm_pos(side) - self.view.pelvis
        if not self._ready and palm[2] < self._table_z + CLEAR_M:
            self._set_arm(q, side, _READY_ARM)
            return q
        self._ready = True
        target = np.array(target, dtype=float)
        target[2] = max(float(target[2]), self._table_z + CLEAR_M)
        seed = q.copy()
        arm = self.profile.arm_group(side).slice
        seed[arm] = self._q[arm]
        return self._solve(seed, side, target, 25)

    # ------------------------------------------------------------------ motions

    def _shake_hands(self, points: np.ndarray | None, tau: float, dt: float) -> np.ndarray:
        q = self._base()
        self._set_arm(q, "right", _REACH_ARM)
        if points is None:
            return self._look(q, None)
        hand = int(np.argmin([points[0, 0], points[5, 0]]))
        centre = palm_centre(points, hand)
        shoulder = self.kinematics.key_points(q)[_RIGHT_SHOULDER]
        away = shoulder - centre
        away /= max(float(np.linalg.norm(away)), 1e-6)
        back = 0.0
        start = q
        for _ in range(SHAKE_PASSES):  # hold the palm target back until the wrist clears the hand
            q = self._reach(start.copy(), "right", centre + back * away)
            wrist = self.kinematics.key_points(q)[_RIGHT_WRIST]
            short = SHAKE_CLEAR_M - float(np.min(np.linalg.norm(points - wrist, axis=1)))
            if short <= 0.0:
                break
            back += short
        # the fingers close as the palm comes to its held-back target, around the human's fingers
        gap = float(np.linalg.norm(self.world.palm_pos("right") - self.view.pelvis - (centre + back * away)))
        grip = float(np.clip((0.10 - gap) / 0.07, 0.0, 1.0))
        self._set_hand(q, "right", _OPEN + grip * (_GRIP - _OPEN))
        return self._look(q, centre)

    def _wave(self, points: np.ndarray | None, tau: float, dt: float) -> np.ndarray:
        q = self._base()
        self._set_arm(q, "right", _WAVE_ARM)
        self._set_hand(q, "right", _OPEN)
        t = tau
        if points is not None:
            w = points[[0, 5]]
            self._history.append((t, float(w[0, 0]), float(w[0, 1]), float(w[1, 0]), float(w[1, 1])))
        while self._history and self._history[0][0] < t - WAVE_WINDOW_S:
            self._history.popleft()
        human_phase: float | None = None
        if len(self._history) >= 12:
            h = np.array(self._history)
            lateral = h[:, [2, 4]]
            hand = int(np.argmax(lateral.std(axis=0)))
            freq, phase, amp = estimate_rhythm(h[:, 0], lateral[:, hand])
            if amp > 0.01:
                self._freq, human_phase, self.human_freq = freq, phase, freq
        self._phase += 2 * math.pi * self._freq * dt
        if human_phase is not None:
            # the robot's hand moves with the human's, like a mirror (both toward world +y
            # together); the right arm's roll out (s > 0) moves the palm to -y: half a turn apart
            err = math.atan2(
                math.sin(human_phase + math.pi - self._phase), math.cos(human_phase + math.pi - self._phase)
            )
            self._phase += WAVE_LOCK * err
        envelope = min(1.0, tau / 0.6)
        s = envelope * math.sin(self._phase)
        arm = self.profile.arm_group("right").slice
        self._offset[arm] = arm_pose("right", np.array([0.0, 0.3 * s, 0.0, 0.2 * s, 0.0]))
        return self._look(q, self.view.head())

    def _cheers(self, points: np.ndarray | None, tau: float, dt: float) -> np.ndarray:
        q = self._base()
        self._set_arm(q, "right", _REACH_ARM)
        bottle = self.view.bottle(points)
        if bottle is None:
            return self._look(q, None)
        target = bottle.copy()
        target[0] -= CHEERS_SHORT_M
        held = self.world.grasp.holding("robot_right") if self.world.grasp is not None else None
        if held is not None and self.carrier is not None and self._ready:
            # the held can raised to the bottle upright: the palm's turn is free in a
            # position-only solve, and the can came to the bottle lying on its side
            seed = q.copy()
            arm = self.profile.arm_group("right").slice
            seed[arm] = self._q[arm]
            shoulder = self.kinematics.key_points(seed)[_RIGHT_SHOULDER]
            reach = target - shoulder
            far = float(np.linalg.norm(reach))
            if far > CHEERS_CARRY_REACH_M:  # a stretched arm has no turn left to keep the can up
                target = shoulder + reach * (CHEERS_CARRY_REACH_M / far)
            palm = self.kinematics.link_frames(seed)["right_palm"][:3, 3]
            offset = carried_centre(self.carrier, seed, "right", held) - self.view.pelvis - palm
            goal = target + offset + self.view.pelvis
            goal[2] = max(float(goal[2]), self._table_z + CLEAR_M + float(self.view.pelvis[2]))
            q = carry_reach(self.carrier, seed, "right", held, goal, level=HELD_LEVEL, iterations=20)
        else:
            q = self._reach(q, "right", target)
        return self._look(q, bottle)

    def _take_photo(self, points: np.ndarray | None, tau: float, dt: float) -> np.ndarray:
        q = self._base()
        self._set_arm(q, "right", _PHOTO_ARM)
        self._set_hand(q, "right", _V_SIGN)
        return self._look(q, self.view.head())

    def _thumb_up(self, points: np.ndarray | None, tau: float, dt: float) -> np.ndarray:
        q = self._base()
        pump = 0.12 * min(1.0, tau / 0.6) * math.sin(2 * math.pi * 1.0 * tau)
        for side in ("left", "right"):
            self._set_arm(q, side, _THUMB_ARM + np.array([0.0, 0.0, 0.0, pump, 0.0]))
            self._set_hand(q, side, _THUMB_UP)
        return self._look(q, self.view.head())

    def _spread_hands(self, points: np.ndarray | None, tau: float, dt: float) -> np.ndarray:
        q = self._base()
        sway = 0.08 * min(1.0, tau / 0.6) * math.sin(2 * math.pi * 0.7 * tau)
        for side in ("left", "right"):
            self._set_arm(q, side, _SPREAD_ARM + np.array([0.0, sway, 0.0, 0.0, 0.0]))
            self._set_hand(q, side, _SPREAD)
        return self._look(q, self.view.head())


_WANTED: dict[str, Callable[[MotionExpert, np.ndarray | None, float, float], np.ndarray]] = {
    "wave": MotionExpert._wave,
    "shake_hands": MotionExpert._shake_hands,
    "take_photo": MotionExpert._take_photo,
    "thumb_up": MotionExpert._thumb_up,
    "spread_hands": MotionExpert._spread_hands,
    "cheers": MotionExpert._cheers,
}
"""Each motion -> the joint targets it wants at ``tau`` s into the motion (the human's hand points seen)."""

MOTIONS: tuple[str, ...] = tuple(_WANTED)
"""The motion skills these experts perform."""


def motion_expert(
    skill: str, world: World, kinematics: H1Kinematics, profile: RobotProfile, human: object | None = None
) -> Policy:
    """The scripted expert of a motion skill (wave, shake_hands, take_photo, thumb_up, spread_hands, cheers).

    Args:
        skill: the motion skill's name.
        world: the simulated world.
        kinematics: the robot's pinocchio model.
        profile: the robot profile.
        human: the leader human (its sites are read), or None (the observation's hand points).

    Returns:
        The policy (:class:`ClearedMotion`: the hands off the table first); its progress is
        always None (the human ends a motion).

    Raises:
        KeyError: for a skill that is not a motion.
    """
    clearance = motion_clearance(skill, world, kinematics, profile, human)
    return ClearedMotion(MotionExpert(skill, world, kinematics, profile, human, carrier=clearance), clearance)


def motion_clearance(
    skill: str, world: World, kinematics: H1Kinematics, profile: RobotProfile, human: object | None = None
) -> TableClearance:
    """The moves that take the hands off the table before the motion ``skill`` (:class:`ClearedMotion`).

    Args:
        skill: the motion skill's name (which arms it raises: :data:`MOTION_ARMS`).
        world: the simulated world.
        kinematics: the robot's pinocchio model.
        profile: the robot profile.
        human: the leader human, or None.

    Returns:
        The clearing moves, to run until they are :attr:`~TableClearance.finished`.
    """
    return _MotionClearance(world, kinematics, profile, skill, human)


MOTION_ARMS: dict[str, tuple[str, ...]] = {
    "wave": ("right",),
    "shake_hands": ("right",),
    "take_photo": ("left", "right"),
    "thumb_up": ("right",),
    "spread_hands": ("left", "right"),
    "cheers": ("right",),
}
"""The arms each motion moves."""


class _MotionClearance(TableClearance):
    """Before a motion: hands over the table up and back; then the motion's hanging hands raised
    behind the table's edge (``raise_phases``), since the motion would swing them up from the
    hanging pose straight through the front of the table."""

    tuck_raised = False  # the motion raises the arms anyway

    def plan(self) -> Iterator[Phase]:
        q = self.q()
        for phase in self.clear_phases():
            q = phase.target
            yield phase
        yield from self.raise_phases(q, MOTION_ARMS.get(self.skill_name, ("left", "right")))


class ClearedMotion:
    """A motion that first takes the hands off the table.

    - On reset, the :class:`~rhino_bt.policies.experts.base.TableClearance` moves start from the
      start pose: a hand over the table (a motion may follow a skill, or interrupt it) goes up
      and back; the motion itself would swing it straight to its pose, through what stands
      beside it (a cap on its rack, a tissue box).
    - When they are done, the motion starts from the last command; its progress is None, as
      the motion's.
    - The motion is any policy: the expert's, or in the simulation the motion diffusion model's
      (its demonstrations start from the arms at rest, behind the table's edge, as the
      clearing moves leave them).

    Args:
        motion: the motion's policy.
        clearance: the clearing moves (:func:`motion_clearance`).
    """

    def __init__(self, motion: Policy, clearance: TableClearance) -> None:
        self.motion = motion
        self.clearance = clearance
        self._skill: Skill
        self._cleared = False

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """Start the clearing moves from ``start_pose``."""
        self._skill = skill
        self._cleared = False
        self.clearance.reset(skill, observation, start_pose)

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """The clearing moves, then the motion."""
        if not self._cleared:
            out = self.clearance.step(inputs)
            if not self.clearance.finished:
                return out
            self._cleared = True
            self.motion.reset(self._skill, inputs.observation, out.q)
        return self.motion.step(inputs)


def _expert(
    world: World, kinematics: H1Kinematics, profile: RobotProfile, skill_name: str, human: object | None = None
) -> Policy:
    return motion_expert(skill_name, world, kinematics, profile, human)


SKILLS = register_all(
    *(SimSkill(name, _expert, success.cheers if name == "cheers" else success.motion, motion=True) for name in MOTIONS)
)
"""The motions: each mirrors the human's gesture; success is disturbing nothing (cheers: the can still held)."""
