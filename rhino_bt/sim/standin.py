"""The ``--sim`` stand-in policy: reach toward the skill's object and back, in joint space.

Until the scripted experts exist, every manipulation skill in the simulation runs this
*stand-in* (named as such in logs and docs): it does not grasp or place anything.

- On start, the arm(s) of the skill solve a small inverse-kinematics problem (damped least
  squares on pinocchio's model of the same MJCF) for a hand position just above the skill's
  object, and the head turns to look at it.
- The arm moves from its start pose to that reach pose and back along a smooth bump, in joint
  space, within the speed limits of the profile.
- Progress is the clock's, as for ``--dry``: ``elapsed / nominal_s`` (a forced ``timeout``
  never passes 0.5, a forced ``failed`` raises half-way), so a script gives the same skill
  sequence in ``--sim`` as in ``--dry``.

:data:`REACH_TARGETS` says which object each skill of the two scenarios reaches for.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rhino_bt.backends.base import Observation
from rhino_bt.policies.base import Policy, ReturnPolicy
from rhino_bt.policies.standin import ForcedOutcomes, IdlePolicy, ReturnToStartPolicy, TimedStandInPolicy
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import Arm, Skill, SkillKind
from rhino_bt.sim.world import World

REACH_TARGETS: dict[str, str] = {
    # dining
    "pick_can": "can",
    "place_can": "table",
    "get_plate_from_human": "human",
    "place_plate_to_stack": "plate_stack",
    "pick_plate_from_table": "plate",
    "handover_plate": "human",
    "pick_sponge": "sponge",
    "brush_with_sponge": "plate",
    "place_sponge": "table",
    "pick_tissue": "tissue_box",
    # office
    "settle_cap": "hat_rack",
    "handover_cap": "hat_rack",
    "pick_book": "book",
    "pick_stamp": "stamp",
    "stamp_paper": "paper",
    "place_stamp": "table",
    "toggle_lamp": "lamp_switch",
}
"""Skill -> what its hand reaches toward: an object's name, ``table`` (a free spot on the
table in front of the arm) or ``human`` (over the table edge toward the person)."""

_HOVER_M = 0.10
_TABLE_SPOT = {"left": np.array([0.42, 0.22, 0.0]), "right": np.array([0.42, -0.22, 0.0])}
_HUMAN_SPOT = np.array([0.62, 0.0, 0.25])


def solve_reach(
    kinematics: H1Kinematics,
    profile: RobotProfile,
    q: np.ndarray,
    side: str,
    target: np.ndarray,
    *,
    iterations: int = 60,
) -> np.ndarray:
    """Arm joints that bring the ``side`` palm near ``target`` (pelvis frame), from ``q``.

    Damped least squares on the palm position, the arm's five joints only, clamped to their
    ranges every iteration; the closest pose found is returned when the target is out of reach.

    Args:
        kinematics: the robot's pinocchio model.
        profile: the robot profile (joint order and ranges).
        q: the starting joint vector (profile order).
        side: ``left`` or ``right``.
        target: the palm position wanted, pelvis frame.
        iterations: the solver's iteration budget.

    Returns:
        A copy of ``q`` with the arm's joints changed.
    """
    model, data = kinematics.model, kinematics.data
    arm = list(range(*profile.arm_group(side).slice.indices(profile.n_joints)))
    arm_v = [model.idx_vs[model.getJointId(profile.joint_names[i])] for i in arm]
    palm = model.getFrameId(f"{side}_palm")
    pelvis = model.getFrameId("pelvis")
    pin.forwardKinematics(model, data, kinematics.pin_q(q))
    pin.updateFramePlacement(model, data, pelvis)
    goal = data.oMf[pelvis].act(np.asarray(target, dtype=float))
    lower, upper = profile.lower[arm], profile.upper[arm]
    out: np.ndarray = np.asarray(q, dtype=float).copy()
    best: np.ndarray = out.copy()
    best_err = np.inf
    damping = 1e-2
    for _ in range(iterations):
        qp = kinematics.pin_q(out)
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacement(model, data, palm)
        err = goal - data.oMf[palm].translation
        norm = float(np.linalg.norm(err))
        if norm < best_err:
            best, best_err = out.copy(), norm
        if norm < 5e-3:
            break
        jac = pin.computeFrameJacobian(model, data, qp, palm, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3, arm_v]
        step = jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(3), err)
        out[arm] = np.clip(out[arm] + step, lower, upper)
    return best


def look_at(profile: RobotProfile, q: np.ndarray, target: np.ndarray, head_height: float = 0.65) -> np.ndarray:
    """``q`` with the head's yaw and pitch turned toward ``target`` (pelvis frame)."""
    head = profile.groups["head"].slice
    offset = np.asarray(target, dtype=float) - np.array([0.1, 0.0, head_height])
    yaw = float(np.arctan2(offset[1], offset[0]))
    pitch = float(np.arctan2(-offset[2], np.hypot(offset[0], offset[1])))
    out: np.ndarray = q.copy()
    out[head] = np.clip([yaw, pitch], profile.lower[head], profile.upper[head])
    return out


