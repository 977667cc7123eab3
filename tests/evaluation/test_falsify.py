"""Falsification: the search on fake episodes, the command line end to end, bad input."""

from __future__ import annotations

import csv
import json
import shlex
import signal
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import pytest

from tscenv.cli import main
from tscenv.data import bundled_scenario
from tscenv.errors import TscenvError
from tscenv.evaluation.falsify import (
    Falsifier,
    FalsifyConfig,
    FalsifyReport,
    binned,
    neighbourhood,
)
from tscenv.evaluation.falsify_play import play_scenario
from tscenv.evaluation.policy import agent_registry
from tscenv.replay.scenarios import resolve_spec
from tscenv.scenario.behaviour import scenario_behaviour
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import read_library
from tscenv.spec.scenario import ScenarioSpec

SPEED = "ego.v@0 in 4:34:2"
""" The ego's initial speed, a binned feature of the bundled overtaking [m/s] """
FAILING = (4.0, 10.0)
""" The fake agent crashes when the ego starts in [4, 10) m/s (bins 4, 6, 8) """
EVALUATIONS = 12
""" Episodes of a fake run """


def fake_play(sc: ConcreteScenario) -> Mapping[str, Any]:
    """An episode's last ``info`` for a fake agent that fails when the ego starts slowly."""
    lo = sc.features[SPEED][0]
    crashed = lo is not None and FAILING[0] <= float(lo) < FAILING[1]
    return {"success": not crashed, "crashed": crashed, "time": 12.0}


def no_agent(env: Any, seed: int) -> Any:
    raise AssertionError("a fake run makes no agent")


@pytest.fixture(scope="module")
def spec() -> ScenarioSpec:
    return resolve_spec("overtake")


def fake_run(
    spec: ScenarioSpec,
    play: Callable[[ConcreteScenario], Mapping[str, Any]] = fake_play,
    workers: int = 1,
) -> FalsifyReport:
    config = FalsifyConfig(budget=600.0, seed=0, max_evaluations=EVALUATIONS, workers=workers)
    return Falsifier(spec, no_agent, config, play=play).run()


@pytest.fixture(scope="module")
def report(spec: ScenarioSpec) -> FalsifyReport:
    return fake_run(spec)


def trace(report: FalsifyReport) -> list[tuple[str, Any, str | None, str]]:
    return [(o.scenario.id, o.scenario.features, o.mode, o.phase) for o in report.outcomes]


# ---------------------------------------------------------------- the search


def test_a_run_stops_at_max_evaluations_exactly(report: FalsifyReport) -> None:
    # A neighbourhood is enumerated a scenario at a time: the limit holds inside it too.
    assert len(report.outcomes) == EVALUATIONS
    assert report.stopped_by == "max_evaluations"
    assert [o.scenario.index for o in report.outcomes] == list(range(EVALUATIONS))


def _labels(sc: ConcreteScenario) -> tuple[object, ...]:
    """A scenario's scene timing and heading labels: what a sibling keeps of its failure."""
    headings = tuple(
        tuple(s.heading_interval_deg for s in actor.slices) for actor in sc.actors.values()
    )
    return sc.scene_of_slice, headings


def test_exploit_steps_stay_in_the_neighbourhood_of_a_failure(
    spec: ScenarioSpec, report: FalsifyReport
) -> None:
    exploit = [o for o in report.outcomes if o.phase == "exploit"]
    assert report.failures and exploit  # else the check below says nothing
    features = binned(spec, spec.features())
    for k, o in enumerate(report.outcomes):
        if o.phase != "exploit":
            continue
        earlier = [f.scenario for f in report.outcomes[:k] if f.mode is not None]
        boxes = [neighbourhood(spec, f, features)[1] for f in earlier]
        # The box is closed: a value on its upper edge lies in the next bin up.
        inside = [
            box
            for box in boxes
            if all(
                o.scenario.features[text][0] is not None
                and o.scenario.features[text][1] is not None
                and o.scenario.features[text][0] <= hi
                and o.scenario.features[text][1] >= lo
                for text, (lo, hi) in box.items()
            )
        ]
        # Or a sibling: the scene timing and heading labels of a failure (its convex cell).
        sibling = any(_labels(f) == _labels(o.scenario) for f in earlier)
        assert inside or sibling, (
            o.scenario.id,
            {f.text: o.scenario.features[f.text] for f in features},
        )
    # Near failures, the fake agent fails more often than on the explored scenarios.
    explored = [o for o in report.outcomes if o.phase == "explore"]
    rate = sum(o.mode is not None for o in exploit) / len(exploit)
    assert rate >= sum(o.mode is not None for o in explored) / len(explored)
    assert all(o.mode == "collision" for o in report.failures)


