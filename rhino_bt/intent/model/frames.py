"""Intention datasets as the model reads them: every frame's inputs, and windows over them.

An intention recording (``rhino-bt record intention``, docs/datasets.md) is a directory of
one-minute files, each a person showing gestures with a label per frame. :class:`IntentionFrames`
loads the files of some splits into one table, in manifest order:

- ``features`` (N, 67), ``valid`` (N,), ``occupancy`` (N, V) value indices, ``label`` (N,): the
  files' arrays, end to end;
- ``starts`` (N,): the index of the first frame of each frame's file, so a window never reaches
  into the file before;
- ``people`` (N,): each frame's person seed (for per-person figures).

A *window* ending at frame ``k`` is the ``history`` frames up to and including ``k``; before the
file's start it repeats the file's first frame, as the tick loop does before it has seen a whole
history (:class:`rhino_bt.intent.learned.LearnedIntentionSource`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rhino_bt.datasets.format import DatasetError, Manifest, open_episode
from rhino_bt.intent.model.configuration import InputLayout
from rhino_bt.intent.model.features import model_inputs
from rhino_bt.normalisation import Normalisation
from rhino_bt.sim.perception import FEATURE_DIM


@dataclass
class IntentionFrames:
    """The frames of an intention dataset (module docstring).

    Args:
        layout: the scenario's classes, objects and occupancy, as recorded.
        features, valid, occupancy, label, starts, people: the table's columns.
        files: the files loaded, in order.
    """

    layout: InputLayout
    features: np.ndarray
    valid: np.ndarray
    occupancy: np.ndarray
    label: np.ndarray
    starts: np.ndarray
    people: np.ndarray
    files: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.label)

    @classmethod
    def load(cls, directory: Path, splits: Sequence[str] = ("train",)) -> IntentionFrames:
        """Load the files of ``splits`` from a recorded directory.

        Raises:
            rhino_bt.datasets.format.DatasetError: when the directory is not an intention
                recording, holds none of those splits, or its files disagree on the layout.
        """
        manifest = Manifest.load(directory)
        if manifest.kind != "intention":
            raise DatasetError(f"{directory}: a {manifest.kind} recording; train intention needs an intention "
                               "recording (rhino-bt record intention)")
        entries = [f for f in manifest.files if f.split in splits]
        if not entries:
            raise DatasetError(f"{directory}: no files in the {'/'.join(splits)} split(s)")
        columns: dict[str, list[np.ndarray]] = {k: [] for k in ("features", "valid", "occupancy", "label", "starts",
                                                                 "people")}
        layout: InputLayout | None = None
        total = 0
        for entry in entries:
            with open_episode(directory / entry.path) as episode:
                meta = episode.meta
                mine = InputLayout(tuple(meta.classes), tuple(meta.extra.get("objects", ())),
                                   tuple(meta.occupancy_variables), tuple(tuple(v) for v in meta.occupancy_values))
                if layout is None:
                    layout = mine
                elif mine != layout:
                    raise DatasetError(f"{episode.path}: recorded for another scenario layout: "
                                       + "; ".join(mine.differences(layout)))
                n = meta.frames
                if episode.shape("observation.human.features") != (n, FEATURE_DIM):
                    raise DatasetError(f"{episode.path}: human features of shape "
                                       f"{episode.shape('observation.human.features')}, this rhino-bt reads "
                                       f"({n}, {FEATURE_DIM}): record it again")
                columns["features"].append(episode["observation.human.features"].astype(np.float32))
                columns["valid"].append(episode["observation.human.valid"].astype(bool))
                columns["occupancy"].append(episode["observation.occupancy"].astype(np.int64))
                columns["label"].append(episode["label"].astype(np.int64))
                columns["starts"].append(np.full(n, total, np.int64))
                columns["people"].append(np.full(n, meta.person, np.int64))
                total += n
        assert layout is not None
        joined = {k: np.concatenate(v) for k, v in columns.items()}
        return cls(layout, joined["features"], joined["valid"], joined["occupancy"], joined["label"],
                   joined["starts"], joined["people"], files=tuple(e.path for e in entries))

    def inputs(self, norm: Normalisation) -> tuple[np.ndarray, np.ndarray]:
        """Every frame's (body, details) model inputs under ``norm``."""
        return model_inputs(self.layout, norm, self.features, self.valid, self.occupancy)

    def window_index(self, ends: np.ndarray, history: int) -> np.ndarray:
        """The frame indices (len(ends), history) of the windows ending at ``ends``."""
        offsets = np.arange(history - 1, -1, -1)
        idx = ends[:, None] - offsets[None, :]
        out: np.ndarray = np.maximum(idx, self.starts[ends][:, None])
        return out

    def fit_normalisation(self) -> Normalisation:
        """The normalisation of these frames' perceived rows (the training split's, for a model).

        Returns:
            The per-feature mean and std of the frames where the person was perceived.

        Raises:
            ValueError: when no frame is perceived, or a perceived frame's features are not finite.
        """
        perceived = np.asarray(self.valid, bool)
        if not perceived.any():
            raise ValueError(f"no perceived frame to fit the normalisation on, in {len(perceived)} frames of "
                             f"{len(self.files)} files: the person was never seen; record the data again")
        return Normalisation.fit(self.features[perceived])

