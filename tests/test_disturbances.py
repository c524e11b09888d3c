"""Script disturbances: the DSL's ``disturb`` events and the human's acts in the simulation."""

from __future__ import annotations

import itertools
import os

from conftest import world_script, world_script_errors

os.environ.setdefault("MUJOCO_GL", "egl")


import numpy as np
import pytest

from rhino_bt.scenario import DisturbEvent


def test_dsl_accepts_disturb_events() -> None:
    s = world_script("dining", "  - {t: 3.0, disturb: take_can, hold_s: 2.5}\n  - {t: 9.0, disturb: touch_plate}\n")
    assert s.timeline == (DisturbEvent(3.0, "take_can", 2.5), DisturbEvent(9.0, "touch_plate", 2.0))
    office = world_script("office", "  - {t: 1.0, disturb: cover_paper, hold_s: 1.0}\n")
    assert office.timeline == (DisturbEvent(1.0, "cover_paper", 1.0),)


def test_dsl_rejects_bad_disturb_events() -> None:
    assert "unknown disturbance 'take_cna' (did you mean 'take_can'?)" in world_script_errors(
        "dining", "  - {t: 3.0, disturb: take_cna}\n"
    )
    assert "after the end of the run" in world_script_errors("dining", "  - {t: 30.0, disturb: take_can}\n")
    assert "hold_s" in world_script_errors("dining", "  - {t: 3.0, disturb: take_can, hold_s: 0}\n")
    assert "office world's paper" in world_script_errors("dining", "  - {t: 3.0, disturb: cover_paper}\n")
    rejected = world_script_errors("dining", "  - {t: 3.0, hand_near_s: 1, hold_s: 1}\n")
    assert "hold_s belongs to intention events only" in rejected


# ------------------------------------------------------------------------------ the acts

OBJECT = {"take_can": "can", "snatch_sponge": "sponge", "touch_plate": "plate", "cover_paper": "paper"}
WORLD = {"take_can": "dining", "snatch_sponge": "dining", "touch_plate": "dining", "cover_paper": "office"}


def play(kind: str, seed: int, start: float = 1.0, hold: float = 2.0, until: float = 8.0):  # type: ignore[no-untyped-def]
    from rhino_bt.sim.human import LeaderHuman, Person
    from rhino_bt.sim.world import build_world

    person = Person.sample(seed)
    world = build_world(WORLD[kind], seed=seed, person=person)
    human = LeaderHuman(
        world.model, world.data, person, [DisturbEvent(start, kind, hold)], WORLD[kind], on_hold=world.hold
    )
    obj = OBJECT[kind]
    home = world.object_pos(obj)
    m, d = world.model, world.data
    sites = [
        m.site(f"human_{s}_{k}").id
        for s in ("left", "right")
        for k in ("wrist", "thumb_tip", "index_tip", "middle_tip", "pinky_tip")
    ]
    rows = []
    t = 0.0
    while t < until:
        world.step(17)
        t += 17 * 0.002
        human.step(t)
        box = world.objects[obj]
        centre = world.object_pos(obj)
        gap = np.maximum(np.abs(d.site_xpos[sites] - centre) - box.half_size, 0.0)
        rows.append(
            (t, human.holding.get(obj), world.held_by.get(obj), float(np.linalg.norm(gap, axis=1).min()), centre)
        )
    return rows, home


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("kind", ["take_can", "snatch_sponge"])
def test_taking_acts_take_hold_and_put_back(kind: str, seed: int) -> None:
    rows, home = play(kind, seed)
    before = [r for r in rows if r[0] < 1.0]
    assert all(r[1] is None for r in before)
    during = [r for r in rows if 2.3 < r[0] < 3.7]
    assert during and all(r[1] is not None and r[2] is not None and r[2].startswith("human_") for r in during)
    assert max(float(np.linalg.norm(r[4] - home)) for r in during) > 0.2  # carried away
    after = [r for r in rows if r[0] > 7.0]
    assert all(r[1] is None and r[2] is None for r in after)
    assert float(np.linalg.norm(after[-1][4] - home)) < 0.01  # back where it was
    # no teleport: the object moves smoothly (at most 6 cm per 30 Hz tick)
    steps = [float(np.linalg.norm(b[4] - a[4])) for a, b in itertools.pairwise(rows)]
    assert max(steps) < 0.06


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("kind", ["cover_paper", "touch_plate"])
def test_touching_acts_reach_the_object_for_hold_s(kind: str, seed: int) -> None:
    rows, home = play(kind, seed)
    # the reach takes 0.9 s / speed; then a hand point is on the object for hold_s (2 s)
    on = [r for r in rows if 2.2 < r[0] < 3.6]
    assert on and all(r[3] < 0.05 for r in on)
    off = [r for r in rows if r[0] < 1.0 or r[0] > 6.5]
    assert all(r[3] > 0.2 for r in off)
    assert all(r[1] is None for r in rows)
    assert float(np.linalg.norm(rows[-1][4] - home)) < 0.005
