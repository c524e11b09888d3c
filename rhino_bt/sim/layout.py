"""Seeded table-top layouts: where each object of a world stands, without any overlap.

A layout is a pure function of (world, seed, ood): every placeable object has a *slot*, a
nominal spot on the table plus a jitter (x and y uniform within ``+-jitter`` m, yaw within
``+-yaw`` rad), and samples are redrawn until no two footprints (oriented rectangles, grown by
``MARGIN``) overlap. The out-of-distribution variant adds clutter objects anywhere in the
clutter region of the table, also without overlaps.

Frames: world x forward from the robot, y to the robot's left, origin under the pelvis. The
table top is at ``TABLE_TOP`` (0.95 m: with the pelvis fixed at 1.06 m, a lower table is out of
the arms' reach). The nominal spots keep each object's centre within ``REACH_M`` of the
shoulder of the arm that handles it (the arm reaches about 0.75 m from the shoulder pitch
origin to the palm, fully stretched): right arm: can, sponge, stamp, the hat rack's top; left
arm: plate stack, tissue, book, lamp switch; the plate is picked with both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TABLE_TOP = 0.95
"""Height of the table top (m)."""
TABLE_CENTRE = (0.575, 0.0)
"""Table top centre (x, y); its half sizes are :data:`TABLE_HALF`."""
TABLE_HALF = (0.375, 0.65, 0.025)
"""Half sizes of the table top slab (m): x from 0.20 to 0.95, y from -0.65 to 0.65."""
MARGIN = 0.02
"""Minimum gap between two footprints (m)."""
REACH_M = 0.68
"""Design bound: distance from the handling arm's shoulder pitch origin to an object's centre."""
CLUTTER_REGION = ((0.55, 0.85), (-0.5, 0.5))
"""Where clutter objects go in the out-of-distribution variant: x range, y range."""


@dataclass(frozen=True)
class Placement:
    """An object's place on the table: centre x, y (m) and yaw about z (rad)."""

    x: float
    y: float
    yaw: float = 0.0


@dataclass(frozen=True)
class Slot:
    """Where a placeable object may go.

    Args:
        name: the object.
        nominal: the nominal centre (x, y).
        half_xy: the footprint's half sizes along the object's own x and y.
        jitter: the uniform jitter of x and y (m).
        yaw: the uniform yaw jitter (rad), about a yaw of ``yaw0``.
        yaw0: the nominal yaw (rad).
        arm: which arm handles it ("left", "right", "dual" or "" for none), for the reach bound.
        reach_z: height above the table top of the point the arm handles (m).
    """

    name: str
    nominal: tuple[float, float]
    half_xy: tuple[float, float]
    jitter: float = 0.025
    yaw: float = 0.0
    yaw0: float = 0.0
    arm: str = ""
    reach_z: float = 0.05


SLOTS: dict[str, tuple[Slot, ...]] = {
    "dining": (
        Slot("plate", (0.36, 0.0), (0.11, 0.11), arm="dual"),
        Slot("can", (0.32, -0.22), (0.033, 0.033), arm="right"),
        Slot("sponge", (0.30, -0.385), (0.045, 0.03), yaw=0.3, arm="right"),
        Slot("tissue_box", (0.34, 0.24), (0.06, 0.06), yaw=0.15, arm="left"),
        Slot("plate_stack", (0.30, 0.445), (0.11, 0.11), arm="left"),
    ),
    "office": (
        Slot("paper", (0.36, -0.08), (0.105, 0.1485), jitter=0.02, yaw=0.1, arm="right"),
        Slot("stamp", (0.30, -0.345), (0.03, 0.02), jitter=0.02, yaw=0.3, arm="right"),
        Slot("hat_rack", (0.50, -0.37), (0.06, 0.06), jitter=0.02, arm="right", reach_z=0.28),
        Slot("lamp", (0.30, 0.16), (0.07, 0.07), jitter=0.02, arm="left"),
        Slot("shelf", (0.40, 0.40), (0.09, 0.12), jitter=0.02, arm="left", reach_z=0.12),
        Slot("cap", (0.78, 0.0), (0.155, 0.08), jitter=0.03, yaw=0.3, yaw0=np.pi),
    ),
}
"""The placeable objects of each world with their nominal spots (placement order)."""

