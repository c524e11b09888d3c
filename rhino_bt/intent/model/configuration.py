"""The intention model's configuration: what it reads, how big it is, how it was trained.

In the manner of LeRobot's policies, a model is a configuration dataclass (this module) beside a
modeling module (:mod:`rhino_bt.intent.model.modeling`). A checkpoint stores the
configuration as JSON in its metadata, so a file says by itself what it is and what it expects:

- :class:`InputLayout` is the contract with the scenario: the intention classes, the five
  perceived objects of the nearest-object one-hot and the occupancy variables with their values.
  A model loaded for a scenario whose layout differs is refused (a renamed intention or a new
  object would otherwise be read as another class, silently).
- :class:`IntentionConfig` is the network: the paper's sizes by default (latent 128, 8 heads,
  3 layers, feed-forward 128, 30 frames of history), ``use_details=False`` for the paper's
  ablation without the human details, and ``architecture="last_frame_mlp"`` for the simple
  baseline that sees the last frame only.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from rhino_bt.scenario import Scenario
from rhino_bt.sim.perception import DETAILS, FEATURE_DIM, SCENARIO_OBJECTS

ARCHITECTURES = ("transformer", "last_frame_mlp")
"""The model families: the paper's transformer over a history, and the one-frame baseline."""

BODY_FEATURES = 48
"""Per frame, the body part of the perceived features: 36 6D rotations and 12 hand joints."""
DETAIL_FEATURES = DETAILS.stop - DETAILS.start
"""Per frame, the 19 human details: hand x, y, head z, each hand's nearest object, distance, IoU."""


@dataclass(frozen=True)
class InputLayout:
    """What the model's inputs and outputs mean, taken from the scenario it serves.

    Args:
        classes: the intention classes in the scenario's order (the output's order).
        objects: the world's five perceived objects (the nearest-object one-hot's order).
        variables: the occupancy variables (hands, then world state).
        values: each variable's values (its one-hot's order).
    """

    classes: tuple[str, ...]
    objects: tuple[str, ...]
    variables: tuple[str, ...]
    values: tuple[tuple[str, ...], ...]

    @classmethod
    def of(cls, scenario: Scenario) -> InputLayout:
        """The layout of ``scenario`` (its world's perceived objects)."""
        return cls(
            classes=tuple(scenario.intentions),
            objects=tuple(SCENARIO_OBJECTS.get(scenario.world, ())),
            variables=tuple(scenario.variables),
            values=tuple(tuple(scenario.domain(v)) for v in scenario.variables),
        )

    @property
    def occupancy_dim(self) -> int:
        """Width of the occupancy one-hot: one column per value of every variable."""
        return sum(len(v) for v in self.values)

    @property
    def body_dim(self) -> int:
        """Width of the per-frame body input: body features, a perceived flag, the occupancy."""
        return BODY_FEATURES + 1 + self.occupancy_dim

    @property
    def details_dim(self) -> int:
        """Width of the per-frame details input: the 19 human details."""
        return DETAIL_FEATURES

    def differences(self, other: InputLayout) -> list[str]:
        """What differs between two layouts, in words (empty when they match)."""
        out = []
        for name in ("classes", "objects", "variables", "values"):
            mine, theirs = getattr(self, name), getattr(other, name)
            if mine != theirs:
                out.append(f"{name}: {list(mine)} against {list(theirs)}")
        return out

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {k: list(map(list, v)) if k == "values" else list(v) for k, v in asdict(self).items()}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> InputLayout:
        """The layout a :meth:`to_json` dict describes."""
        return cls(
            classes=tuple(data["classes"]),
            objects=tuple(data["objects"]),
            variables=tuple(data["variables"]),
            values=tuple(tuple(v) for v in data["values"]),
        )


