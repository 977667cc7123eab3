"""All-SMT enumeration against rejection-sampling peers, in one run, on the overtaking.

Run: ``python -m benchmarks.peers [--attempts 1000] [--budget 20] [--quick]``.

Every generator must produce overtakings that a judge accepts. The judge is the same for all: on
states sampled every 0.1 s it checks the vehicle limits (speed, curvature, lateral and
longitudinal acceleration of the kinematic single-track model), the road, the absence of body
overlap, the ``always`` formulas, and that the scenes of ``overtake.yaml`` are realised in
order (a consistent split of the samples into scenes, as ``SceneTracker`` defines it). Two runs
are distinct when their class keys differ, computed from the sampled states: the scene of every
slice (at the slice's midpoint, on the canonical split that moves to the next scene as early as
the rest of the run allows) and whether each slice drives straight or turns. A rejected run is
counted under the first check that fails, in the order above.

- Peer (a), naive: initial states and piecewise-constant steering and acceleration inputs (one
  per second) drawn uniformly within the vehicle limits, simulated with the rear-axle
  kinematic single-track model.
- Peer (b), strong, the way parameter-variation users do it: the overtaken car drives at a
  random constant speed; the ego follows at a random gap and speed, speeds up with a random
  acceleration, changes lane at a random time over a random duration (a smooth lateral
  profile), and cuts back in at a random time over a random duration.
- Peer (b), IDM/MOBIL, the way Scenic and highway-env users do it: highway-env's
  ``IDMVehicle`` drives the ego, with a random desired speed (above the other car's) and
  politeness, behind the other car in the right lane at a random gap and speed, on a bare
  highway-env ``Road`` whose ``StraightLane`` lanes match the scenario's road; the other car
  drives at a random constant speed in the scenario's allowed range. Both bodies have the
  scenario's dimensions. highway-env is stepped at 10 Hz; its body-centre states are converted
  to the judge's rear-axle reference (``tscenv.replay.frame``). MOBIL has no keep-right rule:
  it pulls out but never cuts back in, since the lane behind the other car gains it nothing.
  So the scenario program does what a Scenic user would, in both variants: at a random time,
  once the ego is ahead of the other car, it sets the ego's target lane back to the right lane
  and ends MOBIL's lane changes. The variants differ only in the constants:

  - ``shipped``: every IDM/MOBIL and controller constant as highway-env ships it. No run is
    valid: the lateral controller (``KP_LATERAL`` = 1/0.6 s, ``KP_HEADING`` = 1/0.2 s) crosses
    the lane in about 1 s, at a peak lateral acceleration of about 25 m/s^2 (the limit is
    0.4 g), and at low speed beyond the steering's curvature; IDM speeds up at up to
    ``COMFORT_ACC_MAX`` = 3 m/s^2 (the limit is 1) and brakes at up to ``ACC_MAX`` = 6. On the
    full run (1000 attempts, seed 0) the first failing check was the ego's lateral acceleration
    in 873 runs and its curvature in 127; every run also broke the acceleration limit, 277 the
    braking limit.
  - ``tuned``: the constants chosen for the limits (``peer_generators.tuned_constants``):
    IDM's comfortable acceleration below ``a_max``, its braking clipped at ``a_min``, MOBIL's
    acceleration gain threshold scaled down with it, and a critically damped lateral loop
    (a lane change in about 4 s, peak lateral acceleration half the limit). Its rejections are
    all scenes: a start inside the follow scene's 1 s headway (the gap is drawn from 8-40 m as
    for peer (b)), or a pass or cut-back that comes too late.
- all-SMT: ``tscenv``'s enumerator (every model verified and monitored as well); its models are
  sampled every 0.1 s and judged like the peers', and counted distinct by the judge's key.

The judge is ``benchmarks.peer_judge``, the peers are ``benchmarks.peer_generators``. All run in
one process on one core (all-SMT verifies its models in-process), taking turns of ``TURN`` seconds,
so that a shared machine's load falls on all alike. Reported for every generator: valid runs and
distinct classes after ``--attempts`` attempts (models for all-SMT) and the valid distinct classes
per second (the generator's time, judge included); the classes each reaches within the same
wall-time budget ``--budget``; and the share of the feasible cells of a small coverage grid
(``GRID``: the other car's initial speed by the initial gap) that its valid runs hit. The feasible
cells are those ``tscenv``'s sweep (``tscenv.solve.sweep``) decides SAT, each with a verified
witness, so all-SMT hits them all; the infeasible ones are UNSAT, with an unsat core.

Writes ``benchmarks/results/peers.json``.
"""

