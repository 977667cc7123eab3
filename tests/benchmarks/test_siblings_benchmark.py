"""The siblings benchmark: each count measured in turn, the spread counted from trajectories."""

from __future__ import annotations

from benchmarks.siblings import parse_config, run, table_lines


def test_the_benchmark_measures_each_count_and_counts_the_spread() -> None:
    rows = run([0, 3], rounds=1, seed=0, sizes={"overtake": 8})["overtake"]
    assert [r["siblings"] for r in rows] == [0, 3]
    base, with_siblings = rows
    assert base["sibling_models"] == 0 and with_siblings["sibling_models"] > 0
    assert base["speedup"] == 1.0
    for r in rows:
        assert r["n"] == 8 and r["rejected"] == 0
        assert 1 <= r["scene_timings"] <= r["behaviours"] <= 8
    # A sibling keeps its model's scene timing: no more timings than models.
    assert with_siblings["scene_timings"] <= 8 - with_siblings["sibling_models"]
    lines = table_lines(rows)
    assert len(lines) == 4 and lines[2].startswith("| 0 | 8 |")


def test_the_benchmark_takes_blends() -> None:
    assert parse_config("29+300") == (29, 300) and parse_config("4") == (4, 0)
    (row,) = run([(3, 6)], rounds=1, seed=0, sizes={"overtake": 12})["overtake"]
    assert row["config"] == "3+6" and row["blend_models"] > 0 and row["rejected"] == 0
    assert row["behaviours"] == 12
    assert table_lines([row])[2].startswith("| 3+6 | 12 |")
