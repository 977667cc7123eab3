"""``tscenv stats``: the classes and feature histograms of libraries."""

from __future__ import annotations

import argparse

from tscenv.errors import FormatError

HELP = "classes and feature histograms of a library"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv stats``."""
    parser.add_argument("files", nargs="+", metavar="LIBRARY", help="JSONL libraries")
    parser.add_argument("--plot", metavar="PNG", default=None, help="also draw the histograms")
    parser.add_argument(
        "--allow-truncated-tail", action="store_true", help="skip a cut-off last line"
    )


def run(args: argparse.Namespace) -> int:
    """Print the statistics of the libraries (and draw them with ``--plot``)."""
    from pathlib import Path

    from tscenv.evaluation.stats import library_stats, plot_stats
    from tscenv.verify.checker import load_scenarios

    scenarios = []
    for path in args.files:
        if not Path(path).is_file():
            what = "no such file" if not Path(path).exists() else "not a file"
            raise FormatError(f"cannot read {path}: {what}")
        scenarios += load_scenarios(Path(path), allow_truncated_tail=args.allow_truncated_tail)
    stats = library_stats(scenarios)
    print(stats.summary())
    if args.plot:
        print(f"wrote {plot_stats(stats, Path(args.plot))}")
    return 0
