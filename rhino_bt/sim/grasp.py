"""The grasp constraint: a named weld that holds an object in a closed hand (a stand-in for friction).

The Inspire fingers of the model are weak position servos (1 Nm) on primitive geometry, and
holding a can or a plate by friction alone slips in MuJoCo. So grasping is a **grasp
constraint**, named as such and engaged only by physical conditions:

- At world build, :func:`add_grasp_welds` adds one *inactive* weld equality
  ``grasp_<holder>_<object>`` per (hand, graspable object) pair: the robot's hands
  (``L_hand_base_link``, ``R_hand_base_link``) and, when the world has a human, its hands
  (``human_left_hand``, ``human_right_hand``, mocap bodies).
- :class:`GraspConstraints` (``world.grasp``; :meth:`GraspConstraints.update` runs after every
  physics step from :meth:`rhino_bt.sim.world.World.step`):

  * a **robot** weld engages when that hand's fingers are commanded closed past
    :data:`CLOSE_CMD` and have closed past :data:`CLOSE_MEAS` (measured), *and* a geom of
    that hand touches one of the object's geoms (a MuJoCo contact): the palm, the thumb, or a
    finger commanded curled past :data:`FINGER_CURLED_CMD` (an extended finger, such as the
    index and middle of a V-sign, pushes what it touches and holds nothing). The weld's relative pose
    is the one at that moment, so the object does not move when it engages. It releases when
    the fingers are commanded open below :data:`OPEN_CMD`, and does not take hold again of
    what it let go of before its palm has moved :data:`LET_GO_M` away from where it let go.
    ``world.held_by`` follows. On an
    object a human holds it engages only while the ``LeaderHuman`` holds it out (its
    ``offering``: a handing gesture's object); a robot hand that closes on anything else the
    human holds (a handshake with the hand that carries the book) takes nothing.
  * a **human** hand takes an object the robot holds (one the robot did not take from a
    human) while the robot holds it out (``world.offering``: the hand-over experts' wait for
    the take) or during a taking disturbance (:data:`TAKING_ACTS`), when the human's palm
    comes within :data:`HUMAN_TAKE_M` of it (the human's geoms have no contacts, so distance
    stands in for touch) and that hand is free (the ``LeaderHuman``'s ``busy_hands``: not
    carrying anything, no prop such as the cheers bottle, no touching disturbance such as
    ``touch_plate`` under way, not the hand reaching in during a ``hand_near`` event); or
    when the ``LeaderHuman`` attaches it (a ``take_can`` / ``snatch_sponge``
    disturbance). Then ``held_by`` names the human hand and the robot's weld is released at
    once (the two never fight over the object); that robot hand engages on the object again
    only after it has opened. While the ``LeaderHuman``'s ``attach`` stand-in carries an
    object, no human weld holds it. The human lets go of an object (its weld, or the
    ``LeaderHuman.attach`` stand-in when a ``human`` is set) once a robot hand has held it for
    :data:`HANDOVER_RELEASE_S`: the giver lets go when the taker has it.

Nothing here sets an object's pose: welds move objects through the constraint solver only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

if TYPE_CHECKING:
    from rhino_bt.sim.world import World

GRASPABLE = ("can", "plate", "sponge", "tissue", "cap", "book", "stamp")
"""Objects a hand can grasp (those of the world that exist get welds)."""
ROBOT_HANDS = {"robot_left": "L_hand_base_link", "robot_right": "R_hand_base_link"}
"""Robot holder -> the hand body its welds attach to."""
HUMAN_HANDS = {"human_left": "human_left_hand", "human_right": "human_right_hand"}
"""Human holder -> the human's hand body (mocap)."""
CLOSE_CMD = 0.5
"""Mean commanded angle of the four fingers (rad) above which a hand is closing."""
CLOSE_MEAS = 0.2
"""Mean measured angle of the four fingers (rad) above which they have closed on something."""
OPEN_CMD = 0.3
"""Mean commanded finger angle (rad) below which a hand opens and releases."""
FINGER_CURLED_CMD = 0.2
"""A finger commanded below this angle (rad) is extended: its contacts grasp nothing."""
HUMAN_TAKE_M = 0.08
"""A human palm this close to an object the robot holds takes it (m)."""
HANDOVER_RELEASE_S = 0.3
"""The human lets go this long after a robot hand engaged on the object it holds (s)."""

