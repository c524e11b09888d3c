"""The real Unitree H1 over Cyclone DDS (``pip install ".[h1]"``).

- :mod:`.messages`: the unitree_go IDL structs (LowCmd_, LowState_, MotorCmds_, ...) and the
  project's human hand-points topic.
- :mod:`.crc`: the CRC the robot checks on every LowCmd_ (needs no DDS).
- :mod:`.dds`: participants pinned to one interface (the loopback config of the bridge and tests).
- :mod:`.backend`: :class:`~.backend.H1DdsBackend`, the Backend protocol on those topics, with
  the start check, ramp, watchdog and release a real machine needs.

Every module but :mod:`.crc` needs ``cyclonedds`` (0.10.x, the line the robot runs); this package
itself imports nothing, so the CRC is usable and testable without it.
"""
