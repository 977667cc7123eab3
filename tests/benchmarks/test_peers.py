"""The peers benchmark: its judge, behaviour counting, peers, and sampling of solver output."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from benchmarks import peers
from benchmarks.peer_generators import (
    DT,
    SHIPPED,
    LeftTurn,
    generators,
    horizon,
    idm,
    speed_range,
    tuned_constants,
)
from benchmarks.peer_judge import (
    GRID,
    Grid,
    Judge,
    _canonical_split,
    _furthest_scene,
    sample_concrete,
)
from benchmarks.peer_trace import Trace, run_generators
from benchmarks.peers import SETUPS, GridEnumeration, sweep_grid
from tscenv.data import bundled_scenario
from tscenv.scenario.behaviour import scenario_behaviour
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.solve.enumerate import Enumerator
from tscenv.solve.sweep import parse_axis
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify.states import SampledActor


@pytest.fixture(scope="module")
def spec() -> ScenarioSpec:
    return load_scenario(bundled_scenario("overtake"))


@pytest.fixture(scope="module")
def left_turn() -> ScenarioSpec:
    return load_scenario(bundled_scenario("left_turn"))


@pytest.fixture(scope="module")
def model(spec: ScenarioSpec) -> ConcreteScenario:
    """The first model of the overtaking's all-SMT enumeration."""
    (sc,) = Enumerator(spec, config=SolverConfig(seed=0, timeout=60.0)).run(1)
    return sc


