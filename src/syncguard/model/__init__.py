"""The finite abstraction of docs/design.md §2 (no solver here): graph, agents, states, transitions,
plans, tasks, sync predicates, disturbances, reachability and recovery (Algorithm 2)."""

from syncguard.model.agents import Agent, Energy, Recharge
from syncguard.model.disturbance import (
    Distribution,
    DisturbanceEvent,
    Envelope,
    RandomKind,
    RandomModel,
)
from syncguard.model.envelope import check_event, disturbed_state, envelope_events
from syncguard.model.exceptions import (
    BudgetExceeded,
    DisturbanceError,
    GraphvizNotFound,
    InternalError,
    ModelError,
    OutputError,
    PlanError,
    Problem,
    RenderError,
    ScenarioError,
    SyncguardError,
    TraceError,
    TransitionError,
)
from syncguard.model.graph import Graph
from syncguard.model.mission import Mission, PlannerConfig
from syncguard.model.planning import PlanRequest, PlanResponse
from syncguard.model.plans import next_sync_step, sync_steps, validate_joint_plan
from syncguard.model.recovery import (
    Recovery,
    backward_thresholds,
    deviates,
    least_recovery_steps,
    reach_n,
    recover,
    recoverable_within,
    shortest_recoveries,
)
from syncguard.model.state import AgentPlan, AgentState, JointPlan, JointState
from syncguard.model.sync import AtRegion, InRange, SyncClause, SyncRule, WithAgent
from syncguard.model.tasks import TaskSite, TaskUpdate
from syncguard.model.transitions import (
    is_joint_transition,
    is_own_transition,
    joint_successor,
    next_nodes,
    own_successors,
    partner_present,
    successor,
)

__all__ = [
    "Agent",
    "AgentPlan",
    "AgentState",
    "AtRegion",
    "BudgetExceeded",
    "Distribution",
    "DisturbanceError",
    "DisturbanceEvent",
    "Energy",
    "Envelope",
    "Graph",
    "GraphvizNotFound",
    "InRange",
    "InternalError",
    "JointPlan",
    "JointState",
    "Mission",
    "ModelError",
    "OutputError",
    "PlanError",
    "PlanRequest",
    "PlanResponse",
    "PlannerConfig",
    "Problem",
    "RandomKind",
    "RandomModel",
    "Recharge",
    "Recovery",
    "RenderError",
    "ScenarioError",
    "SyncClause",
    "SyncRule",
    "SyncguardError",
    "TaskSite",
    "TaskUpdate",
    "TraceError",
    "TransitionError",
    "WithAgent",
    "backward_thresholds",
    "check_event",
    "deviates",
    "disturbed_state",
    "envelope_events",
    "is_joint_transition",
    "is_own_transition",
    "joint_successor",
    "least_recovery_steps",
    "next_nodes",
    "next_sync_step",
    "own_successors",
    "partner_present",
    "reach_n",
    "recover",
    "recoverable_within",
    "shortest_recoveries",
    "successor",
    "sync_steps",
    "validate_joint_plan",
]
