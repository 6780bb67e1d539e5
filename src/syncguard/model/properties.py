"""The names of the properties of docs/design.md §5 and of the verdict statuses, in one place
for every layer."""

from __future__ import annotations

from typing import Literal, TypeGuard, get_args

PropertyName = Literal["plan", "theorem1", "sync", "satisfaction", "theorem2", "recoverability"]
"""A property of docs/design.md §5."""

PROPERTIES: tuple[PropertyName, ...] = get_args(PropertyName)
"""Every property name, in the order of docs/design.md §5."""


def is_property_name(name: str) -> TypeGuard[PropertyName]:
    """Whether ``name`` is one of :data:`PROPERTIES`."""
    return name in PROPERTIES


Status = Literal["holds", "violated", "vacuous", "unknown"]
"""The four verdict statuses of docs/design.md §5 (also a ``check:`` entry's ``expect``)."""

STATUSES: tuple[Status, ...] = get_args(Status)


def is_status(text: str) -> TypeGuard[Status]:
    """Whether ``text`` is one of :data:`STATUSES` (an ``expect`` read from a file)."""
    return text in STATUSES
