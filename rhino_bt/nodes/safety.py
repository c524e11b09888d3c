"""SafetyGuard and SafetySupervisor: the parallel root that halts the robot near a human hand.

SafetySupervisor (every tick, before anything else):

- The robot's 14 safety key points (seven per arm, docs/safety.md) from forward kinematics of the
  *measured* joints (the ``key_points`` callable, e.g. pinocchio's
  :class:`~rhino_bt.robots.kinematics.H1Kinematics`; without one, the points the backend
  reports), and the human's 10 hand points (wrist and four fingertips per hand,
  :data:`rhino_bt.signals.HUMAN_POINT_NAMES`) from the observation.
- Minimum distance between the two sets, and the pair that attains it.
- Unsafe when that distance is below ``threshold_m``, or when there has been no human
  observation for ``perception_timeout_frames`` ticks (fail safe: what cannot be seen may be
  close). While perception is lost for fewer ticks, the last decision stands. Hand points that
  are not finite count as no observation; robot key points that are not finite (a broken
  joint reading) are unsafe at once.
- Hysteresis: once unsafe, safe again only after ``resume_frames`` consecutive ticks with an
  observation and a distance of at least ``threshold_m + resume_margin_m``.
- Status: SUCCESS when safe, FAILURE when unsafe. Writes ``safety`` (a :class:`SafetyReport`).

SafetyGuard (the root; a parallel of the supervisor and the task tree):

- Ticks the supervisor every tick; while it says unsafe, the task tree is not ticked at all
  (rule 10): no skill advances, timeouts, warm-ups and cooldowns stand still, and the command
  is the measured pose at the onset of the pause, held without drift.
- When the supervisor says safe again, the task tree is ticked as before: the running skill
  resumes where it stopped.
- Always RUNNING.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import py_trees
from py_trees.common import Status

from rhino_bt.nodes import blackboard
from rhino_bt.nodes.base import RhinoBehaviour
from rhino_bt.scenario import SafetyParams
from rhino_bt.signals import Command, Observation

KeyPoints = Callable[[np.ndarray], np.ndarray]
"""Joint positions -> robot safety key points (N x 3), e.g. forward kinematics."""


@dataclass(frozen=True)
class SafetyReport:
    """The supervisor's verdict for one tick.

    Args:
        unsafe: whether the task tree is paused.
        min_dist_m: the minimum robot-human distance, or None without an observation.
        pair: (robot key point index, human point index) of that distance, or None.
        missing_frames: consecutive ticks without a human observation.
    """

    unsafe: bool
    min_dist_m: float | None
    pair: tuple[int, int] | None
    missing_frames: int


def nearest_pair(robot: np.ndarray, human: np.ndarray) -> tuple[float, tuple[int, int]]:
    """The minimum distance between two point sets and the indices that attain it.

    Args:
        robot: the robot's key points (N x 3).
        human: the human's hand points (M x 3).

    Returns:
        (distance in m, (robot index, human index)).
    """
    diff = robot[:, None, :] - human[None, :, :]
    d2 = np.einsum("ijk,ijk->ij", diff, diff)
    flat = int(np.argmin(d2))
    i, j = divmod(flat, d2.shape[1])
    return float(np.sqrt(d2[i, j])), (i, j)


def robot_points(observation: Observation, key_points: KeyPoints | None) -> np.ndarray:
    """The robot's key points: from the kinematics of the measured joints when given, else as
    the backend reports.

    Args:
        observation: this tick's reading.
        key_points: the kinematics, or None.

    Returns:
        The key points (N x 3, robot base frame).

    Raises:
        RuntimeError: when neither is available (a wiring bug, not user input).
    """
    if key_points is not None:
        return key_points(observation.robot.q)
    if observation.robot.key_points is None:
        raise RuntimeError("the backend gives no key points and no kinematics was supplied")
    return observation.robot.key_points


class SafetyMonitor:
    """The supervisor's decision, free of py_trees: distance, perception timeout, hysteresis.

    Args:
        params: the scenario's safety parameters.
    """

    def __init__(self, params: SafetyParams) -> None:
        self.params = params
        self.unsafe = False
        self._missing = 0
        self._clear = 0

    def update(self, robot_points: np.ndarray | None, hand_points: np.ndarray | None) -> SafetyReport:
        """Decide safe or unsafe for this tick.

        Args:
            robot_points: the robot's key points (N x 3); unused when ``hand_points`` is None.
            hand_points: the human's hand points (M x 3), or None without an observation.

        Returns:
            This tick's report.
        """
        p = self.params
        distance: float | None = None
        pair: tuple[int, int] | None = None
        if robot_points is not None and not np.isfinite(robot_points).all():
            self.unsafe, self._clear = True, 0  # no trustworthy pose: fail safe at once
            return SafetyReport(True, None, None, self._missing)
        if hand_points is None or robot_points is None or not np.isfinite(hand_points).all():
            self._missing += 1
            self._clear = 0
            if self._missing >= p.perception_timeout_frames:
                self.unsafe = True
        else:
            self._missing = 0
            distance, pair = nearest_pair(robot_points, hand_points)
            if distance < p.threshold_m:
                self.unsafe = True
                self._clear = 0
            elif self.unsafe:
                self._clear = self._clear + 1 if distance >= p.threshold_m + p.resume_margin_m else 0
                if self._clear >= p.resume_frames:
                    self.unsafe, self._clear = False, 0
        return SafetyReport(self.unsafe, distance, pair, self._missing)


class SafetySupervisor(RhinoBehaviour):
    """The distance check with hysteresis as a node (see the module docstring).

    Args:
        params: the scenario's safety parameters.
        namespace: the tree's blackboard namespace.
        key_points: computes the robot's key points from its joints; None takes them from
            the observation (``RobotState.key_points``).
    """

    def __init__(self, params: SafetyParams, namespace: str, key_points: KeyPoints | None = None) -> None:
        super().__init__("SafetySupervisor", namespace, read=(blackboard.OBSERVATION,), write=(blackboard.SAFETY,))
        self.monitor = SafetyMonitor(params)
        self.key_points = key_points

    @property
    def unsafe(self) -> bool:
        """The latest verdict."""
        return self.monitor.unsafe

    def update(self) -> Status:
        """Decide safe or unsafe for this tick and publish the report."""
        observation: Observation = self.bb.observation.get()
        human = observation.human
        robot = None
        if human is not None:
            robot = robot_points(observation, self.key_points)
        report = self.monitor.update(robot, None if human is None else human.hand_points)
        self.bb.safety.set(report)
        return Status.FAILURE if report.unsafe else Status.SUCCESS


class SafetyGuard(py_trees.composites.Composite):
    """Parallel root: the supervisor every tick, the task tree only while safe.

    Args:
        supervisor: the safety supervisor.
        task: the task tree.
        label: what DOT shows (the scenario's id).
        namespace: the tree's blackboard namespace.
    """

    def __init__(
        self, supervisor: SafetySupervisor, task: py_trees.behaviour.Behaviour, label: str, namespace: str
    ) -> None:
        super().__init__(label, children=[supervisor, task])
        self.supervisor = supervisor
        self.task = task
        self.paused = False
        self._hold: np.ndarray | None = None
        self.bb = blackboard.Ports(
            label, namespace, read=(blackboard.OBSERVATION,), write=(blackboard.COMMAND,)
        )

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Supervisor first; then the task tree, or the hold of the onset pose."""
        if self.status != Status.RUNNING:
            self.initialise()
        yield from self.supervisor.tick()
        if self.supervisor.unsafe:
            if not self.paused or self._hold is None:
                self._hold = self.bb.observation.get().robot.q.copy()
            self.paused = True
            self.bb.command.set(Command(self._hold, hold=True, source="safety"))
        else:
            self.paused = False
            yield from self.task.tick()
        self.status = Status.RUNNING
        yield self
