"""A sweep with an agent: success rates on feasible cells only, shown apart from UNSAT cells."""

from __future__ import annotations

import csv
from pathlib import Path

from tscenv.cli import main

SPEC = """
road: {type: straight, lanes: 2, lane_width: 3.0, length: 1000.0}
time: {slice_duration: 2.0, slices: 3}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
    initial: {x: 10, y: -1.5, heading_deg: 0}
always:
  - speed(ego, 5, 25)
scenes:
  - {name: drive, all: ["in_lane(ego, right)"]}
"""


def test_sweep_with_the_oracle_rates_feasible_cells_only(tmp_path: Path) -> None:
    path = tmp_path / "small.yaml"
    path.write_text(SPEC, encoding="utf-8")
    out = tmp_path / "sweep"
    args = ["sweep", str(path), "--grid", "ego.v@0=0:40:10", "-o", str(out), "-q"]
    assert main([*args, "--workers", "1", "--agent", "oracle", "--episodes-per-cell", "2"]) == 0
    with open(out / "cells.csv", encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [row["verdict"] for row in rows] == ["SAT", "SAT", "SAT", "UNSAT"]
    assert [row["oracle success"] for row in rows] == ["1.0", "1.0", "1.0", ""]
    assert (out / "heatmap.png").stat().st_size > 1000
