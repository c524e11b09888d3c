"""The motion metrics against cases worked out by hand: the Fréchet distance of identical sets is
0 and of Gaussians matches its closed form (commuting covariances or not); Diversity and
MModality of equidistant latents are that distance; JPE of a clip against itself is 0, of a finger
joint turned by an angle is the chord its one moving point draws, and grows with an elbow
offset."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rhino_bt.eval.motion_metrics import (
    FINGER_JOINTS,
    HandPoints,
    diversity,
    frechet_distance,
    gaussian_frechet,
    multimodality,
    symmetric_sqrt,
    trace_sqrt_product,
)
from rhino_bt.policies.diffusion.storage import motion_joints
from rhino_bt.robots.h1 import PROFILES

JOINTS = motion_joints(PROFILES["h1"])


def _spd(rng: np.random.Generator, d: int) -> np.ndarray:
    a = rng.normal(size=(d, d))
    return a @ a.T + 0.1 * np.eye(d)


def test_the_symmetric_square_root_squares_back() -> None:
    sigma = _spd(np.random.default_rng(0), 6)
    root = symmetric_sqrt(sigma)
    assert np.allclose(root @ root, sigma) and np.allclose(root, root.T)
    assert np.all(np.linalg.eigvalsh(root) > 0)


def test_the_trace_of_the_square_root_of_a_product_is_that_of_a_true_square_root() -> None:
    rng = np.random.default_rng(1)
    s1, s2 = _spd(rng, 5), _spd(rng, 5)
    assert not np.allclose(s1 @ s2, s2 @ s1)  # they do not commute: the product is not symmetric
    # A square root of s1 s2 built independently: s1^½ (s1^½ s2 s1^½)^½ s1^-½ squares to s1 s2.
    r1 = symmetric_sqrt(s1)
    root = r1 @ symmetric_sqrt(r1 @ s2 @ r1) @ np.linalg.inv(r1)
    assert np.allclose(root @ root, s1 @ s2)
    assert trace_sqrt_product(s1, s2) == pytest.approx(np.trace(root), rel=1e-9)
    assert trace_sqrt_product(s1, s2) == pytest.approx(trace_sqrt_product(s2, s1), rel=1e-9)


def test_the_frechet_distance_of_diagonal_gaussians_is_the_closed_form() -> None:
    mu1, mu2 = np.array([0.0, 1.0, 2.0]), np.array([1.0, 1.0, -1.0])
    sd1, sd2 = np.array([1.0, 2.0, 0.5]), np.array([3.0, 2.0, 1.5])
    expected = float(np.sum((mu1 - mu2) ** 2) + np.sum((sd1 - sd2) ** 2))  # 1 + 9 + 4 + 0 + 1
    assert expected == 15.0
    assert gaussian_frechet(mu1, np.diag(sd1**2), mu2, np.diag(sd2**2)) == pytest.approx(expected, rel=1e-12)


def test_the_frechet_distance_of_a_set_with_itself_is_zero_and_of_a_shifted_gaussian_its_shift() -> None:
    rng = np.random.default_rng(2)
    cov = _spd(rng, 4)
    real = rng.multivariate_normal(np.zeros(4), cov, size=20_000)
    assert frechet_distance(real, real) == pytest.approx(0.0, abs=1e-8)
    shift = np.array([1.0, -2.0, 0.0, 0.5])
    assert frechet_distance(real, real + shift) == pytest.approx(float(shift @ shift), rel=1e-9)
    other = rng.multivariate_normal(shift, 4 * cov, size=20_000)  # Σ2 = 4 Σ1: Tr((Σ1 Σ2)^½) = 2 Tr(Σ1)
    closed = float(shift @ shift + np.trace(cov) + 4 * np.trace(cov) - 2 * 2 * np.trace(cov))
    assert frechet_distance(real, other) == pytest.approx(closed, rel=0.05)
    with pytest.raises(ValueError, match="at least 2 latents"):
        frechet_distance(real[:1], real)


def test_diversity_and_mmodality_of_equidistant_latents_are_that_distance() -> None:
    simplex = np.eye(5) * 3.0 / math.sqrt(2)  # any two distinct rows are 3 apart
    assert diversity(simplex) == pytest.approx(3.0)
    assert diversity(np.ones((7, 4))) == 0.0
    assert diversity(simplex, seed=1) == pytest.approx(3.0)
    windows = np.stack([simplex, 2 * simplex, np.zeros((5, 5))])  # 3, 6 and 0 apart
    assert multimodality(windows) == pytest.approx(3.0)
    rng = np.random.default_rng(3)
    spread = rng.normal(size=(400, 8))
    assert diversity(spread, seed=4) == diversity(spread, seed=4) != diversity(spread, seed=5)  # seeded
    with pytest.raises(ValueError, match="samples >= 2"):
        multimodality(simplex[None, :1])


def test_jpe_of_a_clip_against_itself_is_zero_and_of_a_turned_finger_its_chord() -> None:
    hands = HandPoints(JOINTS)
    rng = np.random.default_rng(4)
    clip = rng.uniform(-0.3, 0.3, size=(3, 10, len(JOINTS)))
    assert hands.points(clip).shape == (3, 10, 2 + len(FINGER_JOINTS), 3)
    assert hands.jpe_mm(clip, clip) == 0.0
    turned = clip.copy()
    delta = 0.4
    turned[..., JOINTS.index("L_index_proximal_joint")] += delta
    # Only the index's intermediate joint moves, on a circle about the proximal joint's axis (its
    # body's z): the radius is the link's offset (-0.0024229, -0.032041, -0.001) off that axis.
    link = math.hypot(-0.0024229, -0.032041)
    chord = 2 * link * math.sin(delta / 2)
    assert hands.jpe_mm(turned, clip) == pytest.approx(1000 * chord / 26, rel=1e-6)


def test_jpe_grows_with_an_elbow_offset_and_counts_the_wrist_once() -> None:
    hands = HandPoints(JOINTS)
    clip = np.zeros((1, 10, len(JOINTS)))
    clip[..., JOINTS.index("left_elbow_joint")] = 1.0
    errors = []
    for delta in (0.05, 0.1, 0.2, 0.4):
        bent = clip.copy()
        bent[..., JOINTS.index("left_elbow_joint")] += delta
        errors.append(hands.jpe_mm(bent, clip))
        points, real = hands.points(bent), hands.points(clip)
        wrist = np.linalg.norm(points[..., 0, :] - real[..., 0, :], axis=-1)
        forearm = math.dist((0.0, 0.0, 0.0), (0.2605, 0.0, -0.0185))  # elbow to wrist, the elbow's axis normal
        assert wrist == pytest.approx(2 * forearm * math.sin(delta / 2), rel=1e-6)
        assert np.allclose(points[..., 1, :], real[..., 1, :])  # the right wrist did not move
    assert errors == sorted(errors) and errors[0] > 0
    with pytest.raises(ValueError, match="one shape"):
        hands.jpe_mm(clip, clip[:, :5])
