"""Distinct failures per minute: falsification, library evaluation and cross-entropy sampling.

Run: ``python -m benchmarks.falsify [--budget 120] [--agent overtaker] [--seed 0]
[--neighbourhoods box|cell|adaptive] [--blends B] [-o DIR]``.

For one agent on the bundled overtaking and one time budget each, three ways to find scenarios
the agent fails, counted in distinct failures (``tscenv.scenario.behaviour``: behaviours, not
solver classes):

- **falsify**: ``tscenv falsify overtake --agent A --budget B`` itself
  (:mod:`tscenv.evaluation.falsify`); its failures are then checked with ``tscenv verify
  --spec`` and replayed with ``tscenv evaluate --library failures.jsonl --split all``, which
  must fail every one of them again;
- **library**: ``TSCOvertake-v0``'s default library of ``--library-size`` scenarios (every
  split; the shipped 500 and, beyond them, the same enumeration continued, made once and cached
  before the clock starts) played in a random order, as ``tscenv evaluate`` plays it (one env, a
  reset per scenario), until the budget ends. A library the budget outlasts caps this method at
  the failures it holds: the row then says ``exhausted`` and the ratio is a bound;
- **cross-entropy**: VerifAI's cross-entropy sampler over the same binned features (the
  initial speeds and the gap): a categorical distribution per feature over the bins the shipped
  library occupies, uniform at first; each sample is a box of one bin per feature, which the
  solver turns into a verified scenario (an Enumerator of the overtaking constrained to the box,
  n = 1, the classes played so far blocked; an empty box costs its check and counts as a
  non-failure) that the agent plays; after every batch the distribution moves towards the bins
  of the batch's failures (smoothed, with a floor so every bin keeps being tried).

Prints a table (scenarios played, failures, distinct failures, distinct per minute) and writes
``benchmarks/results/falsify.json``; the falsify run's folder is ``-o`` (default
``benchmarks/results/falsify/``).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.common import RESULTS, write_json
from tscenv.cli import main as tscenv_main
from tscenv.errors import SolverTimeout, TscenvError, UnsatisfiableError
from tscenv.evaluation.falsify import binned
from tscenv.evaluation.falsify_play import play_scenario
from tscenv.scenario.behaviour import scenario_behaviour
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.spec.coverage import BinsFeature, Feature
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.scene import Linear

SCENARIO = "overtake"
""" The bundled scenario of the benchmark """
ENV = "TSCOvertake-v0"
""" Its registered env (the shipped library) """

LIBRARY_SIZE = 1500
""" Scenarios of the library method's library: more than it plays in 120 s (about 630 at 0.19 s
an episode on the 2-core machine), so that the budget, not the library, ends it """

BATCH = 8
""" Cross-entropy: samples between two refits of the distribution """
SMOOTHING = 0.7
""" Cross-entropy: weight of the elite frequencies in a refit (1 - it: the old distribution) """
FLOOR = 0.05
""" Cross-entropy: share of the distribution spread uniformly over every bin after a refit """
EDGE = 1e-3
""" Cross-entropy: a box stops this short of its upper edge, the next bin's lower one [unit of
the feature] (the solver likes vertices: a closed box would give that bin) """


@dataclasses.dataclass
class MethodResult:
    """What one method found within the budget."""

    method: str
    played: int = 0
    failures: list[ConcreteScenario] = dataclasses.field(default_factory=list)
    seconds: float = 0.0
    extra: dict[str, Any] = dataclasses.field(default_factory=dict)

    def row(self, spec: ScenarioSpec) -> dict[str, Any]:
        """The table row: counts, distinct failures and their rate per minute."""
        distinct = len({scenario_behaviour(sc, spec.quantities).key for sc in self.failures})
        return {
            "method": self.method,
            "played": self.played,
            "failures": len(self.failures),
            "distinct_failures": distinct,
            "seconds": round(self.seconds, 1),
            "distinct_per_minute": round(60.0 * distinct / self.seconds, 2) if self.seconds else 0,
            **self.extra,
        }


def agent_factory(agent: str) -> Any:
    """Return ``(env, seed) -> policy`` for a baseline name or a model file."""
    from tscenv.evaluation.policy import agent_registry

    agents = agent_registry()
    return lambda env, seed: agents.make_agent(agent, env, seed=seed)


def run_falsify(
    agent: str, budget: float, seed: int, out: Path, options: Sequence[str] = ()
) -> MethodResult:
    """Run ``tscenv falsify`` (with ``options``) and check its failures: verifier, replay.

    Raises:
        TscenvError: A command failed.
    """
    from tscenv.data import bundled_scenario
    from tscenv.scenario.io import read_library

    argv = ["falsify", SCENARIO, "--agent", agent, "--budget", f"{budget:g}"]
    argv += ["--seed", str(seed), "-o", str(out), "-q", *options]
    if tscenv_main(argv) != 0:
        raise TscenvError("tscenv falsify failed")
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    failures = read_library(out / "failures.jsonl") if summary["failures"] else []
    result = MethodResult("falsify", played=summary["evaluated"], seconds=summary["seconds"])
    result.failures = failures
    result.extra["neighbourhoods_proved_empty"] = summary["neighbourhoods_proved_empty"]
    if not failures:
        return result
    library = str(out / "failures.jsonl")
    verified = tscenv_main(["verify", library, "--spec", str(bundled_scenario(SCENARIO))]) == 0
    replay = out / "replay"
    argv = ["evaluate", "--env", ENV, "--library", library, "--split", "all", "--agent", agent]
    argv += ["--episodes", str(len(failures)), "--seed", str(seed), "-o", str(replay), "-q"]
    if tscenv_main(argv) != 0:
        raise TscenvError("tscenv evaluate failed on the falsify failures")
    with (replay / "episodes.csv").open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    result.extra["all_verified"] = verified
    result.extra["fail_again_on_replay"] = sum(r["success"] == "False" for r in rows)
    return result


def run_library(
    agent: str, budget: float, seed: int, spec: ScenarioSpec, size: int = LIBRARY_SIZE
) -> MethodResult:
    """Play the default library of ``size`` scenarios in a random order until the budget ends."""
    from tscenv.evaluation.episodes import EpisodePlan, make_env, run_episode
    from tscenv.evaluation.policy import agent_registry

    agents = agent_registry()
    make = agent_factory(agent)
    env = make_env(ENV, {**agents.env_overrides(agent, spec), "library_size": size})
    result = MethodResult("library")
    try:
        library: list[ConcreteScenario] = list(env.unwrapped.scenarios)
        order = np.random.default_rng(seed).permutation(len(library))
        start = time.perf_counter()
        for k, index in enumerate(order):
            if time.perf_counter() - start >= budget:
                break
            plan = EpisodePlan(episode=k, scenario_index=int(index), seed=seed)
            episode = run_episode(env, make(env, seed), plan)
            result.played += 1
            if not episode.success:
                result.failures.append(library[int(index)])
        result.seconds = time.perf_counter() - start
        result.extra["library_scenarios"] = len(library)
        result.extra["exhausted"] = result.played == len(library)
    finally:
        env.close()
    return result


def box_spec(spec: ScenarioSpec, box: Mapping[BinsFeature, tuple[float, float]]) -> ScenarioSpec:
    """Return ``spec`` with every feature of ``box`` held in its range (lo <= value <= hi)."""
    extra: list[Linear] = []
    for f, (lo, hi) in box.items():
        terms, constant = f.expr.terms, f.expr.constant
        extra.append(Linear(terms, constant - lo, ">=", f"{f.text} >= {lo:g}"))
        extra.append(Linear(terms, constant - hi, "<=", f"{f.text} <= {hi:g}"))
    return dataclasses.replace(spec, constraints=spec.constraints + tuple(extra))


def library_support(
    library: Sequence[ConcreteScenario], features: Sequence[Feature]
) -> list[list[float]]:
    """Return, per feature, the lower edges of the bins the library's scenarios occupy."""
    support = []
    for f in features:
        edges = {sc.features[f.text][0] for sc in library if f.text in sc.features}
        support.append(sorted(float(e) for e in edges if e is not None))
    return support


