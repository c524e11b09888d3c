"""Forward kinematics of the H1 upper body with pinocchio, from the same MJCF MuJoCo runs.

One model, two engines: :class:`H1Kinematics` loads ``models/h1/h1_upper.xml`` (written by
:mod:`rhino_bt.robots.h1_model`) with ``pin.buildModelFromMJCF``, so the safety supervisor's
key points and the simulator's bodies come from one description (a test checks that both
engines agree on every link frame).

Inputs are the profile's joint vector (:data:`rhino_bt.robots.h1.JOINT_NAMES` order: arms 2x5,
hands 2x6, head 2). Pinocchio's configuration has the Inspire hands' mimic joints as well
(MuJoCo couples them with equality constraints; pinocchio's MJCF reader does not), so the map
sets each mimic joint from its source joint and multiplier.

Outputs are in the pelvis frame (the robot base frame of :mod:`rhino_bt.backends.base`).

:meth:`H1Kinematics.key_points` is the hot path (every tick, in the safety supervisor): one
fancy-indexing copy into a preallocated configuration, one ``forwardKinematics`` (joint
placements only: all 14 key points are joint origins or fixed combinations of them), and a
constant 14 x 8 matrix product.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from rhino_bt.robots import h1
from rhino_bt.robots.h1_model import MIMICS, MODEL_PATH

_ORIGINS = ("shoulder_pitch_joint", "shoulder_yaw_joint", "elbow_joint", "hand_joint")
"""The joint origins the seven key points per arm are made of."""

_WEIGHTS_ONE_ARM = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],  # shoulder pitch
        [0.0, 1.0, 0.0, 0.0],  # shoulder yaw
        [0.0, 0.0, 1.0, 0.0],  # elbow
        [0.0, 0.0, 0.0, 1.0],  # wrist
        [0.0, 0.5, 0.5, 0.0],  # midpoint shoulder yaw - elbow
        [0.0, 0.0, 0.5, 0.5],  # midpoint elbow - wrist
        [0.0, 0.0, 2.0 / 3.0, 1.0 / 3.0],  # one third of the way from elbow to wrist
    ]
)


class H1Kinematics:
    """Pinocchio forward kinematics of the H1 upper body.

    Args:
        model_path: the MJCF file (default: the repository's ``models/h1/h1_upper.xml``).

    Raises:
        ValueError: when the model lacks a joint of the profile or a mimic joint.
    """

    def __init__(self, model_path: Path = MODEL_PATH) -> None:
        self.model = pin.buildModelFromMJCF(str(model_path))
        self.data = self.model.createData()
        names = list(self.model.names)
        index = {name: i for i, name in enumerate(h1.JOINT_NAMES)}
        mimic = {m.joint: m for m in MIMICS}
        src = np.zeros(self.model.nq, dtype=np.intp)
        gain = np.zeros(self.model.nq)
        for jid in range(1, self.model.njoints):
            name = names[jid]
            qi = self.model.idx_qs[jid]
            if self.model.nqs[jid] != 1:
                raise ValueError(f"joint {name!r} is not a 1-DoF joint")
            if name in index:
                src[qi], gain[qi] = index[name], 1.0
            elif name in mimic:
                src[qi], gain[qi] = index[mimic[name].source], mimic[name].multiplier
            else:
                raise ValueError(f"joint {name!r} of the model is neither in the profile nor a mimic joint")
        missing = set(h1.JOINT_NAMES) - set(names)
        if missing:
            raise ValueError(f"the model lacks the profile joints {sorted(missing)}")
        self._src = src
        self._gain = gain
        self._q = pin.neutral(self.model)
        self._origin_ids = [names.index(f"{side}_{j}") for side in ("left", "right") for j in _ORIGINS]
        # numpy views of the joint origins inside pinocchio's data, which forwardKinematics
        # updates in place: reading them is 1 µs, fetching them by index each tick 8-13 µs
        self._origin_views = [self.data.oMi[i].translation for i in self._origin_ids]
        weights = np.zeros((14, 8))
        weights[:7, :4] = _WEIGHTS_ONE_ARM
        weights[7:, 4:] = _WEIGHTS_ONE_ARM
        self._weights = weights
        self.frame_names: tuple[str, ...] = tuple(
            f.name for f in self.model.frames if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
        )
        """Names of the bodies and sites whose frames :meth:`link_frames` returns."""
        self._frame_ids = [self.model.getFrameId(n) for n in self.frame_names]
        # pinocchio's MJCF reader may or may not keep the root body's placement in the world:
        # express everything relative to the (fixed) pelvis either way.
        pin.forwardKinematics(self.model, self.data, self._q)
        pin.updateFramePlacements(self.model, self.data)
        base = self.data.oMf[self.model.getFrameId("pelvis")]
        self._base_inv = base.inverse()
        self._base_rot_t = np.array(base.rotation).T.copy()
        self._base_pos = np.array(base.translation).copy()
        self._base_identity = bool(np.allclose(base.homogeneous, np.eye(4), atol=0.0))

    def pin_q(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration for a profile joint vector (mimic joints from their coupling).

        Args:
            q: joint positions in :data:`rhino_bt.robots.h1.JOINT_NAMES` order.

        Returns:
            The pinocchio configuration (a fresh array).
        """
        out: np.ndarray = np.asarray(q, dtype=float)[self._src] * self._gain
        return out

    def link_frames(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """The pose of every body and site.

        Args:
            q: joint positions in :data:`rhino_bt.robots.h1.JOINT_NAMES` order.

        Returns:
            Name -> 4 x 4 homogeneous transform in the pelvis frame.
        """
        pin.forwardKinematics(self.model, self.data, self.pin_q(q))
        pin.updateFramePlacements(self.model, self.data)
        return {
            name: (self._base_inv * self.data.oMf[fid]).homogeneous
            for name, fid in zip(self.frame_names, self._frame_ids, strict=True)
        }

    def key_points(self, q: np.ndarray) -> np.ndarray:
        """The 14 safety key points of docs/safety.md (:data:`rhino_bt.robots.h1.KEY_POINT_NAMES`).

        Args:
            q: joint positions in :data:`rhino_bt.robots.h1.JOINT_NAMES` order.

        Returns:
            (14, 3) positions in the pelvis frame, left arm first.
        """
        qp = self._q
        np.multiply(q[self._src], self._gain, out=qp)
        pin.forwardKinematics(self.model, self.data, qp)
        origins = np.array(self._origin_views)
        points: np.ndarray = self._weights @ origins
        if not self._base_identity:
            points = (points - self._base_pos) @ self._base_rot_t.T
        return points

    __call__ = key_points
