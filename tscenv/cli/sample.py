"""``tscenv sample``: distinct concrete scenarios (all-SMT) into a JSON Lines library."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from tscenv.arguments import positive_float, positive_int, sibling_count, worker_count
from tscenv.cli.common import (
    add_scenario_argument,
    add_seed_argument,
    add_slices_argument,
    parse_features,
    plural,
    with_slices,
)
from tscenv.cli.status import EXIT_CHECK_FAILED, EXIT_INTERRUPTED, EXIT_OK

HELP = "enumerate distinct concrete scenarios (all-SMT) into a JSONL library"

EPILOG = (
    "Exit status: 0 ok; 1 some models failed the verifier or the scene monitor and "
    "were dropped (their number is printed; the library holds only verified scenarios, "
    "but completeness is not established); 2 bad input or unsatisfiable; 3 the first "
    "check timed out; 130 interrupted."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv sample``."""
    add_scenario_argument(parser)
    parser.add_argument("-n", type=positive_int, default=100, help="scenarios (default 100)")
    parser.add_argument("-o", "--output", required=True, help="library file (JSON Lines)")
    add_seed_argument(parser)
    add_slices_argument(
        parser,
        "exactly N slices, or the fewest from LO to HI that admit a scenario "
        "(default: the YAML's time.slices)",
    )
    parser.add_argument(
        "--feature",
        action="append",
        metavar="FEATURE",
        help="class-key feature, repeatable, replaces the spec's coverage: scenes, "
        "headings(ACTOR), reverse(ACTOR), lane(ACTOR)@T, 'EXPR in LO:HI:WIDTH'",
    )
    parser.add_argument(
        "--resume", action="store_true", help="keep the library's scenarios and add to them"
    )
    parser.add_argument(
        "--timeout", type=positive_float, default=60.0, help="seconds per solver call"
    )
    parser.add_argument(
        "--recenter",
        action="store_true",
        help="move each model into the interior of its class (slower; no boundary-only samples)",
    )
    parser.add_argument(
        "--quick-checks",
        action="store_true",
        help="checks without bound propagation, under a work budget: as complete, but other "
        "models (a seed's library differs from the default search's); its rate against the "
        "default's: the README's Performance section",
    )
    parser.add_argument(
        "--siblings",
        type=sibling_count,
        default=0,
        metavar="K",
        help="after each model, up to K more classes from its convex cell (the same scenes, "
        "scene timing and heading labels; other speeds, gaps and lanes over time): several "
        "times the scenarios per second, another library (default 0; see docs/encoding.md)",
    )
    parser.add_argument(
        "--blends",
        type=sibling_count,
        default=0,
        metavar="B",
        help="with --siblings: after each cell's siblings, up to B more classes blended from "
        "its models (convex combinations, no solver check; speeds, gaps and lanes over time "
        "between theirs; see docs/encoding.md) (default 0)",
    )
    parser.add_argument(
        "--workers",
        type=worker_count,
        default=None,
        metavar="K",
        help="enumerate the class space's cubes on K parallel workers; the library is the "
        "same for every K and backend (it depends on --cubes), not the one-solver library",
    )
    parser.add_argument(
        "--cubes",
        type=positive_int,
        default=None,
        metavar="C",
        help="cubes of a parallel run (default 4 with --workers): split by the bins of the "
        "class key's binned features, each cube its own solver",
    )
    parser.add_argument(
        "--backend",
        choices=("process", "ray"),
        default="process",
        help="where the workers run: local processes, or Ray (tscenv[distributed])",
    )
    parser.add_argument(
        "--address", default=None, help="Ray cluster address (default: a local Ray instance)"
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def parallel_of(args: argparse.Namespace) -> Any:
    """The ``Parallel`` of ``--workers``/``--cubes``/``--backend``/``--address`` (None: one solver).

    Raises:
        SpecError: ``--backend ray`` without Ray installed (said before any work).
    """
    from tscenv.errors import SpecError
    from tscenv.parallel import ray_available
    from tscenv.solve.cube import DEFAULT_CUBES
    from tscenv.solve.library import Parallel

    if args.workers is None and args.cubes is None:
        if args.backend != "process" or args.address:
            raise SpecError("--backend and --address need --workers K (a parallel run)")
        return None
    if args.backend == "ray" and not ray_available():
        raise SpecError(
            "--backend ray needs Ray: pip install 'tscenv[distributed]' (or --backend process)"
        )
    return Parallel(
        cubes=args.cubes or DEFAULT_CUBES,
        workers=args.workers or 1,
        backend=args.backend,
        address=args.address,
    )


def run(args: argparse.Namespace) -> int:
    """Enumerate into ``args.output`` and say what was found and whether it is all."""
    from pathlib import Path

    from tscenv.data import load_named_scenario
    from tscenv.solve.library import sample_library
    from tscenv.spec.config import SolverConfig

    if args.recenter and args.siblings:
        from tscenv.errors import SpecError

        raise SpecError(
            "--siblings and --blends take each model's cell as the solver gives it, and "
            "--recenter moves every model into its class's interior: give one or the other"
        )
    spec, slices = with_slices(load_named_scenario(args.scenario), args.slices)
    features = parse_features(spec, args.feature)
    parallel = parallel_of(args)
    if parallel is not None:
        from tscenv.solve.cube import cube_split

        cube_split(features or spec.features(), parallel.cubes)  # a bad --cubes, before work
    out = Path(args.output)
    stats = sample_library(
        spec,
        out,
        args.n,
        features=features,
        config=SolverConfig(
            seed=args.seed,
            timeout=args.timeout,
            quick_checks=args.quick_checks,
            siblings=args.siblings,
            blends=args.blends,
        ),
        slices=slices,
        resume=args.resume,
        progress=not args.quiet,
        recenter=args.recenter,
        parallel=parallel,
    )
    total = stats.found + stats.resumed
    rate = stats.found / stats.seconds if stats.seconds > 0 else 0.0
    print(
        f"{spec.name}: {stats.found} new scenarios ({total} in {out}) with N = {stats.n_slices} "
        f"in {stats.seconds:.1f} s ({rate:.1f}/s), each verified and monitored"
        + (f"; {stats.siblings} of them siblings" if stats.siblings else "")
        + (f", {stats.blends} blends" if stats.blends else "")
    )
    if stats.rejected:
        _report_dropped(stats)
    return _report_end(stats, total, args.n, spec.actors[0].name)


def _report_dropped(stats: Any) -> None:
    """Say that models were dropped, and that completeness is therefore not established."""
    # A dropped model is a soundness bug (the encoding let through what the verifier or
    # the monitor refuses); its class was blocked with it, so other scenarios of that
    # class may exist: the enumeration is not known to be complete.
    found_all = "the solver found no further class, but " if stats.complete else ""
    print(
        f"error: {stats.rejected} {plural(stats.rejected, 'model')} failed the verifier or "
        f"the scene monitor and {plural(stats.rejected, 'was', 'were')} dropped; "
        f"{found_all}completeness is not established (their classes were blocked without "
        "a scenario in the library)",
        file=sys.stderr,
    )


def _report_end(stats: Any, total: int, wanted: int, actor: str) -> int:
    """Say how the enumeration ended (complete, interrupted, timed out); return the status."""
    if stats.proved_complete:
        print(f"all {total} classes enumerated (complete): no further class exists at this N")
        if total < wanted:
            print(
                f"for more than {total} distinct scenarios, tell more of them apart: finer or "
                "more features (a coverage: list in the YAML, or --feature, e.g. "
                f"--feature '{actor}.v@0 in 0:30:1'; docs/scenario-language.md), "
                "or other slice counts (--slices LO..HI)"
            )
    elif stats.stopped_by == "interrupted":
        print("stopped: interrupted; the classes found are not known to be all")
        print("tscenv: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    elif stats.stopped_by == "timeout":
        print("stopped: the solver timed out; the classes found are not known to be all")
    return EXIT_CHECK_FAILED if stats.rejected else EXIT_OK
