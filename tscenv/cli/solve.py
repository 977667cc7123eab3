"""``tscenv solve``: one concrete scenario, verified and monitored, or a minimal unsat core."""

from __future__ import annotations

import argparse

from tscenv.arguments import positive_float
from tscenv.cli.common import (
    add_scenario_argument,
    add_seed_argument,
    add_slices_argument,
    spans,
    with_slices,
)

HELP = "find one concrete scenario of an abstract scenario"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv solve``."""
    add_scenario_argument(parser)
    parser.add_argument(
        "-o", "--output", required=True, help="output file (tscenv.concrete/1 JSON)"
    )
    add_seed_argument(parser)
    add_slices_argument(
        parser,
        "solve with exactly N slices, or the fewest from LO to HI (default: the YAML's)",
    )
    parser.add_argument(
        "--timeout", type=positive_float, default=60.0, help="seconds per solver call (default 60)"
    )


def run(args: argparse.Namespace) -> int:
    """Solve, write, verify and monitor; return 0 if both pass, else 1."""
    from tscenv.data import load_named_scenario
    from tscenv.scenario.io import write_scenario
    from tscenv.solve.scenario import solve_scenario
    from tscenv.spec.config import SolverConfig
    from tscenv.verify import verify_scenario
    from tscenv.verify.monitor import monitor_scenario

    spec, slices = with_slices(load_named_scenario(args.scenario), args.slices)
    result = solve_scenario(spec, SolverConfig(seed=args.seed, timeout=args.timeout), slices=slices)
    sc = result.scenario
    write_scenario(args.output, sc)
    report = verify_scenario(sc)
    monitor = monitor_scenario(spec, sc)
    print(
        f"{spec.name}: SAT with N = {sc.n_slices} slices of {sc.slice_duration:g} s "
        f"(tried N = {spans(result.tried)}) in {result.seconds:.2f} s; "
        f"{result.variables} variables, {result.assertions} assertions"
    )
    print(f"scenes: {' '.join(sc.scene_of_slice)}")
    if not result.canonical:
        print(
            "labels: the solver's, not the canonical ones (no labelled scenario was found at "
            "this N), so `tscenv verify --spec` will report them; the trajectories are checked "
            "all the same"
        )
    print(f"verifier: {'PASS' if report.ok else 'FAIL'}")
    if not report.ok:
        print(report.summary())
    print(f"scene monitor: {'PASS' if monitor.ok else 'FAIL'}")
    if not monitor.ok:
        print(monitor.summary())
    print(f"wrote {args.output}")
    return 0 if report.ok and monitor.ok else 1
