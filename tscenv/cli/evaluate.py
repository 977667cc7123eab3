"""``tscenv evaluate``: an agent on held-out scenarios, with rates and their 95 % intervals.

The arguments and the run live with the evaluation stage, :mod:`tscenv.evaluation.command`.
"""

from __future__ import annotations

from tscenv.evaluation.command import add_arguments, run

HELP = "run an agent on held-out scenarios: rates with 95%% intervals, report"

__all__ = ["HELP", "add_arguments", "run"]