def test_without_failures_every_step_explores(spec: ScenarioSpec) -> None:
    run = fake_run(spec, play=lambda sc: {"success": True})
    assert len(run.outcomes) == EVALUATIONS
    assert {o.phase for o in run.outcomes} == {"explore"}
    assert run.failures == [] and run.distinct_failures(spec.quantities) == 0
    keys = {o.scenario.class_key for o in run.outcomes}
    assert len(keys) == EVALUATIONS  # the enumeration never repeats a class


def test_the_turns_and_the_neighbourhood_size_shape_the_search(
    spec: ScenarioSpec, report: FalsifyReport
) -> None:
    # The default turns: one explore step in three, four scenarios near each failure.
    assert {o.phase for o in report.outcomes} == {"explore", "exploit"}
    assert max(_runs(report, "exploit")) <= 2 * FalsifyConfig().neighbourhood

    def run(**options: int) -> FalsifyReport:
        config = FalsifyConfig(budget=600.0, max_evaluations=EVALUATIONS, **options)
        return Falsifier(spec, no_agent, config, play=fake_play).run()

    explore_only = run(explore_every=1)
    assert explore_only.failures  # failures waited, and still every step explored
    assert {o.phase for o in explore_only.outcomes} == {"explore"}
    small = run(neighbourhood=1)
    assert small.failures and "exploit" in {o.phase for o in small.outcomes}
    # Two exploit steps (one scenario each) between explore steps, at most.
    assert max(_runs(small, "exploit")) <= 2


def _runs(report: FalsifyReport, phase: str) -> list[int]:
    """The lengths of the runs of consecutive episodes of ``phase``."""
    runs, length = [0], 0
    for o in report.outcomes:
        length = length + 1 if o.phase == phase else 0
        runs.append(length)
    return runs


def test_one_seed_one_run(spec: ScenarioSpec, report: FalsifyReport) -> None:
    again = fake_run(spec)
    assert trace(again) == trace(report)
    assert again.exhausted == report.exhausted


def _pid_play(sc: ConcreteScenario) -> Mapping[str, Any]:
    import os

    return {**fake_play(sc), "pid": os.getpid()}


def test_workers_play_side_by_side_and_one_seed_and_k_give_one_run(
    spec: ScenarioSpec, report: FalsifyReport, monkeypatch: pytest.MonkeyPatch
) -> None:
    import os

    from tscenv.evaluation import falsify as falsify_module

    pids: list[int] = []
    record = falsify_module.Falsifier._record

    def keep_pid(self: Any, sc: Any, phase: Any, info: Mapping[str, Any], *rest: Any) -> None:
        pids.append(int(info["pid"]))
        record(self, sc, phase, info, *rest)

    monkeypatch.setattr(falsify_module.Falsifier, "_record", keep_pid)
    runs = [fake_run(spec, play=_pid_play, workers=2) for _ in range(2)]
    assert trace(runs[0]) == trace(runs[1])  # deterministic for a seed and K
    for run in runs:
        assert len(run.outcomes) == EVALUATIONS and run.stopped_by == "max_evaluations"
        assert [o.scenario.index for o in run.outcomes] == list(range(EVALUATIONS))
        assert run.failures and {o.phase for o in run.outcomes} == {"explore", "exploit"}
    assert os.getpid() not in pids and len(set(pids)) >= 2  # played in two other processes
    # Scenarios are chosen while earlier ones are played, so the search may differ from
    # K = 1's but stays in the same space: every scenario is a new class.
    assert len({o.scenario.class_key for o in runs[0].outcomes}) == EVALUATIONS


