"""The result of loading a scenario file: the model mission plus the file's ``check:`` list."""

from __future__ import annotations

from dataclasses import dataclass

from syncguard.model.estimation import Question
from syncguard.model.mission import Mission
from syncguard.model.properties import PropertySpec, Status


@dataclass(frozen=True)
class Location:
    """Where a ``check:`` entry is in the scenario file (1-based; 0: not from a file)."""

    line: int = 0
    column: int = 0


@dataclass(frozen=True)
class CheckEntry:
    """One entry of a scenario's ``check:`` list (docs/design.md §5, §6): what to check, the
    verdict CI expects (if any), and where the entry is (for SARIF and messages)."""

    spec: PropertySpec
    expect: Status | None = None
    location: Location = Location()


@dataclass(frozen=True)
class EstimateEntry:
    """One ``property: estimate`` entry of a scenario's ``check:`` list (``syncguard
    estimate``; docs/estimate.md): the question (its ``expect: {at_least: p}`` is the
    question's threshold), its position in the list, and where it is in the file."""

    question: Question
    index: int
    location: Location = Location()


@dataclass(frozen=True)
class Scenario:
    """A loaded, validated scenario file.

    Parameters
    ----------
    mission
        The model mission.
    checks
        The ``check:`` entries ``syncguard verify`` checks, in file order (every entry but
        the ``property: estimate`` ones).
    path
        The file name as given.
    sha256
        Hex SHA-256 of the file's bytes.
    text
        The file's text.
    estimates
        The ``property: estimate`` entries, in file order.
    """

    mission: Mission
    checks: tuple[CheckEntry, ...]
    path: str
    sha256: str
    text: str
    estimates: tuple[EstimateEntry, ...] = ()
