"""The ``tscenv`` command: one sub-command per pipeline stage, one module per sub-command.

Each sub-command is the module ``tscenv.cli.<name>`` (``demo``, ``check``, ``solve``, ``plot``,
``sample``, ``stats``, ``sweep``, ``replay``, ``bench``, ``verify``, ``evaluate``, ``falsify``,
``export``) with its ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``;
:mod:`tscenv.cli.app` builds the parser from them (:data:`tscenv.cli.app.COMMANDS`) and turns
errors into exit codes. The exit codes, the same for every sub-command, are the table of
:mod:`tscenv.cli.status`; helpers several commands share are in :mod:`tscenv.cli.common`.
"""

from __future__ import annotations

from tscenv.cli.app import build_parser, main
from tscenv.cli.status import (
    EXIT_BAD_INPUT,
    EXIT_BROKEN_PIPE,
    EXIT_CHECK_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_TIMEOUT,
    Interrupted,
)

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_BROKEN_PIPE",
    "EXIT_CHECK_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_TIMEOUT",
    "Interrupted",
    "build_parser",
    "main",
]
