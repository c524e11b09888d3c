"""The evaluation's motion encoder: a robot motion clip in, a feature vector (its latent) out.

FID, Diversity and MModality (:mod:`rhino_bt.eval.motion_metrics`) are not measured on joint
angles but on features of whole clips: two sets of clips are alike when their features are
distributed alike. The features come from a network trained to recognise what a clip is, as in
action-conditioned motion generation (Action2Motion, ACTOR compute their FID on the features of
an action-recognition network). Here:

- **a clip** is what the interactive-motion model generates: the robot's ``horizon`` (10) next
  frames of arm and hand joint targets (``robot_dim``, 22 on the H1, in the motion model's
  joint order);
- **the network reads** every frame's joints and their velocity (the difference from the frame
  before; 0 for the first), each normalised by the encoder's own :class:`EncoderNormalisation`
  (fitted on its training clips and kept in its file, so that every motion model is scored in
  the same feature space whatever its own normalisation). The velocities are read explicitly so
  that a clip that holds still is told from one that moves through the same poses: on the
  dining held-out set, a pose-only encoder trained the same way scored holding the last frame
  at an FID of 15 against a Diversity of the real clips of 72 (nearly real); this one at 858
  against 77;
- **the network** (:class:`MotionEncoder`) is two 1D convolutions over the frames (kernel 3,
  ``hidden`` channels, gelu), flattened in frame order, then a linear layer and gelu to the
  **latent** (``latent_dim``, 32), then a linear classifier over the scenario's intentions;
- **it is trained** (``rhino-bt train motion-encoder``, :mod:`rhino_bt.learn.motion_encoder`)
  as a gesture classifier: cross-entropy of the episode's gesture on the real future clips of a
  motions recording's windows. The latent is the penultimate layer.

The RHINO authors' released code has a ``MotionEncoder`` class but neither its training nor
its weights, so this encoder is ours, trained here: the paper's FID and Diversity are in its
encoder's units, ours in this one's. Only the ordering of the rows and their ratios compare,
not the figures.

**The file** (:func:`save_motion_encoder`, :func:`load_motion_encoder`) is a safetensors
checkpoint of kind :data:`KIND`: the ``state_dict`` (its normalisation buffers included) and
the metadata documents ``config`` (:class:`MotionEncoderConfig`), ``normalisation``
(:class:`EncoderNormalisation`), ``inputs``
(the scenario, its classes and the joints of a frame, as a motion model's
:class:`~rhino_bt.policies.diffusion.storage.MotionInputs`) and ``training``. No pickle.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch
from torch import nn

from rhino_bt.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from rhino_bt.config_document import ConfigDocument
from rhino_bt.normalisation import STD_FLOOR, Normalisation, NormalisationParts
from rhino_bt.policies.diffusion.storage import MotionInputs

KIND = "motion-encoder"
"""The checkpoint kind of an evaluation motion encoder."""
TRAIN_HINT = "rhino-bt train motion-encoder --scenario S --data DIR --out FILE"
"""The command that makes such a file (for the errors' hints)."""
ENCODE_BATCH = 1024
"""Clips encoded per forward pass by :func:`encode`."""
VELOCITY_STD_FLOOR = 1e-3
"""The smallest standard deviation a joint's velocity (rad a frame) is divided by: a joint that
hardly moved in training stays finite."""


def clip_velocity(clips: torch.Tensor) -> torch.Tensor:
    """The frame-to-frame velocity of clips: each frame minus the one before, 0 for the first.

    Args:
        clips: (B, F, D) joints.

    Returns:
        (B, F, D).
    """
    return torch.diff(clips, dim=1, prepend=clips[:, :1])


@dataclass(frozen=True)
class EncoderNormalisation(NormalisationParts):
    """What the encoder divides its two inputs by (module docstring). Its document is
    ``{"joints": {"mean", "std"}, "velocity": {...}}``
    (:class:`~rhino_bt.normalisation.NormalisationParts`).

    Args:
        joints: the joints' mean and std (``robot_dim``).
        velocity: their frame-to-frame velocity's (``robot_dim``).

    Raises:
        ValueError: for parts of different widths.
    """

    joints: Normalisation
    velocity: Normalisation

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.joints.dim != self.velocity.dim:
            raise ValueError(f"the joints' normalisation is for {self.joints.dim} joints, the velocity's for "
                             f"{self.velocity.dim}")

    @property
    def dim(self) -> int:
        """The joints of a frame."""
        return self.joints.dim

    @classmethod
    def identity(cls, dim: int) -> EncoderNormalisation:
        """Values read as they are.

        Args:
            dim: the joints of a frame.

        Returns:
            The normalisation.
        """
        return cls(Normalisation.identity(dim), Normalisation.identity(dim))

    @classmethod
    def fit(cls, clips: np.ndarray) -> EncoderNormalisation:
        """The normalisation of training clips.

        Args:
            clips: (N, F, D) joints.

        Returns:
            Every frame's joints' mean and std (at least :data:`STD_FLOOR`) and the velocities'
            (at least :data:`VELOCITY_STD_FLOOR`; the first frames' zeros left out).

        Raises:
            ValueError: for no clip, clips of one frame or non-finite values.
        """
        array = np.asarray(clips, np.float64)
        if array.ndim != 3 or len(array) < 1 or array.shape[1] < 2:
            raise ValueError(f"fit the encoder's normalisation on (N >= 1, F >= 2, D) clips, got {array.shape}")
        return cls(Normalisation.fit(array, STD_FLOOR), Normalisation.fit(np.diff(array, axis=1), VELOCITY_STD_FLOOR))


@dataclass(frozen=True)
class MotionEncoderConfig(ConfigDocument):
    """The encoder's sizes (module docstring).

    Args:
        robot_dim: the joints of a frame (22 on the H1).
        n_classes: the scenario's intentions (the classifier's outputs).
        horizon: frames of a clip (the motion model's, 10).
        hidden: channels of the two convolutions.
        latent_dim: width of the latent, the features the metrics use.
        kernel: the convolutions' kernel, odd (the frames keep their number).
        dropout: dropout before the classifier, in training.

    Raises:
        ValueError: for a size that is not a positive integer, an even kernel, or a dropout
            outside [0, 1).
    """

    described_as: ClassVar[str] = "a motion encoder configuration"

    robot_dim: int
    n_classes: int
    horizon: int = 10
    hidden: int = 64
    latent_dim: int = 32
    kernel: int = 3
    dropout: float = 0.1

    def __post_init__(self) -> None:
        for name in ("robot_dim", "n_classes", "horizon", "hidden", "latent_dim", "kernel"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"MotionEncoderConfig.{name} must be a positive integer, got {value!r}")
        if self.kernel % 2 == 0:
            raise ValueError(f"MotionEncoderConfig.kernel must be odd (the frames keep their number), "
                             f"got {self.kernel}")
        if isinstance(self.dropout, bool) or not isinstance(self.dropout, (int, float)) or not 0 <= self.dropout < 1:
            raise ValueError(f"MotionEncoderConfig.dropout must be in [0, 1), got {self.dropout!r}")


class MotionEncoder(nn.Module):
    """A clip's latent and its gesture's logits (module docstring); takes raw joints.

    Args:
        config: its sizes.
        normalisation: the training clips'; None: the identity (fit one and
            :meth:`set_normalisation` before training on raw values).

    Raises:
        ValueError: for a normalisation of another width.
    """

    joints_mean: torch.Tensor
    joints_std: torch.Tensor
    velocity_mean: torch.Tensor
    velocity_std: torch.Tensor

    def __init__(self, config: MotionEncoderConfig, normalisation: EncoderNormalisation | None = None) -> None:
        super().__init__()
        self.config = config
        c = config
        pad = c.kernel // 2
        self.convolutions = nn.Sequential(
            nn.Conv1d(2 * c.robot_dim, c.hidden, c.kernel, padding=pad), nn.GELU(),
            nn.Conv1d(c.hidden, c.hidden, c.kernel, padding=pad), nn.GELU(),
        )
        self.to_latent = nn.Sequential(nn.Linear(c.hidden * c.horizon, c.latent_dim), nn.GELU())
        self.dropout = nn.Dropout(c.dropout)
        self.classifier = nn.Linear(c.latent_dim, c.n_classes)
        for part in ("joints", "velocity"):
            self.register_buffer(f"{part}_mean", torch.zeros(c.robot_dim))
            self.register_buffer(f"{part}_std", torch.ones(c.robot_dim))
        if normalisation is not None:
            self.set_normalisation(normalisation)

    @property
    def normalisation(self) -> EncoderNormalisation:
        """The normalisation the encoder applies (from its buffers)."""
        def part(name: str) -> Normalisation:
            return Normalisation(getattr(self, f"{name}_mean").detach().cpu().numpy(),
                                 getattr(self, f"{name}_std").detach().cpu().numpy())
        return EncoderNormalisation(part("joints"), part("velocity"))

    def set_normalisation(self, normalisation: EncoderNormalisation) -> None:
        """Apply ``normalisation`` from now on (kept in the buffers, so in the state_dict).

        Args:
            normalisation: the training clips'.

        Raises:
            ValueError: for another width than ``robot_dim``.
        """
        if normalisation.dim != self.config.robot_dim:
            raise ValueError(f"the normalisation is for {normalisation.dim} joints, the encoder reads "
                             f"{self.config.robot_dim}")
        with torch.no_grad():
            for name in ("joints", "velocity"):
                part = getattr(normalisation, name)
                getattr(self, f"{name}_mean").copy_(torch.from_numpy(part.mean))
                getattr(self, f"{name}_std").copy_(torch.from_numpy(part.std))

    def latent(self, clips: torch.Tensor) -> torch.Tensor:
        """The clips' latents.

        Args:
            clips: (B, horizon, robot_dim) raw joints.

        Returns:
            (B, latent_dim).

        Raises:
            ValueError: for clips of another shape.
        """
        c = self.config
        if clips.ndim != 3 or tuple(clips.shape[1:]) != (c.horizon, c.robot_dim):
            raise ValueError(f"clips must be (B, {c.horizon}, {c.robot_dim}), got {tuple(clips.shape)}")
        joints = clips.to(self.joints_mean.dtype)
        x = torch.cat([(joints - self.joints_mean) / self.joints_std,
                       (clip_velocity(joints) - self.velocity_mean) / self.velocity_std], dim=2)
        hidden = self.convolutions(x.transpose(1, 2))  # (B, hidden, horizon)
        out: torch.Tensor = self.to_latent(hidden.flatten(1))
        return out

    def forward(self, clips: torch.Tensor) -> torch.Tensor:
        """The gesture's logits of each clip.

        Args:
            clips: (B, horizon, robot_dim) raw joints.

        Returns:
            (B, n_classes).
        """
        out: torch.Tensor = self.classifier(self.dropout(self.latent(clips)))
        return out


def encode(encoder: MotionEncoder, clips: np.ndarray | torch.Tensor, batch_size: int = ENCODE_BATCH
           ) -> tuple[np.ndarray, np.ndarray]:
    """The latents and recognised gestures of clips, in eval mode and without gradients.

    Args:
        encoder: the encoder (a model in training mode is put back).
        clips: (N, horizon, robot_dim) raw joints.
        batch_size: clips per forward pass.

    Returns:
        (N, latent_dim) float64 latents and (N,) int64 arg-max classes.

    Raises:
        ValueError: for clips of another shape.
    """
    tensor = torch.as_tensor(np.asarray(clips, np.float32) if isinstance(clips, np.ndarray) else clips)
    was_training = encoder.training
    encoder.eval()
    latents, classes = [], []
    try:
        with torch.no_grad():
            for start in range(0, len(tensor), batch_size):
                z = encoder.latent(tensor[start:start + batch_size])
                latents.append(z.double().numpy())
                classes.append(encoder.classifier(z).argmax(1).numpy())
    finally:
        if was_training:
            encoder.train()
    if not latents:
        return np.zeros((0, encoder.config.latent_dim)), np.zeros(0, np.int64)
    return np.concatenate(latents), np.concatenate(classes).astype(np.int64)


@dataclass(frozen=True)
class LoadedMotionEncoder:
    """An encoder read from its file, in eval mode.

    Args:
        model: the network (with its normalisation).
        config: its sizes.
        inputs: the scenario, classes and joints it was trained on.
        training: how it was trained (its ``training`` document).
        path: the file.
    """

    model: MotionEncoder
    config: MotionEncoderConfig
    inputs: MotionInputs
    training: Mapping[str, Any]
    path: Path


def _misfits(inputs: MotionInputs, config: MotionEncoderConfig) -> list[str]:
    out = []
    if len(inputs.joints) != config.robot_dim:
        out.append(f"{len(inputs.joints)} joints for clips of {config.robot_dim}")
    if len(inputs.classes) != config.n_classes:
        out.append(f"{len(inputs.classes)} classes for a classifier of {config.n_classes}")
    return out


def save_motion_encoder(path: Path, model: MotionEncoder, inputs: MotionInputs,
                        training_record: Mapping[str, Any]) -> None:
    """Write an encoder with everything needed to use it to ``path`` (whole or not at all).

    Args:
        path: the file (``.safetensors``).
        model: the encoder (its configuration and normalisation are written with it).
        inputs: what it was trained on (scenario, classes, joints).
        training_record: how it was trained (JSON-serialisable).

    Raises:
        ValueError: when the inputs do not fit its configuration.
    """
    misfits = _misfits(inputs, model.config)
    if misfits:
        raise ValueError(f"the inputs do not fit the encoder: {'; '.join(misfits)}")
    save_checkpoint(path, KIND, dict(model.state_dict()), {
        "config": model.config.to_dict(), "normalisation": model.normalisation.to_dict(),
        "inputs": inputs.to_dict(), "training": dict(training_record),
    })


def load_motion_encoder(path: Path) -> LoadedMotionEncoder:
    """Read an encoder.

    Args:
        path: the file.

    Returns:
        The encoder in eval mode, with its configuration and inputs.

    Raises:
        rhino_bt.checkpoint.CheckpointError: for a missing or unreadable file, another kind, a bad
            document, or weights that do not fit the configuration (each says what to do).
    """
    if not path.is_file():
        raise CheckpointError(f"{path}: no motion encoder there; train one ({TRAIN_HINT}) or give --encoder FILE")
    checkpoint = load_checkpoint(path, KIND)
    try:
        config = MotionEncoderConfig.from_dict(checkpoint.document("config"))
        inputs = MotionInputs.from_dict(checkpoint.document("inputs"))
        normalisation = EncoderNormalisation.from_dict(checkpoint.document("normalisation"))
        misfits = _misfits(inputs, config)
        if misfits:
            raise ValueError(f"its inputs do not fit its configuration: {'; '.join(misfits)}")
        model = MotionEncoder(config, normalisation)
    except (ValueError, TypeError) as exc:
        raise CheckpointError(f"{path}: {exc}; train it again ({TRAIN_HINT})") from exc
    checkpoint.load_weights(model)
    return LoadedMotionEncoder(model, config, inputs, checkpoint.documents.get("training", {}), path)
