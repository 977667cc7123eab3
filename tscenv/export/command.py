"""The ``tscenv export`` sub-command: write scenarios as OpenSCENARIO/OpenDRIVE or CommonRoad files.

Exit status: 0 when every scenario was written, 2 when an input cannot be read, an optional
package is missing or a scenario cannot be exported (the message says which and why).

Every file is written under a temporary name in the output folder and renamed when complete, so
a killed export leaves no partial file under a final name; file names are the scenario ids,
which the reader accepts only as safe names (no path separators, no control characters), so no
file is written outside ``-o``. The optional package and ``--dt`` are checked before any input
is read; a polyline or CommonRoad trajectory may have at most ``MAX_EXPORT_SAMPLES`` states
per actor (``tscenv.spec.limits``).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TextIO

from tscenv.errors import TscenvError
from tscenv.export import MissingDependencyError, require
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.spec.limits import MAX_EXPORT_SAMPLES

EXIT_OK = 0
""" Every scenario was written """
EXIT_ERROR = 2
""" An input, a dependency or a scenario could not be used """

FORMATS = ("openscenario", "commonroad")
""" Values of ``--to`` """

SHAPES = ("nurbs", "polyline")
""" Values of ``--shape`` (OpenSCENARIO trajectory shapes) """

REQUIRES = {
    "openscenario": (("scenariogeneration.xosc", "export"), ("scenariogeneration.xodr", "export")),
    "commonroad": (("commonroad.common.file_writer", "commonroad"),),
}
""" The optional modules each ``--to`` needs, with the extra that installs them """


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv export`` to ``parser``.

    Destinations: ``files`` (list of Path), ``to`` (str), ``output`` (Path), ``shape`` (str),
    ``dt`` (float), ``ego`` (str).
    """
    parser.add_argument(
        "files",
        nargs="+",
        type=Path,
        metavar="LIBRARY",
        help="scenario files: .json holds one scenario, any other name is a JSON Lines library",
    )
    parser.add_argument(
        "--to", required=True, choices=FORMATS, help="output format: openscenario or commonroad"
    )
    parser.add_argument("-o", "--output", required=True, type=Path, help="output folder")
    parser.add_argument(
        "--shape",
        choices=SHAPES,
        default="nurbs",
        help="OpenSCENARIO trajectory: exact nurbs, or a polyline sampled every --dt "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--dt",
        type=float,
        default=0.1,
        help="sampling step of a polyline or of CommonRoad trajectories [s] (default: "
        f"%(default)s; at most {MAX_EXPORT_SAMPLES:,} states per actor)",
    )
    parser.add_argument(
        "--ego",
        default="ego",
        help="CommonRoad: the actor that becomes the planning problem (default: %(default)s)",
    )


def run(args: argparse.Namespace, *, out: TextIO | None = None, err: TextIO | None = None) -> int:
    """Run ``tscenv export`` with parsed ``args``; return the exit status."""
    out = out or sys.stdout
    err = err or sys.stderr
    refused = _refusal(args)
    if refused is not None:
        return _error(refused, err)
    try:
        written, failed = _export_all(args, out, err)
    except TscenvError as exc:  # a missing optional package or an unreadable library
        return _error(str(exc), err)
    except OSError as exc:
        return _error(_os_message(exc), err)
    print(f"exported {written} scenario(s) to {args.output} as {args.to}", file=out)
    if failed:
        print(f"{failed} scenario(s) could not be exported", file=out)
        return EXIT_ERROR
    return EXIT_OK


def _export_all(args: argparse.Namespace, out: TextIO, err: TextIO) -> tuple[int, int]:
    """Export every scenario of ``args.files``; return how many were written and how many failed.

    A scenario that cannot be exported is reported on ``err`` and skipped.

    Raises:
        MissingDependencyError: An optional package the format needs is not installed.
    """
    written = 0
    failed = 0
    for where, sc in _scenarios(args.files):
        try:
            paths = _export(sc, args)
        except MissingDependencyError:
            raise
        except TscenvError as exc:
            print(f"tscenv export: error: {where}: {sc.id}: {exc}", file=err)
            failed += 1
            continue
        written += 1
        print(f"{sc.id}: wrote {', '.join(str(p) for p in paths)}", file=out)
    return written, failed


def _refusal(args: argparse.Namespace) -> str | None:
    """Why the export cannot start (a bad ``--dt``, a missing optional package), or None."""
    if not (math.isfinite(args.dt) and args.dt > 0):
        return f"--dt must be a positive number, got {args.dt}"
    try:  # before any input is read
        for module, extra in REQUIRES[args.to]:
            require(module, extra)
    except MissingDependencyError as exc:
        return str(exc)
    return None


def _error(message: str, err: TextIO) -> int:
    """Print ``tscenv export: error: message``; return the exit status of an error."""
    print(f"tscenv export: error: {message}", file=err)
    return EXIT_ERROR


def _os_message(exc: OSError) -> str:
    """An OSError as ``file: reason`` (the file empty if the error names none)."""
    return f"{exc.filename or ''}: {exc.strerror or exc}"


def _scenarios(files: list[Path]) -> Iterator[tuple[str, ConcreteScenario]]:
    """Every scenario of the files, with where it is (``lib.jsonl:7``)."""
    from tscenv.scenario.io import iter_numbered

    for path in files:
        for line, sc in iter_numbered(path):
            yield f"{path}:{line}", sc


def _export(sc: ConcreteScenario, args: argparse.Namespace) -> list[Path]:
    if args.to == "openscenario":
        from tscenv.export.openscenario import export_openscenario

        files = export_openscenario(sc, args.output, shape=args.shape, dt=args.dt)
        return [files.xosc, files.xodr]
    from tscenv.export.commonroad import export_commonroad

    return [export_commonroad(sc, args.output, dt=args.dt, ego=args.ego)]


def main(argv: list[str] | None = None) -> int:
    """Run the sub-command standalone (``python -m tscenv.export.command``)."""
    parser = argparse.ArgumentParser(prog="tscenv export", description=__doc__)
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
