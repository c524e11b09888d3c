"""The interactive-motion metrics of the RHINO paper: FID, JPE, Diversity and MModality.

A generated motion is the robot's next ``horizon`` frames of arm and hand joints; the real one is
what the expert did after the same history. Two of the metrics compare a generated clip with its
real one, two describe a set of clips; all but JPE are distances between the clips' latents (the
features of :class:`~rhino_bt.eval.motion_encoder.MotionEncoder`):

- **FID** (:func:`frechet_distance`): the Fréchet distance between Gaussians fitted to the real
  clips' latents and to the generated ones, ``|μ1 - μ2|² + Tr(Σ1 + Σ2 - 2 (Σ1 Σ2)^½)``. The
  trace of the square root is taken through a symmetric form (:func:`trace_sqrt_product`):
  ``Σ1 Σ2`` is similar to ``Σ1^½ Σ2 Σ1^½``, which is symmetric and positive semi-definite, so
  its eigenvalues are real and non-negative and ``Tr((Σ1 Σ2)^½)`` is the sum of their square
  roots (numpy's ``eigh`` twice; no scipy). Lower is better; 0 for identical sets.
- **JPE** (:class:`HandPoints`, :meth:`HandPoints.jpe_mm`): the mean Euclidean error, in mm,
  of points of the robot's hands through the H1's forward kinematics (pinocchio, the model
  MuJoCo runs: :class:`~rhino_bt.robots.kinematics.H1Kinematics`), as the released code
  measures "wrist origins + finger joints relative to the wrist": per frame the 2 wrist
  origins (the ``left_hand_joint`` and ``right_hand_joint`` origins, the wrist-roll joints at
  the end of the forearms) and the 24 finger joint origins (per hand: the thumb's yaw, pitch,
  intermediate and distal joints and the index, middle, ring and pinky proximal and
  intermediate joints), each finger point minus its own wrist's origin, so that a hand that is
  in the wrong place is counted once (at the wrist) and the fingers count for how the hand is
  turned and closed. The mean is over windows, frames and the 26 points. Every point is a
  joint origin of the same rigid base, so the frame they are expressed in (pinocchio's world)
  does not change a distance.
- **Diversity** (:func:`diversity`): the mean latent distance of :data:`DIVERSITY_PAIRS` (300)
  random pairs of distinct clips of a set (seeded, so every row of a table draws the same
  pairs of windows). A model's should be close to the real clips'.
- **MModality** (:func:`multimodality`): for each of a set of windows (an intention and a human
  motion), :data:`MMODALITY_SAMPLES` (20) generated clips; the mean latent distance of
  :data:`MMODALITY_PAIRS` (10) random pairs of them, averaged over the windows: how much the
  generation varies for one condition. Only a sampling model has one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from rhino_bt.robots import h1
from rhino_bt.robots.kinematics import H1Kinematics

DIVERSITY_PAIRS = 300
"""The random pairs of clips Diversity averages over (the paper's)."""
MMODALITY_SAMPLES = 20
"""Generated clips per window for MModality (the paper's)."""
MMODALITY_PAIRS = 10
"""Random pairs of those clips per window (the paper's)."""
WRISTS = ("left_hand_joint", "right_hand_joint")
"""The joints whose origins are the wrists (the wrist-roll joints)."""
FINGER_JOINTS = tuple(
    f"{side}_{joint}_joint"
    for side in ("L", "R")
    for joint in ("thumb_proximal_yaw", "thumb_proximal_pitch", "thumb_intermediate", "thumb_distal",
                  "index_proximal", "index_intermediate", "middle_proximal", "middle_intermediate",
                  "ring_proximal", "ring_intermediate", "pinky_proximal", "pinky_intermediate")
)
"""The finger joints whose origins JPE measures, left hand first (12 per hand)."""


def symmetric_sqrt(matrix: np.ndarray) -> np.ndarray:
    """The square root of a symmetric positive semi-definite matrix, through its eigenvectors.

    Args:
        matrix: (D, D), symmetric (the mean with its transpose is used); eigenvalues below 0
            (rounding) are taken as 0.

    Returns:
        (D, D) symmetric ``R`` with ``R @ R = matrix``.
    """
    sym = (np.asarray(matrix, np.float64) + np.asarray(matrix, np.float64).T) / 2
    values, vectors = np.linalg.eigh(sym)
    out: np.ndarray = (vectors * np.sqrt(np.clip(values, 0.0, None))) @ vectors.T
    return out


def trace_sqrt_product(sigma1: np.ndarray, sigma2: np.ndarray) -> float:
    """``Tr((Σ1 Σ2)^½)`` of two covariance matrices, through the symmetric ``Σ1^½ Σ2 Σ1^½``.

    Args:
        sigma1: (D, D) symmetric positive semi-definite.
        sigma2: (D, D) symmetric positive semi-definite.

    Returns:
        The trace (non-negative).
    """
    root = symmetric_sqrt(sigma1)
    inner = root @ np.asarray(sigma2, np.float64) @ root
    values = np.linalg.eigvalsh((inner + inner.T) / 2)
    return float(np.sqrt(np.clip(values, 0.0, None)).sum())


def gaussian_frechet(mu1: np.ndarray, sigma1: np.ndarray, mu2: np.ndarray, sigma2: np.ndarray) -> float:
    """The Fréchet (2-Wasserstein squared) distance of two Gaussians.

    Args:
        mu1: (D,) the first mean.
        sigma1: (D, D) its covariance.
        mu2: (D,) the second mean.
        sigma2: (D, D) its covariance.

    Returns:
        ``|μ1 - μ2|² + Tr(Σ1) + Tr(Σ2) - 2 Tr((Σ1 Σ2)^½)``, at least 0.
    """
    diff = np.asarray(mu1, np.float64) - np.asarray(mu2, np.float64)
    value = float(diff @ diff + np.trace(sigma1) + np.trace(sigma2) - 2 * trace_sqrt_product(sigma1, sigma2))
    return max(value, 0.0)


def frechet_distance(real: np.ndarray, generated: np.ndarray) -> float:
    """FID: the Fréchet distance of Gaussians fitted to two sets of latents (module docstring).

    Args:
        real: (N, D) the real clips' latents.
        generated: (M, D) the generated clips' latents.

    Returns:
        The distance (0 for the same set).

    Raises:
        ValueError: for sets of fewer than 2 rows or of other widths.
    """
    a, b = np.asarray(real, np.float64), np.asarray(generated, np.float64)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1] or len(a) < 2 or len(b) < 2:
        raise ValueError(f"FID takes two sets of at least 2 latents of one width, got {a.shape} and {b.shape}")
    return gaussian_frechet(a.mean(0), np.cov(a, rowvar=False), b.mean(0), np.cov(b, rowvar=False))


