"""The ``tscenv`` command: one sub-command per pipeline stage.

Exit status of every sub-command:

====  =================================================================================
code  meaning
====  =================================================================================
0     success
1     a check failed: the verifier or the scene monitor (``solve``, ``verify``, models
      ``sample`` dropped), a replay that did not realise its scenario (``replay``), a
      benchmark (``bench``)
2     bad input (a spec, library, argument or config; the message names file, line and
      key where there are ones), a missing optional package, or an unsatisfiable scenario
      (the message names a minimised unsat core)
3     solver timeout: z3 gave up (never reported as unsatisfiable)
130   interrupted (Ctrl-C), including a solver check that z3 reports as interrupted
141   broken pipe: the reader of the output went away (``tscenv ... | head``)
====  =================================================================================

Every input is checked against the limits of :mod:`tscenv.spec.limits` before any work, and
a missing optional package (``video``, ``rl``, ``export``, ``commonroad``) is reported before
the work that needs it starts.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from tscenv.arguments import (
    episode_count,
    non_negative_int,
    positive_float,
    positive_int,
    slice_span,
    worker_count,
)
from tscenv.errors import (
    FormatError,
    SolverTimeout,
    SpecError,
    TscenvError,
    UnsatisfiableError,
    is_interrupt,
)

if TYPE_CHECKING:
    from pathlib import Path

    from tscenv.scenario.concrete import ConcreteScenario
    from tscenv.solve.sweep import CellResult
    from tscenv.spec.coverage import Feature
    from tscenv.spec.scenario import ScenarioSpec

Handler = Callable[[argparse.Namespace], int]

EXIT_OK = 0
""" Success """
EXIT_CHECK_FAILED = 1
""" A verifier, monitor, replay or benchmark check failed """
EXIT_BAD_INPUT = 2
""" Bad input, a missing optional package, or an unsatisfiable scenario """
EXIT_TIMEOUT = 3
""" The solver gave up """
EXIT_INTERRUPTED = 130
""" Interrupted (128 + SIGINT) """
EXIT_BROKEN_PIPE = 141
""" The output's reader went away (128 + SIGPIPE) """


