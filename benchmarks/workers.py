"""Enumeration on 1 and 2 workers against one solver and a bare z3 loop, in one run.

Run: ``python -m benchmarks.workers [-n 300] [--repeats 3] [--cubes 4] [--fit-cubes 16]
[--quick]``.

On the bundled overtaking (seed 0), each repeat runs, in turn:

- ``bare z3 loop``: the project's encoding and feature projection (``ScenarioEncoding``,
  ``FeatureEncoding``), one incremental solver, its first check in the enumerator's steps, then
  check, read the projection's literals, add the blocking clause, ``n`` times: no steering, no
  trajectory extraction, no verification. The pace of z3 on this encoding, nothing around it.
- ``one solver``: ``tscenv sample``'s default search (``Enumerator.run``), its verifier in one
  second process (``tscenv sample`` takes one per core, ``tscenv.parallel.verifier_processes``;
  by default the solver is the slower, so one is kept here as in the earlier runs), every model
  verified and monitored.
- ``cubes, K workers`` for K = 1 and 2: ``tscenv sample --workers K`` (``tscenv.solve.workers``,
  ``--cubes`` cubes), each worker verifying its own models; the two write the same library
  (checked: their digests are compared).

Reported: the median wall time of each over the repeats, its rate, and its ratio to the bare
loop of the same repeat (medians of the per-repeat ratios), and 2 workers against 1 worker and
against one solver.

The scaling model: one run at K = 1 with ``--fit-cubes`` cubes measures each cube's time to its
first model (its first checks) and its time per later model; the time of K workers on C = K
cubes for ``n`` models is then ``first + (n / K - 1) * per_model + merge * n``, with the medians
over the cubes and the merge's own cost per model (the run's wall time less the cubes' work).
Assumptions: cubes are alike (the median stands for all), a cube's time per model does not
depend on how many cubes share the class space (a cube of 1/C of the classes blocks fewer, so
this overestimates), workers do not slow each other (one core each), and the merge is one
process. Writes ``benchmarks/results/workers.json``.
"""

from __future__ import annotations

import argparse
import hashlib
import time
from typing import Any

import z3

from benchmarks.common import median, write_json
from tscenv.data import bundled_scenario
from tscenv.encoding.features import FeatureEncoding
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import dumps_scenario
from tscenv.solve.enumerate import EnumerationStats, Enumerator
from tscenv.solve.scenario import slice_range
from tscenv.solve.solver import make_solver
from tscenv.solve.workers import run_cubes
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec

SCALING_WORKERS = (1, 2, 4, 8, 16, 32, 64)
""" Worker counts the scaling model predicts """


def bare_loop(spec: ScenarioSpec, n: int, seed: int) -> float:
    """Seconds for ``n`` models of the bare loop (module doc)."""
    start = time.perf_counter()
    enc = ScenarioEncoding(spec, slice_range(spec)[0], canonical=False)
    solver = make_solver(enc, SolverConfig(seed=seed))
    solver.add(*enc.assertions())
    solver.check()
    solver.add(*enc.add_canonical())
    solver.check()
    proj = FeatureEncoding(enc, spec.features())
    solver.add(*proj.definitions)
    found = 0
    while found < n and solver.check() == z3.sat:
        solver.add(proj.blocking(proj.truth(solver.model())))
        found += 1
    return time.perf_counter() - start


def _digest(scenarios: list[ConcreteScenario]) -> str:
    text = "\n".join(dumps_scenario(sc) for sc in scenarios)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def one_solver(spec: ScenarioSpec, n: int, seed: int) -> tuple[float, str]:
    """Seconds for ``n`` models of the default search, and the library's digest."""
    start = time.perf_counter()
    scenarios = list(Enumerator(spec, config=SolverConfig(seed=seed)).run(n, verify_workers=1))
    return time.perf_counter() - start, _digest(scenarios)


def on_cubes(
    spec: ScenarioSpec, n: int, seed: int, cubes: int, workers: int
) -> tuple[float, str, EnumerationStats]:
    """Seconds for ``n`` models on ``cubes`` cubes and ``workers`` workers, digest, stats."""
    stats = EnumerationStats()
    start = time.perf_counter()
    config = SolverConfig(seed=seed)
    scenarios = list(run_cubes(spec, n, cubes=cubes, workers=workers, config=config, stats=stats))
    return time.perf_counter() - start, _digest(scenarios), stats


