"""ACT, the skill policy of RHINO: a chunk of future actions and a success signal per tick.

ACT (Action Chunking with Transformers, Zhao et al. 2023) is a conditional VAE whose decoder is a
DETR-like transformer. Written here in plain torch, in LeRobot's manner and with its module
names, so a reader of either finds the other's parts:

- **the VAE encoder** (training only): a transformer encoder over ``[CLS, state, a_1 ... a_k]``
  (the normalised joint state and the target chunk, each projected to ``dim_model``, with a
  fixed sinusoidal position embedding and the chunk's padding mask). Its output at CLS gives the
  mean and log-variance of the *style latent* ``z``, sampled by reparameterisation; the KL to
  the standard normal is the VAE's regulariser. At inference, and always without ``use_vae``,
  ``z`` is zeros (the prior's mean), so a prediction is deterministic;
- **the main encoder**: the tokens ``[z, state, image cells]``. Each view goes through one shared
  backbone (a small strided CNN or a ResNet-18 with group norm, randomly initialised); a 1x1
  convolution projects its feature map to ``dim_model``, and every cell becomes a token with a
  2D sinusoidal position embedding and a learned embedding of its view (rhino-bt's addition: in
  ACT the views are told apart by their content only). The latent and state tokens have
  learned position embeddings. As in DETR, the position embeddings are added to the queries and
  keys of every layer, not to the values;
- **the decoder**: ``chunk_size`` learned queries attend to each other and to the encoder's
  output; a linear **action head** turns each into an action;
- **the success head** (the paper's learned success signal): the mean of the encoder's outputs
  at the state and image tokens, through a linear layer, gives one logit, trained with binary
  cross entropy on the recorded success label (the released code instead appends the label to
  the action and regresses it under L1). The latent token is left out of the readout; the other
  tokens still see it through attention in training, but the KL term keeps ``z`` close to the
  zeros it is at inference.

The training loss (:meth:`ACTPolicy.forward`) is the L1 error of the non-padded actions, plus
``kl_weight`` times the KL, plus ``success_weight`` times the success cross entropy.

At inference (:meth:`ACTPolicy.predict_chunk`) a new chunk is predicted every tick and
:class:`TemporalEnsembler` averages every chunk's prediction for the current tick (ACT's
temporal ensembling). The success probability is not a chunk: it is the head's reading of the
current observation, so it is taken raw from the newest prediction; smoothing it over ticks is
the caller's choice (a debouncer adds less lag than an average over 30 stale readings).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import torch
import torch.nn.functional as F
from torch import nn

from rhino_bt.policies.act.augment import add_state_noise
from rhino_bt.policies.act.configuration import ACTION, ACTION_IS_PAD, OBS_STATE, SUCCESS, ACTConfig


def _group_norm(channels: int) -> nn.GroupNorm:
    # Group norm, not batch norm: a randomly initialised backbone trained on small batches of
    # correlated frames gets unreliable batch statistics (the released code freezes pretrained ones).
    return nn.GroupNorm(min(32, channels // 4), channels)


def _halved(size: int, times: int) -> int:
    """A side after ``times`` stride-2 convolutions (or poolings) of kernel 2p + 1 and padding p."""
    for _ in range(times):
        size = (size - 1) // 2 + 1
    return size


class SmallCNN(nn.Module):
    """The CPU backbone: 4 blocks of a stride-2 3x3 convolution, group norm and ReLU (32, 64, 128,
    256 channels, about 0.4 M parameters); a 120x160 image gives an 8x10 feature map.

    Args:
        channels: the blocks' output channels.
    """

    def __init__(self, channels: tuple[int, ...] = (32, 64, 128, 256)) -> None:
        super().__init__()
        blocks: list[nn.Module] = []
        inputs = 3
        for outputs in channels:
            blocks += [nn.Conv2d(inputs, outputs, 3, stride=2, padding=1, bias=False), _group_norm(outputs),
                       nn.ReLU(inplace=True)]
            inputs = outputs
        self.layers = nn.Sequential(*blocks)
        self.out_channels = channels[-1]
        self.n_strides = len(channels)

    def feature_shape(self, image_size: tuple[int, int]) -> tuple[int, int]:
        """(h, w) of the feature map of an (H, W) image."""
        return _halved(image_size[0], self.n_strides), _halved(image_size[1], self.n_strides)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """(N, 3, H, W) centred images in; (N, out_channels, h, w) features out."""
        out: torch.Tensor = self.layers(images)
        return out


class BasicBlock(nn.Module):
    """ResNet's two-convolution residual block, with group norm.

    Args:
        inputs: input channels.
        outputs: output channels.
        stride: the first convolution's stride (2 halves the map).
    """

    def __init__(self, inputs: int, outputs: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(inputs, outputs, 3, stride=stride, padding=1, bias=False)
        self.bn1 = _group_norm(outputs)
        self.conv2 = nn.Conv2d(outputs, outputs, 3, padding=1, bias=False)
        self.bn2 = _group_norm(outputs)
        self.downsample: nn.Module = nn.Identity()
        if stride != 1 or inputs != outputs:
            self.downsample = nn.Sequential(nn.Conv2d(inputs, outputs, 1, stride=stride, bias=False),
                                            _group_norm(outputs))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(N, inputs, h, w) in; (N, outputs, h / stride, w / stride) out."""
        out = F.relu(self.bn1(self.conv1(x)), inplace=True)
        out = self.bn2(self.conv2(out))
        return F.relu(out + self.downsample(x), inplace=True)


