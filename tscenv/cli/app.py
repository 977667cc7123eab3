"""The ``tscenv`` parser, built from the sub-command modules, and the exit status of a run."""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
from collections.abc import Callable, Sequence

from tscenv.cli.status import (
    EXIT_BAD_INPUT,
    EXIT_BROKEN_PIPE,
    EXIT_INTERRUPTED,
    EXIT_TIMEOUT,
    epilog,
)
from tscenv.errors import SolverTimeout, TscenvError, UnsatisfiableError, is_interrupt

Handler = Callable[[argparse.Namespace], int]

COMMANDS = (
    "demo",
    "check",
    "solve",
    "plot",
    "sample",
    "stats",
    "sweep",
    "replay",
    "bench",
    "verify",
    "evaluate",
    "falsify",
    "export",
)
""" The sub-commands in the order of the help, each the module ``tscenv.cli.<name>`` with
``HELP``, optionally ``EPILOG``, ``add_arguments(parser)`` and ``run(args) -> int`` """


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of every sub-command."""
    from tscenv import __version__

    parser = argparse.ArgumentParser(
        prog="tscenv",
        description="Correct-by-construction driving scenarios: solve, verify, replay, evaluate.",
        epilog=epilog(),
    )
    parser.add_argument("--version", action="version", version=f"tscenv {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"tscenv.cli.{name}")
        command = sub.add_parser(name, help=module.HELP, epilog=getattr(module, "EPILOG", None))
        module.add_arguments(command)
        command.set_defaults(handler=module.run)
    return parser


_RANGE = re.compile(r"range\((-?\d+), (-?\d+)\)")


def _readable(message: str) -> str:
    """A message as a person reads it: a Python ``range(3, 7)`` of slice counts is ``3..6``."""

    def span(m: re.Match[str]) -> str:
        lo, hi = int(m.group(1)), int(m.group(2)) - 1
        return f"{lo}" if lo == hi else f"{lo}..{hi}"

    return _RANGE.sub(span, message)


def _error(kind: str, exc: BaseException) -> None:
    print(f"tscenv: {kind}: {_readable(str(exc))}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (the table of :mod:`tscenv.cli.status`)."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        handler: Handler = args.handler
        return handler(args)
    except UnsatisfiableError as exc:
        print(f"tscenv: unsatisfiable: {_readable(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SolverTimeout as exc:
        if is_interrupt(exc.reason):
            print("tscenv: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        _error("solver timeout", exc)
        return EXIT_TIMEOUT
    except TscenvError as exc:  # SpecError, FormatError and the others
        _error("error", exc)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("tscenv: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader went away (``tscenv ... | head``): stop quietly, as Unix tools do.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except OSError as exc:  # an input that cannot be read, an output that cannot be written
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"tscenv: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


__all__ = ["COMMANDS", "build_parser", "main"]
