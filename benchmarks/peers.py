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

A second class key, the grid key, counts every generator the same way: a valid run's cell of the
grid, computed by the judge from the sampled states (``peer_judge.Grid.cell``). Besides the
generators above, ``all-SMT grid`` enumerates with the grid's two axes as its only class-key
features (``EXPR in LO:HI:STEP``, ``GridEnumeration``): each model is a new cell, or one of the
open bins below an axis's first edge or from its last on, and the enumeration ends UNSAT, a proof
that no other cell is feasible. Its models are judged and counted by the judge's cell like the
peers' runs; the models whose encoded cell (speeds there are midpoints of the encoding's bounds)
differs from the judge's are counted. Reported under the grid key for every generator: the cells
found in the first ``--attempts`` and per second, the cells found within the budget, the time to
25%, 50% and 100% of the feasible cells ("never" if not within the budget), and whether the
generator can tell that it has found them all (only all-SMT on the grid's features can).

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
from benchmarks.peer_generators import Actors, Make, generators
from benchmarks.peer_judge import GRID, Grid, Judge, sample_concrete
from tscenv.data import bundled_scenario
from tscenv.scenario.io import loads_scenario
from tscenv.solve.enumerate import Enumerator
from tscenv.solve.sweep import parse_axis, run_sweep
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec

Cell = tuple[int, ...]

SHARES = (0.25, 0.5, 1.0)
""" Shares of the feasible cells whose first-hit times the grid key reports """


def sweep_grid(spec: ScenarioSpec, seed: int, axes: Sequence[str] = GRID) -> Grid:
    """Decide every cell of the grid ``axes`` with ``tscenv``'s sweep (on 2 worker processes)."""
    parsed = [parse_axis(text, spec) for text in axes]
    results = run_sweep(spec, parsed, config=SolverConfig(seed=seed), workers=2)
    witnesses = {r.index: loads_scenario(r.witness) for r in results if r.witness}
    return Grid(
        axes=parsed,
        feasible={r.index for r in results if r.verdict == "SAT"},
        witnesses=witnesses,
        infeasible=sum(r.verdict == "UNSAT" for r in results),
    )


@dataclass
class Trace:
    """One generator's output: every attempt's time and keys; details of the first ``attempts``."""

    name: str
    attempts: int
    times: list[float] = field(default_factory=list)
    """ Generator time (judge included) at the end of each attempt [s] """
    keys: list[str | None] = field(default_factory=list)
    """ The judge's fine key of each attempt, None for a rejected run """
    cells: list[Cell | None] = field(default_factory=list)
    """ The grid key of each attempt: the judge's cell of a valid run, None if none """
    rejections: Counter[str] = field(default_factory=Counter)
    """ First failing check, over the first ``attempts`` """
    failing: Counter[str] = field(default_factory=Counter)
    """ Every failing check, over the first ``attempts`` """
    complete: bool | None = None
    """ Whether the generator proved that no other grid cell is feasible (None: it cannot) """

    @property
    def elapsed(self) -> float:
        """Generator time so far [s]."""
        return self.times[-1] if self.times else 0.0

    @property
    def judged(self) -> int:
        """How many of the first ``attempts`` were run."""
        return min(self.attempts, len(self.keys))

    def row(self, budget: float, grid: Grid) -> dict[str, Any]:
        """Return the fine key's figures of the first ``attempts`` and of the budget."""
        n = self.judged
        keys = [k for k in self.keys[:n] if k is not None]
        seconds = self.times[n - 1] if n else 0.0
        in_budget = {k for t, k in zip(self.times, self.keys, strict=True) if k and t <= budget}
        hit = set(self.cells[:n]) & grid.feasible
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

    def grid_row(self, budget: float, grid: Grid) -> dict[str, Any]:
        """Return the grid key's figures: cells found, per second, in the budget, time to shares."""
        n = self.judged
        seconds = self.times[n - 1] if n else 0.0
        first: dict[Cell, float] = {}
        for t, c in zip(self.times, self.cells, strict=True):
            if c is not None and c in grid.feasible and c not in first:
                first[c] = t
        hits = sorted(first.values())
        found = set(self.cells[:n]) & grid.feasible

        def time_to(share: float) -> float | None:
            k = max(1, math.ceil(share * len(grid.feasible)))
            return hits[k - 1] if len(hits) >= k and hits[k - 1] <= budget else None

        return {
            "generator": self.name,
            "attempts": n,
            "cells": len(found),
            "seconds": seconds,
            "grid_distinct_per_second": len(found) / seconds if seconds > 0 else 0.0,
            "cells_in_budget": sum(t <= budget for t in hits),
            "time_to": {f"{share:.0%}": time_to(share) for share in SHARES},
            "valid_outside_grid": sum(
                k is not None and c is None
                for k, c in zip(self.keys[:n], self.cells[:n], strict=True)
            ),
            "complete": self.complete,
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
        cell = grid.cell(actors) if key is not None else None
        trace.times.append(trace.elapsed + time.perf_counter() - start)
        trace.keys.append(key)
        trace.cells.append(cell)
        if len(trace.keys) <= trace.attempts and key is None:
            trace.rejections[reason] += 1
            trace.failing.update(judge.failures(actors))
    return False


def peer_runs(make: Make, spec: ScenarioSpec, seed: int) -> Iterator[Actors]:
    """Yield runs of a peer forever, from one seeded generator."""
    rng = np.random.default_rng(seed)
    while True:
        yield make(rng, spec)


def smt_runs(enumerator: Enumerator, notes: list[tuple[str, dict[str, Any]]]) -> Iterator[Actors]:
    """Yield an enumerator's models, sampled every DT seconds; note their own keys and records."""
    # Verified in this process (no verifier worker): every generator runs on one core.
    for sc in enumerator.run(1_000_000, verify_workers=0):
        notes.append((sc.class_key, dict(sc.features)))
        yield sample_concrete(sc)


class GridEnumeration:
    """all-SMT on the grid's binned features alone: each model is a new cell or an open bin.

    Every model is judged like a peer's run (its ``trace``); :meth:`summary` also counts the
    models whose encoded cell (the features' choice, speeds at the midpoints of their bounds)
    differs from the judge's cell of their samples.
    """

    def __init__(self, spec: ScenarioSpec, grid: Grid, attempts: int, config: SolverConfig) -> None:
        self.grid = grid
        self.features = grid.features(spec)
        self.enumerator = Enumerator(spec, features=self.features, config=config)
        self.notes: list[tuple[str, dict[str, Any]]] = []
        self.trace = Trace("all-SMT grid", attempts)

    def runs(self) -> Iterator[Actors]:
        """Yield the models, sampled (see :func:`smt_runs`)."""
        return smt_runs(self.enumerator, self.notes)

    def summary(self) -> dict[str, Any]:
        """Note on the trace whether the run ended complete; return the run's figures."""
        stats = self.enumerator.stats
        self.trace.complete = stats.complete
        n = self.trace.judged
        encoded = [self.grid.encoded_cell(self.features, record) for _, record in self.notes[:n]]
        judged = list(zip(self.trace.keys[:n], self.trace.cells[:n], encoded, strict=True))
        return {
            "features": [f.text for f in self.features],
            "models": n,
            "stopped_by": stats.stopped_by,
            "complete": stats.complete,
            "open_bin_models": sum(e is None for e in encoded),
            "encoded_cells": sorted({e for e in encoded if e is not None}),
            "judged_cells": sorted({c for c in self.trace.cells[:n] if c is not None}),
            "judge_rejected": sum(k is None for k, _, _ in judged),
            "encoded_cell_mismatches": sum(k is not None and c != e for k, c, e in judged),
        }


def _ratio(smt: float, peer: float) -> float | None:
    return smt / peer if peer > 0 else None


def main(argv: list[str] | None = None) -> int:
    """Run the generators, print the tables and the ratios, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--attempts", type=int, default=1000, help="attempts per generator")
    parser.add_argument("--budget", type=float, default=20.0, help="wall-time budget [s]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--quick", action="store_true", help="200 attempts (30 IDM), 25 models, 2 s budget"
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
            Trace(name, 30 if args.quick and name.startswith("idm") else attempts),
            peer_runs(make, spec, args.seed),
        )
        for name, make in generators(spec).items()
    ]
    smt = Trace("all-SMT", 25 if args.quick else attempts)
    own: list[tuple[str, dict[str, Any]]] = []
    enumerator = Enumerator(spec, config=SolverConfig(seed=args.seed))
    jobs.append((smt, smt_runs(enumerator, own)))
    on_grid = GridEnumeration(spec, grid, attempts, SolverConfig(seed=args.seed))
    jobs.append((on_grid.trace, on_grid.runs()))
    run_generators(jobs, budget, judge, grid)
    summary = on_grid.summary()
    summary["cells_are_the_sweeps"] = {
        what: {tuple(c) for c in summary[f"{what}_cells"]} == grid.feasible
        for what in ("encoded", "judged")
    }
    traces = [trace for trace, _ in jobs]
    sampled = {index: sample_concrete(sc) for index, sc in grid.witnesses.items()}
    witness_cells = {index for index, a in sampled.items() if grid.in_cell(a, index)}
    witnesses_ok = all(judge.key(a) is not None for a in sampled.values())
    # The fine key's table: the peers and all-SMT on its own features.
    rows = [t.row(budget, grid) for t in traces[:-1]]
    # all-SMT covers a grid with the sweep: its witnesses count, besides the enumerated models.
    rows[-1]["own_distinct_classes"] = len({key for key, _ in own[: smt.attempts]})
    rows[-1]["cells_hit_by_enumeration"] = rows[-1]["cells_hit"]
    rows[-1]["cells_hit"] = len((set(smt.cells[: smt.judged]) | witness_cells) & grid.feasible)
    rows[-1]["cells_share"] = rows[-1]["cells_hit"] / max(1, len(grid.feasible))
    ratios = {
        r["generator"]: {
            k: _ratio(rows[-1][k], r[k]) for k in ("valid_distinct_per_second", "classes_in_budget")
        }
        for r in rows[:-1]
    }
    # The grid key: every generator by the judge's cells, all-SMT also on the grid's features.
    grid_rows = [t.grid_row(budget, grid) for t in traces]
    grid_ratios = {
        r["generator"]: {
            k: _ratio(grid_rows[-1][k], r[k])
            for k in ("cells_in_budget", "grid_distinct_per_second")
        }
        for r in grid_rows[:-2]
    }
    report(rows, budget, grid, witness_cells, witnesses_ok)
    report_grid(grid_rows, grid_ratios, summary, budget, len(grid.feasible))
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
            "grid_key": {"rows": grid_rows, "ratios": grid_ratios, "all_smt": summary},
        },
    )
    print(f"wrote {path}")
    return 0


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


def _seconds(v: float | None) -> str:
    return "never" if v is None else f"{v:.1f}"


def report_grid(
    rows: list[dict[str, Any]],
    ratios: dict[str, dict[str, float | None]],
    summary: dict[str, Any],
    budget: float,
    feasible: int,
) -> None:
    """Print the grid key's table, its ratios, and how the grid enumeration ended."""
    print(f"grid key (the judge's cell of a valid run; {feasible} feasible cells):")
    print(
        f"{'generator':<12} {'cells':>7} {'s':>7} {'cells/s':>8} {f'in {budget:g} s':>8} "
        f"{'to 25%':>7} {'to 50%':>7} {'to 100%':>7} complete"
    )
    for r in rows:
        to = [_seconds(r["time_to"][k]) for k in ("25%", "50%", "100%")]
        complete = {None: "cannot tell", True: "yes (UNSAT)", False: "no"}[r["complete"]]
        print(
            f"{r['generator']:<12} {r['cells']:>3}/{feasible:<3} {r['seconds']:>7.1f} "
            f"{r['grid_distinct_per_second']:>8.2f} {r['cells_in_budget']:>8} "
            f"{to[0]:>7} {to[1]:>7} {to[2]:>7} {complete}"
        )
    for name, v in ratios.items():
        parts = [
            f"{what} {'inf (none)' if v[k] is None else f'{v[k]:.2f}x'}"
            for k, what in (("cells_in_budget", "in budget"), ("grid_distinct_per_second", "/s"))
        ]
        print(f"all-SMT grid / {name}: {', '.join(parts)}")
    print(
        f"all-SMT grid ({'; '.join(summary['features'])}): {summary['models']} models, stopped by "
        f"{summary['stopped_by']}; {summary['open_bin_models']} in open bins; judge rejected "
        f"{summary['judge_rejected']}; encoded cell != judge's cell: "
        f"{summary['encoded_cell_mismatches']}; cells = the sweep's feasible: "
        f"{summary['cells_are_the_sweeps']}"
    )


if __name__ == "__main__":
    raise SystemExit(main())
