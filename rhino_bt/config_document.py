"""ConfigDocument: a learned part's configuration, stored as a JSON document in its checkpoint.

Each learned part (the ACT policy, the motion diffusion model, the motion encoder) is a frozen
configuration dataclass beside its modeling module. The checkpoint keeps the configuration as a
metadata document, every field by name, and reading the file builds the same dataclass again:

- :meth:`ConfigDocument.to_dict` is every field (a subclass may make its values JSON-ready);
- :meth:`ConfigDocument.from_dict` refuses a field the class does not have (a file of another
  version), lets a missing optional field take its default, and turns a missing required field
  or a bad value (the dataclass's own checks) into a ValueError that names the configuration.

This module is vocabulary: the standard library only, nothing of rhino_bt.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, fields
from typing import Any, ClassVar, TypeVar, cast

ConfigT = TypeVar("ConfigT", bound="ConfigDocument")
"""A subclass of :class:`ConfigDocument` (what its :meth:`~ConfigDocument.from_dict` gives)."""


class ConfigDocument:
    """The base of a configuration dataclass that is stored as a document (module docstring).

    A subclass is a (frozen) dataclass and names itself in :attr:`described_as`.
    """

    described_as: ClassVar[str] = "a configuration"
    """How an error names the configuration (``an ACT configuration``)."""

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict of every field.

        Returns:
            The dict.
        """
        return asdict(cast(Any, self))

    @classmethod
    def from_dict(cls: type[ConfigT], data: Mapping[str, Any]) -> ConfigT:
        """The configuration a :meth:`to_dict` dict describes.

        Args:
            data: the dict; missing optional fields take their defaults.

        Returns:
            The configuration.

        Raises:
            ValueError: for an unknown field, a missing required one, or a bad value.
        """
        unknown = sorted(set(data) - {f.name for f in fields(cast(Any, cls))})
        if unknown:
            raise ValueError(f"not {cls.described_as}: unknown fields {unknown}")
        try:
            return cls(**dict(data))
        except TypeError as exc:
            raise ValueError(f"not {cls.described_as}: {exc}") from exc
