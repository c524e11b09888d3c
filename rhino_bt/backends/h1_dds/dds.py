"""Cyclone DDS participants pinned to one network interface, and the QoS the H1 topics use.

:func:`cyclone_config` is the XML each participant of this project starts from:

- on ``lo`` (the simulator bridge, the tests, the bench): the loopback interface only,
  multicast off, discovery by unicast to 127.0.0.1, so nothing leaves the machine;
- on any other interface (the robot's Ethernet port): that interface only, Cyclone's defaults
  otherwise (multicast discovery, as the robot does).

QoS: readers are best-effort with a history of one (the newest sample is all a controller
wants, and a best-effort reader matches any writer); writers are reliable with a history of
one (Cyclone's default writer QoS, which matches best-effort and reliable readers alike).

``python -m rhino_bt.backends.h1_dds.dds IFACE`` prints the XML, e.g. to set ``CYCLONEDDS_URI``
for Cyclone's own tools (``ddsls``).
"""

from __future__ import annotations

import atexit
import gc
import sys
from typing import Any, TypeVar

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

T = TypeVar("T")

_LOOPBACK = """<?xml version="1.0" encoding="UTF-8" ?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo" multicast="false"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers><Peer Address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
"""

_INTERFACE = """<?xml version="1.0" encoding="UTF-8" ?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="{iface}"/></Interfaces>
    </General>
  </Domain>
</CycloneDDS>
"""

READER_QOS = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1))
"""Readers: best effort, newest sample only."""
WRITER_QOS = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.History.KeepLast(1))
"""Writers: reliable (matches any reader), newest sample only."""


def cyclone_config(iface: str) -> str:
    """The Cyclone DDS XML for a participant on ``iface`` (see the module docstring).

    Args:
        iface: a network interface name (``lo``, ``eth0``, ``enp2s0``...).

    Returns:
        The XML text.
    """
    if iface == "lo":
        return _LOOPBACK
    return _INTERFACE.format(iface=iface)


_DOMAINS: dict[int, tuple[Domain, str]] = {}


@atexit.register
def _delete_domains() -> None:
    """Delete the domains before the interpreter tears itself down: a Cyclone ``Domain`` deleted
    in the shutdown's own garbage collection can hang in ``dds_delete`` (seen in 6 of 60 runs of a
    bridge and a backend under EGL; none in 48 with this hook)."""
    _DOMAINS.clear()
    gc.collect()


def _domain(domain: int, iface: str) -> Domain:
    """The process's one Domain object per id (Cyclone allows one), made on first use."""
    known = _DOMAINS.get(domain)
    if known is None:
        known = _DOMAINS[domain] = (Domain(domain, cyclone_config(iface)), iface)
    elif known[1] != iface:
        raise ValueError(f"DDS domain {domain} is already set up on interface {known[1]!r} in this process")
    return known[0]


class DdsNode:
    """One participant on a domain and interface, with its topics, readers and writers.

    Args:
        domain: the DDS domain id (the real robot uses 0; the simulator bridge and the
            tests use others).
        iface: the network interface to use.
    """

    def __init__(self, domain: int, iface: str) -> None:
        self.domain_id = domain
        self.iface = iface
        self._domain = _domain(domain, iface)
        self.participant = DomainParticipant(domain)
        self._topics: dict[str, Any] = {}

    def _topic(self, name: str, data_type: type[T]) -> Topic[T]:
        topic = self._topics.get(name)
        if topic is None:
            topic = self._topics[name] = Topic(self.participant, name, data_type)
        return topic

    def reader(self, name: str, data_type: type[T]) -> DataReader[T]:
        """A best-effort, keep-last-one reader of topic ``name``."""
        return DataReader(self.participant, self._topic(name, data_type), qos=READER_QOS)

    def writer(self, name: str, data_type: type[T]) -> DataWriter[T]:
        """A reliable, keep-last-one writer of topic ``name``."""
        return DataWriter(self.participant, self._topic(name, data_type), qos=WRITER_QOS)


def latest(reader: DataReader[T]) -> T | None:
    """The newest sample waiting in ``reader`` (taken), or None when none came.

    Args:
        reader: a keep-last-one reader.

    Returns:
        The sample, or None.
    """
    # A writer that goes away leaves an InvalidSample (no data, only the instance state).
    samples = [s for s in reader.take(N=4) if not isinstance(s, InvalidSample)]
    return samples[-1] if samples else None


def taken(reader: DataReader[T], n: int) -> list[T]:
    """Every sample waiting in ``reader``, up to ``n``, oldest first (taken).

    Args:
        reader: a reader (of a keyed topic: a keep-last-one reader holds one sample per key).
        n: the most samples to take.

    Returns:
        The samples with data (an InvalidSample, what a writer going away leaves, is skipped).
    """
    return [s for s in reader.take(N=n) if not isinstance(s, InvalidSample)]


if __name__ == "__main__":
    print(cyclone_config(sys.argv[1] if len(sys.argv) > 1 else "lo"), end="")