from __future__ import annotations

import argparse
import math
import time
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from benchmarks.common import write_json
from benchmarks.peer_generators import DT, Actors, Make, generators
from benchmarks.peer_judge import Judge, sample_concrete
from tscenv.data import bundled_scenario
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import loads_scenario
from tscenv.solve.enumerate import Enumerator
from tscenv.solve.sweep import Axis, parse_axis, run_sweep
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify.semantics import attribute

GRID = ("other.v@0=8:32:4", "other.rear@0 - ego.front@0=0:75:15")
""" The coverage grid: the other car's initial speed [m/s] by the initial gap [m] """

CELL_TOL = 1e-6
""" Slack at a bin's edges when a sweep's witness is checked to lie in its cell [m, m/s] """


@dataclass
class Grid:
    """The coverage grid and its feasible cells, as the sweep decided them."""

    axes: Sequence[Axis]
    feasible: set[tuple[int, ...]]
    witnesses: dict[tuple[int, ...], ConcreteScenario]
    """ The sweep's verified witness of every feasible cell """
    infeasible: int

    def values(self, actors: Actors) -> list[float]:
        """Return the value of every axis's expression on a run."""
        out = []
        for axis in self.axes:
            value = axis.expr.constant
            for term in axis.expr.terms:
                j = round((term.time or 0.0) / DT)
                value += term.coefficient * float(attribute(actors[term.actor], term.attribute)[j])
            out.append(value)
        return out

    def cell(self, actors: Actors) -> tuple[int, ...] | None:
        """Return the grid cell of a run's initial state, or None outside the grid."""
        index = []
        for axis, value in zip(self.axes, self.values(actors), strict=True):
            k = math.floor((value - axis.lo) / axis.step)
            if not 0 <= k < len(axis.bins()):
                return None
            index.append(k)
        return tuple(index)

    def in_cell(self, actors: Actors, index: tuple[int, ...]) -> bool:
        """Whether a run lies in cell ``index``, up to ``CELL_TOL`` (witnesses lie on edges)."""
        return all(
            axis.bins()[k][0] - CELL_TOL <= value <= axis.bins()[k][1] + CELL_TOL
            for axis, k, value in zip(self.axes, index, self.values(actors), strict=True)
        )


def sweep_grid(spec: ScenarioSpec, seed: int) -> Grid:
    """Decide every cell of ``GRID`` with ``tscenv``'s sweep (on 2 worker processes)."""
    axes = [parse_axis(text, spec) for text in GRID]
    results = run_sweep(spec, axes, config=SolverConfig(seed=seed), workers=2)
    witnesses = {r.index: loads_scenario(r.witness) for r in results if r.witness}
    return Grid(
        axes=axes,
        feasible={r.index for r in results if r.verdict == "SAT"},
        witnesses=witnesses,
        infeasible=sum(r.verdict == "UNSAT" for r in results),
    )


