"""The Backend protocol: what the runtime reads from a robot and writes to it every tick.

A backend is the tick loop's only window on the world (docs/semantics.md): ``read()`` gives the robot's
measured joints and what perception sees of the human, ``write()`` takes joint position
targets. The dry kinematic stand-in, the MuJoCo simulation and the real H1 over DDS all
implement it; none of them knows anything about trees.
"""

from __future__ import annotations

from typing import Protocol

from rhino_bt.robots.profile import RobotProfile
from rhino_bt.signals import Command, Observation


class Backend(Protocol):
    """A robot the tick loop can drive."""

    profile: RobotProfile

    def read(self, t: float) -> Observation:
        """The robot and human as of time ``t`` (the tick's deadline)."""
        ...

    def write(self, command: Command) -> None:
        """Send this tick's joint targets."""
        ...

    def close(self) -> None:
        """Stop driving the robot (hold, then release)."""
        ...
