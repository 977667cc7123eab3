"""``tscenv falsify``: search a scenario for concrete scenarios an agent fails.

The arguments and the run live with the evaluation stage, :mod:`tscenv.evaluation.falsify_command`.
"""

from __future__ import annotations

from tscenv.evaluation.falsify_command import add_arguments, run

HELP = "search a scenario for concrete scenarios an agent fails, within a time budget"

EPILOG = (
    "Exit status: 0 the search ran (failures found or not); 2 bad input or "
    "unsatisfiable; 3 the first check timed out; 130 interrupted (what was found so far is "
    "written first)."
)

__all__ = ["EPILOG", "HELP", "add_arguments", "run"]
