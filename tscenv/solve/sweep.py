"""Coverage sweeps: decide every cell of a parameter grid SAT, UNSAT or UNKNOWN.

A grid axis is a linear expression over timed attributes and a range, ``other.v@0=10:30:2``;
each cell is one bin per axis, ``10 <= other.v@0 < 12`` and so on. A cell is SAT with a verified
witness scenario, UNSAT when every N of the spec's slice range is infeasible (with the unsat
core at the largest N), or UNKNOWN when the solver gave up (never counted as infeasible). A
sweep's files (``cells.csv``, ``summary.json``, the witnesses) are ``tscenv.solve.sweep_files``'s.

Cells are independent and run in parallel, in chunks of consecutive cells, on a process pool or
on Ray (``tscenv[distributed]``). Each chunk starts from fresh solvers, so verdicts and witnesses
are the same for any number of workers and either backend.
"""

from __future__ import annotations

import difflib
import itertools
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Literal

import z3

from tscenv.encoding.expr import const
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.errors import SpecError
from tscenv.parallel import ray_map
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import dumps_scenario
from tscenv.solve.scenario import LABELLED_BUDGET, concrete_from_model, slice_range
from tscenv.solve.solver import give_up_reason, make_solver, ran_out, rlimit_count, unsat_core
from tscenv.spec.config import SolverConfig
from tscenv.spec.coverage import parse_expression, parse_range, range_edges
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.scene import Linear

Verdict = Literal["SAT", "UNSAT", "UNKNOWN"]


@dataclass(frozen=True, slots=True)
class Axis:
    """One grid axis: ``expr`` in bins of ``step`` from ``lo`` to ``hi``."""

    text: str
    """ The expression as written """
    expr: Linear
    lo: float
    hi: float
    step: float

    def edges(self) -> list[float]:
        """Return the bins' edges: lo, lo + step, ..., hi."""
        return range_edges(self.lo, self.hi, self.step)

    def bins(self) -> list[tuple[float, float]]:
        """Return the (lo, hi) of every bin."""
        return list(itertools.pairwise(self.edges()))


