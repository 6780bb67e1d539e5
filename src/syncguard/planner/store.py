"""A persistent, content-addressed store of 𝒪's final answers, shared by checks, files, worker
processes and runs.

𝒪 is a function of its planning problem (and seed): the answer to a problem asked yesterday,
in another file or in another worker is the answer to the same problem today, as long as the
code that computes it and the solver are the same. An entry's name is the SHA-256 of

- the problem in a canonical form (:func:`problem_text`: every field the planner reads, with
  sets and maps sorted, so the text does not depend on hashing or insertion order; not the
  scenario's name, coordinates, disturbance envelope or schedule, which no planning call
  reads — so files that differ only there share their answers),
- the seed and whether the canonical tie-break is asked,
- the *planner's version*: syncguard's version and a digest of the source of every module
  the answer depends on (``model``, ``encodings``, ``planner``), so a change of the code is a
  new key and never a stale answer,
- the solver's back end and version (z3's, or python-sat's for CaDiCaL).

Only final answers are stored (an optimal plan, or infeasibility), as in the per-process cache.
An entry is never trusted blindly: it must parse, carry its own key, the store's format and a
checksum of its content, and a stored plan must pass the model's checks for the problem
(:func:`~syncguard.model.constraints.check_solution`) with the stored objective value. An entry
that fails is ignored with a warning on stderr (and replaced once the answer is computed).

Writers never leave a partial file: an entry is written to a temporary file in its directory
and renamed over its name (atomic on POSIX), so concurrent writers of one entry are harmless
(they write the same answer). The store is bounded: past :data:`DEFAULT_MAX_BYTES` the least
recently used entries are removed. A store that cannot be written (read-only, full disk) warns
once and goes on without persisting.

The store is off unless configured: :func:`configure` in this process, or the environment
variables :data:`DIR_ENV` (a directory) and :data:`OFF_ENV` (any non-empty value: off), which
worker processes started afterwards inherit. The command line turns it on by default
(``--cache DIR``, ``--no-cache``; ``syncguard cache info|clear``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import os
import sys
import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from syncguard.encodings import pysat_version, z3_version
from syncguard.model import AgentState, InRange, JointPlan, Mission, PlanError, Relay
from syncguard.model.constraints import PlanningProblem, check_solution, objective_value
from syncguard.planner.oracle import Infeasible, Solution, SolveStats, solver_backend

FORMAT = "syncguard-planner-cache/1"
"""The format of an entry; the directory of the entries is named after it."""

DIR_ENV = "SYNCGUARD_CACHE_DIR"
"""Environment variable: the cache directory (the store lives in a subdirectory of it)."""

OFF_ENV = "SYNCGUARD_NO_CACHE"
"""Environment variable: any non-empty value turns the store off."""

DEFAULT_MAX_BYTES = 512 * 1024 * 1024
"""The store's size bound (bytes of entries); the least recently used go first past it."""

_PRUNE_EVERY = 256  # writes between two checks of the size bound (a directory scan)
_NO_STATS = SolveStats(0.0, 0.0, 0)  # an answer read from the store cost no solving now

Answer = Solution | Infeasible


def default_directory() -> Path:
    """The user's cache directory for syncguard: ``$XDG_CACHE_HOME/syncguard``, else
    ``~/.cache/syncguard``."""
    base = os.environ.get("XDG_CACHE_HOME")
    root = Path(base) if base else Path.home() / ".cache"
    return root / "syncguard"


@functools.cache
def planner_version() -> str:
    """syncguard's version and a digest of the source of the modules 𝒪's answers depend on."""
    from syncguard import __version__  # the package's own attribute

    digest = hashlib.sha256()
    package = Path(__file__).resolve().parent.parent
    for layer in ("model", "encodings", "planner"):
        for path in sorted((package / layer).glob("*.py")):
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
    return f"{__version__}+{digest.hexdigest()[:16]}"


# -- the canonical form of a problem ----------------------------------------------------------