LET_GO_M = 0.05
"""A robot hand does not take hold again of what it let go of until its palm has been this far
from where it let go (m). The stand-in grasp engages on a threshold of the commanded closure,
and the policy after a release starts from the measured fingers, still half closed as they
open: the idle after settle_cap closed on the cap it had just set on the rack and carried it
off."""

TAKING_ACTS = ("take_can", "snatch_sponge")
"""The human's disturbances that take an object (``rhino_bt.sim.human.TAKING_ACTS``); during
the others (``touch_plate``, ``cover_paper``) a human hand near a held object takes nothing."""
SIDES = ("left", "right")

_FINGERS = ("index_proximal_joint", "middle_proximal_joint", "ring_proximal_joint", "pinky_proximal_joint")


def _holding(human: Any) -> dict[str, str]:
    """What a ``LeaderHuman``'s ``attach`` stand-in carries (object -> hand); {} without one."""
    held = getattr(human, "holding", None) if human is not None else None
    held = held() if callable(held) else held
    return dict(held) if held else {}


def _offering(human: Any) -> set[str] | None:
    """What a ``LeaderHuman`` holds out to the robot now; None without one (nobody to ask)."""
    if human is None or not hasattr(human, "offering"):
        return None
    return set(human.offering)


def _weld_name(holder: str, obj: str) -> str:
    return f"grasp_{holder}_{obj}"


def add_grasp_welds(spec: Any, objects: list[str]) -> None:
    """Add an inactive weld per (hand, graspable object) pair to a world's spec (before compile).

    Args:
        spec: the world's ``mujoco.MjSpec`` with the robot (and maybe the human) in it.
        objects: the world's object names; those in :data:`GRASPABLE` get welds.
    """
    bodies = {b.name for b in spec.bodies}
    hands = {h: b for h, b in {**ROBOT_HANDS, **HUMAN_HANDS}.items() if b in bodies}
    for holder, body in hands.items():
        for obj in objects:
            if obj not in GRASPABLE:
                continue
            eq = spec.add_equality()
            eq.name = _weld_name(holder, obj)
            eq.type = mujoco.mjtEq.mjEQ_WELD
            eq.objtype = mujoco.mjtObj.mjOBJ_BODY
            eq.name1 = body
            eq.name2 = obj
            eq.active = False


