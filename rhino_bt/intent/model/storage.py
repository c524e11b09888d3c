"""An intention model on disk: its weights, configuration and normalisation in one safetensors file.

The file (``kind`` ``intention``, :mod:`rhino_bt.checkpoint`) holds the model's
``state_dict`` and three metadata documents: ``config`` (:class:`IntentionConfig`),
``normalisation`` (the :class:`~rhino_bt.normalisation.Normalisation` of the 67 features) and
``training`` (the command, the data, the epochs' scores, the time it took). :func:`load_model`
checks the file against the scenario it is to serve and says what differs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rhino_bt.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from rhino_bt.intent.model.configuration import InputLayout, IntentionConfig
from rhino_bt.intent.model.modeling import IntentionModel, build_model
from rhino_bt.normalisation import Normalisation
from rhino_bt.sim.perception import FEATURE_DIM

KIND = "intention"
"""The checkpoint kind of an intention model."""


@dataclass(frozen=True)
class LoadedModel:
    """A model read from its file, in eval mode.

    Args:
        model: the network.
        config: its configuration.
        norm: the training set's normalisation.
        training: how it was trained (its ``training`` document).
        path: the file.
    """

    model: IntentionModel
    config: IntentionConfig
    norm: Normalisation
    training: Mapping[str, Any]
    path: Path


def save_model(path: Path, model: IntentionModel, norm: Normalisation, training: Mapping[str, Any]) -> None:
    """Write ``model`` with its configuration, normalisation and training record to ``path``."""
    save_checkpoint(path, KIND, model.state_dict(), {
        "config": model.config.to_json(), "normalisation": norm.to_dict(), "training": dict(training),
    })


def load_model(path: Path, layout: InputLayout | None = None) -> LoadedModel:
    """Read an intention model; with ``layout``, check it serves that scenario.

    Raises:
        rhino_bt.checkpoint.CheckpointError: for a missing or unreadable file, another
            kind, weights that do not fit the configuration, or another scenario's layout.
    """
    checkpoint = load_checkpoint(path, KIND)
    try:
        config = IntentionConfig.from_json(checkpoint.document("config"))
        norm = Normalisation.from_dict(checkpoint.document("normalisation"), dim=FEATURE_DIM)
    except ValueError as exc:
        raise CheckpointError(f"{path}: {exc}; train it again") from exc
    if layout is not None and (diff := config.layout.differences(layout)):
        raise CheckpointError(f"{path}: trained for another scenario layout ({'; '.join(diff)}); train it again "
                              "on a recording of this scenario")
    model = build_model(config)
    checkpoint.load_weights(model)
    training = checkpoint.documents.get("training", {})
    return LoadedModel(model, config, norm, training, path)