class ResNet18(nn.Module):
    """The paper's backbone: ResNet-18 up to its last stage (512 channels, stride 32), with group
    norm and random initialisation (no pretrained weights are downloaded)."""

    def __init__(self) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(3, 64, 7, stride=2, padding=3, bias=False)
        self.bn1 = _group_norm(64)
        self.maxpool = nn.MaxPool2d(3, stride=2, padding=1)
        stages = []
        inputs = 64
        for outputs, stride in ((64, 1), (128, 2), (256, 2), (512, 2)):
            stages.append(nn.Sequential(BasicBlock(inputs, outputs, stride), BasicBlock(outputs, outputs, 1)))
            inputs = outputs
        self.layer1, self.layer2, self.layer3, self.layer4 = stages
        self.out_channels = 512
        for module in self.modules():
            if isinstance(module, nn.Conv2d):
                nn.init.kaiming_normal_(module.weight, mode="fan_out", nonlinearity="relu")

    def feature_shape(self, image_size: tuple[int, int]) -> tuple[int, int]:
        """(h, w) of the feature map of an (H, W) image."""
        return _halved(image_size[0], 5), _halved(image_size[1], 5)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """(N, 3, H, W) centred images in; (N, 512, H / 32, W / 32) features out."""
        x = self.maxpool(F.relu(self.bn1(self.conv1(images)), inplace=True))
        out: torch.Tensor = self.layer4(self.layer3(self.layer2(self.layer1(x))))
        return out


def build_backbone(name: str) -> SmallCNN | ResNet18:
    """The backbone ``name`` (``small_cnn`` or ``resnet18``), freshly initialised.

    Args:
        name: :data:`rhino_bt.policies.act.configuration.VISION_BACKBONES`' name.

    Returns:
        The backbone.

    Raises:
        ValueError: for an unknown name.
    """
    if name == "small_cnn":
        return SmallCNN()
    if name == "resnet18":
        return ResNet18()
    raise ValueError(f"unknown vision backbone {name!r}: expected small_cnn or resnet18")


