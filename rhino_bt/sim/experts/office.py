"""Scripted experts for the office scenario's cap, book, lamp skills.

Each expert is a :class:`~rhino_bt.sim.experts.base.ScriptedExpert` registered in
:data:`EXPERTS`; skills not registered here run the reach stand-in until their expert works.

- ``toggle_lamp``: the left hand, index finger out and the other fingers closed, puts the
  index fingertip over the lamp's push button, pointing down and forward, and presses
  slowly until the lamp toggles (the button's 8 mm travel, toggling past 5 mm), then lifts.
  The palm site is far from the fingertip, so the reach solves for the fingertip (a point of
  the ``L_index_intermediate`` link) and the finger's direction together: a fist over the
  button meets the lamp's base and pole before the button goes down.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from rhino_bt.sim.experts.base import _IK_SEEDS, HAND_OPEN, Phase, ScriptedExpert

_UP = np.array([0.0, 0.0, 1.0])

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

    Gauss-Newton with a numerical Jacobian (the arm's five joints, clamped to their ranges)
    from ``q`` and, when that stalls, from the base class's seed poses; the best fit wins, and
    among near-equal fits the one nearest ``q``.

    Returns:
        (joints, squared residual).
    """
    sl = expert.profile.arm_group(side).slice
    lower, upper = expert.profile.lower[sl], expert.profile.upper[sl]
    axis = local / np.linalg.norm(local)
    kin = expert.kinematics

    def resid(qq: np.ndarray) -> np.ndarray:
        t = kin.link_frames(qq)[frame]
        p = t[:3, :3] @ local + t[:3, 3] + expert.pelvis
        if direction is None:
            return np.asarray(p - point)
        return np.concatenate([p - point, weight * (t[:3, :3] @ axis - direction)])

    def solve(q0: np.ndarray) -> tuple[np.ndarray, float]:
        out = q0.copy()
        r = resid(out)
        best, best_cost = out.copy(), float(r @ r)
        eps = 1e-4
        for _ in range(iterations):
            jac = np.zeros((r.size, 5))
            for i in range(5):
                dq = out.copy()
                dq[sl.start + i] += eps
                jac[:, i] = (resid(dq) - r) / eps
            step = -np.linalg.solve(jac.T @ jac + 1e-4 * np.eye(5), jac.T @ r)
            out[sl] = np.clip(out[sl] + np.clip(step, -0.3, 0.3), lower, upper)
            r = resid(out)
            cost = float(r @ r)
            if cost < best_cost:
                best, best_cost = out.copy(), cost
            if cost < 1e-7:
                break
        return best, best_cost

    best, cost = solve(q)
    if cost <= _FIT_OK:
        return best, cost
    sign = np.ones(5) if side == "left" else np.array([1.0, -1.0, -1.0, 1.0, -1.0])
    cands = [(cost, best)]
    for seed in _IK_SEEDS:
        q0 = q.copy()
        q0[sl] = seed * sign
        cands.append(solve(q0)[::-1])
    low = min(c for c, _ in cands)
    ok = max(low * 1.5, _FIT_OK)
    near = [(float(np.linalg.norm(qq[sl] - q[sl])), i) for i, (c, qq) in enumerate(cands) if c <= ok]
    c, qq = cands[min(near)[1]]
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
        top = self.obj("lamp_switch") + _UP * BUTTON_TOP
        q = self.look(self.hand(self.q(), "left", HAND_POINT), top)
        for phase in self.raise_phases(q, ("left",)):
            q = phase.target
            yield phase
        press = self.tip_reach(q, top - _UP * 0.012)
        over = self.tip_reach(press, top + _UP * 0.06)
        yield Phase("over", over, min_s=0.8)
        yield Phase("press", press, min_s=1.2, speed=0.06, until=lambda: self.world.lamp_on != lamp0, early=True)
        up = self.tip_reach(self.q(), top + _UP * 0.08)
        yield Phase("up", self.hand(up, "left", HAND_OPEN), min_s=0.6, until=self.success, wait_s=0.5)


EXPERTS: dict[str, type[ScriptedExpert]] = {"toggle_lamp": ToggleLamp}
"""Skill -> its expert, for the skills of this module whose expert works."""

PREREQUISITES: dict[str, tuple[str, ...]] = {}
"""Skill -> the forward skills an episode runs (in the physics) before it can start."""
