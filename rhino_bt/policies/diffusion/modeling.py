"""RHINO's interactive-motion model: the robot's next frames, denoised from the human's and its own past.

The model reads the last ``history`` frames (30, one second at 30 Hz) of the human (a feature
vector per frame) and of the robot (its arm and hand joints, with the occupancy one-hot
concatenated to every frame) and gives the robot's next ``horizon`` frames (10) of joints,
conditioned on the human's intention class. Written in plain torch; the configuration is
:class:`~rhino_bt.policies.diffusion.configuration.MotionDiffusionConfig`.

**Diffusion.** The future ``x0`` (``horizon`` frames of normalised joints) is noised by a
forward process of ``diffusion_steps`` (300) steps with Nichol & Dhariwal's cosine schedule,
``x_t = sqrt(ᾱ_t) x0 + sqrt(1 - ᾱ_t) ε``. The network predicts ``x0`` itself, not the noise
(the released code's choice: a joint trajectory's loss and its velocity are terms of ``x0``).
The loss (:func:`motion_loss`) is ``MSE(x̂0, x0) + velocity_weight * MSE(Δx̂0, Δx0)``, where
``Δ`` is the frame-to-frame difference and the first future frame's velocity is taken against
the last history frame (a prediction that jumps away from where the robot is pays for it).

**The denoiser** (:class:`MotionDenoiser`) is a transformer encoder over one token sequence:

``[cond, h_1, r_1, h_2, r_2, ..., h_H, r_H, f_1, ..., f_F]``

- ``cond``: the conditioning token, the diffusion timestep (a sinusoidal embedding through an
  MLP) plus the intention's embedding, added together into one token of its own (as in MDM;
  not added to every token, so the attention decides where the condition matters);
- ``h_i`` and ``r_i``: human and robot history frames, each kind through its own linear
  projection to ``dim_model``, interleaved frame by frame (the released configuration's
  ``seq`` order, so a frame's two tokens are neighbours);
- ``f_j``: the noisy future frames ``x_t``, through a third projection.

Every token gets a learned embedding of its frame (human and robot tokens of frame ``i`` share
it; the future continues the count at ``H``) and a learned token-type embedding (cond, human,
robot, future). The encoder is pre-norm (rhino-bt's choice: it trains stably without a
learning-rate warm-up), with ``gelu`` feed-forward blocks; the outputs at the ``F`` future tokens
go through a final layer norm and a linear readout to ``robot_dim``.

**Classifier-free guidance.** The intention is embedded by a table of ``n_classes`` rows plus a
learned *null* embedding (:data:`NULL_CLASS` selects it). In training each sample's intention
is replaced by the null embedding with probability ``class_dropout`` (0.1). This is where we
differ from the released code, which never drops the class in training: its null embedding
never learns anything, so the unconditional branch of its guidance is an untrained network and
a guided sample is pushed along a meaningless direction. Here the dropout really happens, and
the guided ``x̂0 = x̂0_uncond + s (x̂0_cond - x̂0_uncond)`` (``s = guidance_scale``, 3.5) is the
classifier-free guidance the paper describes. Both branches run as one batched forward pass.

**Sampling** (:meth:`MotionDiffusion.sample`) is DDIM with ``sampling_steps`` (30) steps and
``η = 0``: deterministic given the initial noise, which comes from the caller's
``torch.Generator``. The steps are evenly spaced and *trailing* (the first is the last training
step ``T - 1``, where the sample is almost pure noise, and the last step lands on ``x0``).

**Normalisation.** The network works on normalised inputs; :class:`MotionNormalisation` holds
the human and robot features' means and standard deviations, fitted on the training set. The
model keeps it as (persistent) buffers, so its ``state_dict`` carries it, and applies it inside
:meth:`MotionDiffusion.loss` and :meth:`MotionDiffusion.sample`: callers pass raw values and get
raw joints back. The occupancy one-hot is read as it is.

**Baselines** of the paper's evaluation, from the same module: ``use_diffusion=False`` is the
model "without diffusion" (the same transformer regresses the future directly: the future tokens
are learned queries and the conditioning token holds the intention only, no timestep; same
loss), ``use_human=False`` the diffusion model "without human motion" (the human tokens are
left out of the sequence), and :func:`zero_velocity` the trivial baseline that holds the last
frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from rhino_bt.normalisation import STD_FLOOR, Normalisation, NormalisationParts
from rhino_bt.policies.diffusion.configuration import MotionDiffusionConfig

NULL_CLASS = -1
"""The intention value that selects the learned null embedding (no intention: the unconditional
branch of the guidance)."""

COSINE_OFFSET = 0.008
"""The cosine schedule's small offset ``s`` (Nichol & Dhariwal), which keeps the first steps' noise
from being too small to learn from."""

MAX_BETA = 0.999
"""The cosine schedule's clip on a step's beta (the last step's would otherwise be 1)."""

# The token types, in the order of MotionDenoiser.type_embedding's rows.
_COND, _HUMAN, _ROBOT, _FUTURE = range(4)


@dataclass(frozen=True)
class MotionNormalisation(NormalisationParts):
    """The normalisation of the model's two kinds of input: the human frames and the robot joints
    (the robot's also normalises the predicted future, which is robot joints). Its document is
    ``{"human": {"mean", "std"}, "robot": {...}}`` (:class:`~rhino_bt.normalisation.NormalisationParts`).

    Args:
        human: the human features' (``human_dim``).
        robot: the robot joints' (``robot_dim``).
    """

    human: Normalisation
    robot: Normalisation

    @classmethod
    def identity(cls, human_dim: int, robot_dim: int) -> MotionNormalisation:
        """Values read as they are (a model not fitted yet).

        Args:
            human_dim: width of one human frame.
            robot_dim: width of one robot frame.

        Returns:
            The normalisation.
        """
        return cls(Normalisation.identity(human_dim), Normalisation.identity(robot_dim))

    @classmethod
    def fit(cls, human: np.ndarray | torch.Tensor, robot: np.ndarray | torch.Tensor,
            std_floor: float = STD_FLOOR) -> MotionNormalisation:
        """The normalisation of a training set.

        Args:
            human: (..., human_dim) human frames.
            robot: (..., robot_dim) robot frames (history and future alike).
            std_floor: the smallest std kept.

        Returns:
            The normalisation.

        Raises:
            ValueError: for an empty set or non-finite values.
        """
        return cls(Normalisation.fit(human, std_floor), Normalisation.fit(robot, std_floor))


@dataclass(frozen=True)
class MotionBatch:
    """A batch of training windows, in raw (unnormalised) values.

    Args:
        human: (B, history, human_dim) the human frames; None for a model without ``use_human``.
        robot: (B, history, robot_dim) the robot's joints.
        occupancy: (B, occupancy_dim) the occupancy one-hot of the window, or (B, history,
            occupancy_dim) one per frame.
        intention: (B,) long, the intention class of each window (:data:`NULL_CLASS` for none).
        future: (B, horizon, robot_dim) the robot's joints that followed.
    """

    human: torch.Tensor | None
    robot: torch.Tensor
    occupancy: torch.Tensor
    intention: torch.Tensor
    future: torch.Tensor

    @property
    def batch_size(self) -> int:
        """B."""
        return int(self.robot.shape[0])

    def to(self, device: torch.device | str) -> MotionBatch:
        """The batch on ``device``.

        Args:
            device: the device.

        Returns:
            A new batch.
        """
        return MotionBatch(None if self.human is None else self.human.to(device), self.robot.to(device),
                           self.occupancy.to(device), self.intention.to(device), self.future.to(device))


def cosine_alpha_bar(steps: int, offset: float = COSINE_OFFSET) -> torch.Tensor:
    """ᾱ_t of Nichol & Dhariwal's cosine schedule, through its clipped betas.

    ``f(t) = cos²((t / T + s) / (1 + s) · π / 2)``, ``β_t = min(1 - f(t + 1) / f(t), 0.999)`` and
    ``ᾱ_t = Π_{i ≤ t} (1 - β_i)`` for ``t = 0 .. T - 1``: from just below 1 to almost 0.

    Args:
        steps: T, the diffusion steps.
        offset: s.

    Returns:
        (T,) float64, decreasing.

    Raises:
        ValueError: for fewer than one step.
    """
    if steps < 1:
        raise ValueError(f"a diffusion schedule has at least one step, got {steps}")
    t = torch.arange(steps + 1, dtype=torch.float64) / steps
    f = torch.cos((t + offset) / (1 + offset) * math.pi / 2) ** 2
    betas = (1 - f[1:] / f[:-1]).clamp(max=MAX_BETA)
    return torch.cumprod(1 - betas, dim=0)


def ddim_timesteps(diffusion_steps: int, sampling_steps: int) -> torch.Tensor:
    """The training steps a DDIM sample visits, in the order it visits them.

    Evenly spaced and trailing: ``T - 1`` first (almost pure noise, where a sample starts),
    then every ``T / S`` steps down; the step after the last is ``x0`` itself.

    Args:
        diffusion_steps: T.
        sampling_steps: S, at most T.

    Returns:
        (S,) long, strictly decreasing, from T - 1.

    Raises:
        ValueError: for S outside [1, T].
    """
    if not 1 <= sampling_steps <= diffusion_steps:
        raise ValueError(f"DDIM takes 1 to {diffusion_steps} steps of a {diffusion_steps}-step schedule, "
                         f"got {sampling_steps}")
    fractions = torch.arange(sampling_steps, dtype=torch.float64) * diffusion_steps / sampling_steps
    return (diffusion_steps - fractions).round().long() - 1


def timestep_embedding(timestep: torch.Tensor, dim: int, max_period: float = 10000.0) -> torch.Tensor:
    """The sinusoidal embedding of diffusion timesteps (sines then cosines, as in DDPM/MDM).

    Args:
        timestep: (B,) the steps (integers, as any dtype).
        dim: the width, even.
        max_period: the longest wavelength.

    Returns:
        (B, dim) float32.
    """
    half = dim // 2
    frequency = torch.exp(-math.log(max_period) * torch.arange(half, dtype=torch.float32,
                                                              device=timestep.device) / half)
    angle = timestep.float().unsqueeze(1) * frequency.unsqueeze(0)
    return torch.cat([angle.sin(), angle.cos()], dim=1)


def motion_loss(predicted: torch.Tensor, target: torch.Tensor, last_frame: torch.Tensor,
                velocity_weight: float) -> dict[str, torch.Tensor]:
    """The loss of a predicted future: reconstruction plus weighted velocity (module docstring).

    Args:
        predicted: (B, F, D) the predicted future (normalised).
        target: (B, F, D) the true future (normalised).
        last_frame: (B, D) the last history frame, which the first future frame's velocity is
            taken against.
        velocity_weight: the velocity term's weight.

    Returns:
        ``total``, ``recon`` (the MSE of the frames) and ``velocity`` (the MSE of the
        frame-to-frame differences, unweighted), each a scalar tensor.
    """
    anchor = last_frame.unsqueeze(1)
    recon = F.mse_loss(predicted, target)
    velocity = F.mse_loss(torch.diff(torch.cat([anchor, predicted], dim=1), dim=1),
                          torch.diff(torch.cat([anchor, target], dim=1), dim=1))
    return {"total": recon + velocity_weight * velocity, "recon": recon, "velocity": velocity}


def zero_velocity(robot: torch.Tensor, horizon: int) -> torch.Tensor:
    """The zero-velocity baseline: the last robot frame, held for ``horizon`` frames.

    Args:
        robot: (B, H, D) the robot's history.
        horizon: F.

    Returns:
        (B, F, D).
    """
    return robot[:, -1:].expand(-1, horizon, -1).clone()


class MotionDenoiser(nn.Module):
    """The transformer that gives the clean future from the context and, for a diffusion model,
    the noisy future and its timestep (module docstring); with ``use_diffusion=False`` it
    regresses the future from learned queries.

    Args:
        config: its configuration.
    """

    def __init__(self, config: MotionDiffusionConfig) -> None:
        super().__init__()
        self.config = config
        d = config.dim_model
        self.human_proj = nn.Linear(config.human_dim, d) if config.use_human else None
        self.robot_proj = nn.Linear(config.robot_input_dim, d)
        if config.use_diffusion:
            self.future_proj: nn.Linear | None = nn.Linear(config.robot_dim, d)
            self.time_mlp: nn.Sequential | None = nn.Sequential(nn.Linear(d, d), nn.SiLU(), nn.Linear(d, d))
            self.future_queries: nn.Parameter | None = None
        else:
            self.future_proj, self.time_mlp = None, None
            self.future_queries = nn.Parameter(torch.randn(config.horizon, d) * 0.02)
        self.class_embedding = nn.Embedding(config.n_classes, d)
        self.null_class_embedding = nn.Parameter(torch.randn(d) * 0.02)
        nn.init.normal_(self.class_embedding.weight, std=0.02)
        self.frame_embedding = nn.Embedding(config.history + config.horizon, d)
        self.type_embedding = nn.Embedding(4, d)
        nn.init.normal_(self.frame_embedding.weight, std=0.02)
        nn.init.normal_(self.type_embedding.weight, std=0.02)
        self.input_dropout = nn.Dropout(config.dropout)
        layer = nn.TransformerEncoderLayer(d, config.n_heads, config.dim_feedforward, config.dropout,
                                           activation=config.feedforward_activation, batch_first=True,
                                           norm_first=True)
        # Nested tensors only pay off with padding masks, which the fixed-length windows lack.
        self.encoder = nn.TransformerEncoder(layer, config.n_layers, norm=nn.LayerNorm(d),
                                             enable_nested_tensor=False)
        self.readout = nn.Linear(d, config.robot_dim)

    def context_tokens(self, human: torch.Tensor | None, robot: torch.Tensor) -> torch.Tensor:
        """The history tokens, embedded once per sample (they do not change over DDIM steps).

        Args:
            human: (B, history, human_dim) normalised human frames (ignored without ``use_human``).
            robot: (B, history, robot_dim + occupancy_dim) normalised joints with the occupancy.

        Returns:
            (B, 2 history, dim_model) interleaved ``h_1, r_1, ...`` or, without ``use_human``,
            (B, history, dim_model) robot tokens, with their frame and type embeddings.
        """
        h = self.config.history
        frames = self.frame_embedding.weight[:h]
        robot_tokens = self.robot_proj(robot) + frames + self.type_embedding.weight[_ROBOT]
        if self.human_proj is None or human is None:
            out: torch.Tensor = robot_tokens
            return out
        human_tokens = self.human_proj(human) + frames + self.type_embedding.weight[_HUMAN]
        return torch.stack([human_tokens, robot_tokens], dim=2).flatten(1, 2)

    def intention_embedding(self, intention: torch.Tensor) -> torch.Tensor:
        """The intention's embedding, the null embedding where it is :data:`NULL_CLASS` (or always
        without ``use_intention``).

        Args:
            intention: (B,) long, classes or :data:`NULL_CLASS`.

        Returns:
            (B, dim_model).
        """
        null = self.null_class_embedding.expand(intention.shape[0], -1)
        if not self.config.use_intention:
            return null
        known = intention >= 0
        embedded = self.class_embedding(intention.clamp(min=0))
        return torch.where(known.unsqueeze(1), embedded, null)

    def forward(self, context: torch.Tensor, future: torch.Tensor | None, timestep: torch.Tensor | None,
                intention: torch.Tensor) -> torch.Tensor:
        """The predicted clean future.

        Args:
            context: (B, L, dim_model) :meth:`context_tokens`.
            future: (B, horizon, robot_dim) the noisy normalised future ``x_t`` (a diffusion
                model), or None (``use_diffusion=False``).
            timestep: (B,) long, the diffusion step of ``future``; None without diffusion.
            intention: (B,) long, classes or :data:`NULL_CLASS`.

        Returns:
            (B, horizon, robot_dim) the normalised clean future ``x̂0``.

        Raises:
            ValueError: for a noisy future or timestep missing from a diffusion model, or given
                to one without diffusion.
        """
        c = self.config
        b = context.shape[0]
        cond = self.intention_embedding(intention)
        if self.future_proj is not None and self.time_mlp is not None:
            if future is None or timestep is None:
                raise ValueError("a diffusion denoiser needs the noisy future and its timestep")
            cond = cond + self.time_mlp(timestep_embedding(timestep, c.dim_model))
            future_tokens = self.future_proj(future)
        elif self.future_queries is not None:
            if future is not None or timestep is not None:
                raise ValueError("a denoiser without diffusion regresses the future: give no future or timestep")
            future_tokens = self.future_queries.expand(b, -1, -1)
        else:  # pragma: no cover - __init__ builds one of the two
            raise RuntimeError("a denoiser has either its future projection or its future queries")
        future_tokens = (future_tokens + self.frame_embedding.weight[c.history:]
                         + self.type_embedding.weight[_FUTURE])
        cond_token = (cond + self.type_embedding.weight[_COND]).unsqueeze(1)
        tokens = self.input_dropout(torch.cat([cond_token, context, future_tokens], dim=1))
        encoded = self.encoder(tokens)
        out: torch.Tensor = self.readout(encoded[:, -c.horizon:])
        return out


class MotionDiffusion(nn.Module):
    """The interactive-motion model: the denoiser, its diffusion schedule and its normalisation
    (module docstring). Every public method takes and gives raw values.

    Args:
        config: its configuration.
        normalisation: the training set's; None: the identity (fit one and
            :meth:`set_normalisation` before training on raw values).

    Raises:
        ValueError: for a normalisation whose widths are not the configuration's.
    """

    alpha_bar: torch.Tensor
    human_mean: torch.Tensor
    human_std: torch.Tensor
    robot_mean: torch.Tensor
    robot_std: torch.Tensor

    def __init__(self, config: MotionDiffusionConfig, normalisation: MotionNormalisation | None = None) -> None:
        super().__init__()
        self.config = config
        self.denoiser = MotionDenoiser(config)
        # The schedule follows from the configuration: kept out of the state_dict.
        self.register_buffer("alpha_bar", cosine_alpha_bar(config.diffusion_steps).float(), persistent=False)
        for name, dim in (("human", config.human_dim), ("robot", config.robot_dim)):
            self.register_buffer(f"{name}_mean", torch.zeros(dim))
            self.register_buffer(f"{name}_std", torch.ones(dim))
        if normalisation is not None:
            self.set_normalisation(normalisation)

    @property
    def normalisation(self) -> MotionNormalisation:
        """The normalisation the model applies (from its buffers)."""
        def part(mean: torch.Tensor, std: torch.Tensor) -> Normalisation:
            return Normalisation(mean.detach().cpu().numpy(), std.detach().cpu().numpy())
        return MotionNormalisation(part(self.human_mean, self.human_std), part(self.robot_mean, self.robot_std))

    def set_normalisation(self, normalisation: MotionNormalisation) -> None:
        """Apply ``normalisation`` from now on (it is stored in the buffers, so in the state_dict).

        Args:
            normalisation: the training set's.

        Raises:
            ValueError: for widths that are not the configuration's.
        """
        c = self.config
        if normalisation.human.dim != c.human_dim or normalisation.robot.dim != c.robot_dim:
            raise ValueError(f"the normalisation is for human {normalisation.human.dim} and robot "
                             f"{normalisation.robot.dim} features, the model reads {c.human_dim} and {c.robot_dim}")
        with torch.no_grad():
            for name, part in (("human", normalisation.human), ("robot", normalisation.robot)):
                getattr(self, f"{name}_mean").copy_(torch.from_numpy(part.mean))
                getattr(self, f"{name}_std").copy_(torch.from_numpy(part.std))

    def _inputs(self, human: torch.Tensor | None, robot: torch.Tensor, occupancy: torch.Tensor,
                intention: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor]:
        """The context tokens and the intention (NULL_CLASS for none), after checking the shapes."""
        c = self.config
        # Arrays from numpy arrive as float64; the weights are float32.
        dtype = self.robot_mean.dtype
        robot = robot.to(dtype)
        human = None if human is None else human.to(dtype)
        if robot.ndim != 3 or robot.shape[1:] != (c.history, c.robot_dim):
            raise ValueError(f"robot must be (B, {c.history}, {c.robot_dim}), got {tuple(robot.shape)}")
        b = robot.shape[0]
        if c.use_human:
            if human is None:
                raise ValueError("this model reads the human frames (use_human): give them")
            if tuple(human.shape) != (b, c.history, c.human_dim):
                raise ValueError(f"human must be ({b}, {c.history}, {c.human_dim}), got {tuple(human.shape)}")
        if occupancy.ndim == 2:
            occupancy = occupancy.unsqueeze(1).expand(-1, c.history, -1)
        if tuple(occupancy.shape) != (b, c.history, c.occupancy_dim):
            raise ValueError(f"occupancy must be ({b}, {c.occupancy_dim}) or ({b}, {c.history}, "
                             f"{c.occupancy_dim}), got {tuple(occupancy.shape)}")
        if intention is None:
            intention = torch.full((b,), NULL_CLASS, dtype=torch.long, device=robot.device)
        if tuple(intention.shape) != (b,) or intention.dtype != torch.long:
            raise ValueError(f"intention must be ({b},) long, got {tuple(intention.shape)} {intention.dtype}")
        if bool(((intention < NULL_CLASS) | (intention >= c.n_classes)).any()):
            raise ValueError(f"an intention is a class in [0, {c.n_classes}) or NULL_CLASS ({NULL_CLASS}), "
                             f"got {intention.tolist()}")
        robot_in = torch.cat([self._normalise_robot(robot), occupancy.to(dtype)], dim=2)
        human_in = None if human is None or not c.use_human else (human - self.human_mean) / self.human_std
        return self.denoiser.context_tokens(human_in, robot_in), intention

    def _normalise_robot(self, joints: torch.Tensor) -> torch.Tensor:
        return (joints - self.robot_mean) / self.robot_std

    def loss(self, batch: MotionBatch, generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        """The training loss of a batch (module docstring).

        A diffusion model draws a timestep and noise per sample and predicts ``x0`` from the
        noised future; in training mode (``self.training``) each intention is replaced by the
        null embedding with probability ``class_dropout``. Without diffusion the future is
        regressed directly. The loss is computed in normalised units.

        Args:
            batch: raw values (:class:`MotionBatch`).
            generator: the source of the timesteps, noise and class dropout (on the model's
                device); None: torch's global one.

        Returns:
            ``total`` (to minimise), ``recon`` and ``velocity`` (unweighted), scalar tensors.

        Raises:
            ValueError: for shapes that are not the configuration's, or an intention out of range.
        """
        c = self.config
        context, intention = self._inputs(batch.human, batch.robot, batch.occupancy, batch.intention)
        b = batch.batch_size
        if tuple(batch.future.shape) != (b, c.horizon, c.robot_dim):
            raise ValueError(f"future must be ({b}, {c.horizon}, {c.robot_dim}), got {tuple(batch.future.shape)}")
        device = batch.robot.device
        if self.training and c.use_intention and c.class_dropout > 0:
            dropped = torch.rand(b, generator=generator, device=device) < c.class_dropout
            intention = torch.where(dropped, torch.full_like(intention, NULL_CLASS), intention)
        x0 = self._normalise_robot(batch.future.to(self.robot_mean.dtype))
        if c.use_diffusion:
            timestep = torch.randint(0, c.diffusion_steps, (b,), generator=generator, device=device)
            noise = torch.randn(x0.shape, generator=generator, device=device, dtype=x0.dtype)
            ab = self.alpha_bar[timestep].view(b, 1, 1)
            noisy = ab.sqrt() * x0 + (1 - ab).sqrt() * noise
            predicted = self.denoiser(context, noisy, timestep, intention)
        else:
            predicted = self.denoiser(context, None, None, intention)
        last = self._normalise_robot(batch.robot[:, -1].to(self.robot_mean.dtype))
        return motion_loss(predicted, x0, last, c.velocity_weight)

    def _guided_x0(self, context: torch.Tensor, noisy: torch.Tensor | None, timestep: torch.Tensor | None,
                   intention: torch.Tensor, scale: float) -> torch.Tensor:
        """x̂0 under guidance ``scale``: one forward pass for the conditional model alone (scale 1,
        or no intention to guide by), else both branches batched."""
        conditional = self.config.use_intention and bool((intention != NULL_CLASS).any())
        if scale == 1.0 or not conditional:
            out: torch.Tensor = self.denoiser(context, noisy, timestep, intention)
            return out
        null = torch.full_like(intention, NULL_CLASS)
        both: torch.Tensor = self.denoiser(
            torch.cat([context, context]), None if noisy is None else torch.cat([noisy, noisy]),
            None if timestep is None else torch.cat([timestep, timestep]), torch.cat([intention, null]))
        cond, uncond = both.chunk(2)
        return uncond + scale * (cond - uncond)

    def sample(self, human: torch.Tensor | None, robot: torch.Tensor, occupancy: torch.Tensor,
               intention: torch.Tensor | None, generator: torch.Generator | None = None,
               guidance_scale: float | None = None) -> torch.Tensor:
        """The robot's next frames, by DDIM with classifier-free guidance (module docstring), in
        eval mode and without gradients (a model in training mode is put back).

        Without diffusion (``use_diffusion=False``) it is the direct prediction: conditional
        (scale 1) unless ``guidance_scale`` is given, the configuration's being a diffusion
        model's; the generator is not used.

        Args:
            human: (B, history, human_dim) raw human frames; None for a model without ``use_human``.
            robot: (B, history, robot_dim) raw robot joints.
            occupancy: (B, occupancy_dim) or (B, history, occupancy_dim) the occupancy one-hot.
            intention: (B,) long, the intention classes (:data:`NULL_CLASS` for none); None:
                unconditional for every sample.
            generator: the initial noise's source (on the model's device); the same generator
                state gives the same sample. None: torch's global one.
            guidance_scale: ``s``; None: the configuration's (1 without diffusion). 1 is the
                conditional model alone, 0 the unconditional one.

        Returns:
            (B, horizon, robot_dim) raw joints.

        Raises:
            ValueError: for shapes that are not the configuration's, an intention out of range,
                or a negative guidance scale.
        """
        c = self.config
        default = c.guidance_scale if c.use_diffusion else 1.0
        scale = default if guidance_scale is None else float(guidance_scale)
        if not scale >= 0.0 or not math.isfinite(scale):
            raise ValueError(f"the guidance scale must be a non-negative number, got {guidance_scale!r}")
        was_training = self.training
        if was_training:
            self.eval()
        try:
            with torch.no_grad():
                context, intention_in = self._inputs(human, robot, occupancy, intention)
                if not c.use_diffusion:
                    x0 = self._guided_x0(context, None, None, intention_in, scale)
                else:
                    x0 = self._ddim(context, intention_in, scale, generator)
                return x0 * self.robot_std + self.robot_mean
        finally:
            if was_training:
                self.train()

    def _ddim(self, context: torch.Tensor, intention: torch.Tensor, scale: float,
              generator: torch.Generator | None) -> torch.Tensor:
        """Deterministic DDIM (η = 0) from Gaussian noise to the normalised x̂0."""
        c = self.config
        b = context.shape[0]
        x = torch.randn((b, c.horizon, c.robot_dim), generator=generator, device=context.device,
                        dtype=context.dtype)
        steps = ddim_timesteps(c.diffusion_steps, c.sampling_steps).tolist()
        x0 = x
        for i, t in enumerate(steps):
            timestep = torch.full((b,), t, dtype=torch.long, device=context.device)
            x0 = self._guided_x0(context, x, timestep, intention, scale)
            if i + 1 == len(steps):
                break
            ab, ab_next = self.alpha_bar[t], self.alpha_bar[steps[i + 1]]
            eps = (x - ab.sqrt() * x0) / (1 - ab).sqrt()
            x = ab_next.sqrt() * x0 + (1 - ab_next).sqrt() * eps
        return x0
