"""The ``tscenv falsify`` sub-command: search a scenario for concrete scenarios an agent fails.

``tscenv falsify overtake --agent overtaker --budget 120 -o out/falsify`` plays the agent on
scenarios the solver makes for 120 s, spending the budget near the failures it finds
(:mod:`tscenv.evaluation.falsify`), and writes ``failures.jsonl``, ``summary.json``,
``failures.png`` and ``report.md`` (:mod:`tscenv.evaluation.falsify_report`). The scenario is a
bundled name or a YAML file; the agent a baseline name or a stable-baselines3 model file,
resolved as ``tscenv evaluate`` resolves it, through the agent registry
(:mod:`tscenv.evaluation.policy`); its env overrides, e.g. the oracle's ``ContinuousAction``,
reach every episode's env. Bad input (an unknown scenario or agent, a missing model file, a
model whose spaces are not the env's, an agent that cannot drive a bundled scenario, an output
path that is a file) is reported before the search starts; for a YAML scenario, which has no
library to try the agent on, an agent that cannot drive it is reported at the first episode,
still before anything is written. Exit status 0 (failures found or not), 2 bad input or an
unsatisfiable scenario, 3 the solver gave up on the first check, 130 interrupted (Ctrl-C): the
failures found so far are written first.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tscenv.arguments import (
    episode_count,
    explore_turn,
    neighbourhood_size,
    non_negative_int,
    positive_float,
    sibling_count,
    worker_count,
)
from tscenv.errors import SpecError

if TYPE_CHECKING:
    from tscenv.evaluation.falsify import EpisodeOutcome, FalsifyConfig, FalsifyReport
    from tscenv.evaluation.policy import AgentRegistry
    from tscenv.spec.scenario import ScenarioSpec

EXIT_OK = 0
""" The search ran (whether or not it found failures) """
EXIT_INTERRUPTED = 130
""" Interrupted (Ctrl-C) after the failures found so far were written """

OUTPUT_FILES = ("failures.jsonl", "summary.json", "failures.png", "report.md")
""" What a run writes into its output folder """


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv falsify`` to ``parser``.

    Destinations: ``scenario``, ``agent``, ``budget``, ``output`` (Path), ``seed``, ``traffic``,
    ``neighbourhoods``, ``blends``, ``neighbourhood_size``, ``explore_every``,
    ``max_evaluations``, ``workers``, ``quiet``.
    """
    parser.add_argument(
        "scenario", help="bundled scenario (overtake, left_turn, right_turn, parking) or YAML file"
    )
    parser.add_argument(
        "--agent",
        required=True,
        help="random, idle, idm, overtaker, oracle, or a stable-baselines3 model.zip, the path "
        "exactly (trusted files only: loading unpickles, and a model file can run any code)",
    )
    parser.add_argument(
        "--budget",
        type=positive_float,
        required=True,
        metavar="SECONDS",
        help="wall time of the search [s]",
    )
    parser.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    parser.add_argument(
        "--seed",
        type=non_negative_int,
        default=0,
        help="seed of the enumerations and the episodes (default 0)",
    )
    parser.add_argument(
        "--traffic",
        choices=("replay", "reactive"),
        default="replay",
        help="other vehicles follow their plans (replay, default) or react to the ego",
    )
    parser.add_argument(
        "--neighbourhoods",
        choices=("box", "cell", "adaptive"),
        default="box",
        help="around a failure: its binned features within a bin (box, default), its "
        "siblings with its scene timing (cell), or either by their failure rates (adaptive)",
    )
    parser.add_argument(
        "--blends",
        type=sibling_count,
        default=0,
        metavar="B",
        help="a cell neighbourhood (cell, adaptive) also plays up to B blends of the failure "
        "and its siblings, convex combinations that need no solver check (default 0)",
    )
    parser.add_argument(
        "--neighbourhood-size",
        type=neighbourhood_size,
        default=None,
        metavar="N",
        help="scenarios searched near each failure, besides a cell's blends (default 4)",
    )
    parser.add_argument(
        "--explore-every",
        type=explore_turn,
        default=None,
        metavar="K",
        help="while failures wait, one step in K explores the whole scenario and the others "
        "search near failures (default 3; 1: explore only)",
    )
    parser.add_argument(
        "--max-evaluations",
        type=episode_count,
        default=None,
        metavar="N",
        help="also stop after N episodes (default: the budget alone)",
    )
    parser.add_argument(
        "--workers",
        type=worker_count,
        default=1,
        metavar="K",
        help="play K episodes side by side, each in its own process, while the solver "
        "chooses the next (default 1: one at a time, here); the search depends on K: the same "
        "seed and K give the same run",
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")


def resolve_scenario(text: str) -> ScenarioSpec:
    """Return the abstract scenario of a bundled name or a YAML path (a file of that name wins).

    Raises:
        SpecError: Neither a bundled name nor a file (the closest name is suggested), or a YAML
            that is not a valid scenario.
    """
    from tscenv.data import load_named_scenario

    return load_named_scenario(text)


def check_output(out: Path) -> None:
    """Check that ``out`` can be the output folder (it is one, or nothing is there).

    Raises:
        SpecError: ``out`` is a file.
    """
    if out.exists() and not out.is_dir():
        raise SpecError(
            f"{out} is a file: name a folder for {', '.join(OUTPUT_FILES)}", key="--output"
        )


def write_results(
    report: FalsifyReport,
    spec: ScenarioSpec,
    out: Path,
    *,
    agent: str,
    config: FalsifyConfig,
    scenario: str | None = None,
) -> dict[str, Any]:
    """Write the report's files into ``out``, each atomically; return the summary.

    ``scenario``: the scenario as the command line named it (for the command that repeats the
    run; None: the spec's file, or its name).

    The files are written into a hidden folder inside ``out`` and each is renamed into place,
    so a file is either the old one or the new one, never cut off (the PNG included, which
    matplotlib writes in place).
    """
    from tscenv.evaluation.falsify_report import write_falsify

    with tempfile.TemporaryDirectory(prefix=".falsify.", dir=out) as tmp:
        with warnings.catch_warnings():  # a map without failures has an empty legend
            warnings.filterwarnings("ignore", "No artists with labels", UserWarning)
            summary = write_falsify(
                report, spec, Path(tmp), agent=agent, config=config, scenario=scenario
            )
        for name in OUTPUT_FILES:
            os.replace(Path(tmp) / name, out / name)
    return summary


@contextlib.contextmanager
def stop_on_ctrl_c() -> Iterator[Callable[[], bool]]:
    """Yield a ``should_stop`` for :meth:`Falsifier.run` that the first Ctrl-C sets.

    The first SIGINT only asks the search to stop after the current episode (a
    KeyboardInterrupt raised inside a ``__del__``, z3's for one, would be printed and lost); a
    second one interrupts at once. Outside the main thread, where Python cannot set a signal
    handler, Ctrl-C keeps its default behaviour.
    """
    requested = False

    def handler(signum: int, frame: Any) -> None:
        nonlocal requested
        if requested:
            raise KeyboardInterrupt
        requested = True

    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield lambda: requested
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler if previous is None else previous)


