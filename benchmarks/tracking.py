"""Tracking error of the trajectory follower (the paper's Table 3), ego and traffic.

Run: ``python -m benchmarks.tracking [-n 100] [--quick]``. For every bundled scenario, the first
``n`` scenarios of its default library (``tscenv.envs.library.default_library``) are replayed
with every moving actor a :class:`~tscenv.replay.vehicle.TrajectoryVehicle` started at its
planned initial state, at the envs' 15 Hz simulation frequency; the follower records the largest
lateral and longitudinal error of its rear axle in the planned frame, the heading error and the
largest distance between a planned and an actual body corner. Prints the maxima (and the medians
of the per-scenario maxima) per scenario and vehicle beside the paper's CARLA figures, and writes
``benchmarks/results/tracking.json``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from benchmarks.common import median, write_json
from tscenv.envs.library import default_library
from tscenv.replay.road import build_road, road_spec_from_dict
from tscenv.replay.vehicle import TrajectoryVehicle
from tscenv.scenario.concrete import ConcreteScenario

NAMES = ("overtake", "left_turn", "right_turn", "parking")
FREQUENCY = 15
""" Simulation frequency of the replay [Hz], the envs' default """
METRICS = ("lateral", "longitudinal", "heading_deg", "bounds")
PAPER = {"lateral": 4.0, "longitudinal": 14.9, "heading_deg": 1.7, "bounds": 14.9}
""" The paper's Table 3 maxima over its scenarios (CARLA, custom PID): cm, cm, deg, cm """
TARGET = {"lateral": 1.0, "longitudinal": 2.0, "heading_deg": 0.2, "bounds": 3.0}
""" The targets of the follower's errors: cm, cm, deg, cm """


def replay_errors(sc: ConcreteScenario) -> dict[str, dict[str, Any]]:
    """Replay every actor of ``sc``; return each moving actor's largest errors and crash flag."""
    road = build_road(road_spec_from_dict(sc.road), np.random.default_rng(0))
    vehicles = {
        name: TrajectoryVehicle(road, traj, sc.slice_duration, dt=1 / FREQUENCY, name=name)
        for name, traj in sc.actors.items()
    }
    road.vehicles.extend(vehicles.values())
    for _ in range(round(sc.duration * FREQUENCY)):
        road.act()
        road.step(1 / FREQUENCY)
    return {
        name: {**v.errors.as_dict(), "crashed": bool(v.crashed)}
        for name, v in vehicles.items()
        if not v.static
    }


def run(n: int) -> dict[str, Any]:
    """Replay ``n`` scenarios per bundled scenario; return maxima and medians per row."""
    rows: dict[str, Any] = {}
    start = time.perf_counter()
    for name in NAMES:
        per: dict[str, list[dict[str, Any]]] = {"ego": [], "traffic": []}
        # The first n of the shipped library (all of it where the scenario has fewer classes).
        for sc in default_library(name)[:n]:
            for actor, errors in replay_errors(sc).items():
                per["ego" if actor == "ego" else "traffic"].append(errors)
        for role, records in per.items():
            if not records:
                continue
            row: dict[str, Any] = {"vehicles": len(records)}
            row["crashed"] = sum(r["crashed"] for r in records)
            for m in METRICS:
                scale = 1.0 if m == "heading_deg" else 100.0  # m -> cm
                values = [scale * r[m] for r in records]
                row[f"max_{m}"] = max(values)
                row[f"median_{m}"] = median(values)
            rows[f"{name} ({role})"] = row
    overall = {m: max(r[f"max_{m}"] for r in rows.values()) for m in METRICS}
    return {
        "n_per_scenario": n,
        "frequency_hz": FREQUENCY,
        "units": {"lateral": "cm", "longitudinal": "cm", "heading_deg": "deg", "bounds": "cm"},
        "rows": rows,
        "max": overall,
        "paper_carla_max": PAPER,
        "target": TARGET,
        "meets_target": all(overall[m] <= TARGET[m] for m in METRICS),
        "seconds": time.perf_counter() - start,
    }


def _fmt(value: float, unit: str) -> str:
    if value < 0.001:
        return f"< 0.001 {unit}"
    return f"{value:.3f} {unit}"


def table(r: dict[str, Any]) -> str:
    """Return the figures as a Markdown table, the paper's maxima and the targets beneath."""
    units = {"lateral": "cm", "longitudinal": "cm", "heading_deg": "deg", "bounds": "cm"}
    lines = [
        "| scenario (vehicle) | vehicles | lat | lon | heading | bounds |",
        "|---|---|---|---|---|---|",
    ]
    for key, row in r["rows"].items():
        cells = [_fmt(row[f"max_{m}"], units[m]) for m in METRICS]
        lines.append(f"| {key} | {row['vehicles']} | " + " | ".join(cells) + " |")
    cells = [_fmt(r["max"][m], units[m]) for m in METRICS]
    lines.append("| **all, max** | | " + " | ".join(cells) + " |")
    cells = [f"{PAPER[m]:.1f} {units[m]}" for m in METRICS]
    lines.append("| paper (CARLA), max | | " + " | ".join(cells) + " |")
    cells = [f"<= {TARGET[m]:g} {units[m]}" for m in METRICS]
    lines.append("| target | | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=100, help="scenarios per bundled scenario")
    parser.add_argument("--quick", action="store_true", help="10 scenarios per bundled scenario")
    args = parser.parse_args(argv)
    n = 10 if args.quick else args.n
    r = run(n)
    print(f"maximum tracking error over {n} scenarios per bundled scenario ({FREQUENCY} Hz)")
    print(table(r))
    crashed = sum(row["crashed"] for row in r["rows"].values())
    print(f"crashed followers: {crashed}; meets the targets: {r['meets_target']}")
    print(f"{r['seconds']:.0f} s; wrote {write_json('tracking', r)}")
    return 0 if r["meets_target"] and not crashed else 1


if __name__ == "__main__":
    raise SystemExit(main())
