"""The parallel-enumeration benchmark's scaling model and its README table."""

from __future__ import annotations

import pytest

from benchmarks.__main__ import _workers_section
from benchmarks.workers import fit
from tscenv.solve.enumerate import EnumerationStats


def test_the_scaling_model_is_fitted_to_the_cubes_and_predicts_from_them() -> None:
    # 4 cubes of 10 models each: first models after 2 s, then 0.1 s per model; 1 s of merge.
    stats = EnumerationStats(cube_seconds=[2.9] * 4, cube_first_seconds=[2.0] * 4)
    model = fit(stats, 40, wall=4 * 2.9 + 1.0)
    assert model["first_model_s"] == pytest.approx(2.0)
    assert model["per_model_s"] == pytest.approx(0.1)
    assert model["merge_per_model_s"] == pytest.approx(1.0 / 40)
    # K workers on K cubes: a cube's first model, its share of the rest, the merge of all.
    assert model["predicted_seconds"]["2"]["300"] == pytest.approx(2.0 + 149 * 0.1 + 300 / 40)
    assert model["predicted_seconds"]["1"]["1000"] > model["predicted_seconds"]["64"]["1000"]


def test_the_readme_shows_every_run_against_the_bare_loop_and_the_model() -> None:
    stats = EnumerationStats(cube_seconds=[2.9] * 4, cube_first_seconds=[2.0] * 4)
    rows = [
        {"run": "bare z3 loop", "seconds": 10.0, "per_second": 30.0, "time_over_bare": 1.0},
        {"run": "4 cubes, 2 workers", "seconds": 20.0, "per_second": 15.0, "time_over_bare": 2.0},
    ]
    data = {
        "n": 300,
        "repeats": 3,
        "cubes": 4,
        "rows": rows,
        "speedup": {"2_workers_over_1": 1.7, "2_workers_over_one_solver": 1.5},
        "same_library_for_1_and_2_workers": True,
        "model": fit(stats, 40, wall=12.6),
    }
    text = "\n".join(_workers_section(data))
    assert "| 4 cubes, 2 workers | 20.0 | 15.0 | 2.00 |" in text
    assert "1.70x" in text and "the same library on 1 and 2 workers: yes" in text
    assert "| 64 |" in text and "10000 models s" in text
    predicted = data["model"]["predicted_seconds"]["2"]["300"]  # type: ignore[index]
    assert f"predicts {predicted:.1f} s, against 20.0 s measured on 4 cubes" in text
