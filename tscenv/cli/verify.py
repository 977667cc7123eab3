"""``tscenv verify``: the independent verifier (and scene monitor) over concrete scenarios.

The arguments and the run live with the verifier, :mod:`tscenv.verify.command`; this module
only turns a bundled name given to ``--spec`` into its YAML file (the verifier reads files).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tscenv.verify.command import add_arguments
from tscenv.verify.command import run as run_verify

HELP = "check concrete scenarios with the independent verifier"


def run(args: argparse.Namespace) -> int:
    """``tscenv verify``, with ``--spec overtake`` read as the bundled scenario's file."""
    from tscenv.data import bundled_names, bundled_scenario

    spec = getattr(args, "spec", None)
    if spec is not None and not Path(spec).exists() and str(spec) in bundled_names():
        args.spec = bundled_scenario(str(spec))
    return run_verify(args)


__all__ = ["HELP", "add_arguments", "run"]
