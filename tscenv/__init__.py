"""tscenv: correct-by-construction driving scenarios, encoded for Z3, replayed in highway-env.

Importing ``tscenv`` (or any of its lower stages: spec, geometry, scenario, verify) needs none
of gymnasium, highway-env, z3 or matplotlib; ``import tscenv.envs`` registers the environments.
"""

from tscenv.errors import (
    FormatError,
    SolverTimeout,
    SpecError,
    TscenvError,
    UnsatisfiableError,
)

__version__ = "0.1.0"

__all__ = [
    "FormatError",
    "SolverTimeout",
    "SpecError",
    "TscenvError",
    "UnsatisfiableError",
    "__version__",
]