CLUTTER: tuple[tuple[str, tuple[float, float]], ...] = (
    ("clutter_cup", (0.04, 0.04)),
    ("clutter_box", (0.05, 0.035)),
    ("clutter_bottle", (0.035, 0.035)),
)
"""Clutter objects of the out-of-distribution variant and their footprint half sizes."""


def _corners(p: Placement, half: tuple[float, float], grow: float) -> np.ndarray:
    hx, hy = half[0] + grow, half[1] + grow
    c, s = np.cos(p.yaw), np.sin(p.yaw)
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    rot = np.array([[c, -s], [s, c]])
    out: np.ndarray = local @ rot.T + np.array([p.x, p.y])
    return out


def footprints_overlap(
    a: Placement, half_a: tuple[float, float], b: Placement, half_b: tuple[float, float], margin: float = MARGIN
) -> bool:
    """Whether two oriented rectangles, each grown by ``margin / 2``, overlap (separating axes).

    Args:
        a, b: the placements.
        half_a, half_b: their footprints' half sizes along their own x and y.
        margin: the gap they must keep (m).

    Returns:
        True when they overlap or are closer than ``margin``.
    """
    ca = _corners(a, half_a, margin / 2)
    cb = _corners(b, half_b, margin / 2)
    for yaw in (a.yaw, b.yaw):
        for axis in (np.array([np.cos(yaw), np.sin(yaw)]), np.array([-np.sin(yaw), np.cos(yaw)])):
            pa, pb = ca @ axis, cb @ axis
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def _draw(slot: Slot, rng: np.random.Generator) -> Placement:
    j = slot.jitter
    return Placement(
        float(slot.nominal[0] + rng.uniform(-j, j)),
        float(slot.nominal[1] + rng.uniform(-j, j)),
        float(slot.yaw0 + rng.uniform(-slot.yaw, slot.yaw)),
    )


def sample_layout(world: str, seed: int, *, ood: bool = False, max_tries: int = 50) -> dict[str, Placement]:
    """A random, overlap-free layout of a world's objects.

    Args:
        world: ``dining`` or ``office``.
        seed: the random seed (the same seed gives the same layout).
        ood: add the clutter objects of the out-of-distribution variant.
        max_tries: redraws per object before the whole layout is drawn again (up to
            ``max_tries`` times).

    Returns:
        Object name -> placement (slots first, then clutter).

    Raises:
        KeyError: for an unknown world.
        RuntimeError: when no overlap-free layout turns up (a slot bug).
    """
    rng = np.random.default_rng([seed, 1 if ood else 0])
    slots = SLOTS[world]
    for _ in range(max_tries):
        layout = _try_layout(world, slots, rng, ood, max_tries)
        if layout is not None:
            return layout
    raise RuntimeError(f"no overlap-free layout of {world!r} (seed {seed})")


def _try_layout(
    world: str, slots: tuple[Slot, ...], rng: np.random.Generator, ood: bool, max_tries: int
) -> dict[str, Placement] | None:
    placed: dict[str, tuple[Placement, tuple[float, float]]] = {}

    def free(p: Placement, half: tuple[float, float]) -> bool:
        return not any(footprints_overlap(p, half, q, qh) for q, qh in placed.values())

    for slot in slots:
        for _ in range(max_tries):
            p = _draw(slot, rng)
            if free(p, slot.half_xy):
                placed[slot.name] = (p, slot.half_xy)
                break
        else:
            return None
    if ood:
        (x0, x1), (y0, y1) = CLUTTER_REGION
        for name, half in CLUTTER:
            for _ in range(max_tries):
                p = Placement(float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)), float(rng.uniform(-np.pi, np.pi)))
                if free(p, half):
                    placed[name] = (p, half)
                    break
            else:
                return None
    return {name: p for name, (p, _) in placed.items()}
