"""Seeded perturbations of a simulated run: another machine's rounding, the real world's spread.

A physics engine amplifies the last bit of a float: another CPU, another MuJoCo release or a
real table gives another trajectory. A run whose outcome hinges on one trajectory proves
nothing, so every whole run and every evaluation can be repeated under *perturbation seed* K:
K = 0 is the nominal run (nothing changes), each K >= 1 a different, reproducible set of small,
physically plausible nudges. A result is then a rate over seeds, not one lucky run.

What a seed nudges, and why these ranges (all uniform, drawn from ``(K, layout, person)``):

- **Object poses** at the start: +-4 mm in x and y, +-1 degree of yaw. Where a person puts a can
  back is never repeatable to the millimetre, and a head-camera pose estimate is off by a few mm;
  the layouts keep 2 cm between footprints, so the nudge never makes two objects overlap.
- **The robot's first joint readings**: +-3 mrad per joint. The H1's arm encoders and the
  calibration of their zero are good to a few milliradians; the servos start from there.
- **The human's gesture timing**: each timeline event starts up to 50 ms early or late. People
  never repeat a gesture to the frame, and 50 ms is 1.5 ticks at 30 Hz.
- **The human's gesture amplitude and speed**: +-4 % each, within one person's spread from
  one performance to the next (between people it is far larger: the person seeds cover that).
- **Contact parameters**: the sliding friction of every object and of the table scaled by
  0.85..1.15, their masses by 0.95..1.05. Friction coefficients of wood, plastic and ceramic
  differ more than that between two cans of one kind, and object masses vary by their content.

The nudges of one seed are fixed per (layout, person) pair and do not depend on the order in
which things are built. :data:`NO_PERTURBATION` (K = 0) returns every input unchanged, so today's
runs stay today's runs.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from rhino_bt.sim.layout import Placement

if TYPE_CHECKING:
    from rhino_bt.scenario import TimelineEvent

E = TypeVar("E", bound="TimelineEvent")

_OBJECTS, _ROBOT, _TIMING, _STYLE, _CONTACT = range(1, 6)
"""Random streams, one per kind of nudge, so that adding one kind never reshuffles another."""


@dataclass(frozen=True)
class PerturbationRanges:
    """How far each kind of nudge goes (the module docstring says why).

    Args:
        object_xy_m: half range of an object's start position in x and y (m).
        object_yaw_rad: half range of an object's start yaw (rad).
        joint_rad: half range of each robot joint's first reading (rad).
        gesture_shift_s: half range of a timeline event's start (s).
        gesture_scale: half range of the human's amplitude and speed factors (relative).
        friction_scale: half range of the sliding friction factor of objects and table (relative).
        mass_scale: half range of the objects' mass factor (relative).
    """

    object_xy_m: float = 0.004
    object_yaw_rad: float = math.radians(1.0)
    joint_rad: float = 0.003
    gesture_shift_s: float = 0.05
    gesture_scale: float = 0.04
    friction_scale: float = 0.15
    mass_scale: float = 0.05


@dataclass(frozen=True)
class Perturbation:
    """The nudges of perturbation seed ``seed`` (0: none).

    Args:
        seed: K; 0 leaves everything as it is.
        ranges: how far each kind of nudge goes.

    Raises:
        ValueError: for a negative seed.
    """

    seed: int = 0
    ranges: PerturbationRanges = PerturbationRanges()

    def __post_init__(self) -> None:
        if self.seed < 0:
            raise ValueError(f"a perturbation seed is 0 (none) or positive, not {self.seed}")

    @property
    def active(self) -> bool:
        """Whether anything is nudged."""
        return self.seed != 0

    def _rng(self, stream: int, *keys: int) -> np.random.Generator:
        return np.random.default_rng([self.seed, stream, *(k & 0xFFFFFFFF for k in keys)])

    def layout(self, layout: dict[str, Placement], layout_seed: int) -> dict[str, Placement]:
        """The layout with every object's start pose nudged.

        Args:
            layout: object -> placement (:func:`rhino_bt.sim.layout.sample_layout`).
            layout_seed: the layout's seed (the nudges are drawn per layout).

        Returns:
            A new mapping in the same order; ``layout`` itself when inactive.
        """
        if not self.active:
            return layout
        r = self.ranges
        rng = self._rng(_OBJECTS, layout_seed)
        out = {}
        for name, p in layout.items():
            dx, dy = rng.uniform(-r.object_xy_m, r.object_xy_m, 2)
            dyaw = rng.uniform(-r.object_yaw_rad, r.object_yaw_rad)
            out[name] = Placement(p.x + float(dx), p.y + float(dy), p.yaw + float(dyaw))
        return out

    def robot_q(self, q: np.ndarray, layout_seed: int) -> np.ndarray:
        """The robot's start joint positions ``q``, each off by up to ``joint_rad``.

        Args:
            q: joint positions in profile order.
            layout_seed: the layout's seed.

        Returns:
            A new array; ``q`` itself when inactive.
        """
        if not self.active:
            return q
        rng = self._rng(_ROBOT, layout_seed)
        offset = rng.uniform(-self.ranges.joint_rad, self.ranges.joint_rad, len(q))
        out: np.ndarray = np.asarray(q, dtype=float) + offset
        return out

    def timeline(self, events: Iterable[E], person_seed: int) -> list[E]:
        """Timeline events as this performance of the human plays them: each one shifted.

        Args:
            events: the script's events (or a skill's human part).
            person_seed: the person's seed.

        Returns:
            The events with ``t`` shifted by up to ``gesture_shift_s`` (never before 0), in order.
        """
        events = list(events)
        if not self.active:
            return events
        rng = self._rng(_TIMING, person_seed)
        s = self.ranges.gesture_shift_s
        shifted = [replace(e, t=max(0.0, e.t + float(rng.uniform(-s, s)))) for e in events]
        return sorted(shifted, key=lambda e: e.t)

    def person(self, person: Any) -> Any:
        """A :class:`rhino_bt.sim.human.Person` whose amplitude and speed are nudged.

        Body sizes stay as they are: they are who the person is, not how they move today.

        Args:
            person: the person.

        Returns:
            A copy with ``amplitude`` and ``speed`` scaled; ``person`` itself when inactive.
        """
        if not self.active:
            return person
        rng = self._rng(_STYLE, int(person.seed))
        s = self.ranges.gesture_scale
        a, v = (1.0 + float(x) for x in rng.uniform(-s, s, 2))
        return replace(person, amplitude=person.amplitude * a, speed=person.speed * v)

    def contacts(self, model: Any, bodies: Sequence[int], free: Sequence[int], layout_seed: int) -> None:
        """Scale the friction of the geoms of ``bodies`` and the masses of ``free`` in place.

        Args:
            model: the compiled ``mujoco.MjModel``.
            bodies: ids of the bodies whose geoms' sliding friction is scaled (objects, table).
            free: ids of the free bodies whose mass and inertia are scaled.
            layout_seed: the layout's seed.
        """
        if not self.active:
            return
        rng = self._rng(_CONTACT, layout_seed)
        r = self.ranges
        geom_body = np.asarray(model.geom_bodyid)
        for body in bodies:
            factor = 1.0 + float(rng.uniform(-r.friction_scale, r.friction_scale))
            model.geom_friction[geom_body == body, 0] *= factor
        for body in free:
            factor = 1.0 + float(rng.uniform(-r.mass_scale, r.mass_scale))
            model.body_mass[body] *= factor
            model.body_inertia[body] *= factor


NO_PERTURBATION = Perturbation(0)
"""K = 0: the nominal run."""
