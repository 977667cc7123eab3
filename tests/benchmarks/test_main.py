"""The README renderer of ``benchmarks``: the peers' section."""

from __future__ import annotations

from typing import Any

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


def test_peers_section_has_both_keys() -> None:
    row = {
        "generator": "strong",
        "attempts": 10,
        "valid": 5,
        "distinct_classes": 4,
        "seconds": 2.0,
        "valid_distinct_per_second": 2.0,
        "classes_in_budget": 4,
        "cells_hit": 1,
        "rejections": {},
    }
    d = {
        "budget_s": 20.0,
        "rows": [row, {**row, "generator": "all-SMT"}],
        "ratios": {"strong": {"valid_distinct_per_second": 1.0, "classes_in_budget": 1.0}},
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
    text = "\n".join(_peers_section(d))
    assert "| strong | 10 | 5 | 4 | 2.0 | 2.00 | 4 |" in text
    assert "| strong | 2 / - | 2.0 | 1.00 | 2 | 0.5 / never / never | cannot tell |" in text
    assert "| all-SMT grid | 4 / - | 2.0 | 2.00 | 4 | 0.5 / never / never | yes (UNSAT) |" in text
    assert "strong: in the budget 2.00x, per second -" in text
    # Results written before the grid key existed render without its table.
    del d["grid_key"]
    assert "Grid key" not in "\n".join(_peers_section(d))
