"""Acceptance: every pair of intentions of a scenario looks different to perception.

For each scenario, three held-out people (seeds 10, 11, 12) perform every intention of the
scenario (idle and cancel included) for 3 s each in the stand-in scene; 10 frames from the
middle of each gesture (30 % to 80 % of its hold) are turned into the 67 human features of
:func:`rhino_bt.sim.perception.feature_vector`. Leave-one-person-out 1-nearest-neighbour
classification (Euclidean, raw features; train on two people, test on the third) must put
*every* test frame in its own intention: no frame of one intention is closer to a frame of
another intention of the other two people than to its own. This is stricter than pairwise
separability, which it implies. A margin guards against near ties: for every test frame, the
nearest other-intention frame is at least ``MARGIN`` times farther than the nearest
same-intention frame.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import mujoco
import numpy as np
import pytest

from rhino_bt.dsl import load_scenario
from rhino_bt.scenario import IntentionEvent
from rhino_bt.sim.human import LeaderHuman, Person, add_human, stand_in_scene
from rhino_bt.sim.perception import SCENARIO_OBJECTS, feature_vector

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
SEEDS = (10, 11, 12)
HOLD_S = 3.0
FRAMES = 10
MARGIN = 1.25


def record(scenario: str, intentions: list[str], seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Mid-gesture feature vectors of every intention, performed by the person of ``seed``."""
    person = Person.sample(seed)
    spec = stand_in_scene(scenario)
    add_human(spec, person)
    model = spec.compile()
    xs, ys = [], []
    for intention in intentions:
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        human = LeaderHuman(model, data, person, [IntentionEvent(1.0, intention, HOLD_S)], scenario)
        human.step(0.0)
        for t in np.linspace(1.0 + 0.3 * HOLD_S, 1.0 + 0.8 * HOLD_S, FRAMES):
            human.step(float(t))
            obs = human.observe()
            assert obs is not None
            xs.append(feature_vector(obs, SCENARIO_OBJECTS[scenario]))
            ys.append(intention)
    return np.array(xs), np.array(ys)


@pytest.mark.parametrize("scenario", ["dining", "office"])
def test_leave_one_person_out_nearest_neighbour_separates_every_intention(scenario: str) -> None:
    intentions = list(load_scenario(SCENARIOS / f"{scenario}.yaml").intentions)
    data = {seed: record(scenario, intentions, seed) for seed in SEEDS}
    confusion: Counter[tuple[str, str, int]] = Counter()
    worst = (np.inf, "", "")
    for test in SEEDS:
        x_tr = np.concatenate([data[s][0] for s in SEEDS if s != test])
        y_tr = np.concatenate([data[s][1] for s in SEEDS if s != test])
        x_te, y_te = data[test]
        dist = np.linalg.norm(x_te[:, None, :] - x_tr[None, :, :], axis=2)
        same = np.where(y_tr[None, :] == y_te[:, None], dist, np.inf).min(1)
        other_d = np.where(y_tr[None, :] != y_te[:, None], dist, np.inf)
        other = other_d.min(1)
        for i, label in enumerate(y_te):
            predicted = y_tr[int(np.argmin(dist[i]))]
            if predicted != label:
                confusion[(str(label), str(predicted), test)] += 1
            ratio = float(other[i] / max(same[i], 1e-9))
            if ratio < worst[0]:
                worst = (ratio, str(label), str(y_tr[int(np.argmin(other_d[i]))]))
    report = ", ".join(f"{a} -> {b} (test person {s}): {n}" for (a, b, s), n in confusion.most_common())
    assert not confusion, f"{scenario}: confused frames: {report}"
    assert worst[0] >= MARGIN, f"{scenario}: near tie {worst[1]} vs {worst[2]}: ratio {worst[0]:.2f} < {MARGIN}"
