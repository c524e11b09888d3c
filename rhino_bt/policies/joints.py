"""The joints a skill's learned policy reads and drives.

A learned manipulation policy sees and moves what the paper's policies do: the skill's arm(s),
its hand(s) and the head, whose camera it looks through. A single-arm skill has 2 + 5 + 6 = 13
joints, a two-arm one 24; every other joint holds where it is while the skill runs. The
training data (:mod:`rhino_bt.learn.skill_frames`) and the policy in the tree
(:mod:`rhino_bt.policies.act.policy`) take their joints from here, so the two cannot disagree.
"""

from __future__ import annotations

from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import Arm, Skill


def skill_joints(profile: RobotProfile, skill: Skill) -> tuple[str, ...]:
    """The joints a skill's policy reads and drives, in the profile's order.

    Args:
        profile: the robot profile.
        skill: the skill (its ``arm``).

    Returns:
        The joint names: its arm(s) and hand(s), then the head.

    Raises:
        ValueError: for a skill that moves no arm.
    """
    sides = {Arm.LEFT: ("left",), Arm.RIGHT: ("right",), Arm.DUAL: ("left", "right")}.get(skill.arm)
    if sides is None:
        raise ValueError(f"skill {skill.name!r} moves no arm (arm: {skill.arm.value}): it has no ACT policy")
    groups = [f"{side}_arm" for side in sides] + [f"{side}_hand" for side in sides] + ["head"]
    index = sorted(k for g in groups for k in range(profile.groups[g].start, profile.groups[g].stop))
    return tuple(profile.joint_names[k] for k in index)
