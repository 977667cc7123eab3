"""Stage 6: the independent numeric checker of concrete scenarios (no z3, no shared geometry).

It reads only the file layer (``tscenv.scenario.concrete`` and ``io``) and the user-written specs
of stage 1 (``tscenv.spec``), and evaluates the splines, the single-track limits, the rotated
body rectangles and the class keys with its own code, so that a bug in the encoding or in
``tscenv.geometry`` cannot hide itself.
"""

from tscenv.verify.accept import accepts
from tscenv.verify.checker import load_scenarios, verify_library, verify_scenario, with_key_checks
from tscenv.verify.config import VerifyConfig
from tscenv.verify.keys import KeyReport, check_key, check_library
from tscenv.verify.report import KeyFailure, LibraryReport, VerifyReport, Violation

__all__ = [
    "KeyFailure",
    "KeyReport",
    "LibraryReport",
    "VerifyConfig",
    "VerifyReport",
    "Violation",
    "accepts",
    "check_key",
    "check_library",
    "load_scenarios",
    "verify_library",
    "verify_scenario",
    "with_key_checks",
]
