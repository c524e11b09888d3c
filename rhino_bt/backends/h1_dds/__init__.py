"""The real Unitree H1 over Cyclone DDS (``pip install ".[h1]"``).

- :mod:`.messages`: the unitree_go IDL structs (LowCmd_, LowState_, MotorCmds_, ...) and the
  project's two human topics: the hand points (the safety guard's) and the perceived features
  (the learned intention's).
- :mod:`.crc`: the CRC the robot checks on every LowCmd_ (needs no DDS).
- :mod:`.dds`: participants pinned to one interface (the loopback config of the bridge and tests).
- :mod:`.backend`: :class:`~.backend.H1DdsBackend`, the Backend protocol on those topics, with
  the start check, ramp, watchdog and release a real machine needs.

Every module but :mod:`.crc` needs ``cyclonedds`` (0.10.x, the line the robot runs); this package
itself does not import it, so the CRC is usable and testable without it, and the commands that
need DDS call :func:`require_cyclonedds` first to say how to install it when it is missing.
"""

from __future__ import annotations

import importlib

from rhino_bt.errors import RhinoError

INSTALL_HINT = (
    "install the [h1] extra: bash rhino_bt/backends/h1_dds/install.sh (Debian's cyclonedds-dev, then "
    "pip install '.[h1]' built against it), or pip install '.[h1]' where the Cyclone DDS 0.10 C library "
    "is found; docs/robot.md, section Install, has the steps"
)
"""What to do when Cyclone DDS is missing."""


class DdsMissing(RhinoError):
    """Cyclone DDS (the ``[h1]`` extra) is not installed or does not load."""


def require_cyclonedds(command: str) -> None:
    """Check that Cyclone DDS imports, before ``command`` builds anything that needs it.

    Args:
        command: the command that needs it, for the message (``tick --robot h1``).

    Raises:
        DdsMissing: when ``cyclonedds`` (or its C library) cannot be imported, saying how to
            install it.
    """
    try:
        importlib.import_module("cyclonedds.domain")
    except ImportError as exc:
        raise DdsMissing(f"{command} needs Cyclone DDS ({exc}): {INSTALL_HINT}") from exc
