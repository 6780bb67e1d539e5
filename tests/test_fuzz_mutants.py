"""A seeded mutation fuzzer of the scenario loader (issue 9).

Mutants of the bundled scenarios (case_studies/*/scenario*.yaml, tests/data/examples/*.yaml),
made at the YAML text level and at the data level, go through ``syncguard validate``
in-process. Every mutant must be answered with exit 0 or 2, never a traceback or an internal
error (exit 4), within a time budget. A few mutants that validate also go through ``plan``.

Deterministic: one fixed seed; each source file gets its own ``random.Random`` derived from
the seed and the file name, so adding a source does not change the others' mutants.
"""

from __future__ import annotations

import json
import random
import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import pytest
import yaml

from syncguard.cli.main import run
from syncguard.model import ScenarioError
from syncguard.scenario import load_scenario

ROOT = Path(__file__).parent.parent
SOURCES = sorted(
    [
        *(ROOT / "case_studies").glob("*/scenario*.yaml"),
        *(Path(__file__).parent / "data" / "examples").glob("*.yaml"),
    ]
)
SEED = 20240609
MUTANTS_PER_SOURCE = 45
BUDGET_SECONDS = 5.0
PLAN_MUTANTS = 10
PLAN_BUDGET_SECONDS = 30.0

Data = Any
LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
Mutation = Callable[[random.Random, str, Data], str]


@dataclass(frozen=True)
class Mutant:
    source: Path
    index: int
    kind: str
    text: str


# -- helpers ----------------------------------------------------------------------------------
def nesting_depth(rng: random.Random) -> int:
    """100+ levels: some under, most over Python's recursion limit, a few far over it."""
    return rng.choice(
        [rng.randint(100, 400), rng.randint(500, 3000), rng.randint(500, 3000), 20_000]
    )


def deep_list(rng: random.Random) -> str:
    levels = nesting_depth(rng)
    return "[" * levels + rng.choice(["", "0", "x"]) + "]" * levels


def deep_mapping(rng: random.Random) -> str:
    levels = nesting_depth(rng)
    return "{a: " * levels + "1" + "}" * levels


def deep_block(rng: random.Random, indent: int) -> str:
    levels = rng.randint(70, 700)
    lines = [" " * (indent + i) + f"k{i}:" for i in range(levels)]
    return "\n" + "\n".join(lines) + " 1"


WEIRD_SCALARS = [
    "-1",
    "-999999999999999999999",
    "0",
    "1e309",
    "-.inf",
    ".nan",
    "9" * 5000,
    "1" + ":00" * 2000,
    "0x" + "f" * 200,
    "!!int abc",
    "!!float x",
    "!!bool maybe",
    "!!binary aGVsbG8=",
    "!!python/object/apply:os.system ['true']",
    "2001-12-14t21:59:43.10-05:00",
    "~",
    "yes",
    "'3'",
    '"\\u0000"',
    '"\\ud800"',
    "é€😀\u200f\u0301",
    "x" * 100_000,
    "[]",
    "{}",
    "[1, [2, [3]]]",
    "{x: 1, y: [2]}",
    "*undefined",
    "&a [*a]",
    "|\n  block\n  text",
]

TEXT_JUNK = ["\t", "\x00", "\x01", "\x7f", "\ufeff", "\u2028", "😀", "{", "}", "[", "]", ":",
             ": :", "- ", "&a ", "*a ", "!!", "%YAML 1.1\n", "---\n", "...\n", "'", '"', "#",
             "? ", "\\", "\r", "<<: *a\n"]  # fmt: skip


def token_spans(text: str) -> list[tuple[int, int]]:
    """Spans of plain words and numbers (where a scalar likely stands)."""
    spans = []
    i = 0
    while i < len(text):
        if text[i].isalnum() or text[i] in "_-.,":
            j = i
            while j < len(text) and (text[j].isalnum() or text[j] in "_-."):
                j += 1
            if j > i:
                spans.append((i, j))
            i = j + 1
        else:
            i += 1
    return spans


def replace_token(rng: random.Random, text: str, new: str) -> str:
    spans = token_spans(text)
    if not spans:
        return text + new
    start, end = rng.choice(spans)
    return text[:start] + new + text[end:]