def sinusoidal_position_embedding(n_positions: int, dim: int) -> torch.Tensor:
    """The transformer's fixed 1D position embedding (LeRobot's
    ``create_sinusoidal_pos_embedding``): sine on even channels, cosine on odd ones.

    Args:
        n_positions: positions.
        dim: channels.

    Returns:
        (n_positions, dim) float32.
    """
    position = torch.arange(n_positions, dtype=torch.float64).unsqueeze(1)
    frequency = 10000.0 ** (2 * (torch.arange(dim, dtype=torch.float64) // 2) / dim)
    table = position / frequency
    table[:, 0::2] = torch.sin(table[:, 0::2])
    table[:, 1::2] = torch.cos(table[:, 1::2])
    return table.float()


def sinusoidal_position_embedding_2d(height: int, width: int, dim: int) -> torch.Tensor:
    """DETR's 2D position embedding of a feature map (LeRobot's
    ``ACTSinusoidalPositionEmbedding2d``): half the channels encode the row, half the column,
    each normalised to [0, 2π] over the map.

    Args:
        height: rows of the map.
        width: columns of the map.
        dim: channels (even).

    Returns:
        (height * width, dim) float32, row-major cells.
    """
    half, eps = dim // 2, 1e-6
    rows = torch.arange(1, height + 1, dtype=torch.float64) / (height + eps) * 2 * math.pi
    cols = torch.arange(1, width + 1, dtype=torch.float64) / (width + eps) * 2 * math.pi
    frequency = 10000.0 ** (2 * (torch.arange(half, dtype=torch.float64) // 2) / half)

    def encode(values: torch.Tensor) -> torch.Tensor:
        table = values.unsqueeze(1) / frequency
        return torch.stack([table[:, 0::2].sin(), table[:, 1::2].cos()], dim=2).flatten(1)  # interleaved

    y = encode(rows).unsqueeze(1).expand(height, width, half)
    x = encode(cols).unsqueeze(0).expand(height, width, half)
    return torch.cat([y, x], dim=2).reshape(height * width, dim).float()


class ACTAttention(nn.Module):
    """Multi-head attention on (B, L, D) tokens, its query and key given apart from its value
    (DETR's position embeddings go into the first two only).

    Args:
        dim: token width.
        n_heads: heads.
        dropout: attention dropout in training.
    """

    def __init__(self, dim: int, n_heads: int, dropout: float) -> None:
        super().__init__()
        self.n_heads = n_heads
        self.dropout = dropout
        self.in_proj_weight = nn.Parameter(torch.empty(3 * dim, dim))
        self.in_proj_bias = nn.Parameter(torch.zeros(3 * dim))
        self.out_proj = nn.Linear(dim, dim)
        nn.init.xavier_uniform_(self.in_proj_weight)

    def forward(self, query: torch.Tensor, key: torch.Tensor, value: torch.Tensor,
                key_padding_mask: torch.Tensor | None = None) -> torch.Tensor:
        """Attention of ``query`` (B, L, D) to ``key`` and ``value`` (B, S, D).

        Args:
            query: the queries' tokens.
            key: the keys' tokens (the same object as ``query`` for self-attention, projected
                in one product).
            value: the values' tokens.
            key_padding_mask: (B, S) bool, True for keys to ignore.

        Returns:
            (B, L, D).
        """
        b, length, dim = query.shape
        w, bias = self.in_proj_weight, self.in_proj_bias
        if key is query:
            q, k = F.linear(query, w[: 2 * dim], bias[: 2 * dim]).chunk(2, dim=-1)
        else:
            q = F.linear(query, w[:dim], bias[:dim])
            k = F.linear(key, w[dim: 2 * dim], bias[dim: 2 * dim])
        v = F.linear(value, w[2 * dim:], bias[2 * dim:])
        head = dim // self.n_heads
        q = q.view(b, length, self.n_heads, head).transpose(1, 2)
        k = k.view(b, -1, self.n_heads, head).transpose(1, 2)
        v = v.view(b, -1, self.n_heads, head).transpose(1, 2)
        mask = None if key_padding_mask is None else ~key_padding_mask[:, None, None, :]
        out = F.scaled_dot_product_attention(q, k, v, attn_mask=mask,
                                             dropout_p=self.dropout if self.training else 0.0)
        projected: torch.Tensor = self.out_proj(out.transpose(1, 2).reshape(b, length, dim))
        return projected


def _activation(name: str) -> nn.Module:
    return nn.GELU() if name == "gelu" else nn.ReLU()


class ACTEncoderLayer(nn.Module):
    """One encoder layer: self-attention and a feed-forward block, post-norm unless ``pre_norm``.

    Args:
        config: the sizes, dropout and norm placement.
    """

    def __init__(self, config: ACTConfig) -> None:
        super().__init__()
        d = config.dim_model
        self.self_attn = ACTAttention(d, config.n_heads, config.dropout)
        self.linear1 = nn.Linear(d, config.dim_feedforward)
        self.linear2 = nn.Linear(config.dim_feedforward, d)
        self.activation = _activation(config.feedforward_activation)
        self.dropout = nn.Dropout(config.dropout)
        self.dropout1 = nn.Dropout(config.dropout)
        self.dropout2 = nn.Dropout(config.dropout)
        self.norm1 = nn.LayerNorm(d)
        self.norm2 = nn.LayerNorm(d)
        self.pre_norm = config.pre_norm

    def forward(self, x: torch.Tensor, pos_embed: torch.Tensor,
                key_padding_mask: torch.Tensor | None = None) -> torch.Tensor:
        """(B, L, D) tokens and their (1, L, D) position embedding in; (B, L, D) out.

        Args:
            x: the tokens.
            pos_embed: their position embedding (added to queries and keys).
            key_padding_mask: (B, L) bool, True for tokens no one attends to.

        Returns:
            The layer's output tokens.
        """
        skip = x
        if self.pre_norm:
            x = self.norm1(x)
        qk = x + pos_embed
        x = skip + self.dropout1(self.self_attn(qk, qk, x, key_padding_mask))
        if self.pre_norm:
            skip, x = x, self.norm2(x)
        else:
            x = self.norm1(x)
            skip = x
        x = skip + self.dropout2(self.linear2(self.dropout(self.activation(self.linear1(x)))))
        if not self.pre_norm:
            x = self.norm2(x)
        return x


class ACTEncoder(nn.Module):
    """A stack of :class:`ACTEncoderLayer` (a final norm with ``pre_norm``).

    Args:
        config: the layers' sizes.
        n_layers: how many.
    """

    def __init__(self, config: ACTConfig, n_layers: int) -> None:
        super().__init__()
        self.layers = nn.ModuleList(ACTEncoderLayer(config) for _ in range(n_layers))
        self.norm: nn.Module = nn.LayerNorm(config.dim_model) if config.pre_norm else nn.Identity()

    def forward(self, x: torch.Tensor, pos_embed: torch.Tensor,
                key_padding_mask: torch.Tensor | None = None) -> torch.Tensor:
        """(B, L, D) tokens, (1, L, D) position embedding and optional (B, L) mask in; (B, L, D) out.

        Args:
            x: the tokens.
            pos_embed: their position embedding.
            key_padding_mask: (B, L) bool, True for tokens no one attends to.

        Returns:
            The encoded tokens.
        """
        for layer in self.layers:
            x = layer(x, pos_embed, key_padding_mask)
        out: torch.Tensor = self.norm(x)
        return out


class ACTDecoderLayer(nn.Module):
    """One decoder layer: self-attention of the queries, cross-attention to the encoder's output,
    a feed-forward block; post-norm unless ``pre_norm``.

    Args:
        config: the sizes, dropout and norm placement.
    """

    def __init__(self, config: ACTConfig) -> None:
        super().__init__()
        d = config.dim_model
        self.self_attn = ACTAttention(d, config.n_heads, config.dropout)
        self.multihead_attn = ACTAttention(d, config.n_heads, config.dropout)
        self.linear1 = nn.Linear(d, config.dim_feedforward)
        self.linear2 = nn.Linear(config.dim_feedforward, d)
        self.activation = _activation(config.feedforward_activation)
        self.dropout = nn.Dropout(config.dropout)
        self.dropout1 = nn.Dropout(config.dropout)
        self.dropout2 = nn.Dropout(config.dropout)
        self.dropout3 = nn.Dropout(config.dropout)
        self.norm1 = nn.LayerNorm(d)
        self.norm2 = nn.LayerNorm(d)
        self.norm3 = nn.LayerNorm(d)
        self.pre_norm = config.pre_norm

    def forward(self, x: torch.Tensor, encoder_out: torch.Tensor, decoder_pos_embed: torch.Tensor,
                encoder_pos_embed: torch.Tensor) -> torch.Tensor:
        """The queries (B, chunk, D) after one layer.

        Args:
            x: the queries' tokens.
            encoder_out: (B, L, D) the encoder's output.
            decoder_pos_embed: (1, chunk, D) the queries' position embedding.
            encoder_pos_embed: (1, L, D) the encoder tokens' position embedding.

        Returns:
            (B, chunk, D).
        """
        skip = x
        if self.pre_norm:
            x = self.norm1(x)
        qk = x + decoder_pos_embed
        x = skip + self.dropout1(self.self_attn(qk, qk, x))
        if self.pre_norm:
            skip, x = x, self.norm2(x)
        else:
            x = self.norm1(x)
            skip = x
        x = skip + self.dropout2(self.multihead_attn(x + decoder_pos_embed, encoder_out + encoder_pos_embed,
                                                     encoder_out))
        if self.pre_norm:
            skip, x = x, self.norm3(x)
        else:
            x = self.norm2(x)
            skip = x
        x = skip + self.dropout3(self.linear2(self.dropout(self.activation(self.linear1(x)))))
        if not self.pre_norm:
            x = self.norm3(x)
        return x


class ACTDecoder(nn.Module):
    """A stack of :class:`ACTDecoderLayer` and a final layer norm (every layer is used).

    Args:
        config: the layers' sizes and their number.
    """

    def __init__(self, config: ACTConfig) -> None:
        super().__init__()
        self.layers = nn.ModuleList(ACTDecoderLayer(config) for _ in range(config.n_decoder_layers))
        self.norm = nn.LayerNorm(config.dim_model)

    def forward(self, x: torch.Tensor, encoder_out: torch.Tensor, decoder_pos_embed: torch.Tensor,
                encoder_pos_embed: torch.Tensor) -> torch.Tensor:
        """The queries (B, chunk, D) after every layer and the final norm.

        Args:
            x: the queries' tokens.
            encoder_out: (B, L, D) the encoder's output.
            decoder_pos_embed: (1, chunk, D) the queries' position embedding.
            encoder_pos_embed: (1, L, D) the encoder tokens' position embedding.

        Returns:
            (B, chunk, D).
        """
        for layer in self.layers:
            x = layer(x, encoder_out, decoder_pos_embed, encoder_pos_embed)
        out: torch.Tensor = self.norm(x)
        return out


class ACTPolicy(nn.Module):
    """The ACT skill policy (module docstring).

    Args:
        config: its configuration.
    """

    vae_encoder_pos_enc: torch.Tensor
    encoder_cam_feat_pos_embed: torch.Tensor

    def __init__(self, config: ACTConfig) -> None:
        super().__init__()
        self.config = config
        d = config.dim_model
        if config.use_vae:
            self.vae_encoder = ACTEncoder(config, config.n_vae_encoder_layers)
            self.vae_encoder_cls_embed = nn.Embedding(1, d)
            self.vae_encoder_robot_state_input_proj = nn.Linear(config.state_dim, d)
            self.vae_encoder_action_input_proj = nn.Linear(config.action_dim, d)
            self.vae_encoder_latent_output_proj = nn.Linear(d, 2 * config.latent_dim)
            # Fixed tables are not weights: kept out of the state_dict, rebuilt from the config.
            self.register_buffer("vae_encoder_pos_enc",
                                 sinusoidal_position_embedding(2 + config.chunk_size, d).unsqueeze(0),
                                 persistent=False)
        n_cells = 0
        if config.image_views:
            self.backbone = build_backbone(config.vision_backbone)
            self.encoder_img_feat_input_proj = nn.Conv2d(self.backbone.out_channels, d, 1)
            h, w = self.backbone.feature_shape(config.image_size)
            n_cells = h * w
            self.register_buffer("encoder_cam_feat_pos_embed", sinusoidal_position_embedding_2d(h, w, d),
                                 persistent=False)
            self.encoder_view_embed = nn.Parameter(torch.zeros(len(config.image_views), d))
        self.n_image_tokens = n_cells * len(config.image_views)
        self.encoder = ACTEncoder(config, config.n_encoder_layers)
        self.encoder_robot_state_input_proj = nn.Linear(config.state_dim, d)
        self.encoder_latent_input_proj = nn.Linear(config.latent_dim, d)
        self.encoder_1d_feature_pos_embed = nn.Embedding(2, d)
        self.decoder = ACTDecoder(config)
        self.decoder_pos_embed = nn.Embedding(config.chunk_size, d)
        self.action_head = nn.Linear(d, config.action_dim)
        self.success_head = nn.Linear(d, 1)
        for stack in (self.encoder, self.decoder, *([self.vae_encoder] if config.use_vae else [])):
            for p in stack.parameters():
                if p.dim() > 1:
                    nn.init.xavier_uniform_(p)

    def _check(self, batch: Mapping[str, torch.Tensor], training: bool) -> int:
        """The batch size, after checking the batch has what the configuration reads."""
        c = self.config
        need = [OBS_STATE, *c.image_keys, *([ACTION, SUCCESS] if training else [])]
        missing = [k for k in need if k not in batch]
        if missing:
            raise ValueError(f"the ACT batch lacks {missing} (it has {sorted(batch)})")
        state = batch[OBS_STATE]
        if state.ndim != 2 or state.shape[1] != c.state_dim:
            raise ValueError(f"{OBS_STATE} must be (B, {c.state_dim}), got {tuple(state.shape)}")
        b = state.shape[0]
        for key in c.image_keys:
            if tuple(batch[key].shape) != (b, 3, *c.image_size):
                raise ValueError(f"{key} must be ({b}, 3, {c.image_size[0]}, {c.image_size[1]}), "
                                 f"got {tuple(batch[key].shape)}")
        if training:
            expected = {ACTION: (b, c.chunk_size, c.action_dim), SUCCESS: (b,), ACTION_IS_PAD: (b, c.chunk_size)}
            for key, shape in expected.items():
                if key in batch and tuple(batch[key].shape) != shape:
                    raise ValueError(f"{key} must be {shape}, got {tuple(batch[key].shape)}")
        return b

    def _encode_latent(self, state: torch.Tensor, action: torch.Tensor,
                       action_is_pad: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor]:
        """The posterior's mean and log-variance (``log_sigma_x2``), each (B, latent_dim)."""
        b = state.shape[0]
        tokens = torch.cat([
            self.vae_encoder_cls_embed.weight.expand(b, 1, -1),
            self.vae_encoder_robot_state_input_proj(state).unsqueeze(1),
            self.vae_encoder_action_input_proj(action),
        ], dim=1)
        mask = None
        if action_is_pad is not None:
            mask = torch.cat([torch.zeros(b, 2, dtype=torch.bool, device=state.device), action_is_pad.bool()], 1)
        cls_out = self.vae_encoder(tokens, self.vae_encoder_pos_enc, mask)[:, 0]
        latent_pdf_params = self.vae_encoder_latent_output_proj(cls_out)
        mu, log_sigma_x2 = latent_pdf_params.chunk(2, dim=-1)
        return mu, log_sigma_x2

    def _decode(self, batch: Mapping[str, torch.Tensor], state: torch.Tensor,
                latent: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The chunk (B, chunk_size, action_dim) and the success logit (B,) given the latent."""
        c = self.config
        b = state.shape[0]
        tokens = [self.encoder_latent_input_proj(latent).unsqueeze(1),
                  self.encoder_robot_state_input_proj(state).unsqueeze(1)]
        pos = [self.encoder_1d_feature_pos_embed.weight]
        if c.image_views:
            views = len(c.image_views)
            # Centred images; the views share the backbone, batched together.
            images = torch.stack([batch[key] for key in c.image_keys], dim=1).flatten(0, 1) * 2 - 1
            features = self.encoder_img_feat_input_proj(self.backbone(images))  # (B V, D, h, w)
            tokens.append(features.flatten(2).view(b, views, c.dim_model, -1).transpose(2, 3).reshape(
                b, -1, c.dim_model))
            view_pos = self.encoder_cam_feat_pos_embed.unsqueeze(0) + self.encoder_view_embed.unsqueeze(1)
            pos.append(view_pos.reshape(-1, c.dim_model))
        encoder_in = torch.cat(tokens, dim=1)
        encoder_pos = torch.cat(pos, dim=0).unsqueeze(0)
        encoder_out = self.encoder(encoder_in, encoder_pos)
        queries = torch.zeros(b, c.chunk_size, c.dim_model, dtype=encoder_out.dtype, device=encoder_out.device)
        decoded = self.decoder(queries, encoder_out, self.decoder_pos_embed.weight.unsqueeze(0), encoder_pos)
        actions: torch.Tensor = self.action_head(decoded)
        success_logit: torch.Tensor = self.success_head(encoder_out[:, 1:].mean(dim=1)).squeeze(-1)
        return actions, success_logit

    def forward(self, batch: Mapping[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        """The training loss of a batch (module docstring).

        In training mode with ``use_vae`` the latent is sampled from the VAE encoder's posterior
        and the KL term is counted, and ``state_noise`` is added to the state; in eval mode
        (a validation loss) the latent is zeros and the KL is 0.

        Args:
            batch: ``observation.state`` (B, state_dim) and ``observation.images.<view>``
                (B, 3, H, W) in [0, 1], ``action`` (B, chunk_size, action_dim) normalised,
                ``success`` (B,) 0 or 1 and, optionally, ``action_is_pad`` (B, chunk_size) bool.

        Returns:
            The loss, and its parts ``l1``, ``kl`` and ``success`` (the unweighted terms) as floats.

        Raises:
            ValueError: for a batch without those keys or with other shapes.
        """
        c = self.config
        b = self._check(batch, training=True)
        state = batch[OBS_STATE]
        if self.training:
            state = add_state_noise(state, c.state_noise)
        action = batch[ACTION]
        is_pad = batch.get(ACTION_IS_PAD)
        if c.use_vae and self.training:
            mu, log_sigma_x2 = self._encode_latent(state, action, is_pad)
            latent = mu + (0.5 * log_sigma_x2).exp() * torch.randn_like(mu)
            kl = (-0.5 * (1 + log_sigma_x2 - mu.pow(2) - log_sigma_x2.exp())).sum(-1).mean()
        else:
            latent = torch.zeros(b, c.latent_dim, dtype=state.dtype, device=state.device)
            kl = torch.zeros((), dtype=state.dtype, device=state.device)
        actions_hat, success_logit = self._decode(batch, state, latent)
        error = F.l1_loss(actions_hat, action, reduction="none")
        if is_pad is None:
            l1 = error.mean()
        else:
            valid = (~is_pad.bool()).unsqueeze(-1).to(error.dtype)
            # A mean over the real actions: an episode's end pads many steps, which are not errors.
            l1 = (error * valid).sum() / (valid.sum() * c.action_dim).clamp_min(1.0)
        success = F.binary_cross_entropy_with_logits(success_logit, batch[SUCCESS].to(success_logit.dtype))
        loss = l1 + c.kl_weight * kl + c.success_weight * success
        return loss, {"l1": float(l1.detach()), "kl": float(kl.detach()), "success": float(success.detach())}

    def predict_chunk(self, batch: Mapping[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        """The chunk and the success probability of an observation, deterministically (the latent
        is zeros), in eval mode and without gradients (a model in training mode is put back).

        Args:
            batch: ``observation.state`` (B, state_dim) normalised and ``observation.images.<view>``
                (B, 3, H, W) in [0, 1].

        Returns:
            The normalised actions (B, chunk_size, action_dim) and the success probability (B,).

        Raises:
            ValueError: for a batch without those keys or with other shapes.
        """
        b = self._check(batch, training=False)
        was_training = self.training
        if was_training:
            self.eval()
        try:
            with torch.no_grad():
                state = batch[OBS_STATE]
                latent = torch.zeros(b, self.config.latent_dim, dtype=state.dtype, device=state.device)
                actions, success_logit = self._decode(batch, state, latent)
                return actions, torch.sigmoid(success_logit)
        finally:
            if was_training:
                self.train()


class TemporalEnsembler:
    """ACT's temporal ensembling, online: each tick gets a new chunk, and the action of the tick
    is the weighted mean of every stored chunk's prediction for it, with weights
    ``exp(-coeff i)``, ``i = 0`` for the oldest prediction (a positive ``coeff`` trusts older
    chunks more, as ACT's). Only the sums over the chunks still covering the coming ticks are
    kept: O(chunk_size) memory and time per tick.

    The success probability is not ensembled (module docstring).

    Args:
        temporal_ensemble_coeff: ``coeff`` (ACT's 0.01).
        chunk_size: the chunks' length.

    Raises:
        ValueError: for a chunk size below 1.
    """

    def __init__(self, temporal_ensemble_coeff: float, chunk_size: int) -> None:
        if chunk_size < 1:
            raise ValueError(f"a chunk has at least one action, got chunk_size {chunk_size}")
        self.chunk_size = chunk_size
        self.ensemble_weights = torch.exp(-temporal_ensemble_coeff * torch.arange(chunk_size, dtype=torch.float64))
        self._sum: torch.Tensor | None = None
        self._weight = torch.zeros(chunk_size, dtype=torch.float64)
        self._count = torch.zeros(chunk_size, dtype=torch.long)

    def reset(self) -> None:
        """Forget every stored chunk (a new episode)."""
        self._sum = None
        self._weight = torch.zeros(self.chunk_size, dtype=torch.float64)
        self._count = torch.zeros(self.chunk_size, dtype=torch.long)

    def update(self, chunk: torch.Tensor) -> torch.Tensor:
        """Store this tick's chunk and give this tick's action.

        Args:
            chunk: (..., chunk_size, action_dim), its first action for this tick.

        Returns:
            (..., action_dim): the ensembled action of this tick.

        Raises:
            ValueError: for a chunk of another length, or of other leading dimensions than the
                chunks stored since the last :meth:`reset`.
        """
        if chunk.ndim < 2 or chunk.shape[-2] != self.chunk_size:
            raise ValueError(f"a chunk is (..., {self.chunk_size}, action_dim), got {tuple(chunk.shape)}")
        if self._sum is None:
            self._sum = torch.zeros(chunk.shape, dtype=torch.float64, device=chunk.device)
        elif self._sum.shape != chunk.shape:
            raise ValueError(f"a chunk of shape {tuple(chunk.shape)} after ones of {tuple(self._sum.shape)}; "
                             "reset() between episodes of other shapes")
        # Tick t + j has been predicted by count[j] chunks already: the new one is the i = count[j]-th.
        weight = self.ensemble_weights[self._count].to(chunk.device)
        # Out of place: a chunk made under inference mode must not turn the sums into inference tensors.
        self._sum = self._sum + weight.unsqueeze(-1) * chunk.detach().to(torch.float64)
        self._weight = self._weight + weight.cpu()
        self._count = self._count + 1
        action = (self._sum[..., 0, :] / self._weight[0].item()).to(chunk.dtype)
        # Drop this tick; the last tick is predicted by no stored chunk yet.
        self._sum = torch.cat([self._sum[..., 1:, :], torch.zeros_like(self._sum[..., :1, :])], dim=-2)
        self._weight = torch.cat([self._weight[1:], self._weight.new_zeros(1)])
        self._count = torch.cat([self._count[1:], self._count.new_zeros(1)])
        return action
