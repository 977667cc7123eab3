"""Generators taking turns under one judge, and what each produced (``benchmarks.peers``)."""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from benchmarks.peer_generators import Actors, Make
from benchmarks.peer_judge import Grid, Judge, sample_concrete
from tscenv.solve.enumerate import Enumerator
from tscenv.spec.scenario import ScenarioSpec

Cell = tuple[int, ...]

SHARES = (0.25, 0.5, 1.0)
""" Shares of the feasible cells whose first-hit times the grid key reports """


@dataclass
class Trace:
    """One generator's output: every attempt's time and keys; details of the first ``attempts``."""

    name: str
    attempts: int
    times: list[float] = field(default_factory=list)
    """ Generator time (judge included) at the end of each attempt [s] """
    keys: list[str | None] = field(default_factory=list)
    """ The judge's behaviour key of each attempt, None for a rejected run """
    scenes: list[str | None] = field(default_factory=list)
    """ The scene-timing pattern of each attempt, None for a rejected run """
    lanes: list[str | None] = field(default_factory=list)
    """ The lane pattern (the behaviour's lanes over time) of each attempt, None if rejected """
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
        """Return the behaviour key's figures of the first ``attempts`` and of the budget."""
        n = self.judged
        keys = [k for k in self.keys[:n] if k is not None]
        distinct = len(set(keys))
        seconds = self.times[n - 1] if n else 0.0
        in_budget = {k for t, k in zip(self.times, self.keys, strict=True) if k and t <= budget}
        hit = set(self.cells[:n]) & grid.feasible
        return {
            "generator": self.name,
            "attempts": n,
            "valid": len(keys),
            "distinct_behaviours": distinct,
            "distinct_per_valid": distinct / len(keys) if keys else None,
            "seconds": seconds,
            "behaviours_per_second": distinct / seconds if seconds > 0 else 0.0,
            "behaviours_in_budget": len(in_budget),
            "first_valid_s": next(
                (t for t, k in zip(self.times, self.keys, strict=True) if k), None
            ),
            "scene_patterns": len({s for s in self.scenes[:n] if s is not None}),
            "lane_patterns": len({s for s in self.lanes[:n] if s is not None}),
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
        verdict = judge.check(actors)
        cell = grid.cell(actors) if verdict.valid else None
        trace.times.append(trace.elapsed + time.perf_counter() - start)
        trace.keys.append(verdict.key)
        trace.scenes.append(verdict.scenes)
        trace.lanes.append(verdict.behaviour.lane_pattern if verdict.behaviour else None)
        trace.cells.append(cell)
        if len(trace.keys) <= trace.attempts and not verdict.valid:
            trace.rejections[verdict.reason] += 1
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