@dataclass
class Trace:
    """One generator's output: every attempt's time and key; details of the first ``attempts``."""

    name: str
    attempts: int
    times: list[float] = field(default_factory=list)
    """ Generator time (judge included) at the end of each attempt [s] """
    keys: list[str | None] = field(default_factory=list)
    rejections: Counter[str] = field(default_factory=Counter)
    """ First failing check, over the first ``attempts`` """
    failing: Counter[str] = field(default_factory=Counter)
    """ Every failing check, over the first ``attempts`` """
    cells: set[tuple[int, ...]] = field(default_factory=set)
    """ Grid cells hit by the valid runs among the first ``attempts`` """

    @property
    def elapsed(self) -> float:
        """Generator time so far [s]."""
        return self.times[-1] if self.times else 0.0

    def row(self, budget: float, grid: Grid) -> dict[str, Any]:
        """Return the figures of the first ``attempts`` and of the wall-time budget."""
        n = min(self.attempts, len(self.keys))
        keys = [k for k in self.keys[:n] if k is not None]
        seconds = self.times[n - 1] if n else 0.0
        in_budget = {k for t, k in zip(self.times, self.keys, strict=True) if k and t <= budget}
        hit = self.cells & grid.feasible
        return {
            "generator": self.name,
            "attempts": n,
            "valid": len(keys),
            "distinct_classes": len(set(keys)),
            "seconds": seconds,
            "valid_distinct_per_second": len(set(keys)) / seconds if seconds > 0 else 0.0,
            "classes_in_budget": len(in_budget),
            "cells_hit": len(hit),
            "cells_share": len(hit) / len(grid.feasible) if grid.feasible else None,
            "rejections": dict(self.rejections.most_common()),
            "failing_checks": dict(self.failing.most_common()),
        }


TURN = 0.5
""" Generator time each generator gets in turn, so that all see the same machine load [s] """


def run_generators(
    jobs: list[tuple[Trace, Iterator[Actors]]], budget: float, judge: Judge, grid: Grid
) -> None:
    """Draw runs, generators taking turns, until each judged ``attempts`` and spent ``budget`` s."""
    active = list(jobs)
    while active:
        for job in list(active):
            if not _advance(*job, budget, judge, grid):
                active.remove(job)


def _advance(trace: Trace, runs: Iterator[Actors], budget: float, judge: Judge, grid: Grid) -> bool:
    """Give a generator one turn; return whether it has more to do."""
    stop = trace.elapsed + TURN
    while len(trace.keys) < trace.attempts or trace.elapsed < budget:
        if trace.elapsed >= stop:
            return True
        start = time.perf_counter()
        actors = next(runs, None)
        if actors is None:
            return False
        key, reason = judge.check(actors)
        trace.times.append(trace.elapsed + time.perf_counter() - start)
        trace.keys.append(key)
        if len(trace.keys) > trace.attempts:
            continue
        if key is None:
            trace.rejections[reason] += 1
            trace.failing.update(judge.failures(actors))
        elif (cell := grid.cell(actors)) is not None:
            trace.cells.add(cell)
    return False


def peer_runs(make: Make, spec: ScenarioSpec, seed: int) -> Iterator[Actors]:
    """Yield runs of a peer forever, from one seeded generator."""
    rng = np.random.default_rng(seed)
    while True:
        yield make(rng, spec)


def smt_runs(spec: ScenarioSpec, seed: int, class_keys: list[str]) -> Iterator[Actors]:
    """Yield the all-SMT enumerator's models, sampled every DT seconds; note their own keys."""
    # Verified in this process (no verifier worker): every generator runs on one core.
    for sc in Enumerator(spec, config=SolverConfig(seed=seed)).run(1_000_000, verify_workers=0):
        class_keys.append(sc.class_key)
        yield sample_concrete(sc)


