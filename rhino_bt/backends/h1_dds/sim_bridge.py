"""The simulator bridge: a MuJoCo H1 that speaks the real robot's DDS topics.

``rhino-bt sim-bridge --world dining`` builds the world of :func:`rhino_bt.sim.world.build_world`
(the project's H1 upper body behind the table, the objects, the leader human when a script is
given) and runs it in real time as the H1 would answer on the wire:

- **Motors** (``rt/lowcmd`` -> physics -> ``rt/lowstate``): DDS motor *i* is the world's actuator
  of the profile joint that ``h1.DDS_ARM_MOTORS`` maps to slot *i* (slots 12-19, the arms). Those
  eight actuators are turned into torque motors and driven by the PD law of the real motors,
  ``ctrl = tau + kp (q* - q) + kd (dq* - dq)`` (clipped to the joint's effort), from the newest
  ``LowCmd_`` whose CRC checks (a command with a wrong CRC is dropped, as the robot drops it),
  in a physics loop at the world's 500 Hz (a step may run up to one period early when a
  command arrives, never more often than the grid). Every second step, and every step that
  applied a new command, publishes a ``LowState_`` (250 Hz or more: q, dq,
  tau_est = the applied torque, a level IMU, ``tick`` = sim time in ms). The arms' weight is not
  compensated (the world's ``gravcomp`` is switched off below the shoulders), as on the real
  robot, so the command's ``tau`` has to carry it. Slots the upper-body
  model has no joint for (legs, torso, slot 9) read 0: the pelvis is fixed.
- **Hands** (``rt/inspire/cmd`` -> ``rt/inspire/state``): Inspire units (1 open, 0 closed) become
  finger angles for the world's finger servos; the state goes out at 100 Hz.
- **What the real H1 does not carry**: the wrist roll is servoed at ``h1.WRIST_HOLD_RAD`` (the
  profile holds it) and the head at its idle pose (its servos are not on DDS).
- **The human** (``rt/rhino/human_features`` and ``rt/rhino/human_hands``, 30 Hz): what the
  robot's perception would report of the simulated leader, through the tracker's errors as in
  ``--sim`` (:class:`~rhino_bt.sim.tracking.TrackedHuman`): each frame its features (rotations,
  finger joints, wrists, head, nearest objects) and then its 10 hand points, both with the
  frame's stamp (the session time), ``valid = 0`` while the tracker drops the human or the
  script says perception is lost. These are the project's own topics: the real robot has no
  human perception on DDS, so on the real robot a separate perception process publishes the
  same topics (:mod:`rhino_bt.backends.perception`), and the backend reads them the same way.
- **The head camera** (``rt/rhino/head_camera``, only when asked: ``camera=`` views,
  ``sim-bridge --camera``): on the human's steps (about 30 Hz, sessions or not) each view is
  rendered (:class:`~rhino_bt.sim.camera.SimCameras`, at the view's size, as ``--sim`` renders
  it) and published as a ``CameraView_``, stamped as that step's human frame (the session time;
  before the first session, the time since the bridge started). Rendering runs in the physics
  loop (in a thread of its own it contended for the interpreter lock and jittered the steps
  more): 9-15 ms a frame on this project's 2-core machine with EGL, more under load. The steps
  after a render run back to back to catch up its time, so the camera alone does not slow the
  simulation, but the state topics pause that long. Off by default, as the real robot's camera
  is not on its DDS either (:mod:`rhino_bt.backends.camera`).
- **Sessions**: the human plays the script from the first ``LowCmd_`` on (the backend's tick
  0), so the script's times line up with the run's; a gap of ``session_gap_s`` without
  commands ends the session and the next command starts the script again.
- **The echo** (a bridge convention, not the robot's): ``LowState_.reserve`` carries the
  ``reserve`` of the command applied in that step, so ``rhino-bt bench --dds`` can time the
  round trip from a ``LowCmd_`` to the first ``LowState_`` that reflects it.

The loop sleeps to its deadlines on the wall clock and counts the steps it ran late.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet

from rhino_bt.backends.h1_dds import messages as idl
from rhino_bt.backends.h1_dds.crc import lowcmd_crc
from rhino_bt.backends.h1_dds.dds import DdsNode, latest
from rhino_bt.backends.mujoco_sim import objects_in
from rhino_bt.robots import h1
from rhino_bt.scenario import Script
from rhino_bt.signals import CameraSpec
from rhino_bt.sim.camera import SimCameras
from rhino_bt.sim.human import HeadCameraHuman, LeaderHuman, Person
from rhino_bt.sim.perception import SCENARIO_OBJECTS
from rhino_bt.sim.tracking import DEFAULT_TRACKING, TrackedHuman
from rhino_bt.sim.world import World, build_world

STATE_EVERY = 2
"""Publish a idl.LowState_ every this many physics steps (250 Hz), and after every step that
applied a new command."""
HAND_EVERY = 5
"""Publish the hand state every this many steps (100 Hz)."""
HUMAN_EVERY = 17
"""Pose the human and publish its features and hand points every this many steps (about 30 Hz);
the camera views are rendered and published on the same steps."""
HEAD_VIEWS: tuple[CameraSpec, ...] = (CameraSpec(),)
"""What ``sim-bridge --camera`` publishes: the head view the project's skill policies record and
train on (:class:`~rhino_bt.signals.CameraSpec`'s default, 120 x 160)."""


@dataclass
class BridgeStats:
    """What the bridge did (printed when it stops)."""

    steps: int = 0
    late_steps: int = 0
    commands: int = 0
    bad_crc: int = 0
    sessions: int = 0
    wall_s: float = 0.0
    camera_frames: int = 0
    camera_s: float = 0.0
    """Seconds spent rendering and publishing the camera views, all frames together."""

    def format(self) -> str:
        """One line for the terminal."""
        rate = self.steps / self.wall_s if self.wall_s > 0 else 0.0
        line = (
            f"sim-bridge: {self.steps} steps in {self.wall_s:.1f} s ({rate:.0f} Hz), {self.late_steps} late, "
            f"{self.commands} LowCmd applied, {self.bad_crc} dropped for a bad CRC, {self.sessions} session(s)"
        )
        if self.camera_frames:
            per_frame = 1000.0 * self.camera_s / self.camera_frames
            line += f", {self.camera_frames} camera frame(s) ({per_frame:.1f} ms each to render and publish)"
        return line


class SimBridge:
    """A MuJoCo H1 world on the H1's DDS topics (see the module docstring).

    Args:
        world: the world (``build_world``), with a human when ``script`` is given.
        node: the DDS participant to publish and subscribe on.
        script: the script the human plays, or None for a human-less (or idle) world.
        person: the person the world's human is, when it has one.
        session_gap_s: this long without a command ends a session.
        camera: the head-camera views to render and publish on ``rt/rhino/head_camera`` (none
            by default).

    Raises:
        rhino_bt.sim.camera.CameraError: for a view of a camera the world lacks, or no OpenGL
            (the first frame is rendered here, so the bridge fails before it serves).
    """

    def __init__(
        self,
        world: World,
        node: DdsNode,
        script: Script | None = None,
        person: Person | None = None,
        session_gap_s: float = 1.0,
        camera: Sequence[CameraSpec] = (),
    ) -> None:
        self.world = world
        self.node = node
        self.script = script
        self.person = person
        self.session_gap_s = session_gap_s
        self.stats = BridgeStats()
        model = world.model
        names = h1.JOINT_NAMES
        self._arm_joint = np.array([names.index(n) for n in h1.DDS_ARM_MOTORS])
        self._arm_slot = np.array(list(h1.DDS_ARM_MOTORS.values()))
        self._arm_act = world.robot.actuator_ids[self._arm_joint]
        self._effort = h1.EFFORT[self._arm_joint]
        # The arm actuators become torque motors: force = ctrl, within the effort.
        for a, effort in zip(self._arm_act, self._effort, strict=True):
            model.actuator_gainprm[a, :] = 0.0
            model.actuator_gainprm[a, 0] = 1.0
            model.actuator_biasprm[a, :] = 0.0
            model.actuator_ctrlrange[a] = (-effort, effort)
            model.actuator_ctrllimited[a] = 1
        world.data.ctrl[self._arm_act] = 0.0
        # The arms carry their own weight, as the real ones do (the world compensates it for
        # its position servos): the backend's gravity feed-forward has to hold them up.
        for side in ("left", "right"):
            for b in _subtree(model, int(model.body(f"{side}_shoulder_pitch_link").id)):
                model.body_gravcomp[b] = 0.0
        self._hand_act = world.robot.actuator_ids[[names.index(n) for n in h1.INSPIRE_ORDER]]
        wrists = [names.index(f"{s}_hand_joint") for s in ("left", "right")]
        world.data.ctrl[world.robot.actuator_ids[wrists]] = h1.WRIST_HOLD_RAD
        self._q_adr = world.robot.qpos_adr[self._arm_joint]
        self._dq_adr = world.robot.dof_adr[self._arm_joint]
        self._hand_q_adr = world.robot.qpos_adr[[names.index(n) for n in h1.INSPIRE_ORDER]]
        self._cmd_reader = node.reader(idl.TOPIC_LOWCMD, idl.LowCmd_)
        self._waitset = WaitSet(node.participant)
        self._waitset.attach(ReadCondition(self._cmd_reader, SampleState.Any | ViewState.Any | InstanceState.Any))
        self._hand_cmd_reader = node.reader(idl.TOPIC_HAND_CMD, idl.MotorCmds_)
        self._state_writer = node.writer(idl.TOPIC_LOWSTATE, idl.LowState_)
        self._hand_writer = node.writer(idl.TOPIC_HAND_STATE, idl.MotorStates_)
        self._human_writer = node.writer(idl.TOPIC_HUMAN, idl.HumanHands_)
        self._features_writer = node.writer(idl.TOPIC_HUMAN_FEATURES, idl.HumanFeatures_)
        self.cameras: SimCameras | None = None
        if camera:
            self.cameras = SimCameras(model, camera)
            self.cameras.capture(world.data)  # the first render makes the OpenGL context: fail now, not mid-run
            self._camera_writer = node.writer(idl.TOPIC_CAMERA, idl.CameraView_)
        self._state = idl.LowState_()
        self._state.imu_state.accelerometer = [0.0, 0.0, 9.81]
        self._target = np.zeros((5, len(self._arm_slot)))  # q, dq, tau, kp, kd
        self._echo = 0
        self._last_cmd_at = -math.inf
        self._session_start: float | None = None
        self._started = time.monotonic()
        self._human: LeaderHuman | None = None
        self._perceived: TrackedHuman | None = None
        self._objects: list[str] = []
        self.stop_event = threading.Event()

    # ------------------------------------------------------------------ commands

    def _take_commands(self, now: float) -> bool:
        """Apply the newest valid idl.LowCmd_ and hand command; True when a idl.LowCmd_ was applied."""
        applied = False
        cmd = latest(self._cmd_reader)
        if cmd is not None:
            if lowcmd_crc(cmd) != cmd.crc:
                self.stats.bad_crc += 1
            else:
                applied = True
                self._target[:, :] = [
                    [getattr(cmd.motor_cmd[s], f) for s in self._arm_slot] for f in ("q", "dq", "tau", "kp", "kd")
                ]
                self._echo = int(cmd.reserve)
                self.stats.commands += 1
                if now - self._last_cmd_at > self.session_gap_s:
                    self._start_session(now)
                self._last_cmd_at = now
        hands = latest(self._hand_cmd_reader)
        if hands is not None and len(hands.cmds) >= idl.N_HAND:
            units = np.array([c.q for c in hands.cmds[:idl.N_HAND]])
            self.world.data.ctrl[self._hand_act] = h1.rad_from_inspire(units)
        return applied

    def _start_session(self, now: float) -> None:
        self.stats.sessions += 1
        self._session_start = now
        if self.script is None or self.person is None:
            return
        world = self.world
        self._objects = objects_in(world, SCENARIO_OBJECTS.get(self.script.scenario.world, ()))
        self._human = LeaderHuman.in_world(world, self.script.scenario.id, self.script.timeline)
        # what the robot's perception would report: through the tracker's errors, as in --sim
        self._perceived = TrackedHuman(
            HeadCameraHuman(self._human, self._objects), DEFAULT_TRACKING, seed=self.stats.sessions + self.person.seed
        )

    # ------------------------------------------------------------------ publishing

    def _publish_state(self) -> None:
        data = self.world.data
        q, dq = data.qpos[self._q_adr], data.qvel[self._dq_adr]
        tau = data.actuator_force[self._arm_act]
        state = self._state
        for k, slot in enumerate(self._arm_slot):
            ms: idl.MotorState_ = state.motor_state[slot]
            ms.q, ms.dq, ms.tau_est = float(q[k]), float(dq[k]), float(tau[k])
        state.tick = round(data.time * 1000.0) & 0xFFFFFFFF
        state.reserve = self._echo
        self._state_writer.write(state)

    def _publish_hands(self) -> None:
        units = h1.inspire_from_rad(self.world.data.qpos[self._hand_q_adr])
        self._hand_writer.write(idl.MotorStates_(states=[idl.MotorState_(q=float(u)) for u in units]))

    def _publish_human(self, now: float) -> None:
        """Pose the human for the session time and publish one perceived frame on both topics."""
        if self._perceived is None or self._session_start is None:
            return
        t = now - self._session_start
        self._perceived.step(t)
        seen = self._perceived.observe(t)
        # Features first, then the hand points, one stamp: a reader that has the points of a
        # frame then has its features too (rhino_bt.backends.perception pairs them by stamp).
        self._features_writer.write(idl.features_message(t, seen))
        self._human_writer.write(idl.hands_message(t, seen))

    def _publish_camera(self, now: float) -> float:
        """Render the camera views of this step and publish each, with the human frame's stamp.

        Returns:
            The seconds it took.
        """
        assert self.cameras is not None
        start = time.perf_counter()
        stamp = now - (self._started if self._session_start is None else self._session_start)
        images = self.cameras.capture(self.world.data)
        for spec in self.cameras.specs:
            depth = images.depth.get(spec.name)
            self._camera_writer.write(idl.camera_message(stamp, spec.name, images.rgb[spec.name], depth))
        took = time.perf_counter() - start
        self.stats.camera_frames += 1
        self.stats.camera_s += took
        return took

    # ------------------------------------------------------------------ the loop

    def _pd(self) -> None:
        data = self.world.data
        q_star, dq_star, tau, kp, kd = self._target
        q, dq = data.qpos[self._q_adr], data.qvel[self._dq_adr]
        torque = tau + kp * (q_star - q) + kd * (dq_star - dq)
        data.ctrl[self._arm_act] = np.clip(torque, -self._effort, self._effort)

    def run(self, seconds: float | None = None) -> BridgeStats:
        """Run the physics loop in real time until ``stop_event`` is set or ``seconds`` pass.

        Args:
            seconds: how long to run; None runs until stopped.

        Returns:
            The run's counts.
        """
        dt = float(self.world.model.opt.timestep)
        start = time.monotonic()
        next_step = start
        step = 0
        while not self.stop_event.is_set():
            now = time.monotonic()
            if seconds is not None and now - start >= seconds:
                break
            applied = self._take_commands(now)
            self._pd()
            self.world.step()
            step += 1
            rendered_s = 0.0
            if applied or step % STATE_EVERY == 0:
                self._publish_state()
            if step % HAND_EVERY == 0:
                self._publish_hands()
            if step % HUMAN_EVERY == 0:
                self._publish_human(now)
                if self.cameras is not None:
                    rendered_s = self._publish_camera(now)
            next_step += dt
            delay = next_step - time.monotonic()
            if delay > 0:
                # Sleep until the next step's deadline, or until a command arrives: then that
                # step runs at once, at most one period early (the steps stay on the 500 Hz
                # grid), so a command is applied and reflected without waiting out the period.
                if delay > dt:
                    time.sleep(delay - dt)
                self._waitset.wait(max(0, int((next_step - time.monotonic()) * 1e9)))
            elif delay < -10 * dt - rendered_s:
                # far behind: re-anchor instead of a burst of catch-up steps. A render's own time
                # is caught up (the steps after it run back to back), so the camera alone does
                # not slow the simulation below real time.
                self.stats.late_steps += 1
                next_step = time.monotonic()
        self.stats.steps = step
        self.stats.wall_s = time.monotonic() - start
        return self.stats

    def close(self) -> None:
        """Free the camera renderers (their OpenGL contexts); the bridge publishes no views after it."""
        if self.cameras is not None:
            self.cameras.close()
            self.cameras = None


def _subtree(model: Any, root: int) -> list[int]:
    """The body ids of ``root`` and every body below it."""
    parents = np.asarray(model.body_parentid)
    out = [root]
    for b in range(root + 1, len(parents)):
        if parents[b] in out:
            out.append(b)
    return out


def make_bridge(
    world_name: str,
    *,
    domain: int = 1,
    iface: str = "lo",
    script: Script | None = None,
    layout: int = 0,
    person_seed: int | None = None,
    camera: Sequence[CameraSpec] = (),
) -> SimBridge:
    """Build the world and its bridge.

    Args:
        world_name: ``dining`` or ``office``.
        domain: the DDS domain to serve.
        iface: the interface (``lo`` keeps everything on this machine).
        script: the script the human plays; None: no human.
        layout: the seed of the table layout.
        person_seed: the simulated person; the script's ``people.seed`` when None.
        camera: the head-camera views to publish (none by default; ``(CameraSpec(),)`` is the
            view the project's skill policies train on).

    Returns:
        The bridge, not yet running.

    Raises:
        rhino_bt.sim.camera.CameraError: for a camera view that cannot be rendered (no OpenGL).
    """
    person = None
    if script is not None:
        person = Person.sample(script.people.seed if person_seed is None else person_seed)
    world = build_world(world_name, seed=layout, person=person)
    world.set_robot_q(h1.idle_pose({}))
    world.set_ctrl(h1.idle_pose({}))
    return SimBridge(world, DdsNode(domain, iface), script, person, camera=camera)


def serve(bridge: SimBridge, seconds: float | None = None) -> BridgeStats:
    """Run ``bridge`` in the foreground until Ctrl-C, SIGTERM or ``seconds``, then close it.

    Args:
        bridge: the bridge.
        seconds: how long to serve; None: until stopped.

    Returns:
        The run's counts.
    """

    def stop(signum: int, frame: object) -> None:
        bridge.stop_event.set()

    previous = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return bridge.run(seconds)
    finally:
        bridge.close()
        for s, handler in previous.items():
            signal.signal(s, handler)


