"""The README renderer of ``benchmarks``: the peers' section, the parts it renews."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from benchmarks.__main__ import _peers_section


def _grid_row(name: str, cells: int, complete: bool | None) -> dict[str, Any]:
    return {
        "generator": name,
        "attempts": 10,
        "cells": cells,
        "seconds": 2.0,
        "grid_distinct_per_second": cells / 2.0,
        "cells_in_budget": cells,
        "time_to": {"25%": 0.5, "50%": None, "100%": None},
        "valid_outside_grid": 0,
        "complete": complete,
    }


def _scenario(description: str, *, quick: bool = False) -> dict[str, Any]:
    row = {
        "generator": "strong",
        "attempts": 10,
        "valid": 5,
        "distinct_behaviours": 4,
        "distinct_per_valid": 0.8,
        "seconds": 2.0,
        "behaviours_per_second": 2.0,
        "behaviours_in_budget": 4,
        "scene_patterns": 3,
        "lane_patterns": 4,
        "cells_hit": 1,
        "rejections": {"overlap": 5},
    }
    smt = {**row, "generator": "all-SMT", "valid": 10, "distinct_behaviours": 10}
    smt.update(distinct_per_valid=1.0, rejections={}, own_distinct_classes=10)
    return {
        "description": description,
        "quick": quick,
        "budget_s": 20.0,
        "grid": {"axes": ["a=0:1:1", "b=0:1:1"], "feasible": 4, "infeasible": 1, "sweep_s": 1.0},
        "rows": [row, smt],
        "ratios": {"strong": {"behaviours_per_second": 1.0, "behaviours_in_budget": None}},
        "grid_key": {
            "rows": [_grid_row("strong", 2, None), _grid_row("all-SMT grid", 4, True)],
            "ratios": {"strong": {"cells_in_budget": 2.0, "grid_distinct_per_second": None}},
            "all_smt": {
                "models": 6,
                "open_bin_models": 2,
                "stopped_by": "complete",
                "cells_are_the_sweeps": {"encoded": True, "judged": True},
                "encoded_cell_mismatches": 0,
                "judge_rejected": 0,
            },
        },
    }


def test_peers_section_has_both_scenarios_and_both_keys() -> None:
    d = {
        "scenarios": {
            "overtake": _scenario("overtake: 20 slices of 2 s"),
            "left_turn": _scenario("left_turn: 8 slices of 3 s", quick=True),
        }
    }
    text = "\n".join(_peers_section(d))
    assert "**overtake: 20 slices of 2 s**, the overtaking:" in text
    assert "**left_turn: 8 slices of 3 s**, the left turn: the ego waits" in text
    assert "has passed (`--quick`):" in text
    assert text.count("| generator | attempts | valid | distinct behaviours |") == 2
    assert "| strong | 10 | 5 | 4 | 0.80 | 2.0 | 2.00 | 4 | 3 | 1 / 4 |" in text
    assert "| all-SMT | 10 | 10 | 10 | 1.00 | 2.0 | 2.00 | 4 | 3 | 1 / 4 |" in text
    assert "strong: per second 1.00x, in the budget -" in text
    assert (
        text.count("| strong | 2 / 4 | 2.0 | 1.00 | 2 | 0.5 / never / never | cannot tell |") == 2
    )
    assert "| all-SMT grid | 4 / 4 | 2.0 | 2.00 | 4 | 0.5 / never / never | yes (UNSAT) |" in text
    assert "Rejected by (first failing check): strong: overlap 5." in text
    assert "decides 4 cells feasible and 1 infeasible in 1.0 s" in text
    d["scenarios"]["overtake"]["grid"]["undecided"] = 2
    assert "and 1 infeasible (2 undecided) in" in "\n".join(_peers_section(d))


def test_peers_section_of_old_results_is_empty() -> None:
    # Results written before the behaviour key (one table, no scenarios) render nothing.
    assert _peers_section({"rows": [], "ratios": {}}) == []
    # A scenario without a grid key renders without its table.
    s = _scenario("overtake: 20 slices of 2 s")
    del s["grid_key"]
    assert "Grid key" not in "\n".join(_peers_section({"scenarios": {"overtake": s}}))


def test_update_readme_renews_the_parts_with_results_and_keeps_the_rest(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import benchmarks.__main__ as bench

    old = [
        "# Title",
        "",
        bench.START,
        "",
        "## Performance",
        "",
        bench._wrapped("siblings", ["| old siblings table |"]),
        "",
        "A note on that run, written by hand.",
        "",
        bench._wrapped("scaling", ["| old scaling table |"]),
        "",
        bench.END,
        "",
        "## After",
        "",
    ]
    readme = tmp_path / "README.md"
    readme.write_text("\n".join(old), encoding="utf-8")
    fresh = {"siblings": ["| new siblings table |"], "tracking": ["| new tracking table |"]}
    monkeypatch.setattr(bench, "parts", lambda: fresh)
    assert bench.update_readme(readme)
    text = readme.read_text(encoding="utf-8")
    assert "| new siblings table |" in text and "| old siblings table |" not in text
    # No scaling results: its part stays; the note between the parts stays.
    assert "| old scaling table |" in text
    assert "A note on that run, written by hand." in text
    # A part the section lacked is added at its end, inside the section.
    assert text.index("| new tracking table |") < text.index(bench.END)
    assert text.index("A note on that run") < text.index("| new tracking table |")
    assert text.startswith("# Title\n") and text.endswith("## After\n")
    assert not bench.update_readme(readme)  # nothing new: unchanged

    bare = tmp_path / "BARE.md"
    bare.write_text("no section\n", encoding="utf-8")
    assert bench.update_readme(bare)
    appended = bare.read_text(encoding="utf-8")
    assert appended.startswith("no section\n") and bench.START in appended
    assert bench._wrapped("siblings", ["| new siblings table |"]) in appended
