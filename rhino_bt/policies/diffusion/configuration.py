"""The configuration of RHINO's interactive-motion model: what it reads, what it predicts, how big it is.

RHINO's robot does not only run skills: while it waits, reacts or hands an object over, its arms
and hands move *with* the human. The interactive-motion model predicts the robot's next
``horizon`` frames of arm and hand joints from the last ``history`` frames of the human's body
and of the robot's own joints, conditioned on the human's intention (the intention model's
class). It is a conditional diffusion model whose denoiser is a transformer encoder
(:mod:`rhino_bt.policies.diffusion.modeling`).

In the manner of LeRobot's policies, a model is a configuration dataclass (this module) beside a
modeling module, and a checkpoint stores the configuration as JSON
(:meth:`MotionDiffusionConfig.to_dict`), so a file says by itself what it expects. The sizes are
named as in the paper and its released configuration: latent 256, 8 heads, 4 layers,
feed-forward 256, 30 frames of history, 10 predicted frames, 300 diffusion steps sampled by
DDIM in 30, classifier-free guidance 3.5 and a velocity loss of weight 5.

Two presets are named; the dataclass's defaults are the paper's:

- :func:`paper_config`: the paper's size (about 1.8 M parameters). A DDIM-30 sample with
  guidance (30 batched forward passes of 2 x 71 tokens), batch 1, took a median of 210 to
  290 ms on one thread of a 2-core machine busy with other jobs: at or over the tick loop's
  250 ms budget;
- :func:`cpu_config`: the paper's width, heads and feed-forward with 2 encoder layers instead
  of 4 (about 1.0 M parameters), which took about 130 ms there (3 layers: about 200 ms, too
  close to the budget under load). The diffusion, DDIM-30 and guidance are the paper's.

The paper's ablations are fields: ``use_diffusion=False`` is the baseline "without diffusion"
(the same transformer regressing the future directly), ``use_human=False`` the baseline
"without human motion" (no human tokens), ``use_intention=False`` a model that never sees the
intention (every sample is unconditional).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from rhino_bt.config_document import ConfigDocument

FEEDFORWARD_ACTIVATIONS = ("relu", "gelu")
"""The activations of the transformer layers' feed-forward blocks."""


