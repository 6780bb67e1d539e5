"""The names of the properties of docs/design.md §5 and of the verdict statuses, in one place
for every layer."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypeGuard, get_args

from syncguard.model.mission import Algorithm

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


@dataclass(frozen=True)
class PropertySpec:
    """What to check: a property and its parameters (a scenario's ``check:`` entry)."""

    name: PropertyName
    agent: str | None = None
    from_step: int = 0
    assume: str | None = None  # "none" drops the hypothesis
    max_steps: int | None = None
    until_sync: bool = False

    @property
    def hypothesis(self) -> bool:
        return self.assume != "none"

    def label(self) -> str:
        parts: list[str] = [self.name]
        if self.agent:
            parts.append(f"agent={self.agent}")
        if self.from_step:
            parts.append(f"from={self.from_step}")
        if self.assume:
            parts.append(f"assume={self.assume}")
        if self.max_steps is not None:
            parts.append(f"max_steps={self.max_steps}")
        if self.until_sync:
            parts.append("until_sync")
        return " ".join(parts)

    @property
    def algorithm(self) -> Algorithm | None:
        """The planner the property's statement is about (``None``: the scenario's)."""
        if self.name == "theorem1":
            return "alg1"
        if self.name in ("sync", "satisfaction", "theorem2"):
            return "alg3"
        return None

    @property
    def disturbed(self) -> bool:
        """Whether runs range over the envelope (Theorem 1 assumes perfect execution)."""
        return not (self.name == "theorem1" and self.hypothesis)