def _canon(value: object) -> Any:
    """A JSON-able form of a model value that does not depend on set or dict order."""
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, Mission):
        return _mission(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {
            f.name: _canon(getattr(value, f.name)) for f in dataclasses.fields(value) if f.init
        }
        return {"_": type(value).__name__, **fields}
    if isinstance(value, Mapping):
        items = [[_canon(k), _canon(v)] for k, v in value.items()]
        return sorted(items, key=_sort_key)
    if isinstance(value, frozenset | set):
        return {"set": sorted((_canon(v) for v in value), key=_sort_key)}
    if isinstance(value, tuple | list):
        return [_canon(v) for v in value]
    raise TypeError(f"no canonical form for {type(value).__name__}")


def _sort_key(value: object) -> str:
    return json.dumps(value, sort_keys=True, ensure_ascii=False)


@functools.lru_cache(maxsize=64)
def _mission(mission: Mission) -> Any:
    """What the planner reads of a mission (cached per mission object: missions are
    immutable and compared by identity)."""
    g = mission.graph
    graph: dict[str, Any] = {
        "nodes": list(g.nodes),
        "edges": [list(e) for e in g.edges],
        "regions": _canon(g.regions),
    }
    if any(
        isinstance(c, InRange | Relay) and c.metres is not None
        for r in mission.sync.values()
        for c in r
    ):
        # a range link or relay in metres reads the coordinates (otherwise they only draw
        # the map)
        graph["coords"] = [[n, [repr(float(x)) for x in g.coords[n]]] for n in g.nodes]
    return {
        "_": "Mission",
        "horizon": mission.horizon,
        "graph": graph,
        "agents": _canon(mission.agents),
        "sync": _canon(mission.sync),
        "tasks": _canon(mission.tasks),
        "task_updates": _canon(mission.task_updates),
        "planner": _canon(mission.planner),
    }


def problem_text(problem: PlanningProblem) -> str:
    """The canonical text of ``problem``: equal problems of equal missions give equal texts."""
    return json.dumps(_canon(problem), sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def solver_version() -> str:
    """The back end that answers (``$SYNCGUARD_SOLVER``) and its version: plans are the same
    on every back end, but an infeasible problem's explanation may name another core."""
    backend = solver_backend()
    return f"z3 {z3_version()}" if backend == "z3" else f"{backend} pysat {pysat_version()}"


def entry_key(problem: PlanningProblem, *, seed: int, canonical: bool) -> str:
    """The name of ``problem``'s entry (hex SHA-256)."""
    head = json.dumps(
        [FORMAT, planner_version(), solver_version(), seed, canonical], separators=(",", ":")
    )
    return hashlib.sha256(f"{head}\n{problem_text(problem)}".encode()).hexdigest()


# -- entries ----------------------------------------------------------------------------------


def _encode(answer: Answer) -> dict[str, Any]:
    if isinstance(answer, Infeasible):
        return {"kind": "infeasible", "conflict": list(answer.conflict)}
    plan = answer.plan
    return {
        "kind": "solution",
        "objective": answer.objective,
        "value": answer.value,
        "start": plan.start,
        "agents": list(plan.agents),
        "states": [[[s.node, s.energy] for s in part.states] for part in plan.plans],
    }


def _checksum(result: dict[str, Any]) -> str:
    return hashlib.sha256(_sort_key(result).encode()).hexdigest()


def _decode(problem: PlanningProblem, result: dict[str, Any]) -> Answer:
    """The answer an entry's result stands for, checked against ``problem``.

    Raises
    ------
    ValueError
        If the result is malformed or its plan does not answer the problem as stored.
    """
    kind = result.get("kind")
    if kind == "infeasible":
        conflict = result["conflict"]
        if not isinstance(conflict, list) or not all(isinstance(c, str) for c in conflict):
            raise ValueError("malformed conflict")
        return Infeasible(tuple(conflict), _NO_STATS)
    if kind != "solution":
        raise ValueError(f"unknown kind {kind!r}")
    agents = tuple(result["agents"])
    if agents != problem.mission.agent_names:
        raise ValueError("the plan's agents are not the mission's")
    states = [
        tuple(AgentState(str(node), None if e is None else int(e)) for node, e in part)
        for part in result["states"]
    ]
    if len(states) != len(agents) or not states:
        raise ValueError("malformed plan")
    steps = [tuple(part[t] for part in states) for t in range(len(states[0]))]
    plan = JointPlan.from_states(int(result["start"]), agents, steps)
    check_solution(problem, plan)  # raises PlanError: a plan that does not answer the problem
    value = objective_value(problem, plan)
    if result["objective"] != problem.objective or value != result["value"]:
        raise ValueError("the stored objective value is not the plan's")
    return Solution(plan, problem.objective, value, True, _NO_STATS)


@dataclass(frozen=True)
class StoreInfo:
    """What ``syncguard cache info`` shows."""

    directory: Path
    entries: int
    bytes: int
    max_bytes: int


class PlanStore:
    """The entries under ``directory / FORMAT-dir``: one JSON file per answer.

    Parameters
    ----------
    directory
        The cache directory; the store uses (and ``clear`` removes) only its own
        subdirectory of it.
    max_bytes
        The size bound.
    """

    def __init__(self, directory: Path, *, max_bytes: int = DEFAULT_MAX_BYTES) -> None:
        self.directory = Path(directory)
        self.root = self.directory / FORMAT.replace("/", "-")
        self.max_bytes = max_bytes
        self._writes = 0
        self._writable = True
        self._warned: set[str] = set()

    def _path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.json"

    def _warn(self, what: str, reason: str) -> None:
        if what in self._warned:
            return
        self._warned.add(what)
        print(f"syncguard: warning: planner cache: {what}: {reason}", file=sys.stderr)

    def get(self, problem: PlanningProblem, *, seed: int, canonical: bool) -> Answer | None:
        """The stored answer to ``problem``, or ``None`` (absent, or ignored with a warning:
        unreadable, foreign, corrupt, or not an answer to the problem)."""
        key = entry_key(problem, seed=seed, canonical=canonical)
        path = self._path(key)
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            return None
        except OSError as exc:
            self._warn(str(path), f"cannot be read ({exc.strerror or exc}); ignored")
            return None
        try:
            entry = json.loads(data)
            if not isinstance(entry, dict) or entry.get("format") != FORMAT:
                raise ValueError("not an entry of this format")
            if entry.get("key") != key:
                raise ValueError("it is the entry of another problem")
            result = entry["result"]
            if not isinstance(result, dict) or entry.get("checksum") != _checksum(result):
                raise ValueError("its checksum does not match")
            answer = _decode(problem, result)
        except (ValueError, KeyError, TypeError, IndexError, PlanError) as exc:
            self._warn(str(path), f"ignored ({exc})")
            return None
        with contextlib.suppress(OSError):
            os.utime(path)  # recently used: pruned last
        return answer

    def put(self, problem: PlanningProblem, answer: Answer, *, seed: int, canonical: bool) -> None:
        """Store ``answer`` (a final one: an optimal plan or infeasibility) for ``problem``."""
        if not self._writable:
            return
        if isinstance(answer, Solution) and not answer.optimal:
            raise ValueError("only final answers are stored")
        key = entry_key(problem, seed=seed, canonical=canonical)
        result = _encode(answer)
        entry = {"format": FORMAT, "key": key, "checksum": _checksum(result), "result": result}
        path = self._path(key)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
            try:
                with os.fdopen(fd, "w", encoding="utf-8") as out:
                    json.dump(entry, out, separators=(",", ":"))
                os.replace(tmp, path)
            except BaseException:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
                raise
        except OSError as exc:
            self._writable = False
            self._warn(str(self.root), f"cannot be written ({exc.strerror or exc}); not persisting")
            return
        self._writes += 1
        if self._writes % _PRUNE_EVERY == 1:
            self.prune()

    def _entries(self) -> Iterator[tuple[Path, os.stat_result]]:
        if not self.root.is_dir():
            return
        for sub in self.root.iterdir():
            if not sub.is_dir():
                continue
            for path in sub.glob("*.json"):
                with contextlib.suppress(OSError):
                    yield path, path.stat()

    def prune(self) -> int:
        """Remove the least recently used entries until the store is within its bound;
        returns how many were removed."""
        entries = sorted(self._entries(), key=lambda e: (e[1].st_mtime, e[0].name))
        total = sum(st.st_size for _, st in entries)
        removed = 0
        for path, st in entries:
            if total <= self.max_bytes:
                break
            with contextlib.suppress(OSError):
                path.unlink()
                removed += 1
            total -= st.st_size
        return removed

    def info(self) -> StoreInfo:
        """How many entries, how many bytes."""
        sizes = [st.st_size for _, st in self._entries()]
        return StoreInfo(self.directory, len(sizes), sum(sizes), self.max_bytes)

    def clear(self) -> int:
        """Remove every entry (and the store's own subdirectory); returns how many entries."""
        count = 0
        if not self.root.is_dir():
            return 0
        for sub in self.root.iterdir():
            if sub.is_dir():
                for path in sub.iterdir():
                    if path.suffix == ".json":
                        count += not path.name.startswith(".tmp-")
                        path.unlink()
                with contextlib.suppress(OSError):
                    sub.rmdir()
        with contextlib.suppress(OSError):
            self.root.rmdir()
        return count


# -- the process's store ----------------------------------------------------------------------

_ACTIVE: list[PlanStore | None] = []  # empty: not resolved yet (read the environment once)


def active() -> PlanStore | None:
    """The store this process uses (``None``: off). Resolved from the environment on first
    use unless :func:`configure` set it."""
    if not _ACTIVE:
        directory = os.environ.get(DIR_ENV)
        off = os.environ.get(OFF_ENV)
        _ACTIVE.append(PlanStore(Path(directory)) if directory and not off else None)
    return _ACTIVE[0]


def configure(directory: Path | None) -> None:
    """Use the store in ``directory`` in this process (``None``: no store), and in the
    worker processes it starts afterwards (through :data:`DIR_ENV` / :data:`OFF_ENV`)."""
    _ACTIVE[:] = [None if directory is None else PlanStore(Path(directory))]
    if directory is None:
        os.environ.pop(DIR_ENV, None)
        os.environ[OFF_ENV] = "1"
    else:
        os.environ[DIR_ENV] = str(directory)
        os.environ.pop(OFF_ENV, None)


@contextlib.contextmanager
def using(directory: Path | None) -> Iterator[PlanStore | None]:
    """:func:`configure` for the time of a ``with`` block; the previous configuration (and
    environment) is restored after it."""
    saved_env = {name: os.environ.get(name) for name in (DIR_ENV, OFF_ENV)}
    saved = list(_ACTIVE)
    configure(directory)
    try:
        yield _ACTIVE[0]
    finally:
        _ACTIVE[:] = saved
        for name, value in saved_env.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


__all__ = [
    "DEFAULT_MAX_BYTES",
    "DIR_ENV",
    "FORMAT",
    "OFF_ENV",
    "PlanStore",
    "StoreInfo",
    "active",
    "configure",
    "default_directory",
    "entry_key",
    "planner_version",
    "problem_text",
    "solver_version",
    "using",
]
