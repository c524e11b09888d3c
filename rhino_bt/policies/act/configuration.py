"""The configuration of an ACT skill policy: what it reads, what it predicts, how big it is.

ACT (Action Chunking with Transformers, Zhao et al. 2023) predicts a *chunk* of the next
``chunk_size`` actions from the current joint state and camera images; RHINO trains one such
policy per manipulation skill. In the manner of LeRobot's policies, a model is a configuration
dataclass (this module) beside a modeling module (:mod:`rhino_bt.policies.act.modeling`), and
the field names are LeRobot's ``ACTConfig`` names where it has them. A checkpoint stores the
configuration as JSON (:meth:`ACTConfig.to_dict`), so a file says by itself what it expects.

Two sizes are named:

- :func:`cpu_config`: a policy that predicts a chunk in about 7.5 ms on one CPU thread (a small
  strided CNN of about 0.4 M parameters, width 256, 2 encoder layers, 1 decoder layer: each
  further encoder layer, to ACT's 4, costs the 82 tokens of one 120x160 view about 1.4 ms on
  one thread, and the learned tick's thinking must stay within 16 ms);
- :func:`paper_config`: the paper's GPU size (a ResNet-18, width 512, feed-forward 3200,
  4 encoder and 7 decoder layers).

rhino-bt's own additions to LeRobot's fields are the input layout (``state_dim``,
``action_dim``, ``image_views``, ``image_size``), the weight of the learned success signal
(``success_weight``) and the joint-state noise of training (``state_noise``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, ClassVar

from rhino_bt.config_document import ConfigDocument

OBS_STATE = "observation.state"
"""The batch key of the normalised joint state, (B, state_dim)."""
OBS_IMAGES = "observation.images"
"""The prefix of the image keys: ``observation.images.<view>``, (B, 3, H, W) in [0, 1]."""
ACTION = "action"
"""The batch key of the normalised target chunk, (B, chunk_size, action_dim)."""
ACTION_IS_PAD = "action_is_pad"
"""The batch key of the chunk's padding mask, (B, chunk_size) bool: True past the episode's end."""
SUCCESS = "success"
"""The batch key of the recorded success label, (B,) 0 or 1."""

VISION_BACKBONES = ("small_cnn", "resnet18")
"""The image encoders written in :mod:`rhino_bt.policies.act.modeling`, randomly initialised."""
FEEDFORWARD_ACTIVATIONS = ("relu", "gelu")
"""The activations of the transformer layers' feed-forward blocks."""


