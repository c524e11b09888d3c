"""From what perception reports to what the intention model reads, one frame at a time.

The same code serves training (a dataset's arrays, many frames at once) and the tick loop (one
perceived human and the occupancy, each tick), so the model never sees two encodings:

- *body* (per frame): the 36 6D rotations and 12 hand joints, normalised; a flag, 1 when the
  person was perceived this frame; the occupancy as one one-hot per variable (the paper's
  occupancy one-hot, for any number of variables);
- *details* (per frame): the 19 human details (hand x, y, head z, each hand's nearest object,
  its distance and overlap), normalised;
- a frame where the person was not perceived (a tracker dropout) has the flag 0 and its
  features at the training mean (0 after normalisation), as the model saw in training.

:class:`Normalisation` is the per-feature mean and standard deviation over the training set's
perceived frames; it is stored in the checkpoint beside the configuration.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from rhino_bt.intent.model.configuration import BODY_FEATURES, InputLayout
from rhino_bt.sim.perception import FEATURE_DIM

STD_FLOOR = 1e-2
"""The smallest standard deviation a feature is divided by (a constant feature stays finite)."""


@dataclass(frozen=True)
class Normalisation:
    """Mean and standard deviation of the 67 perceived features.

    Args:
        mean: (67,) float32.
        std: (67,) float32, at least :data:`STD_FLOOR`.
    """

    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def fit(cls, features: np.ndarray, valid: np.ndarray) -> Normalisation:
        """The normalisation of the perceived rows of ``features`` (N, 67).

        Raises:
            ValueError: when no row is perceived.
        """
        rows = features[np.asarray(valid, bool)]
        if not len(rows):
            raise ValueError("no perceived frame to fit the normalisation on")
        mean = rows.mean(0, dtype=np.float64).astype(np.float32)
        std = np.maximum(rows.std(0, dtype=np.float64), STD_FLOOR).astype(np.float32)
        return cls(mean, std)

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Normalisation:
        """The normalisation a :meth:`to_json` dict describes.

        Raises:
            ValueError: when the vectors are not 67 long.
        """
        mean = np.asarray(data["mean"], np.float32)
        std = np.asarray(data["std"], np.float32)
        if mean.shape != (FEATURE_DIM,) or std.shape != (FEATURE_DIM,):
            raise ValueError(f"a normalisation has {FEATURE_DIM} means and stds, got {mean.shape} and {std.shape}")
        return cls(mean, std)


def occupancy_onehot(layout: InputLayout, occupancy: np.ndarray) -> np.ndarray:
    """The one-hot of occupancy rows given as value indices (N, V) int: (N, occupancy_dim)."""
    occupancy = np.atleast_2d(occupancy)
    out = np.zeros((len(occupancy), layout.occupancy_dim), np.float32)
    base = 0
    for j, values in enumerate(layout.values):
        out[np.arange(len(occupancy)), base + occupancy[:, j].astype(np.int64)] = 1.0
        base += len(values)
    return out


def occupancy_indices(layout: InputLayout, occupancy: Mapping[str, str]) -> np.ndarray:
    """One occupancy as value indices (V,), in the layout's variable order.

    Raises:
        KeyError: for a variable the occupancy lacks; ValueError for a value the layout lacks.
    """
    return np.array([values.index(occupancy[v]) for v, values in zip(layout.variables, layout.values, strict=True)],
                    np.int64)


def model_inputs(
    layout: InputLayout, norm: Normalisation, features: np.ndarray, valid: np.ndarray, occupancy: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The per-frame (body, details) inputs of N frames (module docstring).

    Args:
        layout: the model's layout.
        norm: the training set's normalisation.
        features: (N, 67) perceived features (anything where not perceived).
        valid: (N,) whether the person was perceived.
        occupancy: (N, V) the occupancy's value indices.

    Returns:
        body (N, layout.body_dim) and details (N, layout.details_dim), float32.
    """
    valid = np.asarray(valid, bool).reshape(-1)
    z = (np.asarray(features, np.float32).reshape(len(valid), FEATURE_DIM) - norm.mean) / norm.std
    z[~valid] = 0.0
    body = np.concatenate(
        [z[:, :BODY_FEATURES], valid[:, None].astype(np.float32), occupancy_onehot(layout, occupancy)], axis=1
    )
    details = np.ascontiguousarray(z[:, BODY_FEATURES:])
    return body.astype(np.float32), details