class Interrupted(KeyboardInterrupt):
    """A solver check that z3 reports as interrupted: the command stops as for Ctrl-C."""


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

    spec, slices = _with_slices(load_scenario(args.scenario), args.slices)
    result = solve_scenario(spec, SolverConfig(seed=args.seed, timeout=args.timeout), slices=slices)
    sc = result.scenario
    write_scenario(args.output, sc)
    report = verify_scenario(sc)
    monitor = monitor_scenario(spec, sc)
    print(
        f"{spec.name}: SAT with N = {sc.n_slices} slices of {sc.slice_duration:g} s "
        f"(tried N = {_spans(result.tried)}) in {result.seconds:.2f} s; "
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


def _with_slices(
    spec: ScenarioSpec, span: tuple[int, int] | None
) -> tuple[ScenarioSpec, int | None]:
    """The spec and the fixed N of ``--slices N``, or the spec trying ``--slices LO..HI``."""
    import dataclasses

    if span is None:
        return spec, None
    lo, hi = span
    if lo == hi:
        return spec, lo
    try:
        time = dataclasses.replace(spec.time, min_slices=lo, max_slices=hi)
    except SpecError as exc:
        raise SpecError(exc.message, key="--slices") from None
    return dataclasses.replace(spec, time=time), None


def _pick(source: str, index: int, *, require_actor: str | None = None) -> ConcreteScenario:
    """The scenario of a ``.json`` file, or the ``index``-th of a library (read up to it).

    Raises:
        FormatError: Unreadable, invalid, or no such index.
    """
    from pathlib import Path

    from tscenv.scenario.io import iter_library, read_scenario

    path = Path(source)
    if not path.is_file():
        what = "no such file" if not path.exists() else "not a file"
        raise FormatError(f"cannot read {source}: {what}")
    if path.suffix.lower() == ".json":
        if index:
            raise FormatError(f"{source} holds one scenario; --index {index} is for a library")
        return read_scenario(path, require_actor=require_actor)
    count = 0
    for sc in iter_library(path, require_actor=require_actor):
        if count == index:
            return sc
        count += 1
    raise FormatError(
        f"{source} holds {count} scenarios; --index {index} is outside "
        + (f"0..{count - 1}" if count else "an empty library")
    )


def _plot(args: argparse.Namespace) -> int:
    from tscenv.evaluation.plots import plot_scenario

    sc = _pick(str(args.scenario), args.index)
    equal = {"auto": None, "equal": True, "stretched": False}[args.aspect]
    path = plot_scenario(sc, args.output, equal_aspect=equal)
    print(f"wrote {path}")
    return 0


def _features(spec: ScenarioSpec, texts: Sequence[str] | None) -> tuple[Feature, ...] | None:
    from tscenv.spec.coverage import parse_feature
    from tscenv.spec.limits import MAX_FEATURES, over_limit

    if not texts:
        return None
    if len(texts) > MAX_FEATURES:
        raise SpecError(
            over_limit(f"{len(texts)} features", MAX_FEATURES, "MAX_FEATURES"), key="--feature"
        )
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

    spec, slices = _with_slices(load_scenario(args.scenario), args.slices)
    features = _features(spec, args.feature)
    out = Path(args.output)
    stats = sample_library(
        spec,
        out,
        args.n,
        features=features,
        config=SolverConfig(seed=args.seed, timeout=args.timeout, quick_checks=args.quick_checks),
        slices=slices,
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
        # A dropped model is a soundness bug (the encoding let through what the verifier or
        # the monitor refuses); its class was blocked with it, so other scenarios of that
        # class may exist: the enumeration is not known to be complete.
        found_all = "the solver found no further class, but " if stats.complete else ""
        print(
            f"error: {stats.rejected} {_plural(stats.rejected, 'model')} failed the verifier or "
            f"the scene monitor and {_plural(stats.rejected, 'was', 'were')} dropped; "
            f"{found_all}completeness is not established (their classes were blocked without "
            "a scenario in the library)",
            file=sys.stderr,
        )
    if stats.proved_complete:
        print(f"all {total} classes enumerated (complete): no further class exists at this N")
        if total < args.n:
            print(
                f"for more than {total} distinct scenarios, tell more of them apart: finer or "
                "more features (a coverage: list in the YAML, or --feature, e.g. "
                f"--feature '{spec.actors[0].name}.v@0 in 0:30:1'; docs/scenario-language.md), "
                "or other slice counts (--slices LO..HI)"
            )
    elif stats.stopped_by == "interrupted":
        print("stopped: interrupted; the classes found are not known to be all")
        print("tscenv: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    elif stats.stopped_by == "timeout":
        print("stopped: the solver timed out; the classes found are not known to be all")
    return EXIT_CHECK_FAILED if stats.rejected else EXIT_OK


def _plural(count: int, one: str, many: str | None = None) -> str:
    """``one`` for a count of 1, else ``many`` (``one + 's'`` if None)."""
    return one if count == 1 else (many if many is not None else one + "s")


def _stats(args: argparse.Namespace) -> int:
    from pathlib import Path

    from tscenv.evaluation.stats import library_stats, plot_stats
    from tscenv.verify.checker import load_scenarios

    scenarios = []
    for path in args.files:
        if not Path(path).is_file():
            what = "no such file" if not Path(path).exists() else "not a file"
            raise FormatError(f"cannot read {path}: {what}")
        scenarios += load_scenarios(Path(path), allow_truncated_tail=args.allow_truncated_tail)
    stats = library_stats(scenarios)
    print(stats.summary())
    if args.plot:
        print(f"wrote {plot_stats(stats, Path(args.plot))}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from tscenv.evaluation.sweep_plot import plot_sweep
    from tscenv.solve.sweep import parse_axis, run_sweep, write_sweep
    from tscenv.solve.sweep_journal import SweepJournal, journal_header
    from tscenv.spec.config import SolverConfig
    from tscenv.spec.limits import MAX_GRID_CELLS, over_limit
    from tscenv.spec.loader import load_scenario

    spec = load_scenario(args.scenario)
    axes = [parse_axis(text, spec) for text in args.grid]
    n_cells = 1
    for axis in axes:
        n_cells *= len(axis.bins())
        if n_cells > MAX_GRID_CELLS:
            raise SpecError(
                over_limit(
                    f"a grid of {' x '.join(str(len(a.bins())) for a in axes)} cells",
                    MAX_GRID_CELLS,
                    "MAX_GRID_CELLS",
                ),
                key="--grid",
            )
    if args.agent is not None:  # before the sweep: an unknown agent or a missing extra
        _check_agent(args.agent, args.scenario)
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise FormatError(f"-o {out}: not a folder; give a folder for the sweep's files")
    digest = hashlib.sha256(Path(args.scenario).read_bytes()).hexdigest()
    header = journal_header(digest, [a.text for a in axes], args.seed, args.timeout)
    journal = SweepJournal(out, header, resume=args.resume)
    if args.resume:
        print(f"resuming: {len(journal.decided)} cells decided before", file=sys.stderr)
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=n_cells, unit="cell", desc=f"{spec.name} sweep")

    def on_cell(result: CellResult) -> None:
        # z3 turns Ctrl-C into an UNKNOWN cell: stop as interrupted, and count no such cell.
        if result.verdict == "UNKNOWN" and is_interrupt(result.reason):
            raise Interrupted
        journal.record(result)
        if bar is not None:
            bar.update(1)

    try:
        try:
            results = run_sweep(
                spec,
                axes,
                config=SolverConfig(seed=args.seed, timeout=args.timeout),
                backend=args.backend,
                workers=args.workers,
                address=args.address,
                on_cell=on_cell,
                decided=journal.decided,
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
        if label.endswith(".zip"):  # a model: name it by its run folder (runs/ppo_overtake/...)
            label = Path(label).parent.name or Path(label).stem
        summary = write_sweep(results, axes, spec, out, rates=rates, agent=label, plot=plot_sweep)
    except BaseException:
        journal.close(remove=False)  # kept for --resume: the decided cells are not lost
        raise
    journal.close(remove=True)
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


def _check_agent(agent: str, scenario: str) -> None:
    """An agent that ``sweep --agent`` can play: a baseline, or a model file with the rl extra.

    Raises:
        TscenvError: Unknown agent, no such model file, or stable-baselines3 missing.
    """
    import warnings

    from tscenv.evaluation.policy import agent_registry
    from tscenv.replay.env import resolve_spec

    agents = agent_registry()
    agents.env_overrides(agent, resolve_spec(scenario))  # unknown name or no such file
    if agents.is_model(agent):
        agents.require_rl()
        print(f"tscenv: warning: {agents.model_warning(agent)}", file=sys.stderr)
        warnings.simplefilter("ignore", agents.UntrustedModelWarning)  # said once, here


def project_root() -> Path | None:
    """The source checkout the running tscenv is imported from, if it is one (else None).

    A checkout has ``pyproject.toml`` naming the project ``tscenv`` and ``benchmarks/`` beside
    the ``tscenv`` package; an installed wheel has neither.
    """
    from pathlib import Path

    import tscenv

    root = Path(tscenv.__file__).resolve().parent.parent
    try:
        pyproject = (root / "pyproject.toml").read_text(encoding="utf-8")
    except OSError:
        return None
    named = re.search(r'^name\s*=\s*"tscenv"\s*$', pyproject, re.M) is not None
    return root if named and (root / "benchmarks" / "__main__.py").is_file() else None


BENCH_EXTRAS = {"agents": (("stable_baselines3", "rl"), ("torch", "rl"))}
""" Optional packages a benchmark needs, with the extra that installs them """


def _bench(args: argparse.Namespace) -> int:
    import importlib.util
    import subprocess

    root = project_root()
    if root is None:
        import tscenv

        raise TscenvError(
            "tscenv bench runs the benchmarks of the tscenv checkout it is installed from "
            f"(pip install -e .); the tscenv imported here ({os.path.dirname(tscenv.__file__)}) "
            "is not in one. Nothing from the current folder is run."
        )
    names = args.only or tuple(BENCH_EXTRAS)
    missing = sorted(
        {
            f"{module} (pip install 'tscenv[{extra}]')"
            for name in names
            for module, extra in BENCH_EXTRAS.get(name, ())
            if importlib.util.find_spec(module) is None
        }
    )
    if missing:
        raise TscenvError(
            f"the benchmarks need {', '.join(missing)}; install it, or leave out the benchmarks "
            "that need it with --only"
        )
    command = [sys.executable, "-m", "benchmarks"]
    command += ["--quick"] if args.quick else []
    command += ["--only", *args.only] if args.only else []
    command += [] if args.update_readme else ["--no-readme"]
    code = subprocess.call(command, cwd=root)
    return 128 - code if code < 0 else code  # killed by signal N: 128 + N, as a shell says


def _verify(args: argparse.Namespace) -> int:
    from tscenv.verify.command import run

    return run(args)


def _evaluate(args: argparse.Namespace) -> int:
    from tscenv.evaluation.command import run

    return run(args)


def _falsify(args: argparse.Namespace) -> int:
    from tscenv.evaluation.falsify_command import run

    return run(args)


def _export(args: argparse.Namespace) -> int:
    from tscenv.export.command import run

    return run(args)


def _replay(args: argparse.Namespace) -> int:
    import importlib.util

    from tscenv.data import bundled_names

    if (
        str(args.output).lower().endswith(".mp4")
        and importlib.util.find_spec("imageio_ffmpeg") is None
    ):
        raise TscenvError(
            f"{args.output}: writing .mp4 needs the video extra: pip install 'tscenv[video]' "
            "(or write a .gif, or a folder of PNG frames)"
        )
    sc = _pick(str(args.scenario), args.index, require_actor="ego")
    if args.abstract is None and sc.abstract not in bundled_names():
        raise SpecError(
            f"scenario {sc.id!r} is of {sc.abstract!r}, which is not a bundled scenario "
            f"({', '.join(bundled_names())}): pass its abstract scenario with --abstract YAML",
            key="--abstract",
        )
    if args.abstract is not None:
        from tscenv.replay.env import resolve_spec

        resolve_spec(args.abstract)  # a bad YAML fails here, before the replay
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
    from tscenv import __version__

    parser = argparse.ArgumentParser(
        prog="tscenv",
        description="Correct-by-construction driving scenarios: solve, verify, replay, evaluate.",
        epilog="Exit status: 0 ok, 1 a check failed, 2 bad input or unsatisfiable, "
        "3 solver timeout, 130 interrupted, 141 broken pipe.",
    )
    parser.add_argument("--version", action="version", version=f"tscenv {__version__}")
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
        "--slices",
        type=slice_span,
        default=None,
        metavar="N|LO..HI",
        help="solve with exactly N slices, or the fewest from LO to HI (default: the YAML's)",
    )
    solve.add_argument(
        "--timeout", type=positive_float, default=60.0, help="seconds per solver call (default 60)"
    )
    solve.set_defaults(handler=_solve)

    plot = sub.add_parser("plot", help="draw a concrete scenario (paths, boxes, bodies, speeds)")
    plot.add_argument("scenario", help="a .json scenario or a .jsonl library")
    plot.add_argument("-o", "--output", required=True, help="output PNG file")
    plot.add_argument("--index", type=non_negative_int, default=0, help="scenario of a library")
    plot.add_argument(
        "--aspect",
        choices=("auto", "equal", "stretched"),
        default="auto",
        help="the map's axes: equal metres on both, or y stretched to fill the frame (default "
        "auto: equal unless the map is more than 8 times longer than high)",
    )
    plot.set_defaults(handler=_plot)

    sample = sub.add_parser(
        "sample",
        help="enumerate distinct concrete scenarios (all-SMT) into a JSONL library",
        epilog="Exit status: 0 ok; 1 some models failed the verifier or the scene monitor and "
        "were dropped (their number is printed; the library holds only verified scenarios, "
        "but completeness is not established); 2 bad input or unsatisfiable; 3 the first "
        "check timed out; 130 interrupted.",
    )
    sample.add_argument("scenario", help="abstract scenario YAML file")
    sample.add_argument("-n", type=positive_int, default=100, help="scenarios (default 100)")
    sample.add_argument("-o", "--output", required=True, help="library file (JSON Lines)")
    sample.add_argument("--seed", type=non_negative_int, default=0, help="z3 random seed")
    sample.add_argument(
        "--slices",
        type=slice_span,
        default=None,
        metavar="N|LO..HI",
        help="exactly N slices, or the fewest from LO to HI that admit a scenario "
        "(default: the YAML's time.slices)",
    )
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
    sweep.add_argument(
        "--resume",
        action="store_true",
        help="keep the cells that a killed or interrupted sweep into -o decided (its "
        "cells.journal.jsonl) and decide the rest; the same witnesses as one uninterrupted run",
    )
    sweep.add_argument("--backend", choices=("process", "ray"), default="process")
    sweep.add_argument(
        "--workers", type=worker_count, default=os.cpu_count() or 1, help="parallel workers"
    )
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
        help="also play this agent (random, idle, idm, oracle, or a stable-baselines3 "
        "model.zip, the path exactly: trusted files only, loading unpickles and a model file "
        "can run any code) on each SAT cell",
    )
    sweep.add_argument(
        "--episodes-per-cell", type=episode_count, default=4, help="episodes per cell (default 4)"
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

    bench = sub.add_parser(
        "bench",
        help="run the benchmarks of the checkout tscenv is installed from (pip install -e .)",
    )
    bench.add_argument("--quick", action="store_true", help="small runs, about three minutes")
    bench.add_argument("--only", nargs="+", metavar="NAME", help="run only these benchmarks")
    bench.add_argument(
        "--update-readme",
        action="store_true",
        help="also rewrite the README's performance section from the results (default: not)",
    )
    bench.set_defaults(handler=_bench)

    verify = sub.add_parser("verify", help="check concrete scenarios with the independent verifier")
    from tscenv.verify.command import add_arguments

    add_arguments(verify)
    verify.set_defaults(handler=_verify)

    evaluate = sub.add_parser(
        "evaluate", help="run an agent on held-out scenarios: rates with 95%% intervals, report"
    )
    from tscenv.evaluation.command import add_arguments as add_evaluate_arguments

    add_evaluate_arguments(evaluate)
    evaluate.set_defaults(handler=_evaluate)

    falsify = sub.add_parser(
        "falsify",
        help="search a scenario for concrete scenarios an agent fails, within a time budget",
        epilog="Exit status: 0 the search ran (failures found or not); 2 bad input or "
        "unsatisfiable; 3 the first check timed out; 130 interrupted (what was found so far is "
        "written first).",
    )
    from tscenv.evaluation.falsify_command import add_arguments as add_falsify_arguments

    add_falsify_arguments(falsify)
    falsify.set_defaults(handler=_falsify)

    export = sub.add_parser(
        "export", help="write concrete scenarios as OpenSCENARIO/OpenDRIVE or CommonRoad files"
    )
    from tscenv.export.command import add_arguments as add_export_arguments

    add_export_arguments(export)
    export.set_defaults(handler=_export)
    return parser


def _spans(values: Sequence[int]) -> str:
    """Slice counts as people write them: ``3..6, 8`` for 3, 4, 5, 6, 8."""
    runs: list[list[int]] = []
    for v in values:
        if runs and v == runs[-1][1] + 1:
            runs[-1][1] = v
        else:
            runs.append([v, v])
    return ", ".join(f"{a}" if a == b else f"{a}..{b}" for a, b in runs)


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
    """Run the command line; return the exit status (the table of this module's docstring)."""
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


if __name__ == "__main__":
    sys.exit(main())
