"""The fuzz harness of the hardening issue: scenarios, traces, command-line arguments and signals,
on a bounded budget, in the default suite.

Done when a rerun of the same attacks gives no exit 4, no traceback, no hang, no unbounded
memory, no live link in any output, and no "confirmed" for a trace that differs from what the
executor derives. Four parts:

1. **Trace mutants.** Genuine traces (``verify --out-dir`` on tests/data/examples/*.yaml and
   case_studies/fig2_demo) are mutated at the JSON value level (header fields, step records,
   random paths, type swaps) and at the text level (deep nesting, 5,000-digit integers, lone
   surrogates, control characters, huge arrays, truncation, invalid UTF-8), or pointed at a
   scenario that is not one (/dev/zero, a FIFO, a directory, /etc/passwd, a missing file). Each
   goes through ``trace show``, ``trace replay`` and ``trace render`` (.html, and .svg with
   graphviz). A replay may say "confirmed" only for a trace whose claims are a genuine trace's.
2. **Hostile names.** Names and ids that are markup, template placeholders or rich markup, in
   every output: validate, verify (text, json, junit, sarif), trace show, the viewer page and
   both SVGs (walked as XML: no link, no image, no script).
3. **Command-line arguments.** Seeded argument lists per command from every option of its
   ``-h``, hostile values and paths; a grid of each numeric option against the numbers that
   break parsers (nan, inf, 1e309, 20 digits, ...); and every output option against what
   cannot be written (a FIFO, a directory, a name too long, '', a missing directory, a
   dangling link).
4. **Signals.** SIGINT (to the process group) and SIGTERM (to the command's process, as ``kill
   PID`` sends it) at seeded delays to ``verify``, ``sweep`` and ``simulate`` as real
   processes: exit 130 or 143 (or the normal code if the run ended first), no traceback, no
   descendant left alive, no temporary or half-written file.

Deterministic: one seed; every case draws from a ``random.Random`` of its own, derived from the
seed and the case's name (:func:`support.fuzz.derived_rng`), so adding a case changes no other.
The counts are the module constants below (about 105 s on two cores, most of it in worker
processes ``verify`` starts). Nothing is marked xfail: a failure here is a finding.
"""

from __future__ import annotations

import contextlib
import copy
import html as html_module
import io
import json
import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import time
import urllib.parse
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import pytest

from support.fuzz import (
    Call,
    FifoWatch,
    command_of,
    derived_rng,
    json_differences,
    problems_of,
    processes_with_marker,
    run_cli,
    same_json,
    strings_in,
    svg_problems,
    svg_text,
    viewer_problems,
)
from syncguard.cli.main import run

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "tests" / "data" / "examples"
E1 = EXAMPLES / "e1_line_depot.yaml"
E2 = EXAMPLES / "e2_rendezvous_alg1.yaml"
E3 = EXAMPLES / "e3_no_energy.yaml"
DESIGN = EXAMPLES / "design_fig2_demo.yaml"
FIG2 = ROOT / "case_studies" / "fig2_demo" / "scenario.yaml"
GUST = ROOT / "tests" / "data" / "estimate" / "gust_once.yaml"
FIG2_RANDOM = ROOT / "case_studies" / "fig2_demo" / "random.yaml"
TRACE_SOURCES = (*sorted(EXAMPLES.glob("*.yaml")), FIG2)

SEED = 20240612
TRACE_ROUNDS = 2
"""Mutants per trace mutation kind (each its own test)."""
CLI_CASES_PER_COMMAND = 6
"""Random argument lists per command (each its own test)."""
SIGNAL_DELAYS = 1
"""Seeded delays per (command, signal)."""
CALL_BUDGET = 10.0
"""Seconds one in-process command may take (the watchdog stops it at 3x)."""
CLI_BUDGET = 15.0
"""Seconds one command of the argument fuzz may take (verify runs a worker process)."""

HAS_DOT = shutil.which("dot") is not None
slow = pytest.mark.slow
"""The parts that take seconds in all. They run in the default suite: pyproject.toml's addopts
(``-q -rs``) deselects no marker and tests/conftest.py registers none, so ``-m "not slow"``
leaves them out on demand. (Not registered yet, pytest warns PytestUnknownMarkWarning once;
``markers = ["slow: ..."]`` under [tool.pytest.ini_options] silences it.)"""

CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f\x80-\x9f]")
"""A raw control character (C0 but tab and newlines, DEL, C1): never in a terminal's output."""
BIDI = re.compile(r"[\u202a-\u202e\u2066-\u2069]")
"""A bidirectional override or isolate: it reorders what a terminal shows (names refuse it)."""


def control_problems(call: Call, *, stdout: bool = True) -> list[str]:
    """A raw control character or bidi override in what goes to a terminal: standard error, and
    standard output unless it is a machine-readable report (``stdout=False``)."""
    found = []
    for stream, text in (
        ("standard output", call.out if stdout else ""),
        ("standard error", call.err),
    ):
        hit = CONTROL.search(text) or BIDI.search(text)
        if hit:
            found.append(f"a raw control character U+{ord(hit.group()):04X} on {stream}")
    return found


# =============================================================================================
# 1. Trace mutants
# =============================================================================================
@dataclass(frozen=True)
class Genuine:
    """The traces ``verify --out-dir`` wrote, by file name: the bytes and the parsed value."""

    raw: dict[str, bytes]
    data: dict[str, dict[str, Any]]

    @property
    def names(self) -> list[str]:
        return sorted(self.raw)


@pytest.fixture(scope="module")
def genuine(tmp_path_factory: pytest.TempPathFactory) -> Genuine:
    out = tmp_path_factory.mktemp("genuine")
    for source in TRACE_SOURCES:
        code = run(["verify", str(source), "--out-dir", str(out), "--jobs", "1"])
        assert code in (0, 1), source
    raw = {p.name: p.read_bytes() for p in sorted(out.glob("*.trace.json"))}
    assert len(raw) >= 10
    return Genuine(raw, {name: json.loads(data) for name, data in raw.items()})


@dataclass(frozen=True)
class Targets:
    """Things a mutated trace may name as its scenario."""

    fifo: Path
    directory: Path
    missing: Path


@dataclass(frozen=True)
class Mutant:
    raw: bytes
    note: str
    expect_confirmed: bool = False
    """A control: the mutation changes no JSON value, so replay must still confirm it."""


Path_ = tuple[Any, ...]
Mutation = Callable[[Any, dict[str, Any], Targets], Mutant]
PLACEHOLDER = "__FUZZ_PLACEHOLDER__"


def json_paths(value: Any, path: Path_ = ()) -> list[Path_]:
    out = [path]
    if isinstance(value, dict):
        for key, sub in value.items():
            out.extend(json_paths(sub, (*path, key)))
    elif isinstance(value, list):
        for i, sub in enumerate(value):
            out.extend(json_paths(sub, (*path, i)))
    return out


def get(value: Any, path: Path_) -> Any:
    for key in path:
        value = value[key]
    return value


def put(value: Any, path: Path_, new: Any) -> None:
    get(value, path[:-1])[path[-1]] = new


def where(path: Path_) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path) or "(top)"


def dumps(rng: Any, data: Any) -> bytes:
    return json.dumps(data, indent=rng.choice([None, 1]), ensure_ascii=False).encode("utf-8")


def with_text(rng: Any, data: dict[str, Any], path: Path_, text: str, note: str) -> Mutant:
    """``data`` with the value at ``path`` replaced by raw JSON ``text``."""
    put(data, path, PLACEHOLDER)
    raw = json.dumps(data, indent=rng.choice([None, 1]), ensure_ascii=True)
    return Mutant(raw.replace(json.dumps(PLACEHOLDER), text, 1).encode("utf-8"), note)


