"""All-SMT enumeration: distinct classes, verified scenarios, determinism, completeness, resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest

from tscenv.cli import main
from tscenv.data import bundled_scenario
from tscenv.parallel import VERIFIERS, verifier_processes
from tscenv.scenario.io import iter_library, read_library
from tscenv.solve import solver as solver_module
from tscenv.solve.enumerate import Enumerator
from tscenv.solve.library import sample_library
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario, parse_scenario
from tscenv.verify import verify_scenario
from tscenv.verify.monitor import monitor_scenario

SMALL_CLASSES = 11
""" The classes of the ``small`` spec (tests/solve/conftest.py) """


@pytest.fixture(scope="module")
def overtake_sample() -> tuple[object, list[object]]:
    spec = load_scenario(bundled_scenario("overtake"))
    return spec, list(Enumerator(spec, config=SolverConfig(seed=0)).run(25))


def test_enumerated_classes_are_distinct_and_verified(overtake_sample: tuple) -> None:
    spec, scenarios = overtake_sample
    assert len(scenarios) == 25
    assert len({sc.class_key for sc in scenarios}) == 25
    for sc in scenarios:
        assert sc.class_key.startswith("scenes=")
        assert verify_scenario(sc).ok
        assert monitor_scenario(spec, sc).ok
    assert [sc.index for sc in scenarios] == list(range(25))


def test_complete_enumeration_finds_every_class(small: object) -> None:
    e = Enumerator(small, config=SolverConfig(seed=3))  # type: ignore[arg-type]
    scenarios = list(e.run(1000))
    assert len(scenarios) == SMALL_CLASSES
    assert e.stats.complete and e.stats.stopped_by == "complete"
    keys = {sc.class_key for sc in scenarios}
    assert len(keys) == SMALL_CLASSES
    bins = {tuple(sc.features["ego.v@0 in 0:30:2"]) for sc in scenarios}
    assert bins == {(float(k), float(k + 2)) for k in range(4, 26, 2)}
    for sc in scenarios:
        assert sc.scene_of_slice == ("a", "a", "a", "b", "c")
        # The recorded bin holds the real initial speed (the verifier's own evaluation).
        lo, hi = sc.features["ego.v@0 in 0:30:2"]
        p = sc.actors["ego"].slices[0].points
        v0 = 2 * float(((p[1] - p[0]) ** 2).sum() ** 0.5) / sc.slice_duration
        assert lo - 1e-6 <= v0 < hi + 1e-6


def test_enumeration_with_every_check_falling_back_is_complete(
    small: object, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(solver_module, "QUICK_CHECK_RLIMIT", 1)
    e = Enumerator(small, config=SolverConfig(seed=3, quick_checks=True))  # type: ignore[arg-type]
    scenarios = list(e.run(1000))
    assert len({sc.class_key for sc in scenarios}) == len(scenarios) == SMALL_CLASSES
    assert e.stats.complete and e._checker is not None and e._checker.fallbacks > 0


def test_same_seed_same_library_other_seed_differs(small: object, tmp_path: Path) -> None:
    paths = []
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        path = tmp_path / f"{name}.jsonl"
        sample_library(small, path, 8, config=SolverConfig(seed=seed))  # type: ignore[arg-type]
        paths.append(path.read_bytes())
    assert paths[0] == paths[1]
    assert paths[0] != paths[2]


def test_resume_after_a_cut_off_line_completes_without_duplicates(
    small: object, tmp_path: Path
) -> None:
    path = tmp_path / "lib.jsonl"
    sample_library(small, path, 6, config=SolverConfig(seed=0))  # type: ignore[arg-type]
    data = path.read_bytes()
    path.write_bytes(data[: len(data) - 40])  # an interrupted write of the 6th line
    stats = sample_library(small, path, 100, config=SolverConfig(seed=0), resume=True)  # type: ignore[arg-type]
    scenarios = read_library(path)
    assert stats.complete and stats.resumed == 5 and stats.found == SMALL_CLASSES - 5
    assert len(scenarios) == SMALL_CLASSES
    assert len({sc.class_key for sc in scenarios}) == SMALL_CLASSES
    assert len({sc.id for sc in scenarios}) == SMALL_CLASSES


def test_a_second_writer_of_a_library_fails_while_the_first_runs_and_not_after(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "lib.jsonl"
    spec = str(bundled_scenario("overtake"))
    cmd = [sys.executable, "-m", "tscenv", "sample", spec, "-o", str(path), "-q", "-n", "1000"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (path.exists() and path.read_bytes()):
            time.sleep(0.05)
        assert path.read_bytes(), "the first writer wrote nothing in 120 s"
        for extra in ([], ["--resume"]):
            rc = main(["sample", spec, "-o", str(path), "-q", "-n", "3", *extra])
            err = capsys.readouterr().err
            assert rc == 2, err
            assert "another tscenv process is writing this library" in err
        assert proc.poll() is None  # the first writer was not disturbed
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    # The lock died with its process: the library can be resumed.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a cut-off last line
        before = len(read_library(path, allow_truncated_tail=True))
    assert main(["sample", spec, "-o", str(path), "-q", "-n", str(before + 1), "--resume"]) == 0
    assert len(read_library(path)) == before + 1


def test_killed_sampling_run_leaves_a_readable_prefix_that_resume_completes(
    tmp_path: Path,
) -> None:
    path = tmp_path / "lib.jsonl"
    spec = str(bundled_scenario("overtake"))
    cmd = [sys.executable, "-m", "tscenv", "sample", spec, "-o", str(path), "-q", "-n", "1000"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if path.exists() and path.read_bytes().count(b"\n") >= 4:
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    prefix = list(iter_library(path, allow_truncated_tail=True))
    assert len(prefix) >= 4
    target = len(prefix) + 3
    assert main(["sample", spec, "-o", str(path), "-q", "-n", str(target), "--resume"]) == 0
    scenarios = read_library(path)
    assert len(scenarios) == target
    assert len({sc.class_key for sc in scenarios}) == target
    assert [sc.class_key for sc in scenarios[: len(prefix)]] == [sc.class_key for sc in prefix]


def test_cli_rejects_a_bad_feature(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = str(bundled_scenario("overtake"))
    code = main(["sample", spec, "-o", str(tmp_path / "x.jsonl"), "--feature", "speed(ego)"])
    assert code == 2
    err = capsys.readouterr().err
    assert "--feature" in err and "is not a feature" in err


def test_recentred_models_keep_their_class_and_leave_the_boundary(overtake_sample: tuple) -> None:
    spec, raw = overtake_sample
    e = Enumerator(spec, config=SolverConfig(seed=0), recenter=True)
    moved = list(e.run(3))
    assert [sc.class_key for sc in moved] == [sc.class_key for sc in raw[:3]]
    assert e.stats.not_recentred == 0
    for before, after in zip(raw, moved, strict=False):
        report = verify_scenario(after)
        assert report.ok and monitor_scenario(spec, after).ok
        # A vertex has limits active (here its heading at the edge of its interval); the
        # recentred point has fewer.
        at_limit = [k for k, r in verify_scenario(before).max_ratio.items() if r > 0.999]
        assert at_limit and sum(report.max_ratio[k] > 0.999 for k in at_limit) < len(at_limit)
        assert after.actors["ego"].slices[5].points.tolist() != (
            before.actors["ego"].slices[5].points.tolist()
        )


# One vehicle whose second scene starts once it has driven 60 m: the scene timing follows its
# speed, so a speed bin holds several timings. Its behaviours are the 5 bins of the initial speed.
TIMED = """
road: {type: straight, lanes: 2, lane_width: 3.0, length: 1000.0}
time: {slice_duration: 2.0, slices: 5}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
    initial: {x: 10, y: -1.5, heading_deg: 0}
