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

:class:`~rhino_bt.normalisation.Normalisation` is the per-feature mean and standard deviation
over the training set's perceived frames (:meth:`IntentionFrames.fit_normalisation
<rhino_bt.intent.model.frames.IntentionFrames.fit_normalisation>`); it is stored in the
checkpoint beside the configuration, as ``{"mean": [...], "std": [...]}`` of the 67 features.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from rhino_bt.intent.model.configuration import BODY_FEATURES, InputLayout
from rhino_bt.normalisation import Normalisation
from rhino_bt.sim.perception import FEATURE_DIM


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
    z = norm.normalise(np.asarray(features, np.float32).reshape(len(valid), FEATURE_DIM))
    z[~valid] = 0.0
    body = np.concatenate(
        [z[:, :BODY_FEATURES], valid[:, None].astype(np.float32), occupancy_onehot(layout, occupancy)], axis=1
    )
    details = np.ascontiguousarray(z[:, BODY_FEATURES:])
    return body.astype(np.float32), details