def run_cross_entropy(agent: str, budget: float, seed: int, spec: ScenarioSpec) -> MethodResult:
    """Sample boxes of bins, solve, play, refit towards the failures (module doc)."""
    from tscenv.envs.library import default_library
    from tscenv.evaluation.policy import agent_registry
    from tscenv.solve.enumerate import Enumerator
    from tscenv.spec.config import SolverConfig

    agents = agent_registry()
    make = agent_factory(agent)
    overrides = agents.env_overrides(agent, spec)
    features = binned(spec, spec.features())
    shipped = default_library(SCENARIO, progress=False)
    n_slices = shipped[0].n_slices
    support = library_support(shipped, features)
    probs = [np.full(len(edges), 1.0 / len(edges)) for edges in support]
    rng = np.random.default_rng(seed)
    seen: list[Mapping[str, Any]] = []
    result = MethodResult("cross-entropy")
    samples = empty = 0
    batch: list[tuple[list[int], bool]] = []
    start = time.perf_counter()
    while time.perf_counter() - start < budget:
        picks = [int(rng.choice(len(p), p=p)) for p in probs]
        box = {
            f: (support[i][b], support[i][b] + f.width - EDGE)
            for i, (f, b) in enumerate(zip(features, picks, strict=True))
        }
        config = SolverConfig(seed=seed * 1_000_003 + samples)
        samples += 1
        enumerator = Enumerator(
            box_spec(spec, box), features=spec.features(), config=config, slices=n_slices
        )
        try:
            enumerator.block(seen)
            found = list(enumerator.run(1, verify_workers=0))
        except (UnsatisfiableError, SolverTimeout):
            found = []
        failed = False
        if found:
            sc = dataclasses.replace(found[0], id=f"{spec.name}-ce{result.played:07d}")
            seen.append(sc.features)
            info = play_scenario(spec, sc, make, seed=seed, env_overrides=overrides)
            result.played += 1
            failed = not info.get("success")
            if failed:
                result.failures.append(sc)
        else:
            empty += 1
        batch.append((picks, failed))
        if len(batch) == BATCH:
            probs = refit(probs, [p for p, bad in batch if bad])
            batch = []
    result.seconds = time.perf_counter() - start
    result.extra["samples"] = samples
    result.extra["empty_boxes"] = empty
    return result


