"""Stand-in policies: the timed policy of ``--dry``, idling, and the return to a saved pose.

These are *stand-ins*, named as such: they let any scenario run with no models and no physics.

- :class:`TimedStandInPolicy` -- progress is ``elapsed / nominal_s`` (1.0 when ``nominal_s``
  has elapsed) unless the script forces another outcome: ``timeout`` never passes 0.5, and
  ``failed`` raises :class:`PolicyFailure` half-way. The arm moves out and back along a smooth
  bump so that the commanded pose changes as a real skill's would.
- :class:`IdlePolicy` -- holds the idle pose that fits what the hands hold (rule 9).
- :class:`ReturnToStartPolicy` -- drives from where the skill was interrupted back to the pose
  saved at its start, at the profile's speed limits; progress is the fraction of the way done.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from rhino_bt.policies.base import Policy, PolicyFailure, PolicyInput, PolicyOutput, ReturnPolicy
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import Arm, OutcomeEvent, Skill, SkillResult
from rhino_bt.signals import Observation

_REACH = np.array([-0.6, 0.25, 0.0, -0.9, 0.3])


class ForcedOutcomes:
    """The ``outcome`` events of a script: the next run of a skill ends as forced.

    Args:
        events: the script's outcome events.
    """

    def __init__(self, events: Iterable[OutcomeEvent]) -> None:
        self._pending = sorted(events, key=lambda e: e.t)

    def take(self, skill: str, t: float) -> SkillResult | None:
        """The forced result for a run of ``skill`` starting at ``t``, consumed; else None."""
        for i, event in enumerate(self._pending):
            if event.skill == skill and event.t <= t + 1e-9:
                del self._pending[i]
                return event.result
        return None


class TimedStandInPolicy:
    """The timed stand-in of ``--dry``: progress reaches 1.0 when ``nominal_s`` has elapsed.

    Args:
        profile: the robot profile.
        outcomes: forced outcomes from the script, or None.
    """

    def __init__(self, profile: RobotProfile, outcomes: ForcedOutcomes | None = None) -> None:
        self.profile = profile
        self.outcomes = outcomes
        self._skill: Skill | None = None
        self._start = np.zeros(profile.n_joints)
        self._forced: SkillResult | None = None
        self._offset = np.zeros(profile.n_joints)

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """Start a run: note the start pose and any forced outcome."""
        self._skill = skill
        self._start = start_pose.copy()
        self._forced = self.outcomes.take(skill.name, observation.t) if self.outcomes else None
        self._offset = np.zeros(self.profile.n_joints)
        sides = {Arm.LEFT: ("left",), Arm.RIGHT: ("right",), Arm.DUAL: ("left", "right")}
        for side in sides.get(skill.arm, ()):
            reach = _REACH if side == "left" else _REACH * np.array([1, -1, -1, 1, -1])
            self._offset[self.profile.arm_group(side).slice] = reach

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """Targets along the out-and-back bump; progress by the clock."""
        assert self._skill is not None, "step() before reset()"
        progress = min(1.0, inputs.elapsed_s / self._skill.nominal_s)
        if self._forced is SkillResult.TIMEOUT:
            progress = min(progress, 0.5)
        elif self._forced is SkillResult.FAILED and progress >= 0.5:
            raise PolicyFailure(f"stand-in failure forced by the script for '{self._skill.name}'")
        bump = float(np.sin(np.pi * progress))
        q = self.profile.clamp(self._start + bump * self._offset)
        return PolicyOutput(q, progress)


class IdlePolicy:
    """Holds the idle pose that fits what the hands hold; no progress (idle never ends)."""

    def __init__(self, profile: RobotProfile) -> None:
        self.profile = profile

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """Nothing to prepare."""

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """The idle pose for the current occupancy."""
        return PolicyOutput(self.profile.idle_pose(inputs.occupancy), None)


class ReturnToStartPolicy:
    """Drives back to the pose saved when the interrupted skill started.

    The saved pose is the leaf's start pose of the forward run, handed over as ``goal``
    before ``reset``. Joints move together, at the slowest joint's speed-limited pace.

    Args:
        profile: the robot profile (its speed limits set the pace).
        speed_fraction: the share of the speed limits used (a gentle return).
        tolerance: how close (rad, every joint) the measured pose must come to count as there.
    """

    def __init__(self, profile: RobotProfile, speed_fraction: float = 0.25, tolerance: float = 1e-3) -> None:
        self.profile = profile
        self.speed_fraction = speed_fraction
        self.tolerance = tolerance
        self.goal: np.ndarray | None = None
        self._from = np.zeros(profile.n_joints)
        self._duration = 0.0

    def set_goal(self, pose: np.ndarray | None) -> None:
        """Return to ``pose`` (the interrupted skill's start pose; None: stay where reset finds the arm)."""
        self.goal = None if pose is None else np.asarray(pose, dtype=float).copy()

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """Start from the measured pose towards ``goal``."""
        self._from = start_pose.copy()
        goal = self.goal if self.goal is not None else start_pose
        span = np.abs(goal - self._from) / (self.profile.velocity * self.speed_fraction)
        self._duration = float(span.max()) if span.size else 0.0

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """A straight line in joint space; progress is the share of the way the *measured*
        pose has come, so the return ends when the arm is there, not when it was told to be."""
        goal = self.goal if self.goal is not None else self._from
        s = 1.0 if self._duration <= 0.0 else min(1.0, inputs.elapsed_s / self._duration)
        span = float(np.abs(goal - self._from).max()) if goal.size else 0.0
        left = float(np.abs(goal - inputs.observation.robot.q).max()) if goal.size else 0.0
        reached = 1.0 if span <= self.tolerance else max(0.0, 1.0 - left / span)
        if left <= self.tolerance:
            reached = 1.0
        return PolicyOutput(self._from + s * (goal - self._from), min(s, reached))


class DryPolicies:
    """The policy factory of ``--dry``: every skill runs the timed stand-in.

    Args:
        profile: the robot profile.
        outcomes: the script's forced outcomes.
    """

    def __init__(self, profile: RobotProfile, outcomes: ForcedOutcomes | None = None) -> None:
        self.profile = profile
        self.outcomes = outcomes

    def policy_for(self, skill: Skill) -> Policy:
        """Idle for the idle skill, the timed stand-in for everything else."""
        if skill.kind.value == "idle":
            return IdlePolicy(self.profile)
        return TimedStandInPolicy(self.profile, self.outcomes)

    def return_policy(self, skill: Skill) -> ReturnPolicy:
        """The return to the saved start pose."""
        return ReturnToStartPolicy(self.profile)
