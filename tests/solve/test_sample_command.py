"""``tscenv sample``: what it claims about completeness, dropped models, and concurrent writers."""

from __future__ import annotations

from contextlib import nullcontext as _no_raise
from pathlib import Path
from typing import Any

import pytest

from tscenv.cli import main
from tscenv.scenario.io import read_library
from tscenv.solve import enumerate as enumerate_module
from tscenv.solve import library as library_module
from tscenv.verify import accept as accept_module
from tscenv.verify import verify_scenario

# Far out on a UTM-like x (5000 km) on 0.02 s slices: the float spacing of a position there
# (1e-9 m) is large against the motion of one slice (0.1 m). Issue 18.1: every model of this
# spec was dropped before the verifier's tolerances scaled with the floats' precision.
UTM = """
name: utm
road: {type: straight, lanes: 2, lane_width: 4.0, length: 500.0, x_start: 5.0e+6}
time: {slice_duration: 0.02, slices: 10}
actors: {ego: {heading_intervals_deg: [[0, 0]], initial: {heading_deg: 0}}}
constraints: ['ego.x@0 == 5000010.123', 'ego.y@0 == -2.1']
scenes: [{name: go, all: ['speed(ego, 5, 30)']}]
coverage: ['ego.v@0 in 5:30:1', 'ego.v@end in 5:30:1']
"""

# One vehicle, a fixed heading, the initial speed in 11 bins of 2 m/s: 11 classes.
SMALL = """
name: small
road: {type: straight, lanes: 2, lane_width: 3.0, length: 1000.0}
time: {slice_duration: 2.0, slices: 3}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
    initial: {x: 10, y: -1.5, heading_deg: 0}
always: ["speed(ego, 5, 25)"]
coverage: ["ego.v@0 in 0:30:2"]
scenes: [{name: go, all: ["in_lane(ego, right)"]}]
"""


@pytest.fixture
def small(tmp_path: Path) -> Path:
    path = tmp_path / "small.yaml"
    path.write_text(SMALL, encoding="utf-8")
    return path