class GraspConstraints:
    """The world's grasp welds and the rules that engage and release them (module docstring).

    Args:
        world: the built world (with the welds of :func:`add_grasp_welds`).
    """

    def __init__(self, world: World) -> None:
        self.world = world
        self.human: Any = None
        """The ``LeaderHuman`` whose ``attach`` stand-in lets go at a hand-over (optional)."""
        m = world.model
        self.objects = [o for o in GRASPABLE if o in world.objects]
        self.eq: dict[tuple[str, str], int] = {}
        for holder in (*ROBOT_HANDS, *HUMAN_HANDS):
            for obj in self.objects:
                i = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, _weld_name(holder, obj)))
                if i >= 0:
                    self.eq[holder, obj] = i
        self.hand_body = {h: int(m.body(b).id) for h, b in ROBOT_HANDS.items()}
        self.human_body = {
            h: int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b))
            for h, b in HUMAN_HANDS.items()
            if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) >= 0
        }
        # geom -> robot hand index (0 left, 1 right) or -1; geom -> object index or -1;
        # geom -> finger index (of _FINGERS) or -1 (the palm, the thumb, not a hand)
        self._geom_hand = np.full(m.ngeom, -1, dtype=int)
        self._geom_finger = np.full(m.ngeom, -1, dtype=int)
        self._geom_obj = np.full(m.ngeom, -1, dtype=int)
        for k, holder in enumerate(ROBOT_HANDS):
            root = self.hand_body[holder]
            for g in range(m.ngeom):
                b = int(m.geom_bodyid[g])
                while b > 0 and b != root:
                    b = int(m.body_parentid[b])
                if b == root:
                    self._geom_hand[g] = k
                    body = m.body(int(m.geom_bodyid[g])).name
                    for i, finger in enumerate(_FINGERS):
                        if body.startswith(f"{'LR'[k]}_{finger.split('_')[0]}_"):
                            self._geom_finger[g] = i
        for k, obj in enumerate(self.objects):
            bid = world.objects[obj].body_id
            self._geom_obj[np.asarray(m.geom_bodyid) == bid] = k
        self._finger_ctrl = {
            h: np.array([int(m.actuator(f"{p}_{f}").id) for f in _FINGERS])
            for h, p in (("robot_left", "L"), ("robot_right", "R"))
        }
        self._finger_qpos = {
            h: np.array([int(m.jnt_qposadr[m.joint(f"{p}_{f}").id]) for f in _FINGERS])
            for h, p in (("robot_left", "L"), ("robot_right", "R"))
        }
        self.engaged: dict[str, str] = {}
        """holder -> object whose weld is active."""
        self._engaged_at: dict[str, float] = {}
        self._from_human: dict[str, str] = {}
        """robot holder -> the object it engaged while a human held it (a hand-over to the robot)."""
        self._robbed: dict[str, str] = {}
        self._let_go: dict[str, tuple[str, np.ndarray]] = {}
        """robot holder -> the object a human took from it (not engaged again until the hand opens)."""
        self._human_palm_sites = {
            h: (
                int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{h}_wrist")),
                int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{h}_middle_tip")),
            )
            for h in HUMAN_HANDS
        }

    # ------------------------------------------------------------------ queries

    def closure(self, holder: str) -> tuple[float, float]:
        """(commanded, measured) mean angle of a robot hand's four fingers (rad)."""
        d = self.world.data
        return float(np.mean(d.ctrl[self._finger_ctrl[holder]])), float(np.mean(d.qpos[self._finger_qpos[holder]]))

    def touching(self, holder: str, obj: str) -> bool:
        """Whether the robot hand ``holder`` is in contact with ``obj`` with its palm, its thumb
        or a curled finger (one commanded past :data:`FINGER_CURLED_CMD`)."""
        d = self.world.data
        n = d.ncon
        if n == 0 or obj not in self.objects:
            return False
        g = d.contact.geom[:n]
        k = list(ROBOT_HANDS).index(holder)
        o = self.objects.index(obj)
        h1, h2 = self._geom_hand[g[:, 0]], self._geom_hand[g[:, 1]]
        o1, o2 = self._geom_obj[g[:, 0]], self._geom_obj[g[:, 1]]
        hit = ((h1 == k) & (o2 == o)) | ((h2 == k) & (o1 == o))
        hit &= d.contact.dist[:n] <= 1e-3
        if not np.any(hit):
            return False
        extended = np.append(d.ctrl[self._finger_ctrl[holder]] < FINGER_CURLED_CMD, False)  # [-1]: no finger
        finger = np.where(h1 == k, self._geom_finger[g[:, 0]], self._geom_finger[g[:, 1]])
        return bool(np.any(hit & ~extended[finger]))

    def human_palm(self, holder: str) -> np.ndarray | None:
        """World point of a human hand's palm (between wrist and middle fingertip), or None."""
        a, b = self._human_palm_sites[holder]
        if a < 0 or b < 0:
            return None
        x = self.world.data.site_xpos
        p: np.ndarray = 0.5 * (x[a] + x[b])
        return p

    # ------------------------------------------------------------------ welds

    def _body_of(self, holder: str) -> int:
        return self.hand_body[holder] if holder in self.hand_body else self.human_body[holder]

    def engage(self, holder: str, obj: str) -> None:
        """Activate the weld ``holder``-``obj`` at the current relative pose (nothing moves)."""
        m, d = self.world.model, self.world.data
        i = self.eq[holder, obj]
        b1, b2 = self._body_of(holder), self.world.objects[obj].body_id
        r1 = d.xmat[b1].reshape(3, 3)
        rel = r1.T @ (d.xpos[b2] - d.xpos[b1])
        q1inv = np.zeros(4)
        mujoco.mju_negQuat(q1inv, d.xquat[b1])
        relq = np.zeros(4)
        mujoco.mju_mulQuat(relq, q1inv, d.xquat[b2])
        m.eq_data[i, 0:3] = 0.0
        m.eq_data[i, 3:6] = rel
        m.eq_data[i, 6:10] = relq
        m.eq_data[i, 10] = 1.0
        d.eq_active[i] = 1
        self.engaged[holder] = obj
        self._engaged_at[holder] = float(d.time)
        self.world.hold(obj, holder)

    def release(self, holder: str) -> None:
        """Deactivate ``holder``'s weld; ``held_by`` is cleared if it named this holder."""
        obj = self.engaged.pop(holder, None)
        self._engaged_at.pop(holder, None)
        self._from_human.pop(holder, None)
        if obj is None:
            return
        if holder in ROBOT_HANDS:
            self._let_go[holder] = (obj, self.world.palm_pos(holder.removeprefix("robot_")))
        self.world.data.eq_active[self.eq[holder, obj]] = 0
        if self.world.held_by.get(obj) == holder:
            other = [h for h, o in self.engaged.items() if o == obj]
            self.world.hold(obj, other[0] if other else None)

    def reset(self) -> None:
        """All welds off (the world's reset)."""
        for i in self.eq.values():
            self.world.data.eq_active[i] = 0
        self.engaged.clear()
        self._engaged_at.clear()
        self._from_human.clear()
        self._robbed.clear()
        self._let_go.clear()

    def holding(self, holder: str) -> str | None:
        """The object ``holder``'s weld holds, or None."""
        return self.engaged.get(holder)

    # ------------------------------------------------------------------ rules

    def update(self) -> None:
        """Apply the engage / release rules once (after a physics step)."""
        t = float(self.world.data.time)
        for holder in ROBOT_HANDS:
            cmd, meas = self.closure(holder)
            held = self.engaged.get(holder)
            if cmd < OPEN_CMD:
                self._robbed.pop(holder, None)
            if held is not None:
                if cmd < OPEN_CMD:
                    self.release(holder)
                continue
            let_go = self._let_go.get(holder)
            palm = self.world.palm_pos(holder.removeprefix("robot_")) if let_go is not None else None
            if let_go is not None and palm is not None and np.linalg.norm(palm - let_go[1]) > LET_GO_M:
                self._let_go.pop(holder)
                let_go = None
            if cmd > CLOSE_CMD and meas > CLOSE_MEAS:
                for obj in self.objects:
                    if any(o == obj for h, o in self.engaged.items() if h in ROBOT_HANDS):
                        continue
                    if self._robbed.get(holder) == obj or (let_go is not None and let_go[0] == obj):
                        continue
                    if self.touching(holder, obj):
                        from_human = self.world.held_by_human(obj) or obj in _holding(self.human)
                        offered = _offering(self.human)
                        if from_human and offered is not None and obj not in offered:
                            continue  # the human does not let go of what it does not give
                        self.engage(holder, obj)
                        if from_human:
                            self._from_human[holder] = obj
                        break
        # hand-over robot -> human: the LeaderHuman's stand-in took it, or a free human palm
        # is at an object a robot hand holds; the robot's weld lets go at once
        human = self.human
        attached = _holding(human)
        busy: set[str] = set(getattr(human, "busy_hands", ()) or ()) if human is not None else set()
        act = getattr(human, "disturbing", None) if human is not None else None
        if act is not None and act not in TAKING_ACTS:
            busy = set(SIDES)  # a touching act (touch_plate, cover_paper) takes nothing
        for rholder in ROBOT_HANDS:
            given = self.engaged.get(rholder)
            if given is None or self._from_human.get(rholder) == given:
                continue
            taker: str | None = None
            if given in attached:
                taker = f"human_{attached[given]}"
            elif (self.world.offering(given) or act in TAKING_ACTS) and not self.world.held_by_human(given):
                for hholder in self.human_body:
                    if (hholder, given) not in self.eq or hholder in self.engaged:
                        continue
                    if hholder.removeprefix("human_") in busy:
                        continue
                    palm = self.human_palm(hholder)
                    if palm is not None and np.linalg.norm(palm - self.world.object_pos(given)) <= HUMAN_TAKE_M:
                        self.engage(hholder, given)
                        taker = hholder
                        break
            if taker is not None:
                self.release(rholder)
                self._robbed[rholder] = given
                self.world.hold(given, taker)
        # the LeaderHuman's stand-in carries an object: no human weld holds it as well
        for hholder in list(self.human_body):
            carried = self.engaged.get(hholder)
            if carried is not None and carried in attached:
                self.release(hholder)
                self.world.hold(carried, f"human_{attached[carried]}")
        # hand-over human -> robot: the human lets go once the robot has held it a while
        for rholder in ROBOT_HANDS:
            taken = self.engaged.get(rholder)
            if taken is None or t - self._engaged_at.get(rholder, t) < HANDOVER_RELEASE_S:
                continue
            for hholder in list(self.human_body):
                if self.engaged.get(hholder) == taken and self._engaged_at.get(hholder, t) < self._engaged_at[rholder]:
                    self.release(hholder)
                    self.world.hold(taken, rholder)
            if human is not None and taken in _holding(human):
                human.release(taken)
                self.world.hold(taken, rholder)