def refit(probs: Sequence[np.ndarray], elites: Sequence[Sequence[int]]) -> list[np.ndarray]:
    """Return the distributions moved towards the elites' bins (smoothed, with a floor)."""
    if not elites:
        return list(probs)
    out = []
    for i, p in enumerate(probs):
        counts = np.bincount([e[i] for e in elites], minlength=len(p)).astype(float)
        moved = SMOOTHING * counts / counts.sum() + (1.0 - SMOOTHING) * p
        out.append((1.0 - FLOOR) * moved + FLOOR / len(p))
    return out


def table(rows: Sequence[dict[str, Any]]) -> str:
    """Return the Markdown table of the rows."""
    lines = [
        "| method | scenarios played | failures | distinct failures | seconds | distinct / min |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        method = f"{r['method']} (ran out)" if r.get("exhausted") else r["method"]
        lines.append(
            f"| {method} | {r['played']} | {r['failures']} | {r['distinct_failures']} | "
            f"{r['seconds']:.0f} | {r['distinct_per_minute']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark, print the table, write the JSON (2 on bad input)."""
    from tscenv.replay.scenarios import resolve_spec

    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.falsify", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--budget", type=float, default=120.0, help="seconds per method (120)")
    parser.add_argument("--agent", default="overtaker", help="agent under test (overtaker)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--library-size",
        type=int,
        default=LIBRARY_SIZE,
        help=f"scenarios of the library method's library ({LIBRARY_SIZE})",
    )
    parser.add_argument(
        "--neighbourhoods",
        choices=("box", "cell", "adaptive"),
        default="box",
        help="falsify's neighbourhoods (tscenv falsify --neighbourhoods; box)",
    )
    parser.add_argument(
        "--blends", type=int, default=0, help="blends per cell neighbourhood (tscenv falsify)"
    )
    parser.add_argument("-o", "--output", type=Path, default=RESULTS / "falsify")
    args = parser.parse_args(argv)
    if not args.budget > 0:
        parser.error("--budget must be positive")
    if args.library_size < 1:
        parser.error("--library-size must be at least 1")
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    spec = resolve_spec(SCENARIO)
    try:
        results = [
            run_falsify(
                args.agent,
                args.budget,
                args.seed,
                args.output,
                ["--neighbourhoods", args.neighbourhoods, "--blends", str(args.blends)],
            ),
            run_library(args.agent, args.budget, args.seed, spec, args.library_size),
            run_cross_entropy(args.agent, args.budget, args.seed, spec),
        ]
    except TscenvError as exc:
        print(f"benchmarks.falsify: error: {exc}", file=sys.stderr)
        return 2
    rows = [r.row(spec) for r in results]
    falsify, library = rows[0], rows[1]
    ratio = (
        falsify["distinct_failures"] / library["distinct_failures"]
        if library["distinct_failures"]
        else None
    )
    data = {
        "scenario": SCENARIO,
        "agent": args.agent,
        "budget_s": args.budget,
        "seed": args.seed,
        "neighbourhoods": args.neighbourhoods,
        "blends": args.blends,
        "rows": rows,
        "falsify_over_library": ratio,
    }
    print(table(rows))
    if "all_verified" in falsify:
        print(
            f"falsify: {falsify['failures']} failures, all pass tscenv verify: "
            f"{falsify['all_verified']}; fail again on replay: {falsify['fail_again_on_replay']}"
            f"/{falsify['failures']}"
        )
    if library.get("exhausted"):
        print(
            f"the library ran out ({library['played']} scenarios in {library['seconds']:.0f} s): "
            "its row holds every failure it has, and the ratio is a lower bound"
        )
    if ratio is not None:
        print(f"distinct failures, falsify / library: {ratio:.2f} (target >= 3)")
    print(f"wrote {write_json('falsify', data)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
