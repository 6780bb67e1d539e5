"""Every hand-made property scenario (tests/data/verifier/*.yaml: each property holds in one and
is violated in another, the reason worked out in each file's header) through the command line:
`verify` exits 0 because every verdict matches its `expect`, writes exactly one trace per
violation, and `trace replay` confirms each trace."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from syncguard.cli.main import run
from syncguard.scenario import load_scenario

HAND = sorted((Path(__file__).parent / "data" / "verifier").glob("*.yaml"))


@pytest.mark.parametrize("path", HAND, ids=[p.stem for p in HAND])
def test_verify_cli_matches_every_expect_and_writes_replayable_traces(
    path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out_dir = tmp_path / "traces"
    code = run(["verify", str(path), "--out-dir", str(out_dir), "--format", "json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0, report
    expects = [c.expect for c in load_scenario(path).checks]
    assert [v["status"] for v in report] == expects
    traces = sorted(out_dir.glob("*.trace.json")) if out_dir.exists() else []
    assert len(traces) == expects.count("violated")
    for trace in traces:
        assert run(["trace", "replay", str(trace), "--scenario", str(path)]) == 0


def test_a_wrong_expect_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    source = next(p for p in HAND if "violated" in p.read_text())
    text = source.read_text().replace("expect: violated", "expect: holds", 1)
    changed = tmp_path / source.name
    changed.write_text(text)
    assert run(["verify", str(changed), "--out-dir", str(tmp_path / "t")]) == 1
    assert "expected holds" in capsys.readouterr().out
