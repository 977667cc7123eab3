"""The verifier-speed benchmark: each check timed on shipped scenarios, all of which pass."""

from __future__ import annotations

from benchmarks.verify_speed import ONCOMING, enumerated, measure, shipped, table_lines


def test_each_check_is_timed_on_the_shipped_scenarios() -> None:
    row = measure("parking", *shipped("parking", 3), 1)
    assert row["n"] == 3 and row["n_slices"] > 0 and row["actors"] >= 1
    ms = row["ms_per_scenario"]
    assert set(ms) == {"verifier", "monitor", "both"} and all(v > 0 for v in ms.values())
    assert abs(row["per_second"]["both"] * ms["both"] - 1000.0) < 1e-6
    lines = table_lines([row])
    assert len(lines) == 3 and lines[2].startswith("| parking | ")


def test_the_readme_part_says_how_it_was_measured() -> None:
    from benchmarks.__main__ import _verify_speed_section

    row = measure("parking", *shipped("parking", 2), 1)
    text = "\n".join(_verify_speed_section({"n": 2, "repeats": 1, "rows": [row]}))
    assert "first 2 scenarios" in text and "one run" in text
    assert "medians of 3 repeats" in "\n".join(
        _verify_speed_section({"n": 2, "repeats": 3, "rows": [row]})
    )
    assert text.count("| parking | ") == 1


def test_the_four_vehicle_case_is_enumerated_and_timed() -> None:
    spec, library = enumerated(ONCOMING, 2)
    assert len(library) == 2 and len(spec.actors) == 4
    row = measure(ONCOMING.stem, spec, library, 1)
    assert row["actors"] == 4 and row["ms_per_scenario"]["both"] > 0
