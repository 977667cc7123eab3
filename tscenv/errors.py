"""The exceptions tscenv raises: one base class, one precise subclass per kind of failure."""

from __future__ import annotations

from collections.abc import Sequence


class TscenvError(Exception):
    """Base class of every error tscenv raises on purpose."""


class SpecError(TscenvError, ValueError):
    """A user-written specification (YAML, parameters, CLI arguments) is invalid.

    Args:
        message: What is wrong and how to fix it.
        file: The file the bad value came from, if any.
        line: The 1-based line of the bad value in ``file``, if known.
        key: The dotted key path of the bad value (``vehicles.ego.wheelbase``), if known.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        line: int | None = None,
        key: str | None = None,
    ) -> None:
        self.message = message
        self.file = file
        self.line = line
        self.key = key
        super().__init__(str(self))

    def __str__(self) -> str:
        where = ""
        if self.file is not None:
            where = self.file if self.line is None else f"{self.file}:{self.line}"
        if self.key is not None:
            where = f"{where}: {self.key}" if where else self.key
        return f"{where}: {self.message}" if where else self.message


class FormatError(TscenvError, ValueError):
    """A concrete-scenario file is not valid ``tscenv.concrete/1``."""


class BusyError(TscenvError):
    """A file is being written by another process (its lock is held)."""


class UnsatisfiableError(TscenvError):
    """The solver proved that no concrete scenario exists.

    Args:
        message: A human-readable explanation.
        core: Readable names of the constraints in a (minimised) unsat core.
        n_slices: The largest number of slices that was tried.
    """

    def __init__(self, message: str, *, core: Sequence[str] = (), n_slices: int | None = None):
        self.core = tuple(core)
        self.n_slices = n_slices
        super().__init__(message)


class SolverTimeout(TscenvError):
    """The solver gave up (timeout or ``unknown``); this never means unsatisfiable."""

    def __init__(self, message: str, *, n_slices: int | None = None, reason: str = "timeout"):
        self.n_slices = n_slices
        self.reason = reason
        super().__init__(message)


INTERRUPT_REASONS = ("interrupted from keyboard", "canceled", "interrupted")
""" What z3 gives as ``reason_unknown()`` when a check was stopped by Ctrl-C """


def is_interrupt(reason: str) -> bool:
    """Whether z3's ``reason_unknown()`` says the check was interrupted, not out of time."""
    return reason.strip().lower() in INTERRUPT_REASONS
