"""Parallel enumeration over cubes: one library for every worker count and backend, complete."""

from __future__ import annotations

from pathlib import Path

import pytest

from tscenv.data import bundled_scenario
from tscenv.errors import SpecError, UnsatisfiableError
from tscenv.scenario.io import dumps_scenario, read_library
from tscenv.solve.cube import cube_split, labels
from tscenv.solve.enumerate import EnumerationStats, Enumerator
from tscenv.solve.library import Parallel, sample_library
from tscenv.solve.workers import run_cubes
from tscenv.spec.config import SolverConfig
from tscenv.spec.coverage import parse_feature
from tscenv.spec.loader import load_scenario, parse_scenario

SMALL_CLASSES = 11
""" The classes of the ``small`` spec (tests/solve/conftest.py) """


def _bin_index(sc: object, feature: str, lo: float, width: float) -> int:
    low, _ = sc.features[feature]  # type: ignore[attr-defined]
    return 0 if low is None else 1 + round((low - lo) / width)


def test_the_library_is_the_same_for_one_and_two_workers_and_takes_the_cubes_in_turn() -> None:
    spec = load_scenario(bundled_scenario("overtake"))
    runs = {
        k: list(run_cubes(spec, 6, cubes=2, workers=k, config=SolverConfig(seed=0))) for k in (1, 2)
    }
    assert [dumps_scenario(sc) for sc in runs[1]] == [dumps_scenario(sc) for sc in runs[2]]
    scenarios = runs[1]
    assert [sc.index for sc in scenarios] == list(range(6))
    assert len({sc.class_key for sc in scenarios}) == 6
    # The cubes split the feature with the most bins (the gap), bin k in cube k % 2; the
    # merge takes cube 0's model, then cube 1's, in turn.
    ((feature, radix),) = cube_split(spec.features(), 2)
    f = spec.features()[feature]
    cubes = [_bin_index(sc, f.text, f.lo, f.width) % radix for sc in scenarios]
    assert cubes == [0, 1, 0, 1, 0, 1]


@pytest.mark.parametrize(
    ("n", "config", "made"),
    [
        (8, SolverConfig(seed=0, siblings=3), "siblings"),
        # Cube 0 of 2 holds every other bin: a blend across a bin outside it is dropped.
        pytest.param(
            24, SolverConfig(seed=0, siblings=6, blends=8), "blends", marks=pytest.mark.slow
        ),
    ],
)
def test_siblings_and_blends_stay_in_their_cube_and_one_and_two_workers_agree(
    n: int, config: SolverConfig, made: str
) -> None:
    spec = load_scenario(bundled_scenario("overtake"))
    stats = EnumerationStats()
    runs = {
        k: list(
            run_cubes(spec, n, cubes=2, workers=k, config=config, stats=stats if k == 2 else None)
        )
        for k in (1, 2)
    }
    assert [dumps_scenario(sc) for sc in runs[1]] == [dumps_scenario(sc) for sc in runs[2]]
    assert getattr(stats, made) > 0 and stats.rejected == 0
    ((feature, radix),) = cube_split(spec.features(), 2)
    f = spec.features()[feature]
    cubes = [_bin_index(sc, f.text, f.lo, f.width) % radix for sc in runs[1]]
    assert cubes == [0, 1] * (n // 2)  # each cube's siblings and blends meet its constraint


def test_cubes_with_empty_ones_find_every_class_and_prove_completeness(small: object) -> None:
    one = Enumerator(small, config=SolverConfig(seed=1))  # type: ignore[arg-type]
    expected = {sc.class_key for sc in one.run(100)}
    assert len(expected) == SMALL_CLASSES
    stats = EnumerationStats()
    # 16 cubes of the 17 bins: 5 cubes hold no feasible bin and are proved empty.
    found = list(
        run_cubes(small, 100, cubes=16, workers=2, config=SolverConfig(seed=1), stats=stats)  # type: ignore[arg-type]
    )
    assert {sc.class_key for sc in found} == expected
    assert len(found) == SMALL_CLASSES
    assert stats.complete and stats.stopped_by == "complete" and stats.rejected == 0
    assert stats.found == SMALL_CLASSES and stats.n_slices == 5


def test_ray_writes_the_library_the_processes_write(small: object) -> None:
    pytest.importorskip("ray")
    config = SolverConfig(seed=2)
    local = list(run_cubes(small, 7, cubes=4, workers=2, config=config))  # type: ignore[arg-type]
    on_ray = list(run_cubes(small, 7, cubes=4, workers=2, backend="ray", config=config))  # type: ignore[arg-type]
    assert [dumps_scenario(sc) for sc in on_ray] == [dumps_scenario(sc) for sc in local]


def test_a_parallel_resume_completes_the_library_without_duplicates(
    small: object, tmp_path: Path
) -> None:
    path = tmp_path / "lib.jsonl"
    parallel = Parallel(cubes=3, workers=2)
    sample_library(small, path, 4, config=SolverConfig(seed=0), parallel=parallel)  # type: ignore[arg-type]
    first = read_library(path)
    stats = sample_library(
        small,  # type: ignore[arg-type]
        path,
        100,
        config=SolverConfig(seed=0),
        resume=True,
        parallel=parallel,
    )
    library = read_library(path)
    assert [dumps_scenario(sc) for sc in library[:4]] == [dumps_scenario(sc) for sc in first]
    assert len({sc.class_key for sc in library}) == len(library) == SMALL_CLASSES
    assert [sc.index for sc in library] == list(range(SMALL_CLASSES))
    assert stats.complete and stats.found == SMALL_CLASSES - 4


def test_an_unsatisfiable_scenario_is_reported_once_every_cube_is_empty(small_yaml: str) -> None:
    spec = parse_scenario(
        small_yaml.replace("speed(ego, 5, 25)", "speed(ego, 40, 50)"), name="fast"
    )
    # The speed limit of the default vehicle is below 40 m/s: no cube has a model.
    with pytest.raises(UnsatisfiableError, match="no scenario"):
        list(run_cubes(spec, 5, cubes=2, workers=1))


def test_cube_counts_the_bins_cannot_make_are_refused_before_any_work(small: object) -> None:
    features = small.features()  # type: ignore[attr-defined]
    assert [labels(f) for f in features] == [0, 17]  # scenes, then the speed's bins
    assert cube_split(features, 17) == [(1, 17)]
    with pytest.raises(SpecError, match="at most 17 cubes"):
        cube_split(features, 18)
    with pytest.raises(SpecError, match="at least 1"):
        cube_split(features, 0)
    with pytest.raises(SpecError, match=r"at most 64 \(MAX_CUBES"):
        cube_split(features, 10**9)
    with pytest.raises(SpecError, match="has none"):
        cube_split(features[:1], 2)
    two = (features[1], parse_feature("ego.x@0 in 0:20:5", ("ego",)))
    assert cube_split(two, 34) == [(0, 17), (1, 2)]
    assert cube_split(two, 51) == [(0, 17), (1, 3)]