class Progress:
    """Progress on stderr: a bar over the budget, and a line per failure found.

    Args:
        spec: The scenario searched (its quantities count behaviours).
        total: The budget [s].
        desc: The bar's label.
        enabled: False: print nothing.
    """

    def __init__(self, spec: ScenarioSpec, total: float, desc: str, *, enabled: bool) -> None:
        self.spec = spec
        self.start = time.perf_counter()
        """ When the search started (the bar counts seconds from here) """
        self.behaviours: set[Any] = set()
        """ The behaviour keys of the failures so far """
        self.played = 0
        self.failures = 0
        self.bar: Any = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                total=max(1, round(total)),
                desc=desc,
                bar_format="{l_bar}{bar}| {n:.0f}/{total} s{postfix}",
            )

    def __call__(self, outcome: EpisodeOutcome) -> None:
        """Count one episode; print a line if it failed."""
        from tscenv.scenario.behaviour import scenario_behaviour

        self.played += 1
        if outcome.mode is not None:
            self.failures += 1
            key = scenario_behaviour(outcome.scenario, self.spec.quantities).key
            new = key not in self.behaviours
            self.behaviours.add(key)
        if self.bar is None:
            return
        self.bar.n = min(time.perf_counter() - self.start, self.bar.total)
        self.bar.set_postfix_str(
            f"{self.played} played, {self.failures} failed, {len(self.behaviours)} distinct",
            refresh=False,
        )
        if outcome.mode is not None:
            detail = f": {outcome.detail}" if outcome.detail else ""
            self.bar.write(
                f"failure {self.failures} at {self.bar.n:.0f} s ({outcome.phase}"
                f"{', new behaviour' if new else ''}): {outcome.scenario.id}: "
                f"{outcome.mode}{detail}",
                file=sys.stderr,
            )
        self.bar.refresh()

    def close(self) -> None:
        """End the bar."""
        if self.bar is not None:
            self.bar.close()


