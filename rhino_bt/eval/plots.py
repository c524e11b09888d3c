"""Pictures of learned models, drawn with OpenCV alone (no plotting library among the dependencies).

- :func:`draw_curves`: the training curve beside a checkpoint: the losses per epoch on the left
  axis (train and validation), the validation score on the right axis (0 to 1), the best epoch
  marked.
- :func:`draw_confusion`: a confusion matrix, each row (a true class) normalised to its frames,
  the share written in each cell.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import cv2
import numpy as np

_W, _H = 860, 420
_L, _R, _T, _B = 80, 80, 50, 60
_TRAIN = (31, 119, 180)
_VAL = (255, 127, 14)
_SCORE = (44, 160, 44)


def _text(img: np.ndarray, text: str, x: int, y: int, scale: float = 0.45, colour: tuple[int, ...] = (40, 40, 40)
          ) -> None:
    cv2.putText(img, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, colour[::-1], 1, cv2.LINE_AA)


def draw_curves(history: Sequence[Mapping[str, float]], path: Path, title: str, score: str = "val_map") -> None:
    """Draw per-epoch ``train_loss``, ``val_loss`` and ``score`` of ``history`` into ``path``.

    Args:
        history: one dict per epoch (``epoch``, ``train_loss``, ``val_loss``, ``score``).
        path: the PNG to write.
        title: the picture's title.
        score: the key of the validation score (drawn on the 0..1 axis).
    """
    img = np.full((_H, _W, 3), 255, np.uint8)
    _text(img, title, _L, 28, 0.55)
    x0, x1, y0, y1 = _L, _W - _R, _T, _H - _B
    cv2.rectangle(img, (x0, y0), (x1, y1), (190, 190, 190), 1)
    if history:
        epochs = np.array([h["epoch"] for h in history], float)
        losses = [np.array([h.get(k, np.nan) for h in history], float) for k in ("train_loss", "val_loss")]
        finite = np.concatenate([v[np.isfinite(v)] for v in losses]) if losses else np.zeros(0)
        top = float(finite.max()) * 1.05 if len(finite) else 1.0
        lo_e, hi_e = float(epochs.min()) - 0.5, float(epochs.max()) + 0.5

        def xy(e: np.ndarray, v: np.ndarray, vmax: float) -> np.ndarray:
            xs = x0 + (e - lo_e) / (hi_e - lo_e) * (x1 - x0)
            ys = y1 - np.clip(v / vmax, 0, 1) * (y1 - y0)
            return np.stack([xs, ys], 1).astype(np.int32)

        for values, colour, label, dx in ((losses[0], _TRAIN, "train loss", 0), (losses[1], _VAL, "val loss", 130)):
            ok = np.isfinite(values)
            if ok.any():
                pts = xy(epochs[ok], values[ok], top)
                cv2.polylines(img, [pts], False, colour[::-1], 2, cv2.LINE_AA)
                for p in pts:
                    cv2.circle(img, tuple(int(c) for c in p), 3, colour[::-1], -1, cv2.LINE_AA)
            _text(img, label, x0 + 10 + dx, y0 + 18, 0.45, colour)
        scores = np.array([h.get(score, np.nan) for h in history], float)
        ok = np.isfinite(scores)
        if ok.any():
            pts = xy(epochs[ok], scores[ok], 1.0)
            cv2.polylines(img, [pts], False, _SCORE[::-1], 2, cv2.LINE_AA)
            best = int(np.nanargmax(scores))
            bx, by = xy(epochs[best:best + 1], scores[best:best + 1], 1.0)[0]
            cv2.circle(img, (int(bx), int(by)), 6, _SCORE[::-1], 2, cv2.LINE_AA)
            _text(img, f"best {score} {scores[best]:.3f} (epoch {int(epochs[best])})", int(bx) - 120, int(by) - 10,
                  0.42, _SCORE)
        _text(img, score.replace("_", " "), x0 + 260, y0 + 18, 0.45, _SCORE)
        for k in range(5):
            y = int(y1 - k / 4 * (y1 - y0))
            _text(img, f"{top * k / 4:.2f}", 18, y + 4, 0.4)
            _text(img, f"{k / 4:.2f}", x1 + 10, y + 4, 0.4)
        ticks = np.unique(np.linspace(epochs.min(), epochs.max(), min(len(epochs), 10)).round())
        for e in ticks:
            x = int(x0 + (e - lo_e) / (hi_e - lo_e) * (x1 - x0))
            cv2.line(img, (x, y1), (x, y1 + 5), (80, 80, 80), 1)
            _text(img, f"{int(e)}", x - 5, y1 + 20, 0.4)
    _text(img, "epoch", (x0 + x1) // 2 - 20, _H - 18)
    _text(img, "loss", 10, y0 - 8, 0.42)
    _text(img, "score", x1 + 10, y0 - 8, 0.42)
    cv2.imwrite(str(path), img[:, :, ::-1])


def draw_confusion(matrix: np.ndarray, classes: Sequence[str], path: Path, title: str) -> None:
    """Draw a confusion matrix (rows: true class, columns: predicted) into the PNG ``path``.

    Args:
        matrix: (C, C) counts.
        classes: the class names.
        path: the PNG to write.
        title: the picture's title.
    """
    n = len(classes)
    cell = 38 if n <= 18 else 28
    left, top = 190, 190
    width = max(left + n * cell + 40, 20 + 8 * len(title))
    img = np.full((top + n * cell + 84, width, 3), 255, np.uint8)
    _text(img, title, 10, top + n * cell + 28, 0.48)
    rows = matrix.sum(1, keepdims=True)
    share = np.divide(matrix, rows, out=np.zeros(matrix.shape, float), where=rows > 0)
    for i in range(n):
        for j in range(n):
            x, y = left + j * cell, top + i * cell
            shade = int(255 - 215 * share[i, j])
            colour = (shade, shade, 255) if i != j else (shade, 255, shade)
            cv2.rectangle(img, (x, y), (x + cell, y + cell), colour[::-1], -1)
            cv2.rectangle(img, (x, y), (x + cell, y + cell), (210, 210, 210), 1)
            if share[i, j] >= 0.005:
                _text(img, f"{100 * share[i, j]:.0f}", x + 4, y + cell // 2 + 5, 0.36)
        _text(img, classes[i][:24], 6, top + i * cell + cell // 2 + 5, 0.4)
        label = np.full((cell, 180, 3), 255, np.uint8)
        _text(label, classes[i][:24], 4, cell // 2 + 5, 0.4)
        rotated = cv2.rotate(label, cv2.ROTATE_90_COUNTERCLOCKWISE)
        img[top - 184:top - 4, left + i * cell:left + (i + 1) * cell] = rotated
    _text(img, "rows: the intention shown; columns: the model's arg-max; % of the row's frames", 10,
          top + n * cell + 56, 0.42)
    cv2.imwrite(str(path), img[:, :, ::-1])
