"""The ``tscenv`` command: one sub-command per pipeline stage."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from tscenv.errors import FormatError, SolverTimeout, SpecError, TscenvError, UnsatisfiableError

Handler = Callable[[argparse.Namespace], int]


def _demo(args: argparse.Namespace) -> int:
    from tscenv.demo import run_demo

    return run_demo(args.output, seed=args.seed)


def _verify(args: argparse.Namespace) -> int:
    from tscenv.verify.command import run

    return run(args)


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of every sub-command."""
    parser = argparse.ArgumentParser(
        prog="tscenv",
        description="Correct-by-construction driving scenarios: solve, verify, replay, evaluate.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    demo = sub.add_parser("demo", help="solve, verify and plot a small scenario end to end")
    demo.add_argument("-o", "--output", default="out/demo", help="output folder (default out/demo)")
    demo.add_argument("--seed", type=int, default=0, help="solver seed (default 0)")
    demo.set_defaults(handler=_demo)

    verify = sub.add_parser("verify", help="check concrete scenarios with the independent verifier")
    from tscenv.verify.command import add_arguments

    add_arguments(verify)
    verify.set_defaults(handler=_verify)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 1 failed check, 2 bad input or unsat)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Handler = args.handler
    try:
        return handler(args)
    except UnsatisfiableError as exc:
        print(f"tscenv: unsatisfiable: {exc}", file=sys.stderr)
        return 2
    except SolverTimeout as exc:
        print(f"tscenv: solver timeout: {exc}", file=sys.stderr)
        return 3
    except (SpecError, FormatError) as exc:
        print(f"tscenv: error: {exc}", file=sys.stderr)
        return 2
    except TscenvError as exc:
        print(f"tscenv: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("tscenv: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
