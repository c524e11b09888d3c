"""The command filter: the last word on every command, between the tree and the backend.

Every tick, :class:`~rhino_bt.runtime.loop.TickLoop` passes the tree's command through one
:class:`CommandFilter` just before ``backend.write``, so ``--dry``, ``--sim`` and the real robot
get the same treatment, whatever policy produced the command:

- A hold (``Command.hold``: the safety pause, a policy fault, an overrun) passes through
  unchanged. It is the measured pose; limiting it would make it move.
- Non-finite targets (NaN, inf) or a vector of the wrong length are rejected: the command
  becomes a hold of the measured pose and the rejection is counted (the skill leaf has already
  failed the skill whose policy produced them; see :mod:`rhino_bt.nodes.skill`).
- Any other command: the targets are clipped to the joint ranges; the command moves toward
  them no faster than the speed limits, and speeds up by no more than the acceleration limits
  per tick. Slowing down is never limited: stopping is always allowed (as the hold does), and a
  limited stop would overshoot a target that stops, so the command never goes past a target.
  A command that moves within the limits passes exactly as it came.
- The first command of a run, and the first after every hold, starts from the measured pose
  at rest, and the profile's speed ramp (:class:`~rhino_bt.robots.profile.VelocityRamp`: for
  the H1's arms 1 -> 6 rad/s over 3 s, as RHINO's released code does) starts again there, so a
  robot never jumps to a far target at start-up or when it resumes after a pause.

The limits come from the robot profile (:mod:`rhino_bt.robots.profile`, :mod:`rhino_bt.robots.h1`).
"""

from __future__ import annotations

import logging
from enum import Enum

import numpy as np

from rhino_bt.robots.profile import RobotProfile
from rhino_bt.signals import Command

log = logging.getLogger(__name__)


class FilterAction(str, Enum):
    """What the filter did to one command (the tick log's ``filter`` field)."""

    PASSED = "passed"
    """Unchanged: within every limit, or a hold."""
    LIMITED = "limited"
    """Clipped to a joint range, or slowed by a speed, acceleration or ramp limit."""
    REJECTED = "rejected"
    """Non-finite or malformed: replaced by a hold of the measured pose."""


class CommandFilter:
    """Joint-range clamp, speed, acceleration and ramp limits, non-finite rejection.

    Args:
        profile: the robot profile with the limits.
        period_s: the tick period (the time one command lasts).
    """

    def __init__(self, profile: RobotProfile, period_s: float) -> None:
        self.profile = profile
        self.period_s = period_s
        self._ramp_mask = profile.group_mask(profile.ramp.groups) if profile.ramp is not None else None
        self._q: np.ndarray | None = None
        self._v = np.zeros(profile.n_joints)
        self._last_good: np.ndarray | None = None
        self._start_t = 0.0
        self.action = FilterAction.PASSED
        """What the last :meth:`apply` did."""
        self.rejections = 0
        """Commands rejected so far."""
        self.limited = 0
        """Commands limited so far."""

    def velocity_limit(self, since_start_s: float) -> np.ndarray:
        """Each joint's speed limit ``since_start_s`` after the (re)start: the ramp on its groups.

        Args:
            since_start_s: seconds since the first command of the run or after the last hold.

        Returns:
            The limits (rad/s), one per joint.
        """
        profile = self.profile
        limit = (profile.velocity if profile.command_velocity is None else profile.command_velocity).astype(float)
        ramp = profile.ramp
        if ramp is not None and self._ramp_mask is not None:
            limit[self._ramp_mask] = np.minimum(limit[self._ramp_mask], ramp.limit(since_start_s))
        return limit

    def apply(self, command: Command, measured: np.ndarray, t: float) -> Command:
        """Filter this tick's command.

        Args:
            command: the tree's command.
            measured: the joint positions read this tick.
            t: the tick's time (s).

        Returns:
            The command to write: the same object for a hold or an untouched command.
        """
        target = np.asarray(command.q, dtype=float)
        well_formed = target.shape == (self.profile.n_joints,) and bool(np.all(np.isfinite(target)))
        if command.hold:
            self._restart()
            self.action = FilterAction.PASSED
            if well_formed:
                self._last_good = target
                return command
            return self._reject(command, measured, "a hold with non-finite targets")
        if not well_formed:
            self._restart()
            return self._reject(command, measured, "non-finite or malformed targets")
        clamped = np.clip(target, self.profile.lower, self.profile.upper)
        out_of_range = not np.array_equal(clamped, target)
        target = clamped
        if self._q is None:
            if not np.all(np.isfinite(measured)):
                return self._reject(command, measured, "no finite measured pose to start from")
            self._q = np.asarray(measured, dtype=float).copy()
            self._v = np.zeros(self.profile.n_joints)
            self._start_t = t
        q_new, limited = self._step(target, t)
        self._last_good = q_new
        if limited or out_of_range:
            self.limited += 1
            self.action = FilterAction.LIMITED
            return Command(q_new, hold=False, source=command.source)
        self.action = FilterAction.PASSED
        return command if np.array_equal(q_new, command.q) else Command(q_new, hold=False, source=command.source)

    def _step(self, target: np.ndarray, t: float) -> tuple[np.ndarray, bool]:
        assert self._q is not None
        dt = self.period_s
        q, v_prev = self._q, self._v
        wanted = (target - q) / dt  # the speed that reaches the target this tick
        vlim = self.velocity_limit(t - self._start_t)
        v = np.clip(wanted, -vlim, vlim)
        accel = self.profile.acceleration
        if accel is not None:
            # speeding up is limited, slowing down never is (stopping is always allowed, and a
            # limited stop would overshoot a target that stops)
            same_way = np.sign(v) * np.sign(v_prev) > 0
            cap = np.where(same_way, np.abs(v_prev), 0.0) + accel * dt
            v = np.sign(v) * np.minimum(np.abs(v), cap)
        exact = v == wanted
        q_new = q + v * dt
        q_new[exact] = target[exact]  # no limit touched it: the target itself, bit for bit
        q_new = np.clip(q_new, self.profile.lower, self.profile.upper)
        self._v = (q_new - q) / dt
        self._q = q_new
        return q_new, not bool(np.all(exact))

    def _restart(self) -> None:
        self._q = None
        self._v = np.zeros(self.profile.n_joints)

    def _reject(self, command: Command, measured: np.ndarray, why: str) -> Command:
        self.rejections += 1
        self.action = FilterAction.REJECTED
        self._restart()
        hold = np.asarray(measured, dtype=float)
        if not np.all(np.isfinite(hold)):
            hold = self._last_good if self._last_good is not None else np.clip(
                np.nan_to_num(hold), self.profile.lower, self.profile.upper
            )
        log.warning("command from %r rejected (%s): holding the measured pose", command.source or "?", why)
        return Command(hold.copy(), hold=True, source=command.source)
