"""``tscenv plot``: draw a concrete scenario (paths, envelopes, bodies with times, speeds)."""

from __future__ import annotations

import argparse

from tscenv.arguments import non_negative_int
from tscenv.cli.common import pick_scenario

HELP = "draw a concrete scenario (paths, boxes, bodies, speeds)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv plot``."""
    parser.add_argument("scenario", help="a .json scenario or a .jsonl library")
    parser.add_argument("-o", "--output", required=True, help="output PNG file")
    parser.add_argument("--index", type=non_negative_int, default=0, help="scenario of a library")
    parser.add_argument(
        "--aspect",
        choices=("auto", "equal", "stretched"),
        default="auto",
        help="the map's axes: equal metres on both, or y stretched to fill the frame (default "
        "auto: equal unless the map is more than 8 times longer than high)",
    )


def run(args: argparse.Namespace) -> int:
    """Draw the scenario into ``args.output``."""
    from tscenv.evaluation.plots import plot_scenario

    sc = pick_scenario(str(args.scenario), args.index)
    equal = {"auto": None, "equal": True, "stretched": False}[args.aspect]
    path = plot_scenario(sc, args.output, equal_aspect=equal)
    print(f"wrote {path}")
    return 0