# -- text-level mutations ---------------------------------------------------------------------
def t_delete_line(rng: random.Random, text: str, data: Data) -> str:
    lines = text.splitlines(keepends=True)
    del lines[rng.randrange(len(lines))]
    return "".join(lines)


def t_duplicate_line(rng: random.Random, text: str, data: Data) -> str:
    lines = text.splitlines(keepends=True)
    i = rng.randrange(len(lines))
    lines.insert(i, lines[i])
    return "".join(lines)


def t_swap_lines(rng: random.Random, text: str, data: Data) -> str:
    lines = text.splitlines(keepends=True)
    i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
    lines[i], lines[j] = lines[j], lines[i]
    return "".join(lines)


def t_reindent(rng: random.Random, text: str, data: Data) -> str:
    lines = text.splitlines(keepends=True)
    i = rng.randrange(len(lines))
    lines[i] = " " * rng.choice([1, 3, 7]) + lines[i] if rng.random() < 0.5 else lines[i].lstrip()
    return "".join(lines)


def t_truncate(rng: random.Random, text: str, data: Data) -> str:
    return text[: rng.randrange(len(text))]


def t_insert_junk(rng: random.Random, text: str, data: Data) -> str:
    i = rng.randrange(len(text) + 1)
    return text[:i] + rng.choice(TEXT_JUNK) + text[i:]


def t_flip_char(rng: random.Random, text: str, data: Data) -> str:
    i = rng.randrange(len(text))
    return (
        text[:i]
        + chr(rng.choice([rng.randrange(32, 127), rng.randrange(0x80, 0x3000)]))
        + text[i + 1 :]
    )


def t_weird_scalar(rng: random.Random, text: str, data: Data) -> str:
    return replace_token(rng, text, rng.choice(WEIRD_SCALARS))


def t_deep_flow(rng: random.Random, text: str, data: Data) -> str:
    return replace_token(rng, text, rng.choice([deep_list, deep_mapping])(rng))


def t_deep_block(rng: random.Random, text: str, data: Data) -> str:
    lines = text.splitlines()
    keyed = [i for i, line in enumerate(lines) if line.rstrip().endswith(":") or ": " in line]
    if not keyed:
        return text + "\nextra:" + deep_block(rng, 0) + "\n"
    i = rng.choice(keyed)
    line = lines[i]
    head = line[: line.index(":") + 1]
    lines[i] = head + deep_block(rng, len(line) - len(line.lstrip()) + 2)
    return "\n".join(lines) + "\n"


def t_long_string(rng: random.Random, text: str, data: Data) -> str:
    return replace_token(rng, text, "'" + rng.choice("ab😀") * rng.randint(10_000, 200_000) + "'")


