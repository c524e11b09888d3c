"""Cameras of a real robot: the adapter a backend reads its views from.

The simulation renders each view at its own size (:mod:`rhino_bt.sim.camera`). A real camera
streams one fixed resolution, so its adapter cuts each :class:`~rhino_bt.signals.CameraSpec`'s
crop out of the frame and resizes it to the view's size (:func:`views_of_frame`): the same
region of the image, the same pixel size, whatever the camera.

- :class:`CameraAdapter` is the protocol: ``capture(t)`` gives the views of the newest frame at
  the tick time ``t``, ``close()`` stops the stream. A backend with an adapter attaches its views
  to every :class:`~rhino_bt.signals.Observation` (the H1 over DDS: ``H1DdsBackend(camera=...)``).
- :class:`DdsCamera` is the adapter of this project's camera topic, ``rt/rhino/head_camera``
  (``CameraView_`` of :mod:`rhino_bt.backends.h1_dds.messages`: one message per view and frame,
  already cut and sized by the publisher). ``sim-bridge --camera`` publishes its rendered head
  view there; on the real robot a camera process may publish the same topic (cutting its frames
  with :func:`views_of_frame`), and ``tick --robot h1 --policies learned`` reads it.
- The adapter for the H1's head camera itself (a RealSense D435 on its USB, or a stereo camera as
  in the paper) is written against this protocol when a robot is at hand; nothing here talks to
  hardware.

Freshness is the adapter's to judge, as the human's is the backend's: a view whose newest frame
came longer than ``timeout_s`` ago (:data:`CAMERA_TIMEOUT_S`) is left out of ``capture``, as is a
view that never came. A learned policy that misses its view fails its skill
(:class:`~rhino_bt.policies.base.PolicyFailure`) and the robot holds: a stalled camera never
drives the arms from an old image.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import cv2
import numpy as np

from rhino_bt.signals import NO_IMAGES, CameraImages, CameraSpec

if TYPE_CHECKING:
    from rhino_bt.backends.h1_dds.dds import DdsNode

CAMERA_TIMEOUT_S = 0.2
"""A view's newest frame older than this (s) is not passed as current: six frames at 30 Hz, as
long as the backend trusts a perceived human (``DdsSettings.human_timeout_s``). A frame or two
lost on the way is bridged; a camera that stalls longer fails the skill that looks through it."""


class CameraAdapter(Protocol):
    """A robot camera as a backend reads it."""

    specs: tuple[CameraSpec, ...]

    def capture(self, t: float) -> CameraImages:
        """The views of the newest frame at tick time ``t``."""
        ...

    def close(self) -> None:
        """Stop the stream."""
        ...


def views_of_frame(
    specs: Sequence[CameraSpec], rgb: np.ndarray, depth_mm: np.ndarray | None = None
) -> CameraImages:
    """The views of one camera frame: each spec's crop, resized to its size.

    Colour is resized with area averaging (cv2's ``INTER_AREA``, the least aliasing for a
    shrink); depth with the nearest neighbour, so no depth is invented between an object and
    what lies behind it.

    Args:
        specs: the views (all of this camera).
        rgb: the frame, ``H x W x 3`` ``uint8`` RGB.
        depth_mm: the aligned depth frame, ``H x W`` ``uint16`` millimetres, or None.

    Returns:
        The views.

    Raises:
        ValueError: when a view asks for depth and the frame has none, or the frame is not an image.
    """
    frame = np.asarray(rgb)
    if frame.ndim != 3 or frame.shape[2] != 3:
        raise ValueError(f"a camera frame is H x W x 3, got shape {frame.shape}")
    height, width = frame.shape[:2]
    colour: dict[str, np.ndarray] = {}
    depth: dict[str, np.ndarray] = {}
    for spec in specs:
        left, top, right, bottom = spec.crop
        rows = slice(round(top * height), round(bottom * height))
        cols = slice(round(left * width), round(right * width))
        colour[spec.name] = cv2.resize(frame[rows, cols], (spec.width, spec.height), interpolation=cv2.INTER_AREA)
        if spec.depth:
            if depth_mm is None:
                raise ValueError(f"view {spec.name!r} asks for depth and the camera gave none")
            depth[spec.name] = cv2.resize(
                np.asarray(depth_mm)[rows, cols], (spec.width, spec.height), interpolation=cv2.INTER_NEAREST
            )
    return CameraImages(colour, depth)


@dataclass(frozen=True)
class ReceivedView:
    """The newest frame of one view, as it came.

    Args:
        rgb: the colour image, ``height x width x 3`` ``uint8``.
        depth: its depth (``uint16`` millimetres), or None for a colour-only view.
        stamp: the publisher's time of the frame (s, its own clock: only compared with its other
            stamps).
        received_at: when it was taken here (``time.monotonic()``, s): its age is measured from it.
    """

    rgb: np.ndarray
    depth: np.ndarray | None
    stamp: float
    received_at: float


class NewestViews:
    """The newest frame of each view asked for, passed on while it is fresh (module docstring).

    Frames replace each other in the order they are taken, whatever their stamps: a publisher
    that restarts its clock (the simulator bridge does, each session) is still current.

    Args:
        specs: the views asked for; frames of other views are ignored.
        timeout_s: a frame older than this is left out of :meth:`images`.

    Raises:
        ValueError: for two views of one name.
    """

    def __init__(self, specs: Sequence[CameraSpec], timeout_s: float = CAMERA_TIMEOUT_S) -> None:
        self.specs = {spec.name: spec for spec in specs}
        if len(self.specs) != len(specs):
            raise ValueError(f"camera views need distinct names, got {[s.name for s in specs]}")
        self.timeout_s = timeout_s
        self._newest: dict[str, ReceivedView] = {}

    def put(self, view: str, frame: ReceivedView) -> bool:
        """A frame of ``view`` arrived.

        Args:
            view: the view's name.
            frame: the frame.

        Returns:
            Whether it was kept (False: a view not asked for).

        Raises:
            ValueError: when the frame does not fit its view (another size, or no depth for a
                view with depth); the view's previous frame stays (and ages).
        """
        spec = self.specs.get(view)
        if spec is None:
            return False
        if frame.rgb.shape != (spec.height, spec.width, 3):
            raise ValueError(f"camera view {view!r} came {frame.rgb.shape[0]} x {frame.rgb.shape[1]}, the policy "
                             f"asks for {spec.height} x {spec.width}: publish the view of its CameraSpec")
        if spec.depth and frame.depth is None:
            raise ValueError(f"camera view {view!r} came without the depth its CameraSpec asks for")
        self._newest[view] = frame
        return True

    def newest(self, view: str) -> ReceivedView | None:
        """The newest frame of ``view``, however old, or None when none came."""
        return self._newest.get(view)

    def images(self, now: float) -> CameraImages:
        """The views whose newest frame is fresh at ``now``.

        Args:
            now: the ``time.monotonic()`` to judge the frames' age at.

        Returns:
            Those views (a stale or never received view is absent).
        """
        fresh = {v: f for v, f in self._newest.items() if now - f.received_at <= self.timeout_s}
        if not fresh:
            return NO_IMAGES
        depth = {v: f.depth for v, f in fresh.items() if f.depth is not None and self.specs[v].depth}
        return CameraImages({v: f.rgb for v, f in fresh.items()}, depth)

    def clear(self) -> None:
        """Forget every frame."""
        self._newest.clear()


class DdsCamera:
    """The camera views of this project's DDS topic, ``rt/rhino/head_camera`` (module docstring).

    Each :meth:`capture` takes what arrived (the newest frame of each view: the reader keeps one
    per view) and gives the views that are fresh. The age of a frame is counted from when a
    capture took it; the backend captures on every tick, so that is within a tick of its arrival.

    Args:
        node: the participant to read on.
        specs: the views to pass on (the learned policies': ``LearnedPolicies.views()``).
        timeout_s: a view's newest frame older than this is left out.

    Raises:
        ValueError: for two views of one name.
    """

    def __init__(self, node: DdsNode, specs: Sequence[CameraSpec], timeout_s: float = CAMERA_TIMEOUT_S) -> None:
        # the message type needs cyclonedds (the h1 extra): imported when a DDS adapter is made
        from rhino_bt.backends.h1_dds.messages import TOPIC_CAMERA, CameraView_

        self.specs = tuple(specs)
        self.timeout_s = timeout_s
        self._views = NewestViews(self.specs, timeout_s)
        self._reader = node.reader(TOPIC_CAMERA, CameraView_)
        self._take = 4 * len(self.specs) + 4  # one per view is waiting, unless other views share the topic
        self._closed = False
        self.frames_taken = 0
        """How many frames of the views asked for were taken."""
        self.stale_captures = 0
        """How many captures left a view out because its newest frame was too old."""
        self.notes: list[str] = []
        """The frames refused, once per view and problem (also printed on stderr)."""

    def capture(self, t: float) -> CameraImages:
        """The fresh views (:class:`CameraAdapter`); nothing after :meth:`close`.

        Args:
            t: the tick's time (not used: a frame's age is judged on this process's clock).

        Returns:
            The views whose newest frame is at most ``timeout_s`` old.
        """
        from rhino_bt.backends.h1_dds.dds import taken  # needs cyclonedds (the h1 extra)
        from rhino_bt.backends.h1_dds.messages import CameraView_, view_of  # needs cyclonedds too

        if self._closed:
            return NO_IMAGES
        now = time.monotonic()
        msg: CameraView_
        for msg in taken(self._reader, self._take):
            if msg.view not in self._views.specs:
                continue  # a view no policy here looks through: not decoded
            try:
                rgb, depth = view_of(msg)
                self._views.put(msg.view, ReceivedView(rgb, depth, float(msg.stamp), now))
            except ValueError as refused:
                self._note(f"rhino-bt: warning: {refused}; frames of that view are refused")
                continue
            self.frames_taken += 1
        images = self._views.images(now)
        if len(images.rgb) < sum(self._views.newest(s.name) is not None for s in self.specs):
            self.stale_captures += 1
        return images

    def newest(self, view: str) -> ReceivedView | None:
        """The newest frame taken of ``view``, however old (None: none came)."""
        return self._views.newest(view)

    def close(self) -> None:
        """Stop passing views on and forget the frames (the reader ends with the node's participant)."""
        self._closed = True
        self._views.clear()

    def _note(self, message: str) -> None:
        if message not in self.notes:
            self.notes.append(message)
            print(message, file=sys.stderr)