def _counting_stats(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """Record the stats of every enumeration ``sample_library`` runs."""
    seen: list[Any] = []
    real = library_module.sample_library

    def spy(*args: Any, **kwargs: Any) -> Any:
        stats = real(*args, **kwargs)
        seen.append(stats)
        return stats

    monkeypatch.setattr(library_module, "sample_library", spy)
    return seen


def test_far_from_the_origin_on_short_slices_models_survive_and_complete_is_claimed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "utm.yaml"
    spec.write_text(UTM, encoding="utf-8")
    out = tmp_path / "utm.jsonl"
    seen = _counting_stats(monkeypatch)
    code = main(["sample", str(spec), "-n", "100", "--seed", "0", "-o", str(out), "-q"])
    captured = capsys.readouterr()
    (stats,) = seen
    models = stats.found + stats.rejected
    assert stats.found >= 0.98 * models and models >= 70, (stats.found, stats.rejected)
    if stats.rejected == 0:
        assert code == 0, captured.err
        assert "(complete)" in captured.out
    scenarios = read_library(out)
    assert len(scenarios) == stats.found
    assert all(verify_scenario(sc).ok for sc in scenarios[:5])


def test_dropped_models_deny_completeness_and_exit_1(
    small: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    real = accept_module.verify_scenario

    class Refused:
        ok = False

    def refuse_some(sc: Any, *args: Any, **kwargs: Any) -> Any:
        lo, _ = sc.features["ego.v@0 in 0:30:2"]
        return Refused() if lo in (6.0, 12.0, 20.0) else real(sc, *args, **kwargs)

    # The verifier runs in a forked process: it sees the module as patched here.
    monkeypatch.setattr(accept_module, "verify_scenario", refuse_some)
    out = tmp_path / "lib.jsonl"
    code = main(["sample", str(small), "-n", "100", "-o", str(out), "-q"])
    captured = capsys.readouterr()
    assert code == 1
    assert "(complete)" not in captured.out
    assert "3 models failed the verifier or the scene monitor" in captured.err
    assert "completeness is not established" in captured.err
    assert len(read_library(out)) == 11 - 3


def test_a_complete_run_without_drops_says_complete_and_exits_0(
    small: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "lib.jsonl"
    assert main(["sample", str(small), "-n", "100", "-o", str(out), "-q"]) == 0
    captured = capsys.readouterr()
    assert "all 11 classes enumerated (complete)" in captured.out
    assert "for more than 11 distinct scenarios" in captured.out  # asked for 100: how to
    assert "--feature 'ego.v@0 in 0:30:1'" in captured.out
    assert "dropped" not in captured.err


def test_a_complete_run_of_as_many_as_asked_gives_no_advice(
    small: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "lib.jsonl"
    assert main(["sample", str(small), "-n", "11", "-o", str(out), "-q"]) == 0
    assert "for more than" not in capsys.readouterr().out


def test_sampling_over_a_range_of_slice_counts_takes_the_fewest_that_admit_one(
    small: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "lib.jsonl"
    assert main(["sample", str(small), "-n", "2", "--slices", "2..4", "-o", str(out), "-q"]) == 0
    assert "with N = 2 " in capsys.readouterr().out
    assert {sc.n_slices for sc in read_library(out)} == {2}
    solved = tmp_path / "one.json"
    assert main(["solve", str(small), "--slices", "2..4", "-o", str(solved)]) == 0
    assert "with N = 2 slices of 2 s (tried N = 2)" in capsys.readouterr().out
    with pytest.raises(SystemExit) as info:
        main(["sample", str(small), "--slices", "4..2", "-o", str(out)])
    assert info.value.code == 2
    assert "need LO <= HI in LO..HI, got 4..2" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("reason", "check_seconds", "code", "says"),
    [
        # z3 swallows a Ctrl-C during a check and answers unknown ("canceled"), as a timeout
        ("canceled", 0.5, 130, "stopped: interrupted"),
        # the same answer after the whole per-check timeout is the timeout
        ("canceled", 60.0, 0, "stopped: the solver timed out"),
    ],
)
def test_an_unknown_check_reads_as_interrupt_or_timeout_by_its_own_duration(
    small: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    reason: str,
    check_seconds: float,
    code: int,
    says: str,
) -> None:
    real = enumerate_module.Enumerator._check
    calls = []

    def unknown_after_three(self: Any, solver: Any, *assumptions: Any, budget: int = 0) -> Any:
        calls.append(assumptions)
        if len(calls) < 3:  # the first model comes from the first check, then 2 steered ones
            return real(self, solver, *assumptions, budget=budget)
        self._over_budget = False
        self._check_seconds = check_seconds
        return enumerate_module.z3.unknown

    monkeypatch.setattr(enumerate_module.Enumerator, "_check", unknown_after_three)
    monkeypatch.setattr(type(enumerate_module.z3.Solver()), "reason_unknown", lambda _: reason)
    out = tmp_path / "lib.jsonl"
    argv = ["sample", str(small), "-n", "100", "-o", str(out), "-q", "--timeout", "60"]
    assert main(argv) == code
    captured = capsys.readouterr()
    assert says in captured.out
    assert "(complete)" not in captured.out
    assert len(read_library(out)) == 3


def test_sample_on_two_workers_writes_the_one_worker_library_and_says_it_is_all(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "small.yaml"
    spec.write_text(SMALL)
    out = {k: tmp_path / f"w{k}.jsonl" for k in (1, 2)}
    for k, path in out.items():
        argv = ["sample", str(spec), "-n", "50", "-o", str(path), "--workers", str(k)]
        assert main([*argv, "--cubes", "3", "-q"]) == 0
    assert out[1].read_bytes() == out[2].read_bytes()
    library = read_library(out[2])
    assert len({sc.class_key for sc in library}) == len(library) == 11
    assert "all 11 classes enumerated (complete)" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--cubes", "40"], "at most 17 cubes"),
        (["--backend", "ray"], "need --workers"),
        (["--workers", "0"], "workers"),
    ],
)
def test_sample_refuses_a_bad_parallel_run_before_any_work(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "small.yaml"
    spec.write_text(SMALL)
    with pytest.raises(SystemExit) if argv[0] == "--workers" else _no_raise():
        code = main(["sample", str(spec), "-o", str(tmp_path / "l.jsonl"), *argv, "-q"])
        assert code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "l.jsonl").exists()