def t_alias_bomb(rng: random.Random, text: str, data: Data) -> str:
    lines = ["b0: &b0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, rng.randint(4, 9)):
        lines.append(f"b{i}: &b{i} [{', '.join([f'*b{i - 1}'] * 10)}]")
    return text + "\n".join(lines) + "\n"


def t_many_nodes(rng: random.Random, text: str, data: Data) -> str:
    n = rng.randint(1000, 20_000)
    return text + "extra: [" + ", ".join(f"v{i}" for i in range(n)) + "]\n"


TEXT_MUTATIONS: dict[str, Mutation] = {
    "delete line": t_delete_line,
    "duplicate line": t_duplicate_line,
    "swap lines": t_swap_lines,
    "reindent": t_reindent,
    "truncate": t_truncate,
    "insert junk": t_insert_junk,
    "flip char": t_flip_char,
    "weird scalar": t_weird_scalar,
    "deep flow value": t_deep_flow,
    "deep block value": t_deep_block,
    "long string": t_long_string,
    "alias bomb": t_alias_bomb,
    "many values": t_many_nodes,
}


# -- data-level mutations ---------------------------------------------------------------------
DEEP = "__DEEP__"


def paths(value: Data, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [path]
    if isinstance(value, dict):
        for k, v in value.items():
            out.extend(paths(v, (*path, k)))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out.extend(paths(v, (*path, i)))
    return out


def get(value: Data, path: tuple[Any, ...]) -> Data:
    for elem in path:
        value = value[elem]
    return value


def put(value: Data, path: tuple[Any, ...], new: Data) -> Data:
    if not path:
        return new
    get(value, path[:-1])[path[-1]] = new
    return value


def dump(rng: random.Random, data: Data, deep: str | None = None) -> str:
    """JSON is YAML: flow style, any nesting; sometimes block style through PyYAML."""
    if deep is None and rng.random() < 0.5:
        try:
            return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
        except (yaml.YAMLError, RecursionError, ValueError):
            pass
    text = json.dumps(data, ensure_ascii=rng.random() < 0.5, indent=rng.choice([None, 1, 2]))
    return text.replace(json.dumps(DEEP), deep) if deep is not None else text


def d_delete_key(rng: random.Random, text: str, data: Data) -> str:
    mapped = [p for p in paths(data) if p and isinstance(get(data, p[:-1]), dict)]
    p = rng.choice(mapped)
    del get(data, p[:-1])[p[-1]]
    return dump(rng, data)


def d_rename_key(rng: random.Random, text: str, data: Data) -> str:
    mapped = [p for p in paths(data) if p and isinstance(get(data, p[:-1]), dict)]
    p = rng.choice(mapped)
    parent = get(data, p[:-1])
    key = str(p[-1])
    new = rng.choice([key[:-1], key + "s", key.upper(), key[::-1], "0", "on", "x" * 300])
    parent[new or "k"] = parent.pop(p[-1])
    return dump(rng, data)


def d_deep_value(rng: random.Random, text: str, data: Data) -> str:
    p = rng.choice([p for p in paths(data) if p])
    put(data, p, DEEP)
    return dump(rng, data, rng.choice([deep_list, deep_mapping])(rng))


def d_wrong_type(rng: random.Random, text: str, data: Data) -> str:
    p = rng.choice([p for p in paths(data) if p])
    old = get(data, p)
    choices: list[Data] = [None, True, 0, -1, 1.5, "text", [], {}, [old], {"x": old}, "", "ünï"]
    put(data, p, rng.choice(choices))
    return dump(rng, data)


def d_huge_number(rng: random.Random, text: str, data: Data) -> str:
    numeric = [p for p in paths(data) if p and isinstance(get(data, p), int | float)]
    p = rng.choice(numeric or [p for p in paths(data) if p])
    big = rng.choice([10**18, 10**50, -(10**30), 2**63, -(2**63) - 1, 1e308, -1, -1000])
    put(data, p, big)
    return dump(rng, data)


def d_unicode(rng: random.Random, text: str, data: Data) -> str:
    strings = [p for p in paths(data) if p and isinstance(get(data, p), str)]
    p = rng.choice(strings or [p for p in paths(data) if p])
    put(data, p, rng.choice(["Ω", "😀😀", "e\u0301", "\u202ertl", "\x00", "a\u2028b", "名字"]))
    return dump(rng, data)


def d_grow_list(rng: random.Random, text: str, data: Data) -> str:
    lists = [p for p in paths(data) if isinstance(get(data, p), list) and get(data, p)]
    if not lists:
        return dump(rng, data)
    p = rng.choice(lists)
    items = get(data, p)
    put(data, p, items * rng.randint(50, 2000))
    return dump(rng, data)


def d_unknown_names(rng: random.Random, text: str, data: Data) -> str:
    strings = [p for p in paths(data) if p and isinstance(get(data, p), str)]
    for p in rng.sample(strings, min(len(strings), rng.randint(1, 10))):
        old = get(data, p)
        put(data, p, old[:-1] + rng.choice("Oo0lI1") if old else "?")
    return dump(rng, data)


DATA_MUTATIONS: dict[str, Mutation] = {
    "delete key": d_delete_key,
    "rename key": d_rename_key,
    "deep nested value": d_deep_value,
    "wrong type": d_wrong_type,
    "huge or negative number": d_huge_number,
    "unicode value": d_unicode,
    "long list": d_grow_list,
    "unknown names": d_unknown_names,
}


@cache
def mutants(source: Path) -> tuple[Mutant, ...]:
    """The mutants of one source file (the same ones on every run)."""
    text = source.read_text(encoding="utf-8")
    rng = random.Random(SEED ^ zlib.crc32(source.name.encode()))
    kinds = sorted(TEXT_MUTATIONS) + sorted(DATA_MUTATIONS)
    out = []
    for index in range(MUTANTS_PER_SOURCE):
        kind = kinds[index % len(kinds)] if index < len(kinds) else rng.choice(kinds)
        data = yaml.load(text, Loader=LOADER)
        mutate = TEXT_MUTATIONS.get(kind) or DATA_MUTATIONS[kind]
        # Up to two further mutations now and then: combinations find more.
        mutated = mutate(rng, text, data)
        for _ in range(rng.choice([0, 0, 0, 1, 2])):
            extra = rng.choice(sorted(TEXT_MUTATIONS))
            mutated = TEXT_MUTATIONS[extra](rng, mutated, None) if mutated else mutated
        out.append(Mutant(source, index, kind, mutated))
    return tuple(out)


def write(tmp_path: Path, mutant: Mutant) -> Path:
    path = tmp_path / f"{mutant.source.parent.name}-{mutant.source.stem}-{mutant.index:03d}.yaml"
    path.write_text(mutant.text, encoding="utf-8", errors="surrogatepass")
    return path


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, float]:
    start = time.monotonic()
    code = run(list(args))
    elapsed = time.monotonic() - start
    captured = capsys.readouterr()
    return code, captured.out + captured.err, elapsed


def test_sources_and_mutants_are_deterministic() -> None:
    assert len(SOURCES) >= 7
    first = [m.text for m in mutants(SOURCES[0])]
    assert first == [m.text for m in mutants.__wrapped__(SOURCES[0])]  # made afresh
    kinds = {m.kind for s in SOURCES for m in mutants(s)}
    assert kinds == set(TEXT_MUTATIONS) | set(DATA_MUTATIONS)


@pytest.mark.parametrize("source", SOURCES, ids=[f"{p.parent.name}/{p.name}" for p in SOURCES])
def test_validate_mutants(capsys: pytest.CaptureFixture[str], tmp_path: Path, source: Path) -> None:
    failures = []
    for mutant in mutants(source):
        path = write(tmp_path, mutant)
        code, output, elapsed = run_cli(capsys, "validate", str(path))
        what = f"{path.name} ({mutant.kind})"
        if code not in (0, 2):
            failures.append(f"{what}: exit {code}\n{output[-2000:]}")
        elif "Traceback" in output or "internal error" in output:
            failures.append(f"{what}: traceback\n{output[-2000:]}")
        elif elapsed > BUDGET_SECONDS:
            failures.append(f"{what}: took {elapsed:.1f} s (budget {BUDGET_SECONDS} s)")
        elif code == 2 and not any(line.startswith(str(path)) for line in output.splitlines()):
            failures.append(f"{what}: exit 2 without a located problem\n{output[-2000:]}")
    assert not failures, "\n\n".join(failures)


def _plannable(path: Path) -> bool:
    """Valid, and small enough that planning is quick (the fuzzer tests reading, not solving)."""
    try:
        mission = load_scenario(path).mission
    except ScenarioError:
        return False
    return mission.horizon <= 10 and len(mission.graph.nodes) <= 30 and len(mission.agents) <= 3


def test_plan_mutants_that_validate(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    small = [s for s in SOURCES if "uav_ugv_road" not in str(s)]  # its plan takes minutes
    chosen: list[tuple[Mutant, Path]] = []
    for source in small:
        for mutant in mutants(source):
            path = write(tmp_path, mutant)
            if mutant.text != source.read_text(encoding="utf-8") and _plannable(path):
                chosen.append((mutant, path))
    rng = random.Random(SEED)
    picked = rng.sample(chosen, min(PLAN_MUTANTS, len(chosen)))
    assert len(picked) == PLAN_MUTANTS
    for mutant, path in picked:
        code, output, elapsed = run_cli(capsys, "plan", str(path))
        what = f"{path.name} ({mutant.kind})"
        assert code in (0, 1, 2), f"{what}: exit {code}\n{output[-2000:]}"
        assert "Traceback" not in output, f"{what}\n{output[-2000:]}"
        assert elapsed < PLAN_BUDGET_SECONDS, f"{what}: took {elapsed:.1f} s"
