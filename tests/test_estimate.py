"""``syncguard estimate``: statistical model checking under the random disturbance model.

The mission of ``tests/data/estimate/gust_once.yaml`` succeeds iff no gust hits its one UAV at
step 1, which happens with probability 0.3: P(task) = 0.7 exactly, by construction.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from syncguard.scenario import load_scenario
from syncguard.verifier import estimate as estimate_module
from syncguard.verifier.estimate import WIDTH_CHECK_EVERY, Question, estimate
from syncguard.verifier.statistics import proportion_interval

DATA = Path(__file__).parent / "data" / "estimate"
GUST = DATA / "gust_once.yaml"
TRUE_P = 0.7


def _cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "syncguard", *args],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=cwd,
    )


@pytest.fixture(scope="module")
def gust_runs() -> list[object]:
    sc = load_scenario(str(GUST))
    result = estimate(sc, Question("task", runs=4000))
    return list(result.outcomes)


def test_a_run_meets_the_task_exactly_when_no_gust_hit(gust_runs: list[object]) -> None:
    for o in gust_runs:
        assert o.met == (o.disturbances == 0)  # type: ignore[attr-defined]
        assert o.aborted == (o.disturbances == 1)  # type: ignore[attr-defined]


def test_intervals_cover_the_true_probability_at_their_stated_rate(
    gust_runs: list[object],
) -> None:
    """100 disjoint batches of 40 runs (runs are independent: each has its own seed), a 95 %
    interval each. Clopper–Pearson covers at least 95 %, so misses ~ Binomial(100, ≤ 0.05):
    11 or more with probability ≤ 0.012, the false-alarm rate of this test (its seed is fixed,
    so it either always passes or always fails). Wilson covers about 95 % on average; it gets
    the same allowance."""
    met = [o.met for o in gust_runs]  # type: ignore[attr-defined]
    assert len(met) == 4000
    for method in ("clopper-pearson", "wilson"):
        misses = 0
        for b in range(100):
            batch = met[40 * b : 40 * (b + 1)]
            iv = proportion_interval(sum(batch), len(batch), confidence=0.95, method=method)
            misses += not iv.low <= TRUE_P <= iv.high
        assert misses <= 10, (method, misses)
    # and all 4000 together land close to the truth
    overall = proportion_interval(sum(met), len(met))
    assert overall.low <= TRUE_P <= overall.high


@pytest.mark.parametrize(
    ("direction", "threshold", "status"),
    [
        ("at_least", 0.5, "holds"),
        ("at_least", 0.9, "violated"),
        ("at_most", 0.5, "violated"),
        ("at_most", 0.9, "holds"),
    ],
)
def test_the_sprt_decides_thresholds_far_from_the_truth(
    direction: str, threshold: float, status: str
) -> None:
    sc = load_scenario(str(GUST))
    q = Question("task", threshold=threshold, direction=direction)  # type: ignore[arg-type]
    result = estimate(sc, q)
    assert result.status == status
    assert result.stopped_by == "sprt"
    assert result.runs < 500  # far from the threshold the test is quick


def test_the_sprt_stays_undecided_at_the_truth_within_few_runs() -> None:
    sc = load_scenario(str(GUST))
    result = estimate(sc, Question("task", threshold=TRUE_P, runs=20))
    assert result.status == "unknown"
    assert result.runs == 20
    assert result.stopped_by == "max-runs"


def test_the_width_rule_stops_at_the_first_narrow_enough_checkpoint() -> None:
    sc = load_scenario(str(GUST))
    result = estimate(sc, Question("task", width=0.2))
    assert result.status == "estimated"
    assert result.runs % WIDTH_CHECK_EVERY == 0
    assert result.interval is not None and result.interval.width <= 0.2
    earlier = estimate(sc, Question("task", runs=result.runs - WIDTH_CHECK_EVERY))
    assert earlier.interval is not None and earlier.interval.width > 0.2
    too_narrow = estimate(sc, Question("task", width=0.01, runs=30))
    assert too_narrow.status == "unknown"


def test_runs_are_a_prefix_whatever_the_limit_or_the_workers(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    sc = load_scenario(str(GUST))
    short = estimate(sc, Question("task", runs=30))
    # these runs take milliseconds, so with workers they would all be made in this process
    # first (IN_PROCESS_SECONDS): without that time, one run is, and the rest go to 2 workers
    monkeypatch.setattr(estimate_module, "IN_PROCESS_SECONDS", 0.0)
    long = estimate(sc, Question("task", runs=60), jobs=2)
    assert long.outcomes[:30] == short.outcomes
    decided = estimate(sc, Question("task", threshold=0.5), jobs=2)
    monkeypatch.undo()
    assert decided == estimate(sc, Question("task", threshold=0.5), jobs=2)  # in this process
    again = estimate(sc, Question("task", runs=30, seed=1))
    assert again.outcomes != short.outcomes  # another seed, other runs


def test_with_workers_a_quick_mission_is_run_in_this_process(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Workers are started only once the runs made here took IN_PROCESS_SECONDS."""
    started: list[int] = []
    real = estimate_module.RunPool.run

    def run(self: object, grid: object, on_result: object) -> object:
        started.append(len(grid))  # type: ignore[arg-type]
        return real(self, grid, on_result)  # type: ignore[arg-type]

    monkeypatch.setattr(estimate_module.RunPool, "run", run)
    sc = load_scenario(str(GUST))
    estimate(sc, Question("task", runs=50), jobs=2)
    assert started == []
    monkeypatch.setattr(estimate_module, "IN_PROCESS_SECONDS", 0.0)
    estimate(sc, Question("task", runs=50), jobs=2)
    assert started == [49]  # run 0 here, runs 1..49 on the workers


