"""States, joint states and plans (trajectories indexed by absolute time step)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from syncguard.model.exceptions import ModelError


@dataclass(frozen=True, order=True)
class AgentState:
    """``x_i = (node, energy)``; ``energy`` is ``None`` for an agent without energy."""

    node: str
    energy: int | None = None

    def dominates(self, planned: AgentState) -> bool:
        """Same node and at least the planned energy (docs/design.md §3: rejoining a plan)."""
        if self.node != planned.node:
            return False
        if self.energy is None or planned.energy is None:
            return True
        return self.energy >= planned.energy

    def __str__(self) -> str:
        return self.node if self.energy is None else f"{self.node}/e{self.energy}"


JointState = tuple[AgentState, ...]
"""Agent states in the scenario's agent order."""


@dataclass(frozen=True)
class AgentPlan:
    """An agent trajectory known from step ``start`` to the end of its states.

    ``states[j]`` is the state at absolute step ``start + j``.
    """

    start: int
    states: tuple[AgentState, ...]

    def __post_init__(self) -> None:
        if not self.states:
            raise ModelError("a plan needs at least one state")

    @property
    def end(self) -> int:
        """Last step the plan covers."""
        return self.start + len(self.states) - 1

    def covers(self, step: int) -> bool:
        return self.start <= step <= self.end

    def at(self, step: int) -> AgentState:
        """The planned state at absolute step ``step``."""
        if not self.covers(step):
            raise ModelError(f"plan covers steps {self.start}..{self.end}, not {step}")
        return self.states[step - self.start]

    def steps(self) -> Iterator[tuple[int, AgentState]]:
        for j, state in enumerate(self.states):
            yield self.start + j, state

    def splice(self, path: tuple[AgentState, ...], step: int) -> AgentPlan:
        """This plan with ``path`` placed from ``step`` on and the rest kept (Alg. 2's rejoin).

        The result starts at ``step``: what lies before is history, not plan.
        """
        last = step + len(path) - 1
        if not path or last > self.end:
            raise ModelError("a recovery path must end inside the plan")
        tail = self.states[last + 1 - self.start :]
        return AgentPlan(step, path + tail)


@dataclass(frozen=True)
class JointPlan:
    """The planner's joint trajectory ``τ^k_plan`` from step ``start``, one plan per agent."""

    start: int
    agents: tuple[str, ...]
    plans: tuple[AgentPlan, ...]

    def __post_init__(self) -> None:
        if len(self.agents) != len(self.plans):
            raise ModelError("a joint plan needs one agent plan per agent")
        for plan in self.plans:
            if plan.start != self.start or plan.end != self.plans[0].end:
                raise ModelError("agent plans of a joint plan must cover the same steps")

    @property
    def end(self) -> int:
        return self.plans[0].end

    def project(self, agent: str) -> AgentPlan:
        """``Π_i(τ)``: agent ``agent``'s trajectory."""
        try:
            return self.plans[self.agents.index(agent)]
        except ValueError:
            raise ModelError(f"unknown agent {agent!r}") from None

    def at(self, step: int) -> JointState:
        return tuple(plan.at(step) for plan in self.plans)

    @classmethod
    def from_states(
        cls, start: int, agents: tuple[str, ...], states: list[JointState]
    ) -> JointPlan:
        """Build from a list of joint states (one per step from ``start``)."""
        per_agent = tuple(
            AgentPlan(start, tuple(js[i] for js in states)) for i in range(len(agents))
        )
        return cls(start, agents, per_agent)
