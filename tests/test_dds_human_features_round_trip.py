"""The perceived human's features survive the DDS message, and are paired with the hand points by stamp.

The bridge encodes a frame with ``features_message`` / ``hands_message``, the backend's adapter
decodes with ``features_of`` / ``points_of`` and pairs the two by stamp (``StampPairing``); here
the bytes go through Cyclone's serializer, no network. float32 on the wire: what comes back is the
float32 of what was sent, and the learned model's feature vector (float32 itself) is identical.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import DDS_INSTALL, import_or_missing

from rhino_bt.backends.perception import StampPairing
from rhino_bt.signals import HumanFeatures, HumanObservation
from rhino_bt.sim.perception import SCENARIO_OBJECTS, feature_vector

import_or_missing("cyclonedds", DDS_INSTALL)

from rhino_bt.backends.h1_dds import messages as M  # noqa: E402

OBJECTS = SCENARIO_OBJECTS["dining"]


def perceived(seed: int, nearest: tuple[str | None, str | None] = ("plate", None)) -> HumanObservation:
    """A perceived human with every feature set to something distinct (random, seeded)."""
    rng = np.random.default_rng(seed)
    features = HumanFeatures(
        rotations_6d=rng.normal(size=(6, 6)),
        hand_joints=rng.uniform(0.0, 1.7, size=12),
        hand_xy=rng.normal(0.4, 0.2, size=(2, 2)),
        head_z=float(rng.uniform(0.3, 0.7)),
        nearest_object=nearest,
        nearest_distance=rng.uniform(0.0, 0.5, size=2),
        nearest_iou=rng.uniform(0.0, 1.0, size=2),
    )
    return HumanObservation(rng.normal(0.5, 0.2, size=(10, 3)), features)


def over_the_wire(msg: M.HumanFeatures_) -> M.HumanFeatures_:
    """The message as a reader gets it: serialized and deserialized by Cyclone."""
    back: M.HumanFeatures_ = M.HumanFeatures_.deserialize(msg.serialize())
    return back


def as_float32(f: HumanFeatures) -> dict[str, np.ndarray]:
    return {
        "rotations_6d": np.float32(f.rotations_6d), "hand_joints": np.float32(f.hand_joints),
        "hand_xy": np.float32(f.hand_xy), "head_z": np.asarray(f.head_z, dtype=np.float32),
        "nearest_distance": np.float32(f.nearest_distance), "nearest_iou": np.float32(f.nearest_iou),
    }


def test_wire_name_and_members() -> None:
    assert M.HumanFeatures_.__idl_typename__.replace(".", "::") == "rhino_bt::msg::dds_::HumanFeatures_"
    assert list(M.HumanFeatures_.__dataclass_fields__) == [
        "stamp", "valid", "rotations_6d", "hand_joints", "hand_xy", "head_z", "nearest_object",
        "nearest_distance", "nearest_iou",
    ]
    assert M.TOPIC_HUMAN_FEATURES == "rt/rhino/human_features"
    assert M.TOPIC_HUMAN == "rt/rhino/human_hands"  # the safety guard's topic is unchanged


@pytest.mark.parametrize(
    "nearest", [("plate", None), (None, "sponge"), ("can", "tissue_box"), (None, None)]
)
def test_features_round_trip_through_the_message(nearest: tuple[str | None, str | None]) -> None:
    obs = perceived(3, nearest)
    assert obs.features is not None
    msg = over_the_wire(M.features_message(12.25, obs))
    assert msg.stamp == 12.25 and msg.valid == 1
    back = M.features_of(msg)
    assert back is not None
    assert back.nearest_object == nearest
    for name, sent in as_float32(obs.features).items():
        got = getattr(back, name)
        assert np.shape(got) == np.shape(getattr(obs.features, name)), name
        assert np.array_equal(np.float32(got), sent), name
    # What the learned intention model reads is the same vector, bit for bit.
    vector = feature_vector(HumanObservation(obs.hand_points, back), OBJECTS)
    assert np.array_equal(vector, feature_vector(obs, OBJECTS))


def test_hand_points_round_trip_through_their_message() -> None:
    obs = perceived(4)
    msg = M.HumanHands_.deserialize(M.hands_message(3.5, obs).serialize())
    assert msg.stamp == 3.5 and msg.valid == 1
    points = M.points_of(msg)
    assert points is not None and points.shape == (10, 3)
    assert np.array_equal(np.float32(points), np.float32(obs.hand_points))


def test_no_human_and_no_features_are_invalid_messages() -> None:
    assert M.points_of(M.hands_message(1.0, None)) is None
    assert M.features_of(over_the_wire(M.features_message(1.0, None))) is None
    without = HumanObservation(perceived(5).hand_points)  # points only (the dry stand-in's kind)
    assert M.features_of(over_the_wire(M.features_message(1.0, without))) is None
    assert M.points_of(M.hands_message(1.0, without)) is not None


def test_wrong_sizes_are_refused() -> None:
    obs = perceived(6)
    assert obs.features is not None
    bad = HumanObservation(obs.hand_points, HumanFeatures(
        obs.features.rotations_6d[:5], obs.features.hand_joints, obs.features.hand_xy, obs.features.head_z,
        obs.features.nearest_object, obs.features.nearest_distance, obs.features.nearest_iou,
    ))
    with pytest.raises(ValueError, match="expected 36 values"):
        M.features_message(0.0, bad)


def decoded(stamp: float, obs: HumanObservation | None) -> tuple[np.ndarray | None, HumanFeatures | None]:
    """A frame as the adapter takes it: both messages through the wire and decoded."""
    hands = M.HumanHands_.deserialize(M.hands_message(stamp, obs).serialize())
    return M.points_of(hands), M.features_of(over_the_wire(M.features_message(stamp, obs)))


def test_pairing_matches_features_to_the_points_of_their_stamp() -> None:
    pairing = StampPairing()
    assert pairing.current() is None  # nothing yet
    a, b = perceived(7), perceived(8)
    points_a, features_a = decoded(1.0, a)
    points_b, features_b = decoded(1.0 + 1 / 30, b)
    # Features before their points (as the bridge publishes): paired at once.
    pairing.features(1.0, features_a)
    pairing.hands(1.0, points_a, received_at=10.0)
    now = pairing.current()
    assert now is not None and now.observation is not None
    assert now.stamp == 1.0 and now.received_at == 10.0
    assert now.observation.features is features_a
    # The next frame's points before its features: points only, then paired when they come.
    pairing.hands(1.0 + 1 / 30, points_b, received_at=10.03)
    now = pairing.current()
    assert now is not None and now.observation is not None
    assert now.observation.features is None  # features of another stamp (a's) are not used
    assert points_b is not None and np.array_equal(now.observation.hand_points, points_b)
    pairing.features(1.0 + 1 / 30, features_b)
    now = pairing.current()
    assert now is not None and now.observation is not None
    assert now.observation.features is features_b
    assert now.received_at == 10.03  # the age is the points'


def test_pairing_reports_a_lost_human_and_forgets_old_features() -> None:
    pairing = StampPairing(depth=2)
    obs = perceived(9)
    for k in range(3):
        pairing.features(float(k), decoded(float(k), obs)[1])
    pairing.hands(0.0, decoded(0.0, obs)[0], received_at=1.0)
    now = pairing.current()
    assert now is not None and now.observation is not None
    assert now.observation.features is None  # frame 0's features were dropped (depth 2)
    pairing.hands(2.0, None, received_at=1.1)  # valid 0: no human in this frame
    now = pairing.current()
    assert now is not None and now.observation is None and now.stamp == 2.0
    assert now.age_s(now=1.6) == pytest.approx(0.5)
