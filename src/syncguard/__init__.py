"""syncguard: plan and verify multi-agent missions under opportunistic synchronization."""

from syncguard.model.exceptions import (
    DisturbanceError,
    InternalError,
    ModelError,
    NoPlanError,
    PlanError,
    ScenarioError,
    SyncguardError,
    TransitionError,
)

__version__ = "0.1.0"

__all__ = [
    "DisturbanceError",
    "InternalError",
    "ModelError",
    "NoPlanError",
    "PlanError",
    "ScenarioError",
    "SyncguardError",
    "TransitionError",
    "__version__",
]