def test_output_bytes_do_not_depend_on_the_number_of_workers() -> None:
    args = ["estimate", str(GUST), "--at-least", "0.6", "--format", "json", "--no-cache"]
    one = _cli(*args, "--jobs", "1")
    two = _cli(*args, "--jobs", "2")
    assert one.returncode == two.returncode == 0, one.stderr + two.stderr
    assert one.stdout == two.stdout
    data = json.loads(one.stdout)
    assert data["format"] == "syncguard-estimate/1"
    (e,) = data["estimates"]
    assert e["status"] == "holds" and e["stopped_by"] == "sprt"
    assert e["successes"] <= e["runs"]


def test_exit_codes_follow_the_decision(tmp_path: Path) -> None:
    base = ["estimate", str(GUST), "--no-cache", "--jobs", "1"]
    assert _cli(*base, "--at-least", "0.9").returncode == 1
    assert _cli(*base, "--at-least", "0.7", "--runs", "20").returncode == 3
    done = _cli(*base, "--runs", "50", "--csv", str(tmp_path / "runs.csv"))
    assert done.returncode == 0, done.stderr
    assert "P(task) = " in done.stdout and "/50 runs met it" in done.stdout
    lines = (tmp_path / "runs.csv").read_text().splitlines()
    assert lines[0] == "estimate,run,met,vacuous,aborted,task_time,conditions_held,disturbances"
    assert len(lines) == 51


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--at-least", "1.5"], "--at-least: must be a number strictly between 0 and 1"),
        (["--at-least", "nan"], "--at-least: must be a number strictly between 0 and 1"),
        (["--width", "0.1", "--at-least", "0.5"], "exclude each other"),
        (["--at-least", "0.5", "--at-most", "0.6"], "exclude each other"),
        (["--of", "sync"], "--of sync needs --agent AGENT"),
        (["--of", "sync", "--agent", "Nobody"], "--agent Nobody: no such agent"),
        (["--of", "task", "--agent", "U"], "--agent applies to --of sync"),
        (["--at-least", "0.02"], "indifference region"),
        (["--runs", "0"], "--runs: must be at least 1"),
    ],
)
def test_bad_options_exit_2_with_one_line(args: list[str], message: str) -> None:
    got = _cli("estimate", str(GUST), "--no-cache", *args)
    assert got.returncode == 2, got.stdout + got.stderr
    assert message in got.stderr
    assert "Traceback" not in got.stderr


def test_a_scenario_without_a_random_model_is_refused() -> None:
    example = Path(__file__).parent / "data" / "examples"
    some = sorted(example.glob("*.yaml"))[0]
    got = _cli("estimate", str(some), "--no-cache")
    assert got.returncode == 2
    assert "disturbances.random: estimate needs a random disturbance model" in got.stderr
