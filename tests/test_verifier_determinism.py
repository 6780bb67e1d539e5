"""Verdicts and traces are deterministic (docs/design.md §4, §7): the same scenario checked twice
gives
equal ``Verdict.to_data()`` and equal traces, and so does a fresh interpreter with another
``PYTHONHASHSEED`` — byte for byte."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from syncguard.scenario import load_scenario
from syncguard.verifier import PropertySpec, check

DATA = Path(__file__).parent / "data" / "verifier"

CASES = [
    ("early_depot.yaml", PropertySpec("sync", agent="U")),  # violated: a trace
    ("depot_left.yaml", PropertySpec("theorem2", assume="none")),  # violated
    ("depot_left.yaml", PropertySpec("theorem2")),  # holds: coverage counts
    ("other_agent_lost.yaml", PropertySpec("recoverability", max_steps=3)),  # profile
]

SCRIPT = """
import json, sys
from syncguard.scenario import load_scenario
from syncguard.verifier import PropertySpec, check
spec = PropertySpec(**json.loads(sys.argv[2]))
v = check(load_scenario(sys.argv[1]), spec)
print(json.dumps({"data": v.to_data(), "trace": v.trace and v.trace.to_data()}, sort_keys=True))
"""


def _spec_args(spec: PropertySpec) -> str:
    return json.dumps(
        {
            "name": spec.name,
            "agent": spec.agent,
            "from_step": spec.from_step,
            "assume": spec.assume,
            "max_steps": spec.max_steps,
            "until_sync": spec.until_sync,
        }
    )


def _bytes(path: Path, spec: PropertySpec) -> str:
    v = check(load_scenario(path), spec)
    trace = None if v.trace is None else v.trace.to_data()
    return json.dumps({"data": v.to_data(), "trace": trace}, sort_keys=True)


@pytest.mark.parametrize("name,spec", CASES, ids=[f"{n}-{s.label()}" for n, s in CASES])
def test_twice_in_process(name: str, spec: PropertySpec) -> None:
    scenario = load_scenario(DATA / name)
    a, b = check(scenario, spec), check(scenario, spec)
    assert a.to_data() == b.to_data()
    assert a.trace == b.trace
    assert a.profile == b.profile
    assert json.dumps(a.to_data()) == json.dumps(b.to_data())


@pytest.mark.parametrize("name,spec", CASES[:2], ids=[f"{n}-{s.label()}" for n, s in CASES[:2]])
def test_other_hash_seeds_same_bytes(name: str, spec: PropertySpec) -> None:
    here = _bytes(DATA / name, spec)
    outputs = []
    for seed in ("0", "1", "4242"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        done = subprocess.run(
            [sys.executable, "-c", SCRIPT, str(DATA / name), _spec_args(spec)],
            capture_output=True,
            text=True,
            env=env,
            check=True,
            timeout=120,
        )
        outputs.append(done.stdout.strip())
    assert outputs[0] == outputs[1] == outputs[2] == here
    assert json.loads(here)["trace"] is not None