@dataclass(frozen=True)
class ACTConfig(ConfigDocument):
    """An ACT policy (module docstring); the sizes' defaults are :func:`cpu_config`'s.

    Args:
        state_dim: width of the joint state (``observation.state``).
        action_dim: width of one action.
        image_views: the camera views read, each as ``observation.images.<view>``; the views
            share one backbone. Empty: a policy of the joint state alone.
        image_size: (H, W) of every view.
        chunk_size: actions predicted per call (30: one second at 30 Hz).
        n_action_steps: actions executed per chunk; 1 with temporal ensembling (a new chunk
            every tick).
        vision_backbone: ``small_cnn`` or ``resnet18``, both randomly initialised.
        dim_model: the transformers' width.
        n_heads: attention heads.
        dim_feedforward: the feed-forward width inside each transformer layer.
        feedforward_activation: ``relu`` or ``gelu``.
        n_encoder_layers: layers of the main encoder.
        n_decoder_layers: layers of the decoder (every one is used; the original code, with 7,
            used only the first by a bug).
        pre_norm: layer norm before each block (True) or after it (False, ACT's).
        dropout: dropout in training.
        use_vae: train as a conditional VAE (the style latent); without it the latent is zeros.
        latent_dim: width of the style latent.
        n_vae_encoder_layers: layers of the VAE encoder (training only).
        kl_weight: the weight of the KL term.
        temporal_ensemble_coeff: ``k`` of the ensembling weights ``exp(-k i)``, ``i = 0`` for the
            oldest prediction of a tick (ACT's); None: no ensembling, ``n_action_steps`` actions
            of each chunk are executed in turn.
        success_weight: the weight of the success head's cross entropy.
        state_noise: the std of Gaussian noise added to the normalised joint state in training
            (by :meth:`ACTPolicy.forward <rhino_bt.policies.act.modeling.ACTPolicy.forward>`).

    Raises:
        ValueError: for a value out of range or an unknown name (the message says which).
    """

    described_as: ClassVar[str] = "an ACT configuration"

    state_dim: int
    action_dim: int
    image_views: tuple[str, ...] = ("head",)
    image_size: tuple[int, int] = (120, 160)
    chunk_size: int = 30
    n_action_steps: int = 1
    vision_backbone: str = "small_cnn"
    dim_model: int = 256
    n_heads: int = 8
    dim_feedforward: int = 1024
    feedforward_activation: str = "relu"
    n_encoder_layers: int = 2
    n_decoder_layers: int = 1
    pre_norm: bool = False
    dropout: float = 0.1
    use_vae: bool = True
    latent_dim: int = 32
    n_vae_encoder_layers: int = 2
    kl_weight: float = 10.0
    temporal_ensemble_coeff: float | None = 0.01
    success_weight: float = 1.0
    state_noise: float = 0.0

    def __post_init__(self) -> None:
        # JSON and callers give lists; the frozen dataclass keeps tuples (hashable, comparable).
        object.__setattr__(self, "image_views", tuple(self.image_views))
        object.__setattr__(self, "image_size", tuple(self.image_size))
        for name in ("state_dim", "action_dim", "chunk_size", "n_action_steps", "dim_model", "n_heads",
                     "dim_feedforward", "n_encoder_layers", "n_decoder_layers", "latent_dim"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"ACTConfig.{name} must be a positive integer, got {value!r}")
        if self.use_vae and self.n_vae_encoder_layers < 1:
            raise ValueError(f"ACTConfig.n_vae_encoder_layers must be at least 1 with use_vae, "
                             f"got {self.n_vae_encoder_layers}")
        if self.dim_model % self.n_heads:
            raise ValueError(f"ACTConfig.dim_model {self.dim_model} is not divisible by n_heads {self.n_heads}")
        if self.n_action_steps > self.chunk_size:
            raise ValueError(f"ACTConfig.n_action_steps {self.n_action_steps} exceeds chunk_size {self.chunk_size}: "
                             "a chunk cannot give more actions than it holds")
        if self.temporal_ensemble_coeff is not None and self.n_action_steps != 1:
            raise ValueError(f"ACTConfig.temporal_ensemble_coeff needs n_action_steps 1 (a new chunk every tick), "
                             f"got {self.n_action_steps}; set temporal_ensemble_coeff=None to execute chunks")
        if self.vision_backbone not in VISION_BACKBONES:
            raise ValueError(f"ACTConfig.vision_backbone must be one of {VISION_BACKBONES}, "
                             f"got {self.vision_backbone!r}")
        if self.feedforward_activation not in FEEDFORWARD_ACTIVATIONS:
            raise ValueError(f"ACTConfig.feedforward_activation must be one of {FEEDFORWARD_ACTIVATIONS}, "
                             f"got {self.feedforward_activation!r}")
        if len(self.image_size) != 2 or not all(isinstance(n, int) and n >= 8 for n in self.image_size):
            raise ValueError(f"ACTConfig.image_size must be (H, W), each at least 8 pixels, got {self.image_size!r}")
        if len(set(self.image_views)) != len(self.image_views):
            raise ValueError(f"ACTConfig.image_views names a view twice: {list(self.image_views)}")
        for view in self.image_views:
            if not isinstance(view, str) or not view or "." in view:
                raise ValueError(f"ACTConfig.image_views: {view!r} is not a view name (a non-empty name without dots)")
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"ACTConfig.dropout must be in [0, 1), got {self.dropout}")
        for name in ("kl_weight", "success_weight", "state_noise"):
            if getattr(self, name) < 0:
                raise ValueError(f"ACTConfig.{name} must not be negative, got {getattr(self, name)}")
        if self.temporal_ensemble_coeff is not None and self.temporal_ensemble_coeff < 0:
            raise ValueError(f"ACTConfig.temporal_ensemble_coeff must not be negative, "
                             f"got {self.temporal_ensemble_coeff}")

    @property
    def image_keys(self) -> tuple[str, ...]:
        """The batch keys of the views, ``observation.images.<view>``, in ``image_views`` order."""
        return tuple(f"{OBS_IMAGES}.{view}" for view in self.image_views)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (tuples as lists)."""
        data = asdict(self)
        data["image_views"] = list(self.image_views)
        data["image_size"] = list(self.image_size)
        return data


def cpu_config(state_dim: int, action_dim: int, views: Sequence[str] = ("head",),
               image_size: tuple[int, int] = (120, 160), **changes: Any) -> ACTConfig:
    """The CPU size: a small strided CNN, width 256, 8 heads, feed-forward 1024, 2 encoder layers
    (two fewer than ACT's, for the tick's time budget), 1 decoder layer (the original's 7 had
    only their first used), a 2-layer VAE encoder; about 4.7 M parameters at 13 joints.

    Args:
        state_dim: width of the joint state.
        action_dim: width of one action.
        views: the camera views.
        image_size: (H, W) of every view.
        **changes: fields to set otherwise.

    Returns:
        The configuration.

    Raises:
        ValueError: for a bad value.
    """
    return ACTConfig(**{
        "state_dim": state_dim, "action_dim": action_dim, "image_views": tuple(views), "image_size": image_size,
        "vision_backbone": "small_cnn", "dim_model": 256, "n_heads": 8, "dim_feedforward": 1024,
        "n_encoder_layers": 2, "n_decoder_layers": 1, "n_vae_encoder_layers": 2, **changes,
    })


def paper_config(state_dim: int, action_dim: int, views: Sequence[str] = ("head",),
                 image_size: tuple[int, int] = (480, 640), **changes: Any) -> ACTConfig:
    """The paper's GPU size: a ResNet-18, width 512, 8 heads, feed-forward 3200, 4 encoder and
    7 decoder layers, a 4-layer VAE encoder.

    Args:
        state_dim: width of the joint state.
        action_dim: width of one action.
        views: the camera views.
        image_size: (H, W) of every view.
        **changes: fields to set otherwise.

    Returns:
        The configuration.

    Raises:
        ValueError: for a bad value.
    """
    return ACTConfig(**{
        "state_dim": state_dim, "action_dim": action_dim, "image_views": tuple(views), "image_size": image_size,
        "vision_backbone": "resnet18", "dim_model": 512, "n_heads": 8, "dim_feedforward": 3200,
        "n_encoder_layers": 4, "n_decoder_layers": 7, "n_vae_encoder_layers": 4, **changes,
    })
