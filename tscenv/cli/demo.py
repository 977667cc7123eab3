"""``tscenv demo``: the pipeline end to end on the bundled overtaking."""

from __future__ import annotations

import argparse

HELP = "solve, verify and plot a small scenario end to end"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv demo``."""
    parser.add_argument(
        "-o", "--output", default="out/demo", help="output folder (default out/demo)"
    )
    parser.add_argument("--seed", type=int, default=0, help="solver seed (default 0)")


def run(args: argparse.Namespace) -> int:
    """Run the demo into ``args.output``; return the exit status."""
    from tscenv.demo import run_demo

    return run_demo(args.output, seed=args.seed)
