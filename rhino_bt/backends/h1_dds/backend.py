"""The real H1 over Cyclone DDS: the Backend protocol on the unitree_go topics.

One tick (30 Hz, driven by the tick loop on the wall clock):

- ``read(t)``: the newest ``LowState_`` (arm motors 12-19 -> the profile's arm joints), the
  newest Inspire hand state (Inspire units -> radians), the newest perceived human from the
  perception adapter (:mod:`rhino_bt.backends.perception`; by default the project's
  ``rt/rhino/human_hands`` and ``rt/rhino/human_features`` topics, paired by stamp: the hand
  points and, when they came, that frame's features); the 14 safety key points by forward
  kinematics (pinocchio) of the measured joints, as in simulation.
- ``write(command)``: one ``LowCmd_`` on ``rt/lowcmd`` (arm targets with the profile's kp/kd
  and the arms' gravity torque as feed-forward, legs and torso locked at the pose measured at
  start, the CRC the robot checks) and one ``MotorCmds_`` on ``rt/inspire/cmd``.

What the protocol lacks, and what is done instead:

- The wrist roll (``*_hand_joint``) has no motor slot: it is held (``h1.DDS_WRIST``), reported
  at ``h1.WRIST_HOLD_RAD``, and a warning is printed once when a skill asks for another angle.
- The head servos are not on DDS: their targets are not sent and the head is reported where
  it was last commanded (a stand-in measurement).

What a real machine needs (the numbers are :class:`DdsSettings`):

- Refuse to start without a ``LowState_`` younger than ``fresh_s`` (0.5 s):
  :class:`RobotNotFound`.
- Ramp: for ``ramp_s`` after the first command, every target is blended (smoothstep) from the
  pose measured at start, so the first command never jumps.
- Watchdog: a thread in the backend sends a hold of the measured pose whenever no ``write()``
  came for ``watchdog_s`` (100 ms) -- a stalled tree never leaves the robot on a stale target;
  the next ``write()`` ramps again from the held pose.
- A lost robot: with no new ``LowState_`` for ``stale_hold_s`` the commands become holds; after
  ``stale_stop_s`` ``read()`` raises :class:`RobotLost` and the run stops.
- ``close()`` (also on Ctrl-C and errors): hold the measured pose for ``hold_s``, then release
  every commanded motor to damping (kp 0, tau 0) for ``release_s``; then nothing more is sent.
- ``dry_run=True``: connect and read only; ``write()`` and ``close()`` send nothing.

The tree's safety guard runs as in simulation: the backend only supplies its inputs.
"""

from __future__ import annotations

import sys
import threading
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from rhino_bt.backends.camera import CameraAdapter
from rhino_bt.backends.h1_dds.crc import lowcmd_crc
from rhino_bt.backends.h1_dds.dds import DdsNode, latest
from rhino_bt.backends.h1_dds.messages import (
    N_HAND,
    N_MOTORS,
    TOPIC_HAND_CMD,
    TOPIC_HAND_STATE,
    TOPIC_HUMAN,
    TOPIC_HUMAN_FEATURES,
    TOPIC_LOWCMD,
    TOPIC_LOWSTATE,
    LowCmd_,
    LowState_,
    MotorCmd_,
    MotorCmds_,
    MotorStates_,
)
from rhino_bt.backends.perception import DdsHumanPerception, HumanPerception, PerceivedHuman
from rhino_bt.errors import RhinoError
from rhino_bt.robots import h1
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.signals import NO_IMAGES, Command, HumanObservation, Observation, RobotState

RELEASE_SEND_HZ = 30.0
"""How often ``close`` sends the held pose before it releases the arms to damping."""
MODE_WEAK = 0x01
"""Motor mode of the ankles and arms."""
MODE_STRONG = 0x0A
"""Motor mode of the other motors."""


class RobotNotFound(RhinoError):
    """No fresh ``LowState_`` came when the backend connected (exit status 3)."""

    exit_code = 3


