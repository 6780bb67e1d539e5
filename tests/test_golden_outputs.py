"""What `verify` writes is byte-identical to the recorded outputs: the JSON report of the shared
examples, the Fig. 2 demo and the first mission of the README, and every counterexample trace —
the Fig. 2 demo's against the traces checked in under ``case_studies/fig2_demo/traces/``.

This is the safety net of refactors (a change of structure must not change a byte) and of the
supported z3 range (every supported release gives the same plans, so the same bytes). The only
field allowed to differ is the z3 version a trace or report records. After a deliberate change
of output, remake the recorded files with ``python tests/test_golden_outputs.py`` and review
the diff.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "data" / "golden"
FIG2_TRACES = ROOT / "case_studies" / "fig2_demo" / "traces"
SCENARIOS = (
    "case_studies/fig2_demo/scenario.yaml",
    "tests/data/examples/e1_line_depot.yaml",
    "tests/data/examples/e2_rendezvous_alg1.yaml",
    "tests/data/examples/e3_no_energy.yaml",
    "tests/data/examples/design_fig2_demo.yaml",
    "docs/examples/first_mission.yaml",
)
Z3_VERSION = re.compile(r'("z3": )"[^"]*"')


def without_z3_version(text: str) -> str:
    return Z3_VERSION.sub(r'\1"…"', text)


def verify_outputs(work: Path) -> tuple[str, dict[str, str]]:
    """Run ``verify --format json`` on :data:`SCENARIOS` from ``work`` (with the repository's
    folders linked in, so paths are the same relative ones everywhere); the report and the
    traces by file name."""
    for top in ("case_studies", "tests", "docs"):
        (work / top).symlink_to(ROOT / top, target_is_directory=True)
    done = subprocess.run(
        [sys.executable, "-m", "syncguard", "verify", *SCENARIOS, "--format", "json"],
        cwd=work,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 1, done.stderr  # design_fig2_demo's two mismatches
    traces = {p.name: p.read_text() for p in sorted((work / "syncguard-traces").iterdir())}
    return done.stdout, traces


@pytest.fixture(scope="module")
def outputs(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, dict[str, str]]:
    return verify_outputs(tmp_path_factory.mktemp("golden"))


def test_the_report_is_the_recorded_one(outputs: tuple[str, dict[str, str]]) -> None:
    report, _ = outputs
    assert without_z3_version(report) == without_z3_version((GOLDEN / "verify.json").read_text())
    assert json.loads(report)  # and it is JSON


def test_every_trace_is_the_recorded_one(outputs: tuple[str, dict[str, str]]) -> None:
    _, traces = outputs
    recorded = {p.name: p.read_text() for p in sorted((GOLDEN / "traces").iterdir())}
    assert sorted(traces) == sorted(recorded)
    for name, text in traces.items():
        assert without_z3_version(text) == without_z3_version(recorded[name]), name


def test_the_fig2_traces_checked_in_are_what_verify_writes(
    outputs: tuple[str, dict[str, str]],
) -> None:
    _, traces = outputs
    checked_in = sorted(FIG2_TRACES.glob("scenario.*.trace.json"))
    assert checked_in
    for path in checked_in:
        assert without_z3_version(traces[path.name]) == without_z3_version(path.read_text())


if __name__ == "__main__":  # remake the recorded outputs
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        report, traces = verify_outputs(Path(tmp))
    shutil.rmtree(GOLDEN / "traces", ignore_errors=True)
    (GOLDEN / "traces").mkdir(parents=True)
    (GOLDEN / "verify.json").write_text(report)
    for name, text in traces.items():
        (GOLDEN / "traces" / name).write_text(text)
    print(f"wrote {GOLDEN / 'verify.json'} and {len(traces)} traces")
