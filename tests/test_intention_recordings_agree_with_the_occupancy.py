"""``rhino-bt record intention`` shows the person as the whole runs do: the cap in hand while the
occupancy says the person has it (office: ``cap: human``), the handing gesture in either state
(empty-handed while the cap is on the rack: a request the planner refuses), and besides the
gestures, idle activities (moments without perception among them)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rhino_bt.cli import main
from rhino_bt.intent.model.frames import IntentionFrames


def test_office_shows_the_handing_gesture_with_and_without_the_cap(tmp_path: Path) -> None:
    out = tmp_path / "office"
    assert main(["record", "intention", "--scenario", "office", "--people", "0-5", "--minutes", "2", "--jobs", "2",
                 "--out", str(out)]) == 0
    frames = IntentionFrames.load(out, ("train", "validation"))
    layout = frames.layout
    cap = layout.variables.index("cap")
    human = layout.values[cap].index("human")
    handing = frames.label == layout.classes.index("handing_cap")
    with_cap = frames.occupancy[:, cap] == human
    assert (handing & with_cap).any() and (handing & ~with_cap).any()
    assert (frames.label[with_cap] != layout.classes.index("handing_cap")).any()  # other gestures, cap in hand
    # perception lost for whole moments, not only the tracker's one- or two-frame dropouts
    gaps = np.diff(np.flatnonzero(np.diff(np.r_[1, frames.valid.astype(int), 1]) != 0))[::2]
    assert gaps.size and gaps.max() >= 10


def test_what_the_occupancy_puts_in_a_robot_hand_is_recorded_in_it_at_rest_or_over_the_table() -> None:
    from rhino_bt.eval.rig import build_rig
    from rhino_bt.eval.support import resolve_scenario
    from rhino_bt.record.intention import robot_held

    rng = np.random.default_rng(0)
    for scenario, state, objects in (
        ("office", {"left": "empty", "right": "stamp", "lamp": "on", "cap": "rack"}, ("stamp",)),
        ("dining", {"left": "plate", "right": "can"}, ("plate", "can")),
    ):
        rig = build_rig(resolve_scenario(scenario), layout=3, person=0, holding={})
        rest = rig.world.robot_q().copy()
        table = {name: rig.world.object_pos(name).copy() for name in objects}
        rest_palm = {side: rig.world.palm_pos(side).copy() for side in ("left", "right")}
        raised = 0
        for _ in range(10):
            q, held = robot_held(rig, state, {}, rng, rest)
            assert set(held) == set(objects)
            assert np.allclose(rig.world.robot_q(), q)  # the robot is put at the pose returned
            for name, pos in held.items():
                side = "right" if state["right"] == name else "left"
                # in the hand (within a grasp's reach of its palm), not on the table where it stands
                assert np.linalg.norm(pos - rig.world.palm_pos(side)) < 0.11
                off = pos - table[name]
                assert abs(off[2]) > 0.02 or np.linalg.norm(off[:2]) > 0.1
                raised += rig.world.palm_pos(side)[2] > rest_palm[side][2] + 0.05
        assert 0 < raised < 10 * len(objects)  # at rest in some segments, over the table in others
        q, held = robot_held(rig, state, {"can": "right"}, rng, rest)
        assert held.keys() == set(objects) - {"can"}  # what the person holds is not in a robot hand