always:
  - speed(ego, 5, 25)
coverage:
  - scenes
  - ego.v@0 in 5:25:5
scenes:
  - {name: a, all: ["ego.x <= 70"]}
  - {name: b, all: ["ego.x >= 70"]}
"""


def test_new_behaviours_come_before_new_scene_timings_of_old_ones() -> None:
    # The class key tells scene timings apart, but two classes that differ only there move
    # alike: the enumerator asks for a new behaviour (the bins here) first, so the first
    # models have one bin each; the others come after, and the run is still complete.
    spec = parse_scenario(TIMED, name="timed")
    for seed in range(3):
        enumerator = Enumerator(spec, config=SolverConfig(seed=seed))
        scenarios = list(enumerator.run(100, verify_workers=0))
        assert enumerator.stats.proved_complete
        bins = [tuple(sc.features["ego.v@0 in 5:25:5"]) for sc in scenarios]
        assert len(set(bins)) == 5
        assert len(scenarios) > 5  # timings within a bin exist
        assert len(set(bins[:5])) == 5
        assert len({sc.class_key for sc in scenarios}) == len(scenarios)


@pytest.mark.parametrize("budget", [1, 3_000])
def test_a_repeated_behaviour_is_held_back_until_no_new_one_is_left(
    budget: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    # With a tiny work budget every steered check gives up and the enumerator falls back to
    # asking for any new class, which may move as a model found before (here: the same speed
    # bin, another scene timing). Such models are held back: every new behaviour comes out
    # before the first repeat, and the run still emits every class.
    from tscenv.solve import enumerate as enumerate_module

    monkeypatch.setattr(enumerate_module, "CHECK_BUDGET", budget)
    spec = parse_scenario(TIMED, name="timed")
    reference = Enumerator(spec, config=SolverConfig(seed=0))
    classes = {sc.class_key for sc in reference.run(100, verify_workers=0)}
    for seed in range(2):
        enumerator = Enumerator(spec, config=SolverConfig(seed=seed))
        scenarios = list(enumerator.run(100, verify_workers=0))
        bins = [tuple(sc.features["ego.v@0 in 5:25:5"]) for sc in scenarios]
        assert len(set(bins[:5])) == 5  # the five bins first, whatever the budget
        assert {sc.class_key for sc in scenarios} == classes
        assert enumerator.stats.proved_complete and enumerator.stats.over_budget > 0
        assert enumerator.stats.held == len(scenarios) - 5 or budget > 1


def test_the_first_model_is_found_before_the_labels_and_features_are_added(
    small: object, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Issue 18.5: one first check carrying the canonical labels and the feature definitions can
    # be many times slower than solve's (the bundled left turn: 25 s against 5 s). The first
    # check is the scenario's constraints alone, then the labels, then the definitions.
    import z3

    sizes: list[int] = []
    real = z3.Solver.check

    def check(self: z3.Solver, *assumptions: z3.BoolRef) -> z3.CheckSatResult:
        sizes.append(len(self.assertions()))
        return real(self, *assumptions)

    monkeypatch.setattr(z3.Solver, "check", check)
    enumerator = Enumerator(small, config=SolverConfig(seed=3))  # type: ignore[arg-type]
    scenarios = list(enumerator.run(100, verify_workers=0))
    assert len(scenarios) == SMALL_CLASSES and enumerator.stats.proved_complete
    assert enumerator._enc is not None and enumerator._proj is not None
    with_labels = len(enumerator._enc.assertions())  # the constraints and the canonical labels
    definitions = len(enumerator._proj.definitions)
    assert sizes[0] < sizes[1] == with_labels  # first without the labels, then with them
    assert sizes[2] == with_labels + definitions  # and only then the feature definitions


def test_the_library_does_not_depend_on_the_verifier_processes(small: object) -> None:
    # Results are taken in model order: 0 (in this process), 1 or 2 verifier processes, with
    # siblings and blends (the solver then outruns one verifier), give the same scenarios.
    config = SolverConfig(seed=3, siblings=2, blends=2)
    runs = [
        list(Enumerator(small, config=config).run(8, verify_workers=w))  # type: ignore[arg-type]
        for w in (0, 1, 2)
    ]
    assert len(runs[0]) == 8 and runs[0] == runs[1] == runs[2]
    assert 1 <= verifier_processes() <= VERIFIERS
