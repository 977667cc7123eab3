"""Parallel enumeration: the cubes of a class space on several workers, one library for every K.

Each cube (``tscenv.solve.cube``) has its own :class:`~tscenv.solve.enumerate.Enumerator`, a
solver that finds the cube's classes in an order fixed by the spec, the seed and the cube. A
cube stays with one worker (cube ``c`` on worker ``c % K``), which verifies its models itself
and hands them over in batches. The merge takes the cubes' models in turn, cube 0's first, cube
1's first, and so on (a cube that has run out is passed over), and numbers them in that order.
So the library depends on the spec, the seed and the number of cubes, never on the number of
workers or the backend (local processes or Ray): ``--workers 1`` and ``--workers 8`` write the
same bytes.

Every worker keeps a request in flight for each of its cubes, so no worker waits while the merge
takes another's models. The N of a run with a range of N is the first satisfiable one of the
whole scenario, found before the cubes start, so all cubes share it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
import uuid
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any, TypeVar

from tscenv.errors import UnsatisfiableError
from tscenv.parallel import Backend, Worker, Workers
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.solve.cube import Cube, cube_split
from tscenv.solve.enumerate import EnumerationStats, Enumerator, StoppedBy
from tscenv.solve.scenario import slice_range
from tscenv.spec.config import SolverConfig
from tscenv.spec.coverage import Feature
from tscenv.spec.scenario import ScenarioSpec

J = TypeVar("J")
R = TypeVar("R")

BATCH = 2
""" Models a worker finds per request for a cube """


@dataclass(frozen=True, slots=True)
class Opening:
    """What a worker needs to open a cube's enumerator (sent with the cube's first request)."""

    spec: ScenarioSpec
    features: tuple[Feature, ...]
    config: SolverConfig
    slices: int
    samples_per_slice: int
    recenter: bool
    blocked: tuple[Mapping[str, Any], ...]
    """ Class records to block before the search (a resumed library's) """


@dataclass(frozen=True, slots=True)
class Request:
    """Up to ``count`` more models of one cube of run ``run``."""

    run: str
    cube: Cube
    count: int
    opening: Opening | None = None


@dataclass(frozen=True, slots=True)
class Batch:
    """A cube's next models (verified, in its order) and its stats after them."""

    scenarios: tuple[ConcreteScenario, ...]
    stats: EnumerationStats
    exhausted: bool
    """ The cube has no more models: all found, or its search stopped """
    seconds: float
    """ The worker's time on this request [s] """


@dataclass
class _Stream:
    enumerator: Enumerator
    models: Iterator[ConcreteScenario]


_STREAMS: dict[tuple[str, int], _Stream] = {}
""" The open cubes of this worker process, by run and cube index """


def take(request: Request) -> Batch:
    """Find the next models of a cube (runs in the worker that owns the cube)."""
    start = time.perf_counter()
    key = (request.run, request.cube.index)
    stream = _STREAMS.get(key)
    if stream is None:
        o = request.opening
        assert o is not None, "a cube's first request opens it"
        enumerator = Enumerator(
            o.spec,
            features=o.features,
            config=o.config,
            slices=o.slices,
            samples_per_slice=o.samples_per_slice,
            recenter=o.recenter,
            cube=request.cube,
        )
        stream = _STREAMS[key] = _Stream(enumerator, _models(enumerator, o.blocked))
    found: list[ConcreteScenario] = []
    exhausted = False
    try:
        for _ in range(request.count):
            sc = next(stream.models, None)
            if sc is None:
                exhausted = True
                break
            found.append(sc)
    except UnsatisfiableError:
        exhausted = True  # the cube is empty (its first check, on the first model)
    if exhausted:
        del _STREAMS[key]
    seconds = time.perf_counter() - start
    return Batch(tuple(found), stream.enumerator.stats, exhausted, seconds)


def _models(
    enumerator: Enumerator, blocked: tuple[Mapping[str, Any], ...]
) -> Iterator[ConcreteScenario]:
    """The cube's models, its blocked classes excluded (opened on the first model)."""
    if blocked:
        enumerator.block(blocked)
    yield from enumerator.run(1 << 62, verify_workers=0)


def close_run(run: str) -> None:
    """Drop this process's open cubes of ``run`` (their solvers)."""
    for key in [k for k in _STREAMS if k[0] == run]:
        del _STREAMS[key]


@dataclass
class _Cube:
    cube: Cube
    worker: Worker
    opened: bool = False
    buffer: deque[ConcreteScenario] = field(default_factory=deque)
    pending: Future[Batch] | None = None
    stats: EnumerationStats | None = None
    exhausted: bool = False
    merged: int = 0
    batches: int = 0


class _Local:
    """The in-process worker of a one-worker run: runs each call as it is submitted."""

    def submit(self, fn: Callable[[J], R], job: J) -> Future[R]:
        future: Future[R] = Future()
        future.set_running_or_notify_cancel()
        try:
            future.set_result(fn(job))
        except BaseException as error:  # handed to the caller, as a pool would
            future.set_exception(error)
        return future


def run_cubes(
    spec: ScenarioSpec,
    n: int,
    *,
    cubes: int,
    workers: int = 1,
    backend: Backend = "process",
    address: str | None = None,
    features: tuple[Feature, ...] | None = None,
    config: SolverConfig | None = None,
    slices: int | None = None,
    samples_per_slice: int = 100,
    recenter: bool = False,
    blocked: Iterable[Mapping[str, Any]] = (),
    first_index: int = 0,
    stats: EnumerationStats | None = None,
    on_found: Callable[[EnumerationStats], None] | None = None,
) -> Iterator[ConcreteScenario]:
    """Yield up to ``n`` distinct verified scenarios of ``spec`` from ``cubes`` cubes (module doc).

    ``stats`` (updated as it goes) gets the run's totals: models found, rejected by the verifier,
    and whether every cube ended complete. ``workers`` 1 runs every cube in this process, in
    turn; more run on that many processes (``backend``), at most one per cube.

    Raises:
        SpecError: The class key cannot make ``cubes`` cubes (``tscenv.solve.cube``).
        UnsatisfiableError: The spec has no scenario at all.
        SolverTimeout: A cube's first check timed out.
    """
    features = features if features is not None else spec.features()
    config = config or SolverConfig()
    stats = stats if stats is not None else EnumerationStats()
    cube_split(features, cubes)  # a bad count fails here, before any work
    start = time.perf_counter()
    n_slices = _shared_slices(spec, features, config, slices)
    stats.n_slices = n_slices
    stats.cube_seconds = [0.0] * cubes
    stats.cube_first_seconds = [0.0] * cubes
    opening = Opening(spec, features, config, n_slices, samples_per_slice, recenter, tuple(blocked))
    count = max(1, min(workers, cubes))
    stack = contextlib.ExitStack()  # ends the workers with the run
    merge = _Merge(
        n,
        stats,
        opening,
        stack.enter_context(Workers(count, backend, address)) if count > 1 else [_Local()],
        cubes,
    )
    finished = False
    try:
        for sc in merge.in_turn():
            index = first_index + stats.found
            stats.found += 1
            stats.seconds = time.perf_counter() - start
            stats.times.append(stats.seconds)
            _totals(stats, merge.states)
            if on_found:
                on_found(stats)
            yield dataclasses.replace(sc, id=f"{spec.name}-{index:07d}", index=index)
        finished = True
    finally:
        merge.cancel()
        if merge.parallel:
            stack.close()
        else:
            close_run(merge.run)
    _totals(stats, merge.states)
    _check_satisfiable(spec, stats, merge.states)
    if finished:
        stats.stopped_by = _stopped_by(stats, merge.states, n)
    stats.seconds = time.perf_counter() - start


class _Merge:
    """The cubes of one run on their workers, and the merge that takes their models in turn."""

    def __init__(
        self,
        n: int,
        stats: EnumerationStats,
        opening: Opening,
        workers: list[Worker],
        cubes: int,
    ) -> None:
        self.n = n
        self.stats = stats
        self.opening = opening
        self.run = uuid.uuid4().hex
        self.parallel = len(workers) > 1
        self.states = [_Cube(Cube(c, cubes), workers[c % len(workers)]) for c in range(cubes)]

    def in_turn(self) -> Iterator[ConcreteScenario]:
        """The cubes' models, one cube's at a time in cube order, until the run has ``n``."""
        if self.parallel:
            for state in self.states:
                self.ask(state)
        turn = 0
        while self.stats.found < self.n and any(s.buffer or not s.exhausted for s in self.states):
            state = self.states[turn % len(self.states)]
            turn += 1
            if self._filled(state):
                state.merged += 1
                yield state.buffer.popleft()
                if self.parallel:
                    self.ask(state)

    def _filled(self, state: _Cube) -> bool:
        """Wait until ``state``'s cube has a model buffered or has run out; whether it has one.

        A parallel run then collects every other cube's ready batch and keeps each worker busy.
        """
        if not state.buffer and state.exhausted:
            return False
        while not state.buffer and not state.exhausted:
            self.ask(state, needed=True)
            self.collect(state)
        if self.parallel:
            for other in self.states:
                if other.pending is not None and other.pending.done():
                    self.collect(other)
                self.ask(other)
        return bool(state.buffer)

    def ask(self, state: _Cube, *, needed: bool = False) -> None:
        """Send ``state``'s cube a request, if it has none in flight and more may be used."""
        wanted = self.n - self.stats.found - sum(len(s.buffer) for s in self.states)
        if state.exhausted or state.pending is not None or (wanted <= 0 and not needed):
            return
        opening_now = None if state.opened else self.opening
        state.opened = True
        request = Request(self.run, state.cube, max(1, min(BATCH, wanted)), opening_now)
        state.pending = state.worker.submit(take, request)

    def collect(self, state: _Cube) -> None:
        """Wait for ``state``'s request in flight and buffer its models."""
        assert state.pending is not None
        batch = state.pending.result()
        state.pending = None
        state.buffer.extend(batch.scenarios)
        state.stats = batch.stats
        state.exhausted = batch.exhausted
        self.stats.cube_seconds[state.cube.index] += batch.seconds
        if state.batches == 0 and batch.stats.times:
            self.stats.cube_first_seconds[state.cube.index] = batch.stats.times[0]
        state.batches += 1

    def cancel(self) -> None:
        """Cancel the requests still in flight."""
        for state in self.states:
            if state.pending is not None:
                state.pending.cancel()


def _check_satisfiable(spec: ScenarioSpec, stats: EnumerationStats, states: list[_Cube]) -> None:
    """Raise UnsatisfiableError if every cube was empty at its first check (no model at N)."""
    if stats.found == 0 and all(s.exhausted and s.stats and s.stats.n_slices == 0 for s in states):
        raise UnsatisfiableError(
            f"{spec.name} has no scenario with N = {stats.n_slices}; run `tscenv solve` on it "
            "for an unsat core",
            n_slices=stats.n_slices,
        )


def _stopped_by(stats: EnumerationStats, states: list[_Cube], n: int) -> StoppedBy:
    """Why a run that ran to its end stopped: ``n`` found, or the cubes' own reasons."""
    if stats.found >= n:
        return "count"
    reasons = {s.stats.stopped_by for s in states if s.stats is not None}
    return next((r for r in ("interrupted", "timeout") if r in reasons), "complete")


def _totals(stats: EnumerationStats, states: list[_Cube]) -> None:
    """Sum the cubes' rejections; the run is complete when every cube is."""
    known = [s.stats for s in states if s.stats is not None]
    stats.rejected = sum(s.rejected for s in known)
    stats.over_budget = sum(s.over_budget for s in known)
    stats.held = sum(s.held for s in known)
    stats.siblings = sum(s.siblings for s in known)
    stats.blends = sum(s.blends for s in known)
    stats.complete = len(known) == len(states) and all(
        s.exhausted and s.stats is not None and (s.stats.complete or s.stats.n_slices == 0)
        for s in states
    )


def _shared_slices(
    spec: ScenarioSpec, features: tuple[Feature, ...], config: SolverConfig, slices: int | None
) -> int:
    """The N all cubes use: ``slices``, the range's only N, or its first satisfiable one."""
    candidates = slice_range(spec, slices)
    if len(candidates) == 1:
        return candidates[0]
    return Enumerator(spec, features=features, config=config, slices=slices).open()


__all__ = ["BATCH", "Batch", "Opening", "Request", "close_run", "run_cubes", "take"]