def test_ctrl_c_keeps_what_was_found(spec: ScenarioSpec) -> None:
    calls: list[ConcreteScenario] = []

    def play(sc: ConcreteScenario) -> Mapping[str, Any]:
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(sc)
        return fake_play(sc)

    run = fake_run(spec, play=play)
    assert run.stopped_by == "interrupted"
    assert [o.scenario.id for o in run.outcomes] == [sc.id for sc in calls]
    assert run.seconds > 0


def test_an_agents_env_overrides_reach_the_env(spec: ScenarioSpec, report: FalsifyReport) -> None:
    agents = agent_registry()
    sc = report.outcomes[0].scenario

    def oracle(env: Any, seed: int) -> Any:
        return agents.make_agent("oracle", env, seed=seed)

    with pytest.raises(TscenvError, match="ContinuousAction"):
        play_scenario(spec, sc, oracle)
    info = play_scenario(spec, sc, oracle, env_overrides=agents.env_overrides("oracle", spec))
    assert info["success"] and not info["crashed"]  # the oracle drives the plan


# ---------------------------------------------------------------- the command line


def _falsify(out: Path, *extra: str, agent: str = "overtaker", scenario: str = "overtake") -> int:
    return main(["falsify", scenario, "--agent", agent, "--budget", "300", "-o", str(out), *extra])


