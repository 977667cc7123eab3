"""Siblings and blends against the default enumeration: rate and spread, in one run.

Run: ``python -m benchmarks.siblings [--siblings 0 4 9 29+300] [--rounds 1] [--quick]``. For the
bundled overtaking (300 scenarios) and the left turn (60), it enumerates with each configuration:
a sibling count K (``tscenv sample --siblings K``, ``SolverConfig.siblings``; K = 0 is the
default search) or K+B, K siblings and up to B blends per cell (``--siblings K --blends B``,
``tscenv.solve.blend``), the configurations taking turns within each round so that a busy machine
slows them alike, and reports per configuration the whole run's time (the first check included,
verification on other processes as ``tscenv sample`` does it:
``tscenv.parallel.verifier_processes``), scenarios per second and its ratio to K = 0 (median over
rounds), and the spread of what was found, computed from the trajectories
(``tscenv.scenario.behaviour``): distinct behaviours, lane patterns (every vehicle's lane at every
second), combinations of initial-speed and gap bins, and scene timings. Writes
``benchmarks/results/siblings.json``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from benchmarks.common import median, write_json
from tscenv.data import bundled_scenario
from tscenv.parallel import verifier_processes
from tscenv.scenario.behaviour import scenario_behaviour
from tscenv.solve.enumerate import Enumerator
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario

SCENARIOS = {"overtake": 300, "left_turn": 60}
""" Each bundled scenario and the scenarios enumerated of it """
QUICK = {"overtake": 60, "left_turn": 20}


def parse_config(text: str) -> tuple[int, int]:
    """``K`` or ``K+B``: siblings per model and blends per cell."""
    siblings, _, blends = text.partition("+")
    return int(siblings), int(blends or 0)


def config_label(siblings: int, blends: int) -> str:
    """The label of a configuration (``parse_config``'s inverse)."""
    return f"{siblings}+{blends}" if blends else str(siblings)


def run_one(name: str, n: int, siblings: int, seed: int, blends: int = 0) -> dict[str, Any]:
    """Enumerate ``n`` scenarios of bundled ``name`` with ``siblings`` and ``blends``."""
    spec = load_scenario(bundled_scenario(name))
    start = time.perf_counter()
    e = Enumerator(spec, config=SolverConfig(seed=seed, siblings=siblings, blends=blends))
    found = list(e.run(n, verify_workers=verifier_processes()))
    seconds = time.perf_counter() - start
    behaviours = [scenario_behaviour(sc, spec.quantities) for sc in found]
    return {
        "siblings": siblings,
        "blends": blends,
        "config": config_label(siblings, blends),
        "n": len(found),
        "seconds": seconds,
        "rate": len(found) / seconds,
        "sibling_models": e.stats.siblings,
        "blend_models": e.stats.blends,
        "rejected": e.stats.rejected,
        "behaviours": len({b.key for b in behaviours}),
        "lane_patterns": len({b.lanes for b in behaviours}),
        "speed_gap_bins": len({(b.speeds, b.gaps) for b in behaviours}),
        "scene_timings": len({sc.scene_of_slice for sc in found}),
    }


def run(
    counts: list[int] | list[tuple[int, int]], rounds: int, seed: int, sizes: dict[str, int]
) -> dict[str, list[dict[str, Any]]]:
    """Every scenario in every configuration, ``rounds`` times in turn; the rows per scenario.

    A configuration is K or (K, B) (siblings, blends); the first is the baseline.
    """
    configs = [c if isinstance(c, tuple) else (c, 0) for c in counts]
    out: dict[str, list[dict[str, Any]]] = {}
    for name, n in sizes.items():
        runs: dict[tuple[int, int], list[dict[str, Any]]] = {k: [] for k in configs}
        for _ in range(rounds):
            for k in configs:
                r = run_one(name, n, k[0], seed, blends=k[1])
                runs[k].append(r)
                print(
                    f"  {name} K={r['config']}: {r['n']} in {r['seconds']:.1f} s "
                    f"({r['rate']:.2f}/s), {r['behaviours']} behaviours",
                    flush=True,
                )
        base = median([r["seconds"] for r in runs[configs[0]]])
        rows = []
        for k in configs:
            row = dict(runs[k][-1])
            row["seconds"] = median([r["seconds"] for r in runs[k]])
            row["rate"] = row["n"] / row["seconds"]
            row["speedup"] = base / row["seconds"] * row["n"] / runs[configs[0]][-1]["n"]
            row["rounds"] = rounds
            rows.append(row)
        out[name] = rows
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the tables, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--siblings",
        type=parse_config,
        nargs="+",
        default=[(0, 0), (4, 0), (9, 0), (29, 300)],
        metavar="K[+B]",
        help="configurations: K siblings, or K siblings and up to B blends per cell",
    )
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="60 overtakings, 20 left turns")
    args = parser.parse_args(argv)
    counts = sorted(set(args.siblings) | {(0, 0)})
    rows = run(counts, args.rounds, args.seed, QUICK if args.quick else SCENARIOS)
    for name, table in rows.items():
        print(f"{name}:")
        for line in table_lines(table):
            print(line)
    print(f"wrote {write_json('siblings', {'scenarios': rows, 'seed': args.seed})}")
    return 0


def table_lines(rows: list[dict[str, Any]]) -> list[str]:
    """A scenario's rows as a Markdown table."""
    lines = [
        "| K[+B] | scenarios | s | scenarios/s | x K = 0 | siblings | blends | behaviours "
        "| lane patterns | speed-gap bins | scene timings |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.get('config', r['siblings'])} | {r['n']} | {r['seconds']:.1f} | "
            f"{r['rate']:.2f} | {r['speedup']:.2f} | {r['sibling_models']} | "
            f"{r.get('blend_models', 0)} | {r['behaviours']} | "
            f"{r['lane_patterns']} | {r['speed_gap_bins']} | {r['scene_timings']} |"
        )
    return lines


if __name__ == "__main__":
    raise SystemExit(main())
