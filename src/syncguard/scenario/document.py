"""The result of loading a scenario file: the model mission plus the file's ``check:`` list."""

from __future__ import annotations

from dataclasses import dataclass

from syncguard.model.mission import Mission
from syncguard.model.properties import PropertyName, Status


@dataclass(frozen=True)
class CheckSpec:
    """One entry of a scenario's ``check:`` list (docs/design.md §5, §6).

    Parameters
    ----------
    property
        ``plan``, ``theorem1``, ``sync``, ``satisfaction``, ``theorem2`` or ``recoverability``.
    agent
        The agent the property is about (required for ``sync`` and ``satisfaction``; for
        ``recoverability`` it restricts the check to one agent).
    from_step
        The step of the plan the property speaks of (YAML key ``from``, default 0).
    assume
        ``"none"`` drops the property's hypothesis; ``None`` keeps it.
    max_steps
        ``recoverability``: the bound ``n``.
    until_sync
        ``recoverability``: bound ``n`` by the steps to the agent's next sync.
    expect
        The verdict CI expects, if any.
    line, column
        1-based position of the entry in the scenario file (for SARIF and messages).
    """

    property: PropertyName
    agent: str | None = None
    from_step: int = 0
    assume: str | None = None
    max_steps: int | None = None
    until_sync: bool = False
    expect: Status | None = None
    line: int = 0
    column: int = 0


@dataclass(frozen=True)
class Scenario:
    """A loaded, validated scenario file.

    Parameters
    ----------
    mission
        The model mission.
    checks
        The ``check:`` entries in file order.
    path
        The file name as given.
    sha256
        Hex SHA-256 of the file's bytes.
    text
        The file's text.
    """

    mission: Mission
    checks: tuple[CheckSpec, ...]
    path: str
    sha256: str
    text: str
