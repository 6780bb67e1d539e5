"""The constraint solver 𝒪 and Algorithms 1 and 3 (docs/design.md §4)."""

from syncguard.planner.algorithms import planning_problem
from syncguard.planner.alternatives import OptimalPlans, TooManyPlans, optimal_plans, plan_key
from syncguard.planner.cache import CachingPlanner, solve_once
from syncguard.planner.oracle import Infeasible, Result, Solution, SolveStats, Unknown, solve
from syncguard.planner.planner import SyncPlanner

__all__ = [
    "CachingPlanner",
    "Infeasible",
    "OptimalPlans",
    "Result",
    "Solution",
    "SolveStats",
    "SyncPlanner",
    "TooManyPlans",
    "Unknown",
    "optimal_plans",
    "plan_key",
    "planning_problem",
    "solve",
    "solve_once",
]
