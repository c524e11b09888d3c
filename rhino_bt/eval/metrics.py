"""Scores of classifiers: average precision, its mean over classes, the confusion matrix.

Average precision is the one scikit-learn's ``average_precision_score`` computes: the
precision at each score threshold, weighted by the recall gained there,
``AP = sum_n (R_n - R_{n-1}) P_n``, ties in the score counted together. The mean over classes
(mAP) takes the classes with at least one positive.
"""

from __future__ import annotations

import numpy as np


def average_precision(scores: np.ndarray, positive: np.ndarray) -> float:
    """The average precision of ``scores`` (N,) for the boolean ``positive`` (N,).

    Returns:
        AP in [0, 1]; NaN when there is no positive.
    """
    positive = np.asarray(positive, bool)
    n_pos = int(positive.sum())
    if n_pos == 0:
        return float("nan")
    order = np.argsort(-np.asarray(scores, np.float64), kind="stable")
    s, p = np.asarray(scores, np.float64)[order], positive[order]
    tp = np.cumsum(p)
    # one point per distinct score: the last index of each run of ties
    last = np.r_[np.flatnonzero(np.diff(s) != 0), len(s) - 1]
    tp_at, seen = tp[last], last + 1
    precision = tp_at / seen
    recall = tp_at / n_pos
    return float(np.sum(np.diff(np.r_[0.0, recall]) * precision))


def per_class_ap(probabilities: np.ndarray, labels: np.ndarray, n_classes: int) -> np.ndarray:
    """AP of each class (C,), one-vs-rest on ``probabilities`` (N, C); NaN for an absent class."""
    return np.array([average_precision(probabilities[:, c], labels == c) for c in range(n_classes)])


def mean_ap(per_class: np.ndarray) -> float:
    """The mean of the classes' APs, over the classes present."""
    present = per_class[~np.isnan(per_class)]
    return float(present.mean()) if len(present) else float("nan")


def confusion(predicted: np.ndarray, labels: np.ndarray, n_classes: int) -> np.ndarray:
    """Counts (C, C): row = the true class, column = the predicted one."""
    out = np.zeros((n_classes, n_classes), np.int64)
    np.add.at(out, (np.asarray(labels, np.int64), np.asarray(predicted, np.int64)), 1)
    return out
