"""``tscenv verify``: the independent verifier (and scene monitor) over concrete scenarios.

The arguments and the run live with the verifier, :mod:`tscenv.verify.command`.
"""

from __future__ import annotations

from tscenv.verify.command import add_arguments, run

HELP = "check concrete scenarios with the independent verifier"

__all__ = ["HELP", "add_arguments", "run"]
