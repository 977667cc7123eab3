"""All-SMT enumeration against rejection-sampling peers in one run, on three scenarios.

Run: ``python -m benchmarks.peers [--scenario overtake|left_turn|overtake_oncoming|all]
[--attempts N] [--models N] [--budget S] [--quick]``.

Every generator must produce runs that a judge accepts. The judge is the same for all, on states
sampled every 0.1 s, generalised to any spec: it checks every moving actor's limits (speed,
curvature, lateral and longitudinal acceleration of the kinematic single-track model, from the
actor's ``VehicleParams``), the road of the spec (when it demands ``on_road``), the absence of body
overlap of every pair (when the spec forbids collisions), the ``always`` formulas, the
``constraints`` at their times, and that the spec's scenes are realised in order (a consistent
split of the samples into scenes, as ``SceneTracker`` defines it). A rejected run is counted
under the first check that fails, in the order above.

What a valid run does is its *behaviour* (``tscenv.scenario.behaviour``), computed by the judge
from the sampled states at whole seconds, never from a generator's labels: every moving actor's
lane at every second, its initial speed in 2 m/s bins, and the initial gap of every pair in 10 m
bins (the scenario's named gap quantity, else ``B.x - A.x``). Two runs are distinct when their
behaviours differ. Beside it the judge reports a run's *scene-timing pattern*: the scene of every
slice, at the slice's midpoint, on the canonical split that moves to the next scene as early as the
rest of the run allows. (The judge's former "fine key", that pattern plus whether each slice turns,
is replaced by the behaviour: its scene half is the scene-timing pattern, its turning half is
dropped, since a lane change shows in the lanes over time.)

Overtaking (``overtake.yaml``):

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

Left turn (``left_turn.yaml``: the ego turns left across the path of an oncoming car on a
crossing, waiting in its lane until that car has passed into the west arm and is 10 m past it,
and is in the north exit lane by the end of the 8 slices of 3 s):

- Peer (a), naive: as for the overtaking, from random states in the two start lanes (ego heading
  east in ``west_in``, the other car west in ``east_in``), speeds in the spec's ranges.
- Peer (b), strong, the way parameter-variation users do it (``peer_generators.LeftTurn``): the
  oncoming car drives at a random constant speed from a random start in its lane, both drawn from
  what keeps a constant-speed car on the road for the whole 24 s (so at most about 8.4 m/s of the
  spec's 3-14); the ego starts at a random point of its lane at a random speed, brakes at a
  random rate (harder if needed) to stop at a random line before the crossing, waits a random
  time, speeds up at a random rate to a random turning speed (below the lateral limit on its
  arc), and follows a quarter circle of random radius into the north exit lane.
- Peer (b), gap acceptance, the reactive variant (the left turn's analogue of IDM/MOBIL, as a
  Scenic user would write ``wait until other passed``): as strong, but the ego moves off a random
  reaction time after the oncoming car is a random gap (10-20 m) past its stop line.

Oncoming overtaking (``benchmarks/scenarios/overtake_oncoming.yaml``, the hard case: on a two-lane
rural road the ego passes a slow car and cuts into the gap between it and the car ahead of it,
before a car in the oncoming lane arrives, which then passes them all; 14 slices of 2 s):

- Peer (a), naive: as for the overtaking, the slow car and the car ahead in the right lane, the
  oncoming car west in the left lane up to 1000 m beyond them.
- Peer (b), strong: peer (b)'s overtaking, the car ahead at a random gap (10-60 m) and a speed
  up to 2 m/s above the slow car's, and the oncoming car at a random constant speed from a random
  start drawn from what keeps it on the road and makes it meet the slow car within the run. The
  three are drawn independently, as a parameter-variation user would, so a valid run is rare.
- Peer (b), timed, the reactive variant (what a Scenic user's ``require`` and ``wait until``
  would do, a planner in all but name): as strong, but the ego pulls out while the oncoming car
  is far, cuts back in at a random time at which its whole lane change is clear of both slow
  cars, before the oncoming car comes close, and then brakes to the car ahead's speed
  (``peer_generators.timed_oncoming``).

all-SMT is ``tscenv``'s enumerator on the spec's default class key (every model verified and
monitored as well); its models are sampled every 0.1 s, judged like the peers' runs, and counted
by the judge's behaviour.

The judge is ``benchmarks.peer_judge``, the peers are ``benchmarks.peer_generators``. All run in
one process on one core (all-SMT verifies its models in-process), taking turns of
``peer_trace.TURN`` seconds, so that a shared machine's load falls on all alike. Reported for
every generator, after ``--attempts`` attempts (``--models`` models for all-SMT): valid runs,
distinct behaviours, distinct / valid, distinct behaviours per second (the generator's time,
judge included), distinct scene-timing patterns and distinct lane patterns (the behaviour's lanes
over time alone); the distinct behaviours each reaches within the same wall-time budget
``--budget``; and how many feasible cells of a small coverage grid its valid runs hit.

The grid key (kept from before) counts every generator the same way on a coarser key: a valid
run's cell of the grid (``Setup.grid``: the other car's initial speed by the initial gap),
computed by the judge from the sampled states (``peer_judge.Grid.cell``). The feasible cells are
those ``tscenv``'s sweep (``tscenv.solve.sweep``) decides SAT, each with a verified witness; the
infeasible ones are UNSAT, with an unsat core (a cell the sweep cannot decide within its timeout
is counted as undecided, neither). Besides the generators above, ``all-SMT grid``
enumerates with the grid's two axes as its only class-key features (``EXPR in LO:HI:STEP``,
``GridEnumeration``): each model is a new cell, or one of the open bins below an axis's first
edge or from its last on, and the enumeration ends UNSAT, a proof that no other cell is
feasible. Reported under the grid key for every generator: the cells found in the first attempts
and per second, the cells found within the budget, the time to 25%, 50% and 100% of the feasible
cells ("never" if not within the budget), and whether the generator can tell that it has found
them all (only all-SMT on the grid's features can).

Writes ``benchmarks/results/peers.json``, one entry per scenario (a run of one scenario keeps the
other's entry from the file); ``python -m benchmarks`` renders them into the README.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmarks.common import read_results, write_json
from benchmarks.peer_generators import Actors, generators
from benchmarks.peer_judge import GRID, Grid, Judge, sample_concrete
from benchmarks.peer_report import report, report_grid
from benchmarks.peer_trace import Trace, peer_runs, run_generators, smt_runs
from tscenv.data import bundled_scenario
from tscenv.scenario.io import loads_scenario
from tscenv.solve.enumerate import Enumerator
from tscenv.solve.sweep import parse_axis, run_sweep
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec


@dataclass(frozen=True, slots=True, kw_only=True)
class Setup:
    """One scenario of the benchmark: its coverage grid and its default run sizes."""

    scenario: str
    """ Bundled scenario name, or a file's stem under ``benchmarks/scenarios`` """
    grid: tuple[str, ...]
    """ The coverage grid's axes, ``EXPR=LO:HI:STEP`` each """
    quick_grid: tuple[str, ...]
    """ The grid of a ``--quick`` run """
    attempts: int = 1000
    """ Attempts per peer """
    models: int = 1000
    """ all-SMT's models """
    budget: float = 20.0
    """ Wall-time budget [s] """
    quick_models: int = 25
    """ all-SMT's models in a ``--quick`` run """

    @property
    def path(self) -> Path:
        """The scenario's YAML file."""
        own = SCENARIOS / f"{self.scenario}.yaml"
        return own if own.is_file() else bundled_scenario(self.scenario)