class RobotLost(RhinoError):
    """The ``LowState_`` stream stopped during a run (exit status 3)."""

    exit_code = 3


@dataclass(frozen=True)
class DdsSettings:
    """Where the robot is and how carefully it is driven.

    Args:
        domain: DDS domain (the real H1: 0; the simulator bridge: 1 by default).
        iface: the network interface the robot is on (``lo`` for the bridge).
        connect_s: how long to wait for the first ``LowState_``.
        fresh_s: a ``LowState_`` older than this at start refuses the start.
        ramp_s: the ramp from the measured pose at the first command.
        watchdog_s: no ``write()`` for this long -> the watchdog holds.
        stale_hold_s: no new ``LowState_`` for this long -> commands become holds.
        stale_stop_s: no new ``LowState_`` for this long -> :class:`RobotLost`.
        human_timeout_s: a perceived human (hand points) older than this counts as no human
            observation.
        hold_s: how long ``close()`` holds before releasing.
        release_s: how long ``close()`` sends the damping command.
        resume_ramp_s: the ramp after a watchdog hold.
        gravity_ff: send the arms' gravity torque (pinocchio, at the measured pose) as the
            feed-forward ``tau``, so kp only tracks; off: ``tau = 0`` and the arm sags.
    """

    domain: int = 0
    iface: str = "lo"
    connect_s: float = 3.0
    fresh_s: float = 0.5
    ramp_s: float = 2.0
    watchdog_s: float = 0.1
    stale_hold_s: float = 0.1
    stale_stop_s: float = 0.5
    human_timeout_s: float = 0.2
    hold_s: float = 0.3
    release_s: float = 0.2
    resume_ramp_s: float = 0.5
    gravity_ff: bool = True


@dataclass
class DdsCounters:
    """What happened on the wire during a run (printed and logged by ``run_h1``)."""

    lowcmd_sent: int = 0
    lowstate_taken: int = 0
    watchdog_holds: int = 0
    stale_holds: int = 0
    wrist_warned: bool = False
    human_seen: bool = False
    human_features_seen: bool = False
    hand_state_seen: bool = False
    notes: list[str] = field(default_factory=list)


def _smoothstep(x: float) -> float:
    x = min(1.0, max(0.0, x))
    return x * x * (3.0 - 2.0 * x)


