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


class ChoicePlanner(Planner, Protocol):
    """A planner that can also list every answer an optimal 𝒪 could give (the verifier's
    ``plans: every-optimal``)."""

    def answers(self, request: PlanRequest) -> tuple[PlanResponse, ...]:
        """Every answer to ``request``: one response per optimal plan, the first being
        :meth:`plan`'s; a single response without a plan when there is none.

        Raises
        ------
        BudgetExceeded
            When the answers are too many to list (or a budget ran out listing them).
        """
        ...


__all__ = ["ChoicePlanner", "PlanRequest", "PlanResponse", "Planner"]