SCENARIOS = Path(__file__).parent / "scenarios"
""" The benchmark's own scenarios (not bundled with tscenv) """


SETUPS = {
    "overtake": Setup(scenario="overtake", grid=GRID, quick_grid=GRID),
    "left_turn": Setup(
        scenario="left_turn",
        grid=("other.v@0=2:14:2", "other.x@0 - ego.x@0=0:200:40"),
        quick_grid=("other.v@0=2:14:6", "other.x@0 - ego.x@0=0:200:200"),
        # An all-SMT left turn takes seconds (the overtaking a fraction of one).
        models=50,
        quick_models=2,
    ),
    "overtake_oncoming": Setup(
        scenario="overtake_oncoming",
        grid=("other.v@0=8:20:4", "oncoming.x@0 - other.x@0=60:660:120"),
        quick_grid=("other.v@0=8:20:6", "oncoming.x@0 - other.x@0=60:660:300"),
        models=300,
        quick_models=5,
    ),
}
""" The benchmark's scenarios, by name """

QUICK_ATTEMPTS = 200
""" Attempts per peer in a ``--quick`` run (the whole ``python -m benchmarks --quick`` fits in
3 minutes) """
QUICK_IDM_ATTEMPTS = 30
""" Attempts per IDM/MOBIL peer (highway-env is slow) in a ``--quick`` run """
QUICK_BUDGET = 2.0
""" Wall-time budget of a ``--quick`` run [s] """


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
        undecided=sum(r.verdict == "UNKNOWN" for r in results),
    )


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


