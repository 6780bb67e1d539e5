"""What every solver back end of 𝒪 answers with, and the interface they share.

The back ends (:class:`syncguard.encodings.z3_backend.Z3Session`,
:class:`syncguard.encodings.sat_backend.SatSession`) take the same SMT-LIB text of an
:class:`~syncguard.encodings.unrolling.Unrolling` and answer the same queries with these plain
values, so the planner never sees which solver it talks to. This module imports no solver.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, Protocol

Status = Literal["sat", "unsat", "unknown"]


@dataclass(frozen=True)
class Answer:
    """One query's answer; ``reason`` explains ``unknown``."""

    status: Status
    reason: str = ""


class Reader:
    """A compiled read-out of models (opaque: only the session that made it reads it)."""

    __slots__ = ()


class Session(Protocol):
    """A solver loaded with one formula, queried under assumption literals.

    Attributes
    ----------
    last_reason
        Why the last ``unknown`` answer had no answer.
    """

    last_reason: str

    def add(self, text: str) -> None:
        """Add declarations and assertions."""

    def check(self, assumptions: tuple[str, ...] = ()) -> Answer:
        """Check under the given (positive) guard literals."""

    def true_variables(self) -> frozenset[str]:
        """Names of the Boolean variables true in the last model."""

    def reader(self, digits: Sequence[Sequence[tuple[str, int]]]) -> Reader:
        """A compiled read-out: digit ``n`` is the sum of the weights of its true literals."""

    def read(self, reader: Reader) -> list[int]:
        """The reader's digits in the last model."""

    def core(self) -> tuple[str, ...]:
        """Guard names in the last unsatisfiable core, sorted."""
