"""The reference executor (DESIGN §3): the plan–execute loop, with no solver of its own."""

from syncguard.executor.loop import ExecState, Executor, Visit, run, task_time_of
from syncguard.executor.protocol import Planner, PlanRequest, PlanResponse
from syncguard.executor.records import (
    Abort,
    AppliedDisturbance,
    Outcome,
    Run,
    StepRecord,
    Upload,
)

__all__ = [
    "Abort",
    "AppliedDisturbance",
    "ExecState",
    "Executor",
    "Outcome",
    "PlanRequest",
    "PlanResponse",
    "Planner",
    "Run",
    "StepRecord",
    "Upload",
    "Visit",
    "run",
    "task_time_of",
]