class ReachStandInPolicy(TimedStandInPolicy):
    """Reach toward the skill's object and back (see the module docstring); a stand-in.

    The timed stand-in of ``--dry`` with a planned reach: its clock, forced outcomes and
    out-and-back bump, toward the IK pose of the skill's object instead of a fixed offset.

    Args:
        world: the simulated world (object positions).
        kinematics: the robot's pinocchio model.
        profile: the robot profile.
        outcomes: the script's forced outcomes, as in ``--dry``.
    """

    def __init__(
        self, world: World, kinematics: H1Kinematics, profile: RobotProfile, outcomes: ForcedOutcomes | None
    ) -> None:
        super().__init__(profile, outcomes)
        self.world = world
        self.kinematics = kinematics

    def target_point(self, skill: Skill, side: str) -> np.ndarray:
        """Where the ``side`` hand reaches for ``skill``, in the pelvis frame."""
        pelvis: np.ndarray = np.asarray(self.world.data.xpos[self.world.model.body("pelvis").id])
        name = REACH_TARGETS.get(skill.name, "table")
        if name == "human":
            human: np.ndarray = _HUMAN_SPOT.copy()
            return human
        if name == "table" or name not in self.world.objects:
            top = self.world.object_pos("table")[2] - pelvis[2] + self.world.objects["table"].half_size[2]
            spot: np.ndarray = _TABLE_SPOT[side].copy()
            spot[2] = top + _HOVER_M
            return spot
        point: np.ndarray = self.world.object_pos(name) - pelvis
        point[2] += self.world.objects[name].half_size[2] + _HOVER_M
        return point

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """Plan the reach pose of this run: the bump's far end."""
        super().reset(skill, observation, start_pose)
        sides = {Arm.LEFT: ("left",), Arm.RIGHT: ("right",), Arm.DUAL: ("left", "right")}.get(skill.arm, ())
        reach = start_pose.copy()
        focus = np.array([0.5, 0.0, 0.0])
        for side in sides:
            point = self.target_point(skill, side)
            reach = solve_reach(self.kinematics, self.profile, reach, side, point)
            focus = point
        self._offset = look_at(self.profile, reach, focus) - start_pose


class SimStandInPolicies:
    """The policy factory of ``--sim`` until the experts exist: every policy a stand-in.

    Manipulations reach for their object (:class:`ReachStandInPolicy`), motions move the arm
    along the timed stand-in's bump, idle holds the idle pose, an interrupted skill returns to
    its start pose.

    Args:
        world: the simulated world.
        kinematics: the robot's pinocchio model.
        profile: the robot profile.
        outcomes: the script's forced outcomes.
    """

    def __init__(
        self, world: World, kinematics: H1Kinematics, profile: RobotProfile, outcomes: ForcedOutcomes | None = None
    ) -> None:
        self.world = world
        self.kinematics = kinematics
        self.profile = profile
        self.outcomes = outcomes

    def policy_for(self, skill: Skill) -> Policy:
        """The stand-in that runs ``skill``."""
        if skill.kind is SkillKind.IDLE:
            return IdlePolicy(self.profile)
        if skill.kind is SkillKind.MOTION:
            return TimedStandInPolicy(self.profile, self.outcomes)
        return ReachStandInPolicy(self.world, self.kinematics, self.profile, self.outcomes)

    def return_policy(self, skill: Skill) -> ReturnPolicy:
        """The return to the saved start pose."""
        return ReturnToStartPolicy(self.profile)