def main(argv: list[str] | None = None) -> int:
    """Run the generators, print the table and the ratios, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--attempts", type=int, default=1000, help="attempts per generator")
    parser.add_argument("--budget", type=float, default=20.0, help="wall-time budget [s]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--quick", action="store_true", help="200 attempts (50 IDM), 50 models, 2 s budget"
    )
    args = parser.parse_args(argv)
    attempts = 200 if args.quick else args.attempts
    budget = 2.0 if args.quick else args.budget
    spec = load_scenario(bundled_scenario("overtake"))
    judge = Judge(spec)
    start = time.perf_counter()
    grid = sweep_grid(spec, args.seed)
    sweep_seconds = time.perf_counter() - start
    jobs = [
        (
            Trace(name, 50 if args.quick and name.startswith("idm") else attempts),
            peer_runs(make, spec, args.seed),
        )
        for name, make in generators(spec).items()
    ]
    smt = Trace("all-SMT", 50 if args.quick else attempts)
    own: list[str] = []
    jobs.append((smt, smt_runs(spec, args.seed, own)))
    run_generators(jobs, budget, judge, grid)
    traces = [trace for trace, _ in jobs]
    sampled = {index: sample_concrete(sc) for index, sc in grid.witnesses.items()}
    witness_cells = {index for index, a in sampled.items() if grid.in_cell(a, index)}
    witnesses_ok = all(judge.key(a) is not None for a in sampled.values())
    rows = [t.row(budget, grid) for t in traces]
    # all-SMT covers a grid with the sweep: its witnesses count, besides the enumerated models.
    rows[-1]["own_distinct_classes"] = len(set(own[: smt.attempts]))
    rows[-1]["cells_hit_by_enumeration"] = rows[-1]["cells_hit"]
    rows[-1]["cells_hit"] = len((smt.cells | witness_cells) & grid.feasible)
    rows[-1]["cells_share"] = rows[-1]["cells_hit"] / max(1, len(grid.feasible))
    report(rows, budget, grid, witness_cells, witnesses_ok)
    ratios = {}
    for r in rows[:-1]:
        ratios[r["generator"]] = {
            k: _ratio(rows[-1][k], r[k]) for k in ("valid_distinct_per_second", "classes_in_budget")
        }
    path = write_json(
        "peers",
        {
            "budget_s": budget,
            "grid": {
                "axes": list(GRID),
                "feasible": len(grid.feasible),
                "infeasible": grid.infeasible,
                "sweep_s": sweep_seconds,
                "witnesses_in_their_cells": witness_cells == grid.feasible,
                "witnesses_judged_valid": witnesses_ok,
            },
            "rows": rows,
            "ratios": ratios,
        },
    )
    print(f"wrote {path}")
    return 0


def _ratio(smt: float, peer: float) -> float | None:
    return smt / peer if peer > 0 else None


def report(
    rows: list[dict[str, Any]],
    budget: float,
    grid: Grid,
    witness_cells: set[tuple[int, ...]],
    witnesses_ok: bool,
) -> None:
    """Print the table, the ratios all-SMT / peer, and every peer's rejection reasons."""
    print(
        f"{'generator':<12} {'attempts':>8} {'valid':>6} {'classes':>7} {'s':>7} "
        f"{'distinct/s':>10} {f'in {budget:g} s':>8} {'cells':>7}"
    )
    for r in rows:
        print(
            f"{r['generator']:<12} {r['attempts']:>8} {r['valid']:>6} {r['distinct_classes']:>7} "
            f"{r['seconds']:>7.1f} {r['valid_distinct_per_second']:>10.2f} "
            f"{r['classes_in_budget']:>8} {r['cells_hit']:>3}/{len(grid.feasible):<3}"
        )
    smt = rows[-1]
    for r in rows[:-1]:
        parts = []
        for k, what in (
            ("valid_distinct_per_second", "distinct/s"),
            ("classes_in_budget", "in budget"),
        ):
            ratio = _ratio(smt[k], r[k])
            parts.append(f"{what} {'inf (none)' if ratio is None else f'{ratio:.2f}x'}")
        print(f"all-SMT / {r['generator']}: {', '.join(parts)}")
    print(
        f"grid {' x '.join(GRID)}: {len(grid.feasible)} feasible cells (sweep SAT), "
        f"{grid.infeasible} UNSAT; the sweep's witnesses hit "
        f"{len(witness_cells & grid.feasible)} of them"
        f"{', all judged valid' if witnesses_ok else ', NOT all judged valid'}"
    )
    print(
        f"all-SMT: {smt['own_distinct_classes']} distinct by its own class key; its enumerated "
        f"models hit {smt['cells_hit_by_enumeration']} cells, with the sweep's witnesses "
        f"{smt['cells_hit']}"
    )
    for r in rows:
        if r["rejections"]:
            first = ", ".join(f"{k} {v}" for k, v in r["rejections"].items())
            every = ", ".join(f"{k} {v}" for k, v in r["failing_checks"].items())
            print(f"{r['generator']} rejected by (first failing check): {first}")
            print(f"{r['generator']} failing checks (every one): {every}")


if __name__ == "__main__":
    raise SystemExit(main())
