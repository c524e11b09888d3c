"""Normalisation: what a learned model subtracts from its inputs and divides them by.

Every network of rhino-bt reads its inputs normalised, feature by feature: ``(x - mean) / std``,
with the mean and the standard deviation of the training set, so that a joint angle in radians,
a distance in metres and a one-hot all reach the network at about the same scale. The numbers
are fitted once on the training set and stored in the model's checkpoint beside its weights; a
run normalises what it perceives with them and, where the network gives normalised values (the
joints a policy predicts), takes them back to the robot's units the other way round,
``x * std + mean``.

Two pieces, the same for every model:

- :class:`Normalisation` is one group of features: a mean and a std per feature, fitted with
  :meth:`Normalisation.fit` (a std of at least :data:`STD_FLOOR`, so a feature that never changed
  in the training set stays finite), applied with :meth:`Normalisation.normalise` and
  :meth:`Normalisation.unnormalise` to a numpy array or a torch tensor alike, and stored as the
  JSON document ``{"mean": [...], "std": [...]}``;
- :class:`NormalisationParts` is the base of a model's normalisation of several groups (the
  intention model has one group, the ACT policy two: its state and its actions; the motion model
  the human and the robot; the motion encoder the joints and their velocity). A subclass is a
  frozen dataclass whose every field is a :class:`Normalisation`; its document is
  ``{field: {"mean": [...], "std": [...]}, ...}``, written and read by the base.

This module is vocabulary: it imports numpy and torch, nothing of rhino_bt.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, TypeVar

import numpy as np
import torch

STD_FLOOR = 1e-2
"""The smallest standard deviation a feature is divided by: a feature that never changed in the
training set stays finite, and a small change of it at run time is not read as a huge one."""

ArrayT = TypeVar("ArrayT", np.ndarray, torch.Tensor)
"""A numpy array or a torch tensor: what :meth:`Normalisation.normalise` takes and gives back."""

PartsT = TypeVar("PartsT", bound="NormalisationParts")
"""A subclass of :class:`NormalisationParts` (what its :meth:`~NormalisationParts.from_dict` gives)."""


def _as(values: np.ndarray, like: ArrayT) -> ArrayT:
    """``values`` as an array or tensor of ``like``'s type, (floating) dtype and device."""
    if isinstance(like, torch.Tensor):
        return torch.as_tensor(values, dtype=like.dtype if like.is_floating_point() else torch.float32,
                               device=like.device)
    return values.astype(like.dtype if np.issubdtype(like.dtype, np.floating) else np.float32)


