"""The small protocol between the executor and any planner (the real one lives in
``syncguard.planner``; tests pass scripted ones)."""

from __future__ import annotations

from typing import Protocol

from syncguard.model.planning import PlanRequest, PlanResponse


class Planner(Protocol):
    """Anything that answers a :class:`PlanRequest`."""

    def plan(self, request: PlanRequest) -> PlanResponse:
        """Return a plan for ``request``, or a response without a plan if there is none."""
        ...


__all__ = ["PlanRequest", "PlanResponse", "Planner"]