SIBLINGS = 29
""" The sibling count of the ``all-SMT K=...`` row (``tscenv sample --siblings``) """
BLENDS = 300
""" The blends per cell of that row (``tscenv sample --blends``) """


def _ratio(smt: float, peer: float) -> float | None:
    return smt / peer if peer > 0 else None


def run_scenario(
    setup: Setup, *, attempts: int, models: int, budget: float, seed: int, quick: bool
) -> dict[str, Any]:
    """Run every generator on one scenario; print its tables; return its figures."""
    spec = load_scenario(setup.path)
    judge = Judge(spec)
    axes = setup.quick_grid if quick else setup.grid
    print(f"== {setup.scenario}: grid {' x '.join(axes)}", flush=True)
    start = time.perf_counter()
    grid = sweep_grid(spec, seed, axes)
    sweep_seconds = time.perf_counter() - start
    jobs = [
        (
            Trace(name, QUICK_IDM_ATTEMPTS if quick and name.startswith("idm") else attempts),
            peer_runs(make, spec, seed),
        )
        for name, make in generators(spec).items()
    ]
    # all-SMT with siblings and blends (``tscenv sample --siblings K --blends B``): beside the
    # peers, before all-SMT, which stays the last row the ratios are taken of.
    config = SolverConfig(seed=seed, siblings=SIBLINGS, blends=BLENDS)
    with_siblings = Enumerator(spec, config=config)
    sibling_models = models if quick else max(models, attempts)
    label = f"all-SMT K={SIBLINGS}+{BLENDS}"
    jobs.append((Trace(label, sibling_models), smt_runs(with_siblings, [])))
    smt = Trace("all-SMT", models)
    own: list[tuple[str, dict[str, Any]]] = []
    enumerator = Enumerator(spec, config=SolverConfig(seed=seed))
    jobs.append((smt, smt_runs(enumerator, own)))
    on_grid = GridEnumeration(spec, grid, max(attempts, models), SolverConfig(seed=seed))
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
    # The behaviour key's table: the peers and all-SMT on its default features.
    rows = [t.row(budget, grid) for t in traces[:-1]]
    rows[-1]["own_distinct_classes"] = len({key for key, _ in own[: smt.judged]})
    # all-SMT covers a grid with the sweep: its witnesses count, besides the enumerated models.
    rows[-1]["cells_hit_by_enumeration"] = rows[-1]["cells_hit"]
    rows[-1]["cells_hit"] = len((set(smt.cells[: smt.judged]) | witness_cells) & grid.feasible)
    rows[-1]["cells_share"] = rows[-1]["cells_hit"] / max(1, len(grid.feasible))
    ratios = {
        r["generator"]: {
            k: _ratio(rows[-1][k], r[k]) for k in ("behaviours_per_second", "behaviours_in_budget")
        }
        for r in rows[:-1]
        if not r["generator"].startswith("all-SMT")
    }
    siblings_row = rows[-2]
    sibling_ratios = {
        r["generator"]: {
            k: _ratio(siblings_row[k], r[k])
            for k in ("behaviours_per_second", "behaviours_in_budget")
        }
        for r in rows[:-2]
    }
    # The grid key: every generator by the judge's cells, all-SMT also on the grid's features.
    grid_rows = [t.grid_row(budget, grid) for t in traces]
    grid_ratios = {
        r["generator"]: {
            k: _ratio(grid_rows[-1][k], r[k])
            for k in ("cells_in_budget", "grid_distinct_per_second")
        }
        for r in grid_rows[:-3]
    }
    grid_info = {
        "axes": list(axes),
        "feasible": len(grid.feasible),
        "infeasible": grid.infeasible,
        "undecided": grid.undecided,
        "sweep_s": sweep_seconds,
        "witnesses_in_their_cells": witness_cells == grid.feasible,
        "witnesses_judged_valid": witnesses_ok,
    }
    report(setup.scenario, rows, ratios, budget, grid_info, len(witness_cells & grid.feasible))
    report_grid(grid_rows, grid_ratios, summary, budget, len(grid.feasible))
    return {
        "description": _description(spec),
        "quick": quick,
        "seed": seed,
        "budget_s": budget,
        "attempts": attempts,
        "models": models,
        "grid": grid_info,
        "rows": rows,
        "ratios": ratios,
        "sibling_ratios": sibling_ratios,
        "siblings": SIBLINGS,
        "blends": BLENDS,
        "grid_key": {"rows": grid_rows, "ratios": grid_ratios, "all_smt": summary},
    }