def fit(stats: EnumerationStats, n: int, wall: float) -> dict[str, Any]:
    """The scaling model's constants from a one-worker cube run, and its predictions."""
    cubes = len(stats.cube_seconds)
    per_cube = n / cubes
    first = median(stats.cube_first_seconds)
    later = [
        (busy - f) / (per_cube - 1)
        for busy, f in zip(stats.cube_seconds, stats.cube_first_seconds, strict=True)
    ]
    per_model = median(later)
    merge = max(0.0, wall - sum(stats.cube_seconds)) / n
    predicted = {
        str(k): {str(m): first + (m / k - 1) * per_model + merge * m for m in (300, 1000, 10000)}
        for k in SCALING_WORKERS
    }
    return {
        "cubes": cubes,
        "models": n,
        "first_model_s": first,
        "per_model_s": per_model,
        "merge_per_model_s": merge,
        "predicted_seconds": predicted,
    }


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the figures, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=300, help="models per run (default 300)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cubes", type=int, default=4, help="cubes of the worker runs")
    parser.add_argument("--fit-cubes", type=int, default=16, help="cubes of the model's run")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="60 models, 1 repeat, 8 fit cubes")
    args = parser.parse_args(argv)
    if args.quick:
        args.n, args.repeats, args.fit_cubes = 60, 1, 8
    spec = load_scenario(bundled_scenario("overtake"))
    rows: dict[str, list[float]] = {}
    ratios: dict[str, list[float]] = {}
    digests: dict[str, set[str]] = {}
    for r in range(args.repeats):
        bare = bare_loop(spec, args.n, args.seed)
        runs = {"bare z3 loop": bare}
        runs["one solver"], digest = one_solver(spec, args.n, args.seed)
        digests.setdefault("one solver", set()).add(digest)
        for k in (1, 2):
            name = f"{args.cubes} cubes, {k} worker{'s' if k > 1 else ''}"
            runs[name], digest, _ = on_cubes(spec, args.n, args.seed, args.cubes, k)
            digests.setdefault("cubes", set()).add(digest)
        for name, seconds in runs.items():
            rows.setdefault(name, []).append(seconds)
            ratios.setdefault(name, []).append(seconds / bare)
        print(f"repeat {r + 1}: " + ", ".join(f"{k} {v:.1f} s" for k, v in runs.items()))
    table = [
        {
            "run": name,
            "seconds": median(times),
            "per_second": args.n / median(times),
            "time_over_bare": median(ratios[name]),
        }
        for name, times in rows.items()
    ]
    by = {row["run"]: row for row in table}
    one, two = (by[f"{args.cubes} cubes, {k} worker{'s' if k > 1 else ''}"] for k in (1, 2))
    speedup = {
        "2_workers_over_1": one["seconds"] / two["seconds"],
        "2_workers_over_one_solver": by["one solver"]["seconds"] / two["seconds"],
    }
    same = len(digests["cubes"]) == 1
    print(f"== {args.n} overtakings, medians of {args.repeats}")
    for row in table:
        print(
            f"  {row['run']:<22} {row['seconds']:7.1f} s  {row['per_second']:6.1f} / s  "
            f"{row['time_over_bare']:5.2f} x the bare loop"
        )
    print(
        f"  2 workers / 1 worker: {speedup['2_workers_over_1']:.2f}x; / one solver: "
        f"{speedup['2_workers_over_one_solver']:.2f}x; the same library for 1 and 2 workers: "
        f"{'yes' if same else 'NO'}"
    )
    fit_n = args.fit_cubes * max(4, args.n // args.fit_cubes)
    wall, _, stats = on_cubes(spec, fit_n, args.seed, args.fit_cubes, 1)
    model = fit(stats, fit_n, wall)
    print(
        f"== scaling model ({args.fit_cubes} cubes, {fit_n} models on 1 worker, {wall:.1f} s): "
        f"first model {model['first_model_s']:.2f} s, then {1000 * model['per_model_s']:.0f} ms "
        f"per model, merge {1000 * model['merge_per_model_s']:.1f} ms per model"
    )
    for k, by_n in model["predicted_seconds"].items():
        print(f"  {k:>2} workers: " + ", ".join(f"{m} models {t:.1f} s" for m, t in by_n.items()))
    out = {
        "scenario": "overtake",
        "n": args.n,
        "repeats": args.repeats,
        "cubes": args.cubes,
        "rows": table,
        "speedup": speedup,
        "same_library_for_1_and_2_workers": same,
        "model": model,
    }
    print(f"wrote {write_json('workers', out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