@dataclass(frozen=True)
class Normalisation:
    """Per-feature mean and standard deviation: ``(x - mean) / std`` is what a network reads.

    Args:
        mean: (D,) the features' means (kept as float32).
        std: (D,) their standard deviations, positive (kept as float32).

    Raises:
        ValueError: for vectors that are not 1D, of other lengths, not finite, or a std that is
            not positive.
    """

    mean: np.ndarray
    std: np.ndarray

    def __post_init__(self) -> None:
        for name in ("mean", "std"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), np.float32))
            if getattr(self, name).ndim != 1:
                raise ValueError(f"Normalisation.{name} must be a vector, got shape {getattr(self, name).shape}")
        if self.mean.shape != self.std.shape:
            raise ValueError(f"Normalisation: mean {self.mean.shape} and std {self.std.shape} differ in length")
        if not (np.all(np.isfinite(self.mean)) and np.all(np.isfinite(self.std)) and np.all(self.std > 0)):
            raise ValueError("Normalisation: the mean must be finite and the std positive and finite")

    @property
    def dim(self) -> int:
        """The number of features D."""
        return int(self.mean.shape[0])

    @classmethod
    def identity(cls, dim: int) -> Normalisation:
        """Mean 0 and std 1 for ``dim`` features (values read as they are).

        Args:
            dim: the number of features.

        Returns:
            The normalisation.
        """
        return cls(np.zeros(dim, np.float32), np.ones(dim, np.float32))

    @classmethod
    def fit(cls, values: np.ndarray | torch.Tensor, std_floor: float = STD_FLOOR) -> Normalisation:
        """The normalisation of a training set's features.

        Args:
            values: (..., D) feature rows (frames, or windows or chunks of them); every row counts.
            std_floor: the smallest std kept (:data:`STD_FLOOR`).

        Returns:
            The per-feature mean and std (at least ``std_floor``), computed in float64.

        Raises:
            ValueError: for an empty set, a 0-d array or non-finite values.
        """
        array = values.detach().cpu().numpy() if isinstance(values, torch.Tensor) else np.asarray(values)
        if array.ndim < 1:
            raise ValueError("a normalisation is fitted on feature rows (..., D), got a scalar")
        rows = array.astype(np.float64).reshape(-1, array.shape[-1])
        if not len(rows):
            raise ValueError("no rows to fit the normalisation on")
        if not np.all(np.isfinite(rows)):
            raise ValueError("the rows to fit the normalisation on hold NaN or infinite values")
        return cls(rows.mean(0), np.maximum(rows.std(0), std_floor))

    def normalise(self, x: ArrayT) -> ArrayT:
        """``(x - mean) / std``: raw features as the network reads them.

        Args:
            x: (..., D) a numpy array or a torch tensor (on any device).

        Returns:
            The same type, shape and device; the same dtype for a floating ``x`` (float32 for a
            torch tensor of integers).
        """
        out: ArrayT = (x - _as(self.mean, x)) / _as(self.std, x)
        return out

    def unnormalise(self, x: ArrayT) -> ArrayT:
        """``x * std + mean``: normalised values (a network's output) back in the features' units.

        Args:
            x: (..., D) a numpy array or a torch tensor (on any device).

        Returns:
            The same type, shape and device; the same dtype for a floating ``x`` (float32 for a
            torch tensor of integers).
        """
        out: ArrayT = x * _as(self.std, x) + _as(self.mean, x)
        return out

    def to_dict(self) -> dict[str, list[float]]:
        """A JSON-ready dict: ``{"mean": [...], "std": [...]}``.

        Returns:
            The dict, of plain lists.
        """
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], dim: int | None = None) -> Normalisation:
        """The normalisation a :meth:`to_dict` dict describes.

        Args:
            data: the dict.
            dim: the number of features it must have; None: any.

        Returns:
            The normalisation.

        Raises:
            ValueError: for a missing key, bad vectors, or another width than ``dim``.
        """
        try:
            norm = cls(np.asarray(data["mean"], np.float32), np.asarray(data["std"], np.float32))
        except (KeyError, TypeError) as exc:
            raise ValueError(f"a normalisation dict has 'mean' and 'std', this one lacks {exc}") from exc
        if dim is not None and norm.dim != dim:
            raise ValueError(f"a normalisation of {dim} features was expected, this one has {norm.dim}")
        return norm


@dataclass(frozen=True)
class NormalisationParts:
    """The base of a model's normalisation of several groups of features (module docstring).

    A subclass is a frozen dataclass whose every field is a :class:`Normalisation`, one per
    group; this base writes and reads its document, ``{field: part.to_dict(), ...}``. A
    subclass's own ``__post_init__`` calls this one's.

    Raises:
        TypeError: for a field that is not a :class:`Normalisation`.
    """

    def __post_init__(self) -> None:
        for field in fields(self):
            if not isinstance(getattr(self, field.name), Normalisation):
                raise TypeError(f"{type(self).__name__}.{field.name} must be a Normalisation, "
                                f"got {type(getattr(self, field.name)).__name__}")

    def to_dict(self) -> dict[str, dict[str, list[float]]]:
        """A JSON-ready dict: ``{field: {"mean": [...], "std": [...]}, ...}``.

        Returns:
            The dict, one entry per part, in field order.
        """
        return {field.name: getattr(self, field.name).to_dict() for field in fields(self)}

    @classmethod
    def from_dict(cls: type[PartsT], data: Mapping[str, Any]) -> PartsT:
        """The normalisation a :meth:`to_dict` dict describes.

        Args:
            data: the dict.

        Returns:
            An instance of the class it is called on.

        Raises:
            ValueError: for a dict that lacks a part (naming it, the class and the keys it has),
                a bad part (naming it) or parts that do not fit together.
        """
        if not isinstance(data, Mapping):
            raise ValueError(f"a {cls.__name__} document is a dict of its parts, got a {type(data).__name__}")
        parts: dict[str, Normalisation] = {}
        for field in fields(cls):
            if field.name not in data:
                raise ValueError(f"{cls.__name__} has the parts {[f.name for f in fields(cls)]}; this document "
                                 f"lacks {field.name!r} (its keys: {sorted(map(str, data))})")
            try:
                parts[field.name] = Normalisation.from_dict(data[field.name])
            except ValueError as exc:
                raise ValueError(f"{cls.__name__}.{field.name}: {exc}") from exc
        return cls(**parts)
