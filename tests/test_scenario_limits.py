"""Issue 9: nesting depth and file size limits, speed on big files, nearest-name suggestions.

See the "Limits" section of docs/scenario-format.md.
"""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from syncguard.cli.main import run
from syncguard.model import ScenarioError
from syncguard.scenario import load_scenario, parse_scenario
from syncguard.scenario.loader import MAX_FILE_BYTES, MAX_PROBLEMS
from syncguard.scenario.suggest import Suggester, edit_distance, nearest
from syncguard.scenario.yaml_nodes import MAX_DEPTH, MAX_NODES, compose_located

EXAMPLES = Path(__file__).parent / "data" / "examples"
E3 = (EXAMPLES / "e3_no_energy.yaml").read_text(encoding="utf-8")
LOADERS: list[type[Any]] = [yaml.SafeLoader]
if getattr(yaml, "__with_libyaml__", False):
    LOADERS.insert(0, yaml.CSafeLoader)
LOADER_IDS = [cls.__name__ for cls in LOADERS]

HEAD = "format: syncguard/1\nname: deep\nhorizon: 2\n"
GRID = HEAD + "graph: {grid: {width: 6, height: 3}}\n"


def validate(capsys: pytest.CaptureFixture[str], path: Path) -> tuple[int, str, str]:
    code = run(["validate", str(path)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def problems(text: str, name: str = "s.yaml") -> list[str]:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, name)
    return [str(p) for p in info.value.problems]


def flow_list(depth: int) -> str:
    return "[" * depth + "]" * depth


def flow_mapping(depth: int) -> str:
    return "{a: " * depth + "1" + "}" * depth


def block_list(depth: int, indent: int) -> str:
    return "\n" + "".join(" " * (indent + 2 * i) + "-\n" for i in range(depth))


def block_mapping(depth: int, indent: int) -> str:
    return "\n" + "".join(" " * (indent + 2 * i) + f"k{i}:\n" for i in range(depth))


# -- nesting depth ----------------------------------------------------------------------------
DEPTH_MESSAGE = f"nesting deeper than {MAX_DEPTH} levels"
DEEP_CASES = {
    "flow list": lambda d: "tasks: [{id: s, at: [" + flow_list(d) + "]}]\n",
    "flow mapping": lambda d: "agents: {U: {kind: " + flow_mapping(d) + ", start: '0,0'}}\n",
    "block list": lambda d: "tasks:" + block_list(d, 2),
    "block mapping": lambda d: "graph:" + block_mapping(d, 2),
    "mapping key": lambda d: "? " + flow_list(d) + "\n: 1\n",
}


@pytest.mark.parametrize("loader", LOADERS, ids=LOADER_IDS)
@pytest.mark.parametrize("case", sorted(DEEP_CASES))
def test_nesting_deeper_than_the_limit_is_located(case: str, loader: type[Any]) -> None:
    text = HEAD + DEEP_CASES[case](200)
    doc, found = compose_located(text, "deep.yaml", loader=loader)
    assert doc is None
    deep = [p for p in found if p.message == DEPTH_MESSAGE]
    assert len(deep) == 1, found
    assert deep[0].line >= 4 and deep[0].column >= 1


@pytest.mark.parametrize("loader", LOADERS, ids=LOADER_IDS)
@pytest.mark.parametrize(
    "make",
    [flow_list, flow_mapping, lambda d: block_list(d, 2)],
    ids=["flow list", "flow mapping", "block list"],
)
def test_the_limit_is_exact(make: Any, loader: type[Any]) -> None:
    # The top-level mapping is level 1, so its value may nest MAX_DEPTH - 1 levels.
    ok = compose_located(HEAD + "x: " + make(MAX_DEPTH - 1) + "\n", "f.yaml", loader=loader)
    assert ok[0] is not None
    assert not [p for p in ok[1] if "nesting" in p.message]
    deep = compose_located(HEAD + "x: " + make(MAX_DEPTH) + "\n", "f.yaml", loader=loader)
    assert deep[0] is None
    assert [p.message for p in deep[1]] == [DEPTH_MESSAGE]


def test_deep_list_where_a_node_belongs_cli(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text(E3.replace("start: a", "start: " + flow_list(1000)), encoding="utf-8")
    code, out, err = validate(capsys, path)
    assert code == 2
    assert "Traceback" not in out + err and "internal error" not in err
    line = next(i for i, text in enumerate(E3.splitlines(), 1) if "start: a" in text)
    assert re.search(
        rf"^{re.escape(str(path))}:{line}:\d+: agents\.U\.start.*: {DEPTH_MESSAGE}$", err, re.M
    ), err


@pytest.mark.parametrize("depth", [500, 5_000, 200_000])
@pytest.mark.parametrize("make", [flow_list, flow_mapping], ids=["list", "mapping"])
def test_very_deep_flow_values_exit_2_quickly(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, make: Any, depth: int
) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text(E3.replace("kind: uav", "kind: " + make(depth)), encoding="utf-8")
    start = time.monotonic()
    code, out, err = validate(capsys, path)
    assert time.monotonic() - start < 10
    assert code == 2
    assert "Traceback" not in out + err
    assert DEPTH_MESSAGE in err
    assert re.match(rf"^{re.escape(str(path))}:\d+:\d+: agents\.U\.kind", err), err


def test_very_deep_block_mapping_cli(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text(HEAD + "graph:" + block_mapping(1_500, 2), encoding="utf-8")
    code, out, err = validate(capsys, path)
    assert code == 2
    assert "Traceback" not in out + err
    assert re.match(rf"^{re.escape(str(path))}:\d+:\d+: graph\.k0\.k1.*: {DEPTH_MESSAGE}$", err)


@pytest.mark.parametrize("loader", LOADERS, ids=LOADER_IDS)
def test_alias_counts_with_the_depth_it_names(loader: type[Any]) -> None:
    # 1 (top level) + 27 + 40 levels through the alias: too deep, though each part is not
    text = HEAD + f"a: &a {flow_list(40)}\nb: {'[' * 27}*a{']' * 27}\n"
    doc, found = compose_located(text, "f.yaml", loader=loader)
    assert doc is not None  # the alias is refused, the rest is read
    assert [p.message for p in found] == [f"{DEPTH_MESSAGE} (through the alias *a)"]
    assert found[0].line == 5
    # and chains of aliases (each within the limit) cannot multiply into a deep value
    chain = [HEAD, f"a0: &a0 {flow_list(30)}\n"]
    chain += [f"a{i}: &a{i} {'[' * 30}*a{i - 1}{']' * 30}\n" for i in range(1, 40)]
    doc, found = compose_located("".join(chain), "f.yaml", loader=loader)
    assert found and all("nesting deeper" in p.message for p in found)


def test_aliases_keep_working() -> None:
    text = E3.replace(
        "  U: {kind: uav, start: a, energy: {capacity: 2, move_cost: 1, wait_cost: 0}}",
        "  U: {kind: uav, start: a, energy: &battery {capacity: 2, move_cost: 1}}\n"
        "  V: {kind: ugv, start: b, energy: *battery}",
    )
    assert text != E3
    scenario = parse_scenario(text, "e3.yaml")
    assert [a.energy.capacity for a in scenario.mission.agents if a.energy] == [2, 2]
    # a problem inside an aliased value is located at the anchored text
    found = problems(text.replace("move_cost: 1}", "move_cost: 1, bogus: 0}"))
    assert any(
        p.startswith("s.yaml:9:") and "agents.V.energy.bogus: unknown key" in p for p in found
    )


def test_yaml_tags_and_long_numbers_are_located() -> None:
    text = E3.replace("horizon: ", "horizon: !!int abc #", 1)
    assert any(
        re.search(r":\d+:\d+: horizon: cannot read 'abc' as !!int", p) for p in problems(text)
    )
    text = E3.replace("horizon: ", "horizon: " + "9" * 5000 + " #", 1)
    assert any("horizon: number too long (5000 characters" in p for p in problems(text))
    text = E3.replace("horizon: ", "horizon: 1" + ":00" * 3000 + " #", 1)
    assert any("horizon: number too long" in p for p in problems(text))


# -- file size --------------------------------------------------------------------------------
def test_oversized_file_is_refused_before_parsing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "huge.yaml"
    size = MAX_FILE_BYTES + 1
    path.write_bytes(b"#" * size)
    start = time.monotonic()
    code, _, err = validate(capsys, path)
    assert time.monotonic() - start < 5
    assert code == 2
    assert err.strip() == f"{path}: file is {size} bytes, larger than the limit of 8 MiB"
    # the size, not the content, decides: an invalid UTF-8 file this big gets the same answer
    path.write_bytes(b"\xff" * (20 * 1024 * 1024))
    code, _, err = validate(capsys, path)
    assert code == 2 and "larger than the limit of 8 MiB" in err


def test_file_at_the_size_limit_is_read(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    path.write_bytes(E3.encode() + b"#" * (MAX_FILE_BYTES - len(E3.encode())))
    assert path.stat().st_size == MAX_FILE_BYTES
    assert load_scenario(path).mission.name == yaml.safe_load(E3)["name"]


def test_oversized_text_is_refused() -> None:
    text = E3 + "#" * MAX_FILE_BYTES
    assert problems(text, "t.yaml") == [
        f"t.yaml: file is {len(text.encode())} bytes, larger than the limit of 8 MiB"
    ]


# -- big files under the limits ---------------------------------------------------------------
def named_graph(nodes: int, unknown: int = 0, bad: int = 0) -> str:
    lines = [HEAD, "graph:\n  nodes:\n"]
    lines += [f"    node_{i:06d}: [{i}, {i % 7}]\n" for i in range(nodes)]
    lines.append("  edges:\n")
    lines += [f"    - [node_{i:06d}, node_{i + 1:06d}]\n" for i in range(nodes - 1)]
    lines.append("agents:\n  U: {kind: uav, start: node_000000}\ntasks:\n")
    lines += [f"  - {{id: t{i}, at: [node_{i:06d}]}}\n" for i in range(0, nodes, 500)]
    lines += [f"  - {{id: u{i}, at: [nope_{i:06d}x]}}\n" for i in range(unknown)]
    lines += [f"  - {{id: b{i}, at: [node_000001], kinds: {i}}}\n" for i in range(bad)]
    return "".join(lines)


def test_big_valid_file_is_linear(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    path.write_text(named_graph(30_000), encoding="utf-8")
    assert 1_000_000 < path.stat().st_size < MAX_FILE_BYTES
    start = time.monotonic()
    scenario = load_scenario(path)
    elapsed = time.monotonic() - start
    assert len(scenario.mission.graph.nodes) == 30_000
    assert elapsed < 30, f"{elapsed:.1f} s"  # a budget on a loaded CI machine, not a benchmark


def test_many_problems_in_a_big_file(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    path.write_text(named_graph(20_000, unknown=2_000, bad=2_000), encoding="utf-8")
    start = time.monotonic()
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    elapsed = time.monotonic() - start
    assert elapsed < 30, f"{elapsed:.1f} s"
    found = info.value.problems
    assert len(found) == MAX_PROBLEMS + 1
    assert found[-1].line == 0 and "more problem(s) not shown" in found[-1].message
    assert all(p.line >= 1 for p in found[:-1])
    lines = [p.line for p in found[:-1]]
    assert lines == sorted(lines)


def test_too_many_values_are_refused() -> None:
    text = HEAD + "x: [" + ", ".join("1" for _ in range(MAX_NODES + 10)) + "]\n"
    found = problems(text)
    assert len(found) == 1 and "document too large" in found[0]


# -- suggestions ------------------------------------------------------------------------------
def test_edit_distance() -> None:
    assert edit_distance("0,O", "0,0", 3) == 1
    assert edit_distance("depto", "depot", 3) == 1  # a swap is one edit
    assert edit_distance("capcity", "capacity", 3) == 1
    assert edit_distance("kitten", "sitting", 5) == 3
    assert edit_distance("kitten", "sitting", 1) == 2  # capped at limit + 1
    assert edit_distance("", "abc", 5) == 3
    assert edit_distance("same", "same", 0) == 0


def test_nearest_breaks_ties_by_order_and_has_a_cutoff() -> None:
    assert nearest("0,O", ["0,5", "0,0"]) == "0,5"  # both one edit: the first wins
    assert nearest("0,O", ["0,0", "0,5"]) == "0,0"
    assert nearest("n12", ["n1", "m12", "n123"]) == "n1"
    assert nearest("q", ["a", "b"]) is None  # a whole-name replacement is no typo
    assert nearest("zebra", ["alpha", "omega"]) is None
    assert nearest("recharge_rate", ["recharge", "rate"]) is None
    assert nearest("capcity", ["capacity", "initial", "move_cost"]) == "capacity"


def test_big_sets_get_one_edit_suggestions_fast() -> None:
    names = [f"{x},{y}" for y in range(500) for x in range(500)]
    suggest = Suggester(names)
    start = time.monotonic()
    assert suggest.nearest("0,O") == "0,0"
    assert suggest.nearest("12,4O0") == "12,40"  # ties with "12,400": row 40 comes first
    assert suggest.nearest("abc") is None
    for i in range(2_000):
        suggest.nearest(f"{i},x{i}")
    assert time.monotonic() - start < 20


def test_grid_suggestion_is_the_nearest(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "grid.yaml"
    path.write_text(GRID + "agents:\n  U: {kind: uav, start: '0,O'}\n", encoding="utf-8")
    code, _, err = validate(capsys, path)
    assert code == 2
    assert f"{path}:6:25: agents.U.start: unknown node '0,O' (did you mean '0,0'?" in err
    assert "'0,5'" not in err


def test_grid_unknown_node_gives_the_range(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "grid.yaml"
    path.write_text(GRID + "agents:\n  U: {kind: uav, start: '6,6'}\n", encoding="utf-8")
    code, _, err = validate(capsys, path)
    assert code == 2
    assert err.strip() == (
        f"{path}:6:25: agents.U.start: unknown node '6,6' (the grid has x in 0..5 and y in 0..2)"
    )


@pytest.mark.parametrize(
    ("name", "hint"),
    [
        ("6,2", "did you mean '5,2'? "),  # one coordinate off the grid: the node at its edge
        ("-1,1", "did you mean '0,1'? "),
        ("2,3", "did you mean '2,2'? "),
        ("7,9", ""),  # both off: no guess, only the range
    ],
)
def test_grid_coordinates_off_the_grid(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, name: str, hint: str
) -> None:
    path = tmp_path / "grid.yaml"
    path.write_text(GRID + f"agents:\n  U: {{kind: uav, start: '{name}'}}\n", encoding="utf-8")
    code, _, err = validate(capsys, path)
    assert code == 2
    assert err.strip().endswith(
        f"unknown node '{name}' ({hint}the grid has x in 0..5 and y in 0..2)"
    )


def test_named_node_region_agent_and_key_suggestions() -> None:
    text = (
        HEAD
        + "graph:\n  nodes: {depot: [0, 0], dock: [1, 0]}\n  edges: [[depot, dock]]\n"
        + "  regions: {base: [depot]}\n"
        + "agents:\n  U1: {kind: uav, start: dpot, nodes: bsae, energy: {capcity: 2}}\n"
        + "sync: {U2: [{at: base}]}\n"
    )
    found = problems(text)
    assert any("unknown node 'dpot' (did you mean 'depot'?)" in p for p in found)
    assert any("unknown region 'bsae' (did you mean 'base'?)" in p for p in found)
    assert any("unknown agent 'U2' (did you mean 'U1'?)" in p for p in found)
    assert any("unknown key 'capcity' (did you mean 'capacity'?)" in p for p in found)


def test_a_horizon_beyond_the_limit_is_refused_at_once(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """A horizon of 10^12 used to pass validate and keep `plan` busy for hours."""
    path = tmp_path / "h.yaml"
    path.write_text(
        "format: syncguard/1\nname: h\nhorizon: 1000000000000\n"
        "graph: {grid: {width: 2, height: 1}}\nagents: {A: {kind: a, start: '0,0'}}\n",
        encoding="utf-8",
    )
    code, _, err = validate(capsys, path)
    assert code == 2
    assert err.strip() == f"{path}:3:10: horizon: must be <= 10000, not 1000000000000"


def test_repeated_problems_are_collapsed_so_the_cause_shows(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Thousands of nodes without coordinates are one mistake: five are listed, then one line
    for the rest, and a different problem after them (here a duplicate key) is still shown."""
    nodes = "".join(f"    n{i}:\n" for i in range(3000))
    text = (
        "format: syncguard/1\nname: big\nhorizon: 4\ngraph:\n  nodes:\n"
        + nodes
        + "  edges: [[n0, n1]]\nagents: {A: {kind: uav, start: n0}}\nhorizon: 5\n"
    )
    path = tmp_path / "big.yaml"
    path.write_text(text, encoding="utf-8")
    code, _, err = validate(capsys, path)
    assert code == 2
    lines = err.strip().splitlines()
    assert lines[:5] == [
        f"{path}:{6 + i}:8: graph.nodes.n{i}: must be a list, not null" for i in range(5)
    ]
    assert (
        lines[5]
        == f"{path}:11:8: graph.nodes: 2995 more with the same problem: must be a list, not null"
    )
    assert any("duplicate key 'horizon'" in line for line in lines[6:])
    assert len(lines) < 12


def test_problems_with_different_messages_are_not_collapsed() -> None:
    text = (
        GRID + "agents:\n" + "".join(f"  A{i}: {{kind: uav, start: '9,{i}'}}\n" for i in range(8))
    )
    found = problems(text)
    starts = [p for p in found if ".start" in p]
    assert len(starts) == 8, found  # each names its own node
