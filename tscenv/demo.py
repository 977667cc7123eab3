"""The Quickstart's main job: solve, verify and plot a small scenario end to end."""

from __future__ import annotations

import math
import time
from pathlib import Path

from tscenv.evaluation.plots import plot_scenario
from tscenv.scenario.io import write_scenario
from tscenv.solve.single import Manoeuvre, intervals_from_degrees, solve_manoeuvre
from tscenv.spec.config import SolverConfig
from tscenv.verify import verify_scenario

LANE_WIDTH = 3.0
""" Lane width of the demo road [m] """


def lane_change() -> Manoeuvre:
    """A lane change at 20 m/s from the right to the left lane of a two-lane road (6 x 2 s)."""
    half = LANE_WIDTH / 2
    return Manoeuvre(
        name="lane_change",
        intervals=intervals_from_degrees([(0, 0), (-10, 10)]),
        n_slices=6,
        slice_duration=2.0,
        start=(0.0, -half, 0.0, 20.0),
        corridor=((-math.inf, math.inf), (-half, half)),
        final_reference=((-math.inf, math.inf), (half, half)),
        final_interval=0,
        road={"type": "straight", "lanes": 2, "lane_width": LANE_WIDTH},
    )


def run_demo(output: str | Path, *, seed: int = 0) -> int:
    """Solve the demo manoeuvre, verify it, write its JSON and PNG; return the exit code."""
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    m = lane_change()
    start = time.perf_counter()
    sc = solve_manoeuvre(m, solver=SolverConfig(seed=seed))
    seconds = time.perf_counter() - start
    report = verify_scenario(sc)
    json_path = out / f"{m.name}.json"
    write_scenario(json_path, sc)
    png = plot_scenario(sc, out / f"{m.name}.png")
    print(f"solved {m.name}: N = {sc.n_slices} slices of {sc.slice_duration} s in {seconds:.3f} s")
    print(report.summary())
    print(f"wrote {json_path} and {png}")
    return 0 if report.ok else 1
