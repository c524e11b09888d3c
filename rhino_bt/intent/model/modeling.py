"""The intention transformer of RHINO, and the one-frame baseline it is compared with.

The paper's reactive planner recognises the human's intention from one second of perception:

- every frame is embedded by two MLPs, one for the *body* (6D rotations of shoulders, elbows
  and wrists, the hand joints, the robot's occupancy one-hot) and one for the *human details*
  (hand positions, head height, each hand's nearest object with its distance and overlap); the
  two latents, half the model width each, are concatenated into the frame's token;
- a learned position embedding is added and a pre-norm transformer encoder (latent 128, 8 heads,
  3 layers, feed-forward 128) reads the 30 tokens, the current frame last;
- the last token's output goes through a small MLP to one logit per intention; training is
  plain cross entropy.

Without the details (the paper's ablation) the body MLP gives the whole width. The baseline
(:class:`LastFrameMLP`) sees only the current frame, both parts concatenated.

The per-tick cost is kept low in two ways (:meth:`IntentionTransformer.forward_tokens`): a
frame's token is computed once, when the frame arrives, and kept for the 29 ticks after; and
the last layer computes its output for the current frame only, as only that one is read out.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from rhino_bt.intent.model.configuration import IntentionConfig


def _mlp(inputs: int, hidden: int, outputs: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(inputs, hidden), nn.GELU(), nn.Linear(hidden, outputs))


class EncoderLayer(nn.Module):
    """One pre-norm transformer layer; ``last_only`` computes the last token's output alone.

    Args:
        dim: the token width.
        heads: attention heads.
        feedforward: the feed-forward width.
        dropout: dropout in training.
    """

    def __init__(self, dim: int, heads: int, feedforward: int, dropout: float) -> None:
        super().__init__()
        self.heads = heads
        self.norm1 = nn.LayerNorm(dim)
        self.qkv = nn.Linear(dim, 3 * dim)
        self.out = nn.Linear(dim, dim)
        self.norm2 = nn.LayerNorm(dim)
        self.ff = nn.Sequential(nn.Linear(dim, feedforward), nn.GELU(), nn.Dropout(dropout),
                                nn.Linear(feedforward, dim))
        self.dropout = nn.Dropout(dropout)
        self.attn_dropout = dropout

    def forward(self, x: torch.Tensor, last_only: bool = False) -> torch.Tensor:
        """(B, T, D) tokens in; (B, T, D) out, or (B, 1, D) for the last token with ``last_only``."""
        b, t, d = x.shape
        h = self.norm1(x)
        q, k, v = self.qkv(h).view(b, t, 3, self.heads, d // self.heads).permute(2, 0, 3, 1, 4)
        if last_only:
            q, x = q[:, :, -1:], x[:, -1:]
        a = F.scaled_dot_product_attention(q, k, v, dropout_p=self.attn_dropout if self.training else 0.0)
        x = x + self.dropout(self.out(a.transpose(1, 2).reshape(b, -1, d)))
        out: torch.Tensor = x + self.dropout(self.ff(self.norm2(x)))
        return out


class IntentionTransformer(nn.Module):
    """The paper's intention classifier (module docstring).

    Args:
        config: its configuration (``architecture="transformer"``).
    """

    def __init__(self, config: IntentionConfig) -> None:
        super().__init__()
        self.config = config
        layout, d = config.layout, config.dim_model
        body_width = d // 2 if config.use_details else d
        self.body = _mlp(layout.body_dim, d, body_width)
        self.details = _mlp(layout.details_dim, d, d - body_width) if config.use_details else None
        self.position = nn.Parameter(torch.zeros(1, config.history, d))
        nn.init.normal_(self.position, std=0.02)
        self.layers = nn.ModuleList(
            EncoderLayer(d, config.n_heads, config.dim_feedforward, config.dropout) for _ in range(config.n_layers)
        )
        self.norm = nn.LayerNorm(d)
        self.head = _mlp(d, d, config.n_classes)

    def tokens(self, body: torch.Tensor, details: torch.Tensor) -> torch.Tensor:
        """Per-frame tokens (..., D) of body (..., body_dim) and details (..., details_dim)."""
        token: torch.Tensor = self.body(body)
        if self.details is not None:
            token = torch.cat([token, self.details(details)], dim=-1)
        return token

    def forward_tokens(self, tokens: torch.Tensor) -> torch.Tensor:
        """Logits (B, C) of (B, history, D) tokens, the current frame last."""
        x = tokens + self.position
        for i, layer in enumerate(self.layers):
            x = layer(x, last_only=i == len(self.layers) - 1)
        out: torch.Tensor = self.head(self.norm(x[:, -1]))
        return out

    def forward(self, body: torch.Tensor, details: torch.Tensor) -> torch.Tensor:
        """Logits (B, C) of windows body (B, history, body_dim) and details (B, history, details_dim)."""
        return self.forward_tokens(self.tokens(body, details))


class LastFrameMLP(nn.Module):
    """The baseline: the current frame alone, body and details together, through an MLP.

    Args:
        config: its configuration (``architecture="last_frame_mlp"``).
    """

    def __init__(self, config: IntentionConfig) -> None:
        super().__init__()
        self.config = config
        layout, d = config.layout, config.dim_model
        inputs = layout.body_dim + (layout.details_dim if config.use_details else 0)
        self.net = nn.Sequential(nn.Linear(inputs, d), nn.GELU(), nn.Dropout(config.dropout), nn.Linear(d, d),
                                 nn.GELU(), nn.Linear(d, config.n_classes))

    def tokens(self, body: torch.Tensor, details: torch.Tensor) -> torch.Tensor:
        """The frame's input itself (the baseline has no per-frame embedding to keep)."""
        return torch.cat([body, details], dim=-1) if self.config.use_details else body

    def forward_tokens(self, tokens: torch.Tensor) -> torch.Tensor:
        """Logits (B, C) of (B, 1, inputs) frames."""
        out: torch.Tensor = self.net(tokens[:, -1])
        return out

    def forward(self, body: torch.Tensor, details: torch.Tensor) -> torch.Tensor:
        """Logits (B, C) of windows whose last frame is read."""
        return self.forward_tokens(self.tokens(body[:, -1:], details[:, -1:]))


IntentionModel = IntentionTransformer | LastFrameMLP
"""Either model: both take (body, details) windows and give logits."""


def build_model(config: IntentionConfig) -> IntentionModel:
    """The model a configuration describes, freshly initialised."""
    if config.architecture == "transformer":
        return IntentionTransformer(config)
    return LastFrameMLP(config)
