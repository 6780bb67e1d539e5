"""The properties of docs/design.md §5 — their names, which take an agent, what a check of one
is (:class:`PropertySpec`) — and the verdict statuses, in one place for every layer."""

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


NEEDS_AGENT: tuple[PropertyName, ...] = ("sync", "satisfaction")
"""The properties about one agent: they need one."""

TAKES_NO_AGENT: tuple[PropertyName, ...] = ("plan", "theorem1", "theorem2")
"""The properties about the team: they take no agent (``recoverability`` may name one, to
restrict the check to it)."""


Quantifier = Literal["own", "every-optimal", "every-admissible"]
"""Which plans a check speaks of (docs/design.md §5, "Plan quantifier"): ``own`` — the runs of
syncguard's canonical planner; ``every-optimal`` — every answer an optimal 𝒪 could give at every
planning call and every shortest recovery path Algorithm 2 could pick; ``every-admissible`` —
every plan meeting the planning problem's constraints (needs a symbolic engine)."""

QUANTIFIERS: tuple[Quantifier, ...] = get_args(Quantifier)

IMPLEMENTED_QUANTIFIERS: tuple[Quantifier, ...] = ("own", "every-optimal")
"""The quantifiers the explicit engine decides; ``every-admissible`` needs the symbolic one."""


def is_quantifier(text: str) -> TypeGuard[Quantifier]:
    """Whether ``text`` is one of :data:`QUANTIFIERS`."""
    return text in QUANTIFIERS


Status = Literal["holds", "violated", "vacuous", "unknown"]
"""The four verdict statuses of docs/design.md §5 (also a ``check:`` entry's ``expect``)."""

STATUSES: tuple[Status, ...] = get_args(Status)


def is_status(text: str) -> TypeGuard[Status]:
    """Whether ``text`` is one of :data:`STATUSES` (an ``expect`` read from a file)."""
    return text in STATUSES


UNIMPLEMENTED_QUANTIFIER = (
    "{plans} needs the symbolic engine, which this syncguard does not have yet "
    "(use own or every-optimal)"
)


@dataclass(frozen=True)
class PropertySpec:
    """What to check: a property and its parameters (a scenario's ``check:`` entry)."""

    name: PropertyName
    agent: str | None = None
    from_step: int = 0
    assume: str | None = None  # "none" drops the hypothesis
    max_steps: int | None = None
    until_sync: bool = False
    plans: Quantifier = "own"

    def problems(self) -> list[str]:
        """What is wrong with these parameters (empty: nothing), the same rules a scenario's
        ``check:`` entry and ``verify --property`` obey."""
        out = []
        if self.name in NEEDS_AGENT and self.agent is None:
            out.append(f"property {self.name} needs an agent")
        if self.name in TAKES_NO_AGENT and self.agent is not None:
            out.append(f"property {self.name} takes no agent")
        if self.name == "recoverability":
            if self.max_steps is not None and self.until_sync:
                out.append("recoverability takes max_steps or until_sync, not both")
            elif self.max_steps is None and not self.until_sync:
                out.append("recoverability needs max_steps or until_sync")
        elif self.max_steps is not None or self.until_sync:
            out.append(f"property {self.name} takes no max_steps or until_sync")
        if self.assume is not None and self.name in ("plan", "recoverability"):
            out.append(f"property {self.name} has no hypothesis to drop")
        if self.plans not in IMPLEMENTED_QUANTIFIERS:
            out.append("plans " + UNIMPLEMENTED_QUANTIFIER.format(plans=self.plans))
        return out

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
        if self.plans != "own":
            parts.append(f"plans={self.plans}")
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
