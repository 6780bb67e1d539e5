"""The reference executor (docs/design.md §3): the plan–execute loop, with no solver of its own."""

from syncguard.executor.loop import ExecState, Executor, Visit, task_time_of
from syncguard.executor.protocol import Planner, PlanRequest, PlanResponse
from syncguard.executor.records import (
    Abort,
    AppliedDisturbance,
    Outcome,
    Run,
    StepRecord,
    Upload,
)
from syncguard.executor.serialize import run_data, step_data
from syncguard.executor.sources import (
    Source,
    fixed,
    random_disturbances,
    random_level,
    random_run_mission,
    random_run_seed,
    run,
    run_random,
    run_with,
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
    "Source",
    "StepRecord",
    "Upload",
    "Visit",
    "fixed",
    "random_disturbances",
    "random_level",
    "random_run_mission",
    "random_run_seed",
    "run",
    "run_data",
    "run_random",
    "run_with",
    "step_data",
    "task_time_of",
]
