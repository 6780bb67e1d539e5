"""The README's shell blocks, run as a newcomer would, and what they print against what it shows.

Every ```` ```sh ```` block of README.md (and every ```` ```python ```` block, through the
environment's ``python``) runs, in order, in one bash session per block, in a
temporary copy of the repository (so the traces, `run.json` and pictures it writes go nowhere
near the checkout). A ```` ```text ```` block right after a command block is that block's output:
stdout and stderr together must equal it, line for line, except that

- a line ``...`` stands for any number of lines (none included), and
- durations (``0.38 s``) are compared as ``N s`` and z3's query counts (``25 calls``) as ``N
  calls``: they are the things that vary (the count with the z3 release, the plan does not); and
  runs of spaces inside a line as one space (a table's columns widen with its durations).

Install steps are not repeated: ``python3 -m venv .venv && .venv/bin/pip install ... &&`` is
dropped from a command and the copy's ``.venv`` is the environment running this test. A block is
skipped only by a marker in the README right above it, ``<!-- readme-test: skip: REASON -->``,
so a new block is checked by default; ``<!-- readme-test: needs dot -->`` skips a block when
graphviz is missing.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"

FENCE = re.compile(r"^```(\w*)\s*$")
MARKER = re.compile(r"^<!-- readme-test: (skip: .+|needs dot) -->$")
INSTALL = re.compile(r"^python3 -m venv \.venv && \.venv/bin/pip install -q -e \S+ && ")
DURATION = re.compile(r"\b\d+\.\d+ s\b")
SOLVER_CALLS = re.compile(r"\b\d+ calls\b")
SPACES = re.compile(r"(?<=\S) {2,}")
IGNORED = {
    ".git",
    ".venv",
    ".mypy_cache",
    ".ruff_cache",
    ".pytest_cache",
    ".hypothesis",
}


@dataclass(frozen=True)
class Block:
    """One ```sh block: its line in README.md, its commands, the output shown after it (if
    any) and the marker above it (if any)."""

    line: int
    script: str
    expected: str | None
    marker: str | None


def readme_blocks(text: str) -> list[Block]:
    """The ```sh blocks of ``text`` with the ```text block that follows each (only blank lines
    between) and the marker line above each (only blank lines between)."""
    lines = text.splitlines()
    fences: list[tuple[int, int, str, str]] = []  # (opening line, closing line, language, body)
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if m is None:
            i += 1
            continue
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        fences.append((i, j, m.group(1), "\n".join(lines[i + 1 : j])))
        i = j + 1
    blocks = []
    for n, (start, close, lang, body) in enumerate(fences):
        if lang not in ("sh", "python"):
            continue
        if lang == "python":
            body = f"python - <<'README_PYTHON'\n{body}\nREADME_PYTHON"
        expected = None
        if n + 1 < len(fences) and fences[n + 1][2] == "text":
            between = lines[close + 1 : fences[n + 1][0]]
            if all(not s.strip() for s in between):
                expected = fences[n + 1][3]
        above = start - 1
        while above >= 0 and not lines[above].strip():
            above -= 1
        marker = MARKER.match(lines[above]) if above >= 0 else None
        blocks.append(Block(start + 1, body, expected, marker.group(1) if marker else None))
    return blocks


def normal(line: str) -> str:
    """A line with its durations as ``N s`` and runs of spaces as one (a table's columns widen
    with its longest duration)."""
    return SPACES.sub(" ", SOLVER_CALLS.sub("N calls", DURATION.sub("N s", line))).rstrip()


def matches(expected: str, actual: str) -> bool:
    """Whether ``actual`` is ``expected`` with each ``...`` line standing for any lines."""
    want = [normal(s) for s in expected.splitlines()]
    got = [normal(s) for s in actual.rstrip("\n").splitlines()]
    pattern = "".join(r"(?:[^\n]*\n)*?" if w == "..." else re.escape(w) + r"\n" for w in want)
    return re.fullmatch(pattern, "\n".join(got) + "\n") is not None


@pytest.fixture(scope="module")
def copy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the repository whose ``.venv`` is the environment running the tests."""
    target = tmp_path_factory.mktemp("readme") / "syncguard"
    shutil.copytree(
        ROOT,
        target,  # and the per-release environments of .ci/run (.venv-z3-*)
        ignore=lambda _d, names: [n for n in names if n in IGNORED or n.startswith(".venv-")],
    )
    for generated in ("syncguard-traces", "run.json", "view.html"):
        path = target / generated
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()
    (target / ".venv").symlink_to(Path(sys.prefix), target_is_directory=True)
    return target


BLOCKS = readme_blocks(README.read_text(encoding="utf-8"))


def test_the_readme_has_blocks_with_outputs() -> None:
    text = README.read_text(encoding="utf-8")
    markers = [s for s in text.splitlines() if s.startswith("<!-- readme-test")]
    assert all(MARKER.match(s) for s in markers), markers
    assert len(BLOCKS) >= 8
    assert sum(b.expected is not None for b in BLOCKS) >= 4
    assert sum(b.marker is None for b in BLOCKS) >= 6


def test_matching_rules() -> None:
    assert matches("a\n...\nd 1.00 s", "a\nb\nc\nd 12.34 s\n")
    assert matches("x    1.00 s", "x  123.45 s")
    assert not matches("  x", "x")
    assert matches("a\n...\nb", "a\nb")
    assert not matches("a\nb", "a\nc")
    assert not matches("a", "a\nextra")


@pytest.mark.parametrize("block", BLOCKS, ids=[f"README.md:{b.line}" for b in BLOCKS])
def test_readme_block(block: Block, copy: Path) -> None:
    if block.marker is not None and block.marker.startswith("skip: "):
        pytest.skip(f"README.md:{block.line}: {block.marker[len('skip: ') :]}")
    if block.marker == "needs dot" and shutil.which("dot") is None:
        pytest.skip(f"README.md:{block.line}: needs graphviz's dot (apt-get install graphviz)")
    script = "\n".join(INSTALL.sub("", s) for s in block.script.splitlines())
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTEST", "COV_"))}
    env |= {
        "PATH": f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}",
        "COLUMNS": "120",
        "NO_COLOR": "1",
        "TERM": "dumb",
    }
    before = traces_in(copy)
    # a block whose output is shown may end in a failure on purpose (a bad file, a violation):
    # its output says so; any other block must succeed command by command
    flags = ["-o", "pipefail"] if block.expected is not None else ["-e", "-o", "pipefail"]
    done = subprocess.run(
        ["bash", *flags, "-c", script],
        cwd=copy,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=1800,
        check=False,
    )
    where = f"README.md:{block.line}"
    if "syncguard verify" in script:
        replay_new_traces(copy, before, env, where)
    if block.expected is None:
        assert done.returncode == 0, f"{where} exited {done.returncode}:\n{done.stdout}"
        return
    assert matches(block.expected, done.stdout), (
        f"{where}: the README shows\n{block.expected}\n\nbut the commands print\n{done.stdout}"
    )


def traces_in(copy: Path) -> dict[Path, int]:
    """The traces in the copy's default ``--out-dir``, with their modification times."""
    return {p: p.stat().st_mtime_ns for p in (copy / "syncguard-traces").glob("*.trace.json")}


def replay_new_traces(copy: Path, before: dict[Path, int], env: dict[str, str], where: str) -> None:
    """Every trace a README ``verify`` wrote (new or rewritten) is confirmed by ``trace replay``,
    as the README says a counterexample is."""
    for trace, mtime in sorted(traces_in(copy).items()):
        if before.get(trace) == mtime:
            continue
        done = subprocess.run(
            ["syncguard", "trace", "replay", str(trace.relative_to(copy))],
            cwd=copy,
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
        assert done.returncode == 0, f"{where}: {trace.name} not confirmed:\n{done.stdout}"


def test_the_package_docstring_example_runs(capsys: pytest.CaptureFixture[str]) -> None:
    """``help(syncguard)`` leads with a snippet; it must run as shown (from the repository root)."""
    import syncguard

    doc = syncguard.__doc__ or ""
    snippet = doc.split("::\n", 1)[1].split("\n\n", 2)
    code = "\n".join(line[4:] for line in "\n\n".join(snippet[:2]).splitlines())
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        exec(compile(code, "syncguard.__doc__", "exec"), {})
    finally:
        os.chdir(cwd)
    printed = capsys.readouterr().out.split()
    assert printed[0].isdigit() or printed[0] == "None"
    assert printed[1] in ("holds", "violated", "vacuous")