@dataclass(frozen=True)
class MotionDiffusionConfig(ConfigDocument):
    """The interactive-motion model (module docstring); the sizes' defaults are the paper's.

    Args:
        human_dim: width of one human frame (in use: the intention model's body features, the
            36 6D rotations and 12 hand joints, with its perceived flag and occupancy one-hot).
        robot_dim: width of one robot frame, the predicted joints (e.g. 2 arms of 4 joints and
            2 hands of 6: 20).
        occupancy_dim: width of the occupancy one-hot concatenated to every robot history
            frame (0: a scenario without occupancy variables).
        n_classes: the intention classes; an intention is an integer in ``[0, n_classes)``.
        history: past frames read (30: one second at 30 Hz).
        horizon: future frames predicted (10).
        dim_model: the transformer's width (the latent).
        n_heads: attention heads.
        n_layers: transformer encoder layers.
        dim_feedforward: the feed-forward width inside each layer.
        feedforward_activation: ``gelu`` (the released code's) or ``relu``.
        dropout: dropout in training, in the layers and on the input tokens.
        diffusion_steps: steps of the forward (noising) process, cosine schedule.
        sampling_steps: DDIM steps of a sample (at most ``diffusion_steps``).
        guidance_scale: the classifier-free guidance scale ``s`` of a sample,
            ``x0 = x0_uncond + s (x0_cond - x0_uncond)``; 1 is the conditional model alone and 0
            the unconditional one.
        class_dropout: the probability, in training, that a sample's intention is replaced by
            the learned null embedding (what the guidance's unconditional branch is trained on).
        velocity_weight: the weight of the velocity term of the loss (the released
            ``VEL_LOSS: 5``).
        use_human: read the human frames (False: the baseline without human motion).
        use_diffusion: a diffusion model (False: the baseline that regresses the future).
        use_intention: condition on the intention (False: the null embedding always).

    Raises:
        ValueError: for a value out of range or an unknown name (the message says which).
    """

    described_as: ClassVar[str] = "a motion diffusion configuration"

    human_dim: int
    robot_dim: int
    occupancy_dim: int
    n_classes: int
    history: int = 30
    horizon: int = 10
    dim_model: int = 256
    n_heads: int = 8
    n_layers: int = 4
    dim_feedforward: int = 256
    feedforward_activation: str = "gelu"
    dropout: float = 0.1
    diffusion_steps: int = 300
    sampling_steps: int = 30
    guidance_scale: float = 3.5
    class_dropout: float = 0.1
    velocity_weight: float = 5.0
    use_human: bool = True
    use_diffusion: bool = True
    use_intention: bool = True

    def __post_init__(self) -> None:
        for name in ("human_dim", "robot_dim", "n_classes", "history", "horizon", "dim_model", "n_heads",
                     "n_layers", "dim_feedforward", "diffusion_steps", "sampling_steps"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"MotionDiffusionConfig.{name} must be a positive integer, got {value!r}")
        if (not isinstance(self.occupancy_dim, int) or isinstance(self.occupancy_dim, bool)
                or self.occupancy_dim < 0):
            raise ValueError(f"MotionDiffusionConfig.occupancy_dim must be a non-negative integer, "
                             f"got {self.occupancy_dim!r}")
        if self.dim_model % self.n_heads:
            raise ValueError(f"MotionDiffusionConfig.dim_model {self.dim_model} is not divisible by "
                             f"n_heads {self.n_heads}")
        if self.dim_model % 2:
            raise ValueError(f"MotionDiffusionConfig.dim_model must be even (the sinusoidal timestep "
                             f"embedding pairs sines and cosines), got {self.dim_model}")
        if self.sampling_steps > self.diffusion_steps:
            raise ValueError(f"MotionDiffusionConfig.sampling_steps {self.sampling_steps} exceeds diffusion_steps "
                             f"{self.diffusion_steps}: DDIM samples a subsequence of the training steps")
        if self.feedforward_activation not in FEEDFORWARD_ACTIVATIONS:
            raise ValueError(f"MotionDiffusionConfig.feedforward_activation must be one of "
                             f"{FEEDFORWARD_ACTIVATIONS}, got {self.feedforward_activation!r}")
        for name in ("dropout", "class_dropout"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value < 1.0:
                raise ValueError(f"MotionDiffusionConfig.{name} must be in [0, 1), got {value!r}")
        for name in ("guidance_scale", "velocity_weight"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0.0:
                raise ValueError(f"MotionDiffusionConfig.{name} must be a non-negative number, got {value!r}")
        for name in ("use_human", "use_diffusion", "use_intention"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"MotionDiffusionConfig.{name} must be True or False, got {getattr(self, name)!r}")

    @property
    def robot_input_dim(self) -> int:
        """Width of one robot history token's input: the joints and the occupancy one-hot."""
        return self.robot_dim + self.occupancy_dim


def paper_config(human_dim: int, robot_dim: int, occupancy_dim: int, n_classes: int,
                 **changes: Any) -> MotionDiffusionConfig:
    """The paper's size: latent 256, 8 heads, 4 layers, feed-forward 256, gelu, dropout 0.1;
    30 frames in, 10 out; 300 cosine diffusion steps, DDIM 30, guidance 3.5, class dropout 0.1,
    velocity weight 5 (about 1.8 M parameters at 55 human and 20 robot features).

    Args:
        human_dim: width of one human frame.
        robot_dim: width of one robot frame.
        occupancy_dim: width of the occupancy one-hot.
        n_classes: the intention classes.
        **changes: fields to set otherwise (e.g. ``use_diffusion=False`` for a baseline).

    Returns:
        The configuration.

    Raises:
        ValueError: for a bad value.
    """
    return MotionDiffusionConfig(**{
        "human_dim": human_dim, "robot_dim": robot_dim, "occupancy_dim": occupancy_dim, "n_classes": n_classes,
        "history": 30, "horizon": 10, "dim_model": 256, "n_heads": 8, "n_layers": 4, "dim_feedforward": 256,
        "feedforward_activation": "gelu", "dropout": 0.1, "diffusion_steps": 300, "sampling_steps": 30,
        "guidance_scale": 3.5, "class_dropout": 0.1, "velocity_weight": 5.0, **changes,
    })


def cpu_config(human_dim: int, robot_dim: int, occupancy_dim: int, n_classes: int,
               **changes: Any) -> MotionDiffusionConfig:
    """The size for the CPU tick loop: :func:`paper_config` with 2 encoder layers instead of 4,
    so that DDIM-30 with guidance, batch 1, stays within 250 ms on a busy 2-core CPU (module
    docstring); everything else is the paper's.

    Args:
        human_dim: width of one human frame.
        robot_dim: width of one robot frame.
        occupancy_dim: width of the occupancy one-hot.
        n_classes: the intention classes.
        **changes: fields to set otherwise.

    Returns:
        The configuration.

    Raises:
        ValueError: for a bad value.
    """
    return paper_config(human_dim, robot_dim, occupancy_dim, n_classes, **{"n_layers": 2, **changes})