def _smooth(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return np.asarray(u**3 * (10 - 15 * u + 6 * u**2), dtype=np.float64)


def overtaking(
    spec: ScenarioSpec,
    *,
    acc: float = 0.8,
    cut_back: bool = True,
    gap: float = 20.0,
    pull_out: float = 4.0,
    v0: float = 12.0,
) -> dict[str, SampledActor]:
    """A hand-made overtaking: ego at ``v0`` behind other at 12 m/s, speeds up to 22 m/s at
    ``acc``, changes lane over 5 s from t = ``pull_out``, and cuts back in over 5 s from 22 s."""
    ego_p = next(a.params for a in spec.actors if a.name == "ego")
    other_p = next(a.params for a in spec.actors if a.name == "other")
    t = np.arange(round(spec.time.max_slices * spec.time.slice_duration / DT) + 1) * DT
    speed = np.minimum(v0 + acc * np.clip(t - 2.0, 0.0, None), 22.0)
    x = 20.0 + np.concatenate([[0.0], np.cumsum((speed[1:] + speed[:-1]) / 2 * DT)])
    back = _smooth((t - 22.0) / 5.0) if cut_back else 0.0
    y = -1.5 + 3.0 * (_smooth((t - pull_out) / 5.0) - back)
    dx, dy = np.gradient(x, DT), np.gradient(y, DT)
    ego = SampledActor.of(ego_p, t=t, x=x, y=y, heading=np.arctan2(dy, dx), speed=np.hypot(dx, dy))
    x0 = 20.0 + ego_p.wheelbase + ego_p.front_overhang + other_p.rear_overhang + gap
    other = SampledActor.of(other_p, t=t, x=x0 + 12.0 * t, y=-1.5, heading=0.0, speed=12.0)
    return {"ego": ego, "other": other}


def left_turn_run(
    spec: ScenarioSpec, *, t_go: float = 11.0, x_other: float = 30.0, v_other: float = 5.0
) -> dict[str, SampledActor]:
    """A hand-made left turn: ego stops at x = -8 at 7.7 s and moves off at ``t_go``; the
    oncoming car drives at ``v_other`` from ``x_other``."""
    p = spec.actor("ego").params
    t = horizon(spec)
    turn = LeftTurn(
        x0=-60.0,
        y_lane=-1.5,
        x_exit=1.5,
        radius=4.5,
        v0=10.0,
        t_brake=2.7,
        brake=2.0,
        t_go=t_go,
        acc=1.0,
        v_turn=3.0,
    )
    other = SampledActor.of(
        spec.actor("other").params,
        t=t,
        x=x_other - v_other * t,
        y=1.5,
        heading=math.pi,
        speed=v_other,
    )
    return {"ego": turn.actor(p, t), "other": other}


def _count(spec: ScenarioSpec, runs: list[dict[str, SampledActor]]) -> dict[str, Any]:
    """Judge ``runs`` as one generator's attempts; return the behaviour table's row."""
    grid = Grid(axes=[parse_axis(text, spec) for text in SETUPS[spec.name].grid])
    trace = Trace("t", attempts=len(runs))
    run_generators([(trace, iter(runs))], 0.0, Judge(spec), grid)
    return trace.row(0.0, grid)


def test_hand_made_overtaking_passes(spec: ScenarioSpec) -> None:
    verdict = Judge(spec).check(overtaking(spec))
    assert verdict.valid, verdict.reason
    assert verdict.scenes is not None and verdict.scenes.endswith(",lead")
    assert len(verdict.scenes.split(",")) == spec.time.max_slices
    assert verdict.behaviour is not None and verdict.key == verdict.behaviour.key
    assert Judge(spec).failures(overtaking(spec)) == []


@pytest.mark.parametrize(
    ("kwargs", "reason"),
    [
        ({"acc": 2.0}, "acceleration(ego)"),
        ({"cut_back": False}, "scenes(no lead after cut_in)"),
        ({"gap": 0.5}, "overlap"),
    ],
)
def test_invalid_overtakings_fail(spec: ScenarioSpec, kwargs: dict[str, Any], reason: str) -> None:
    verdict = Judge(spec).check(overtaking(spec, **kwargs))
    assert not verdict.valid and verdict.key is None and verdict.scenes is None
    assert verdict.reason == reason


def test_behaviour_is_the_lanes_every_second_speeds_and_gap(spec: ScenarioSpec) -> None:
    b = Judge(spec).behaviour(overtaking(spec))
    (ego, lanes), (other, other_lanes) = b.lanes
    assert (ego, other) == ("ego", "other")
    assert len(lanes) == len(other_lanes) == 41  # t = 0, 1, ..., 40 s
    assert set(other_lanes) == {"0"}
    assert lanes[0] == "0" and lanes[10] == "1" and lanes[-1] == "0"
    assert dict(b.speeds) == {"ego": 6, "other": 6}  # 12 m/s, bins of 2 m/s
    assert dict(b.gaps) == {"gap": 2}  # the named gap, 20 m, bins of 10 m


def test_same_motion_counts_once_another_lane_pattern_twice(spec: ScenarioSpec) -> None:
    same = overtaking(spec, v0=12.5, pull_out=4.05)  # same bins, same lanes every second
    other_lanes = overtaking(spec, pull_out=5.0)  # in the left lane a second later
    assert Judge(spec).key(same) == Judge(spec).key(overtaking(spec))
    row = _count(spec, [overtaking(spec), same, other_lanes, overtaking(spec, gap=0.5)])
    assert row["attempts"] == 4 and row["valid"] == 3
    assert row["distinct_behaviours"] == 2 and row["lane_patterns"] == 2
    assert row["distinct_per_valid"] == pytest.approx(2 / 3)
    assert row["rejections"] == {"overlap": 1}


def test_same_motion_with_other_solver_labels_counts_once(
    spec: ScenarioSpec, model: ConcreteScenario
) -> None:
    relabelled = dataclasses.replace(model, id="other-id", index=7, class_key="scenes=relabelled")
    assert relabelled.class_key != model.class_key
    row = _count(spec, [sample_concrete(model), sample_concrete(relabelled)])
    assert row["valid"] == 2 and row["distinct_behaviours"] == 1 and row["scene_patterns"] == 1


def test_judge_behaviour_of_a_model_is_its_scenario_behaviour(
    spec: ScenarioSpec, model: ConcreteScenario
) -> None:
    verdict = Judge(spec).check(sample_concrete(model))
    assert verdict.valid, verdict.reason
    assert verdict.behaviour == scenario_behaviour(model, spec.quantities)


def test_hand_made_left_turn_passes(left_turn: ScenarioSpec) -> None:
    verdict = Judge(left_turn).check(left_turn_run(left_turn))
    assert verdict.valid, verdict.reason
    assert verdict.scenes == "yield,yield,yield,turn,turn,turn,leave,leave"
    assert verdict.behaviour is not None
    lanes = dict(verdict.behaviour.lanes)
    assert len(lanes["ego"]) == 25  # t = 0, 1, ..., 24 s
    assert lanes["ego"][0] == "west_in" and lanes["ego"][-1] == "north_out"
    assert "crossing" in lanes["ego"] and "crossing" in lanes["other"]
    assert lanes["other"][0] == "east_in" and lanes["other"][-1] == "west_out"
    # No named gap on the left turn: B.x - A.x, 90 m - 60 m, bins of 10 m.
    assert dict(verdict.behaviour.gaps) == {"other.x-ego.x": 9}


@pytest.mark.parametrize(
    ("kwargs", "reason"),
    [
        # Moving off while the oncoming car is in the crossing: the bodies meet.
        ({"t_go": 7.7, "x_other": 60.0}, "overlap"),
        # Moving off before it has passed, missing it: the ego leaves its lane too early.
        ({"t_go": 7.7, "x_other": 50.0}, "scenes(no turn after yield)"),
        # Fast enough to leave the road before the end.
        ({"v_other": 9.0}, "road(other)"),
    ],
)
def test_left_turn_judge_rejects_a_turn_across_the_oncoming_car(
    left_turn: ScenarioSpec, kwargs: dict[str, float], reason: str
) -> None:
    verdict = Judge(left_turn).check(left_turn_run(left_turn, **kwargs))
    assert verdict.reason == reason


def test_left_turn_path_and_speed_profile(left_turn: ScenarioSpec) -> None:
    ego = left_turn_run(left_turn)["ego"]
    # Stopped at the line x = -8 from 7.7 s until it moves off at 11 s.
    stopped = (ego.t > 7.75) & (ego.t < 11.0)
    np.testing.assert_allclose(ego.speed[stopped], 0.0, atol=1e-12)
    np.testing.assert_allclose(ego.x[stopped], -8.0, atol=1e-9)
    # Ends heading north at speed 3 in the exit lane's centre.
    assert ego.heading[-1] == pytest.approx(math.pi / 2)
    assert ego.x[-1] == pytest.approx(1.5) and ego.speed[-1] == pytest.approx(3.0)
    # Positions are the integral of the speed.
    ds = np.hypot(np.diff(ego.x), np.diff(ego.y))
    np.testing.assert_allclose(ds, (ego.speed[1:] + ego.speed[:-1]) / 2 * DT, atol=0.02)


@pytest.mark.parametrize("variant", ["shipped", "tuned"])
def test_idm_runs_are_judged(spec: ScenarioSpec, variant: str) -> None:
    ego_p = next(a.params for a in spec.actors if a.name == "ego")
    constants = SHIPPED if variant == "shipped" else tuned_constants(ego_p, spec.road.lane_width)
    rng = np.random.default_rng(0)
    judge = Judge(spec)
    verdicts = []
    for _ in range(6):
        run = idm(rng, spec, constants)
        ego, other = run["ego"], run["other"]
        assert len(ego) == len(other) == 401
        np.testing.assert_allclose(ego.t, np.arange(401) * DT)
        # Rear-axle reference: the ego starts at ego.x@0 == 20 in the right lane's centre.
        assert ego.x[0] == pytest.approx(20.0)
        assert ego.y[0] == pytest.approx(-1.5)
        # The other car keeps its lane and its speed, in the scenario's allowed range.
        lo, hi = speed_range(spec, "other")
        assert lo <= other.speed[0] <= hi
        np.testing.assert_allclose(other.speed, other.speed[0])
        np.testing.assert_allclose(other.y, -1.5, atol=1e-9)
        np.testing.assert_allclose(np.diff(other.x), other.speed[0] * DT, rtol=1e-9)
        verdicts.append(judge.check(run))
    if variant == "shipped":
        assert not any(v.valid for v in verdicts)
        assert all("(ego)" in v.reason for v in verdicts)
    else:
        assert any(v.valid for v in verdicts)


@pytest.mark.parametrize("name", ["overtake", "left_turn"])
def test_peers_are_deterministic(name: str) -> None:
    spec = load_scenario(bundled_scenario(name))
    for make in generators(spec).values():
        a = make(np.random.default_rng(3), spec)
        b = make(np.random.default_rng(3), spec)
        for actor in a:
            np.testing.assert_array_equal(a[actor].x, b[actor].x)
            np.testing.assert_array_equal(a[actor].heading, b[actor].heading)


def test_left_turn_peers_produce_valid_distinct_runs(left_turn: ScenarioSpec) -> None:
    assert list(generators(left_turn)) == ["naive", "strong", "gap-acceptance"]
    judge = Judge(left_turn)
    for name, make in generators(left_turn).items():
        rng = np.random.default_rng(0)
        runs = [make(rng, left_turn) for _ in range(40)]
        for run in runs:
            assert len(run["ego"]) == len(run["other"]) == 241
        verdicts = [judge.check(run) for run in runs]
        valid = [v.key for v in verdicts if v.valid]
        if name == "naive":
            assert not valid
        else:
            # The strong peers: valid runs, each another behaviour; the oncoming car on the road.
            assert valid and len(set(valid)) == len(valid)
            assert not any(v.reason == "road(other)" for v in verdicts)


def test_oncoming_peers_are_deterministic_and_the_timed_one_finds_its_gaps() -> None:
    spec = load_scenario(SETUPS["overtake_oncoming"].path)
    assert list(generators(spec)) == ["naive", "strong", "timed"]
    judge = Judge(spec)
    valid: dict[str, list[str]] = {}
    for name, make in generators(spec).items():
        a, b = make(np.random.default_rng(3), spec), make(np.random.default_rng(3), spec)
        assert set(a) == {"ego", "other", "front", "oncoming"}
        for actor in a:
            np.testing.assert_array_equal(a[actor].x, b[actor].x)
        rng = np.random.default_rng(0)
        verdicts = [judge.check(make(rng, spec)) for _ in range(60)]
        valid[name] = [v.key for v in verdicts if v.valid and v.key is not None]
        # The oncoming car is drawn to stay on the road, in its lane, heading west.
        if name != "naive":
            assert not any(v.reason == "road(oncoming)" for v in verdicts)
    # Independent draws rarely make a valid run; placing the lane changes from the traffic does.
    assert not valid["naive"]
    assert len(valid["timed"]) > 3 * max(1, len(valid["strong"]))
    assert len(set(valid["timed"])) == len(valid["timed"])


def test_generators_know_only_their_scenarios() -> None:
    with pytest.raises(KeyError, match="no peers for scenario 'parking'"):
        generators(load_scenario(bundled_scenario("parking")))


def test_solver_models_pass_the_judge(model: ConcreteScenario, spec: ScenarioSpec) -> None:
    actors = sample_concrete(model)
    assert len(actors["ego"]) == 401
    assert np.all(np.diff(actors["ego"].t) > 0)
    verdict = Judge(spec).check(actors)
    assert verdict.valid, verdict.reason


@pytest.mark.slow
def test_left_turn_models_pass_the_judge_each_another_behaviour(left_turn: ScenarioSpec) -> None:
    models = list(Enumerator(left_turn, config=SolverConfig(seed=0, timeout=120.0)).run(2))
    judge = Judge(left_turn)
    verdicts = [judge.check(sample_concrete(sc)) for sc in models]
    assert all(v.valid for v in verdicts), [v.reason for v in verdicts]
    for v, sc in zip(verdicts, models, strict=True):
        assert v.behaviour == scenario_behaviour(sc, left_turn.quantities)
    assert len({v.key for v in verdicts}) == 2


def test_grid_cell_of_a_run(spec: ScenarioSpec) -> None:
    grid = Grid(axes=[parse_axis(text, spec) for text in GRID])
    run = overtaking(spec, gap=20.0)
    assert grid.values(run) == pytest.approx([12.0, 20.0])
    assert grid.cell(run) == (1, 1)
    assert grid.in_cell(run, (1, 1)) and not grid.in_cell(run, (2, 1))
    assert grid.cell(overtaking(spec, gap=80.0)) is None


def test_left_turn_grid_cell(left_turn: ScenarioSpec) -> None:
    grid = Grid(axes=[parse_axis(text, left_turn) for text in SETUPS["left_turn"].grid])
    assert grid.values(left_turn_run(left_turn)) == pytest.approx([5.0, 90.0])
    assert grid.cell(left_turn_run(left_turn)) == (1, 2)


def test_scene_split_and_reach() -> None:
    holds = np.array([[1, 1, 0, 0], [0, 1, 1, 1]], dtype=bool)
    assert _canonical_split(holds) == [0, 1, 1, 1]
    stuck = np.array([[1, 1, 1, 1], [0, 0, 0, 0]], dtype=bool)
    assert _canonical_split(stuck) is None
    assert _furthest_scene(stuck) == 0
    assert _furthest_scene(~stuck) == -1


def test_grid_cell_counts_a_rounded_edge_value_on_the_edge(spec: ScenarioSpec) -> None:
    grid = Grid(axes=[parse_axis(text, spec) for text in GRID])
    # A solver model's gap of exactly 15 m samples a few ulps short of it.
    run = overtaking(spec, gap=15.0 - 1e-14)
    assert grid.values(run)[1] < 15.0
    assert grid.cell(run) == (1, 1)
    assert grid.cell(overtaking(spec, gap=15.0 - 1e-6)) == (1, 0)


def test_grid_features_are_the_axes_binned(spec: ScenarioSpec) -> None:
    grid = Grid(axes=[parse_axis(text, spec) for text in GRID])
    features = grid.features(spec)
    assert [f.text for f in features] == [
        "other.v@0 in 8:32:4",
        "other.rear@0 - ego.front@0 in 0:75:15",
    ]
    record: dict[str, list[float | None]] = {
        features[0].text: [12.0, 16.0],
        features[1].text: [60.0, 75.0],
    }
    assert grid.encoded_cell(features, record) == (1, 4)
    record[features[1].text] = [75.0, None]
    assert grid.encoded_cell(features, record) is None


def test_row_counts_behaviours_in_the_attempts_and_the_budget() -> None:
    grid = Grid(axes=[], feasible={(0,), (1,)})
    trace = Trace("t", attempts=4)
    trace.times = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0]
    trace.keys = ["a", None, "a", "b", "c", "d"]
    trace.scenes = ["s", None, "s", "s", "u", "v"]
    trace.lanes = ["l", None, "l", "m", "m", "m"]
    trace.cells = [(0,), None, (0,), None, (1,), (1,)]
    row = trace.row(4.5, grid)
    assert row["attempts"] == 4 and row["valid"] == 3
    assert row["distinct_behaviours"] == 2  # among the first 4 attempts
    assert row["distinct_per_valid"] == pytest.approx(2 / 3)
    assert row["behaviours_per_second"] == pytest.approx(2 / 3.0)
    assert row["behaviours_in_budget"] == 3  # a, b, c by 4.5 s
    assert row["first_valid_s"] == 0.5
    assert row["scene_patterns"] == 1 and row["lane_patterns"] == 2
    assert row["cells_hit"] == 1 and row["cells_share"] == pytest.approx(0.5)


