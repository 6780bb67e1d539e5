"""The planning problem handed to the constraint solver 𝒪, and its validator.

``𝒪(S, x^k, Ξ^k, Φ, Ψ)`` (the paper's Assumption 2): from the state at step ``k``, a joint
trajectory to the horizon that visits every site of ``Ξ^k``, keeps the frozen prefixes Φ and
meets the sync requirements Ψ. :func:`check_solution` checks a plan against all of it using the
model's own rules only, so a plan from the SMT encodings is checked independently.
"""

from __future__ import annotations

from dataclasses import dataclass

from syncguard.model.exceptions import ModelError, PlanError
from syncguard.model.mission import Mission, Objective
from syncguard.model.plans import validate_joint_plan
from syncguard.model.state import AgentState, JointPlan, JointState
from syncguard.model.tasks import TaskSite


@dataclass(frozen=True)
class FrozenPrefix:
    """Φ for one agent: its states at steps ``first .. first + len(states) - 1`` are fixed."""

    agent: str
    first: int
    states: tuple[AgentState, ...]

    @property
    def last(self) -> int:
        return self.first + len(self.states) - 1

    def label(self) -> str:
        return f"{self.agent}'s frozen prefix to step {self.last}"


@dataclass(frozen=True)
class SyncRequirement:
    """Ψ: the new joint plan puts the joint state in ``X^agent_sync`` at ``step``."""

    agent: str
    step: int

    def label(self) -> str:
        return f"sync of {self.agent} at step {self.step}"


@dataclass(frozen=True)
class PlanningProblem:
    """One call of 𝒪."""

    mission: Mission
    step: int
    start: JointState
    sites: tuple[TaskSite, ...]
    frozen: tuple[FrozenPrefix, ...] = ()
    sync: tuple[SyncRequirement, ...] = ()
    objective: Objective = "makespan"
    hint: JointPlan | None = None
    """A candidate answer (the previous plan's tail): an upper bound for the optimization
    when it still answers the problem. Part of the problem, so 𝒪 stays a function of it."""

    @classmethod
    def initial(cls, mission: Mission) -> PlanningProblem:
        """The call at step 0: everyone in sync, no Φ or Ψ, the sites of step 0."""
        return cls(
            mission,
            0,
            mission.initial_state(),
            mission.sites_at(0),
            objective=mission.planner.objective,
        )

    def __post_init__(self) -> None:
        h = self.mission.horizon
        if not 0 <= self.step <= h:
            raise ModelError(f"planning step {self.step} is outside 0..{h}")
        if len(self.start) != len(self.mission.agents):
            raise ModelError("the start state needs one state per agent")
        for phi in self.frozen:
            self.mission.index(phi.agent)
            if phi.first < self.step or phi.last > h:
                raise ModelError(f"{phi.label()} reaches outside steps {self.step}..{h}")
        for psi in self.sync:
            self.mission.index(psi.agent)
            if not self.step <= psi.step <= h:
                raise ModelError(f"{psi.label()} is outside steps {self.step}..{h}")


def first_visits(mission: Mission, plan: JointPlan, sites: tuple[TaskSite, ...]) -> dict[str, int]:
    """For each site, the first step of ``plan`` at which allowed agents stand on it (as many
    as its ``count``)."""
    out: dict[str, int] = {}
    for site in sites:
        for k in range(plan.start, plan.end + 1):
            joint = plan.at(k)
            if site.satisfied_at(
                (a.kind, x.node) for a, x in zip(mission.agents, joint, strict=True)
            ):
                out[site.id] = k
                break
    return out


def makespan(problem: PlanningProblem, plan: JointPlan) -> int:
    """The step by which every site of the problem is visited (``problem.step`` if none)."""
    visits = first_visits(problem.mission, plan, problem.sites)
    missing = [s.id for s in problem.sites if s.id not in visits]
    if missing:
        raise PlanError(f"sites {missing} are never visited")
    return max(visits.values(), default=problem.step)


def objective_value(problem: PlanningProblem, plan: JointPlan) -> int:
    """The value of the problem's objective (``makespan`` or ``energy``) for ``plan``."""
    if problem.objective == "makespan":
        return makespan(problem, plan)
    return energy_spent(problem.mission, plan)


def energy_spent(mission: Mission, plan: JointPlan) -> int:
    """Total energy paid for moves and plain waits (recharge gains are not subtracted)."""
    total = 0
    for agent, aplan in zip(mission.agents, plan.plans, strict=True):
        if agent.energy is None:
            continue
        for k in range(aplan.start, aplan.end):
            a, b = aplan.at(k), aplan.at(k + 1)
            assert a.energy is not None and b.energy is not None
            if b.energy < a.energy:
                total += a.energy - b.energy
    return total


def check_solution(problem: PlanningProblem, plan: JointPlan) -> None:
    """Raise :class:`PlanError` unless ``plan`` answers ``problem``: a trajectory of the
    coupled system from ``problem.start`` at ``problem.step`` to the horizon that keeps Φ,
    meets Ψ and visits every site.

    Raises
    ------
    PlanError
        Naming the first constraint the plan breaks.
    """
    m = problem.mission
    if plan.start != problem.step:
        raise PlanError(f"plan starts at step {plan.start}, not {problem.step}")
    validate_joint_plan(m, plan, problem.start)
    for phi in problem.frozen:
        own = plan.project(phi.agent)
        for j, state in enumerate(phi.states):
            if own.at(phi.first + j) != state:
                raise PlanError(f"{phi.label()} is broken at step {phi.first + j}")
    for psi in problem.sync:
        if not m.in_sync(psi.agent, plan.at(psi.step)):
            raise PlanError(f"{psi.label()} is not met")
    makespan(problem, plan)
