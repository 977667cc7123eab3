"""tscenv: correct-by-construction driving scenarios, encoded for Z3, replayed in highway-env."""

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
