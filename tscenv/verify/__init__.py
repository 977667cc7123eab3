"""Stage 6: the independent numeric checker of concrete scenarios (no z3, no shared geometry).

It reads only the file layer (``tscenv.scenario.concrete`` and ``io``, ``tscenv.spec.vehicle``)
and evaluates the splines, the single-track limits and the rotated body rectangles with its own
code, so that a bug in the encoding or in ``tscenv.geometry`` cannot hide itself.
"""

from tscenv.verify.checker import load_scenarios, verify_library, verify_scenario
from tscenv.verify.config import VerifyConfig
from tscenv.verify.report import LibraryReport, VerifyReport, Violation

__all__ = [
    "LibraryReport",
    "VerifyConfig",
    "VerifyReport",
    "Violation",
    "load_scenarios",
    "verify_library",
    "verify_scenario",
]
