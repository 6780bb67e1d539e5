"""The one exception hierarchy of syncguard.

Every error syncguard raises on purpose derives from :class:`SyncguardError`. The classes also
subclass the built-in that fits (``ValueError`` for bad input, ``RuntimeError`` for bugs) so
callers that know nothing of syncguard can still catch them sensibly. "No solution" is an
answer, not an error: the planner returns it (``syncguard.planner.Infeasible``), never raises it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


class SyncguardError(Exception):
    """Root of every error syncguard raises on purpose."""


@dataclass(frozen=True)
class Problem:
    """One located problem in an input file.

    ``line`` and ``column`` are 1-based; 0 means "no position known" (e.g. an unreadable file).
    ``field`` is the dotted path of the offending field (``agents.A1.energy.capacity``).
    """

    file: str
    line: int
    column: int
    field: str
    message: str

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}:{self.column}" if self.line else self.file
        subject = f"{self.field}: " if self.field else ""
        return f"{where}: {subject}{self.message}"


class ScenarioError(SyncguardError, ValueError):
    """A scenario file is malformed; carries every problem found, each located."""

    def __init__(self, problems: list[Problem] | tuple[Problem, ...]) -> None:
        self.problems: tuple[Problem, ...] = tuple(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class ModelError(SyncguardError, ValueError):
    """A model object was built or used inconsistently (an unknown node, agent, site...)."""


class TransitionError(SyncguardError, ValueError):
    """A step that is not enabled: not a transition of the agent (or joint) system."""


class DisturbanceError(TransitionError):
    """A disturbance event outside the scenario's disturbance envelope."""


class PlanError(SyncguardError, ValueError):
    """A plan that is not a valid answer to its planning problem (bad trajectory, Φ, Ψ or Ξ)."""


class TraceError(SyncguardError, ValueError):
    """A trace file that cannot be read or is not a valid ``syncguard-trace/1`` trace, or a
    trace that does not replay; carries every message, each located (file, line and column or
    JSON path)."""

    def __init__(self, messages: list[str] | tuple[str, ...]) -> None:
        self.messages: tuple[str, ...] = tuple(messages)
        super().__init__("\n".join(self.messages))


class BudgetExceeded(SyncguardError, TimeoutError):
    """A check ran out of its time budget; the verdict is ``unknown``, never a guess."""


class RenderError(SyncguardError, ValueError):
    """The picture cannot be written: unknown suffix, missing directory, bad input data."""


class GraphvizNotFound(SyncguardError, RuntimeError):
    """The graphviz program (``dot``/``neato``) is not installed.

    ``written`` lists the files written anyway (the ``.dot`` source).
    """

    def __init__(self, message: str, written: Sequence[str]) -> None:
        super().__init__(message)
        self.written: tuple[str, ...] = tuple(written)


class OutputError(SyncguardError, OSError):
    """An output file cannot be written: its directory is missing, or writing it failed.

    The message is the whole story, ``PATH: directory DIR does not exist`` or ``PATH: cannot
    write the WHAT: REASON``; the target is then unchanged and no temporary file is left behind.
    """


class InternalError(SyncguardError, RuntimeError):
    """A bug in syncguard: an invariant that should always hold did not."""
