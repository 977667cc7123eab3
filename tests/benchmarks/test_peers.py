"""The peers benchmark's judge, its IDM/MOBIL peer, and its sampling of solver output."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.peer_generators import (
    DT,
    SHIPPED,
    generators,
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
from benchmarks.peers import GridEnumeration, Trace, run_generators, sweep_grid
from tscenv.data import bundled_scenario
from tscenv.solve.enumerate import Enumerator
from tscenv.solve.sweep import parse_axis
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify.semantics import SampledActor


@pytest.fixture(scope="module")
def spec() -> ScenarioSpec:
    return load_scenario(bundled_scenario("overtake"))


def _smooth(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return np.asarray(u**3 * (10 - 15 * u + 6 * u**2), dtype=np.float64)


def overtaking(
    spec: ScenarioSpec, *, acc: float = 0.8, cut_back: bool = True, gap: float = 20.0
) -> dict[str, SampledActor]:
    """A hand-made overtaking: ego at 12 m/s behind other at 12 m/s, speeds up to 22 m/s at
    ``acc``, changes lane over 5 s from t = 4 s, and cuts back in over 5 s from t = 22 s."""
    ego_p = next(a.params for a in spec.actors if a.name == "ego")
    other_p = next(a.params for a in spec.actors if a.name == "other")
    t = np.arange(round(spec.time.max_slices * spec.time.slice_duration / DT) + 1) * DT
    speed = np.minimum(12.0 + acc * np.clip(t - 2.0, 0.0, None), 22.0)
    x = 20.0 + np.concatenate([[0.0], np.cumsum((speed[1:] + speed[:-1]) / 2 * DT)])
    y = -1.5 + 3.0 * (_smooth((t - 4.0) / 5.0) - (_smooth((t - 22.0) / 5.0) if cut_back else 0.0))
    dx, dy = np.gradient(x, DT), np.gradient(y, DT)
    ego = SampledActor.of(ego_p, t=t, x=x, y=y, heading=np.arctan2(dy, dx), speed=np.hypot(dx, dy))
    x0 = 20.0 + ego_p.wheelbase + ego_p.front_overhang + other_p.rear_overhang + gap
    other = SampledActor.of(other_p, t=t, x=x0 + 12.0 * t, y=-1.5, heading=0.0, speed=12.0)
    return {"ego": ego, "other": other}


def test_hand_made_overtaking_passes(spec: ScenarioSpec) -> None:
    key, reason = Judge(spec).check(overtaking(spec))
    assert key is not None, reason
    assert key.startswith("scenes=") and key.split(";")[0].endswith(",lead")
    assert Judge(spec).failures(overtaking(spec)) == []


@pytest.mark.parametrize(
    ("kwargs", "reason"),
    [
        ({"acc": 2.0}, "acceleration(ego)"),
        ({"cut_back": False}, "scenes(no lead after cut_in)"),
        ({"gap": 0.5}, "overlap"),
    ],
)
def test_invalid_overtakings_fail(
    spec: ScenarioSpec, kwargs: dict[str, float], reason: str
) -> None:
    key, first = Judge(spec).check(overtaking(spec, **kwargs))
    assert key is None
    assert first == reason


def test_grid_cell_of_a_run(spec: ScenarioSpec) -> None:
    grid = Grid(axes=[parse_axis(text, spec) for text in GRID])
    run = overtaking(spec, gap=20.0)
    assert grid.values(run) == pytest.approx([12.0, 20.0])
    assert grid.cell(run) == (1, 1)
    assert grid.in_cell(run, (1, 1)) and not grid.in_cell(run, (2, 1))
    assert grid.cell(overtaking(spec, gap=80.0)) is None


def test_scene_split_and_reach() -> None:
    holds = np.array([[1, 1, 0, 0], [0, 1, 1, 1]], dtype=bool)
    assert _canonical_split(holds) == [0, 1, 1, 1]
    stuck = np.array([[1, 1, 1, 1], [0, 0, 0, 0]], dtype=bool)
    assert _canonical_split(stuck) is None
    assert _furthest_scene(stuck) == 0
    assert _furthest_scene(~stuck) == -1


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
        assert all(key is None for key, _ in verdicts)
        assert all("(ego)" in reason for _, reason in verdicts)
    else:
        assert any(key is not None for key, _ in verdicts)


def test_peers_are_deterministic(spec: ScenarioSpec) -> None:
    for make in generators(spec).values():
        a = make(np.random.default_rng(3), spec)
        b = make(np.random.default_rng(3), spec)
        for name in a:
            np.testing.assert_array_equal(a[name].x, b[name].x)
            np.testing.assert_array_equal(a[name].heading, b[name].heading)


def test_solver_models_pass_the_judge(spec: ScenarioSpec) -> None:
    (sc,) = Enumerator(spec, config=SolverConfig(seed=0, timeout=60.0)).run(1)
    actors = sample_concrete(sc)
    assert len(actors["ego"]) == 401
    assert np.all(np.diff(actors["ego"].t) > 0)
    key, reason = Judge(spec).check(actors)
    assert key is not None, reason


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
    record = {features[0].text: [12.0, 16.0], features[1].text: [60.0, 75.0]}
    assert grid.encoded_cell(features, record) == (1, 4)
    record[features[1].text] = [75.0, None]
    assert grid.encoded_cell(features, record) is None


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
