"""``tscenv check``: validate an abstract scenario without solving it."""

from __future__ import annotations

import argparse

from tscenv.cli.common import add_scenario_argument

HELP = "validate an abstract scenario (YAML) without solving"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv check``."""
    add_scenario_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Load the scenario (a bad one raises SpecError: exit 2) and say what it holds."""
    from tscenv.data import load_named_scenario

    spec = load_named_scenario(args.scenario)
    n = spec.time
    slices = (
        f"{n.min_slices}" if n.min_slices == n.max_slices else f"{n.min_slices}..{n.max_slices}"
    )
    print(
        f"{args.scenario}: valid scenario {spec.name!r}: {spec.road.kind} road, "
        f"{len(spec.actors)} actors ({', '.join(a.name for a in spec.actors)}), "
        f"{len(spec.scenes)} scenes ({', '.join(s.name for s in spec.scenes)}), "
        f"N = {slices} slices of {n.slice_duration:g} s"
    )
    return 0
