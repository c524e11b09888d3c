"""Inverse kinematics of the robot's arms and head on its pinocchio model.

- :func:`solve_reach`: the arm's five joints that bring a palm to a point (damped least
  squares on the palm position, joint ranges respected at every iteration).
- :func:`look_at`: the head's yaw and pitch toward a point.

Targets are in the pelvis frame, joint vectors in the profile's order.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.robots.profile import RobotProfile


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