def test_grid_row_times_and_budget() -> None:
    grid = Grid(axes=[], feasible={(0,), (1,), (2,), (3,)})
    trace = Trace("t", attempts=4)
    trace.times = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0]
    trace.keys = ["a", None, "b", "c", "d", "e"]
    trace.cells = [(0,), None, (0,), None, (1,), (2,)]
    row = trace.grid_row(4.5, grid)
    assert row["attempts"] == 4
    assert row["cells"] == 1  # among the first 4 attempts
    assert row["grid_distinct_per_second"] == pytest.approx(1 / 3.0)
    assert row["cells_in_budget"] == 2
    assert row["time_to"] == {"25%": 0.5, "50%": 4.0, "100%": None}
    assert row["valid_outside_grid"] == 1
    assert row["complete"] is None


def test_one_scenario_keeps_the_others_results(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import benchmarks.common

    monkeypatch.setattr(benchmarks.common, "RESULTS", tmp_path)
    calls: list[tuple[str, dict[str, Any]]] = []

    def fake(setup: peers.Setup, **kwargs: Any) -> dict[str, Any]:
        calls.append((setup.scenario, kwargs))
        return {"ran": setup.scenario, **kwargs}

    monkeypatch.setattr(peers, "run_scenario", fake)
    assert peers.main(["--quick", "--scenario", "left_turn"]) == 0
    assert calls == [
        ("left_turn", {"attempts": 200, "models": 2, "budget": 2.0, "seed": 0, "quick": True})
    ]
    peers.main(["--scenario", "overtake", "--budget", "5", "--models", "7"])
    assert calls[-1][1]["models"] == 7 and calls[-1][1]["budget"] == 5.0
    assert calls[-1][1]["attempts"] == 1000
    data = json.loads((tmp_path / "peers.json").read_text(encoding="utf-8"))
    assert list(data["scenarios"]) == ["overtake", "left_turn"]
    assert data["scenarios"]["left_turn"]["quick"] is True


TINY_GRID = ("other.v@0=20:32:4", "other.rear@0 - ego.front@0=0:30:15")
""" Six cells, the two at 28-32 m/s infeasible (the other car drives at most 25 m/s) """


@pytest.mark.slow
def test_grid_enumeration_finds_the_sweeps_cells_and_ends_complete(spec: ScenarioSpec) -> None:
    grid = sweep_grid(spec, 0, TINY_GRID)
    assert grid.feasible == {(0, 0), (0, 1), (1, 0), (1, 1)}
    assert grid.infeasible == 2 and grid.witnesses.keys() == grid.feasible
    on_grid = GridEnumeration(spec, grid, 1000, SolverConfig(seed=0, timeout=60.0))
    run_generators([(on_grid.trace, on_grid.runs())], 0.0, Judge(spec), grid)
    summary = on_grid.summary()
    assert summary["complete"] and summary["stopped_by"] == "complete"
    assert on_grid.trace.complete is True
    assert {tuple(c) for c in summary["judged_cells"]} == grid.feasible
    assert {tuple(c) for c in summary["encoded_cells"]} == grid.feasible
    assert summary["encoded_cell_mismatches"] == 0
    assert summary["judge_rejected"] == 0
    # One model per feasible cell, the rest in the open outer bins, all keys distinct.
    assert summary["models"] == len(grid.feasible) + summary["open_bin_models"]
    keys = [key for key, _ in on_grid.notes]
    assert len(set(keys)) == len(keys) == summary["models"]
    row = on_grid.trace.grid_row(1e9, grid)
    assert row["cells"] == row["cells_in_budget"] == len(grid.feasible)
    assert row["time_to"]["100%"] is not None