def _description(spec: ScenarioSpec) -> str:
    """``NAME: N slices of D s``, the horizon every generator's runs span."""
    t = spec.time
    return f"{spec.name}: {t.max_slices} slices of {t.slice_duration:g} s"


def _previous() -> dict[str, Any]:
    """The scenarios of the last ``peers.json`` (empty if none, or of the old one-table format)."""
    scenarios = (read_results("peers") or {}).get("scenarios", {})
    return dict(scenarios) if isinstance(scenarios, dict) else {}


def main(argv: list[str] | None = None) -> int:
    """Run the generators on the chosen scenarios, print the tables, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--scenario", choices=[*SETUPS, "all"], default="all", help="scenario to run"
    )
    parser.add_argument("--attempts", type=int, help="attempts per peer (default 1000)")
    parser.add_argument("--models", type=int, help="all-SMT's models (default 1000; left turn 50)")
    parser.add_argument("--budget", type=float, help="wall-time budget [s] (default 20)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--quick",
        action="store_true",
        help="200 attempts (30 IDM), 25 models (2 on the left turn), 2 s budget, coarse grids",
    )
    args = parser.parse_args(argv)
    names = list(SETUPS) if args.scenario == "all" else [args.scenario]
    scenarios = _previous()
    for name in names:
        setup = SETUPS[name]
        if args.quick:
            attempts, models, budget = QUICK_ATTEMPTS, setup.quick_models, QUICK_BUDGET
        else:
            attempts, models, budget = setup.attempts, setup.models, setup.budget
        scenarios[name] = run_scenario(
            setup,
            attempts=args.attempts or attempts,
            models=args.models or models,
            budget=args.budget if args.budget is not None else budget,
            seed=args.seed,
            quick=args.quick,
        )
    ordered = {name: scenarios[name] for name in SETUPS if name in scenarios}
    path = write_json("peers", {"scenarios": ordered})
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