def _distinct_pairs(rng: np.random.Generator, n: int, pairs: int) -> tuple[np.ndarray, np.ndarray]:
    first = rng.integers(n, size=pairs)
    second = (first + rng.integers(1, n, size=pairs)) % n
    return first, second


def diversity(latents: np.ndarray, pairs: int = DIVERSITY_PAIRS, seed: int = 0) -> float:
    """Diversity: the mean distance of ``pairs`` random pairs of distinct clips (module docstring).

    Args:
        latents: (N, D), N >= 2.
        pairs: the pairs drawn.
        seed: the draw's seed (the same seed and N draw the same pairs).

    Returns:
        The mean Euclidean distance.

    Raises:
        ValueError: for fewer than 2 clips.
    """
    z = np.asarray(latents, np.float64)
    if z.ndim != 2 or len(z) < 2:
        raise ValueError(f"Diversity takes at least 2 latents (N, D), got {z.shape}")
    first, second = _distinct_pairs(np.random.default_rng(seed), len(z), pairs)
    return float(np.linalg.norm(z[first] - z[second], axis=1).mean())


def multimodality(latents: np.ndarray, pairs: int = MMODALITY_PAIRS, seed: int = 0) -> float:
    """MModality: per window the mean distance of ``pairs`` random pairs of its samples, averaged.

    Args:
        latents: (W, S, D): S >= 2 generated clips of each of W windows.
        pairs: the pairs drawn per window.
        seed: the draw's seed.

    Returns:
        The mean over windows.

    Raises:
        ValueError: for no window or fewer than 2 samples a window.
    """
    z = np.asarray(latents, np.float64)
    if z.ndim != 3 or len(z) < 1 or z.shape[1] < 2:
        raise ValueError(f"MModality takes (windows, samples >= 2, D) latents, got {z.shape}")
    rng = np.random.default_rng(seed)
    means = []
    for window in z:
        first, second = _distinct_pairs(rng, len(window), pairs)
        means.append(np.linalg.norm(window[first] - window[second], axis=1).mean())
    return float(np.mean(means))