def run(args: argparse.Namespace) -> int:
    """Run ``tscenv falsify``; return the exit status (bad input raises TscenvError: 2).

    Everything the search needs is checked before it starts: the scenario, the agent (and, for
    a bundled scenario, that it can drive it), the output folder.
    """
    from tscenv.data import bundled_names
    from tscenv.evaluation.falsify import Falsifier, FalsifyConfig
    from tscenv.evaluation.policy import agent_registry

    agents = agent_registry()
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    agent = str(args.agent)
    out = Path(args.output)
    check_output(out)
    spec = resolve_scenario(str(args.scenario))
    overrides = agents.env_overrides(agent, spec)
    model = agents.is_model(agent)
    if model:
        agents.require_rl()
    if str(args.scenario) in bundled_names():  # a library to try the agent on: before the search
        _probe_agent(args, agents, overrides, model=model)
    config = FalsifyConfig(
        budget=args.budget,
        seed=args.seed,
        max_evaluations=args.max_evaluations,
        traffic=args.traffic,
        workers=args.workers,
        kinds=args.neighbourhoods,
        blends=args.blends,
        **_given(neighbourhood=args.neighbourhood_size, explore_every=args.explore_every),
    )
    out.mkdir(parents=True, exist_ok=True)
    if model:
        print(f"tscenv: warning: {agents.model_warning(agent)}", file=sys.stderr)
        warnings.simplefilter("ignore", agents.UntrustedModelWarning)  # said once, here

    falsifier = Falsifier(
        spec,
        lambda env, seed: agents.make_agent(agent, env, seed=seed),
        config,
        env_overrides=overrides,
    )
    progress = Progress(spec, config.budget, f"{agent} on {spec.name}", enabled=not args.quiet)
    try:
        with stop_on_ctrl_c() as should_stop:
            report = falsifier.run(progress, should_stop=should_stop)
    finally:
        progress.close()
    summary = write_results(
        report, spec, out, agent=agent, config=config, scenario=str(args.scenario)
    )
    modes = ", ".join(f"{m} {n}" for m, n in sorted(summary["failure_modes"].items()))
    print(
        f"{agent} on {spec.name}: {summary['evaluated']} scenarios played in "
        f"{summary['seconds']:.0f} s ({summary['explored']} explored, "
        f"{summary['evaluated'] - summary['explored']} near failures; stopped by "
        f"{report.stopped_by}): {summary['failures']} failures"
        f"{f' ({modes})' if modes else ''}, {summary['distinct_failure_behaviours']} distinct "
        f"failure behaviours, {summary['neighbourhoods_proved_empty']} neighbourhoods proved empty"
    )
    print(f"wrote {out / OUTPUT_FILES[0]}, {', '.join(OUTPUT_FILES[1:])}")
    if report.stopped_by == "interrupted":
        print("tscenv: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK


def _given(**options: int | None) -> dict[str, int]:
    """The options given on the command line (None: left to ``FalsifyConfig``'s default)."""
    return {name: value for name, value in options.items() if value is not None}


def _probe_agent(
    args: argparse.Namespace, agents: AgentRegistry, overrides: Mapping[str, Any], *, model: bool
) -> None:
    """Try the agent on the bundled scenario's env: a model's spaces, or making a baseline."""
    from tscenv.evaluation.episodes import make_env

    agent = str(args.agent)
    probe = make_env(
        "TSC-v0", {**overrides, "scenario": str(args.scenario), "traffic": args.traffic}
    )
    try:
        if model:  # before anything is unpickled
            agents.check_model_spaces(agent, probe)
        else:
            agents.make_agent(agent, probe, seed=args.seed)
    finally:
        probe.close()


__all__ = [
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "OUTPUT_FILES",
    "Progress",
    "add_arguments",
    "check_output",
    "resolve_scenario",
    "run",
    "stop_on_ctrl_c",
    "write_results",
]