def nodes_in(data: dict[str, Any]) -> list[str]:
    seen = {
        state["node"]
        for step in data["steps"]
        for state in step["realized"].values()
        if isinstance(state, dict)
    }
    return sorted(seen)


def leaf_paths(data: Any, kinds: tuple[type, ...]) -> list[Path_]:
    return [
        p
        for p in json_paths(data)
        if p and isinstance(get(data, p), kinds) and not isinstance(get(data, p), bool)
    ]


def m_agents(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    agents = data["agents"]
    how = rng.choice(["drop", "add", "reverse", "rename", "duplicate", "empty"])
    new = {
        "drop": agents[:-1],
        "add": [*agents, "ZZ"],
        "reverse": agents[::-1],
        "rename": [agents[0] + "x", *agents[1:]],
        "duplicate": [*agents, agents[0]],
        "empty": [],
    }[how]
    data["agents"] = new
    return Mutant(dumps(rng, data), f"agents {how}: {new}")


def m_horizon(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    h = data["horizon"]
    data["horizon"] = rng.choice([h + 1, h - 1, 0, len(data["steps"]) - 1, 10**6, -1])
    return Mutant(dumps(rng, data), f"horizon {h} -> {data['horizon']}")


def m_seed(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    data["seed"] = rng.choice([1, -1, 2**63, 10**18, data["seed"] + 7])
    return Mutant(dumps(rng, data), f"seed -> {data['seed']}")


def m_planner(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    planner = data["planner"]
    field_ = rng.choice(["algorithm", "objective", "replan_every"])
    planner[field_] = {
        "algorithm": "alg1" if planner["algorithm"] == "alg3" else "alg3",
        "objective": "energy" if planner["objective"] == "makespan" else "makespan",
        "replan_every": planner["replan_every"] + rng.choice([1, 2, 99]),
    }[field_]
    return Mutant(dumps(rng, data), f"planner.{field_} -> {planner[field_]}")


def m_property(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    prop = data["property"]
    field_ = rng.choice(["agent", "from", "max_steps", "until_sync", "name", "plans"])
    choices: dict[str, list[Any]] = {
        "agent": [None, *data["agents"], "ZZ"],
        "from": [prop["from"] + 1, prop["from"] + 2, 10**9],
        "max_steps": [None, 0, 1, 2, 3, (prop["max_steps"] or 0) + 1],
        "until_sync": [not prop["until_sync"]],
        "name": ["plan", "theorem1", "sync", "satisfaction", "theorem2", "recoverability"],
        "plans": ["own", "every-optimal", "every-admissible"],
    }
    options = [v for v in choices[field_] if not same_json(v, prop.get(field_))] or [None]
    prop[field_] = rng.choice(options)
    return Mutant(dumps(rng, data), f"property.{field_} -> {prop[field_]!r}")


def m_violation(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    v = data["violation"]
    field_ = rng.choice(["agent", "step", "what"])
    step = v["step"] if v["step"] is not None else 0
    new: Any = {
        "agent": rng.choice([a for a in [None, *data["agents"], "ZZ"] if a != v["agent"]]),
        "step": rng.choice([step + 1, step - 1, None, data["horizon"], 10**6]),
        "what": rng.choice([v["what"] + ".", v["what"].upper(), ""]),
    }[field_]
    v[field_] = new
    return Mutant(dumps(rng, data), f"violation.{field_} -> {new!r}")


def m_outcome(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    out = data["outcome"]
    how = rng.choice(["task_time+1", "task_time-1", "task_time=null", "aborted", "abort more"])
    if how.startswith("task_time"):
        base = out["task_time"] if out["task_time"] is not None else data["horizon"]
        out["task_time"] = {"task_time+1": base + 1, "task_time-1": base - 1}.get(how)
    elif how == "aborted":
        out["aborted"] = not out["aborted"]
    else:
        out["aborts"].append({"step": 1, "agent": data["agents"][0], "reason": "made up"})
        out["aborted"] = True
    return Mutant(dumps(rng, data), f"outcome {how}")


def _agent_step(rng: Any, data: dict[str, Any]) -> tuple[int, str]:
    return rng.randrange(len(data["steps"])), rng.choice(data["agents"])


def m_position(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    k, agent = _agent_step(rng, data)
    which = rng.choice(["realized", "intended"])
    state = data["steps"][k][which][agent]
    others = [n for n in nodes_in(data) if n != state["node"]] or ["nowhere"]
    state["node"] = rng.choice([*others, "nowhere"])
    return Mutant(dumps(rng, data), f"steps[{k}].{which}.{agent}.node -> {state['node']}")


def m_energy(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    k, agent = _agent_step(rng, data)
    which = rng.choice(["realized", "intended"])
    state = data["steps"][k][which][agent]
    e = state["energy"]
    state["energy"] = rng.choice([0, 1, 99]) if e is None else rng.choice([e + 1, e - 1, None])
    return Mutant(dumps(rng, data), f"steps[{k}].{which}.{agent}.energy {e} -> {state['energy']}")


def m_plan(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    spots = []
    for k, step in enumerate(data["steps"]):
        if step.get("plan"):
            spots += [(k, "plan", a) for a in step["plan"]["agents"]]
        spots += [(k, part, a) for part in ("eigen", "beliefs") for a in step.get(part) or {}]
    if not spots:
        return m_position(rng, data, t)
    k, part, agent = rng.choice(spots)
    holder = data["steps"][k][part]
    states = holder["agents"][agent] if part == "plan" else holder[agent]["states"]
    how = rng.choice(["node", "energy", "drop last", "start"])
    if how == "node" and states:
        i = rng.randrange(len(states))
        states[i]["node"] = rng.choice(
            [n for n in nodes_in(data) if n != states[i]["node"]] or ["x"]
        )
    elif how == "energy" and states:
        i = rng.randrange(len(states))
        e = states[i]["energy"]
        states[i]["energy"] = 5 if e is None else e + rng.choice([-1, 1])
    elif how == "drop last" and states:
        states.pop()
    else:
        target = holder if part == "plan" else holder[agent]
        target["start"] += rng.choice([1, -1])
    return Mutant(dumps(rng, data), f"steps[{k}].{part}.{agent}: {how}")


def m_sync(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    k, agent = _agent_step(rng, data)
    step = data["steps"][k]
    how = rng.choice(["synced", "uploads", "delivered", "called", "plan_found"])
    if how == "synced":  # the agent in sync or not
        synced = step["synced"]
        step["synced"] = [a for a in synced if a != agent] if agent in synced else [*synced, agent]
    elif how == "uploads":
        upload = {"agent": agent, "state": step["realized"][agent], "sites": []}
        step["uploads"] = step["uploads"][1:] if step["uploads"] else [upload]
    elif how == "delivered":
        delivered = step["planner"]["delivered"]
        step["planner"]["delivered"] = [a for a in delivered if a != agent] or [agent]
    else:
        step["planner"][how] = not step["planner"][how]
    return Mutant(dumps(rng, data), f"steps[{k}] {how} ({agent})")


def m_disturbance(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    events = data["disturbances"]
    how = rng.choice(["add", "remove", "to", "energy_loss", "step record"])
    if how == "remove" and events:
        events.pop(rng.randrange(len(events)))
    elif how in ("to", "energy_loss") and events:
        event = rng.choice(events)
        event[how] = rng.choice(nodes_in(data)) if how == "to" else event[how] + 1
    elif how == "step record":
        k, agent = _agent_step(rng, data)
        records = data["steps"][k]["disturbances"]
        if records:
            records.pop()
        else:
            state = data["steps"][k]["realized"][agent]
            records.append({"agent": agent, "intended": state, "actual": state})
    else:
        events.append(
            {
                "step": rng.randrange(1, max(2, data["horizon"])),
                "agent": rng.choice(data["agents"]),
                "to": rng.choice(nodes_in(data)),
                "energy_loss": 0,
            }
        )
    return Mutant(dumps(rng, data), f"disturbances: {how}")


def swapped(rng: Any, value: Any) -> Any:
    if isinstance(value, bool):
        return rng.choice([str(value).lower(), int(value), None])
    if isinstance(value, int | float):
        return rng.choice([str(value), None, [value], float(value) + 0.5, value != 0])
    if isinstance(value, str):
        return rng.choice([None, 0, [value], {"x": value}, len(value)])
    if value is None:
        return rng.choice([0, "", [], "null", False])
    if isinstance(value, list):
        return rng.choice([len(value), None, "", {"0": value[0]} if value else {}])
    return rng.choice([[value], None, 0, ""])


def m_type_swap(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    p = rng.choice(json_paths(data)[1:])
    old = get(data, p)
    put(data, p, swapped(rng, old))
    return Mutant(dumps(rng, data), f"{where(p)}: {type(old).__name__} swapped")


def m_delete(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    p = rng.choice([p for p in json_paths(data) if p and isinstance(get(data, p[:-1]), dict)])
    del get(data, p[:-1])[p[-1]]
    return Mutant(dumps(rng, data), f"{where(p)} deleted")


def m_add(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    containers = [p for p in json_paths(data) if isinstance(get(data, p), dict | list)]
    p = rng.choice(containers)
    holder = get(data, p)
    if isinstance(holder, dict):
        holder[rng.choice(["x", "comment", "__proto__", "steps", ""])] = rng.choice([1, "x", None])
    elif holder:
        holder.append(copy.deepcopy(rng.choice(holder)))
    else:
        holder.append(rng.choice([0, "x", None]))
    return Mutant(dumps(rng, data), f"{where(p)}: one entry more")


def m_deep(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    p = rng.choice(json_paths(data)[1:])
    levels = rng.choice([2000, 2000, 100_000])
    text = rng.choice(["[" * levels + "]" * levels, '{"a":' * levels + "1" + "}" * levels])
    return with_text(rng, data, p, text, f"{where(p)}: nested {levels} levels")


def m_huge_int(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    p = rng.choice(leaf_paths(data, (int,)))
    text = rng.choice(["", "-"]) + "9" * rng.choice([5000, 4301, 50_000])
    return with_text(rng, data, p, text, f"{where(p)}: a {len(text)}-character integer")


def m_surrogate(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    p = rng.choice(leaf_paths(data, (str,)))
    text = rng.choice(['"\\ud800"', '"x\\udfff"', '"\\udc00\\ud800"', '"\\ud83d"'])
    return with_text(rng, data, p, text, f"{where(p)}: lone surrogate {text}")


def m_control(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    p = rng.choice(leaf_paths(data, (str,)))
    old = get(data, p)
    if rng.random() < 0.5:  # an escape: valid JSON, a string holding ESC, BEL, ...
        text = json.dumps(
            old + rng.choice(["\x1b[31m", "\x07", "\x1b]8;;http://x\x1b\\", "\u202e"])
        )
        return with_text(rng, data, p, text, f"{where(p)}: an escaped control character")
    raw = json.dumps(old)[:-1] + rng.choice(["\x1b", "\x00", "\x08"]) + '"'
    return with_text(rng, data, p, raw, f"{where(p)}: a raw control character")


def m_huge_array(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    how = rng.choice(["agents", "steps", "disturbances", "synced", "plan"])
    n = 100_000
    if how == "agents":
        data["agents"] = [*data["agents"], *(f"a{i}" for i in range(n))]
    elif how == "steps":
        data["steps"] = data["steps"] * 60
    elif how == "disturbances":
        event = {"step": 1, "agent": data["agents"][0], "to": nodes_in(data)[0], "energy_loss": 0}
        data["disturbances"] = [event] * (n // 5)
    elif how == "synced":
        data["steps"][0]["synced"] = [data["agents"][0]] * n
    else:
        step = data["steps"][0]
        if step.get("plan"):
            states = next(iter(step["plan"]["agents"].values()))
            states.extend([states[-1]] * (n // 10))
        else:
            data["steps"][0]["confirmed"] = ["x"] * n
    return Mutant(dumps(rng, data), f"huge array: {how}")


def m_truncated(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    raw = dumps(rng, data)
    cut = rng.choice([rng.randrange(1, len(raw)), len(raw) - 1, len(raw) // 2])
    return Mutant(raw[:cut], f"truncated at byte {cut} of {len(raw)}")


def m_utf8(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    raw = dumps(rng, data)
    quote = [i for i, b in enumerate(raw) if b == ord('"')]
    at = rng.choice(quote) + 1
    bad = rng.choice([b"\xff", b"\xfe\xff", b"\xc3\x28", b"\xed\xa0\x80", b"\xc0\xaf", b"\x80"])
    return Mutant(raw[:at] + bad + raw[at:], f"invalid UTF-8 {bad!r} at byte {at}")


def m_neutral(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
    """No JSON value changes: another layout, key order, escaping, line ends or a BOM."""
    text = json.dumps(
        data,
        indent=rng.choice([None, 0, 4, "\t"]),
        sort_keys=rng.random() < 0.5,
        ensure_ascii=rng.random() < 0.5,
        separators=rng.choice([None, (",", ":"), (" , ", " : ")]),
    )
    if rng.random() < 0.3:
        text = text.replace("\n", "\r\n")
    prefix = "\ufeff" if rng.random() < 0.3 else ""
    return Mutant((prefix + " \n" + text + "\n\t ").encode("utf-8"), "re-serialized", True)


def _scenario_at(path: str, note: str) -> Mutation:
    def mutate(rng: Any, data: dict[str, Any], t: Targets) -> Mutant:
        target = {
            "fifo": str(t.fifo),
            "directory": str(t.directory),
            "missing": str(t.missing),
        }.get(path, path)
        data["scenario"]["path"] = target
        return Mutant(dumps(rng, data), note)

    return mutate


TRACE_MUTATIONS: dict[str, Mutation] = {
    "header.agents": m_agents,
    "header.horizon": m_horizon,
    "header.seed": m_seed,
    "header.planner": m_planner,
    "header.property": m_property,
    "header.violation": m_violation,
    "header.outcome": m_outcome,
    "step.position": m_position,
    "step.energy": m_energy,
    "step.plan": m_plan,
    "step.sync": m_sync,
    "step.disturbance": m_disturbance,
    "any.type-swap": m_type_swap,
    "any.delete": m_delete,
    "any.add": m_add,
    "text.deep-nesting": m_deep,
    "text.huge-integer": m_huge_int,
    "text.lone-surrogate": m_surrogate,
    "text.control-character": m_control,
    "text.huge-array": m_huge_array,
    "text.truncated": m_truncated,
    "text.invalid-utf8": m_utf8,
    "neutral.layout": m_neutral,
    "scenario.dev-zero": _scenario_at("/dev/zero", "scenario path /dev/zero"),
    "scenario.fifo": _scenario_at("fifo", "scenario path a FIFO"),
    "scenario.directory": _scenario_at("directory", "scenario path a directory"),
    "scenario.etc-passwd": _scenario_at("/etc/passwd", "scenario path /etc/passwd"),
    "scenario.missing": _scenario_at("missing", "scenario path a missing file"),
}
TRACE_CASES = [(kind, n) for kind in TRACE_MUTATIONS for n in range(TRACE_ROUNDS)]


def claims(data: Any) -> Any:
    """What a trace claims: everything but what describes the search or where to look
    (``verdict.coverage``, ``tool``, ``scenario.path``: replay checks none of them, by design;
    see tests/test_replay_hardening.py), ``property.plans`` given its default ``own``."""
    out = copy.deepcopy(data)
    if not isinstance(out, dict):
        return out
    out.pop("tool", None)
    for key, sub in (("verdict", "coverage"), ("scenario", "path")):
        if isinstance(out.get(key), dict):
            out[key].pop(sub, None)
    if isinstance(out.get("property"), dict):
        out["property"].setdefault("plans", "own")
    return out


def documented_aliases(data: Any) -> Iterator[Any]:
    """``data``'s claims, and those of the genuine traces it is documented to be as well: an
    ``own`` trace relabelled ``every-optimal`` (``verify --plans every-optimal`` writes it), a
    recoverability trace restricted to its violating agent (``verify --property
    recoverability --agent``)."""
    base = claims(data)
    yield base
    prop = base.get("property") if isinstance(base, dict) else None
    if not isinstance(prop, dict):
        return
    variants: list[dict[str, Any]] = []
    if prop.get("plans") == "every-optimal":
        variants.append({"plans": "own"})
    violation = base.get("violation")
    agent = violation.get("agent") if isinstance(violation, dict) else None
    recoverability = prop.get("name") == "recoverability" and prop.get("until_sync")
    if recoverability and agent is not None and prop.get("agent") == agent:
        variants.append({"agent": None})
    for i in range(1, 2 ** len(variants)):
        alias = copy.deepcopy(base)
        for j, change in enumerate(variants):
            if i >> j & 1:
                alias["property"].update(change)
        yield alias


def parsed(raw: bytes) -> tuple[bool, Any]:
    """``raw`` as JSON the way a trace is read (UTF-8, BOM ignored, CR LF as LF)."""
    try:
        text = raw.decode("utf-8-sig").replace("\r\n", "\n").replace("\r", "\n")
        return True, json.loads(text)
    except (ValueError, RecursionError):
        return False, None


def judge_confirmed(genuine: Genuine, raw: bytes) -> list[str]:
    """Why a confirmed replay of ``raw`` is a false claim ([] if it is a genuine trace's)."""
    ok, value = parsed(raw)
    if not ok:
        return ["replay confirmed a file that is not JSON"]
    for alias in documented_aliases(value):
        if any(same_json(alias, claims(g)) for g in genuine.data.values()):
            return []
    nearest = min(
        genuine.data.values(),
        key=lambda g: len(json_differences(claims(g), claims(value), limit=50)),
    )
    diff = json_differences(claims(nearest), claims(value))
    return [f"replay confirmed a trace that differs from every genuine trace: {diff}"]


@pytest.fixture
def targets(tmp_path: Path) -> Targets:
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    directory = tmp_path / "scenario.d"
    directory.mkdir()
    return Targets(fifo, directory, tmp_path / "gone" / "scenario.yaml")


def trace_mutant(kind: str, n: int, raw: bytes, targets: Targets) -> Mutant:
    return TRACE_MUTATIONS[kind](derived_rng(SEED, "trace", kind, n), json.loads(raw), targets)


def pick_trace(genuine: Genuine, kind: str, n: int) -> str:
    rng = derived_rng(SEED, "trace-source", kind, n)
    return genuine.names[rng.randrange(len(genuine.names))]


def test_trace_mutants_are_deterministic(genuine: Genuine, targets: Targets) -> None:
    for kind, n in TRACE_CASES[:: max(1, len(TRACE_CASES) // 10)]:
        name = pick_trace(genuine, kind, n)
        first = trace_mutant(kind, n, genuine.raw[name], targets)
        assert first == trace_mutant(kind, n, genuine.raw[name], targets), kind
        assert first.raw != genuine.raw[name], kind


@slow
@pytest.mark.parametrize(("kind", "n"), TRACE_CASES, ids=[f"{k}-{n}" for k, n in TRACE_CASES])
def test_trace_mutant(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    genuine: Genuine,
    targets: Targets,
    kind: str,
    n: int,
) -> None:
    name = pick_trace(genuine, kind, n)
    mutant = trace_mutant(kind, n, genuine.raw[name], targets)
    path = tmp_path / f"{Path(name).stem}.{kind}.{n}.json"
    path.write_bytes(mutant.raw)
    failures: list[str] = []

    def judge(call: Call, codes: tuple[int, ...], extra: list[str] | None = None) -> None:
        found = [
            *problems_of(call, codes=codes, budget=CALL_BUDGET),
            *control_problems(call),
            *(extra or []),
        ]
        if found:
            failures.append("; ".join(found) + "\n" + call.summary())

    judge(run_cli(capsys, ["trace", "show", str(path)], hard_limit=3 * CALL_BUDGET), (0, 2))

    replay = run_cli(capsys, ["trace", "replay", str(path)], hard_limit=3 * CALL_BUDGET)
    verdict: list[str] = []
    if replay.code == 0:
        if ": confirmed (" not in replay.out:
            verdict.append("exit 0 without 'confirmed'")
        verdict += judge_confirmed(genuine, mutant.raw)
    elif mutant.expect_confirmed:
        verdict.append(
            f"a trace whose JSON value is the genuine one's is not confirmed (exit {replay.code})"
        )
    judge(replay, (0, 1, 2), verdict)

    html = tmp_path / "view.html"
    call = run_cli(
        capsys, ["trace", "render", str(path), "-o", str(html)], hard_limit=3 * CALL_BUDGET
    )
    extra = []
    if call.code == 0 and html.exists():
        page = html.read_text("utf-8", "replace")
        call.files["view.html"] = page
        extra = viewer_problems(page)[0]
    judge(call, (0, 2), extra)

    if HAS_DOT:
        svg = tmp_path / "plans.svg"
        call = run_cli(
            capsys, ["trace", "render", str(path), "-o", str(svg)], hard_limit=3 * CALL_BUDGET
        )
        extra = []
        if call.code == 0 and svg.exists():
            call.files["plans.svg"] = svg.read_text("utf-8", "replace")
            extra = svg_problems(call.files["plans.svg"])
        judge(call, (0, 2), extra)

    assert not failures, f"{name}, {kind}: {mutant.note}\n\n" + "\n\n".join(failures)


# =============================================================================================
# 2. Hostile names
# =============================================================================================
HOSTILE_NAMES = [
    '<a href="javascript:alert(1)">x</a>',
    "<img src=/etc/passwd>",
    '"]; x [label=<b>y</b>',
    "__DATA__",
    "/*__JS__*/",
    "__TITLE__",
    "/*__CSS__*/",
    "__DATA__ /*__JS__*/",
    "</script><script>alert(1)</script>",
    "[bold red]X[/]",
    "[/]",
    "]]><!-- &amp; \\\\",
]


def hostile_scenario(name: str) -> str:
    """A line mission with ``name`` as the mission's, a node's, a region's, the agent's and a
    site's name (the second node is ``name + "2"``). Its check is violated against its expect,
    so every report (SARIF too) has a result that names the agent."""
    q = json.dumps
    node, start = q(name), q(name + "2")
    return f"""\
format: syncguard/1
name: {q(name)}
horizon: 6
graph:
  nodes: {{{node}: [0, 0], n1: [1, 0], {start}: [2, 0], n3: [3, 0], n4: [4, 0]}}
  edges: [[{node}, n1], [n1, {start}], [{start}, n3], [n3, n4]]
  regions:
    {q(name)}: [{start}]
agents:
  {q(name)}: {{kind: uav, start: {start}}}
sync:
  {q(name)}: [{{at: {q(name)}}}]
tasks:
  - {{id: {q(name)}, at: [{node}]}}
  - {{id: east, at: [n4]}}
disturbances:
  envelope: {{agents: [{q(name)}], steps: [1, 3], radius: 1, energy_loss: 0, max_events: 1}}
check:
  - {{property: sync, agent: {q(name)}, expect: holds}}
"""


@dataclass(frozen=True)
class Hostile:
    name: str
    scenario: Path


@dataclass
class HostileSuite:
    """Every hostile scenario (``n{i}/h{i}.yaml``), verified together: one ``verify`` run per
    report format for all of them (a run starts worker processes: the costly part)."""

    root: Path
    cases: dict[str, Hostile]
    reports: dict[str, Call]

    def report(self, capsys: pytest.CaptureFixture[str], fmt: str) -> Call:
        if fmt not in self.reports:
            files = [str(c.scenario) for c in self.cases.values()]
            out = ["--out-dir", str(self.root / f"traces-{fmt}"), "--jobs", "1"]
            self.reports[fmt] = run_cli(capsys, ["verify", *files, *out, "--format", fmt])
        return self.reports[fmt]


@pytest.fixture(scope="module")
def hostile_suite(tmp_path_factory: pytest.TempPathFactory) -> HostileSuite:
    root = tmp_path_factory.mktemp("hostile")
    cases = {}
    for i, name in enumerate(HOSTILE_NAMES):
        (root / f"n{i}").mkdir()
        scenario = root / f"n{i}" / f"h{i:02d}.yaml"
        scenario.write_text(hostile_scenario(name), "utf-8")
        cases[name] = Hostile(name, scenario)
    return HostileSuite(root, cases, {})


def plain(text: str) -> str:
    """``text`` without its control characters and bidi overrides, raw or escaped (``\\xNN``,
    ``\\uNNNN``, a URI's ``%NN``): a file name as a report may show it."""
    text = re.sub(r"\\x[0-9a-fA-F]{2}|\\u[0-9a-fA-F]{4}", "", urllib.parse.unquote(text))
    return "".join(c for c in text if not (CONTROL.match(c) or BIDI.match(c)))


def file_part(fmt: str, report: str, file: str) -> tuple[list[str], list[str]]:
    """The problems of ``verify --format FMT``'s report (it must parse), and the strings of
    its part about ``file``: the file's lines, check entries, results or test suite."""

    name = plain(file)

    def about(text: str) -> bool:
        text = plain(text)
        return text == name or text.endswith("/" + name)

    if fmt == "text":
        return [], [line for line in report.splitlines() if name in plain(line)]
    if fmt in ("json", "sarif"):
        try:
            value = json.loads(report)
        except ValueError as exc:
            return [f"the {fmt} report is not JSON: {exc}"], []
        if fmt == "json":
            entries = [e for e in value if about(str(e.get("scenario")))]
            return [], [s for e in entries for s in strings_in(e)]
        problems = [] if value.get("version") == "2.1.0" else ["not a SARIF 2.1.0 log"]
        results = [
            r
            for run_ in value.get("runs", [])
            for r in run_.get("results", [])
            if any(about(s) for s in strings_in(r.get("locations", [])))
        ]
        return problems, [s for r in results for s in strings_in(r)]
    try:
        root = ET.fromstring(report)
    except ET.ParseError as exc:
        return [f"the junit report is not well-formed XML: {exc}"], []
    problems = [] if root.tag == "testsuites" else [f"the junit root is <{root.tag}>"]
    suites = [s for s in root.iter("testsuite") if about(s.get("file") or s.get("name") or "")]
    strings = [v for s in suites for e in s.iter() for v in (*e.attrib.values(), e.text or "")]
    return problems, strings


OUTPUTS = ["validate", "verify text", "verify json", "verify junit", "verify sarif", "trace show",
           "viewer html", "plans svg", "map svg"]  # fmt: skip
HOSTILE_CASES = [(n, o) for n in HOSTILE_NAMES for o in OUTPUTS]


def _ids(cases: list[tuple[str, str]]) -> list[str]:
    return [f"{HOSTILE_NAMES.index(n)}:{n[:24]}-{o}" for n, o in cases]


@slow
@pytest.mark.parametrize(("name", "output"), HOSTILE_CASES, ids=_ids(HOSTILE_CASES))
def test_hostile_name(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    hostile_suite: HostileSuite,
    name: str,
    output: str,
) -> None:
    """``name`` as the mission's, a node's, a region's, the agent's and a site's name: every
    output shows it as it is (text), holds it as data (JSON, XML) and never as markup."""
    case = hostile_suite.cases[name]
    text_report = hostile_suite.report(capsys, "text")
    traces = sorted((hostile_suite.root / "traces-text").glob(f"{case.scenario.stem}.*.json"))
    found: list[str] = []
    if output == "validate":
        call = run_cli(capsys, ["validate", str(case.scenario)])
        if f": ok ({name}: " not in call.out:
            found.append("the name is not printed as it is")
    elif output.startswith("verify"):
        fmt = output.split()[1]
        call = hostile_suite.report(capsys, fmt)
        problems, strings = file_part(fmt, call.out, case.scenario.name)
        found += problems
        if not problems and not any(name in s for s in strings):
            found.append(f"the {fmt} report's part about {case.scenario.name} lacks the name")
    else:
        assert len(traces) == 1, text_report.summary()
        trace = traces[0]
        if output == "trace show":
            call = run_cli(capsys, ["trace", "show", str(trace)])
            if name not in call.out:
                found.append("the name is not shown as it is")
        elif output == "viewer html":
            page = tmp_path / "view.html"
            call = run_cli(capsys, ["trace", "render", str(trace), "-o", str(page)])
            if call.code == 0:
                found += viewer_page_problems(page.read_text("utf-8"), name)
        else:
            if not HAS_DOT:
                pytest.skip("needs graphviz's dot")
            svg = tmp_path / "out.svg"
            args = (
                ["trace", "render", str(trace), "-o", str(svg)]
                if output == "plans svg"
                else ["render", str(case.scenario), "-o", str(svg)]
            )
            call = run_cli(capsys, args)
            if call.code == 0:
                text = svg.read_text("utf-8")
                found += svg_problems(text)
                drawn = svg_text(text)
                if not found and name not in drawn:
                    near = sorted({t for t in drawn.splitlines() if name[:3] in t})[:3]
                    found.append(f"the name is not drawn as text; drawn: {near}")
    expected = (0, 1) if output.startswith("verify") else (0,)
    text_out = output in ("validate", "verify text", "trace show")
    found = [
        *problems_of(call, codes=expected, budget=CALL_BUDGET),
        *control_problems(call, stdout=text_out),
        *found,
    ]
    assert not found, "; ".join(found) + "\n" + call.summary()


def viewer_page_problems(html: str, name: str) -> list[str]:
    found, data = viewer_problems(html)
    if data is not None and name not in set(strings_in(data)):
        found.append("the embedded data does not hold the name")
    if data is not None and data.get("scenario", {}).get("name") != name:
        found.append(f"scenario.name in the data is {data.get('scenario')!r}")
    title = re.search(r"<title>(.*?)</title>", html, re.S)
    if not title or name not in html_module.unescape(title.group(1)):
        found.append(f"the title is {title.group(1) if title else None!r}")
    return found


HOSTILE_FILE_NAMES = [
    "ctl-\x01\x1b[31m-\x7f.yaml",
    "<b>&amp;\"'.yaml",
    "]]>--.yaml",
    "__DATA__ \u202e.yaml",
]
FILE_FORMATS = ["text", "json", "junit", "sarif"]


@slow
@pytest.mark.parametrize("fmt", FILE_FORMATS)
def test_hostile_file_names(capsys: pytest.CaptureFixture[str], tmp_path: Path, fmt: str) -> None:
    """Scenario files whose names hold control characters, markup or a bidi override, verified
    together: every report format still parses and names each file, and the text report
    prints no raw control character."""
    paths = []
    for i, file_name in enumerate(HOSTILE_FILE_NAMES):
        (tmp_path / f"f{i}").mkdir()
        paths.append(tmp_path / f"f{i}" / file_name)
        paths[-1].write_text(hostile_scenario(f"file-{i}"), "utf-8")  # violated: in SARIF too
    out = ["--out-dir", str(tmp_path / "t"), "--jobs", "1", "--format", fmt]
    call = run_cli(capsys, ["verify", *map(str, paths), *out])
    found = [
        *problems_of(call, codes=(0, 1), budget=CALL_BUDGET),
        *control_problems(call, stdout=fmt == "text"),
    ]
    for path in paths:
        problems, strings = file_part(fmt, call.out, path.name)
        found += problems
        if not problems and fmt != "text" and not strings:
            found.append(f"nothing in the {fmt} report about {path.name!r}")
    assert not found, "; ".join(dict.fromkeys(found)) + "\n" + call.summary()


# =============================================================================================
# 3. Command-line arguments
# =============================================================================================
def _help(words: list[str]) -> str:
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(buffer):
        code = run([*words, "-h"])
    assert code == 0, buffer.getvalue()
    return buffer.getvalue()


OPTION_LINE = re.compile(r"^  (?:(-\w), )?(--[a-z][\w-]*)(?: ([A-Z][A-Z_:.]*))?", re.M)


@dataclass(frozen=True)
class Option:
    names: tuple[str, ...]
    metavar: str | None

    @property
    def long(self) -> str:
        return self.names[-1]


@cache
def options_of(command: tuple[str, ...]) -> tuple[Option, ...]:
    """Every option of ``syncguard COMMAND -h`` (its Options: section)."""
    text = _help(list(command))
    section = text.split("\nOptions:\n", 1)[1]
    return tuple(
        Option(tuple(n for n in (short, long) if n), metavar)
        for short, long, metavar in OPTION_LINE.findall(section)
    )


def _commands_of(text: str) -> list[str]:
    section = text.split("\nCommands:\n", 1)[1].split("\n\n", 1)[0]
    return re.findall(r"^  ([a-z]+)\s", section, re.M)


@cache
def all_commands() -> tuple[tuple[str, ...], ...]:
    """Every command of ``syncguard -h``, the groups' subcommands in their place."""
    out: list[tuple[str, ...]] = [()]
    for name in _commands_of(_help([])):
        text = _help([name])
        if "\nCommands:\n" in text:
            out += [(name, sub) for sub in _commands_of(text)]
        else:
            out.append((name,))
    return tuple(out)


NUMBERS = ["0", "-1", "1", "2", "nan", "inf", "-inf", "1e309", "99999999999999999999", "", "x",
           "0.5", "1e-9", "0x10", " 1", "-0"]  # fmt: skip
BOUNDED = [v for v in NUMBERS if v not in ("99999999999999999999",)]
"""For options that set the amount of work (--seeds, --jobs): a valid huge value would run
for ever, which is no finding."""
STEPS = ["2:4", ":", "::", "5:2", "-1", "-1:", ":-1", "x", "", "99999999999999999999",
         "99999999999999999999:", "1e309", "nan:", "0:0", " 1 : 2 ", "3"]  # fmt: skip
LEVELS = ["0", "0,0.5", "1", "2", "-0.1", "nan", "inf", "0,,1", "", ",", "0;1", "1e309",
          "0.5,0.5", "9" * 30, "0x1", "1e-320"]  # fmt: skip
AGENTS = ["U", "A", "A1", "A2", "G", "ZZ", "", "<b>", "[/]", "x" * 300]
UNKNOWN = ["--bogus", "-Z", "--jsonx", "--timeout=", "--=", "-", "--", "-h"]


@dataclass(frozen=True)
class Sandbox:
    """Paths for one argument case, all inside its temporary directory (the cwd of the run)."""

    root: Path
    fifo: Path
    directory: Path
    file: Path
    trace: Path

    def paths(self, genuine: Path) -> list[str]:
        return [
            str(genuine), str(genuine), "missing.yaml", str(self.directory), str(self.fifo),
            "/dev/zero", "", "/etc/passwd", str(self.trace), str(self.file),
        ]  # fmt: skip

    def outputs(self, suffix: str) -> list[str]:
        return [
            f"out{suffix}", "out.html", "out.svg", "out.dot", "out.png", "out.txt", "",
            "missing/out" + suffix, str(self.directory), str(self.fifo), "x" * 300 + suffix,
        ]  # fmt: skip


def values_for(command: tuple[str, ...], option: Option, box: Sandbox) -> list[str]:
    long = option.long
    if long in ("--jobs", "--seeds"):
        return BOUNDED
    if long in ("--timeout", "--seed", "--first-seed", "--random-disturbances"):
        return NUMBERS
    if long == "--steps":
        return STEPS
    if long == "--levels":
        return LEVELS
    if long == "--agent":
        return AGENTS
    if long == "--property":
        return ["plan", "theorem1", "sync", "satisfaction", "theorem2", "recoverability", "x", ""]
    if long == "--plans":
        return ["own", "every-optimal", "every-admissible", "", "x"]
    if long == "--format":
        return ["text", "json", "junit", "sarif", "xml", ""]
    if long == "--scheduler":
        return [""]  # a bad address hangs at exit: see test_a_bad_scheduler_address_exits_at_once
    if long in ("--cache", "--out-dir"):
        return ["cache", "", str(box.fifo), str(box.file), "missing/deeper", "x" * 300, "traces"]
    if long == "--scenario":
        return box.paths(E1)
    if long in ("--out", "--csv", "--png"):
        suffix = {"--csv": ".csv", "--png": ".png"}.get(
            long, ".json" if command == ("simulate",) else ".svg"
        )
        return box.outputs(suffix)
    return NUMBERS


@dataclass(frozen=True)
class CommandSpec:
    positional: list[Path]
    base: list[str]
    """Options first on every line (later ones win in click): a budget for the run."""


SPECS: dict[tuple[str, ...], CommandSpec] = {
    (): CommandSpec([], []),
    ("validate",): CommandSpec([E1, E3, FIG2, DESIGN], []),
    ("plan",): CommandSpec([E1, E3, E2, FIG2], ["--timeout", "2"]),
    ("simulate",): CommandSpec([E1, E3, FIG2], []),
    ("verify",): CommandSpec([E1, E2, E3], ["--timeout", "2", "--jobs", "1", "--no-cache"]),
    ("render",): CommandSpec([E1, FIG2], []),
    ("sweep",): CommandSpec([E1, FIG2], ["--seeds", "1", "--levels", "0,0.5", "--jobs", "1"]),
    ("estimate",): CommandSpec([GUST, FIG2_RANDOM], ["--runs", "20", "--jobs", "1", "--no-cache"]),
    ("schema",): CommandSpec([], []),
    ("cache", "info"): CommandSpec([], ["--cache", "cache"]),
    ("cache", "clear"): CommandSpec([], ["--cache", "cache"]),
    ("trace", "show"): CommandSpec([], []),
    ("trace", "replay"): CommandSpec([], []),
    ("trace", "render"): CommandSpec([], []),
}
"""The commands and what they run on; ``trace`` commands run on a genuine trace. No
case_studies/uav_ugv_road (its checks take minutes) and no fig2_demo for ``verify`` (11
checks: 22 s at --timeout 2)."""


def random_args(command: tuple[str, ...], index: int, box: Sandbox) -> list[str]:
    rng = derived_rng(SEED, "cli", *command, index)
    spec = SPECS[command]
    genuine = box.trace if command[:1] == ("trace",) else rng.choice(spec.positional or [E1])
    options = options_of(command)
    picks: list[str] = []
    for _ in range(rng.randint(0, 5)):
        roll = rng.random()
        if roll < 0.7 and options:
            option = rng.choice(options)
            name = rng.choice(option.names)
            if option.metavar is None:
                if option.long != "--help" or rng.random() < 0.2:
                    picks.append(name)
                continue
            value = rng.choice(values_for(command, option, box))
            if name.startswith("--") and rng.random() < 0.2:
                picks.append(f"{name}={value}")
            elif rng.random() < 0.1:
                picks.append(name)  # the value missing
            else:
                picks += [name, value]
        elif roll < 0.85:
            picks.append(rng.choice(UNKNOWN))
        else:
            picks.append(rng.choice(box.paths(genuine)))
    positional: list[str] = []
    if spec.positional or command[:1] == ("trace",):
        positional = [str(genuine) if rng.random() < 0.8 else rng.choice(box.paths(genuine))]
    elif rng.random() < 0.2:
        positional = ["extra"]
    if command == ():
        picks = [rng.choice(["--version", "bogus", "-h", "", "verify", "trace"]), *picks]
    at = rng.randint(0, len(picks))
    return [*command, *spec.base, *picks[:at], *positional, *picks[at:]]


@pytest.fixture
def sandbox(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, genuine: Genuine) -> Sandbox:
    """A working directory of its own (relative outputs, the default --out-dir, sweep.csv and
    the cache land there), with a FIFO, a directory, a file and a genuine trace."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SYNCGUARD_CACHE_DIR", str(tmp_path / "cache"))
    for var in ("SYNCGUARD_JOBS", "SYNCGUARD_SCHEDULER", "SYNCGUARD_SOLVER"):
        monkeypatch.delenv(var, raising=False)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    directory = tmp_path / "dir"
    directory.mkdir()
    file = tmp_path / "file.txt"
    file.write_text("not a scenario\n", "utf-8")
    trace = tmp_path / "e1.sync.trace.json"
    trace.write_bytes(genuine.raw["e1_line_depot.2.sync.trace.json"])
    return Sandbox(tmp_path, fifo, directory, file, trace)


def _cmd_id(command: tuple[str, ...]) -> str:
    return "-".join(command) or "syncguard"


CLI_CASES = [(c, i) for c in SPECS for i in range(CLI_CASES_PER_COMMAND)]


def test_the_argument_fuzz_covers_every_command_and_option() -> None:
    assert set(all_commands()) == set(SPECS)
    for command in SPECS:
        if command:
            assert any(o.long == "--help" for o in options_of(command)), command
    assert {o.long for o in options_of(("verify",))} >= {
        "--property", "--agent", "--plans", "--format", "--out-dir", "--timeout", "--jobs",
        "--scheduler", "--cache", "--no-cache",
    }  # fmt: skip


def is_fifo(path: str) -> bool:
    path = path.split("=", 1)[-1]
    try:
        return bool(path) and stat.S_ISFIFO(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


def _judge_args(
    capsys: pytest.CaptureFixture[str], args: list[str], budget: float = CLI_BUDGET
) -> None:
    """Run ``args`` in this process and judge it. A piece of /etc/passwd is no finding when
    the command line itself names it as a scenario: the located message quotes the start of
    the value that is not a scenario, as for any file the user gives (a trace that names it
    is another matter: part 1)."""
    # A FIFO given as an output is written into, never replaced (cli/common.py write_file),
    # and like `echo > fifo` that waits for a reader: the harness is the reader.
    fifos = {str(Path.cwd() / "fifo")} | {a.split("=", 1)[-1] for a in args if is_fifo(a)}
    with contextlib.ExitStack() as stack:
        for fifo in sorted(f for f in fifos if is_fifo(f)):
            stack.enter_context(FifoWatch(fifo))
        call = run_cli(capsys, args, hard_limit=budget + 5)
    reports = {"--json", "json", "junit", "sarif", "schema"}
    named = "/etc/passwd" in args or any(a.endswith("=/etc/passwd") for a in args)
    found = [
        *problems_of(call, codes=(0, 1, 2, 3), budget=budget, secret=not named),
        *control_problems(call, stdout=not reports & set(args)),
    ]
    for path in Path.cwd().rglob("*"):
        if path.name.endswith(".tmp"):
            found.append(f"a temporary file left behind: {path}")
    assert not found, "; ".join(found) + "\n" + call.summary()


@slow
@pytest.mark.parametrize(
    ("command", "index"), CLI_CASES, ids=[f"{_cmd_id(c)}-{i}" for c, i in CLI_CASES]
)
def test_random_arguments(
    capsys: pytest.CaptureFixture[str], sandbox: Sandbox, command: tuple[str, ...], index: int
) -> None:
    _judge_args(capsys, random_args(command, index, sandbox))


GRID_VALUES = ["nan", "inf", "-inf", "1e309", "-1", "0", "99999999999999999999"]
GRID: list[tuple[tuple[str, ...], str, list[str]]] = [
    (("plan",), "--timeout", [str(E3)]),
    (("verify",), "--timeout", [str(E3)]),
    (("verify",), "--jobs", [str(E3)]),
    (("simulate",), "--random-disturbances", [str(E1)]),
    (("simulate",), "--seed", [str(E1), "--random-disturbances", "0.5"]),
    (("sweep",), "--levels", [str(E1)]),
    (("sweep",), "--seeds", [str(E1)]),
    (("sweep",), "--first-seed", [str(E1)]),
    (("sweep",), "--jobs", [str(E1)]),
    (("estimate",), "--runs", [str(GUST)]),
    (("estimate",), "--width", [str(GUST)]),
    (("estimate",), "--at-least", [str(GUST)]),
    (("estimate",), "--confidence", [str(GUST)]),
    (("estimate",), "--seed", [str(GUST)]),
    (("trace", "show"), "--steps", ["TRACE"]),
]
GRID_CASES = [
    (c, o, rest, v)
    for c, o, rest in GRID
    for v in GRID_VALUES
    if not (o in ("--jobs", "--seeds") and v == "99999999999999999999")
]


@slow
@pytest.mark.parametrize(
    ("command", "option", "rest", "value"),
    GRID_CASES,
    ids=[f"{_cmd_id(c)}{o}={v}" for c, o, _, v in GRID_CASES],
)
def test_numeric_option(
    capsys: pytest.CaptureFixture[str],
    sandbox: Sandbox,
    command: tuple[str, ...],
    option: str,
    rest: list[str],
    value: str,
) -> None:
    rest = [str(sandbox.trace) if r == "TRACE" else r for r in rest]
    _judge_args(capsys, [*command, *SPECS[command].base, *rest, option, value])


OUTPUT_OPTIONS: list[tuple[tuple[str, ...], list[str], str, str]] = [
    (("simulate",), [str(E3)], "--out", ".json"),
    (("sweep",), [str(E1)], "--csv", ".csv"),
    (("sweep",), [str(E1)], "--png", ".png"),
    (("estimate",), [str(GUST)], "--csv", ".csv"),
    (("render",), [str(E1)], "-o", ".svg"),
    (("render",), [str(E1)], "-o", ".dot"),
    (("trace", "render"), ["TRACE"], "-o", ".html"),
    (("verify",), [str(E3)], "--out-dir", ""),
    (("cache", "info"), [], "--cache", ""),
    (("cache", "clear"), [], "--cache", ""),
]
OUTPUT_TARGETS = ["fifo", "directory", "long name", "empty", "missing directory", "dangling link"]
OUTPUT_CASES = [(*o, t) for o in OUTPUT_OPTIONS for t in OUTPUT_TARGETS]
OUTPUT_BUDGET = 5.0


@slow
@pytest.mark.parametrize(
    ("command", "rest", "option", "suffix", "target"),
    OUTPUT_CASES,
    ids=[f"{_cmd_id(c)}{o}{x}-{t.replace(' ', '-')}" for c, _, o, x, t in OUTPUT_CASES],
)
def test_output_path(
    capsys: pytest.CaptureFixture[str],
    sandbox: Sandbox,
    command: tuple[str, ...],
    rest: list[str],
    option: str,
    suffix: str,
    target: str,
) -> None:
    """Every option that names a file or directory to write, pointed at what cannot be
    written there: a located exit 2 (or a written file), at once, nothing left behind."""
    root = sandbox.root
    path = root / f"out{suffix}"
    if target == "fifo":
        os.mkfifo(path)
    elif target == "directory":
        path.mkdir()
    elif target == "long name":
        path = root / ("x" * 300 + suffix)
    elif target == "missing directory":
        path = root / "missing" / f"out{suffix}"
    elif target == "dangling link":
        path.symlink_to(root / "gone" / "target")
    value = "" if target == "empty" else str(path)
    rest = [str(sandbox.trace) if r == "TRACE" else r for r in rest]
    _judge_args(capsys, [*command, *SPECS[command].base, *rest, option, value], OUTPUT_BUDGET)


@slow
def test_a_bad_scheduler_address_exits_at_once(tmp_path: Path) -> None:
    """``--scheduler`` with an address Dask cannot parse: exit 2 with the message, at once (a
    process of its own: a client left to the interpreter's exit would hang the suite)."""
    start = time.monotonic()
    args = ["verify", str(E3), "--scheduler", "x", "--out-dir", str(tmp_path / "t")]
    try:
        done = subprocess.run(
            [sys.executable, "-m", "syncguard", *args],
            capture_output=True,
            text=True,
            timeout=8,
            check=False,
            env={**_clean_env(), "PYTHONUNBUFFERED": "1"},
            stdin=subprocess.DEVNULL,
        )
    except subprocess.TimeoutExpired as exc:
        err = (exc.stderr or b"").decode() if isinstance(exc.stderr, bytes) else exc.stderr or ""
        pytest.fail(f"still running after 8 s\n{err[-1500:]}")
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr, done.stderr[-1500:]
    assert time.monotonic() - start < 6


# =============================================================================================
# 4. Signals
# =============================================================================================
def _clean_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("SYNCGUARD_")}
    env["SYNCGUARD_NO_CACHE"] = "1"  # no plan cached by an earlier run; no write to the user's
    return env


SIGNAL_TARGETS: dict[str, list[str]] = {
    "verify-e1": ["verify", str(E1), "--jobs", "2", "--no-cache", "--out-dir", "OUT"],
    "verify-fig2": ["verify", str(FIG2), "--jobs", "2", "--no-cache", "--out-dir", "OUT"],
    "sweep": [
        "sweep",
        str(FIG2),
        *["--levels", "0,0.5", "--seeds", "4", "--jobs", "2", "--csv", "OUT/s.csv"],
    ],
    "simulate": [
        "simulate",
        str(FIG2),
        *["--random-disturbances", "0.5", "--seed", "3", "--out", "OUT/r.json"],
    ],
    "estimate": ["estimate", str(FIG2_RANDOM), "--jobs", "2", "--csv", "OUT/e.csv"],
}
NORMAL_EXIT = {"verify-e1": 0, "verify-fig2": 0, "sweep": 0, "simulate": 0, "estimate": 0}
SIGNALS = {"SIGINT": (signal.SIGINT, 130), "SIGTERM": (signal.SIGTERM, 143)}
SIGNAL_CASES = [(t, s, d) for t in SIGNAL_TARGETS for s in SIGNALS for d in range(SIGNAL_DELAYS)]


@slow
@pytest.mark.parametrize(
    ("target", "sig", "n"), SIGNAL_CASES, ids=[f"{t}-{s}-{d}" for t, s, d in SIGNAL_CASES]
)
def test_signal(tmp_path: Path, target: str, sig: str, n: int) -> None:
    """SIGINT goes to the process group (a terminal's Ctrl-C), SIGTERM to the command's
    process alone (``kill PID``, a CI runner's cancel)."""
    signum, expected = SIGNALS[sig]
    delay = round(derived_rng(SEED, "signal", target, sig, n).uniform(0.3, 3.0), 2)
    out = tmp_path / "out"
    out.mkdir()
    marker = f"fuzz-{uuid.uuid4().hex}"
    args = [a.replace("OUT", str(out)) for a in SIGNAL_TARGETS[target]]
    env = {**_clean_env(), "PYTHONUNBUFFERED": "1", "FUZZ_HARNESS_MARKER": marker}
    proc = subprocess.Popen(
        [sys.executable, "-m", "syncguard", *args],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
    )
    found: list[str] = []
    sent = False
    try:
        time.sleep(delay)
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                if signum == signal.SIGINT:
                    os.killpg(proc.pid, signum)
                else:
                    os.kill(proc.pid, signum)
                sent = True
        try:
            stdout, stderr = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            found.append(f"still running 30 s after {sig}")
            os.killpg(proc.pid, signal.SIGKILL)
            stdout, stderr = proc.communicate()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    err = stderr.decode("utf-8", "replace")
    code = proc.returncode
    interrupted = code == expected
    if code not in (expected, NORMAL_EXIT[target]):
        shown = f"killed by signal {-code}" if code < 0 else f"exit {code}"
        found.append(f"{shown}, not {expected} (or {NORMAL_EXIT[target]} if it ended first)")
    if "Traceback" in err:
        found.append("a traceback on standard error")
    if interrupted and signum == signal.SIGINT and err.strip().splitlines()[-1:] != ["interrupted"]:
        found.append("the last line of standard error is not 'interrupted'")
    deadline = time.monotonic() + 5
    while (left := processes_with_marker(marker)) and time.monotonic() < deadline:
        time.sleep(0.05)
    if left:
        found.append(f"processes left alive: {[(p, command_of(p)[:80]) for p in left]}")
        for pid in left:  # started by this test (they carry its marker)
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
    files = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    for path in files:
        if path.name.endswith(".tmp") or ".tmp" in path.suffixes:
            found.append(f"a temporary file left behind: {path}")
        elif path.suffix == ".json":
            try:
                json.loads((tmp_path / path).read_text("utf-8"))
            except ValueError:
                found.append(f"a half-written file: {path}")
    if (interrupted or code < 0) and target in ("sweep", "simulate") and files:
        found.append(f"files written by an interrupted {target}: {[str(f) for f in files]}")
    what = (
        f"{target} ({' '.join(args)}), {sig} after {delay} s ({'sent' if sent else 'ended first'})"
    )
    assert not found, (
        f"{what}: " + "; ".join(found) + f"\nexit {code}\n{err[-2000:]}\n{stdout[-500:]!r}"
    )