class HandPoints:
    """The points JPE measures, through the H1's forward kinematics (module docstring).

    Args:
        joints: the joints of a motion model's frame, in its order (a subset of the H1 profile's;
            the others, the head's, are held at 0: they move no hand).
        kinematics: the H1's (default: the repository's model).

    Raises:
        ValueError: for a joint the H1 lacks.
    """

    def __init__(self, joints: Sequence[str], kinematics: H1Kinematics | None = None) -> None:
        missing = [j for j in joints if j not in h1.JOINT_NAMES]
        if missing:
            raise ValueError(f"the H1 has no joints {missing}")
        self.kinematics = kinematics or H1Kinematics()
        self.columns = np.array([h1.JOINT_NAMES.index(j) for j in joints], np.int64)
        names = list(self.kinematics.model.names)
        self._wrists = [names.index(j) for j in WRISTS]
        self._fingers = [names.index(j) for j in FINGER_JOINTS]
        self._side = np.repeat([0, 1], len(FINGER_JOINTS) // 2)

    @property
    def count(self) -> int:
        """Points per frame: the 2 wrists and the 24 finger joints."""
        return len(self._wrists) + len(self._fingers)

    def points(self, frames: np.ndarray) -> np.ndarray:
        """The points of frames of joints.

        Args:
            frames: (..., J) joints in the order given at construction.

        Returns:
            (..., 26, 3) in metres: the left and right wrist origins, then the left hand's 12
            finger joint origins minus the left wrist's and the right hand's minus the right
            wrist's.
        """
        array = np.asarray(frames, np.float64)
        flat = array.reshape(-1, array.shape[-1])
        model, data = self.kinematics.model, self.kinematics.data
        q = np.zeros(len(h1.JOINT_NAMES))
        out = np.empty((len(flat), self.count, 3))
        for n, row in enumerate(flat):
            q[self.columns] = row
            pin.forwardKinematics(model, data, self.kinematics.pin_q(q))
            wrists = np.array([data.oMi[i].translation for i in self._wrists])
            fingers = np.array([data.oMi[i].translation for i in self._fingers]) - wrists[self._side]
            out[n, :2] = wrists
            out[n, 2:] = fingers
        return out.reshape(*array.shape[:-1], self.count, 3)

    def jpe_mm(self, generated: np.ndarray, real: np.ndarray) -> float:
        """JPE: the mean distance between the points of generated and real frames, in mm.

        Args:
            generated: (..., J) joints.
            real: (..., J) joints, of the same shape.

        Returns:
            The mean over every frame and point.

        Raises:
            ValueError: for arrays of other shapes.
        """
        if np.shape(generated) != np.shape(real):
            raise ValueError(f"JPE compares frames of one shape, got {np.shape(generated)} and {np.shape(real)}")
        return self.jpe_of_points(self.points(generated), self.points(real))

    @staticmethod
    def jpe_of_points(generated: np.ndarray, real: np.ndarray) -> float:
        """JPE of points already computed (:meth:`points`): the mean distance, in mm.

        Args:
            generated: (..., P, 3) metres.
            real: (..., P, 3) metres, of the same shape.

        Returns:
            The mean Euclidean distance times 1000.
        """
        return float(np.linalg.norm(np.asarray(generated) - np.asarray(real), axis=-1).mean() * 1000.0)