@dataclass(frozen=True)
class IntentionConfig:
    """The intention network (module docstring).

    Args:
        layout: the scenario's classes, objects and occupancy.
        architecture: ``transformer`` (the paper's) or ``last_frame_mlp`` (the baseline).
        history: frames the model sees, the current one last (30: one second at 30 Hz).
        dim_model: the transformer's width; with details, the body and details MLPs give half
            each.
        n_heads: attention heads.
        n_layers: transformer layers.
        dim_feedforward: the feed-forward width inside each layer.
        dropout: dropout in training.
        use_details: whether the 19 human details are read (False: the paper's ablation).
    """

    layout: InputLayout
    architecture: str = "transformer"
    history: int = 30
    dim_model: int = 128
    n_heads: int = 8
    n_layers: int = 3
    dim_feedforward: int = 128
    dropout: float = 0.1
    use_details: bool = True

    def __post_init__(self) -> None:
        if self.architecture not in ARCHITECTURES:
            raise ValueError(f"architecture must be one of {ARCHITECTURES}, got {self.architecture!r}")
        if self.history < 1 or self.dim_model < 2 or self.n_layers < 1:
            raise ValueError("history, dim_model and n_layers must be positive (dim_model at least 2)")
        if self.dim_model % self.n_heads or (self.use_details and self.dim_model % 2):
            raise ValueError(f"dim_model {self.dim_model} must split into {self.n_heads} heads (and in halves)")
        if len(self.layout.objects) != 5 or DETAIL_FEATURES + BODY_FEATURES != FEATURE_DIM:
            raise ValueError(f"the layout needs the world's 5 perceived objects, got {list(self.layout.objects)}")

    @property
    def n_classes(self) -> int:
        """How many intentions the model tells apart."""
        return len(self.layout.classes)

    @property
    def window(self) -> int:
        """Frames one prediction reads: the history for the transformer, one for the baseline."""
        return self.history if self.architecture == "transformer" else 1

    def to_json(self) -> str:
        """The configuration as JSON (a checkpoint's metadata)."""
        data = asdict(self)
        data["layout"] = self.layout.to_json()
        return json.dumps(data, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> IntentionConfig:
        """The configuration a :meth:`to_json` string describes.

        Raises:
            ValueError: for a string that is not such a configuration.
        """
        try:
            data = json.loads(text)
            data["layout"] = InputLayout.from_json(data["layout"])
            return cls(**data)
        except (KeyError, TypeError, json.JSONDecodeError) as exc:
            raise ValueError(f"not an intention model configuration: {exc}") from exc


@dataclass(frozen=True)
class TrainingConfig:
    """How a model is trained (``rhino-bt train intention``), kept in its checkpoint.

    Args:
        epochs: passes over the (subsampled) training windows.
        batch_size: windows per step (over all processes under ``torchrun``).
        lr: the peak learning rate (AdamW, linear warm-up then cosine decay).
        weight_decay: AdamW's weight decay (the released code's 2e-5).
        warmup_steps: steps of the linear warm-up.
        stride: one training window every ``stride`` frames per epoch, from a random offset (the
            windows of neighbouring frames are nearly the same).
        seed: the seed of the initialisation, the shuffles and the dropout.
        features_noise: the std of Gaussian noise added to the normalised inputs in training.
    """

    epochs: int = 6
    batch_size: int = 256
    lr: float = 1e-3
    weight_decay: float = 2e-5
    warmup_steps: int = 200
    stride: int = 4
    seed: int = 0
    features_noise: float = 0.05

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return asdict(self)


def default_config(layout: InputLayout, variant: str = "full", **changes: Any) -> IntentionConfig:
    """The configuration of a named variant: ``full`` (the paper's), ``no_details`` (its
    ablation) or ``last_frame`` (the one-frame MLP baseline).

    Raises:
        ValueError: for an unknown variant.
    """
    variants: dict[str, dict[str, Any]] = {
        "full": {},
        "no_details": {"use_details": False},
        "last_frame": {"architecture": "last_frame_mlp", "dim_model": 256},
    }
    if variant not in variants:
        raise ValueError(f"unknown variant {variant!r}: expected one of {sorted(variants)}")
    return IntentionConfig(layout=layout, **{**variants[variant], **changes})


VARIANTS: tuple[str, ...] = ("full", "no_details", "last_frame")
"""The variants ``rhino-bt train intention --variant`` makes."""
