"""Test planners: anything with ``plan(PlanRequest) -> PlanResponse`` will do for the executor."""

from __future__ import annotations

import itertools
import random
from collections.abc import Callable, Mapping

from syncguard.model import (
    JointPlan,
    JointState,
    Mission,
    PlanRequest,
    PlanResponse,
    joint_successor,
    next_nodes,
)

Answer = JointPlan | PlanResponse | None
Entry = Answer | Callable[[PlanRequest], Answer]


def _as_response(answer: Answer) -> PlanResponse:
    if isinstance(answer, PlanResponse):
        return answer
    if answer is None:
        return PlanResponse(None, "scripted: no plan")
    return PlanResponse(answer)


class ScriptedPlanner:
    """Answers from a script: step → plan, ``None`` (no plan) or a callable of the request.

    Steps missing from the script get ``default``. Every request is recorded in
    ``requests`` so tests can assert on estimates, sync sets, working sets and beliefs.
    """

    def __init__(
        self,
        script: Mapping[int, Entry] | Callable[[PlanRequest], Answer] | None = None,
        default: Entry = None,
    ) -> None:
        self.script = script if script is not None else {}
        self.default = default
        self.requests: list[PlanRequest] = []

    def plan(self, request: PlanRequest) -> PlanResponse:
        self.requests.append(request)
        if callable(self.script):
            return _as_response(self.script(request))
        entry = self.script.get(request.step, self.default)
        if callable(entry):
            entry = entry(request)
        return _as_response(entry)

    @property
    def steps(self) -> list[int]:
        """Steps at which the planner was called, in call order."""
        return [r.step for r in self.requests]

    def request_at(self, step: int) -> PlanRequest:
        """The (last) request of ``step``."""
        found = [r for r in self.requests if r.step == step]
        if not found:
            raise AssertionError(f"the planner was not called at step {step} ({self.steps})")
        return found[-1]


def random_trajectory(
    mission: Mission, start: int, state: JointState, rng: random.Random
) -> list[JointState] | None:
    """A random trajectory of the coupled system from ``state`` at ``start`` to the horizon
    (depth-first with random branch order and memoized dead ends), or ``None``."""
    dead: set[tuple[int, JointState]] = set()

    def extend(k: int, here: JointState) -> list[JointState] | None:
        if k == mission.horizon:
            return [here]
        if (k, here) in dead:
            return None
        choices = [
            next_nodes(a, mission.graph, s.node) for a, s in zip(mission.agents, here, strict=True)
        ]
        options = list(itertools.product(*choices))
        rng.shuffle(options)
        for nodes in options:
            nxt = joint_successor(mission, here, nodes)
            if nxt is None:
                continue
            rest = extend(k + 1, nxt)
            if rest is not None:
                return [here, *rest]
        dead.add((k, here))
        return None

    return extend(start, state)


class RandomValidPlanner:
    """Returns a random valid joint trajectory from ``request.estimate`` at ``request.step``
    to the horizon (no Φ, Ψ or Ξ: the executor only checks that the plan is a trajectory).

    The answer is a pure function of ``(seed, step, estimate)``, so equal runs stay equal.
    ``fail_every``: answer "no plan" at steps ``k > 0`` with ``k % fail_every == 0``.
    """

    def __init__(self, seed: int, fail_every: int | None = None) -> None:
        self.seed = seed
        self.fail_every = fail_every
        self.requests: list[PlanRequest] = []

    def plan(self, request: PlanRequest) -> PlanResponse:
        self.requests.append(request)
        if self.fail_every and request.step > 0 and request.step % self.fail_every == 0:
            return PlanResponse(None, "random planner: scheduled failure")
        rng = random.Random(f"{self.seed}|{request.step}|{request.estimate!r}")
        states = random_trajectory(request.mission, request.step, request.estimate, rng)
        if states is None:
            return PlanResponse(None, "random planner: no trajectory to the horizon")
        return PlanResponse(
            JointPlan.from_states(request.step, request.mission.agent_names, states)
        )
