"""The ``tscenv`` command: one sub-command per pipeline stage."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from tscenv.arguments import non_negative_int, positive_float, positive_int
from tscenv.errors import FormatError, SolverTimeout, SpecError, TscenvError, UnsatisfiableError

if TYPE_CHECKING:
    from tscenv.spec.coverage import Feature
    from tscenv.spec.scenario import ScenarioSpec

Handler = Callable[[argparse.Namespace], int]


def _demo(args: argparse.Namespace) -> int:
    from tscenv.demo import run_demo

    return run_demo(args.output, seed=args.seed)


def _check(args: argparse.Namespace) -> int:
    from tscenv.spec.loader import load_scenario

    spec = load_scenario(args.scenario)
    n = spec.time
    slices = (
        f"{n.min_slices}" if n.min_slices == n.max_slices else f"{n.min_slices}..{n.max_slices}"
    )
    print(
        f"{args.scenario}: valid scenario {spec.name!r}: {spec.road.kind} road, "
        f"{len(spec.actors)} actors ({', '.join(a.name for a in spec.actors)}), "
        f"{len(spec.scenes)} scenes ({', '.join(s.name for s in spec.scenes)}), "
        f"N = {slices} slices of {n.slice_duration:g} s"
    )
    return 0


def _solve(args: argparse.Namespace) -> int:
    from tscenv.scenario.io import write_scenario
    from tscenv.solve.scenario import solve_scenario
    from tscenv.spec.config import SolverConfig
    from tscenv.spec.loader import load_scenario
    from tscenv.verify import verify_scenario
    from tscenv.verify.monitor import monitor_scenario

    spec = load_scenario(args.scenario)
    result = solve_scenario(
        spec, SolverConfig(seed=args.seed, timeout=args.timeout), slices=args.slices
    )
    sc = result.scenario
    write_scenario(args.output, sc)
    report = verify_scenario(sc)
    monitor = monitor_scenario(spec, sc)
    print(
        f"{spec.name}: SAT with N = {sc.n_slices} slices of {sc.slice_duration:g} s "
        f"(tried N = {', '.join(map(str, result.tried))}) in {result.seconds:.2f} s; "
        f"{result.variables} variables, {result.assertions} assertions"
    )
    print(f"scenes: {' '.join(sc.scene_of_slice)}")
    print(f"verifier: {'PASS' if report.ok else 'FAIL'}")
    if not report.ok:
        print(report.summary())
    print(f"scene monitor: {'PASS' if monitor.ok else 'FAIL'}")
    if not monitor.ok:
        print(monitor.summary())
    print(f"wrote {args.output}")
    return 0 if report.ok and monitor.ok else 1


def _plot(args: argparse.Namespace) -> int:
    from tscenv.evaluation.plots import plot_scenario
    from tscenv.scenario.io import iter_library, read_scenario

    source = str(args.scenario)
    if source.endswith(".jsonl"):
        scenarios = list(iter_library(source))
        if not 0 <= args.index < len(scenarios):
            raise FormatError(f"{source} holds {len(scenarios)} scenarios; --index {args.index}")
        sc = scenarios[args.index]
    else:
        sc = read_scenario(source)
    path = plot_scenario(sc, args.output)
    print(f"wrote {path}")
    return 0


def _features(spec: ScenarioSpec, texts: Sequence[str] | None) -> tuple[Feature, ...] | None:
    from tscenv.spec.coverage import parse_feature

    if not texts:
        return None
    t = spec.time
    out = []
    for text in texts:
        try:
            out.append(
                parse_feature(
                    text,
                    tuple(a.name for a in spec.actors),
                    end_time=t.max_slices * t.slice_duration,
                    slice_duration=t.slice_duration,
                    quantities=spec.quantities,
                )
            )
        except SpecError as exc:
            raise SpecError(exc.message, key="--feature") from None
    return tuple(out)


def _sample(args: argparse.Namespace) -> int:
    from pathlib import Path

    from tscenv.solve.enumerate import sample_library
    from tscenv.spec.config import SolverConfig
    from tscenv.spec.loader import load_scenario

    spec = load_scenario(args.scenario)
    features = _features(spec, args.feature)
    out = Path(args.output)
    stats = sample_library(
        spec,
        out,
        args.n,
        features=features,
        config=SolverConfig(seed=args.seed, timeout=args.timeout, quick_checks=args.quick_checks),
        slices=args.slices,
        resume=args.resume,
        progress=not args.quiet,
        recenter=args.recenter,
    )
    total = stats.found + stats.resumed
    rate = stats.found / stats.seconds if stats.seconds > 0 else 0.0
    print(
        f"{spec.name}: {stats.found} new scenarios ({total} in {out}) with N = {stats.n_slices} "
        f"in {stats.seconds:.1f} s ({rate:.1f}/s), each verified and monitored"
    )
    if stats.rejected:
        print(f"warning: {stats.rejected} models failed the verifier or monitor and were dropped")
    if stats.complete:
        print(f"all {total} classes enumerated (complete): no further class exists at this N")
    elif stats.stopped_by == "timeout":
        print("stopped: the solver timed out; the classes found are not known to be all")
    return 0


def _stats(args: argparse.Namespace) -> int:
    from pathlib import Path

    from tscenv.evaluation.stats import library_stats, plot_stats
    from tscenv.verify.checker import load_scenarios

    scenarios = []
    for path in args.files:
        scenarios += load_scenarios(Path(path), allow_truncated_tail=args.allow_truncated_tail)
    stats = library_stats(scenarios)
    print(stats.summary())
    if args.plot:
        print(f"wrote {plot_stats(stats, Path(args.plot))}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from tscenv.solve.sweep import parse_axis, run_sweep, write_sweep
    from tscenv.spec.config import SolverConfig
    from tscenv.spec.loader import load_scenario

    spec = load_scenario(args.scenario)
    axes = [parse_axis(text, spec) for text in args.grid]
    n_cells = 1
    for axis in axes:
        n_cells *= len(axis.bins())
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=n_cells, unit="cell", desc=f"{spec.name} sweep")
    try:
        results = run_sweep(
            spec,
            axes,
            config=SolverConfig(seed=args.seed, timeout=args.timeout),
            backend=args.backend,
            workers=args.workers,
            address=args.address,
            on_cell=(lambda _r: bar.update(1)) if bar is not None else None,
        )
    finally:
        if bar is not None:
            bar.close()
    rates = None
    if args.agent is not None:
        from tscenv.evaluation.sweep_agent import cell_success_rates

        rates = cell_success_rates(
            results, args.scenario, args.agent, args.episodes_per_cell, seed=args.seed
        )
    label = args.agent or ""
    if label.endswith(".zip"):  # a model: name it by its run folder (runs/ppo_overtake/model.zip)
        label = Path(label).parent.name or Path(label).stem
    summary = write_sweep(results, axes, spec, Path(args.output), rates=rates, agent=label)
    print(
        f"{spec.name}: {summary['cells']} cells: {summary['SAT']} SAT (verified witness), "
        f"{summary['UNSAT']} UNSAT (proved), {summary['UNKNOWN']} UNKNOWN (solver gave up)"
    )
    if rates is not None and summary.get("agent_mean_success") is not None:
        print(
            f"{args.agent}: mean success {100 * summary['agent_mean_success']:.0f} % over SAT cells"
        )
    print(
        f"wrote {Path(args.output) / 'cells.csv'}, summary.json"
        + (", heatmap.png" if "heatmap" in summary else "")
    )
    return 0


def _bench(args: argparse.Namespace) -> int:
    import subprocess
    from pathlib import Path

    root = next(
        (
            p
            for p in (Path.cwd(), *Path.cwd().parents)
            if (p / "benchmarks" / "__main__.py").is_file()
        ),
        None,
    )
    if root is None:
        raise TscenvError(
            "tscenv bench runs the benchmarks of a checkout: run it inside the tscenv repository "
            "(the benchmarks are not part of the installed package)"
        )
    command = [sys.executable, "-m", "benchmarks", *(["--quick"] if args.quick else [])]
    return subprocess.call(command, cwd=root)


def _verify(args: argparse.Namespace) -> int:
    from tscenv.verify.command import run

    return run(args)


def _evaluate(args: argparse.Namespace) -> int:
    from tscenv.evaluation.command import run

    return run(args)


def _export(args: argparse.Namespace) -> int:
    from tscenv.export.command import run

    return run(args)


def _replay(args: argparse.Namespace) -> int:
    from pathlib import Path

    from tscenv.scenario.io import iter_library, read_scenario

    source = Path(args.scenario)
    try:
        if source.suffix == ".jsonl":
            scenarios = list(iter_library(source))
            if not 0 <= args.index < len(scenarios):
                raise FormatError(
                    f"{source} holds {len(scenarios)} scenarios; --index {args.index} is outside "
                    f"0..{len(scenarios) - 1}"
                )
            sc = scenarios[args.index]
        else:
            sc = read_scenario(source)
    except OSError as exc:
        raise FormatError(f"cannot read {source}: {exc.strerror or exc}") from None
    from tscenv.replay.render import record_replay

    path, info = record_replay(sc, args.output, scenario=args.abstract, fps=args.fps)
    verdict = "success" if info["success"] else "no success"
    print(f"wrote {path}")
    print(
        f"{sc.id}: scene tracker: {verdict} ({info['scenes_reached']} scenes reached"
        f"{', crashed' if info['crashed'] else ''}{', off road' if info['offroad'] else ''})"
    )
    return 0 if info["success"] else 1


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

    check = sub.add_parser("check", help="validate an abstract scenario (YAML) without solving")
    check.add_argument("scenario", help="abstract scenario YAML file")
    check.set_defaults(handler=_check)

    solve = sub.add_parser("solve", help="find one concrete scenario of an abstract scenario")
    solve.add_argument("scenario", help="abstract scenario YAML file")
    solve.add_argument("-o", "--output", required=True, help="output file (tscenv.concrete/1 JSON)")
    solve.add_argument("--seed", type=non_negative_int, default=0, help="z3 random seed")
    solve.add_argument(
        "--slices", type=positive_int, default=None, help="solve with exactly N slices"
    )
    solve.add_argument(
        "--timeout", type=positive_float, default=60.0, help="seconds per solver call (default 60)"
    )
    solve.set_defaults(handler=_solve)

    plot = sub.add_parser("plot", help="draw a concrete scenario (paths, boxes, bodies, speeds)")
    plot.add_argument("scenario", help="a .json scenario or a .jsonl library")
    plot.add_argument("-o", "--output", required=True, help="output PNG file")
    plot.add_argument("--index", type=non_negative_int, default=0, help="scenario of a library")
    plot.set_defaults(handler=_plot)

    sample = sub.add_parser(
        "sample", help="enumerate distinct concrete scenarios (all-SMT) into a JSONL library"
    )
    sample.add_argument("scenario", help="abstract scenario YAML file")
    sample.add_argument("-n", type=positive_int, default=100, help="scenarios (default 100)")
    sample.add_argument("-o", "--output", required=True, help="library file (JSON Lines)")
    sample.add_argument("--seed", type=non_negative_int, default=0, help="z3 random seed")
    sample.add_argument("--slices", type=positive_int, default=None, help="exactly N slices")
    sample.add_argument(
        "--feature",
        action="append",
        metavar="FEATURE",
        help="class-key feature, repeatable, replaces the spec's coverage: scenes, "
        "headings(ACTOR), reverse(ACTOR), lane(ACTOR)@T, 'EXPR in LO:HI:WIDTH'",
    )
    sample.add_argument(
        "--resume", action="store_true", help="keep the library's scenarios and add to them"
    )
    sample.add_argument(
        "--timeout", type=positive_float, default=60.0, help="seconds per solver call"
    )
    sample.add_argument(
        "--recenter",
        action="store_true",
        help="move each model into the interior of its class (slower; no boundary-only samples)",
    )
    sample.add_argument(
        "--quick-checks",
        action="store_true",
        help="faster checks (no bound propagation, under a work budget): about 1.4x the rate, "
        "as complete, but other models: a seed's library differs from the default search's",
    )
    sample.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    sample.set_defaults(handler=_sample)

    stats = sub.add_parser("stats", help="classes and feature histograms of a library")
    stats.add_argument("files", nargs="+", metavar="LIBRARY", help="JSONL libraries")
    stats.add_argument("--plot", metavar="PNG", default=None, help="also draw the histograms")
    stats.add_argument(
        "--allow-truncated-tail", action="store_true", help="skip a cut-off last line"
    )
    stats.set_defaults(handler=_stats)

    sweep = sub.add_parser(
        "sweep", help="decide every cell of a parameter grid: SAT, UNSAT, UNKNOWN"
    )
    sweep.add_argument("scenario", help="abstract scenario YAML file")
    sweep.add_argument(
        "--grid",
        action="append",
        required=True,
        metavar="EXPR=LO:HI:STEP",
        help="grid axis, repeatable: other.v@0=10:30:2, 'other.rear@0 - ego.front@0=10:60:5'",
    )
    sweep.add_argument("-o", "--output", required=True, help="output folder")
    sweep.add_argument("--backend", choices=("process", "ray"), default="process")
    sweep.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1)
    sweep.add_argument("--address", default=None, help="Ray cluster address (default: local)")
    sweep.add_argument("--seed", type=non_negative_int, default=0, help="z3 random seed")
    sweep.add_argument(
        "--timeout",
        type=positive_float,
        default=60.0,
        help="seconds per cell and N (UNKNOWN after)",
    )
    sweep.add_argument(
        "--agent",
        default=None,
        help="also play this agent (random, idle, idm, oracle, model.zip) on each SAT cell",
    )
    sweep.add_argument(
        "--episodes-per-cell", type=positive_int, default=4, help="episodes per cell (default 4)"
    )
    sweep.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    sweep.set_defaults(handler=_sweep)

    replay = sub.add_parser(
        "replay", help="replay a concrete scenario in highway-env (every actor on its plan)"
    )
    replay.add_argument("scenario", help="a .json scenario or a .jsonl library")
    replay.add_argument("--index", type=non_negative_int, default=0, help="scenario of a library")
    replay.add_argument(
        "-o",
        "--output",
        "--video",
        required=True,
        help="output .mp4 (needs the video extra) or .gif, or a folder for PNG frames",
    )
    replay.add_argument(
        "--fps", type=positive_float, default=5.0, help="video frames per second (default 5)"
    )
    replay.add_argument(
        "--abstract",
        default=None,
        metavar="YAML",
        help="abstract scenario (bundled name or YAML) the scenes are judged by "
        "(default: the scenario's own, if bundled)",
    )
    replay.set_defaults(handler=_replay)

    bench = sub.add_parser("bench", help="run the benchmarks (in a checkout), update the README")
    bench.add_argument("--quick", action="store_true", help="small runs, about three minutes")
    bench.set_defaults(handler=_bench)

    verify = sub.add_parser("verify", help="check concrete scenarios with the independent verifier")
    from tscenv.verify.command import add_arguments

    add_arguments(verify)
    verify.set_defaults(handler=_verify)

    evaluate = sub.add_parser(
        "evaluate", help="run an agent on held-out scenarios: rates with 95% intervals, report"
    )
    from tscenv.evaluation.command import add_arguments as add_evaluate_arguments

    add_evaluate_arguments(evaluate)
    evaluate.set_defaults(handler=_evaluate)

    export = sub.add_parser(
        "export", help="write concrete scenarios as OpenSCENARIO/OpenDRIVE or CommonRoad files"
    )
    from tscenv.export.command import add_arguments as add_export_arguments

    add_export_arguments(export)
    export.set_defaults(handler=_export)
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
    except BrokenPipeError:
        # The reader went away (``tscenv ... | head``): stop quietly, as Unix tools do.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