def test_found_failures_are_verified_and_fail_again(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert _falsify(out, "--max-evaluations", "6", "-q") == 0
    printed = capsys.readouterr()
    assert {p.name for p in out.iterdir()} == {
        "failures.jsonl",
        "summary.json",
        "failures.png",
        "report.md",
    }
    summary = json.loads((out / "summary.json").read_text())
    failures = read_library(out / "failures.jsonl")
    assert summary["evaluated"] == 6 and summary["stopped_by"] == "max_evaluations"
    assert failures and summary["failures"] == len(failures)
    spec = resolve_spec("overtake")
    behaviours = {scenario_behaviour(sc, spec.quantities).key for sc in failures}
    assert summary["distinct_failure_behaviours"] == len(behaviours)
    modes = [sc.extra["failure"]["mode"] for sc in failures]
    assert sorted(summary["failure_modes"]) == sorted(set(modes))
    assert "6 scenarios played" in printed.out and "failures.png" in printed.out
    assert (out / "failures.png").read_bytes().startswith(b"\x89PNG")
    assert "failures.jsonl" in (out / "report.md").read_text()

    library = str(out / "failures.jsonl")
    assert main(["verify", library, "--spec", str(bundled_scenario("overtake"))]) == 0
    assert "0 failed" in capsys.readouterr().out

    replay = tmp_path / "replay"
    argv = ["evaluate", "--env", "TSCOvertake-v0", "--library", library, "--split", "all"]
    argv += ["--agent", "overtaker", "--episodes", str(len(failures)), "-o", str(replay), "-q"]
    assert main(argv) == 0
    with (replay / "episodes.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert sorted(r["scenario_id"] for r in rows) == sorted(sc.id for sc in failures)
    assert [r["success"] for r in rows] == ["False"] * len(failures)


@pytest.mark.parametrize("how", ["sigint", "keyboard-interrupt"])
def test_an_interrupted_run_writes_what_it_found(
    how: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # A real SIGINT asks the search to stop after the episode it arrives in; a
    # KeyboardInterrupt (a second Ctrl-C) stops it at once, that episode unrecorded.
    played: list[ConcreteScenario] = []

    def play(_player: Any, sc: ConcreteScenario) -> Mapping[str, Any]:
        if len(played) == 2:
            if how == "keyboard-interrupt":
                raise KeyboardInterrupt
            signal.raise_signal(signal.SIGINT)
        played.append(sc)
        return {"success": False, "violation": "always: a made-up violation", "time": 3.0}

    monkeypatch.setattr("tscenv.evaluation.falsify_play.ScenarioPlayer.__call__", play)
    out = tmp_path / "run"
    before = signal.getsignal(signal.SIGINT)
    assert _falsify(out, "-q") == 130
    assert signal.getsignal(signal.SIGINT) is before  # the handler is put back
    assert "interrupted" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stopped_by"] == "interrupted" and summary["evaluated"] == len(played)
    assert len(played) == (3 if how == "sigint" else 2)
    failures = read_library(out / "failures.jsonl")
    assert [sc.id for sc in failures] == [sc.id for sc in played]
    assert {sc.extra["failure"]["mode"] for sc in failures} == {"always"}
    assert (out / "failures.png").is_file() and (out / "report.md").is_file()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no staging folder left


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--agent", "nope"], "unknown agent 'nope'"),
        (["--agent", "{tmp}/missing/model.zip"], "no such model file"),
        (["--scenario", "{tmp}/missing.yaml"], "neither a bundled scenario"),
        (["--scenario", "overtak"], "did you mean 'overtake'?"),
        (["--scenario", "left_turn"], "straight road"),
        (["--output", "{tmp}/file.txt"], "is a file"),
    ],
)
def test_bad_input_exits_2_before_any_work(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file.txt").write_text("not a folder\n")
    given = dict(zip(argv[::2], (a.format(tmp=tmp_path) for a in argv[1::2]), strict=True))
    out = Path(given.get("--output", str(tmp_path / "run")))
    code = _falsify(
        out,
        "-q",
        agent=given.get("--agent", "overtaker"),
        scenario=given.get("--scenario", "overtake"),
    )
    err = capsys.readouterr().err
    assert code == 2, err
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()  # nothing was started


def test_a_run_records_its_settings_and_the_command_that_repeats_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    options = ["--explore-every", "1", "--neighbourhood-size", "2", "--blends", "3"]
    assert _falsify(out, *options, "--max-evaluations", "2", "-q", agent="idle") == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"] == {
        "neighbourhoods": "box",
        "neighbourhood_size": 2,
        "blends": 3,
        "explore_every": 1,
        "workers": 1,
        "max_evaluations": 2,
    }
    assert summary["evaluated"] == summary["explored"] == 2  # explore only
    report = (out / "report.md").read_text()
    command = report.split("The same search again: `", 1)[1].split("`", 1)[0]
    argv = shlex.split(command.replace("DIR", str(tmp_path / "again")))
    assert argv[:3] == ["tscenv", "falsify", "overtake"]  # as the command line named it
    capsys.readouterr()
    assert main([*argv[1:], "-q"]) == 0
    again = json.loads((tmp_path / "again" / "summary.json").read_text())
    assert again["settings"] == summary["settings"] and again["seed"] == summary["seed"]
    assert again["evaluated"] == summary["evaluated"]


@pytest.mark.parametrize("flag", ["--neighbourhood-size", "--explore-every"])
@pytest.mark.parametrize("value", ["0", "-2", "1000000", "many"])
def test_search_settings_must_be_small_positive_numbers(
    flag: str, value: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["falsify", "overtake", "--agent", "idle", "--budget", "5", flag, value]
    with pytest.raises(SystemExit) as info:
        main([*argv, "-o", str(tmp_path / "run")])
    assert info.value.code == 2
    assert flag in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("workers", ["0", "-1", "100000", "two"])
def test_workers_must_be_a_small_positive_number(
    workers: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["falsify", "overtake", "--agent", "idle", "--budget", "5", "--workers", workers]
    with pytest.raises(SystemExit) as info:
        main([*argv, "-o", str(tmp_path / "run")])
    assert info.value.code == 2
    assert "--workers" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("budget", ["0", "-5", "inf", "soon"])
def test_a_budget_must_be_a_positive_number(
    budget: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["falsify", "overtake", "--agent", "idle", "--budget", budget, "-o", str(tmp_path)]
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "--budget" in capsys.readouterr().err


def test_neighbourhoods_go_to_the_kind_that_fails_more_often(spec: ScenarioSpec) -> None:
    config = FalsifyConfig(budget=1.0, kinds="adaptive")
    falsifier = Falsifier(spec, no_agent, config, play=fake_play)
    # Each kind twice, in turn, before any rate is known.
    assert [falsifier._next_kind() for _ in range(4)] == ["cell", "box", "cell", "box"]
    falsifier.report.tries = {"cell": [1, 8], "box": [6, 8]}
    # The box fails more often: it gets the neighbourhoods, but every fourth (the 8th, 12th)
    # goes to the cell, which keeps being measured.
    kinds = [falsifier._next_kind() for _ in range(8)]
    assert kinds == ["box", "box", "box", "cell", "box", "box", "box", "cell"]
    falsifier.report.tries = {"cell": [7, 8], "box": [6, 8]}
    assert falsifier._next_kind() == "cell"


@pytest.mark.parametrize("kinds", ["cell", "adaptive"])
def test_cell_neighbourhoods_are_siblings_of_a_failure_and_are_counted(
    spec: ScenarioSpec, kinds: str
) -> None:
    config = FalsifyConfig(budget=600.0, seed=0, max_evaluations=EVALUATIONS, kinds=kinds)  # type: ignore[arg-type]
    report = Falsifier(spec, no_agent, config, play=fake_play).run()
    assert len(report.outcomes) == EVALUATIONS
    exploit = [o for o in report.outcomes if o.phase == "exploit"]
    assert exploit and report.tries["cell"][1] > 0
    # Every exploit scenario is counted under the kind of its neighbourhood.
    assert sum(played for _, played in report.tries.values()) == len(exploit)
    assert sum(failed for failed, _ in report.tries.values()) == sum(
        o.mode is not None for o in exploit
    )
    if kinds == "cell":
        failures = [o.scenario for o in report.outcomes if o.mode is not None]
        siblings = [o for o in exploit if any(_labels(f) == _labels(o.scenario) for f in failures)]
        assert siblings  # the cell's siblings keep a failure's scene timing and labels
    assert len({o.scenario.class_key for o in report.outcomes}) == EVALUATIONS


def test_cell_neighbourhoods_play_blends_of_a_failure_and_its_siblings(
    spec: ScenarioSpec, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tscenv.solve.enumerate import Enumerator

    blended: list[str] = []
    original = Enumerator._blend_scenario

    def record(self: Enumerator, *args: Any) -> ConcreteScenario:
        sc = original(self, *args)
        blended.append(sc.class_key)
        return sc

    monkeypatch.setattr(Enumerator, "_blend_scenario", record)
    evaluations = 24
    config = FalsifyConfig(
        budget=600.0, seed=0, max_evaluations=evaluations, kinds="cell", blends=6
    )
    report = Falsifier(spec, no_agent, config, play=fake_play).run()
    assert len(report.outcomes) == evaluations
    played = {o.scenario.class_key: o for o in report.outcomes}
    blends = [played[k] for k in blended if k in played]
    assert blends and all(o.phase == "exploit" for o in blends)
    failures = [o.scenario for o in report.outcomes if o.mode is not None]
    # A blend keeps the scene timing and labels of the failure whose cell it blends.
    assert all(any(_labels(f) == _labels(o.scenario) for f in failures) for o in blends)
    assert len({o.scenario.class_key for o in report.outcomes}) == evaluations
    with pytest.raises(ValueError, match="blends"):
        FalsifyConfig(blends=-1)


def test_falsify_refuses_an_unknown_kind_of_neighbourhood() -> None:
    with pytest.raises(ValueError, match="kinds"):
        FalsifyConfig(kinds="sphere")  # type: ignore[arg-type]


def test_the_help_names_the_configs_defaults(capsys: pytest.CaptureFixture[str]) -> None:
    # The command line leaves unset options to FalsifyConfig; its help states their defaults.
    with pytest.raises(SystemExit):
        main(["falsify", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    defaults = FalsifyConfig()
    assert f"besides a cell's blends (default {defaults.neighbourhood})" in text
    assert f"search near failures (default {defaults.explore_every};" in text
