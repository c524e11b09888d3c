"""The model's probabilities over many windows of a recording, in batches (training's
validation and ``rhino-bt eval intention``)."""

from __future__ import annotations

import numpy as np
import torch

from rhino_bt.intent.model.frames import IntentionFrames
from rhino_bt.intent.model.modeling import IntentionModel


def predict_windows(
    model: IntentionModel,
    frames: IntentionFrames,
    body: torch.Tensor,
    details: torch.Tensor,
    ends: np.ndarray,
    *,
    batch_size: int = 1024,
) -> np.ndarray:
    """Softmax probabilities (len(ends), C) of the windows ending at ``ends``.

    Args:
        model: the model (set to eval mode here and left so).
        frames: the recording (for the windows' frame indices).
        body, details: every frame's inputs, on the model's device.
        ends: the windows' last frames.
        batch_size: windows per forward pass.
    """
    model.eval()
    history = model.config.window
    out = []
    with torch.inference_mode():
        for i in range(0, len(ends), batch_size):
            idx = torch.as_tensor(frames.window_index(ends[i:i + batch_size], history), device=body.device)
            logits = model(body[idx], details[idx])
            out.append(torch.softmax(logits.float(), -1).cpu().numpy())
    return np.concatenate(out) if out else np.zeros((0, model.config.n_classes), np.float32)