def parse_axis(text: str, spec: ScenarioSpec) -> Axis:
    """Parse ``EXPR=LO:HI:STEP`` (the expression's actors must be the spec's).

    Raises:
        SpecError: Not such an axis.
    """
    if "=" not in text:
        raise SpecError(
            f"grid axis {text!r} must read EXPR=LO:HI:STEP, e.g. other.v@0=10:30:2", key="--grid"
        )
    left, _, right = text.rpartition("=")
    try:
        expr = parse_expression(left, spec.quantities)
        lo, hi, step = parse_range(right.strip())
    except SpecError as exc:
        raise SpecError(exc.message, key="--grid") from None
    names = {a.name for a in spec.actors}
    for term in expr.terms:
        if term.actor not in names:
            close = difflib.get_close_matches(term.actor, sorted(names), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise SpecError(
                f"unknown actor {term.actor!r} in grid axis {text!r}{hint}; actors: "
                f"{', '.join(sorted(names))}",
                key="--grid",
            )
        if term.time is None:
            raise SpecError(f"{term.actor}.{term.attribute} in {text!r} needs a time", key="--grid")
    return Axis(left.strip(), expr, lo, hi, step)


@dataclass(frozen=True, slots=True)
class CellResult:
    """The verdict on one grid cell."""

    index: tuple[int, ...]
    """ Bin index per axis """
    bounds: tuple[tuple[float, float], ...]
    """ (lo, hi) per axis """
    verdict: Verdict
    seconds: float
    n_slices: int | None = None
    """ N of the witness (SAT) or the largest N tried (UNSAT) """
    core: tuple[str, ...] = ()
    """ UNSAT: the groups of a minimised unsat core (``cell`` names the cell's bounds) """
    reason: str = ""
    """ UNKNOWN: why the solver gave up; UNSAT without a core: why its minimisation gave up """
    witness: str | None = None
    """ SAT: the verified witness, one ``tscenv.concrete/1`` JSON line """

    def to_json(self) -> dict[str, Any]:
        """The result as a JSON object (a line of a sweep's journal)."""
        return {
            "index": list(self.index),
            "bounds": [list(b) for b in self.bounds],
            "verdict": self.verdict,
            "seconds": self.seconds,
            "n_slices": self.n_slices,
            "core": list(self.core),
            "reason": self.reason,
            "witness": self.witness,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> CellResult:
        """The result a journal line holds (``to_json``'s inverse).

        Raises:
            KeyError, TypeError, ValueError: The object is not a cell result.
        """
        verdict = data["verdict"]
        if verdict not in ("SAT", "UNSAT", "UNKNOWN"):
            raise ValueError(f"unknown verdict {verdict!r}")
        n = data["n_slices"]
        return cls(
            tuple(int(k) for k in data["index"]),
            tuple((float(lo), float(hi)) for lo, hi in data["bounds"]),
            verdict,
            float(data["seconds"]),
            None if n is None else int(n),
            tuple(str(c) for c in data["core"]),
            str(data["reason"]),
            None if data["witness"] is None else str(data["witness"]),
        )


_WORKER_CACHE: dict[tuple[str, int], tuple[ScenarioEncoding, z3.Solver, z3.BoolRef]] = {}
""" Per worker process: one encoding and incremental solver per (spec, N), reused by every cell,
with the literal that switches the canonical labels on """


def _solver_for(
    spec: ScenarioSpec, n: int, config: SolverConfig
) -> tuple[ScenarioEncoding, z3.Solver, z3.BoolRef]:
    key = (f"{spec!r}|{config.seed}|{config.timeout}", n)
    cached = _WORKER_CACHE.get(key)
    if cached is None:
        if len(_WORKER_CACHE) > 8:
            _WORKER_CACHE.clear()
        enc = ScenarioEncoding(spec, n, canonical=False)
        solver = make_solver(enc, config)
        solver.add(*enc.assertions())
        # The canonical labels under a literal: assumed false to decide a cell, true for its
        # witness (asserting them for each witness anew costs more than the check).
        labels = z3.Bool("canonical labels", enc.ctx)
        solver.add(z3.Implies(labels, z3.And(enc.add_canonical())))
        cached = _WORKER_CACHE[key] = (enc, solver, labels)
    return cached


def _labelled_check(solver: z3.Solver, labels: z3.BoolRef) -> tuple[z3.CheckSatResult, bool]:
    """Check a cell with the canonical labels on, within a work budget; say if it ran past it.

    A SAT answer gives the cell and its witness in one check (as for ``tscenv solve``: a
    check without the labels and then one with them took twice the work on the turns); an
    UNSAT answer proves nothing, since the labels exclude the trajectories within
    ``key_margin`` of a label boundary.
    """
    before = rlimit_count(solver)
    solver.set("rlimit", LABELLED_BUDGET)
    try:
        answer = solver.check(labels)
    finally:
        solver.set("rlimit", 0)
    return answer, ran_out(solver, answer, before, LABELLED_BUDGET)


def _cell_constraints(
    enc: ScenarioEncoding, axes: Sequence[Axis], bounds: tuple[tuple[float, float], ...]
) -> list[z3.BoolRef]:
    out = []
    for axis, (lo, hi) in zip(axes, bounds, strict=True):
        value = enc.point_value(axis.expr)
        out += [value >= const(Fraction(lo), enc.ctx), value < const(Fraction(hi), enc.ctx)]
    return out


def decide_cell(
    spec: ScenarioSpec,
    axes: Sequence[Axis],
    index: tuple[int, ...],
    config: SolverConfig,
) -> CellResult:
    """Decide one cell (runs in a worker, on the worker's own z3 contexts).

    Each N of the spec's range is tried on a cached incremental solver, the cell's bounds
    pushed and popped. The cell is checked first with the canonical labels and split on
    (:func:`_labelled_check`): SAT gives the cell and a witness whose labels are those
    ``tscenv verify`` recomputes. Otherwise the cell is decided without them (the encoding
    without the labels excludes no trajectory), so UNSAT is a proof and its core holds only
    the scenario's constraints and ``cell``; after a labelled check past its budget, a SAT
    cell's witness is looked for with the labels again (the first model if there is no such
    witness). Only an UNSAT cell pays for a fresh solver that minimises its core; a
    minimisation that times out leaves the core empty with ``reason`` saying so.
    """
    bounds = tuple(axis.bins()[k] for axis, k in zip(axes, index, strict=True))
    start = time.perf_counter()
    candidates = slice_range(spec)
    for n in candidates:
        enc, solver, labels = _solver_for(spec, n, config)
        solver.push()
        try:
            solver.add(*_cell_constraints(enc, axes, bounds))
            answer, over_budget, checked = _cell_answer(solver, labels)
            if answer == z3.unknown:
                return CellResult(
                    index,
                    bounds,
                    "UNKNOWN",
                    time.perf_counter() - start,
                    n,
                    reason=give_up_reason(solver, time.perf_counter() - checked, config),
                )
            if answer == z3.unsat:
                continue
            model = solver.model()
            if over_budget and solver.check(labels) == z3.sat:
                model = solver.model()
            sc = concrete_from_model(enc, model, seed=config.seed, index=0)
        finally:
            solver.pop()
        return _witnessed(spec, sc, index, bounds, n, start)
    return _proved_empty(spec, axes, index, bounds, candidates[-1], config, start)


def _cell_answer(solver: z3.Solver, labels: z3.BoolRef) -> tuple[z3.CheckSatResult, bool, float]:
    """The cell's answer: with the labels on, then deciding without them if that was no model.

    Returns the answer, whether the labelled check ran past its budget, and when the deciding
    check started.
    """
    checked = time.perf_counter()
    answer, over_budget = _labelled_check(solver, labels)
    if answer != z3.sat and (over_budget or answer == z3.unsat):
        checked = time.perf_counter()
        answer = solver.check(z3.Not(labels))  # decides: excludes no trajectory
    return answer, over_budget, checked


def _witnessed(
    spec: ScenarioSpec,
    sc: ConcreteScenario,
    index: tuple[int, ...],
    bounds: tuple[tuple[float, float], ...],
    n: int,
    start: float,
) -> CellResult:
    """A SAT cell with its witness, or UNKNOWN if the verifier or the monitor rejects it."""
    from tscenv.verify import accepts

    if not accepts(spec, sc):
        # Never claim a cell on an unverified witness (a soundness bug if it happens).
        return CellResult(
            index, bounds, "UNKNOWN", time.perf_counter() - start, n, reason="unverified"
        )
    return CellResult(
        index, bounds, "SAT", time.perf_counter() - start, n, witness=dumps_scenario(sc)
    )


def _proved_empty(
    spec: ScenarioSpec,
    axes: Sequence[Axis],
    index: tuple[int, ...],
    bounds: tuple[tuple[float, float], ...],
    n: int,
    config: SolverConfig,
    start: float,
) -> CellResult:
    """An UNSAT cell, its core minimised on a fresh encoding at ``n`` slices."""
    enc = ScenarioEncoding(spec, n, canonical=False)
    enc.add("cell", _cell_constraints(enc, axes, bounds))
    core = unsat_core(enc, config)
    return CellResult(
        index,
        bounds,
        "UNSAT",
        time.perf_counter() - start,
        n,
        core=core.names,
        reason="" if core.names else f"core {core.describe()}",
    )


CELLS_PER_CHUNK = 8
""" Cells one worker decides in a row on its incremental solvers. The solvers start fresh for
every chunk, so a cell's witness depends only on the chunk it is in: the same for any number of
workers and either backend """

Chunk = tuple[ScenarioSpec, tuple[Axis, ...], tuple[tuple[int, ...], ...], SolverConfig]


def _decide(args: Chunk) -> list[CellResult]:
    spec, axes, indices, config = args
    _WORKER_CACHE.clear()
    try:
        return [decide_cell(spec, axes, index, config) for index in indices]
    finally:
        _WORKER_CACHE.clear()


def _grid_bounds(axes: Sequence[Axis], index: tuple[int, ...]) -> tuple[tuple[float, float], ...]:
    """The bounds of cell ``index`` of the grid (empty when it is not a cell of it)."""
    bins = [a.bins() for a in axes]
    if len(index) != len(axes):
        return ()
    if not all(0 <= k < len(b) for k, b in zip(index, bins, strict=True)):
        return ()
    return tuple(b[k] for b, k in zip(bins, index, strict=True))


def run_sweep(
    spec: ScenarioSpec,
    axes: Sequence[Axis],
    *,
    config: SolverConfig | None = None,
    backend: Literal["process", "ray"] = "process",
    workers: int = 1,
    address: str | None = None,
    on_cell: Callable[[CellResult], None] | None = None,
    decided: Mapping[tuple[int, ...], CellResult] | None = None,
) -> list[CellResult]:
    """Decide every cell of the grid; return the results in grid order.

    Args:
        spec: The abstract scenario.
        axes: The grid axes (at most 2 are drawn as a heatmap; any number are decided).
        config: Seed and per-check timeout (a timeout gives UNKNOWN).
        backend: ``process`` (a local pool) or ``ray``.
        workers: Parallel workers (process pool size, or Ray CPUs of a local instance).
        address: Ray cluster address (``auto`` or ``ray://host:port``); None: a local instance.
        on_cell: Called with each result as it arrives (progress).
        decided: Results of an earlier, interrupted run of the same sweep (its journal). A
            chunk whose every cell is among them is not decided again; a chunk decided in part
            is decided again whole, so every witness is the one an uninterrupted run finds.

    Raises:
        TscenvError: Ray was asked for but is not installed.
    """
    config = config or SolverConfig()
    axes = tuple(axes)
    cells = list(itertools.product(*(range(len(a.bins())) for a in axes)))
    chunks = [tuple(cells[k : k + CELLS_PER_CHUNK]) for k in range(0, len(cells), CELLS_PER_CHUNK)]
    results = _journalled(axes, chunks, decided or {})
    jobs: list[Chunk] = [(spec, axes, c, config) for c in chunks if c[0] not in results]

    def done(batch: list[CellResult]) -> None:
        for r in batch:
            results[r.index] = r
            if on_cell:
                on_cell(r)

    _run_chunks(jobs, done, backend=backend, workers=workers, address=address)
    return [results[index] for index in cells]


def _journalled(
    axes: Sequence[Axis],
    chunks: Sequence[tuple[tuple[int, ...], ...]],
    decided: Mapping[tuple[int, ...], CellResult],
) -> dict[tuple[int, ...], CellResult]:
    """The journal's results of the chunks it decided whole (and of this grid's cells alone)."""
    kept = {i: r for i, r in decided.items() if r.bounds == _grid_bounds(axes, i)}
    return {i: kept[i] for c in chunks if all(i in kept for i in c) for i in c}


def _run_chunks(
    jobs: Sequence[Chunk],
    done: Callable[[list[CellResult]], None],
    *,
    backend: Literal["process", "ray"],
    workers: int,
    address: str | None,
) -> None:
    """Decide the chunks on Ray, in this process or on a process pool; ``done`` takes each."""
    if backend == "ray":
        ray_map(_decide, list(jobs), workers=workers, address=address, done=done)
    elif workers <= 1:
        for job in jobs:
            done(_decide(job))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for batch in pool.map(_decide, jobs, chunksize=1):
                done(batch)


__all__ = [
    "Axis",
    "CellResult",
    "decide_cell",
    "parse_axis",
    "run_sweep",
]