class H1DdsBackend:
    """The H1 over DDS (see the module docstring).

    Args:
        profile: the robot profile (the H1's).
        settings: domain, interface and safety timings.
        kinematics: the H1's pinocchio model (key points, gravity); made when None.
        dry_run: read only, never send.
        camera: the head camera's adapter, whose views every reading carries (none by
            default; :mod:`rhino_bt.backends.camera`).
        perception: where the perceived human comes from (:mod:`rhino_bt.backends.perception`);
            by default the project's two human topics on this backend's participant
            (:class:`~rhino_bt.backends.perception.DdsHumanPerception`).
    """

    def __init__(
        self,
        profile: RobotProfile,
        settings: DdsSettings,
        kinematics: H1Kinematics | None = None,
        *,
        dry_run: bool = False,
        camera: CameraAdapter | None = None,
        perception: HumanPerception | None = None,
    ) -> None:
        self.profile = profile
        self.camera = camera
        self.settings = settings
        self.dry_run = dry_run
        if kinematics is None:
            kinematics = H1Kinematics()
        self.kinematics = kinematics
        model = kinematics.model
        self._arm_v = np.array([model.idx_vs[model.getJointId(n)] for n in h1.DDS_ARM_MOTORS])
        self._gravity_data = model.createData()  # its own: the watchdog thread sends too
        self.counters = DdsCounters()
        names = profile.joint_names
        self._arm_idx = np.array([names.index(n) for n in h1.DDS_ARM_MOTORS])
        self._arm_motor = np.array(list(h1.DDS_ARM_MOTORS.values()))
        self._hand_idx = np.array([names.index(n) for n in h1.INSPIRE_ORDER])
        self._wrist_idx = np.array([names.index(f"{s}_hand_joint") for s in ("left", "right")])
        self._head = profile.groups["head"].slice
        self._kp = h1.KP[self._arm_idx]
        self._kd = h1.KD[self._arm_idx]
        self._node = DdsNode(settings.domain, settings.iface)
        self._state_reader = self._node.reader(TOPIC_LOWSTATE, LowState_)
        self._hand_reader = self._node.reader(TOPIC_HAND_STATE, MotorStates_)
        self.perception: HumanPerception = DdsHumanPerception(self._node) if perception is None else perception
        self._cmd_writer = None if dry_run else self._node.writer(TOPIC_LOWCMD, LowCmd_)
        self._hand_writer = None if dry_run else self._node.writer(TOPIC_HAND_CMD, MotorCmds_)
        self._lock = threading.Lock()
        self._state: LowState_ | None = None
        self._state_at = -1.0
        self._human: PerceivedHuman | None = None
        self._q = profile.idle_pose({})
        self._q[self._wrist_idx] = h1.WRIST_HOLD_RAD
        self._locked_q = np.zeros(N_MOTORS)
        self._ramp_from: np.ndarray | None = None
        self._ramp_start = 0.0
        self._ramp_s = settings.ramp_s
        self._last_write = -1.0
        self._held_q: np.ndarray | None = None
        self._closed = False
        self._watchdog: threading.Thread | None = None

    # ------------------------------------------------------------------ receiving

    def _poll(self) -> None:
        """Take what arrived (newest of each topic); called with the lock held."""
        now = time.monotonic()
        state = latest(self._state_reader)
        if state is not None:
            self._state, self._state_at = state, now
            self.counters.lowstate_taken += 1
            self._q[self._arm_idx] = [state.motor_state[m].q for m in self._arm_motor]
        hands = latest(self._hand_reader)
        if hands is not None and len(hands.states) >= N_HAND:
            self._q[self._hand_idx] = h1.rad_from_inspire(np.array([s.q for s in hands.states[:N_HAND]]))
            self.counters.hand_state_seen = True
        human = self.perception.poll()
        if human is not None:
            self._human = human
            self.counters.human_seen = True
            if human.observation is not None and human.observation.features is not None:
                self.counters.human_features_seen = True

    def state_age(self) -> float:
        """Seconds since the last new ``LowState_`` was taken (inf before the first)."""
        return float("inf") if self._state_at < 0 else time.monotonic() - self._state_at

    def connect(self) -> None:
        """Wait for a fresh ``LowState_``, note the locked pose, start the watchdog.

        Raises:
            RobotNotFound: when no ``LowState_`` came within ``connect_s``, or it is older
                than ``fresh_s``.
        """
        s = self.settings
        deadline = time.monotonic() + s.connect_s
        while time.monotonic() < deadline:
            with self._lock:
                self._poll()
            if self._state is not None:
                break
            time.sleep(0.005)
        if self._state is None or self.state_age() > s.fresh_s:
            raise RobotNotFound(
                f"no LowState on {TOPIC_LOWSTATE} within {s.connect_s:g} s (DDS domain {s.domain}, interface "
                f"{s.iface!r}): is the robot on and in low-level mode, the Ethernet cable on {s.iface!r}, "
                "and the domain right (the real H1: 0; rhino-bt sim-bridge: 1)? Nothing was sent."
            )
        self._locked_q = np.array([m.q for m in self._state.motor_state], dtype=float)
        if not self.dry_run:
            self._watchdog = threading.Thread(target=self._watch, name="h1-dds-watchdog", daemon=True)
            self._watchdog.start()

    # ------------------------------------------------------------------ the Backend protocol

    def read(self, t: float) -> Observation:
        """The measured robot, its key points, the perceived human and the camera's views at ``t``.

        The human is the perception adapter's newest report when it is at most
        ``human_timeout_s`` old, else None (the safety guard's unobserved human).

        Raises:
            RobotLost: when no new ``LowState_`` came for ``stale_stop_s``.
        """
        with self._lock:
            self._poll()
            q = self._q.copy()
            state = self._state
            human = self._human
        age = self.state_age()
        if age > self.settings.stale_stop_s:
            raise RobotLost(
                f"no LowState on {TOPIC_LOWSTATE} for {age:.2f} s (DDS domain {self.settings.domain}, interface "
                f"{self.settings.iface!r}): the robot (or the simulator bridge) stopped; commands were held, "
                "the motors are released to damping"
            )
        dq = np.zeros_like(q)
        if state is not None:
            dq[self._arm_idx] = [state.motor_state[m].dq for m in self._arm_motor]
        robot = RobotState(q, dq, self.kinematics.key_points(q))
        observed: HumanObservation | None = None
        if human is not None and human.age_s() <= self.settings.human_timeout_s:
            observed = human.observation
        images = self.camera.capture(t) if self.camera is not None else NO_IMAGES
        return Observation(t, robot, observed, images)

    def write(self, command: Command) -> None:
        """Send this tick's targets (ramped, or a hold while the robot's state is stale)."""
        if self.dry_run or self._closed:
            return
        target = self.profile.clamp(np.asarray(command.q, dtype=float))
        if not np.all(np.isfinite(target)):
            target = self._q.copy()  # never send NaN: hold instead
        self._warn_wrist(target)
        now = time.monotonic()
        with self._lock:
            self._poll()
            if self.state_age() > self.settings.stale_hold_s:
                self.counters.stale_holds += 1
                target = self._q.copy()
            if self._held_q is not None:  # coming back from a watchdog hold
                self._ramp_from, self._ramp_start, self._ramp_s = self._held_q, now, self.settings.resume_ramp_s
                self._held_q = None
            if self._ramp_from is None:
                self._ramp_from, self._ramp_start = self._q.copy(), now
            alpha = _smoothstep((now - self._ramp_start) / self._ramp_s)
            sent = self._ramp_from + alpha * (target - self._ramp_from)
            self._send(sent, self._kp, self._kd)
            self._q[self._head] = target[self._head]  # the head is not on DDS: report its target
            self._last_write = now

    def close(self) -> None:
        """Hold the measured pose for ``hold_s``, then release to damping; stop sending."""
        if self._closed:
            return
        with self._lock:
            self._closed = True
        if self.camera is not None:
            self.camera.close()
        self.perception.close()
        if self._watchdog is not None:
            self._watchdog.join(timeout=1.0)
        if self.dry_run or self._ramp_from is None:
            return  # nothing was ever commanded: nothing to release
        period = 1.0 / RELEASE_SEND_HZ
        end = time.monotonic() + self.settings.hold_s
        while time.monotonic() < end:
            with self._lock:
                self._poll()
                self._send(self._q.copy(), self._kp, self._kd)
            time.sleep(period)
        end = time.monotonic() + self.settings.release_s
        while time.monotonic() < end:
            with self._lock:
                self._send(self._q.copy(), np.zeros_like(self._kp), self._kd, release=True)
            time.sleep(period)

    # ------------------------------------------------------------------ sending

    def _warn_wrist(self, target: np.ndarray) -> None:
        if self.counters.wrist_warned or np.all(np.abs(target[self._wrist_idx] - h1.WRIST_HOLD_RAD) < 0.01):
            return
        self.counters.wrist_warned = True
        message = (
            f"rhino-bt: warning: the H1's wrist roll has no slot in the DDS protocol (robot profile: "
            f"{h1.DDS_WRIST!r} at {h1.WRIST_HOLD_RAD:g} rad); wrist targets are not sent"
        )
        self.counters.notes.append(message)
        print(message, file=sys.stderr)

    def _send(self, q: np.ndarray, kp: np.ndarray, kd: np.ndarray, *, release: bool = False) -> None:
        """One LowCmd_ and one hand command for profile targets ``q``; lock held."""
        assert self._cmd_writer is not None and self._hand_writer is not None
        msg = LowCmd_()
        for m in h1.DDS_LOCKED_MOTORS:
            mc = msg.motor_cmd[m]
            mc.mode = MODE_WEAK if m in h1.DDS_WEAK_MOTORS else MODE_STRONG
            mc.q = float(self._locked_q[m])
            mc.kp = 0.0 if release else h1.DDS_LOCKED_KP
            mc.kd = h1.DDS_LOCKED_KD
        for k, m in enumerate(self._arm_motor):
            mc = msg.motor_cmd[m]
            mc.mode = MODE_WEAK
            mc.q = float(q[self._arm_idx[k]])
            mc.kp = float(kp[k])
            mc.kd = float(kd[k])
        # Released motors get pure damping (tau 0, Unitree's damping mode): no torque stays on.
        use_ff = self.settings.gravity_ff and not release
        tau = self._gravity(self._q) if use_ff else np.zeros(len(self._arm_motor))
        for k, m in enumerate(self._arm_motor):
            msg.motor_cmd[m].tau = float(tau[k])
        msg.crc = lowcmd_crc(msg)
        self._cmd_writer.write(msg)
        units = h1.inspire_from_rad(q[self._hand_idx])
        self._hand_writer.write(MotorCmds_(cmds=[MotorCmd_(q=float(u)) for u in units]))
        self.counters.lowcmd_sent += 1

    def _gravity(self, q: np.ndarray) -> np.ndarray:
        """The torque that holds the arms against gravity at ``q``, per arm motor (Nm)."""
        model = self.kinematics.model
        g = pin.computeGeneralizedGravity(model, self._gravity_data, self.kinematics.pin_q(q))
        out: np.ndarray = np.asarray(g)[self._arm_v]
        return out

    def _watch(self) -> None:
        """The watchdog thread: hold the measured pose while no ``write()`` comes."""
        s = self.settings
        while not self._closed:
            time.sleep(s.watchdog_s / 4)
            with self._lock:
                if self._closed or self._last_write < 0:
                    continue
                if time.monotonic() - self._last_write <= s.watchdog_s:
                    continue
                self._poll()
                if self._held_q is None:
                    self._held_q = self._q.copy()
                    self.counters.watchdog_holds += 1
                self._send(self._held_q, self._kp, self._kd)

    # ------------------------------------------------------------------ dry run

    def describe(self) -> str:
        """The measured state as text (``--dry-run``)."""
        with self._lock:
            self._poll()
            state = self._state
        if state is None:
            return "no LowState yet"
        lines = [
            f"LowState on {TOPIC_LOWSTATE} (domain {self.settings.domain}, interface {self.settings.iface!r}): "
            f"tick {state.tick}, age {self.state_age() * 1000:.0f} ms",
            "  arm motors (slot joint: q rad, dq rad/s, tau_est Nm):",
        ]
        for name, m in h1.DDS_ARM_MOTORS.items():
            ms = state.motor_state[m]
            lines.append(f"    {m:2d} {name:<28} q {ms.q:+.3f}  dq {ms.dq:+.3f}  tau {ms.tau_est:+.2f}")
        locked = ", ".join(f"{m}:{state.motor_state[m].q:+.2f}" for m in h1.DDS_LOCKED_MOTORS)
        lines.append(f"  legs and torso (locked at these when driven): {locked}")
        imu = state.imu_state
        lines.append(f"  imu quaternion (w x y z) {', '.join(f'{v:+.3f}' for v in imu.quaternion)}")
        hands = "seen" if self.counters.hand_state_seen else f"none on {TOPIC_HAND_STATE}"
        human = "seen" if self.counters.human_seen else f"none on {TOPIC_HUMAN} (the safety guard will hold)"
        features = (
            "seen" if self.counters.human_features_seen
            else f"none on {TOPIC_HUMAN_FEATURES} (--intention learned sees no human)"
        )
        lines.append(f"  Inspire hand state: {hands}; human hand points: {human}; human features: {features}")
        lines.append(f"  wrist roll: no DDS slot, {h1.DDS_WRIST} at {h1.WRIST_HOLD_RAD:g} rad; head: not on DDS")
        return "\n".join(lines)
